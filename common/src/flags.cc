#include "palm/common/flags.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace palm::core {

Flags::Flags(std::string program, std::string summary)
    : program_(std::move(program)), summary_(std::move(summary)) {}

void Flags::Add(const std::string& flag, const std::string& metavar, const std::string& help,
                std::function<void(const std::string&)> set) {
  flags_.push_back({flag, metavar, help, std::move(set)});
}

void Flags::AddSwitch(const std::string& flag, const std::string& help, std::function<void()> set) {
  flags_.push_back(
      {flag, "", help, [set = std::move(set)](const std::string&) { set(); }, false, false});
}

double ParseDouble(const std::string& flag, const std::string& value) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (value.empty() || used != value.size() || !std::isfinite(v)) {
    throw std::invalid_argument(flag + ": '" + value + "' is not a number");
  }
  return v;
}

long ParseInt(const std::string& flag, const std::string& value) {
  std::size_t used = 0;
  long v = 0;
  try {
    v = std::stol(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (value.empty() || used != value.size())
    throw std::invalid_argument(flag + ": '" + value + "' is not an integer");
  return v;
}

double ParseDoubleIn(const std::string& flag, const std::string& value, double min, double max) {
  const double v = ParseDouble(flag, value);
  if (v < min || v > max) {
    std::ostringstream range;
    range << "[" << min << ", " << max << "]";
    throw std::invalid_argument(flag + ": " + value + " is outside " + range.str());
  }
  return v;
}

long ParseCount(const std::string& flag, const std::string& value, long min, long max) {
  const long v = ParseInt(flag, value);
  if (v < min || v > max) {
    throw std::invalid_argument(flag + ": " + value + " is outside [" + std::to_string(min) + ", " +
                                std::to_string(max) + "]");
  }
  return v;
}

void Flags::Require(const std::string& flag) {
  auto it =
      std::find_if(flags_.begin(), flags_.end(), [&](const Flag& f) { return f.flag == flag; });
  if (it == flags_.end()) throw std::logic_error("Flags::Require: no flag " + flag);
  it->required = true;
}

bool Flags::Parse(int argc, char** argv) {
  std::vector<bool> seen(flags_.size(), false);
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(Usage().c_str(), stdout);
      return false;
    }
    auto it =
        std::find_if(flags_.begin(), flags_.end(), [&](const Flag& f) { return f.flag == arg; });
    if (it == flags_.end())
      throw std::invalid_argument("unknown option '" + arg + "' (see --help)");
    if (!it->takes_value) {
      it->set("");
    } else {
      if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value (" + it->metavar + ")");
      it->set(argv[++i]);
    }
    seen[static_cast<std::size_t>(it - flags_.begin())] = true;
  }
  for (std::size_t k = 0; k < flags_.size(); ++k) {
    if (flags_[k].required && !seen[k]) {
      throw std::invalid_argument(flags_[k].flag + " " + flags_[k].metavar +
                                  " is required (see --help)");
    }
  }
  return true;
}

std::string Flags::Usage() const {
  std::string u = "usage: " + program_ + " [options]\n" + summary_ + "\n\noptions:\n";
  for (const auto& f : flags_) {
    u += "  " + f.flag + (f.takes_value ? " " + f.metavar : "") + "\n      " + f.help + "\n";
  }
  u += "  --help\n      this text\n";
  return u;
}

}  // namespace palm::core
