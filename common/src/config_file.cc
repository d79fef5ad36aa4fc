#include "palm/common/config_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace palm::core {
namespace {

[[noreturn]] void Fail(const std::string& path, const std::string& why) {
  throw std::invalid_argument(path + ": " + why);
}

const char* KindOf(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a FIFO";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

// Opened without blocking (a FIFO with no writer would block open() itself) and checked by fstat
// before anything is read. Returns the descriptor and the file's size.
int OpenChecked(const std::string& path, std::size_t max_bytes, std::size_t* size) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) Fail(path, std::string("cannot open the file: ") + std::strerror(errno));
  struct stat st = {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    Fail(path, std::string("cannot stat the file: ") + std::strerror(e));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    Fail(path, std::string("is ") + KindOf(st.st_mode) + ", not a regular file: refused");
  }
  if (st.st_size < 0 || static_cast<std::size_t>(st.st_size) > max_bytes) {
    ::close(fd);
    Fail(path, std::to_string(st.st_size) + " bytes, more than the limit of " +
                   std::to_string(max_bytes) + " bytes for a config file: refused");
  }
  *size = static_cast<std::size_t>(st.st_size);
  return fd;
}

}  // namespace

std::string ReadConfigFile(const std::string& path, std::size_t max_bytes) {
  std::size_t size = 0;
  const int fd = OpenChecked(path, max_bytes, &size);
  std::string text;
  text.resize(max_bytes + 1);
  std::size_t used = 0;
  while (used < text.size()) {
    const ssize_t n = ::read(fd, text.data() + used, text.size() - used);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int e = errno;
      ::close(fd);
      Fail(path, std::string("cannot read the file: ") + std::strerror(e));
    }
    if (n == 0) break;
    used += static_cast<std::size_t>(n);
  }
  ::close(fd);
  if (used > max_bytes) {
    Fail(path, "more than the limit of " + std::to_string(max_bytes) +
                   " bytes for a config file: refused");
  }
  text.resize(used);
  return text;
}

void CheckConfigFile(const std::string& path, std::size_t max_bytes) {
  std::size_t size = 0;
  ::close(OpenChecked(path, max_bytes, &size));
}

}  // namespace palm::core
