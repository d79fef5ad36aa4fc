// palm_modbot_roundtrip_bench: the round trip of a torque command and its joint-state answer
// through the bridge (ModBotLink -> pty -> palm_modbot_emulator -> pty -> ModBotLink), at 1 kHz,
// for each modelled baud rate; and what the bridge adds beyond the modelled wire time of the two
// frames (command 24 bytes, state 60 bytes on the wire, 8N1). Prints, does not assert.
//
//   palm_modbot_roundtrip_bench [--count N] [--bauds 1000000,3000000] [--spin-us 0,200]
//
// --spin-us is passed to the emulator: 0 makes it sleep until each modelled wire-time deadline
// (its own wake-up lateness then counts as bridge time), 200 makes it busy-poll the last 200 us
// before a deadline, as a punctual board would be.
//
// First it measures the floor of this machine: the same byte counts (24 out, 60 back) echoed
// through a pty by a forked child that only reads and writes (no codec, no wire-time model).
// extra - floor is what palm's code adds.

#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "emulator_fixture.h"
#include "palm/bridge/modbot_link.h"
#include "palm/common/flags.h"
#include "palm/common/quantile.h"
#include "palm/common/run_main.h"

namespace {

using namespace palm::bridge;
using namespace palm::bridge::modbot;
using Clock = std::chrono::steady_clock;

// palm's quantile (nearest rank) of the values.
double Percentile(std::vector<double> v, double p) {
  return palm::core::QuantileInPlace(v.begin(), v.end(), p);
}

// A comma-separated list of whole numbers within [min, max].
std::vector<int> ParseInts(const std::string& flag, const std::string& s, long min, long max) {
  std::vector<int> out;
  std::stringstream ss(s);
  for (std::string b; std::getline(ss, b, ',');) {
    out.push_back(static_cast<int>(palm::core::ParseCount(flag, b, min, max)));
  }
  return out;
}

// Round trips of 24 bytes out, 60 back through a pty, echoed by a forked child.
int Floor(int count) {
  Pty pty;
  const pid_t child = ::fork();
  if (child == 0) {
    std::uint8_t buf[256];
    std::uint8_t answer[60];
    std::memset(answer, 0x55, sizeof(answer));
    answer[59] = 0;
    for (int got = 0;;) {
      const ReadResult r = pty.Read(buf, sizeof(buf), std::chrono::milliseconds(500));
      if (r.status == IoStatus::kTimeout) _exit(0);  // the parent is done
      if (r.status != IoStatus::kOk) _exit(1);
      for (std::size_t k = 0; k < r.count; ++k) {
        if (++got == 24) {
          got = 0;
          pty.Write(answer, std::chrono::milliseconds(10));
        }
      }
    }
  }
  SerialLink link = SerialLink::Open(pty.path(), 3000000);
  std::uint8_t frame[24];
  std::memset(frame, 0x33, sizeof(frame));
  frame[23] = 0;
  std::vector<double> rtt;
  auto next = Clock::now();
  for (int i = 0; i < count + 100; ++i) {
    next += std::chrono::milliseconds(1);
    const auto t0 = Clock::now();
    link.WriteAll(frame, std::chrono::milliseconds(10));
    std::size_t got = 0;
    std::uint8_t buf[256];
    while (got < 60 && Clock::now() - t0 < std::chrono::milliseconds(50)) {
      got += link.ReadSome(buf, sizeof(buf), std::chrono::microseconds(500)).count;
    }
    if (i >= 100 && got == 60) {
      rtt.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
    }
    std::this_thread::sleep_until(next);
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  std::printf(
      "pty floor | echo of 24 -> 60 bytes by a forked child, n %zu: p50 %.1f, p99 %.1f, "
      "max %.1f\n",
      rtt.size(), Percentile(rtt, 0.5), Percentile(rtt, 0.99), Percentile(rtt, 1.0));
  return 0;
}

// palm's own CPU time per round trip: encode a command, decode a state (in this process).
void CodecCost() {
  constexpr int kRounds = 200000;
  std::array<std::uint8_t, kMaxWireFrame> wire;
  JointState st;
  st.angle = {1.0f, 0.5f};
  const std::size_t state_bytes = EncodeMessage(MessageType::kJointState, st, 1, wire);
  std::array<std::uint8_t, kMaxWireFrame> out;
  FrameDecoder d;
  std::uint64_t sink = 0;
  const auto t0 = Clock::now();
  for (int i = 0; i < kRounds; ++i) {
    const TorqueCommand c{static_cast<std::uint32_t>(i), {0.1f, 0.2f}};
    sink += EncodeMessage(MessageType::kTorqueCommand, c, static_cast<std::uint16_t>(i), out);
  }
  const auto t1 = Clock::now();
  for (int i = 0; i < kRounds; ++i) {
    d.Feed(std::span<const std::uint8_t>(wire.data(), state_bytes), [&](const Frame& f) {
      JointState s;
      sink += ParseJointState(f.payload, &s).ok();
    });
  }
  const auto t2 = Clock::now();
  std::printf(
      "codec     | encode a torque command %.0f ns, decode and parse a joint state %.0f ns "
      "(%llu)\n",
      std::chrono::duration<double, std::nano>(t1 - t0).count() / kRounds,
      std::chrono::duration<double, std::nano>(t2 - t1).count() / kRounds,
      static_cast<unsigned long long>(sink % 10));
}

int Run(int baud, int count, int spin_us) {
  auto emu = testing::EmulatorProcess::Start(
      {"--baud", std::to_string(baud), "--spin-us", std::to_string(spin_us)});
  std::uint32_t answered_seq = 0;
  ModBotLinkOptions o;
  o.serial.path = emu.link;
  o.serial.baud = baud;
  o.on_state = [&](const JointState& s) { answered_seq = s.command_seq; };
  ModBotLink link(o);
  Configure c;
  c.watchdog_timeout_us = 50000;
  c.torque_limit = {0.8f, 0.8f};
  if (link.Configure(c, std::chrono::milliseconds(2000)) != LinkStatus::kOk) {
    std::fprintf(stderr, "configure failed: %s\n", link.last_error().c_str());
    return 1;
  }
  const double wire_us = std::chrono::duration<double, std::micro>(WireTime(6 + 12 + 4 + 2, baud) +
                                                                   WireTime(6 + 48 + 4 + 2, baud))
                             .count();
  std::vector<double> rtt;
  rtt.reserve(count);
  int lost = 0;
  auto next = Clock::now();
  for (int i = 1; i <= count + 100; ++i) {  // the first 100 warm up
    next += std::chrono::milliseconds(1);
    const auto t0 = Clock::now();
    link.SendTorques(static_cast<std::uint32_t>(i), 0.01f, -0.01f);
    while (answered_seq != static_cast<std::uint32_t>(i) &&
           Clock::now() - t0 < std::chrono::milliseconds(50)) {
      link.Poll(std::chrono::microseconds(500));
    }
    const auto t1 = Clock::now();
    if (answered_seq != static_cast<std::uint32_t>(i)) {
      ++lost;
    } else if (i > 100) {
      rtt.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
    }
    std::this_thread::sleep_until(next);
  }
  std::vector<double> extra(rtt.size());
  for (std::size_t k = 0; k < rtt.size(); ++k) extra[k] = rtt[k] - wire_us;
  std::printf("%9d | %4d | %5zu | %8.1f | %8.1f | %8.1f | %8.1f | %8.1f | %8.1f | %d\n", baud,
              spin_us, rtt.size(), wire_us, Percentile(rtt, 0.5), Percentile(rtt, 0.99),
              Percentile(extra, 0.5), Percentile(extra, 0.99), Percentile(extra, 1.0), lost);
  std::fflush(stdout);
  emu.process.Stop();
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    char line[128] = {};
    if (std::fgets(line, sizeof(line), f)) std::printf("          load average after: %s", line);
    std::fclose(f);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  int count = 3000;
  std::vector<int> bauds = {1000000, 3000000};
  std::vector<int> spins = {0, 200};  // the emulator sleeping to its deadlines / punctual
  return palm::core::RunMain(
      "palm_modbot_roundtrip_bench",
      [&] {
        palm::core::Flags flags("palm_modbot_roundtrip_bench",
                                "The round trip of a torque command and its joint-state answer "
                                "through the ModBot bridge "
                                "and palm_modbot_emulator over a pty at 1 kHz, per baud rate, "
                                "beside this machine's pty "
                                "floor. Prints, does not assert.");
        flags.Add("--count", "N", "round trips per configuration (default 3000)",
                  [&](const std::string& v) {
                    count = static_cast<int>(palm::core::ParseCount("--count", v, 1, 1000000));
                  });
        flags.Add("--bauds", "B1,B2", "the modelled baud rates (default 1000000,3000000)",
                  [&](const std::string& v) { bauds = ParseInts("--bauds", v, 1, 1 << 30); });
        flags.Add(
            "--spin-us", "S1,S2",
            "the emulator's busy-poll window before a due frame [us] (default 0,200: sleeping, "
            "punctual)",
            [&](const std::string& v) { spins = ParseInts("--spin-us", v, 0, 1000); });
        return flags.Parse(argc, argv);
      },
      [&] {
        prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
        CodecCost();
        Floor(count);
        std::printf(
            "ModBot round trip (torque command -> joint state) over a pty at 1 kHz, %d each [us]\n",
            count);
        std::printf(
            "     baud | spin |     n |     wire | rtt p50  | rtt p99  | extra p50| extra p99| "
            "extra "
            "max| "
            "lost\n");
        for (int spin : spins) {
          for (int b : bauds) {
            if (Run(b, count, spin) != 0) return 1;
          }
        }
        return 0;
      });
}
