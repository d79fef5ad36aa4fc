#pragma once

/// @file
/// palm's serial link (POSIX termios) and pseudo-terminals, shared by the ModBot and DYNAMIXEL
/// protocols. No DDS, no knowledge of palm's nodes.
///
///   - `SerialLink`: a serial device (a USB adapter, /dev/ttyUSB0, or the slave side of a pty) in
///     raw 8N1 mode at a standard baud rate up to 3 Mbaud, with low-latency settings (VMIN = VTIME
///     = 0, ASYNC_LOW_LATENCY where the driver has it). Reads and writes never block beyond the
///     wait the caller gives. When the device disappears (EIO, ENXIO, POLLHUP: an adapter
///     unplugged, an emulator that closed its pty) the link says so with IoStatus::kDisconnected
///     and reopens the same path when it comes back (at most once per `reopen_interval`).
///   - `Pty`: the master side of a pseudo-terminal, for emulators and tests: the slave path, an
///     optional stable symlink to it, and Unplug()/Replug() to play a device that goes away and
///     comes back at the same (symlink) path.
///   - `WireTime()`: how long a number of bytes takes on a real line at a baud rate (8N1: 10 bits
///     per byte); a pty has no baud, so emulators pace their output with it.
///
/// Threads: one thread may read (ReadSome, Reopen) while another writes (WriteAll) on the same
/// SerialLink. The descriptor is closed and reopened only on the reading side (ReadSome, Reopen);
/// a writer that finds the device gone marks the link disconnected and returns.

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <span>
#include <string>
#include <vector>

namespace palm::bridge {

/// Result of one read or write.
enum class IoStatus : std::uint8_t {
  kOk = 0,        // some bytes were read (ReadSome) / every byte was written (WriteAll)
  kTimeout,       // nothing read within the wait / not every byte written within the wait
  kDisconnected,  // the device is gone (or not there yet); the link keeps trying to reopen it
  kError,         // another system error (errno in the link's last_error())
};
const char* ToString(IoStatus s);

struct ReadResult {
  IoStatus status = IoStatus::kTimeout;
  std::size_t count = 0;  ///< bytes read into the caller's buffer (0 unless status is kOk)
};

/// The standard termios rates palm supports, 57600 to 3000000 [bit/s], ascending.
const std::vector<int>& SupportedBauds();
/// True if `baud` [bit/s] is one of SupportedBauds().
bool IsSupportedBaud(int baud);

/// Time a line at `baud` [bit/s] takes to carry `bytes` bytes of `bits_per_byte` bits each (8N1 is
/// 10: start, 8 data, stop). @throws std::invalid_argument if baud <= 0 or bits_per_byte <= 0.
std::chrono::nanoseconds WireTime(std::size_t bytes, int baud, int bits_per_byte = 10);

/// Puts any tty descriptor in raw 8N1 mode at `baud` (non-canonical, no echo, no flow control,
/// no signals, VMIN = VTIME = 0, receiver on, modem lines ignored).
/// @throws std::invalid_argument for an unsupported baud, std::system_error if tcsetattr fails.
void SetRawMode(int fd, int baud);

/// Reads up to `max` bytes from a non-blocking descriptor, waiting at most `wait` for the first
/// byte (poll). Never blocks longer. Disconnection: EIO, ENXIO, or POLLHUP with nothing to read.
/// `wake_fd` (an eventfd, or -1): readable, it ends the wait early (drained; kTimeout, no bytes).
ReadResult ReadFd(int fd, std::uint8_t* buf, std::size_t max, std::chrono::microseconds wait,
                  int wake_fd = -1);
/// Writes every byte of `data` to a non-blocking descriptor within `wait` (poll between partial
/// writes). kTimeout if the device did not take every byte in time (some may have been written).
IoStatus WriteFd(int fd, std::span<const std::uint8_t> data, std::chrono::microseconds wait);

struct SerialOptions {
  std::string path;         ///< device path, e.g. /dev/ttyUSB0 or a pty symlink.
  int baud = 1000000;       ///< [bit/s], one of SupportedBauds().
  bool low_latency = true;  ///< set ASYNC_LOW_LATENCY (ignored where unsupported).
  std::chrono::milliseconds reopen_interval{20};  ///< least time between reopen attempts, >= 0.

  /// @throws std::invalid_argument: empty path, unsupported baud (the message lists the
  ///         supported ones), negative reopen interval.
  void Validate() const;
};

class SerialLink {
 public:
  /// Validates `options` and tries to open the device once. A device that is not there (yet) is
  /// not an error: connected() is false and reads keep trying to open it.
  /// @throws std::invalid_argument from SerialOptions::Validate().
  explicit SerialLink(SerialOptions options);
  /// Opens `path` at `baud` and throws if the device cannot be opened now.
  /// @throws std::invalid_argument (bad options), std::runtime_error naming the path and the
  ///         system error if it cannot be opened or configured.
  static SerialLink Open(const std::string& path, int baud);

  SerialLink(SerialLink&& other) noexcept;
  SerialLink& operator=(SerialLink&&) = delete;
  SerialLink(const SerialLink&) = delete;
  SerialLink& operator=(const SerialLink&) = delete;
  ~SerialLink();

  /// Reads up to `max` bytes into `buf`, waiting at most `wait` for the first byte. If the link is
  /// disconnected, it tries to reopen (no more often than reopen_interval); if that fails it waits
  /// out `wait` (so a polling loop does not spin) and returns kDisconnected.
  ReadResult ReadSome(std::uint8_t* buf, std::size_t max, std::chrono::microseconds wait);
  /// Writes every byte of `data` within `wait`. kDisconnected if the device is gone.
  IoStatus WriteAll(std::span<const std::uint8_t> data, std::chrono::microseconds wait);
  /// Closes the device (if open) and opens it again now. Returns true if it is open after.
  bool Reopen();
  /// Discards bytes received and not read yet (tcflush TCIFLUSH).
  void DiscardInput();

  /// True while the device is open and has not reported disconnection.
  bool connected() const { return connected_.load(std::memory_order_acquire); }
  /// Times the link found the device gone / opened it again after that.
  std::uint64_t disconnects() const { return disconnects_.load(std::memory_order_relaxed); }
  std::uint64_t reconnects() const { return reconnects_.load(std::memory_order_relaxed); }
  /// True if ASYNC_LOW_LATENCY is set on the open device (false on a pty, which has no such flag).
  bool low_latency_active() const { return low_latency_active_; }
  /// The last system error, e.g. "open /dev/ttyUSB0: No such file or directory".
  std::string last_error() const;
  const SerialOptions& options() const { return options_; }

 private:
  bool OpenDevice();   // reader side; true if open
  void CloseDevice();  // reader side
  void MarkDisconnected(int err, const char* what);

  SerialOptions options_;
  mutable std::mutex mutex_;  // fd_ changes and writes; last_error_
  int fd_ = -1;
  std::atomic<bool> connected_{false};
  std::atomic<bool> ever_connected_{false};
  std::atomic<std::uint64_t> disconnects_{0}, reconnects_{0};
  bool low_latency_active_ = false;
  std::chrono::steady_clock::time_point last_attempt_{};
  std::string last_error_;
};

/// The master side of a pseudo-terminal (posix_openpt, grantpt, unlockpt), raw mode, non-blocking.
/// The Pty keeps its own descriptor of the slave open, so that a client closing and reopening the
/// slave does not hang up the master. Not thread-safe.
class Pty {
 public:
  /// Opens a pty; if `link_path` is not empty, creates (or replaces) a symlink there pointing at
  /// the slave. @throws std::runtime_error naming the failing call.
  explicit Pty(std::string link_path = "");
  ~Pty();  // closes both sides and removes the symlink
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;

  /// Closes the pty (clients see EIO/POLLHUP) and removes the symlink: the device is unplugged.
  void Unplug();
  /// Opens a new pty and points the symlink at it: the device is back (at a new slave path, the
  /// same symlink). No-op if plugged. @throws std::runtime_error as the constructor.
  void Replug();
  bool plugged() const { return master_ >= 0; }

  /// As ReadFd(); `wake_fd` readable ends the wait early, also while unplugged.
  ReadResult Read(std::uint8_t* buf, std::size_t max, std::chrono::microseconds wait,
                  int wake_fd = -1);
  /// kDisconnected if unplugged.
  IoStatus Write(std::span<const std::uint8_t> data, std::chrono::microseconds wait);

  int master_fd() const { return master_; }
  /// /dev/pts/N of the current pty (empty while unplugged).
  const std::string& slave_path() const { return slave_path_; }
  /// The symlink if one was asked for, else the slave path: what a client opens.
  const std::string& path() const { return link_path_.empty() ? slave_path_ : link_path_; }

 private:
  void OpenPty();
  void ClosePty();
  std::string link_path_;
  std::string slave_path_;
  int master_ = -1;
  int slave_ = -1;
};

}  // namespace palm::bridge
