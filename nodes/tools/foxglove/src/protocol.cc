#include "palm/foxglove/protocol.h"

#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <variant>

#include "palm/common/json.h"

namespace palm::foxglove {
namespace {

// A JSON value, as much of JSON as a client request needs (numbers as double).
struct Json {
  using Array = std::vector<Json>;
  using Object = std::map<std::string, Json>;
  std::variant<std::nullptr_t, bool, double, std::string, Array, Object> v;
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& s) : s_(s) {}
  Json Parse() {
    Json j = Value(0);
    Space();
    if (at_ != s_.size()) Fail("text after the value");
    return j;
  }

 private:
  [[noreturn]] void Fail(const std::string& why) const {
    throw std::invalid_argument("not JSON: " + why + " at byte " + std::to_string(at_));
  }
  void Space() {
    while (at_ < s_.size() && std::strchr(" \t\r\n", s_[at_]) != nullptr) ++at_;
  }
  bool Eat(char c) {
    Space();
    if (at_ < s_.size() && s_[at_] == c) {
      ++at_;
      return true;
    }
    return false;
  }
  void Expect(char c) {
    if (!Eat(c)) Fail(std::string("expected '") + c + "'");
  }
  void Word(const char* w) {
    const std::size_t n = std::strlen(w);
    if (s_.compare(at_, n, w) != 0) Fail("unknown literal");
    at_ += n;
  }
  Json Value(int depth) {
    if (depth > 16) Fail("nested deeper than 16");
    Space();
    if (at_ >= s_.size()) Fail("unexpected end");
    const char c = s_[at_];
    if (c == '{') {
      ++at_;
      Json::Object o;
      if (!Eat('}')) {
        do {
          Space();
          std::string k = String();
          Expect(':');
          o[k] = Value(depth + 1);
        } while (Eat(','));
        Expect('}');
      }
      return {std::move(o)};
    }
    if (c == '[') {
      ++at_;
      Json::Array a;
      if (!Eat(']')) {
        do {
          a.push_back(Value(depth + 1));
        } while (Eat(','));
        Expect(']');
      }
      return {std::move(a)};
    }
    if (c == '"') return {String()};
    if (c == 't') return Word("true"), Json{true};
    if (c == 'f') return Word("false"), Json{false};
    if (c == 'n') return Word("null"), Json{nullptr};
    return {Number()};
  }
  std::string String() {
    if (at_ >= s_.size() || s_[at_] != '"') Fail("expected a string");
    ++at_;
    std::string out;
    while (at_ < s_.size() && s_[at_] != '"') {
      char c = s_[at_++];
      if (static_cast<unsigned char>(c) < 0x20) Fail("control character in a string");
      if (c == '\\') {
        if (at_ >= s_.size()) Fail("unexpected end");
        const char e = s_[at_++];
        switch (e) {
          case '"':
          case '\\':
          case '/':
            out += e;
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
          case 'u':
            if (at_ + 4 > s_.size()) Fail("short \\u escape");
            at_ += 4;
            out += '?';  // names and ops are ASCII; an escaped character is kept as '?'
            break;
          default:
            Fail("bad escape");
        }
      } else {
        out += c;
      }
    }
    if (at_ >= s_.size()) Fail("unterminated string");
    ++at_;
    return out;
  }
  double Number() {
    const std::size_t start = at_;
    while (at_ < s_.size() && std::strchr("+-0123456789.eE", s_[at_]) != nullptr) ++at_;
    if (start == at_) Fail("unexpected character");
    const std::string t = s_.substr(start, at_ - start);
    char* end = nullptr;
    const double d = std::strtod(t.c_str(), &end);
    if (end != t.c_str() + t.size() || !std::isfinite(d)) Fail("bad number '" + t + "'");
    return d;
  }
  const std::string& s_;
  std::size_t at_ = 0;
};

std::uint32_t Id(const Json& j, const char* what) {
  const double* d = std::get_if<double>(&j.v);
  if (d == nullptr || *d < 0 || *d > 4294967295.0 || std::floor(*d) != *d) {
    throw std::invalid_argument(std::string(what) + " must be an integer in [0, 2^32)");
  }
  return static_cast<std::uint32_t>(*d);
}

const Json::Array& ArrayField(const Json::Object& o, const char* key) {
  auto it = o.find(key);
  const Json::Array* a = it == o.end() ? nullptr : std::get_if<Json::Array>(&it->second.v);
  if (a == nullptr) throw std::invalid_argument(std::string("\"") + key + "\" must be an array");
  return *a;
}

}  // namespace

std::string ServerInfoJson(const std::string& name, const std::string& session_id,
                           const std::vector<std::string>& capabilities,
                           const std::map<std::string, std::string>& metadata) {
  core::JsonWriter j;
  j.BeginObject().Field("op", "serverInfo").Field("name", name);
  j.Key("capabilities").BeginArray();
  for (const auto& c : capabilities) j.Value(c);
  j.EndArray();
  j.Key("supportedEncodings").BeginArray().EndArray();
  j.Key("metadata").BeginObject();
  for (const auto& [k, v] : metadata) j.Field(k, v);
  j.EndObject();
  j.Field("sessionId", session_id).EndObject();
  return j.str();
}

std::string AdvertiseJson(const std::vector<Channel>& channels) {
  core::JsonWriter j;
  j.BeginObject().Field("op", "advertise").Key("channels").BeginArray();
  for (const auto& c : channels) {
    j.BeginObject().Field("id", c.id).Field("topic", c.topic).Field("encoding", c.encoding);
    j.Field("schemaName", c.schema_name).Field("schema", c.schema);
    j.Field("schemaEncoding", c.schema_encoding).EndObject();
  }
  j.EndArray().EndObject();
  return j.str();
}

std::string StatusJson(StatusLevel level, const std::string& message) {
  core::JsonWriter j;
  j.BeginObject().Field("op", "status").Field("level", static_cast<int>(level));
  j.Field("message", message).EndObject();
  return j.str();
}

std::vector<std::uint8_t> MessageDataFrame(std::uint32_t subscription,
                                           std::uint64_t receive_time_ns,
                                           const std::uint8_t* payload, std::size_t size) {
  std::vector<std::uint8_t> f(1 + 4 + 8 + size);
  f[0] = 0x01;
  for (int i = 0; i < 4; ++i) f[1 + i] = static_cast<std::uint8_t>(subscription >> (8 * i));
  for (int i = 0; i < 8; ++i) f[5 + i] = static_cast<std::uint8_t>(receive_time_ns >> (8 * i));
  if (size > 0) std::memcpy(f.data() + 13, payload, size);
  return f;
}

std::vector<std::uint8_t> TimeFrame(std::uint64_t time_ns) {
  std::vector<std::uint8_t> f(1 + 8);
  f[0] = 0x02;
  for (int i = 0; i < 8; ++i) f[1 + i] = static_cast<std::uint8_t>(time_ns >> (8 * i));
  return f;
}

ClientRequest ParseClientRequest(const std::string& text) {
  const Json j = JsonParser(text).Parse();
  const auto* o = std::get_if<Json::Object>(&j.v);
  if (o == nullptr) throw std::invalid_argument("a request must be a JSON object");
  auto op = o->find("op");
  const std::string* name = op == o->end() ? nullptr : std::get_if<std::string>(&op->second.v);
  if (name == nullptr) throw std::invalid_argument("a request needs a string \"op\"");
  ClientRequest r;
  r.op_name = *name;
  if (*name == "subscribe") {
    r.op = ClientRequest::Op::kSubscribe;
    for (const Json& s : ArrayField(*o, "subscriptions")) {
      const auto* so = std::get_if<Json::Object>(&s.v);
      if (so == nullptr || so->count("id") == 0 || so->count("channelId") == 0) {
        throw std::invalid_argument("a subscription must be {\"id\":N,\"channelId\":N}");
      }
      r.subscribe.emplace_back(Id(so->at("id"), "id"), Id(so->at("channelId"), "channelId"));
    }
  } else if (*name == "unsubscribe") {
    r.op = ClientRequest::Op::kUnsubscribe;
    for (const Json& s : ArrayField(*o, "subscriptionIds"))
      r.unsubscribe.push_back(Id(s, "a subscription id"));
  }
  return r;
}

std::vector<std::string> Subscriptions::Apply(const ClientRequest& r,
                                              const std::set<std::uint32_t>& channels) {
  std::vector<std::string> errors;
  for (const auto& [sub, channel] : r.subscribe) {
    if (channels.count(channel) == 0) {
      errors.push_back("subscription " + std::to_string(sub) + ": no channel " +
                       std::to_string(channel));
    } else if (!by_id_.emplace(sub, channel).second) {
      errors.push_back("subscription " + std::to_string(sub) + ": id already in use");
    }
  }
  for (std::uint32_t sub : r.unsubscribe) {
    if (by_id_.erase(sub) == 0)
      errors.push_back("unsubscribe: no subscription " + std::to_string(sub));
  }
  return errors;
}

std::vector<std::uint32_t> Subscriptions::Of(std::uint32_t channel) const {
  std::vector<std::uint32_t> out;
  for (const auto& [sub, ch] : by_id_) {
    if (ch == channel) out.push_back(sub);
  }
  return out;
}

void Latched::Put(std::uint32_t channel, const std::string& key, std::uint64_t time_ns,
                  const std::uint8_t* data, std::size_t size) {
  Sample& s = by_channel_[channel][key];
  s.time_ns = time_ns;
  s.data.assign(data, data + size);
}

void Latched::Erase(std::uint32_t channel, const std::string& key) {
  auto it = by_channel_.find(channel);
  if (it != by_channel_.end()) it->second.erase(key);
}

std::vector<const Latched::Sample*> Latched::Of(std::uint32_t channel) const {
  std::vector<const Sample*> out;
  auto it = by_channel_.find(channel);
  if (it != by_channel_.end()) {
    for (const auto& [key, s] : it->second) out.push_back(&s);
  }
  return out;
}

std::size_t Latched::size() const {
  std::size_t n = 0;
  for (const auto& [ch, m] : by_channel_) n += m.size();
  return n;
}

}  // namespace palm::foxglove
