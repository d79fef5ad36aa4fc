#pragma once
// An MCAP file writer (the MCAP format, version 0: https://mcap.dev/spec), no DDS: schemas,
// channels and messages into zstd-compressed chunks, each chunk followed by its message indexes,
// then a summary (schemas, channels, statistics, chunk indexes), summary offsets and the footer,
// so a reader can seek by time and channel. Chunks are written as they close (by size, or when
// the caller flushes), so a file cut short by SIGKILL or a power loss stays readable, by a
// streaming reader, up to its last complete chunk.
//
// Layout written: magic, Header, then the data section (Schema and Channel records as they are
// added, Chunk records each followed by its Message Index records, Metadata and Attachment
// records between chunks as they are added), DataEnd (with the CRC-32 of
// the data section), the summary section, the summary offset section, Footer (with the CRC-32 of
// the summary sections), magic. The summary holds a Metadata Index and an Attachment Index record
// for each, so that a reader finds them from the footer. All integers little endian.

#include <cstdint>
#include <cstdio>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace palm::record {

enum class Compression { kNone, kZstd };

struct McapOptions {
  std::size_t chunk_size = 1 << 20;  // a chunk closes once its records reach this many bytes
  Compression compression = Compression::kZstd;
  int zstd_level = 3;
  std::string profile;           // the Header's profile ("" : none)
  std::string library = "palm";  // the Header's library
};

class McapWriter {
 public:
  /// Creates (truncates) `path` and writes the magic and the header. Throws std::runtime_error
  /// when the file cannot be written.
  McapWriter(const std::string& path, const McapOptions& options);
  ~McapWriter();  // Close()s a writer not closed yet (errors are swallowed there)
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  /// A schema (written at once to the data section); returns its id (1, 2, ...).
  std::uint16_t AddSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);
  /// A channel of a schema added before; returns its id (0, 1, ...). Throws std::invalid_argument
  /// for an unknown schema.
  std::uint16_t AddChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding,
                           const std::map<std::string, std::string>& metadata = {});
  /// One message of a channel added before (std::invalid_argument otherwise). Times in ns.
  void Write(std::uint16_t channel_id, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
             std::span<const std::uint8_t> data);
  /// A metadata record `name` with string pairs (the recording's origin: version, flags, hosts),
  /// written at once (between chunks) and listed in the summary's metadata index.
  void AddMetadata(const std::string& name, const std::map<std::string, std::string>& entries);
  /// An attachment (a file stored whole: the scenario's text), written at once and listed in the
  /// summary's attachment index. Times in ns.
  void AddAttachment(const std::string& name, const std::string& media_type,
                     const std::string& data, std::uint64_t log_time_ns,
                     std::uint64_t create_time_ns);

  /// Closes the open chunk (if any message is in it), writes it with its message indexes, and
  /// hands the bytes to the kernel (fflush); `sync` also asks for them on disk (fdatasync).
  void Flush(bool sync = false);

  /// The open chunk taken out of the writer, to be compressed outside the caller's lock (a
  /// recorder's listeners keep writing messages meanwhile, into a new chunk).
  struct SealedChunk {
    std::vector<std::uint8_t> records;  // uncompressed Message records
    std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> index;
    std::uint64_t start_time = 0, end_time = 0;
    bool empty() const { return index.empty(); }
  };
  /// A sealed chunk compressed: the Chunk record's content, ready to append.
  struct CompressedChunk {
    std::vector<std::uint8_t> content;
    std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> index;
    std::uint64_t start_time = 0, end_time = 0, compressed_size = 0, uncompressed_size = 0;
  };
  /// Flush in three parts, so that only the cheap ones run under the caller's lock: Seal() takes
  /// the open chunk (empty when no message is in it); Compress() needs no writer and no lock;
  /// Append() writes it (its message indexes after it) and fflushes. Until the sealed chunk is
  /// appended, a chunk that reaches chunk_size is not closed by Write(): chunks stay in log-time
  /// order in the file. Throws std::runtime_error on a compression or write error.
  SealedChunk Seal();
  CompressedChunk Compress(SealedChunk&& sealed) const;
  void Append(CompressedChunk&& chunk);
  /// Asks the kernel to put what Flush() handed it on disk (fdatasync). Safe to call from another
  /// thread than the one writing, without the writer's lock: it touches the descriptor only.
  void Sync() const;
  /// Flush, then DataEnd, the summary and the footer. Throws std::runtime_error on a write error.
  void Close();

  std::uint64_t messages() const { return message_count_; }
  std::uint32_t chunks() const { return static_cast<std::uint32_t>(chunk_indexes_.size()); }

 private:
  struct Schema {
    std::uint16_t id;
    std::string name, encoding, data;
  };
  struct Channel {
    std::uint16_t id, schema_id;
    std::string topic, message_encoding;
    std::map<std::string, std::string> metadata;
  };
  struct MetadataIndex {
    std::uint64_t offset, length;
    std::string name;
  };
  struct AttachmentIndex {
    std::uint64_t offset, length, log_time, create_time, data_size;
    std::string name, media_type;
  };
  struct ChunkIndex {
    std::uint64_t start_time, end_time, offset, length;
    std::map<std::uint16_t, std::uint64_t> index_offsets;
    std::uint64_t index_length, compressed_size, uncompressed_size;
  };

  void WriteRecord(std::uint8_t opcode, const std::vector<std::uint8_t>& content,
                   bool data_section);
  void WriteBytes(const std::uint8_t* p, std::size_t n, bool data_section);
  void CloseChunk();
  SealedChunk TakeOpenChunk();
  void WriteChunk(CompressedChunk&& chunk);

  McapOptions o_;
  std::FILE* file_ = nullptr;
  bool closed_ = false;
  std::uint64_t offset_ = 0;    // bytes written so far
  std::uint32_t data_crc_ = 0;  // running CRC-32 of the data section
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  // The open chunk: its records (uncompressed) and, per channel, (log time, offset in records).
  std::vector<std::uint8_t> chunk_;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool sealed_out_ = false;  // a Seal()ed chunk is not Append()ed yet
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::uint64_t message_count_ = 0, first_time_ = 0, last_time_ = 0;
  std::map<std::uint16_t, std::uint64_t> channel_counts_;
  std::map<std::uint16_t, std::uint32_t> sequences_;
};

}  // namespace palm::record
