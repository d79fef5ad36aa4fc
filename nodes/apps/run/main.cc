// palm_run: runs one scenario in one process (world, planner, coordinator, fingers), records it
// and prints its measures. Flags, wiring and the loop only; everything else is palm_control_hand.

#include <fstream>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>

#include "palm/common/flags.h"
#include "palm/common/run_main.h"
#include "palm/hand/hand_loop.h"
#include "palm/hand/scenario.h"
#include "palm/sim/world.h"

namespace {

constexpr const char* kSummary =
    "Runs one scenario in one process and prints its measures; the last line printed is the "
    "summary as one JSON object.";

struct Options {
  std::string scenario;
  std::string record;
  std::optional<int> fingers;
  bool quiet = false;
};

}  // namespace

int main(int argc, char** argv) {
  Options options;
  palm::hand::Scenario scenario;
  std::ofstream csv;
  return palm::core::RunMain(
      "palm_run",
      [&] {
        palm::core::Flags flags("palm_run", kSummary);
        flags.Add("--scenario", "FILE", "scenario (YAML; see deploy/scenarios/)",
                  [&](const std::string& v) { options.scenario = v; });
        flags.Require("--scenario");
        flags.Add("--record", "FILE",
                  "write the per-step recording as CSV (columns: palm/hand/recorder.h)",
                  [&](const std::string& v) { options.record = v; });
        flags.Add("--fingers", "N",
                  "re-lay out the hand with N evenly spaced fingers, 1.." +
                      std::to_string(palm::sim::kMaxFingers),
                  [&](const std::string& v) {
                    options.fingers = static_cast<int>(
                        palm::core::ParseCount("--fingers", v, 1, palm::sim::kMaxFingers));
                  });
        flags.AddSwitch("--quiet", "print only the final JSON summary line",
                        [&] { options.quiet = true; });
        if (!flags.Parse(argc, argv)) return false;
        scenario = palm::hand::LoadScenario(options.scenario);
        if (options.fingers) palm::hand::ResizeHand(&scenario, *options.fingers);
        if (!options.record.empty()) {
          csv.open(options.record);
          if (!csv) throw std::invalid_argument(options.record + ": cannot open for writing");
        }
        return true;
      },
      [&] {
        palm::hand::HandLoop loop(scenario, csv.is_open() ? &csv : nullptr);
        loop.Run();
        const palm::hand::RunSummary summary = loop.Summary();
        // A recording that could not be written whole is a failed run (a full disk, /dev/full).
        if (csv.is_open() && !(csv.flush() && csv)) {
          throw std::runtime_error(options.record + ": writing the recording failed");
        }
        if (!options.quiet) std::cout << palm::hand::FormatSummary(summary);
        std::cout << palm::hand::SummaryJson(summary) << std::endl;
        return 0;
      });
}
