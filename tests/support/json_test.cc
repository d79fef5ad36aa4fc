#include "support/json.h"

#include <gtest/gtest.h>

namespace palm::testing {
namespace {

TEST(Json, ReadsNestedValuesByField) {
  const Json j = Json::Parse(
      R"( {"node":"palm_finger_0","counts":{"rejected":3,"write_failures":0},"p50":1.5e-4,)"
      R"("ok":true,"none":null,"ids":[0,1,2],"text":"a\"b\\c\u00e9"} )");
  EXPECT_EQ(j["node"].AsString(), "palm_finger_0");
  EXPECT_EQ(j["counts"]["rejected"].AsCount(), 3u);
  EXPECT_EQ(j["counts"]["write_failures"].AsCount(), 0u);
  EXPECT_DOUBLE_EQ(j["p50"].AsNumber(), 1.5e-4);
  EXPECT_TRUE(j["ok"].AsBool());
  EXPECT_TRUE(j["none"].is_null());
  ASSERT_EQ(j["ids"].size(), 3u);
  EXPECT_EQ(j["ids"][2].AsCount(), 2u);
  EXPECT_EQ(j["text"].AsString(), "a\"b\\c\xc3\xa9");
  EXPECT_FALSE(j.Has("missing"));
  EXPECT_THROW(j["missing"], std::out_of_range);
  EXPECT_THROW(j["p50"].AsCount(), std::invalid_argument);
}

TEST(Json, RefusesMalformedTextWithItsOffset) {
  for (const char* bad :
       {"", "{", "{\"a\":}", "[1,]", "{\"a\":1} x", "\"open", "tru", "-", "1.", "{a:1}"}) {
    EXPECT_THROW(Json::Parse(bad), std::invalid_argument) << bad;
  }
  try {
    Json::Parse("[1, 2, x]");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("offset 7"), std::string::npos) << e.what();
  }
}

TEST(Json, FindsTheLastObjectWithAMemberAmongLogLines) {
  const std::string log =
      "1.0 [palm_world] starting\n"
      "{\"palm_summary\":{\"dropped\":true}}\n"
      "{not json\n"
      "{\"palm_summary\":{\"dropped\":false}}\n"
      "{\"other\":1}\n";
  EXPECT_FALSE(Json::LastObjectWith(log, "palm_summary")["palm_summary"]["dropped"].AsBool());
  EXPECT_THROW(Json::LastObjectWith(log, "absent"), std::invalid_argument);
}

}  // namespace
}  // namespace palm::testing
