// palm_dxl_probe: sets up a finger of two DYNAMIXEL servos and cycles it, with no DDS: for the
// tests (a driver process to kill) and for measuring the loop time against the modelled wire time.
//
//   palm_dxl_probe --port P [--config FILE] [--baud B] [--ids 1,2] [--model M] [--watchdog-ms W]
//                  [--margin-us U] [--torque T1,T2] (--run [--rate HZ] [--seconds S] | --bench N)
//
// --run prints "READY" once set up and cycles at --rate until SIGTERM (or --seconds), then shuts
// the finger down (goal current 0, torque off) and prints its counts. --bench runs N cycles back to
// back and prints one line: the modelled wire time and the loop time (median, p99) in microseconds.
// --fingers F (with --bench) drives F fingers of two servos (ids 1..2F) on the one bus instead, as
// a finger host's bus does (hand_bus.h): one sync write and one sync read of all 2F servos a cycle;
// with --run --rate HZ --seconds S it paces them at HZ and prints the rate achieved.

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "palm/bridge/dynamixel/finger.h"
#include "palm/bridge/dynamixel/hand_bus.h"
#include "palm/common/flags.h"
#include "palm/common/run_main.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) {
  g_stop = 1;
}

// A comma-separated list of numbers, each checked whole.
std::vector<double> ParseList(const std::string& flag, const std::string& s) {
  std::vector<double> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(palm::core::ParseDouble(flag, item));
  return v;
}

// An int flag, checked whole and within int's range.
int ParseIntFlag(const std::string& flag, const std::string& value) {
  return static_cast<int>(palm::core::ParseCount(flag, value, std::numeric_limits<int>::min(),
                                                 std::numeric_limits<int>::max()));
}

// The loop time of `fingers` fingers on one bus (HandBus): set up, then `n` cycles back to back.
// `rate` > 0: the cycles are paced at that rate (as the bus thread's period), not back to back.
int BenchBus(const palm::bridge::dxl::FingerConfig& c, int fingers, int link_baud, int n,
             const std::array<double, 2>& torque, double rate) {
  namespace dxl = palm::bridge::dxl;
  using Clock = std::chrono::steady_clock;
  dxl::BusConfig bc;
  bc.port = c.port;
  bc.baud = c.baud;
  bc.return_delay_us = c.return_delay_us;
  bc.timeout_margin_us = c.timeout_margin_us;
  bc.watchdog_ms = c.watchdog_ms;
  // The bench counts misses itself: no servo leaves the sync read for a few lost answers.
  bc.miss_limit = 1000;
  bc.watchdog_check_cycles = c.watchdog_check_cycles;
  for (int k = 0; k < fingers; ++k) {
    dxl::BusFinger f;
    f.finger_id = static_cast<std::uint32_t>(k);
    f.servos.model = c.model;
    f.servos.ids = {static_cast<std::uint8_t>(2 * k + 1), static_cast<std::uint8_t>(2 * k + 2)};
    bc.fingers.push_back(f);
  }
  dxl::HandBus bus(bc, palm::bridge::SerialLink::Open(c.port, link_baud));
  for (int k = 0; k < fingers; ++k) bus.StartSetup(static_cast<std::size_t>(k));
  while (bus.Step()) {
  }
  for (int k = 0; k < fingers; ++k) {
    if (bus.state(static_cast<std::size_t>(k)) != dxl::HandBus::State::kActive) {
      std::cerr << "palm_dxl_probe: set-up of finger " << k
                << " failed: " << bus.health(static_cast<std::size_t>(k)).why << "\n";
      return 1;
    }
    bus.SetTorque(static_cast<std::size_t>(k), torque);
  }
  std::vector<double> us;
  us.reserve(static_cast<std::size_t>(n));
  int misses = 0, late = 0;
  const auto period = std::chrono::duration_cast<Clock::duration>(
      std::chrono::duration<double>(rate > 0 ? 1.0 / rate : 0.0));
  const auto start = Clock::now();
  auto next = start;
  for (int k = 0; k < n && !g_stop; ++k) {
    if (rate > 0) std::this_thread::sleep_until(next);
    const auto t0 = Clock::now();
    bus.Cycle();
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    if (rate > 0) {
      // As the bus thread: a cycle that ends past its period is late, and a stall is not made up
      // by a burst of cycles.
      const auto now = Clock::now();
      next += period;
      if (now > next) {
        ++late;
        next = now;
      }
    }
    for (int f = 0; f < fingers; ++f) {
      const dxl::FingerFeedback& fb = bus.feedback(static_cast<std::size_t>(f));
      if (!fb.fresh[0] || !fb.fresh[1]) {
        ++misses;
        break;
      }
    }
  }
  std::sort(us.begin(), us.end());
  const std::size_t servos = 2 * static_cast<std::size_t>(fingers);
  const double wire = std::chrono::duration<double, std::micro>(bus.CycleWireTime(servos)).count();
  std::printf(
      "baud %d cycles %zu wire_us %.1f median_us %.1f p99_us %.1f max_us %.1f misses %d servos %zu "
      "sync_writes %llu sync_reads %llu\n",
      c.baud, us.size(), wire, us[us.size() / 2], us[us.size() * 99 / 100], us.back(), misses,
      servos, static_cast<unsigned long long>(bus.stats().sync_writes),
      static_cast<unsigned long long>(bus.stats().sync_reads));
  if (rate > 0) {
    const double s = std::chrono::duration<double>(Clock::now() - start).count();
    std::printf("paced_hz %.0f seconds %.2f achieved_hz %.1f late %d\n", rate, s,
                static_cast<double>(us.size()) / s, late);
  }
  for (int k = 0; k < fingers; ++k) bus.StartShutdown(static_cast<std::size_t>(k));
  while (bus.Step()) {
  }
  return 0;  // misses are printed
}

}  // namespace

int main(int argc, char** argv) {
  using namespace palm::bridge;
  using Clock = std::chrono::steady_clock;
  dxl::FingerConfig c;
  std::string config_file, port;
  int baud = 0, bench = 0, fingers = 0;
  bool run = false;
  double rate = 1000, seconds = 0;
  std::vector<int> ids;
  std::string model;
  int watchdog_ms = 0, margin_us = -1;
  std::array<double, 2> torque{0, 0};
  return palm::core::RunMain(
      "palm_dxl_probe",
      [&] {
        palm::core::Flags flags(
            "palm_dxl_probe",
            "Sets up a finger of two DYNAMIXEL servos and cycles it, with no DDS "
            "(tests, loop-time measurements).");
        flags.Add("--port", "P", "the serial port of the bus (required unless the config names it)",
                  [&](const std::string& v) { port = v; });
        flags.Add("--config", "FILE",
                  "the finger's YAML config (deploy/dynamixel/*.yaml; default: built-in values)",
                  [&](const std::string& v) { config_file = v; });
        flags.Add("--baud", "B", "the bus's baud rate (default: the config's)",
                  [&](const std::string& v) { baud = ParseIntFlag("--baud", v); });
        flags.Add("--ids", "A,B", "the two servo ids (default: the config's, 1,2)",
                  [&](const std::string& v) {
                    for (double d : ParseList("--ids", v)) ids.push_back(static_cast<int>(d));
                  });
        flags.Add("--model", "M", "the servo model (default: the config's)",
                  [&](const std::string& v) { model = v; });
        flags.Add("--watchdog-ms", "W", "the servos' bus watchdog [ms] (default: the config's)",
                  [&](const std::string& v) { watchdog_ms = ParseIntFlag("--watchdog-ms", v); });
        flags.Add(
            "--margin-us", "U",
            "the reply timeout's margin over the modelled wire time [us] (default: the config's)",
            [&](const std::string& v) { margin_us = ParseIntFlag("--margin-us", v); });
        flags.Add("--torque", "T1,T2", "the joint torques to command [N m] (default 0,0)",
                  [&](const std::string& v) {
                    const auto t = ParseList("--torque", v);
                    if (t.size() != 2) throw std::invalid_argument("--torque: two values");
                    torque = {t[0], t[1]};
                  });
        flags.AddSwitch(
            "--run",
            "print READY once set up, cycle at --rate until SIGTERM (or --seconds), then "
            "shut the finger down (goal current 0, torque off) and print its counts",
            [&] { run = true; });
        flags.Add("--rate", "HZ", "--run: cycles per second, 0..10000 (default 1000)",
                  [&](const std::string& v) { rate = palm::core::ParseDouble("--rate", v); });
        flags.Add("--seconds", "S", "--run: stop after S seconds (default: until SIGTERM)",
                  [&](const std::string& v) { seconds = palm::core::ParseDouble("--seconds", v); });
        flags.Add(
            "--bench", "N",
            "run N cycles back to back; print the modelled wire time and the loop time (median, "
            "p99) in microseconds",
            [&](const std::string& v) { bench = ParseIntFlag("--bench", v); });
        flags.Add(
            "--fingers", "F",
            "--bench: F fingers of two servos (ids 1..2F) on the one bus, 1..32 (default: one "
            "finger through the finger driver)",
            [&](const std::string& v) {
              fingers = static_cast<int>(palm::core::ParseCount("--fingers", v, 1, 32));
            });
        if (!flags.Parse(argc, argv)) return false;
        if (fingers > 0 && bench <= 0 && !(run && seconds > 0)) {
          throw std::invalid_argument("--fingers needs --bench N or --run --seconds S");
        }
        if (!config_file.empty()) c = dxl::LoadFingerConfig(config_file);
        if (!port.empty()) c.port = port;
        if (baud > 0) c.baud = baud;
        if (ids.size() == 2)
          c.ids = {static_cast<std::uint8_t>(ids[0]), static_cast<std::uint8_t>(ids[1])};
        if (!model.empty()) c.model = model;
        if (watchdog_ms > 0) c.watchdog_ms = watchdog_ms;
        if (margin_us >= 0) c.timeout_margin_us = margin_us;
        if (!run && bench <= 0) throw std::invalid_argument("give --run or --bench N");
        if (!(rate > 0 && rate <= 10000)) throw std::invalid_argument("--rate: 0..10000 Hz");
        c.Validate();
        return true;
      },
      [&] {
        // The serial link stops at 3 Mbaud; a pty ignores the rate, so a faster modelled bus (the
        // emulator's 4 Mbaud) is opened at 1 Mbaud and timed at its own rate.
        const int link_baud = IsSupportedBaud(c.baud) ? c.baud : 1000000;
        if (link_baud != c.baud) {
          std::cerr << "palm_dxl_probe: the serial link has no " << c.baud << " baud; opened at "
                    << link_baud << " (right for a pty only)\n";
        }
        if (fingers > 0 && bench > 0) return BenchBus(c, fingers, link_baud, bench, torque, 0);
        if (fingers > 0) {
          return BenchBus(c, fingers, link_baud, static_cast<int>(rate * seconds), torque, rate);
        }
        dxl::DxlFinger finger(c, SerialLink::Open(c.port, link_baud));
        // Set-up is repeatable; a host stall longer than the watchdog during it fails it once.
        dxl::FingerHealth h = finger.Setup();
        for (int k = 0; k < 2 && !h.ok; ++k) h = finger.Setup();
        if (!h.ok) {
          std::cerr << "palm_dxl_probe: set-up failed: " << h.why << "\n";
          return 1;
        }
        std::signal(SIGINT, OnSignal);
        std::signal(SIGTERM, OnSignal);
        dxl::FingerFeedback fb;
        if (bench > 0) {
          std::vector<double> us;
          us.reserve(bench);
          int misses = 0;
          for (int k = 0; k < bench && !g_stop; ++k) {
            const auto t0 = Clock::now();
            finger.Cycle(torque, &fb);
            us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
            if (!fb.fresh[0] || !fb.fresh[1]) ++misses;
          }
          std::sort(us.begin(), us.end());
          const double wire =
              std::chrono::duration<double, std::micro>(finger.CycleWireTime()).count();
          std::printf(
              "baud %d cycles %zu wire_us %.1f median_us %.1f p99_us %.1f max_us %.1f misses %d\n",
              c.baud, us.size(), wire, us[us.size() / 2], us[us.size() * 99 / 100], us.back(),
              misses);
        } else {
          std::printf("READY\n");
          std::fflush(stdout);
          const auto period = std::chrono::duration_cast<Clock::duration>(
              std::chrono::duration<double>(1.0 / rate));
          const auto start = Clock::now();
          auto next = start;
          while (!g_stop) {
            finger.Cycle(torque, &fb);
            if (seconds > 0 && Clock::now() - start > std::chrono::duration<double>(seconds)) break;
            next += period;
            std::this_thread::sleep_until(next);
          }
          const dxl::FingerHealth s = finger.Shutdown();
          std::printf("cycles %llu misses %llu %llu health %s\n",
                      static_cast<unsigned long long>(finger.stats().cycles),
                      static_cast<unsigned long long>(finger.stats().misses[0]),
                      static_cast<unsigned long long>(finger.stats().misses[1]), s.why.c_str());
        }
        return 0;
      });
}
