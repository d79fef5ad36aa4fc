#pragma once

// Config files (scenarios, QoS profiles, plant configs) read with a size limit and without
// blocking: what is not a regular file (a device such as /dev/zero, a FIFO, a directory) or is
// larger than the limit is refused before a byte is read, with the path and the reason.

#include <cstddef>
#include <string>

namespace palm::core {

/// The largest config file palm reads [bytes] (palm's own are a few kB).
inline constexpr std::size_t kMaxConfigBytes = 1 << 20;

/// The whole file. @throws std::invalid_argument "PATH: reason" for a file that cannot be opened,
/// is not a regular file, or is larger than `max_bytes` (also when it grows while being read).
std::string ReadConfigFile(const std::string& path, std::size_t max_bytes = kMaxConfigBytes);
/// The same checks, for a file another library reads by its path.
void CheckConfigFile(const std::string& path, std::size_t max_bytes = kMaxConfigBytes);

}  // namespace palm::core
