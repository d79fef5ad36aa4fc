// The one command-line parser: whole values only, ranges before narrowing, clear errors.
#include "palm/common/flags.h"

#include <gtest/gtest.h>

#include <vector>

namespace palm::core {
namespace {

bool ParseArgs(Flags& f, std::vector<std::string> args) {
  std::vector<char*> argv;
  static std::string program = "tool";
  argv.push_back(program.data());
  for (auto& a : args) argv.push_back(a.data());
  return f.Parse(static_cast<int>(argv.size()), argv.data());
}

TEST(Flags, ValuesAreCheckedWholeAndInRange) {
  EXPECT_EQ(ParseInt("--n", "7"), 7);
  EXPECT_THROW(ParseInt("--n", "7abc"), std::invalid_argument);
  EXPECT_THROW(ParseInt("--n", ""), std::invalid_argument);
  EXPECT_THROW(ParseInt("--n", "99999999999999999999999"), std::invalid_argument);
  EXPECT_THROW(ParseCount("--domain", "99999999999", 0, 230), std::invalid_argument);
  EXPECT_THROW(ParseCount("--id", "4294967296", 0, 65535), std::invalid_argument);
  EXPECT_THROW(ParseCount("--steps", "-5", 1, 100), std::invalid_argument);
  EXPECT_EQ(ParseCount("--domain", "230", 0, 230), 230);
  EXPECT_DOUBLE_EQ(ParseDouble("--x", "2.5"), 2.5);
  EXPECT_THROW(ParseDouble("--x", "nan"), std::invalid_argument);
  EXPECT_THROW(ParseDouble("--x", "inf"), std::invalid_argument);
  EXPECT_THROW(ParseDouble("--x", "1e400"), std::invalid_argument);
  EXPECT_THROW(ParseDoubleIn("--t", "-1", 0.1, 10), std::invalid_argument);
  try {
    ParseCount("--domain", "999", 0, 230);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--domain"), std::string::npos) << e.what();
  }
}

TEST(Flags, ParsesValuesSwitchesAndRequiredFlags) {
  Flags f("tool", "a tool");
  std::string config;
  bool quiet = false;
  long n = 0;
  f.Add("--config", "FILE", "the file", [&](const std::string& v) { config = v; });
  f.Require("--config");
  f.AddSwitch("--quiet", "less output", [&] { quiet = true; });
  f.Add("--n", "N", "a count", [&](const std::string& v) { n = ParseCount("--n", v, 1, 9); });
  EXPECT_TRUE(ParseArgs(f, {"--config", "a.yaml", "--quiet", "--n", "3"}));
  EXPECT_EQ(config, "a.yaml");
  EXPECT_TRUE(quiet);
  EXPECT_EQ(n, 3);
  Flags g("tool", "a tool");
  g.Add("--config", "FILE", "the file", [](const std::string&) {});
  g.Require("--config");
  EXPECT_THROW(ParseArgs(g, {}), std::invalid_argument);
  EXPECT_THROW(ParseArgs(g, {"--config"}), std::invalid_argument) << "a missing value";
  EXPECT_THROW(ParseArgs(g, {"--config", "x", "--bogus", "1"}), std::invalid_argument);
  EXPECT_NE(f.Usage().find("--quiet\n"), std::string::npos);
}

}  // namespace
}  // namespace palm::core
