#pragma once
// Reads an MCAP file record by record from its start, as a streaming reader does: schemas,
// channels and messages (chunks decompressed, zstd or none, their CRC checked), in file order.
// A file cut short (a killed recorder) yields everything up to its last complete record; a
// malformed record ends the read with an error. The whole file is read into memory (a run's
// recording is megabytes). No DDS.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace palm::record {

struct McapSchema {
  std::uint16_t id = 0;
  std::string name, encoding, data;
};
struct McapChannel {
  std::uint16_t id = 0, schema_id = 0;
  std::string topic, message_encoding;
};
struct McapMessage {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  std::vector<std::uint8_t> data;
};

struct McapMetadata {
  std::string name;
  std::map<std::string, std::string> entries;
};
struct McapAttachment {
  std::string name, media_type;
  std::uint64_t log_time = 0, create_time = 0;
  std::string data;
};

struct McapReadResult {
  bool complete = false;  // the file ended with its footer and magic
  std::string error;      // empty unless a record was malformed (a CRC, a field past its record)
  std::uint64_t messages = 0;
  std::vector<McapMetadata> metadata;       // in file order
  std::vector<McapAttachment> attachments;  // in file order, their CRC checked
};

/// Calls `on_message` for every message of `path` in file order, with the schemas and channels
/// seen so far. Throws std::runtime_error when the file cannot be read or is not MCAP.
McapReadResult ReadMcap(const std::string& path,
                        const std::function<void(const McapMessage&, const McapChannel&,
                                                 const McapSchema&)>& on_message);

}  // namespace palm::record
