#pragma once

// Reads the data_writer / data_reader profiles of palm's QoS file (Fast DDS XML format) into a
// vendor-neutral form, for the backends that do not read that file natively (Cyclone, in-memory).
// Only the policies palm's profiles use are accepted; any other element is refused with an error
// naming it, so that a profile never means something different on the two vendors.

#include <limits>
#include <map>
#include <string>

namespace palm::transport::detail {

inline constexpr double kInfinite = std::numeric_limits<double>::infinity();

struct EndpointQos {
  bool reliable = true;          // RELIABLE (true) or BEST_EFFORT
  bool transient_local = false;  // TRANSIENT_LOCAL (true) or VOLATILE
  bool keep_all = false;         // KEEP_ALL history (true) or KEEP_LAST
  int depth = 1;                 // KEEP_LAST depth
  double deadline_s = kInfinite;
  double liveliness_lease_s = kInfinite;  // liveliness lease
  bool manual_by_topic = false;  // liveliness MANUAL_BY_TOPIC (asserted by writing) or AUTOMATIC
  double max_blocking_s = 0.1;   // reliable writers: longest wait for room in the history
  int max_samples = -1;          // resource limits; -1: unlimited
  int max_instances = -1;
  int max_samples_per_instance = -1;
  bool exclusive = false;      // OWNERSHIP kind EXCLUSIVE (true) or SHARED
  int ownership_strength = 0;  // writers: OWNERSHIP_STRENGTH (used with EXCLUSIVE ownership)
  std::string partition;       // from EndpointOptions (in-memory backend), not from the profile
};

class QosProfiles {
 public:
  /// Parses `file`. Throws std::runtime_error naming the file, line and element on any error.
  static QosProfiles Load(const std::string& file);

  /// The profile of that name; throws std::invalid_argument for an unknown one.
  const EndpointQos& Writer(const std::string& name) const;
  const EndpointQos& Reader(const std::string& name) const;

 private:
  std::string file_;
  std::map<std::string, EndpointQos> writers_;
  std::map<std::string, EndpointQos> readers_;
};

}  // namespace palm::transport::detail
