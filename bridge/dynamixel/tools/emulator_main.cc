// palm_dxl_emulator: DYNAMIXEL X-series servos on a pseudo-terminal (see emulator.h for what is
// modelled). Prints "PTY <path>" on its first line, then answers until SIGINT/SIGTERM.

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

namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) {
  g_stop = 1;
}

const char* kUsage =
    "usage: palm_dxl_emulator [options]\n"
    "  --ids 1,2             servo ids on the bus (default 1,2)\n"
    "  --model NAME          XM430-W350 (default), XM430-W210, XH430-W350\n"
    "  --baud B              modelled line rate [bit/s] (default 1000000)\n"
    "  --link PATH           also make PATH a symlink to the pty\n"
    "  --silent-id N         servo N never answers (unplugged); may repeat\n"
    "  --silent-after S      ... only from S seconds on (it answers before)\n"
    "  --overheat-after S    an overheating error appears after S seconds\n"
    "  --overload-after S    an overload error appears after S seconds\n"
    "  --voltage-after S     an input voltage error appears after S seconds (no shutdown)\n"
    "  --fault-id N          only servo N gets the error (default all); may repeat\n"
    "  --inertia J           output-shaft inertia [kg m^2] (default 0.012)\n"
    "  --damping B           output-shaft damping [N m s/rad] (default 0.05)\n"
    "  --deaf-after S        the bus is cut at S seconds: every packet is lost...\n"
    "  --deaf-for S          ... for S seconds (the servos' bus watchdogs run on)\n";

std::vector<std::uint8_t> ParseIds(const std::string& s) {
  std::vector<std::uint8_t> ids;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const int v = std::stoi(item);
    if (v < 0 || v > 252) throw std::invalid_argument("--ids: " + item + " is not 0..252");
    ids.push_back(static_cast<std::uint8_t>(v));
  }
  return ids;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace palm::bridge;
  dxl::EmulatorOptions opt;
  std::string link;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      auto value = [&]() -> std::string {
        if (i + 1 >= argc) throw std::invalid_argument(a + ": needs a value");
        return argv[++i];
      };
      if (a == "--help" || a == "-h") {
        std::cout << kUsage;
        return 0;
      } else if (a == "--ids") {
        opt.ids = ParseIds(value());
      } else if (a == "--model") {
        opt.model = &dxl::ModelNamed(value());
      } else if (a == "--baud") {
        opt.baud = std::stoi(value());
      } else if (a == "--link") {
        link = value();
      } else if (a == "--silent-id") {
        for (auto id : ParseIds(value())) opt.silent_ids.push_back(id);
      } else if (a == "--silent-after") {
        opt.silent_after_s = std::stod(value());
      } else if (a == "--overheat-after" || a == "--overload-after" || a == "--voltage-after") {
        opt.fault_after_s = std::stod(value());
        opt.fault_bits = a == "--overheat-after"   ? dxl::hw::kOverheating
                         : a == "--overload-after" ? dxl::hw::kOverload
                                                   : dxl::hw::kInputVoltage;
      } else if (a == "--fault-id") {
        for (auto id : ParseIds(value())) opt.fault_ids.push_back(id);
      } else if (a == "--inertia") {
        opt.inertia = std::stod(value());
      } else if (a == "--damping") {
        opt.damping = std::stod(value());
      } else if (a == "--deaf-after") {
        opt.deaf_after_s = std::stod(value());
      } else if (a == "--deaf-for") {
        opt.deaf_for_s = std::stod(value());
      } else {
        throw std::invalid_argument("unknown option " + a);
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "palm_dxl_emulator: " << e.what() << "\n" << kUsage;
    return 2;
  }

  try {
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
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR && !g_stop) {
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
  } catch (const std::exception& e) {
    std::cerr << "palm_dxl_emulator: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
