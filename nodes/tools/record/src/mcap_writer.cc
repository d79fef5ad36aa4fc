#include "palm/record/mcap_writer.h"

#include <unistd.h>
#include <zlib.h>
#include <zstd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace palm::record {
namespace {

constexpr std::uint8_t kMagic[] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

// Record opcodes of the MCAP specification.
enum Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Little-endian serialisation of a record's fields.
class Bytes {
 public:
  Bytes& U8(std::uint8_t v) {
    b_.push_back(v);
    return *this;
  }
  Bytes& U16(std::uint16_t v) { return Le(v); }
  Bytes& U32(std::uint32_t v) { return Le(v); }
  Bytes& U64(std::uint64_t v) { return Le(v); }
  Bytes& Str(const std::string& s) {
    U32(static_cast<std::uint32_t>(s.size()));
    b_.insert(b_.end(), s.begin(), s.end());
    return *this;
  }
  Bytes& Raw(const std::uint8_t* p, std::size_t n) {
    b_.insert(b_.end(), p, p + n);
    return *this;
  }
  /// A map or array field: its byte length (uint32) then the entries `fill` appends.
  template <class F>
  Bytes& Prefixed32(F fill) {
    Bytes inner;
    fill(inner);
    U32(static_cast<std::uint32_t>(inner.b_.size()));
    return Raw(inner.b_.data(), inner.b_.size());
  }
  const std::vector<std::uint8_t>& data() const { return b_; }
  std::vector<std::uint8_t>& data() { return b_; }

 private:
  template <class T>
  Bytes& Le(T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i)
      b_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    return *this;
  }
  std::vector<std::uint8_t> b_;
};

std::uint32_t Crc32(std::uint32_t crc, const std::uint8_t* p, std::size_t n) {
  return static_cast<std::uint32_t>(crc32(crc, p, static_cast<uInt>(n)));
}

std::vector<std::uint8_t> Record(std::uint8_t op, const std::vector<std::uint8_t>& content) {
  Bytes r;
  r.U8(op).U64(content.size()).Raw(content.data(), content.size());
  return std::move(r.data());
}

Bytes SchemaContent(std::uint16_t id, const std::string& name, const std::string& encoding,
                    const std::string& data) {
  Bytes b;
  b.U16(id).Str(name).Str(encoding).Str(data);  // data: uint32 length + bytes, as a string
  return b;
}

Bytes ChannelContent(std::uint16_t id, std::uint16_t schema_id, const std::string& topic,
                     const std::string& encoding, const std::map<std::string, std::string>& meta) {
  Bytes b;
  b.U16(id).U16(schema_id).Str(topic).Str(encoding).Prefixed32([&](Bytes& m) {
    for (const auto& [k, v] : meta) m.Str(k).Str(v);
  });
  return b;
}

}  // namespace

McapWriter::McapWriter(const std::string& path, const McapOptions& options) : o_(options) {
  if (o_.chunk_size == 0) throw std::invalid_argument("MCAP chunk size must be positive");
  file_ = std::fopen(path.c_str(), "wb");
  if (file_ == nullptr) {
    throw std::runtime_error("cannot write '" + path + "': " + std::strerror(errno));
  }
  WriteBytes(kMagic, sizeof kMagic, /*data_section=*/true);
  Bytes h;
  h.Str(o_.profile).Str(o_.library);
  WriteRecord(kHeader, h.data(), /*data_section=*/true);
}

McapWriter::~McapWriter() {
  try {
    Close();
  } catch (const std::exception&) {
    // Destruction cannot report; Close() called by the owner does.
  }
  if (file_ != nullptr) std::fclose(file_);
}

void McapWriter::WriteBytes(const std::uint8_t* p, std::size_t n, bool data_section) {
  if (n > 0 && std::fwrite(p, 1, n, file_) != n) {
    throw std::runtime_error(std::string("MCAP write failed: ") + std::strerror(errno));
  }
  offset_ += n;
  if (data_section) data_crc_ = Crc32(data_crc_, p, n);
}

void McapWriter::WriteRecord(std::uint8_t opcode, const std::vector<std::uint8_t>& content,
                             bool data_section) {
  const auto r = Record(opcode, content);
  WriteBytes(r.data(), r.size(), data_section);
}

std::uint16_t McapWriter::AddSchema(const std::string& name, const std::string& encoding,
                                    const std::string& data) {
  const auto id = static_cast<std::uint16_t>(schemas_.size() + 1);  // 0 means "no schema"
  schemas_.push_back({id, name, encoding, data});
  WriteRecord(kSchema, SchemaContent(id, name, encoding, data).data(), true);
  return id;
}

std::uint16_t McapWriter::AddChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding,
                                     const std::map<std::string, std::string>& metadata) {
  if (schema_id == 0 || schema_id > schemas_.size()) {
    throw std::invalid_argument("MCAP channel '" + topic + "': unknown schema " +
                                std::to_string(schema_id));
  }
  const auto id = static_cast<std::uint16_t>(channels_.size());
  channels_.push_back({id, schema_id, topic, message_encoding, metadata});
  WriteRecord(kChannel, ChannelContent(id, schema_id, topic, message_encoding, metadata).data(),
              true);
  return id;
}

void McapWriter::AddMetadata(const std::string& name,
                             const std::map<std::string, std::string>& entries) {
  if (closed_) throw std::logic_error("MCAP metadata after Close()");
  Bytes b;
  b.Str(name).Prefixed32([&](Bytes& m) {
    for (const auto& [k, v] : entries) m.Str(k).Str(v);
  });
  const std::uint64_t at = offset_;
  WriteRecord(kMetadata, b.data(), true);
  metadata_indexes_.push_back({at, offset_ - at, name});
}

void McapWriter::AddAttachment(const std::string& name, const std::string& media_type,
                               const std::string& data, std::uint64_t log_time_ns,
                               std::uint64_t create_time_ns) {
  if (closed_) throw std::logic_error("MCAP attachment after Close()");
  Bytes b;
  b.U64(log_time_ns).U64(create_time_ns).Str(name).Str(media_type).U64(data.size());
  b.Raw(reinterpret_cast<const std::uint8_t*>(data.data()), data.size());
  b.U32(Crc32(0, b.data().data(), b.data().size()));  // the CRC of every field before it
  const std::uint64_t at = offset_;
  WriteRecord(kAttachment, b.data(), true);
  attachment_indexes_.push_back(
      {at, offset_ - at, log_time_ns, create_time_ns, data.size(), name, media_type});
}

void McapWriter::Write(std::uint16_t channel_id, std::uint64_t log_time_ns,
                       std::uint64_t publish_time_ns, std::span<const std::uint8_t> data) {
  if (channel_id >= channels_.size()) {
    throw std::invalid_argument("MCAP message on unknown channel " + std::to_string(channel_id));
  }
  Bytes m;
  m.U16(channel_id).U32(sequences_[channel_id]++).U64(log_time_ns).U64(publish_time_ns);
  m.Raw(data.data(), data.size());
  if (chunk_index_.empty()) {
    chunk_start_ = chunk_end_ = log_time_ns;
  }
  chunk_start_ = std::min(chunk_start_, log_time_ns);
  chunk_end_ = std::max(chunk_end_, log_time_ns);
  chunk_index_[channel_id].push_back({log_time_ns, chunk_.size()});
  const auto r = Record(kMessage, m.data());
  chunk_.insert(chunk_.end(), r.begin(), r.end());
  if (message_count_ == 0) first_time_ = last_time_ = log_time_ns;
  first_time_ = std::min(first_time_, log_time_ns);
  last_time_ = std::max(last_time_, log_time_ns);
  ++message_count_;
  ++channel_counts_[channel_id];
  if (chunk_.size() >= o_.chunk_size && !sealed_out_) CloseChunk();
}

McapWriter::SealedChunk McapWriter::TakeOpenChunk() {
  SealedChunk s;
  s.records = std::move(chunk_);
  s.index = std::move(chunk_index_);
  s.start_time = chunk_start_;
  s.end_time = chunk_end_;
  chunk_.clear();
  chunk_index_.clear();
  return s;
}

McapWriter::SealedChunk McapWriter::Seal() {
  if (closed_ || chunk_index_.empty()) return {};
  sealed_out_ = true;
  return TakeOpenChunk();
}

McapWriter::CompressedChunk McapWriter::Compress(SealedChunk&& sealed) const {
  CompressedChunk out;
  out.index = std::move(sealed.index);
  out.start_time = sealed.start_time;
  out.end_time = sealed.end_time;
  out.uncompressed_size = sealed.records.size();
  if (out.index.empty()) return out;
  std::vector<std::uint8_t> compressed;
  std::string compression;
  if (o_.compression == Compression::kZstd) {
    compressed.resize(ZSTD_compressBound(sealed.records.size()));
    const std::size_t n = ZSTD_compress(compressed.data(), compressed.size(), sealed.records.data(),
                                        sealed.records.size(), o_.zstd_level);
    if (ZSTD_isError(n)) {
      throw std::runtime_error(std::string("zstd compression failed: ") + ZSTD_getErrorName(n));
    }
    compressed.resize(n);
    compression = "zstd";
  } else {
    compressed = sealed.records;
  }
  out.compressed_size = compressed.size();
  Bytes c;
  c.U64(out.start_time).U64(out.end_time).U64(sealed.records.size());
  c.U32(Crc32(0, sealed.records.data(), sealed.records.size())).Str(compression);
  c.U64(compressed.size()).Raw(compressed.data(), compressed.size());
  out.content = std::move(c.data());
  return out;
}

void McapWriter::Append(CompressedChunk&& chunk) {
  sealed_out_ = false;
  if (closed_) return;
  WriteChunk(std::move(chunk));
  if (std::fflush(file_) != 0) {
    throw std::runtime_error(std::string("MCAP flush failed: ") + std::strerror(errno));
  }
}

void McapWriter::WriteChunk(CompressedChunk&& chunk) {
  if (chunk.index.empty()) return;
  ChunkIndex ix{};
  ix.start_time = chunk.start_time;
  ix.end_time = chunk.end_time;
  ix.offset = offset_;
  WriteRecord(kChunk, chunk.content, true);
  ix.length = offset_ - ix.offset;
  ix.compressed_size = chunk.compressed_size;
  ix.uncompressed_size = chunk.uncompressed_size;
  const std::uint64_t index_start = offset_;
  for (const auto& [channel, entries] : chunk.index) {
    Bytes mi;
    mi.U16(channel).Prefixed32([&](Bytes& e) {
      for (const auto& [time, at] : entries) e.U64(time).U64(at);
    });
    ix.index_offsets[channel] = offset_;
    WriteRecord(kMessageIndex, mi.data(), true);
  }
  ix.index_length = offset_ - index_start;
  chunk_indexes_.push_back(std::move(ix));
}

void McapWriter::CloseChunk() {
  if (chunk_index_.empty()) return;
  WriteChunk(Compress(TakeOpenChunk()));
}

void McapWriter::Flush(bool sync) {
  if (closed_) return;
  CloseChunk();
  if (std::fflush(file_) != 0) {
    throw std::runtime_error(std::string("MCAP flush failed: ") + std::strerror(errno));
  }
  if (sync) (void)fdatasync(fileno(file_));
}

void McapWriter::Sync() const {
  if (file_ != nullptr) (void)fdatasync(fileno(file_));
}

void McapWriter::Close() {
  if (closed_ || file_ == nullptr) return;
  CloseChunk();
  closed_ = true;
  Bytes end;
  end.U32(0);  // data_section_crc: 0, "not available" (chunks carry their own CRC)
  WriteRecord(kDataEnd, end.data(), true);

  // The summary: one group per record kind, each listed in the summary offset section.
  const std::uint64_t summary_start = offset_;
  std::uint32_t crc = 0;
  struct Group {
    std::uint8_t op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto put = [&](std::uint8_t op, const std::vector<std::uint8_t>& content) {
    const auto r = Record(op, content);
    crc = Crc32(crc, r.data(), r.size());
    WriteBytes(r.data(), r.size(), false);
  };
  auto group = [&](std::uint8_t op, auto body) {
    const std::uint64_t start = offset_;
    body();
    if (offset_ > start) groups.push_back({op, start, offset_ - start});
  };
  group(kSchema, [&] {
    for (const auto& s : schemas_)
      put(kSchema, SchemaContent(s.id, s.name, s.encoding, s.data).data());
  });
  group(kChannel, [&] {
    for (const auto& c : channels_) {
      put(kChannel,
          ChannelContent(c.id, c.schema_id, c.topic, c.message_encoding, c.metadata).data());
    }
  });
  group(kStatistics, [&] {
    Bytes s;
    s.U64(message_count_).U16(static_cast<std::uint16_t>(schemas_.size()));
    s.U32(static_cast<std::uint32_t>(channels_.size()));
    s.U32(static_cast<std::uint32_t>(attachment_indexes_.size()));
    s.U32(static_cast<std::uint32_t>(metadata_indexes_.size()));
    s.U32(static_cast<std::uint32_t>(chunk_indexes_.size())).U64(first_time_).U64(last_time_);
    s.Prefixed32([&](Bytes& m) {
      for (const auto& [channel, n] : channel_counts_) m.U16(channel).U64(n);
    });
    put(kStatistics, s.data());
  });
  group(kChunkIndex, [&] {
    for (const auto& ix : chunk_indexes_) {
      Bytes b;
      b.U64(ix.start_time).U64(ix.end_time).U64(ix.offset).U64(ix.length);
      b.Prefixed32([&](Bytes& m) {
        for (const auto& [channel, at] : ix.index_offsets) m.U16(channel).U64(at);
      });
      b.U64(ix.index_length).Str(o_.compression == Compression::kZstd ? "zstd" : "");
      b.U64(ix.compressed_size).U64(ix.uncompressed_size);
      put(kChunkIndex, b.data());
    }
  });
  group(kMetadataIndex, [&] {
    for (const auto& ix : metadata_indexes_) {
      Bytes b;
      b.U64(ix.offset).U64(ix.length).Str(ix.name);
      put(kMetadataIndex, b.data());
    }
  });
  group(kAttachmentIndex, [&] {
    for (const auto& ix : attachment_indexes_) {
      Bytes b;
      b.U64(ix.offset).U64(ix.length).U64(ix.log_time).U64(ix.create_time).U64(ix.data_size);
      b.Str(ix.name).Str(ix.media_type);
      put(kAttachmentIndex, b.data());
    }
  });
  const std::uint64_t summary_offset_start = offset_;
  for (const auto& g : groups) {
    Bytes b;
    b.U8(g.op).U64(g.start).U64(g.length);
    put(kSummaryOffset, b.data());
  }
  // The footer's CRC covers the summary sections and the footer up to the CRC itself.
  Bytes f;
  f.U8(kFooter).U64(8 + 8 + 4).U64(summary_start).U64(summary_offset_start);
  crc = Crc32(crc, f.data().data(), f.data().size());
  f.U32(crc);
  WriteBytes(f.data().data(), f.data().size(), false);
  WriteBytes(kMagic, sizeof kMagic, false);
  if (std::fflush(file_) != 0) {
    throw std::runtime_error(std::string("MCAP flush failed: ") + std::strerror(errno));
  }
}

}  // namespace palm::record
