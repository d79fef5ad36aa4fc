#pragma once

// What palm_record and palm_replay print as they end: one JSON line each, whose "per_topic" object
// counts the messages of every topic (recorded, or replayed).

#include <cstdint>
#include <map>
#include <string>

#include "palm/common/json.h"

namespace palm::record {

/// Writes `"per_topic":{"<topic>":<count>,...}` into the open object of `j`.
inline void PerTopicCounts(core::JsonWriter& j,
                           const std::map<std::string, std::uint64_t>& counts) {
  j.Key("per_topic").BeginObject();
  for (const auto& [topic, n] : counts) j.Field(topic, n);
  j.EndObject();
}

}  // namespace palm::record
