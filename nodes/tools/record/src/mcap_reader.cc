#include "palm/record/mcap_reader.h"

#include <zlib.h>
#include <zstd.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace palm::record {
namespace {

constexpr std::uint8_t kMagic[] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

struct Malformed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Little-endian fields of one record's content, bounds-checked.
class Fields {
 public:
  Fields(const std::uint8_t* p, std::size_t n) : p_(p), n_(n) {}
  template <class T>
  T Get() {
    Need(sizeof(T));
    T v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i)
      v |= static_cast<T>(static_cast<T>(p_[at_ + i]) << (8 * i));
    at_ += sizeof(T);
    return v;
  }
  std::string Str() {
    const auto len = Get<std::uint32_t>();
    Need(len);
    std::string s(reinterpret_cast<const char*>(p_ + at_), len);
    at_ += len;
    return s;
  }
  const std::uint8_t* here() const { return p_ + at_; }
  std::size_t left() const { return n_ - at_; }
  void Skip(std::size_t k) {
    Need(k);
    at_ += k;
  }

 private:
  void Need(std::size_t k) const {
    if (k > n_ - at_) throw Malformed("a field runs past the end of its record");
  }
  const std::uint8_t* p_;
  std::size_t n_, at_ = 0;
};

class Reader {
 public:
  using OnMessage = std::function<void(const McapMessage&, const McapChannel&, const McapSchema&)>;
  explicit Reader(const OnMessage& on) : on_(on) {}

  // The records of [p, p + n): returns false when the last one is cut short.
  bool Records(const std::uint8_t* p, std::size_t n, bool in_chunk, McapReadResult& r) {
    std::size_t at = 0;
    while (at < n) {
      if (n - at < 9) return false;
      Fields head(p + at, 9);
      const auto op = head.Get<std::uint8_t>();
      const auto len = head.Get<std::uint64_t>();
      if (len > n - at - 9) return false;
      Fields f(p + at + 9, static_cast<std::size_t>(len));
      if (op == 0x02 && !in_chunk) {  // footer
        footer_ = true;
        return true;
      }
      Record(op, f, r);
      at += 9 + static_cast<std::size_t>(len);
    }
    return true;
  }
  bool footer() const { return footer_; }

 private:
  void Record(std::uint8_t op, Fields& f, McapReadResult& r) {
    if (op == 0x03) {
      McapSchema s;
      s.id = f.Get<std::uint16_t>();
      s.name = f.Str();
      s.encoding = f.Str();
      s.data = f.Str();
      schemas_[s.id] = s;
    } else if (op == 0x04) {
      McapChannel c;
      c.id = f.Get<std::uint16_t>();
      c.schema_id = f.Get<std::uint16_t>();
      c.topic = f.Str();
      c.message_encoding = f.Str();
      channels_[c.id] = c;
    } else if (op == 0x05) {
      McapMessage m;
      m.channel_id = f.Get<std::uint16_t>();
      m.sequence = f.Get<std::uint32_t>();
      m.log_time = f.Get<std::uint64_t>();
      m.publish_time = f.Get<std::uint64_t>();
      m.data.assign(f.here(), f.here() + f.left());
      auto c = channels_.find(m.channel_id);
      if (c == channels_.end()) throw Malformed("a message of an unknown channel");
      static const McapSchema kNone;
      auto s = schemas_.find(c->second.schema_id);
      ++r.messages;
      on_(m, c->second, s == schemas_.end() ? kNone : s->second);
    } else if (op == 0x06) {
      f.Get<std::uint64_t>();
      f.Get<std::uint64_t>();
      const auto size = f.Get<std::uint64_t>();
      const auto crc = f.Get<std::uint32_t>();
      const std::string compression = f.Str();
      const auto stored = f.Get<std::uint64_t>();
      if (stored != f.left()) throw Malformed("a chunk's records do not fill it");
      std::vector<std::uint8_t> records;
      if (compression == "zstd") {
        if (size > (std::uint64_t{1} << 32)) throw Malformed("a chunk of over 4 GiB");
        records.resize(static_cast<std::size_t>(size));
        const std::size_t got = ZSTD_decompress(records.data(), records.size(), f.here(), f.left());
        if (ZSTD_isError(got) || got != size) throw Malformed("a zstd chunk does not decompress");
      } else if (compression.empty()) {
        records.assign(f.here(), f.here() + f.left());
      } else {
        throw Malformed("a chunk compressed with '" + compression + "' (zstd or none are read)");
      }
      if (crc != 0 && crc32(0, records.data(), static_cast<uInt>(records.size())) != crc) {
        throw Malformed("a chunk's CRC does not match its records");
      }
      if (!Records(records.data(), records.size(), /*in_chunk=*/true, r)) {
        throw Malformed("a chunk's last record is cut short");
      }
    } else if (op == 0x0C) {
      McapMetadata m;
      m.name = f.Str();
      const auto len = f.Get<std::uint32_t>();
      if (len > f.left()) throw Malformed("a metadata map runs past its record");
      Fields map(f.here(), len);
      while (map.left() > 0) {
        std::string k = map.Str();
        m.entries[k] = map.Str();
      }
      r.metadata.push_back(std::move(m));
    } else if (op == 0x09) {
      const std::uint8_t* start = f.here();
      McapAttachment a;
      a.log_time = f.Get<std::uint64_t>();
      a.create_time = f.Get<std::uint64_t>();
      a.name = f.Str();
      a.media_type = f.Str();
      const auto size = f.Get<std::uint64_t>();
      if (size > f.left()) throw Malformed("an attachment's data runs past its record");
      a.data.assign(reinterpret_cast<const char*>(f.here()), static_cast<std::size_t>(size));
      f.Skip(static_cast<std::size_t>(size));
      const auto covered = static_cast<uInt>(f.here() - start);
      const auto crc = f.Get<std::uint32_t>();
      if (crc != 0 && crc32(0, start, covered) != crc)
        throw Malformed("an attachment's CRC does not match");
      r.attachments.push_back(std::move(a));
    }
    // Message indexes, chunk indexes, statistics, the summary's indexes: not needed to replay.
  }

  const OnMessage& on_;
  std::map<std::uint16_t, McapSchema> schemas_;
  std::map<std::uint16_t, McapChannel> channels_;
  bool footer_ = false;
};

}  // namespace

McapReadResult ReadMcap(const std::string& path, const Reader::OnMessage& on_message) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read '" + path + "'");
  const std::vector<std::uint8_t> b(std::istreambuf_iterator<char>(in), {});
  if (b.size() < 8 || std::memcmp(b.data(), kMagic, 8) != 0) {
    throw std::runtime_error("'" + path + "' is not an MCAP file (no magic)");
  }
  McapReadResult r;
  Reader reader(on_message);
  try {
    reader.Records(b.data() + 8, b.size() - 8, /*in_chunk=*/false, r);
    r.complete =
        reader.footer() && b.size() >= 16 && std::memcmp(b.data() + b.size() - 8, kMagic, 8) == 0;
  } catch (const Malformed& e) {
    r.error = e.what();
  }
  return r;
}

}  // namespace palm::record
