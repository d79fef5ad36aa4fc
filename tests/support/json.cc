#include "support/json.h"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace palm::testing {

class Json::Parser {
 public:
  explicit Parser(std::string_view text) : s_(text) {}

  Json Document() {
    Json v = Value(0);
    Space();
    if (i_ != s_.size()) Fail("text after the value");
    return v;
  }

 private:
  static constexpr int kMaxDepth = 64;

  [[noreturn]] void Fail(const std::string& what) const {
    throw std::invalid_argument("JSON: " + what + " at offset " + std::to_string(i_));
  }
  void Space() {
    while (i_ < s_.size() &&
           (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) {
      ++i_;
    }
  }
  bool Eat(char c) {
    Space();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void Expect(char c) {
    if (!Eat(c)) Fail(std::string("expected '") + c + "'");
  }
  void Word(std::string_view w) {
    if (s_.substr(i_, w.size()) != w) Fail("expected " + std::string(w));
    i_ += w.size();
  }

  Json Value(int depth) {
    if (depth > kMaxDepth) Fail("nested too deeply");
    Space();
    if (i_ >= s_.size()) Fail("expected a value");
    Json v;
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      v.kind_ = Kind::kObject;
      if (Eat('}')) return v;
      do {
        Space();
        if (i_ >= s_.size() || s_[i_] != '"') Fail("expected a member name");
        std::string key = String();
        Expect(':');
        v.object_[std::move(key)] = Value(depth + 1);
      } while (Eat(','));
      Expect('}');
    } else if (c == '[') {
      ++i_;
      v.kind_ = Kind::kArray;
      if (Eat(']')) return v;
      do {
        v.array_.push_back(Value(depth + 1));
      } while (Eat(','));
      Expect(']');
    } else if (c == '"') {
      v.kind_ = Kind::kString;
      v.string_ = String();
    } else if (c == 't') {
      Word("true");
      v.kind_ = Kind::kBool;
      v.bool_ = true;
    } else if (c == 'f') {
      Word("false");
      v.kind_ = Kind::kBool;
    } else if (c == 'n') {
      Word("null");
    } else {
      v.kind_ = Kind::kNumber;
      v.number_ = Number();
    }
    return v;
  }

  double Number() {
    const std::size_t start = i_;
    if (i_ < s_.size() && s_[i_] == '-') ++i_;
    auto digits = [&] {
      const std::size_t from = i_;
      while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') ++i_;
      return i_ > from;
    };
    if (!digits()) Fail("expected a number");
    if (i_ < s_.size() && s_[i_] == '.') {
      ++i_;
      if (!digits()) Fail("expected digits after '.'");
    }
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      ++i_;
      if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) ++i_;
      if (!digits()) Fail("expected an exponent");
    }
    const std::string text(s_.substr(start, i_ - start));
    return std::strtod(text.c_str(), nullptr);
  }

  std::string String() {
    ++i_;  // the opening quote
    std::string out;
    while (true) {
      if (i_ >= s_.size()) Fail("unterminated string");
      const char c = s_[i_++];
      if (c == '"') return out;
      if (static_cast<unsigned char>(c) < 0x20) Fail("control character in a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (i_ >= s_.size()) Fail("unterminated escape");
      const char e = s_[i_++];
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          if (i_ + 4 > s_.size()) Fail("short \\u escape");
          const std::string hex(s_.substr(i_, 4));
          char* end = nullptr;
          const unsigned long cp = std::strtoul(hex.c_str(), &end, 16);
          if (end != hex.c_str() + 4) Fail("bad \\u escape");
          i_ += 4;
          // UTF-8 of a code point of the basic plane (surrogate pairs are kept as two).
          if (cp < 0x80) {
            out += static_cast<char>(cp);
          } else if (cp < 0x800) {
            out += static_cast<char>(0xC0 | (cp >> 6));
            out += static_cast<char>(0x80 | (cp & 0x3F));
          } else {
            out += static_cast<char>(0xE0 | (cp >> 12));
            out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
            out += static_cast<char>(0x80 | (cp & 0x3F));
          }
          break;
        }
        default:
          Fail("bad escape");
      }
    }
  }

  std::string_view s_;
  std::size_t i_ = 0;
};

Json Json::Parse(std::string_view text) {
  return Parser(text).Document();
}

Json Json::LastObjectWith(std::string_view text, std::string_view key) {
  Json found;
  bool any = false;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    if (line.empty() || line.front() != '{') continue;
    try {
      Json v = Parse(line);
      if (v.Has(key)) {
        found = std::move(v);
        any = true;
      }
    } catch (const std::invalid_argument&) {
      // a log line that starts with '{' but is no JSON: not the one looked for
    }
  }
  if (!any) throw std::invalid_argument("no JSON line with member \"" + std::string(key) + "\"");
  return found;
}

Json Json::ReadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::stringstream s;
  s << in.rdbuf();
  return Parse(s.str());
}

bool Json::Has(std::string_view key) const {
  return kind_ == Kind::kObject && object_.find(key) != object_.end();
}

const Json& Json::operator[](std::string_view key) const {
  if (kind_ != Kind::kObject)
    throw std::out_of_range("JSON: not an object (member " + std::string(key) + ")");
  auto it = object_.find(key);
  if (it == object_.end()) throw std::out_of_range("JSON: no member \"" + std::string(key) + "\"");
  return it->second;
}

const Json& Json::operator[](std::size_t index) const {
  if (kind_ != Kind::kArray || index >= array_.size()) {
    throw std::out_of_range("JSON: no element " + std::to_string(index));
  }
  return array_[index];
}

std::size_t Json::size() const {
  return kind_ == Kind::kArray ? array_.size() : kind_ == Kind::kObject ? object_.size() : 0;
}

bool Json::AsBool() const {
  if (kind_ != Kind::kBool) throw std::invalid_argument("JSON: not a boolean");
  return bool_;
}

double Json::AsNumber() const {
  if (kind_ != Kind::kNumber) throw std::invalid_argument("JSON: not a number");
  return number_;
}

std::uint64_t Json::AsCount() const {
  const double v = AsNumber();
  if (v < 0 || v != std::floor(v) || v > 9007199254740992.0) {
    throw std::invalid_argument("JSON: " + std::to_string(v) + " is not a count");
  }
  return static_cast<std::uint64_t>(v);
}

const std::string& Json::AsString() const {
  if (kind_ != Kind::kString) throw std::invalid_argument("JSON: not a string");
  return string_;
}

const std::vector<Json>& Json::AsArray() const {
  if (kind_ != Kind::kArray) throw std::invalid_argument("JSON: not an array");
  return array_;
}

const std::map<std::string, Json, std::less<>>& Json::AsObject() const {
  if (kind_ != Kind::kObject) throw std::invalid_argument("JSON: not an object");
  return object_;
}

}  // namespace palm::testing
