// Where a node finds palm's shared files, what it says when one is missing, and the peer lists of
// --network unicast.
#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "palm/transport/transport.h"

namespace palm::transport {
namespace {

class ShareDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (const char* v = std::getenv("PALM_SHARE_DIR")) saved_ = v;
    ::unsetenv("PALM_SHARE_DIR");
  }
  void TearDown() override {
    if (saved_.empty()) {
      ::unsetenv("PALM_SHARE_DIR");
    } else {
      ::setenv("PALM_SHARE_DIR", saved_.c_str(), 1);
    }
  }
  std::string saved_;
};

TEST_F(ShareDirTest, FlagThenEnvironmentThenTheExecutablesPrefix) {
  EXPECT_EQ(FindShareDir("/opt/x").path, "/opt/x");
  EXPECT_EQ(FindShareDir("/opt/x").from, "--share-dir");
  ::setenv("PALM_SHARE_DIR", "/srv/palm", 1);
  EXPECT_EQ(FindShareDir().path, "/srv/palm");
  EXPECT_EQ(FindShareDir().from, "$PALM_SHARE_DIR");
  EXPECT_EQ(FindShareDir("/opt/x").path, "/opt/x");  // the flag wins
  ::unsetenv("PALM_SHARE_DIR");
  // This test runs from the build tree (build/bin/): the build's share/palm.
  const ShareDir found = FindShareDir();
  EXPECT_EQ(found.from, "the executable's prefix");
  EXPECT_EQ(std::filesystem::path(found.path).filename(), "palm");
  EXPECT_TRUE(std::filesystem::is_regular_file(found.path + "/dds/palm_qos.xml")) << found.path;
  EXPECT_EQ(DefaultQosFile(), found.path + "/dds/palm_qos.xml");
  EXPECT_EQ(CycloneConfigFile("unicast"), found.path + "/dds/cyclone-unicast.xml");
  EXPECT_EQ(DefaultQosFile("/opt/x"), "/opt/x/dds/palm_qos.xml");
}

TEST_F(ShareDirTest, AMissingFileNamesThePathAndWhatSetsIt) {
  const std::filesystem::path empty =
      std::filesystem::temp_directory_path() / ("palm_share_" + std::to_string(::getpid()));
  std::filesystem::create_directories(empty);
  for (Backend backend : {Backend::kFastDds, Backend::kCyclone}) {
    ParticipantOptions o;
    o.backend = backend;
    o.domain_id = 1;
    o.share_dir = empty.string();
    try {
      Participant::Create(o);
      ADD_FAILURE() << "no error for a share directory without files";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(empty.string() + "/dds/palm_qos.xml"), std::string::npos) << what;
      EXPECT_NE(what.find("--share-dir"), std::string::npos) << what;
      EXPECT_NE(what.find("$PALM_SHARE_DIR"), std::string::npos) << what;
    }
  }
  // The QoS file present, Cyclone's configuration missing: that one is named.
  std::filesystem::create_directories(empty / "dds");
  std::filesystem::copy_file(DefaultQosFile(), empty / "dds" / "palm_qos.xml");
  ParticipantOptions o;
  o.backend = Backend::kCyclone;
  o.domain_id = 1;
  o.share_dir = empty.string();
  try {
    Participant::Create(o);
    ADD_FAILURE() << "no error for a missing Cyclone configuration";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(empty.string() + "/dds/cyclone-loopback.xml"),
              std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(empty);
}

TEST(PeersTest, ParsesAddressesAndRefusesTheRest) {
  EXPECT_TRUE(ParsePeers("").empty());
  EXPECT_EQ(ParsePeers("10.0.0.1"), (std::vector<std::string>{"10.0.0.1"}));
  EXPECT_EQ(ParsePeers("10.0.0.1,192.168.1.20"),
            (std::vector<std::string>{"10.0.0.1", "192.168.1.20"}));
  for (const char* bad : {"10.0.0.1,", ",10.0.0.1", "rig-a", "10.0.0", "10.0.0.256", "::1"}) {
    EXPECT_THROW(ParsePeers(bad), std::invalid_argument) << bad;
  }
  try {
    ParsePeers("10.0.0.1,rig-b");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'rig-b'"), std::string::npos) << e.what();
  }
}

TEST(PeersTest, PeersNeedTheUnicastProfile) {
  ParticipantOptions o;
  o.backend = Backend::kCyclone;
  o.network = "loopback";
  o.peers = {"127.0.0.1"};
  EXPECT_THROW(Participant::Create(o), std::invalid_argument);
}

TEST(PeersTest, VendorNames) {
  EXPECT_EQ(VendorName(0x01, 0x0f), "fastdds");
  EXPECT_EQ(VendorName(0x01, 0x10), "cyclone");
  EXPECT_EQ(VendorName(0x01, 0x03), "0x0103");
}

}  // namespace
}  // namespace palm::transport
