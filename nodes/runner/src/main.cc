// palm_run: runs one scenario in one process (world, planner, coordinator, fingers), records it
// and prints its measures. Flags, wiring and the loop only; everything else is palm_hand.

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>

#include "palm/hand/hand_loop.h"
#include "palm/hand/scenario.h"

namespace {

constexpr const char* kUsage =
    "usage: palm_run --scenario FILE [--record FILE.csv] [--fingers N] [--quiet]\n"
    "  --scenario FILE   scenario YAML (see deploy/scenarios/)\n"
    "  --record FILE     write the per-step recording as CSV (columns: palm/hand/recorder.h)\n"
    "  --fingers N       re-lay out the hand with N evenly spaced fingers\n"
    "  --quiet           print only the final JSON summary line\n"
    "  --help            this text\n"
    "The last line printed is the summary as one JSON object.\n";

struct Options {
  std::string scenario;
  std::string record;
  std::optional<int> fingers;
  bool quiet = false;
};

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      std::exit(0);
    } else if (a == "--scenario") {
      o.scenario = value();
    } else if (a == "--record") {
      o.record = value();
    } else if (a == "--fingers") {
      const std::string v = value();
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0') throw std::invalid_argument("--fingers: not a number");
      o.fingers = static_cast<int>(n);
    } else if (a == "--quiet") {
      o.quiet = true;
    } else {
      throw std::invalid_argument("unknown argument '" + a + "'");
    }
  }
  if (o.scenario.empty()) throw std::invalid_argument("--scenario FILE is required");
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  palm::hand::Scenario scenario;
  std::ofstream csv;
  try {
    options = Parse(argc, argv);
    scenario = palm::hand::LoadScenario(options.scenario);
    if (options.fingers) palm::hand::ResizeHand(&scenario, *options.fingers);
    if (!options.record.empty()) {
      csv.open(options.record);
      if (!csv) throw std::invalid_argument(options.record + ": cannot open for writing");
    }
  } catch (const std::exception& e) {
    std::cerr << "palm_run: " << e.what() << "\n" << kUsage;
    return 2;
  }
  try {
    palm::hand::HandLoop loop(scenario, csv.is_open() ? &csv : nullptr);
    while (!loop.done()) loop.Step();
    const palm::hand::RunSummary summary = loop.Summary();
    if (!options.quiet) std::cout << palm::hand::FormatSummary(summary);
    std::cout << palm::hand::SummaryJson(summary) << std::endl;
  } catch (const std::exception& e) {
    std::cerr << "palm_run: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
