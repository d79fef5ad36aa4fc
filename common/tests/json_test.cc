// The one JSON writer: nesting, separators, escaping, and valid JSON for non-finite values.
#include "palm/common/json.h"

#include <gtest/gtest.h>

#include <limits>

namespace palm::core {
namespace {

TEST(JsonWriter, WritesNestedObjectsAndArraysWithSeparators) {
  JsonWriter j;
  j.BeginObject().Field("a", 1).Key("list").BeginArray();
  j.BeginObject().Field("x", 2.5).EndObject();
  j.BeginObject().Field("y", true).EndObject();
  j.EndArray().Field("s", "t").EndObject();
  EXPECT_EQ(j.str(), R"({"a":1,"list":[{"x":2.5},{"y":true}],"s":"t"})");
}

TEST(JsonWriter, EscapesStringsAndWritesNonFiniteNumbersAsNull) {
  JsonWriter j;
  j.BeginObject()
      .Field("name", std::string("a\"b\\c\nd\x01"))
      .Field("inf", std::numeric_limits<double>::infinity())
      .Field("nan", std::numeric_limits<double>::quiet_NaN())
      .Field("big", 4e302)
      .Field("neg", -7LL)
      .EndObject();
  EXPECT_EQ(j.str(), R"({"name":"a\"b\\c\nd\u0001","inf":null,"nan":null,"big":4e+302,"neg":-7})");
}

}  // namespace
}  // namespace palm::core
