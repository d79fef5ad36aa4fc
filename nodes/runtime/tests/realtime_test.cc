// --cpus: the CPU lists a node accepts, the "auto" placement along the cycle, and the binding
// itself (this test process bound to one CPU it is allowed, then given back its mask).

#include "palm/runtime/realtime.h"

#include <gtest/gtest.h>
#include <sched.h>

#include <stdexcept>

namespace palm::node {
namespace {

TEST(Cpus, ListsAndRangesAreParsed) {
  EXPECT_TRUE(ParseCpus("", "palm_world", 2).empty());
  EXPECT_EQ(ParseCpus("1", "palm_world", 2), (std::vector<int>{1}));
  EXPECT_EQ(ParseCpus("0,2", "palm_world", 4), (std::vector<int>{0, 2}));
  EXPECT_EQ(ParseCpus("1-3,5", "palm_world", 8), (std::vector<int>{1, 2, 3, 5}));
}

TEST(Cpus, MalformedListsAreRefusedNamingTheFlag) {
  for (const char* bad : {"x", "1,", ",1", "3-1", "-1", "1--2", "99999", "1024", "auto1", " 1"}) {
    try {
      ParseCpus(bad, "palm_world", 2);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--cpus"), std::string::npos) << e.what();
    }
  }
}

TEST(Cpus, AutoPlacesTheWorldAwayFromTheCoordinatorAndSpreadsTheFingers) {
  EXPECT_EQ(AutoCpu("palm_world", 2), 0);
  EXPECT_EQ(AutoCpu("palm_coordinator", 2), 1);
  EXPECT_EQ(AutoCpu("palm_planner", 4), 3);
  EXPECT_EQ(AutoCpu("palm_finger_0", 2), 0);
  EXPECT_EQ(AutoCpu("palm_finger_7", 2), 1);
  EXPECT_EQ(AutoCpu("palm_finger_6", 4), 2);
  EXPECT_EQ(AutoCpu("palm_finger_x", 4), 0);  // no id: CPU 0
  EXPECT_EQ(AutoCpu("palm_record", 2), 0);
  for (const char* n : {"palm_world", "palm_coordinator", "palm_finger_5"}) {
    EXPECT_EQ(AutoCpu(n, 1), 0) << n;
  }
  EXPECT_EQ(ParseCpus("auto", "palm_finger_3", 2), (std::vector<int>{1}));
}

TEST(Cpus, BindingIsAppliedAndReported) {
  cpu_set_t before;
  ASSERT_EQ(sched_getaffinity(0, sizeof before, &before), 0);
  int allowed = -1;
  for (int c = 0; c < CPU_SETSIZE && allowed < 0; ++c) {
    if (CPU_ISSET(c, &before)) allowed = c;
  }
  ASSERT_GE(allowed, 0);
  EXPECT_EQ(ApplyAffinity({allowed}), "bound to CPU " + std::to_string(allowed));
  cpu_set_t now;
  ASSERT_EQ(sched_getaffinity(0, sizeof now, &now), 0);
  EXPECT_EQ(CPU_COUNT(&now), 1);
  EXPECT_TRUE(CPU_ISSET(allowed, &now));
  EXPECT_EQ(ApplyAffinity({}), "");  // nothing asked: nothing changed
  // A CPU the machine does not have is refused and reported, and the mask stays.
  const std::string refused = ApplyAffinity({CPU_SETSIZE - 1});
  EXPECT_NE(refused.find("CPU affinity refused"), std::string::npos) << refused;
  ASSERT_EQ(sched_getaffinity(0, sizeof now, &now), 0);
  EXPECT_TRUE(CPU_ISSET(allowed, &now));
  ASSERT_EQ(sched_setaffinity(0, sizeof before, &before), 0);
}

}  // namespace
}  // namespace palm::node
