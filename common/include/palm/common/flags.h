#pragma once

// palm's one command-line parser (no DDS), for every node and tool: --flag VALUE pairs, switches
// without a value, required flags, --help. Values are checked whole: "7abc" is not 7, a number out
// of its range is refused before any narrowing, and every error names the flag.

#include <functional>
#include <string>
#include <vector>

namespace palm::core {

class Flags {
 public:
  Flags(std::string program, std::string summary);
  virtual ~Flags() = default;
  /// A flag that takes a value; `set` may throw std::invalid_argument for a bad one.
  void Add(const std::string& flag, const std::string& metavar, const std::string& help,
           std::function<void(const std::string&)> set);
  /// A flag without a value.
  void AddSwitch(const std::string& flag, const std::string& help, std::function<void()> set);
  /// Makes an added flag mandatory: Parse() throws when it is absent.
  void Require(const std::string& flag);
  /// Parses argv. Returns false after printing usage for --help; throws std::invalid_argument for
  /// an unknown flag, a missing value, a malformed value or a required flag left out.
  bool Parse(int argc, char** argv);
  std::string Usage() const;

 private:
  struct Flag {
    std::string flag, metavar, help;
    std::function<void(const std::string&)> set;
    bool required = false;
    bool takes_value = true;
  };
  std::string program_, summary_;
  std::vector<Flag> flags_;
};

/// A finite number, the whole of `value`; throws std::invalid_argument naming the flag otherwise.
double ParseDouble(const std::string& flag, const std::string& value);
/// As ParseDouble, within [min, max].
double ParseDoubleIn(const std::string& flag, const std::string& value, double min, double max);
/// A decimal integer, the whole of `value`, within the range of long.
long ParseInt(const std::string& flag, const std::string& value);
/// As ParseInt, within [min, max] (checked before any narrowing: no wrap).
long ParseCount(const std::string& flag, const std::string& value, long min, long max);

}  // namespace palm::core
