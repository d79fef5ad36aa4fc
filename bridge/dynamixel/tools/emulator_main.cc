// palm_dxl_emulator: DYNAMIXEL X-series servos on a pseudo-terminal (see emulator.h for what is
// modelled). Prints "PTY <path>" on its first line, then answers until SIGINT/SIGTERM, then prints
// one JSON line: the instructions it took (sync writes and reads, the most servos of one).

#include <time.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "palm/bridge/dynamixel/emulator.h"
#include "palm/bridge/serial_link.h"
#include "palm/common/flags.h"
#include "palm/common/run_main.h"

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) {
  g_stop = 1;
}

std::vector<std::uint8_t> ParseIds(const std::string& flag, const std::string& s) {
  std::vector<std::uint8_t> ids;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    ids.push_back(static_cast<std::uint8_t>(palm::core::ParseCount(flag, item, 0, 252)));
  }
  return ids;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace palm::bridge;
  using palm::core::ParseDouble;
  dxl::EmulatorOptions opt;
  std::string link;
  return palm::core::RunMain(
      "palm_dxl_emulator",
      [&] {
        palm::core::Flags flags(
            "palm_dxl_emulator",
            "DYNAMIXEL X-series servos on a pseudo-terminal: prints \"PTY <path>\" "
            "on its first line, then answers until SIGINT/SIGTERM.");
        flags.Add("--ids", "1,2", "servo ids on the bus (default 1,2)",
                  [&](const std::string& v) { opt.ids = ParseIds("--ids", v); });
        flags.Add("--model", "NAME", "XM430-W350 (default), XM430-W210, XH430-W350",
                  [&](const std::string& v) { opt.model = &dxl::ModelNamed(v); });
        flags.Add("--baud", "B", "modelled line rate [bit/s] (default 1000000)",
                  [&](const std::string& v) {
                    opt.baud = static_cast<int>(palm::core::ParseCount("--baud", v, 1, 1 << 30));
                  });
        flags.Add("--link", "PATH", "also make PATH a symlink to the pty",
                  [&](const std::string& v) { link = v; });
        flags.Add("--silent-id", "N", "servo N never answers (unplugged); may repeat",
                  [&](const std::string& v) {
                    for (auto id : ParseIds("--silent-id", v)) opt.silent_ids.push_back(id);
                  });
        flags.Add(
            "--silent-after", "S", "... only from S seconds on (it answers before)",
            [&](const std::string& v) { opt.silent_after_s = ParseDouble("--silent-after", v); });
        const auto fault = [&](const char* flag, std::uint8_t bits) {
          return [&opt, flag, bits](const std::string& v) {
            opt.fault_after_s = ParseDouble(flag, v);
            opt.fault_bits = bits;
          };
        };
        flags.Add("--overheat-after", "S", "an overheating error appears after S seconds",
                  fault("--overheat-after", dxl::hw::kOverheating));
        flags.Add("--overload-after", "S", "an overload error appears after S seconds",
                  fault("--overload-after", dxl::hw::kOverload));
        flags.Add("--voltage-after", "S",
                  "an input voltage error appears after S seconds (no shutdown)",
                  fault("--voltage-after", dxl::hw::kInputVoltage));
        flags.Add("--fault-id", "N", "only servo N gets the error (default all); may repeat",
                  [&](const std::string& v) {
                    for (auto id : ParseIds("--fault-id", v)) opt.fault_ids.push_back(id);
                  });
        flags.Add("--fault", "ID:KIND:AT[:FOR]",
                  "a fault of servo ID at AT seconds, KIND overheat, overload, voltage (a hardware "
                  "error until a reboot), power-off or corrupt (for FOR seconds; 0 or none: for "
                  "good); may repeat",
                  [&](const std::string& v) {
                    opt.faults.push_back(dxl::ParseServoFault("--fault", v));
                  });
        flags.Add("--model-of", "ID:MODEL", "servo ID is a MODEL (default --model); may repeat",
                  [&](const std::string& v) {
                    const auto colon = v.find(':');
                    if (colon == std::string::npos)
                      throw std::invalid_argument("--model-of: ID:MODEL");
                    const auto id = ParseIds("--model-of", v.substr(0, colon));
                    if (id.size() != 1) throw std::invalid_argument("--model-of: one id");
                    opt.model_of[id[0]] = &dxl::ModelNamed(v.substr(colon + 1));
                  });
        flags.Add("--inertia", "J", "output-shaft inertia [kg m^2] (default 0.012)",
                  [&](const std::string& v) { opt.inertia = ParseDouble("--inertia", v); });
        flags.Add("--damping", "B", "output-shaft damping [N m s/rad] (default 0.05)",
                  [&](const std::string& v) { opt.damping = ParseDouble("--damping", v); });
        flags.Add("--deaf-after", "S", "the bus is cut at S seconds: every packet is lost...",
                  [&](const std::string& v) { opt.deaf_after_s = ParseDouble("--deaf-after", v); });
        flags.Add("--deaf-for", "S", "... for S seconds (the servos' bus watchdogs run on)",
                  [&](const std::string& v) { opt.deaf_for_s = ParseDouble("--deaf-for", v); });
        if (!flags.Parse(argc, argv)) return false;
        return true;
      },
      [&] {
        dxl::ServoBusEmulator bus(opt);
        Pty pty(link);
        std::signal(SIGINT, OnSignal);
        std::signal(SIGTERM, OnSignal);
        std::printf("PTY %s\n", pty.path().c_str());
        std::fflush(stdout);

        using Clock = std::chrono::steady_clock;
        const auto t0 = Clock::now();
        auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
        std::vector<std::uint8_t> buf(4096);
        std::vector<dxl::EmulatorAnswer> answers;
        while (!g_stop) {
          const ReadResult r = pty.Read(buf.data(), buf.size(), std::chrono::microseconds(1000));
          const double t = seconds();
          if (r.status == IoStatus::kOk && r.count > 0) {
            bus.Receive({buf.data(), r.count}, t, &answers);
          } else {
            bus.Advance(t);
          }
          for (const dxl::EmulatorAnswer& a : answers) {
            // Hand the answer over when its last byte would be on a real line.
            const auto due = t0 + std::chrono::duration_cast<Clock::duration>(
                                      std::chrono::duration<double>(a.ready_s));
            const auto ns =
                std::chrono::duration_cast<std::chrono::nanoseconds>(due.time_since_epoch());
            timespec ts{static_cast<time_t>(ns.count() / 1000000000),
                        static_cast<long>(ns.count() % 1000000000)};
            while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR &&
                   !g_stop) {
            }
            pty.Write(a.bytes, std::chrono::microseconds(100000));
          }
          answers.clear();
          for (const std::string& ev : bus.TakeEvents()) {
            std::fprintf(stderr, "palm_dxl_emulator: %.3f s: %s\n", seconds(), ev.c_str());
          }
        }
        std::fprintf(stderr, "palm_dxl_emulator: %llu instructions, %llu refused packets\n",
                     static_cast<unsigned long long>(bus.instructions()),
                     static_cast<unsigned long long>(bus.decoder_stats().refused()));
        // For machines (tests): what the servos were sent.
        std::printf(
            "{\"instructions\": %llu, \"sync_writes\": %llu, \"sync_reads\": %llu, "
            "\"largest_sync_write\": %zu, \"largest_sync_read\": %zu, \"refused\": %llu}\n",
            static_cast<unsigned long long>(bus.instructions()),
            static_cast<unsigned long long>(bus.sync_writes()),
            static_cast<unsigned long long>(bus.sync_reads()), bus.largest_sync_write(),
            bus.largest_sync_read(),
            static_cast<unsigned long long>(bus.decoder_stats().refused()));
        std::fflush(stdout);
        return 0;
      });
}
