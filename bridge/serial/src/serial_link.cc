#include "palm/bridge/serial_link.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <thread>
#include <utility>

#if __has_include(<linux/serial.h>)
#include <linux/serial.h>
#define PALM_HAS_SERIAL_STRUCT 1
#endif

namespace palm::bridge {
namespace {

using Clock = std::chrono::steady_clock;

struct BaudEntry {
  int baud;
  speed_t code;
};

// Standard termios rates from 57600 to 3 Mbaud (Linux defines them all in <termios.h>).
const BaudEntry kBauds[] = {
    {57600, B57600},     {115200, B115200},   {230400, B230400},   {460800, B460800},
    {500000, B500000},   {576000, B576000},   {921600, B921600},   {1000000, B1000000},
    {1152000, B1152000}, {1500000, B1500000}, {2000000, B2000000}, {2500000, B2500000},
    {3000000, B3000000},
};

speed_t BaudCode(int baud) {
  for (const auto& e : kBauds) {
    if (e.baud == baud) return e.code;
  }
  std::string list;
  for (const auto& e : kBauds) list += (list.empty() ? "" : ", ") + std::to_string(e.baud);
  throw std::invalid_argument("serial: unsupported baud rate " + std::to_string(baud) +
                              " (supported: " + list + ")");
}

bool IsGoneErrno(int err) {
  return err == EIO || err == ENXIO || err == ENODEV || err == EBADF;
}

std::string ErrnoText(const char* what, const std::string& path, int err) {
  return std::string(what) + " " + path + ": " + std::strerror(err);
}

int PollMs(std::chrono::microseconds remaining) {
  if (remaining.count() <= 0) return 0;
  // Round up so that a short wait still waits (poll has millisecond resolution).
  return static_cast<int>((remaining.count() + 999) / 1000);
}

}  // namespace

const char* ToString(IoStatus s) {
  switch (s) {
    case IoStatus::kOk:
      return "ok";
    case IoStatus::kTimeout:
      return "timeout";
    case IoStatus::kDisconnected:
      return "disconnected";
    case IoStatus::kError:
      return "error";
  }
  return "?";
}

const std::vector<int>& SupportedBauds() {
  static const std::vector<int> bauds = [] {
    std::vector<int> v;
    for (const auto& e : kBauds) v.push_back(e.baud);
    return v;
  }();
  return bauds;
}

bool IsSupportedBaud(int baud) {
  return std::any_of(std::begin(kBauds), std::end(kBauds),
                     [baud](const BaudEntry& e) { return e.baud == baud; });
}

std::chrono::nanoseconds WireTime(std::size_t bytes, int baud, int bits_per_byte) {
  if (baud <= 0) throw std::invalid_argument("WireTime: baud must be > 0");
  if (bits_per_byte <= 0) throw std::invalid_argument("WireTime: bits_per_byte must be > 0");
  const long double ns = static_cast<long double>(bytes) * bits_per_byte * 1e9L / baud;
  return std::chrono::nanoseconds(static_cast<std::int64_t>(ns + 0.5L));
}

void SetRawMode(int fd, int baud) {
  const speed_t code = BaudCode(baud);
  termios tio{};
  if (tcgetattr(fd, &tio) != 0) {
    throw std::system_error(errno, std::generic_category(), "serial: tcgetattr");
  }
  cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~(CSTOPB | PARENB | CRTSCTS | CSIZE);
  tio.c_cflag |= CS8;
  tio.c_iflag &= ~(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (cfsetispeed(&tio, code) != 0 || cfsetospeed(&tio, code) != 0) {
    throw std::system_error(errno, std::generic_category(), "serial: cfsetspeed");
  }
  if (tcsetattr(fd, TCSANOW, &tio) != 0) {
    throw std::system_error(errno, std::generic_category(), "serial: tcsetattr");
  }
}

ReadResult ReadFd(int fd, std::uint8_t* buf, std::size_t max, std::chrono::microseconds wait,
                  int wake_fd) {
  if (fd < 0) return {IoStatus::kDisconnected, 0};
  if (max == 0) return {IoStatus::kOk, 0};
  const auto deadline = Clock::now() + wait;
  while (true) {
    const ssize_t n = ::read(fd, buf, max);
    if (n > 0) return {IoStatus::kOk, static_cast<std::size_t>(n)};
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      return {IsGoneErrno(errno) ? IoStatus::kDisconnected : IoStatus::kError, 0};
    }
    // n == 0 on a tty in non-canonical mode with VMIN = 0 means "no data"; on a hung-up line
    // poll below reports POLLHUP.
    const auto remaining =
        std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now());
    if (remaining.count() <= 0) return {IoStatus::kTimeout, 0};
    pollfd fds[2] = {{fd, POLLIN, 0}, {wake_fd, POLLIN, 0}};
    const pollfd& p = fds[0];
    // ppoll: microsecond precision (poll has milliseconds only).
    timespec ts{static_cast<time_t>(remaining.count() / 1000000),
                static_cast<long>((remaining.count() % 1000000) * 1000)};
    const int r = ::ppoll(fds, wake_fd >= 0 ? 2 : 1, &ts, nullptr);
    if (r < 0) {
      if (errno == EINTR) continue;
      return {IoStatus::kError, 0};
    }
    if (r == 0) return {IoStatus::kTimeout, 0};
    if (wake_fd >= 0 && (fds[1].revents & POLLIN) &&
        !(p.revents & (POLLIN | POLLHUP | POLLERR | POLLNVAL))) {
      std::uint64_t count;
      [[maybe_unused]] const ssize_t drained = ::read(wake_fd, &count, sizeof count);
      return {IoStatus::kTimeout, 0};  // woken before any byte came
    }
    if (p.revents & POLLNVAL) return {IoStatus::kDisconnected, 0};
    if ((p.revents & (POLLHUP | POLLERR)) && !(p.revents & POLLIN)) {
      return {IoStatus::kDisconnected, 0};
    }
    // POLLIN (possibly with POLLHUP: read what is left first).
    const ssize_t m = ::read(fd, buf, max);
    if (m > 0) return {IoStatus::kOk, static_cast<std::size_t>(m)};
    if (m < 0 && IsGoneErrno(errno)) return {IoStatus::kDisconnected, 0};
    if (p.revents & POLLHUP) return {IoStatus::kDisconnected, 0};
    if (m < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      return {IoStatus::kError, 0};
    }
  }
}

IoStatus WriteFd(int fd, std::span<const std::uint8_t> data, std::chrono::microseconds wait) {
  if (fd < 0) return IoStatus::kDisconnected;
  const auto deadline = Clock::now() + wait;
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      return IsGoneErrno(errno) ? IoStatus::kDisconnected : IoStatus::kError;
    }
    const auto remaining =
        std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now());
    if (remaining.count() <= 0) return IoStatus::kTimeout;
    pollfd p{fd, POLLOUT, 0};
    const int r = ::poll(&p, 1, PollMs(remaining));
    if (r < 0 && errno != EINTR) return IoStatus::kError;
    if (r > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) && !(p.revents & POLLOUT)) {
      return IoStatus::kDisconnected;
    }
  }
  return IoStatus::kOk;
}

// ---------------------------------------------------------------------------------------------
// SerialLink

void SerialOptions::Validate() const {
  if (path.empty()) throw std::invalid_argument("serial: empty device path");
  BaudCode(baud);
  if (reopen_interval.count() < 0) {
    throw std::invalid_argument("serial: reopen_interval must be >= 0");
  }
}

SerialLink::SerialLink(SerialOptions options) : options_(std::move(options)) {
  options_.Validate();
  OpenDevice();
}

SerialLink SerialLink::Open(const std::string& path, int baud) {
  SerialOptions o;
  o.path = path;
  o.baud = baud;
  SerialLink link(o);
  if (!link.connected()) throw std::runtime_error("serial: " + link.last_error());
  return link;
}

SerialLink::SerialLink(SerialLink&& other) noexcept
    : options_(std::move(other.options_)),
      fd_(std::exchange(other.fd_, -1)),
      connected_(other.connected_.load()),
      ever_connected_(other.ever_connected_.load()),
      disconnects_(other.disconnects_.load()),
      reconnects_(other.reconnects_.load()),
      low_latency_active_(other.low_latency_active_),
      last_attempt_(other.last_attempt_),
      last_error_(std::move(other.last_error_)) {
  other.connected_ = false;
}

SerialLink::~SerialLink() {
  CloseDevice();
}

bool SerialLink::OpenDevice() {
  last_attempt_ = Clock::now();
  const int fd = ::open(options_.path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    std::lock_guard lock(mutex_);
    last_error_ = ErrnoText("open", options_.path, errno);
    return false;
  }
  try {
    SetRawMode(fd, options_.baud);
  } catch (const std::exception& e) {
    ::close(fd);
    std::lock_guard lock(mutex_);
    last_error_ = std::string(e.what()) + " on " + options_.path;
    return false;
  }
  low_latency_active_ = false;
#if defined(PALM_HAS_SERIAL_STRUCT) && defined(TIOCGSERIAL) && defined(ASYNC_LOW_LATENCY)
  if (options_.low_latency) {
    serial_struct ss{};
    // A pty or a driver without the flag refuses the ioctl (ENOTTY/EINVAL): not an error.
    if (::ioctl(fd, TIOCGSERIAL, &ss) == 0) {
      ss.flags |= ASYNC_LOW_LATENCY;
      low_latency_active_ = ::ioctl(fd, TIOCSSERIAL, &ss) == 0;
    }
  }
#endif
  // Whatever waited in the receive buffer belongs to an earlier session.
  tcflush(fd, TCIOFLUSH);
  {
    std::lock_guard lock(mutex_);
    fd_ = fd;
    last_error_.clear();
  }
  if (ever_connected_.exchange(true)) reconnects_.fetch_add(1, std::memory_order_relaxed);
  connected_.store(true, std::memory_order_release);
  return true;
}

void SerialLink::CloseDevice() {
  std::lock_guard lock(mutex_);
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  connected_.store(false, std::memory_order_release);
}

void SerialLink::MarkDisconnected(int err, const char* what) {
  if (connected_.exchange(false, std::memory_order_acq_rel)) {
    disconnects_.fetch_add(1, std::memory_order_relaxed);
  }
  std::lock_guard lock(mutex_);
  last_error_ = err != 0 ? ErrnoText(what, options_.path, err)
                         : std::string(what) + " " + options_.path + ": device gone";
}

ReadResult SerialLink::ReadSome(std::uint8_t* buf, std::size_t max,
                                std::chrono::microseconds wait) {
  const auto deadline = Clock::now() + wait;
  int fd;
  {
    std::lock_guard lock(mutex_);
    fd = fd_;
  }
  if (fd >= 0 && !connected()) {
    // A writer found the device gone: close it here, on the reading side.
    CloseDevice();
    fd = -1;
  }
  if (fd < 0) {
    if (Clock::now() - last_attempt_ >= options_.reopen_interval && OpenDevice()) {
      std::lock_guard lock(mutex_);
      fd = fd_;
    } else {
      std::this_thread::sleep_until(deadline);
      return {IoStatus::kDisconnected, 0};
    }
  }
  const auto remaining =
      std::chrono::duration_cast<std::chrono::microseconds>(deadline - Clock::now());
  const ReadResult r = ReadFd(fd, buf, max, std::max(remaining, std::chrono::microseconds(0)));
  if (r.status == IoStatus::kDisconnected) {
    MarkDisconnected(errno == EAGAIN ? 0 : errno, "read");
    CloseDevice();
  } else if (r.status == IoStatus::kError) {
    std::lock_guard lock(mutex_);
    last_error_ = ErrnoText("read", options_.path, errno);
  }
  return r;
}

IoStatus SerialLink::WriteAll(std::span<const std::uint8_t> data, std::chrono::microseconds wait) {
  std::lock_guard lock(mutex_);
  if (fd_ < 0 || !connected()) return IoStatus::kDisconnected;
  const IoStatus s = WriteFd(fd_, data, wait);
  if (s == IoStatus::kDisconnected) {
    if (connected_.exchange(false, std::memory_order_acq_rel)) {
      disconnects_.fetch_add(1, std::memory_order_relaxed);
    }
    last_error_ = ErrnoText("write", options_.path, errno);
  } else if (s == IoStatus::kError) {
    last_error_ = ErrnoText("write", options_.path, errno);
  }
  return s;
}

bool SerialLink::Reopen() {
  const bool was_connected = connected();
  CloseDevice();
  if (was_connected) disconnects_.fetch_add(1, std::memory_order_relaxed);
  return OpenDevice();
}

void SerialLink::DiscardInput() {
  std::lock_guard lock(mutex_);
  if (fd_ >= 0) tcflush(fd_, TCIFLUSH);
}

std::string SerialLink::last_error() const {
  std::lock_guard lock(mutex_);
  return last_error_;
}

// ---------------------------------------------------------------------------------------------
// Pty

Pty::Pty(std::string link_path) : link_path_(std::move(link_path)) {
  OpenPty();
}

Pty::~Pty() {
  ClosePty();
  if (!link_path_.empty()) {
    std::error_code ec;
    std::filesystem::remove(link_path_, ec);
  }
}

void Pty::OpenPty() {
  const int m = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (m < 0) throw std::runtime_error(std::string("pty: posix_openpt: ") + std::strerror(errno));
  if (::grantpt(m) != 0 || ::unlockpt(m) != 0) {
    const int err = errno;
    ::close(m);
    throw std::runtime_error(std::string("pty: grantpt/unlockpt: ") + std::strerror(err));
  }
  char name[128];
  if (::ptsname_r(m, name, sizeof(name)) != 0) {
    const int err = errno;
    ::close(m);
    throw std::runtime_error(std::string("pty: ptsname_r: ") + std::strerror(err));
  }
  const int s = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (s < 0) {
    const int err = errno;
    ::close(m);
    throw std::runtime_error(std::string("pty: open ") + name + ": " + std::strerror(err));
  }
  try {
    SetRawMode(s, 3000000);
    SetRawMode(m, 3000000);
  } catch (const std::exception& e) {
    ::close(s);
    ::close(m);
    throw std::runtime_error(std::string("pty: raw mode: ") + e.what());
  }
  if (!link_path_.empty()) {
    std::error_code ec;
    std::filesystem::remove(link_path_, ec);
    std::filesystem::create_symlink(name, link_path_, ec);
    if (ec) {
      ::close(s);
      ::close(m);
      throw std::runtime_error("pty: symlink " + link_path_ + " -> " + name + ": " + ec.message());
    }
  }
  master_ = m;
  slave_ = s;
  slave_path_ = name;
}

void Pty::ClosePty() {
  if (slave_ >= 0) ::close(slave_);
  if (master_ >= 0) ::close(master_);
  slave_ = master_ = -1;
  slave_path_.clear();
}

void Pty::Unplug() {
  if (!plugged()) return;
  if (!link_path_.empty()) {
    std::error_code ec;
    std::filesystem::remove(link_path_, ec);
  }
  ClosePty();
}

void Pty::Replug() {
  if (plugged()) return;
  OpenPty();
}

ReadResult Pty::Read(std::uint8_t* buf, std::size_t max, std::chrono::microseconds wait,
                     int wake_fd) {
  if (!plugged()) {
    std::this_thread::sleep_for(wait);
    return {IoStatus::kDisconnected, 0};
  }
  return ReadFd(master_, buf, max, wait, wake_fd);
}

IoStatus Pty::Write(std::span<const std::uint8_t> data, std::chrono::microseconds wait) {
  if (!plugged()) return IoStatus::kDisconnected;
  return WriteFd(master_, data, wait);
}

}  // namespace palm::bridge
