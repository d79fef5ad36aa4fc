#pragma once
// A JSON reader for tests: what a node writes for machines (its end-of-run report, the world's
// summary lines) is read as data, by field, never searched as text. RFC 8259 values; numbers as
// double (exact for the counts tests compare, up to 2^53).

#include <cstdint>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace palm::testing {

class Json {
 public:
  enum class Kind { kNull, kBool, kNumber, kString, kArray, kObject };

  /// Parses one JSON text (surrounding white space allowed); throws std::invalid_argument naming
  /// the offset of the first error.
  static Json Parse(std::string_view text);
  /// The last line of `text` that parses as a JSON object with member `key` (a node's log mixes
  /// JSON lines with log lines); throws std::invalid_argument when none does.
  static Json LastObjectWith(std::string_view text, std::string_view key);
  /// The file `path` parsed; throws std::runtime_error when it cannot be read.
  static Json ReadFile(const std::string& path);

  Kind kind() const { return kind_; }
  bool is_null() const { return kind_ == Kind::kNull; }
  bool Has(std::string_view key) const;
  /// A member of an object / an element of an array; throws std::out_of_range when absent.
  const Json& operator[](std::string_view key) const;
  const Json& operator[](std::size_t index) const;
  std::size_t size() const;  // elements of an array, members of an object

  bool AsBool() const;
  double AsNumber() const;
  /// A number that is a non-negative integer (a count); throws otherwise.
  std::uint64_t AsCount() const;
  const std::string& AsString() const;
  const std::vector<Json>& AsArray() const;
  const std::map<std::string, Json, std::less<>>& AsObject() const;

 private:
  class Parser;
  Kind kind_ = Kind::kNull;
  bool bool_ = false;
  double number_ = 0.0;
  std::string string_;
  std::vector<Json> array_;
  std::map<std::string, Json, std::less<>> object_;
};

}  // namespace palm::testing
