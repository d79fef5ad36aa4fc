// palm's MCAP reader on files of palm's writer: every message back in order with its channel and
// schema; a file cut short yields its complete chunks and says it is incomplete; a corrupted chunk
// is an error, not a crash. And palm's CDR decoder inverts its encoder for every message type.
#include "palm/record/mcap_reader.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <type_traits>
#include <vector>

#include "palm/cdr.h"
#include "palm/record/mcap_writer.h"
#include "palm/testing/distinct_message.h"

namespace palm::record {
namespace {

class McapReaderTest : public ::testing::Test {
 protected:
  std::string path = (std::filesystem::temp_directory_path() /
                      ("palm_mcap_reader_test_" + std::to_string(::getpid()) + ".mcap"))
                         .string();
  void TearDown() override { std::filesystem::remove(path); }

  // 300 states of fingers 0..2 in chunks of about 2 KiB; returns the size after the first flush.
  std::size_t WriteStates(int n) {
    McapOptions o;
    o.chunk_size = 2048;
    McapWriter w(path, o);
    const auto s = w.AddSchema("palm::FingerState", "omgidl", "module palm {};");
    const auto c = w.AddChannel(s, "palm/finger/state", "cdr");
    for (int i = 0; i < n; ++i)
      w.Write(c, static_cast<std::uint64_t>(i), 0, msg::EncodeCdr(State(i)));
    w.Close();
    return std::filesystem::file_size(path);
  }
  static msg::FingerState State(int i) {
    msg::FingerState st;
    st.finger_id = static_cast<std::uint32_t>(i % 3);
    st.step = static_cast<std::uint64_t>(i);
    st.mode = msg::FingerMode::kContact;
    st.position = {0.01 * i, -0.02};
    st.in_contact = i % 2 == 0;
    return st;
  }
};

TEST_F(McapReaderTest, MetadataAndAttachmentsComeBack) {
  {
    McapOptions o;
    o.chunk_size = 512;
    McapWriter w(path, o);
    const auto s = w.AddSchema("palm::FingerState", "omgidl", "module palm {};");
    const auto c = w.AddChannel(s, "palm/finger/state", "cdr");
    w.AddMetadata("palm", {{"palm_version", "0.1.0"}, {"scenario", "hold_4f"}});
    w.AddAttachment("hold_4f.yaml", "application/yaml", "name: hold_4f\n", 5, 6);
    for (int i = 0; i < 50; ++i)
      w.Write(c, static_cast<std::uint64_t>(i), 0, msg::EncodeCdr(State(i)));
    w.AddMetadata("palm.seen", {{"fingers", "0,1,2"}, {"nodes", ""}});
    w.Close();
  }
  const auto r = ReadMcap(path, [](const McapMessage&, const McapChannel&, const McapSchema&) {});
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.messages, 50u);
  ASSERT_EQ(r.metadata.size(), 2u);
  EXPECT_EQ(r.metadata[0].name, "palm");
  EXPECT_EQ(r.metadata[0].entries.at("scenario"), "hold_4f");
  EXPECT_EQ(r.metadata[1].name, "palm.seen");
  EXPECT_EQ(r.metadata[1].entries.at("fingers"), "0,1,2");
  EXPECT_EQ(r.metadata[1].entries.at("nodes"), "");
  ASSERT_EQ(r.attachments.size(), 1u);
  EXPECT_EQ(r.attachments[0].name, "hold_4f.yaml");
  EXPECT_EQ(r.attachments[0].media_type, "application/yaml");
  EXPECT_EQ(r.attachments[0].data, "name: hold_4f\n");
  EXPECT_EQ(r.attachments[0].log_time, 5u);
  EXPECT_EQ(r.attachments[0].create_time, 6u);
  // A byte of the attachment's data changed: its CRC no longer matches, an error, not a crash.
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  const auto at = bytes.find("name: hold_4f");
  ASSERT_NE(at, std::string::npos);
  bytes[at] = 'N';
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << bytes;
  }
  const auto bad = ReadMcap(path, [](const McapMessage&, const McapChannel&, const McapSchema&) {});
  EXPECT_NE(bad.error.find("attachment's CRC"), std::string::npos) << bad.error;
}

TEST_F(McapReaderTest, EveryMessageComesBackWithItsChannelAndSchema) {
  WriteStates(300);
  int i = 0;
  const auto r =
      ReadMcap(path, [&](const McapMessage& m, const McapChannel& c, const McapSchema& s) {
        EXPECT_EQ(c.topic, "palm/finger/state");
        EXPECT_EQ(s.name, "palm::FingerState");
        EXPECT_EQ(s.encoding, "omgidl");
        msg::FingerState st;
        ASSERT_TRUE(msg::DecodeCdr(m.data.data(), m.data.size(), &st));
        EXPECT_EQ(st, State(i));
        EXPECT_EQ(m.log_time, static_cast<std::uint64_t>(i));
        ++i;
      });
  EXPECT_TRUE(r.complete);
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.messages, 300u);
  EXPECT_EQ(i, 300);
}

TEST_F(McapReaderTest, ACutFileYieldsItsCompleteChunksAndACorruptChunkIsAnError) {
  const std::size_t size = WriteStates(300);
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes(std::istreambuf_iterator<char>(in), {});
  in.close();
  // Cut in the middle: fewer messages, in order, and not complete.
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<long>(size / 2));
  }
  std::uint64_t n = 0;
  auto r = ReadMcap(path, [&](const McapMessage& m, const McapChannel&, const McapSchema&) {
    EXPECT_EQ(m.log_time, n++);
  });
  EXPECT_FALSE(r.complete);
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_GT(r.messages, 0u);
  EXPECT_LT(r.messages, 300u);
  // One byte of the first chunk's compressed records flipped: its CRC or zstd says so.
  std::size_t at = 0;
  for (std::size_t i = 8; i + 9 <= bytes.size();) {  // record by record to the first chunk
    std::uint64_t len = 0;
    std::memcpy(&len, bytes.data() + i + 1, 8);
    if (static_cast<unsigned char>(bytes[i]) == 0x06) {
      // opcode and length, 3 times, size, CRC, compression "zstd", records length: its records
      at = i + 9 + 8 + 8 + 8 + 4 + 4 + 4 + 8 + 20;
      break;
    }
    i += 9 + static_cast<std::size_t>(len);
  }
  ASSERT_GT(at, 0u);
  bytes[at] = static_cast<char>(bytes[at] ^ 0x5a);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<long>(bytes.size()));
  }
  r = ReadMcap(path, [](const McapMessage&, const McapChannel&, const McapSchema&) {});
  EXPECT_FALSE(r.error.empty());
  EXPECT_THROW(ReadMcap("/nonexistent.mcap", [](auto&&...) {}), std::runtime_error);
}

using msg::testing::Distinct;

template <class M>
void RoundTrip() {
  for (int seed : {0, 5}) {
    const M m = Distinct<M>(seed);
    const auto b = msg::EncodeCdr(m);
    M back;
    ASSERT_TRUE(msg::DecodeCdr(b.data(), b.size(), &back)) << msg::TypeName<M>();
    EXPECT_EQ(back, m) << msg::TypeName<M>();
    M cut;
    EXPECT_FALSE(msg::DecodeCdr(b.data(), b.size() - 1, &cut))
        << msg::TypeName<M>() << " cut short";
  }
}

TEST(Cdr, DecodeInvertsEncodeForEveryTypeAndRefusesShortBuffers) {
#define PALM_ROUND_TRIP(T) RoundTrip<msg::T>();
  PALM_ALL_MESSAGES(PALM_ROUND_TRIP)
#undef PALM_ROUND_TRIP
  const std::uint8_t big_endian[] = {0x00, 0x00, 0x00, 0x00, 1, 2, 3, 4};
  msg::FingerActuation a;
  EXPECT_FALSE(msg::DecodeCdr(big_endian, sizeof big_endian, &a));
}

}  // namespace
}  // namespace palm::record
