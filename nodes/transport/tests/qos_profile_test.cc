#include "qos_profile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

namespace palm::transport::detail {
namespace {

const std::string kProfiles = std::string(PALM_TEST_DEPLOY_DIR) + "/dds/palm_qos.xml";

std::string WriteTemp(const std::string& text);

TEST(QosProfiles, ReadsPalmsProfiles) {
  const QosProfiles p = QosProfiles::Load(kProfiles);
  const EndpointQos& cycle = p.Reader("palm.cycle.reliable");
  EXPECT_TRUE(cycle.reliable);
  EXPECT_FALSE(cycle.transient_local);
  EXPECT_DOUBLE_EQ(cycle.deadline_s, 0.020);
  EXPECT_EQ(cycle.depth, 4);
  const EndpointQos& best = p.Writer("palm.cycle.best_effort");
  EXPECT_FALSE(best.reliable);
  EXPECT_EQ(best.depth, 1);
  const EndpointQos& descriptor = p.Writer("palm.descriptor");
  EXPECT_TRUE(descriptor.transient_local);
  EXPECT_TRUE(std::isinf(descriptor.deadline_s));
  EXPECT_DOUBLE_EQ(descriptor.liveliness_lease_s, 0.5);
  // Fast DDS's default of 10 instances would drop the samples of the 11th finger.
  EXPECT_EQ(cycle.max_instances, 64);
  EXPECT_GE(cycle.max_samples_per_instance, 4 * cycle.depth);  // room beyond the depth
  EXPECT_GE(cycle.max_samples, cycle.max_instances * cycle.max_samples_per_instance);
}

TEST(QosProfiles, TheHotStandbyProfilesAreExclusiveAndTheOthersShared) {
  const QosProfiles p = QosProfiles::Load(kProfiles);
  for (const char* base : {"palm.cycle.reliable", "palm.cycle.best_effort"}) {
    const std::string name = std::string(base) + ".exclusive";
    EXPECT_TRUE(p.Writer(name).exclusive) << name;
    EXPECT_TRUE(p.Reader(name).exclusive) << name;
    EXPECT_EQ(p.Writer(name).ownership_strength, 1) << name;
    // Only writing asserts a replica's liveliness, and its lease is the realtime deadline.
    EXPECT_TRUE(p.Writer(name).manual_by_topic) << name;
    EXPECT_DOUBLE_EQ(p.Writer(name).liveliness_lease_s, 0.05) << name;
    EXPECT_FALSE(p.Reader(name).manual_by_topic) << name;  // requests AUTOMATIC: any kind matches
    // Everything else as the shared profile's.
    EXPECT_EQ(p.Writer(name).reliable, p.Writer(base).reliable);
    EXPECT_EQ(p.Writer(name).depth, p.Writer(base).depth);
    EXPECT_EQ(p.Reader(name).deadline_s, p.Reader(base).deadline_s);
    EXPECT_FALSE(p.Writer(base).exclusive) << base;
    EXPECT_FALSE(p.Reader(base).exclusive) << base;
  }
  EXPECT_TRUE(p.Reader("palm.monitor.exclusive").exclusive);
  EXPECT_FALSE(p.Reader("palm.monitor").exclusive);
}

TEST(QosProfiles, RefusesAnOwnershipStrengthThatIsNotAnInteger) {
  const std::string file = WriteTemp(R"(<dds><profiles>
    <data_writer profile_name="w"><qos><ownershipStrength><value>2.5</value></ownershipStrength></qos></data_writer>
    </profiles></dds>)");
  EXPECT_THROW(QosProfiles::Load(file), std::runtime_error);
  std::remove(file.c_str());
}

TEST(QosProfiles, UnknownProfileIsNamed) {
  const QosProfiles p = QosProfiles::Load(kProfiles);
  try {
    p.Writer("palm.nope");
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("palm.nope"), std::string::npos);
  }
}

std::string WriteTemp(const std::string& text) {
  char name[] = "/tmp/palm_qos_test_XXXXXX";
  const int fd = mkstemp(name);
  EXPECT_GE(fd, 0);
  std::ofstream(name) << text;
  close(fd);
  return name;
}

TEST(QosProfiles, RefusesPoliciesItCannotApplyOnEveryVendor) {
  const std::string file = WriteTemp(R"(<dds><profiles>
    <data_writer profile_name="w"><qos><lifespan><duration><sec>1</sec></duration></lifespan></qos></data_writer>
    </profiles></dds>)");
  try {
    QosProfiles::Load(file);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("lifespan"), std::string::npos) << e.what();
  }
  std::remove(file.c_str());
}

TEST(QosProfiles, RefusesMalformedValues) {
  const std::string file = WriteTemp(R"(<dds><profiles>
    <data_reader profile_name="r"><qos><reliability><kind>SOMETIMES</kind></reliability></qos></data_reader>
    </profiles></dds>)");
  EXPECT_THROW(QosProfiles::Load(file), std::runtime_error);
  std::remove(file.c_str());
  EXPECT_THROW(QosProfiles::Load("/nonexistent/palm_qos.xml"), std::runtime_error);
}

}  // namespace
}  // namespace palm::transport::detail
