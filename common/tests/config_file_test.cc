// Config files: what is not a regular file, or is too large, is refused at once with the path and
// the reason; nothing blocks (a FIFO without a writer, /dev/zero).
#include "palm/common/config_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace palm::core {
namespace {

// The message of the refusal of `path`, and that it came within a second.
std::string Refusal(const std::string& path) {
  const auto start = std::chrono::steady_clock::now();
  std::string what;
  try {
    ReadConfigFile(path);
  } catch (const std::invalid_argument& e) {
    what = e.what();
  }
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1)) << path;
  return what;
}

class ConfigFile : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (std::filesystem::temp_directory_path() / "palm_config_XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string dir_;
};

TEST_F(ConfigFile, ARegularFileIsReadWhole) {
  const std::string path = dir_ + "/a.yaml";
  std::ofstream(path) << "duration: 1\n";
  EXPECT_EQ(ReadConfigFile(path), "duration: 1\n");
  EXPECT_NO_THROW(CheckConfigFile(path));
}

TEST_F(ConfigFile, DevicesFifosDirectoriesAndHugeFilesAreRefusedAtOnce) {
  EXPECT_NE(Refusal("/dev/zero").find("/dev/zero: is a character device, not a regular file"),
            std::string::npos)
      << Refusal("/dev/zero");
  const std::string fifo = dir_ + "/fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(Refusal(fifo).find("is a FIFO"), std::string::npos) << Refusal(fifo);
  EXPECT_NE(Refusal(dir_).find("is a directory"), std::string::npos);
  const std::string huge = dir_ + "/huge.yaml";  // 1 GB, sparse
  { std::ofstream(huge).put('x'); }
  std::filesystem::resize_file(huge, 1ull << 30);
  EXPECT_NE(Refusal(huge).find("1073741824 bytes, more than the limit of 1048576 bytes"),
            std::string::npos)
      << Refusal(huge);
  EXPECT_THROW(CheckConfigFile(huge), std::invalid_argument);
  EXPECT_THROW(CheckConfigFile("/dev/zero"), std::invalid_argument);
  EXPECT_NE(Refusal(dir_ + "/missing.yaml").find("cannot open the file"), std::string::npos);
}

}  // namespace
}  // namespace palm::core
