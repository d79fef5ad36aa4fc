#include "palm/foxglove/protocol.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace palm::foxglove {
namespace {

TEST(FoxgloveProtocol, ParsesSubscribeAndUnsubscribe) {
  const auto s = ParseClientRequest(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"channelId":10,"id":7}]})");
  ASSERT_EQ(s.op, ClientRequest::Op::kSubscribe);
  ASSERT_EQ(s.subscribe.size(), 2u);
  EXPECT_EQ(s.subscribe[0], (std::pair<std::uint32_t, std::uint32_t>{0, 3}));
  EXPECT_EQ(s.subscribe[1], (std::pair<std::uint32_t, std::uint32_t>{7, 10}));
  const auto u = ParseClientRequest(" {\"op\" : \"unsubscribe\", \"subscriptionIds\": [7, 0]} ");
  ASSERT_EQ(u.op, ClientRequest::Op::kUnsubscribe);
  EXPECT_EQ(u.unsubscribe, (std::vector<std::uint32_t>{7, 0}));
  const auto other =
      ParseClientRequest(R"({"op":"getParameters","parameterNames":[],"id":"a\"b"})");
  EXPECT_EQ(other.op, ClientRequest::Op::kOther);
  EXPECT_EQ(other.op_name, "getParameters");
}

TEST(FoxgloveProtocol, RefusesMalformedRequestsWithAReason) {
  auto reason = [](const std::string& text) {
    try {
      ParseClientRequest(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(reason("{").find("not JSON"), std::string::npos);
  EXPECT_NE(reason("").find("not JSON"), std::string::npos);
  EXPECT_NE(reason(R"({"op":"subscribe"} x)").find("text after the value"), std::string::npos);
  EXPECT_NE(reason("[1,2]").find("JSON object"), std::string::npos);
  EXPECT_NE(reason(R"({"op":3})").find("\"op\""), std::string::npos);
  EXPECT_NE(reason(R"({"op":"subscribe","subscriptions":{}})").find("array"), std::string::npos);
  EXPECT_NE(
      reason(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})").find("[0, 2^32)"),
      std::string::npos);
  EXPECT_NE(
      reason(R"({"op":"subscribe","subscriptions":[{"id":1.5,"channelId":1}]})").find("integer"),
      std::string::npos);
  EXPECT_NE(reason(R"({"op":"unsubscribe","subscriptionIds":[4294967296]})").find("[0, 2^32)"),
            std::string::npos);
  EXPECT_NE(reason(std::string(100, '[') + std::string(100, ']')).find("deeper"),
            std::string::npos);
  EXPECT_NE(reason("{\"op\":\"a\x01\"}").find("control character"), std::string::npos);
  EXPECT_NE(reason(R"({"op":"subscribe","subscriptions":[{"id":1e999,"channelId":1}]})")
                .find("bad number"),
            std::string::npos);
}

TEST(FoxgloveProtocol, SubscriptionsRefuseUnknownIds) {
  Subscriptions subs;
  const std::set<std::uint32_t> channels{1, 2};
  auto errors = subs.Apply(
      ParseClientRequest(
          R"({"op":"subscribe","subscriptions":[{"id":5,"channelId":1},{"id":6,"channelId":9}]})"),
      channels);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("no channel 9"), std::string::npos);
  EXPECT_EQ(subs.Of(1), (std::vector<std::uint32_t>{5}));
  errors = subs.Apply(
      ParseClientRequest(R"({"op":"subscribe","subscriptions":[{"id":5,"channelId":2}]})"),
      channels);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("already in use"), std::string::npos);
  errors =
      subs.Apply(ParseClientRequest(R"({"op":"unsubscribe","subscriptionIds":[5,8]})"), channels);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_NE(errors[0].find("no subscription 8"), std::string::npos);
  EXPECT_TRUE(subs.Of(1).empty());
  EXPECT_EQ(subs.size(), 0u);
}

TEST(FoxgloveProtocol, MessageDataFrameIsLittleEndian) {
  const std::uint8_t payload[] = {0xaa, 0xbb};
  const auto f = MessageDataFrame(0x01020304, 0x1122334455667788ull, payload, 2);
  const std::vector<std::uint8_t> want{0x01, 0x04, 0x03, 0x02, 0x01, 0x88, 0x77, 0x66,
                                       0x55, 0x44, 0x33, 0x22, 0x11, 0xaa, 0xbb};
  EXPECT_EQ(f, want);
}

TEST(FoxgloveProtocol, ServerMessagesNameTheirFields) {
  EXPECT_EQ(StatusJson(StatusLevel::kError, "no \"x\""),
            R"({"op":"status","level":2,"message":"no \"x\""})");
  const std::string a = AdvertiseJson(
      {{3, "palm/object/state", "cdr", "palm::ObjectState", "module palm {};", "omgidl"}});
  EXPECT_EQ(
      a,
      R"({"op":"advertise","channels":[{"id":3,"topic":"palm/object/state","encoding":"cdr",)"
      R"("schemaName":"palm::ObjectState","schema":"module palm {};","schemaEncoding":"omgidl"}]})");
  EXPECT_NE(ServerInfoJson("n", "s").find(R"("op":"serverInfo","name":"n","capabilities":[])"),
            std::string::npos);
}

TEST(FoxgloveProtocol, TimeFrameAndCapabilities) {
  const std::vector<std::uint8_t> want{0x02, 0x88, 0x77, 0x66, 0x55, 0x44, 0x33, 0x22, 0x11};
  EXPECT_EQ(TimeFrame(0x1122334455667788ull), want);
  EXPECT_NE(
      ServerInfoJson("n", "s", {"time"}, {{"period_s", "0.005"}})
          .find(
              R"("capabilities":["time"],"supportedEncodings":[],"metadata":{"period_s":"0.005"})"),
      std::string::npos);
}

TEST(FoxgloveProtocol, LatchedKeepsTheNewestOfEachInstanceUntilItEnds) {
  Latched l;
  const std::uint8_t a[] = {1}, b[] = {2, 2}, c[] = {3};
  l.Put(4, "1", 10, a, 1);
  l.Put(4, "2", 20, c, 1);
  l.Put(4, "1", 30, b, 2);  // finger 1 again: replaces its first
  l.Put(5, "palm_world", 40, a, 1);
  ASSERT_EQ(l.size(), 3u);
  auto of4 = l.Of(4);
  ASSERT_EQ(of4.size(), 2u);
  EXPECT_EQ(of4[0]->time_ns, 30u);
  EXPECT_EQ(of4[0]->data, (std::vector<std::uint8_t>{2, 2}));
  EXPECT_EQ(of4[1]->time_ns, 20u);
  l.Erase(4, "1");
  l.Erase(4, "9");  // an instance never seen: nothing
  of4 = l.Of(4);
  ASSERT_EQ(of4.size(), 1u);
  EXPECT_EQ(of4[0]->data, (std::vector<std::uint8_t>{3}));
  EXPECT_TRUE(l.Of(7).empty());
  EXPECT_EQ(l.Of(5).size(), 1u);
}

}  // namespace
}  // namespace palm::foxglove
