#pragma once

// The Foxglove WebSocket protocol, subprotocol "foxglove.websocket.v1", as palm_foxglove serves
// it (a server's part only: no client publishing, parameters or services): the JSON messages it
// sends (serverInfo, advertise, status), the binary message-data frame, and the client requests
// it accepts (subscribe, unsubscribe), parsed with bounds; the newest samples of latched channels
// (Latched). No DDS, no sockets.
//
//   serverInfo   {"op":"serverInfo","name":..,"capabilities":["time"],"supportedEncodings":[],
//                 "metadata":{..},"sessionId":..}
//   advertise    {"op":"advertise","channels":[{"id","topic","encoding","schemaName","schema",
//                 "schemaEncoding"}]}
//   status       {"op":"status","level":0|1|2,"message":..}   (info, warning, error)
//   subscribe    {"op":"subscribe","subscriptions":[{"id":SUB,"channelId":CH},...]}
//   unsubscribe  {"op":"unsubscribe","subscriptionIds":[SUB,...]}
//   message data (binary) opcode 0x01, uint32 subscription id, uint64 receive time [ns], payload
//                (little endian)
//   time (binary) opcode 0x02, uint64 the server's time [ns] (capability "time": the client's
//                timeline follows it, and the message-data times are on the same clock)

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

namespace palm::foxglove {

inline constexpr char kSubprotocol[] = "foxglove.websocket.v1";

struct Channel {
  std::uint32_t id = 0;
  std::string topic;
  std::string encoding;         // "cdr", "json"
  std::string schema_name;      // "palm::ObjectState", "foxglove.SceneUpdate"
  std::string schema;           // the schema's text (IDL, JSON Schema)
  std::string schema_encoding;  // "omgidl", "jsonschema"
};

/// `capabilities`: e.g. {"time"}; `metadata`: string pairs the client shows (palm's version, ...).
std::string ServerInfoJson(const std::string& name, const std::string& session_id,
                           const std::vector<std::string>& capabilities = {},
                           const std::map<std::string, std::string>& metadata = {});
std::string AdvertiseJson(const std::vector<Channel>& channels);
enum class StatusLevel { kInfo = 0, kWarning = 1, kError = 2 };
std::string StatusJson(StatusLevel level, const std::string& message);
/// The binary message-data frame of one message for one subscription.
std::vector<std::uint8_t> MessageDataFrame(std::uint32_t subscription,
                                           std::uint64_t receive_time_ns,
                                           const std::uint8_t* payload, std::size_t size);

/// The binary time frame (capability "time").
std::vector<std::uint8_t> TimeFrame(std::uint64_t time_ns);

/// A client's request, parsed.
struct ClientRequest {
  enum class Op { kSubscribe, kUnsubscribe, kOther };
  Op op = Op::kOther;
  std::string op_name;                                             // as sent
  std::vector<std::pair<std::uint32_t, std::uint32_t>> subscribe;  // (subscription, channel)
  std::vector<std::uint32_t> unsubscribe;                          // subscription ids
};
/// Parses a client's text frame. @throws std::invalid_argument with the reason (not JSON, nested
/// deeper than 16, no "op", a field of the wrong type, an id out of uint32 range).
ClientRequest ParseClientRequest(const std::string& text);

/// One client's subscriptions: subscription id -> channel id.
class Subscriptions {
 public:
  /// Applies a request against the advertised channel ids; returns one error line per refused
  /// entry (an unknown channel, a subscription id already in use, an unknown subscription id).
  std::vector<std::string> Apply(const ClientRequest& r, const std::set<std::uint32_t>& channels);
  /// The subscription ids of `channel` (usually none or one).
  std::vector<std::uint32_t> Of(std::uint32_t channel) const;
  std::size_t size() const { return by_id_.size(); }

 private:
  std::map<std::uint32_t, std::uint32_t> by_id_;
};

/// The newest sample of each instance of the latched channels (those of TRANSIENT_LOCAL topics:
/// what DDS hands a reader that joins late, the server hands a subscription that comes late).
/// An instance that ends (disposed, its writer gone) is forgotten.
class Latched {
 public:
  struct Sample {
    std::uint64_t time_ns = 0;
    std::vector<std::uint8_t> data;
  };
  void Put(std::uint32_t channel, const std::string& key, std::uint64_t time_ns,
           const std::uint8_t* data, std::size_t size);
  void Erase(std::uint32_t channel, const std::string& key);
  /// The samples of `channel`, in key order.
  std::vector<const Sample*> Of(std::uint32_t channel) const;
  std::size_t size() const;

 private:
  std::map<std::uint32_t, std::map<std::string, Sample>> by_channel_;
};

}  // namespace palm::foxglove
