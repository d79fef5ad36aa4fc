// Physical ranges of the per-cycle topics: in-range samples pass, absurd ones name their field.
#include "palm/policy/ranges.h"

#include <gtest/gtest.h>

#include <string>

namespace palm::core {
namespace {

TEST(Ranges, TypicalSamplesPassAndAbsurdOnesNameTheirField) {
  msg::FingerCommand c;
  c.force = {2.0, -1.5};
  c.target = {0.1, 0.05};
  c.mode = msg::FingerMode::kContact;
  EXPECT_EQ(FirstOutOfRange(c), nullptr);
  c.force[1] = 1e300;
  ASSERT_NE(FirstOutOfRange(c), nullptr);
  EXPECT_EQ(std::string(FirstOutOfRange(c)), "force");
  c.force[1] = 0;
  c.mode = static_cast<msg::FingerMode>(99);
  EXPECT_EQ(std::string(FirstOutOfRange(c)), "mode");

  msg::FingerActuation a;
  a.torque = {0.3, -0.2};
  EXPECT_EQ(FirstOutOfRange(a), nullptr);
  a.torque[0] = -1e300;
  EXPECT_EQ(std::string(FirstOutOfRange(a)), "torque");

  msg::ObjectState o;
  o.x = 0.1;
  o.theta = 1000.0;  // many turns: still a valid angle
  EXPECT_EQ(FirstOutOfRange(o), nullptr);
  o.y = 1e300;
  EXPECT_EQ(std::string(FirstOutOfRange(o)), "y");

  msg::WrenchCommand w;
  w.fx = 1.0;
  w.cost = 1e12;  // unbounded: a cost has no physical range
  EXPECT_EQ(FirstOutOfRange(w), nullptr);
  w.mz = 1e300;
  EXPECT_EQ(std::string(FirstOutOfRange(w)), "mz");
}

}  // namespace
}  // namespace palm::core
