#include "qos_profile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

namespace palm::transport::detail {
namespace {

const std::string kProfiles = std::string(PALM_TEST_DEPLOY_DIR) + "/dds/palm_qos.xml";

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
    <data_writer profile_name="w"><qos><ownership><kind>EXCLUSIVE</kind></ownership></qos></data_writer>
    </profiles></dds>)");
  try {
    QosProfiles::Load(file);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("ownership"), std::string::npos) << e.what();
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
