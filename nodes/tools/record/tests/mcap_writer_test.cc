// The MCAP writer, read back by an independent parser of the specification's records: magic at
// both ends, the header, schemas and channels before their messages, zstd chunks whose CRC and
// message indexes match their messages, the summary (statistics, chunk indexes) found through the
// summary offsets and the footer, the footer's CRC, and a file cut short that still yields every
// message of its complete chunks.
#include "palm/record/mcap_writer.h"

#include <gtest/gtest.h>
#include <zlib.h>
#include <zstd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "palm/cdr.h"

namespace palm::record {
namespace {

using Buf = std::vector<std::uint8_t>;

Buf ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Buf(std::istreambuf_iterator<char>(in), {});
}

// A cursor over little-endian fields.
struct Cursor {
  const std::uint8_t* p;
  std::size_t n, at = 0;
  template <class T>
  T Get() {
    if (at + sizeof(T) > n) throw std::out_of_range("field past the end");
    T v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i)
      v |= static_cast<T>(static_cast<T>(p[at + i]) << (8 * i));
    at += sizeof(T);
    return v;
  }
  std::string Str() {
    const auto len = Get<std::uint32_t>();
    if (at + len > n) throw std::out_of_range("string past the end");
    std::string s(reinterpret_cast<const char*>(p + at), len);
    at += len;
    return s;
  }
  bool done() const { return at >= n; }
};

struct RecordView {
  std::uint8_t op;
  std::uint64_t offset;  // of the opcode
  Buf content;
};

// The records of a byte range [from, to): stops at a record that does not fit (a cut file).
std::vector<RecordView> Records(const Buf& b, std::size_t from, std::size_t to) {
  std::vector<RecordView> out;
  std::size_t at = from;
  while (at + 9 <= to) {
    Cursor c{b.data() + at, to - at};
    const auto op = c.Get<std::uint8_t>();
    const auto len = c.Get<std::uint64_t>();
    if (at + 9 + len > to) break;
    out.push_back(
        {op, at,
         Buf(b.begin() + static_cast<long>(at + 9), b.begin() + static_cast<long>(at + 9 + len))});
    at += 9 + len;
  }
  return out;
}

struct Message {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time, publish_time;
  Buf data;
  std::uint64_t offset_in_chunk;
};

// Messages of a chunk record's content; checks its CRC and returns its message indexes' view.
std::vector<Message> ChunkMessages(const Buf& content) {
  Cursor c{content.data(), content.size()};
  c.Get<std::uint64_t>();
  c.Get<std::uint64_t>();
  const auto uncompressed_size = c.Get<std::uint64_t>();
  const auto crc = c.Get<std::uint32_t>();
  const std::string compression = c.Str();
  const auto records_len = c.Get<std::uint64_t>();
  Buf records(uncompressed_size);
  if (compression == "zstd") {
    const std::size_t n =
        ZSTD_decompress(records.data(), records.size(), content.data() + c.at, records_len);
    EXPECT_FALSE(ZSTD_isError(n));
    EXPECT_EQ(n, uncompressed_size);
  } else {
    EXPECT_EQ(compression, "");
    records.assign(content.begin() + static_cast<long>(c.at), content.end());
  }
  EXPECT_EQ(crc32(0, records.data(), static_cast<uInt>(records.size())), crc);
  std::vector<Message> out;
  for (const auto& r : Records(records, 0, records.size())) {
    EXPECT_EQ(r.op, 0x05);
    Cursor m{r.content.data(), r.content.size()};
    Message msg{};
    msg.channel = m.Get<std::uint16_t>();
    msg.sequence = m.Get<std::uint32_t>();
    msg.log_time = m.Get<std::uint64_t>();
    msg.publish_time = m.Get<std::uint64_t>();
    msg.data.assign(r.content.begin() + static_cast<long>(m.at), r.content.end());
    msg.offset_in_chunk = r.offset;
    out.push_back(std::move(msg));
  }
  return out;
}

class McapWriterTest : public ::testing::Test {
 protected:
  std::string path = (std::filesystem::temp_directory_path() /
                      ("palm_mcap_test_" + std::to_string(::getpid()) + ".mcap"))
                         .string();
  void TearDown() override { std::filesystem::remove(path); }
};

Buf Payload(int i) {
  msg::FingerCommand c;
  c.finger_id = static_cast<std::uint32_t>(i % 3);
  c.step = static_cast<std::uint64_t>(i);
  c.force = {0.5 * i, -1.0};
  return msg::EncodeCdr(c);
}

TEST_F(McapWriterTest, AWholeFileReadsBackWithItsIndexSummaryAndCrcs) {
  McapOptions o;
  o.chunk_size = 4096;  // several chunks
  {
    McapWriter w(path, o);
    const auto s = w.AddSchema("palm::FingerCommand", "omgidl", "module palm { };");
    const auto a = w.AddChannel(s, "palm/finger/command", "cdr", {{"k", "v"}});
    const auto b = w.AddChannel(s, "palm/other", "cdr");
    for (int i = 0; i < 500; ++i) {
      const Buf p = Payload(i);
      w.Write(i % 2 == 0 ? a : b, 1000 + static_cast<std::uint64_t>(i), 7, p);
    }
    w.Close();
    EXPECT_EQ(w.messages(), 500u);
    EXPECT_GT(w.chunks(), 2u);
  }
  const Buf f = ReadAll(path);
  const std::uint8_t magic[] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
  ASSERT_GT(f.size(), 16u);
  ASSERT_EQ(std::memcmp(f.data(), magic, 8), 0);
  ASSERT_EQ(std::memcmp(f.data() + f.size() - 8, magic, 8), 0);

  const auto all = Records(f, 8, f.size() - 8);
  ASSERT_GE(all.size(), 5u);
  EXPECT_EQ(all.front().op, 0x01);  // header
  ASSERT_EQ(all.back().op, 0x02);   // footer
  Cursor footer{all.back().content.data(), all.back().content.size()};
  const auto summary_start = footer.Get<std::uint64_t>();
  const auto summary_offset_start = footer.Get<std::uint64_t>();
  const auto summary_crc = footer.Get<std::uint32_t>();
  // The CRC covers the summary sections and the footer up to the CRC field.
  const std::size_t crc_end = all.back().offset + 9 + 16;
  EXPECT_EQ(crc32(0, f.data() + summary_start, static_cast<uInt>(crc_end - summary_start)),
            summary_crc);

  // Data section: channels before messages, every message back in order, indexes exact.
  std::map<std::uint16_t, std::string> channels;
  std::vector<Message> messages;
  std::vector<std::uint64_t> chunk_offsets;
  for (const auto& r : all) {
    if (r.offset >= summary_start) break;
    if (r.op == 0x04) {
      Cursor c{r.content.data(), r.content.size()};
      const auto id = c.Get<std::uint16_t>();
      EXPECT_EQ(c.Get<std::uint16_t>(), 1);  // schema id
      channels[id] = c.Str();
      EXPECT_EQ(c.Str(), "cdr");
    }
    if (r.op == 0x06) {
      chunk_offsets.push_back(r.offset);
      auto m = ChunkMessages(r.content);
      for (const auto& x : m)
        EXPECT_TRUE(channels.count(x.channel)) << "message before its channel";
      messages.insert(messages.end(), m.begin(), m.end());
    }
    if (r.op == 0x07) {  // message index of the chunk before: each entry points at its message
      Cursor c{r.content.data(), r.content.size()};
      const auto channel = c.Get<std::uint16_t>();
      const auto len = c.Get<std::uint32_t>();
      EXPECT_EQ(len % 16, 0u);
      const auto& chunk = *std::find_if(all.rbegin(), all.rend(), [&](const RecordView& v) {
        return v.op == 0x06 && v.offset < r.offset;
      });
      const auto in_chunk = ChunkMessages(chunk.content);
      for (std::uint32_t i = 0; i < len / 16; ++i) {
        const auto time = c.Get<std::uint64_t>();
        const auto at = c.Get<std::uint64_t>();
        const auto it = std::find_if(in_chunk.begin(), in_chunk.end(),
                                     [&](const Message& m) { return m.offset_in_chunk == at; });
        ASSERT_NE(it, in_chunk.end());
        EXPECT_EQ(it->channel, channel);
        EXPECT_EQ(it->log_time, time);
      }
    }
  }
  EXPECT_EQ(channels.size(), 2u);
  EXPECT_EQ(channels[0], "palm/finger/command");
  ASSERT_EQ(messages.size(), 500u);
  for (int i = 0; i < 500; ++i) {
    EXPECT_EQ(messages[static_cast<std::size_t>(i)].data, Payload(i));
    EXPECT_EQ(messages[static_cast<std::size_t>(i)].log_time, 1000u + static_cast<unsigned>(i));
    EXPECT_EQ(messages[static_cast<std::size_t>(i)].sequence, static_cast<unsigned>(i / 2));
  }

  // Summary: statistics and one chunk index per chunk, found through the summary offsets.
  std::map<std::uint8_t, std::pair<std::uint64_t, std::uint64_t>> groups;
  for (const auto& r : Records(f, summary_offset_start, all.back().offset)) {
    ASSERT_EQ(r.op, 0x0E);
    Cursor c{r.content.data(), r.content.size()};
    const auto op = c.Get<std::uint8_t>();
    const auto start = c.Get<std::uint64_t>();
    groups[op] = {start, c.Get<std::uint64_t>()};
  }
  ASSERT_TRUE(groups.count(0x0B));
  ASSERT_TRUE(groups.count(0x08));
  const auto stats = Records(f, groups[0x0B].first, groups[0x0B].first + groups[0x0B].second);
  ASSERT_EQ(stats.size(), 1u);
  Cursor s{stats[0].content.data(), stats[0].content.size()};
  EXPECT_EQ(s.Get<std::uint64_t>(), 500u);  // messages
  EXPECT_EQ(s.Get<std::uint16_t>(), 1u);    // schemas
  EXPECT_EQ(s.Get<std::uint32_t>(), 2u);    // channels
  s.Get<std::uint32_t>();
  s.Get<std::uint32_t>();
  EXPECT_EQ(s.Get<std::uint32_t>(), chunk_offsets.size());
  EXPECT_EQ(s.Get<std::uint64_t>(), 1000u);
  EXPECT_EQ(s.Get<std::uint64_t>(), 1499u);
  const auto indexes = Records(f, groups[0x08].first, groups[0x08].first + groups[0x08].second);
  ASSERT_EQ(indexes.size(), chunk_offsets.size());
  for (std::size_t i = 0; i < indexes.size(); ++i) {
    Cursor c{indexes[i].content.data(), indexes[i].content.size()};
    c.Get<std::uint64_t>();
    c.Get<std::uint64_t>();
    EXPECT_EQ(c.Get<std::uint64_t>(), chunk_offsets[i]);
  }
}

TEST_F(McapWriterTest, AFileCutShortKeepsEveryMessageOfItsCompleteChunks) {
  McapOptions o;
  o.chunk_size = 1 << 20;
  std::size_t flushed_size = 0;
  {
    McapWriter w(path, o);
    const auto s = w.AddSchema("palm::FingerCommand", "omgidl", "module palm { };");
    const auto c = w.AddChannel(s, "palm/finger/command", "cdr");
    for (int i = 0; i < 100; ++i) w.Write(c, static_cast<std::uint64_t>(i), 0, Payload(i));
    w.Flush();  // what a recorder does every half second
    flushed_size = std::filesystem::file_size(path);
    for (int i = 100; i < 150; ++i) w.Write(c, static_cast<std::uint64_t>(i), 0, Payload(i));
    w.Close();
  }
  // The file as a SIGKILL after the flush left it, and cut anywhere in the next chunk.
  const Buf whole = ReadAll(path);
  for (std::size_t cut : {flushed_size, flushed_size + 20, whole.size() - 40}) {
    const Buf f(whole.begin(), whole.begin() + static_cast<long>(cut));
    std::vector<Message> got;
    for (const auto& r : Records(f, 8, f.size())) {
      if (r.op == 0x06) {
        const auto m = ChunkMessages(r.content);
        got.insert(got.end(), m.begin(), m.end());
      }
    }
    const std::size_t expected = cut < whole.size() - 100 ? 100 : 150;
    ASSERT_EQ(got.size(), expected) << "cut at " << cut << " of " << whole.size();
    for (std::size_t i = 0; i < got.size(); ++i)
      EXPECT_EQ(got[i].data, Payload(static_cast<int>(i)));
  }
}

// A recorder's flush: the open chunk sealed under its lock, compressed outside it while messages
// keep coming (into the next chunk, which does not close by size meanwhile), then appended. The
// file holds every message once, its chunks in log-time order, each chunk's index right.
TEST_F(McapWriterTest, AChunkSealedAndCompressedOutsideTheLockKeepsEveryMessageInOrder) {
  McapOptions o;
  o.chunk_size = 2000;  // about 20 messages: Write() would close a chunk by size meanwhile
  {
    McapWriter w(path, o);
    const auto s = w.AddSchema("palm::FingerCommand", "omgidl", "module palm { };");
    const auto c = w.AddChannel(s, "palm/finger/command", "cdr");
    for (int i = 0; i < 5; ++i) w.Write(c, static_cast<std::uint64_t>(i), 0, Payload(i));
    auto sealed = w.Seal();
    ASSERT_FALSE(sealed.empty());
    // While the sealed chunk is out, the messages fill the open chunk past chunk_size.
    for (int i = 5; i < 40; ++i) w.Write(c, static_cast<std::uint64_t>(i), 0, Payload(i));
    EXPECT_EQ(w.chunks(), 0u) << "a chunk closed before the sealed one was appended";
    w.Append(w.Compress(std::move(sealed)));
    EXPECT_EQ(w.chunks(), 1u);
    EXPECT_TRUE(w.Compress(McapWriter::SealedChunk{}).content.empty());  // nothing to write
    w.Flush();  // the 35 messages since: the second chunk
    EXPECT_EQ(w.chunks(), 2u);
    w.Close();
  }
  const Buf f = ReadAll(path);
  std::vector<Message> got;
  std::vector<std::uint64_t> chunk_starts;
  for (const auto& r : Records(f, 8, f.size())) {
    if (r.op != 0x06) continue;
    Cursor c{r.content.data(), r.content.size()};
    chunk_starts.push_back(c.Get<std::uint64_t>());
    const auto m = ChunkMessages(r.content);
    got.insert(got.end(), m.begin(), m.end());
  }
  ASSERT_EQ(got.size(), 40u);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].log_time, i);
    EXPECT_EQ(got[i].data, Payload(static_cast<int>(i)));
  }
  EXPECT_EQ(chunk_starts, (std::vector<std::uint64_t>{0, 5}));
}

TEST_F(McapWriterTest, UnknownSchemaOrChannelIsRefused) {
  McapWriter w(path, McapOptions{});
  EXPECT_THROW(w.AddChannel(1, "t", "cdr"), std::invalid_argument);
  const auto s = w.AddSchema("palm::ObjectState", "omgidl", "");
  EXPECT_EQ(s, 1);
  EXPECT_THROW(w.Write(0, 0, 0, Buf{}), std::invalid_argument);
  EXPECT_EQ(w.AddChannel(s, "t", "cdr"), 0);
  EXPECT_NO_THROW(w.Write(0, 0, 0, Buf{1, 2}));
  EXPECT_THROW(McapWriter("/nonexistent-dir/x.mcap", McapOptions{}), std::runtime_error);
}

TEST(Cdr, EncodesAlignmentStringsAndEnumsAsXcdr1LittleEndian) {
  msg::NodeDiagnostics d;
  d.node = "ab";  // uint32 length 3, 'a' 'b' NUL, then padding to 8 for step
  d.step = 0x0102030405060708ull;
  const auto b = msg::EncodeCdr(d);
  ASSERT_GE(b.size(), 4u + 8 + 8);
  EXPECT_EQ(b[0], 0x00);
  EXPECT_EQ(b[1], 0x01);  // CDR_LE
  EXPECT_EQ(b[4], 3);     // length with the NUL
  EXPECT_EQ(b[8], 'a');
  EXPECT_EQ(b[10], 0);
  EXPECT_EQ(b[11], 0);  // padding: step starts at body offset 8
  EXPECT_EQ(b[12], 0x08);
  EXPECT_EQ(b[19], 0x01);
  msg::FingerState st;
  st.finger_id = 2;
  st.mode = msg::FingerMode::kHold;
  st.in_contact = true;
  const auto s = msg::EncodeCdr(st);
  EXPECT_EQ(s[4], 2);                  // finger_id
  EXPECT_EQ(s[4 + 4 + 4 + 8 + 8], 7);  // step at 8 (after 4 of padding), stamp at 16, mode at 24
}

}  // namespace
}  // namespace palm::record
