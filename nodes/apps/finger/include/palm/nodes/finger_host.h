#pragma once

// A finger host: one process that runs several fingers. Each finger is a FingerNode as in a
// finger process of its own, on a cycle thread of its own: its own DDS participant named
// palm_finger_N (so its own DDS-Security identity finger_N), incarnation, descriptor, liveliness,
// partition, counters and report. No other node can tell a host's fingers from finger processes;
// only the process is shared (its scheduling, its stop signal, its death).
//
// The host's finger list can change while it runs: fingers the list gains join (their plants
// from the host's plant factory), fingers it loses leave as a finger process does on SIGTERM
// (zero torque, LEAVING, disposal), and the others go on untouched. A stop (SIGINT/SIGTERM) makes
// every finger leave at once.

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "palm/hand/scenario.h"
#include "palm/nodes/finger_node.h"
#include "palm/plant/plant.h"

namespace palm::nodes {

/// The plants of fingers that join a host: one entry per id asked for; null, or an id left out,
/// is the simulated world's finger over DDS. Called on the host's thread, at start with the
/// host's first fingers and then with each set of fingers that joins together (so that a plant
/// config can yield several fingers' plants at once: one servo bus for all of them). Throws
/// std::invalid_argument when it cannot make them: none of those fingers starts, the others run.
using PlantFactory = std::function<std::map<std::uint32_t, std::unique_ptr<plant::Plant>>(
    const std::vector<std::uint32_t>& ids)>;

/// Every finger simulated (the default plant factory).
std::map<std::uint32_t, std::unique_ptr<plant::Plant>> SimulatedPlants(
    const std::vector<std::uint32_t>& ids);

struct FingerHostOptions {
  FingerOptions finger;  // every finger's options; its id, node name and report are set per finger
  std::string name;      // the host's name (its log lines)
  // Keep running while the list is empty (a host whose list is a file, re-read on SIGHUP);
  // otherwise the host ends once every finger has ended.
  bool keep_running = false;
};

class FingerHost {
 public:
  /// `list` gives the fingers the host runs (at start, and after each `reload()` that returns
  /// true: SIGHUP in palm_finger); it throws std::invalid_argument on a bad list, which a reload
  /// refuses (the fingers keep running as they are) and a start does not catch. `stop` ends the
  /// host; `bus` is the in-memory bus for options.finger.node.backend kInMemory (tests).
  FingerHost(
      FingerHostOptions options, const hand::Scenario& scenario,
      std::function<std::vector<std::uint32_t>()> list, PlantFactory plants = SimulatedPlants,
      std::function<bool()> reload = [] { return false; },
      std::function<bool()> stop = node::StopRequested,
      std::shared_ptr<transport::InMemoryBus> bus = nullptr);
  ~FingerHost();
  /// Runs until stopped (then every finger leaves) or, without keep_running, until every finger
  /// has ended. Returns 0 when every finger ended well, else the worst exit status of one: 1 (it
  /// could not run: a plant that could not be configured, its id live elsewhere), 2 (an error),
  /// 3 (its DDS-Security files refused).
  int Run();
  /// The ids of the fingers running now (thread-safe).
  std::vector<std::uint32_t> running() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The finger ids of "0,1,2,3" (each 0..65535, no duplicates). @throws std::invalid_argument
/// naming `flag`.
std::vector<std::uint32_t> ParseFingerIds(const std::string& flag, const std::string& text);

/// A host's finger list file (YAML, read with palm's config file checks):
///     fingers: [0, 1, 2, 3]
/// An empty list is allowed (a host waiting for fingers). @throws std::invalid_argument
/// "FILE: fingers: reason" for a missing or bad list, a duplicate id or an unknown key.
std::vector<std::uint32_t> LoadFingerList(const std::string& file);

}  // namespace palm::nodes
