#pragma once

// A WebSocket server for one subprotocol (websocketpp over standalone Asio, from Debian), behind a
// small interface so that the rest of palm_foxglove knows nothing of websocketpp (whose headers
// need C++17, not C++20). It listens on one address and port, accepts only clients that offer
// the subprotocol (others get HTTP 400), answers plain HTTP GETs through on_http_get, runs its I/O
// on a thread of its own and calls the callbacks there. Sends may come from any thread. No DDS.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace palm::foxglove {

using ClientId = std::uint64_t;

struct WsCallbacks {
  std::function<void(ClientId, const std::string& remote)> on_open;
  std::function<void(ClientId)> on_close;
  std::function<void(ClientId, const std::string& text)> on_text;
  std::function<void(ClientId, const std::vector<std::uint8_t>& data)> on_binary;
  /// A connection refused or ended by an error: a failed handshake (no subprotocol, not HTTP), a
  /// malformed frame. `remote` and the reason.
  std::function<void(const std::string& remote, const std::string& reason)> on_refused;
  /// A plain HTTP GET (no upgrade) of `resource` ("/", "/index.html", ...): the reply's body and
  /// sets `content_type`; an empty body is a 404. Unset: every plain request gets 426 (upgrade).
  std::function<std::string(const std::string& resource, std::string& content_type)> on_http_get;
};

class WsServer {
 public:
  /// Listens on `address`:`port` (port 0: any free port, see port()) for clients offering
  /// `subprotocol`. @throws std::runtime_error when it cannot listen (the address in use, ...).
  WsServer(const std::string& address, std::uint16_t port, std::string subprotocol, WsCallbacks cb);
  /// Closes every connection and stops the I/O thread.
  ~WsServer();
  WsServer(const WsServer&) = delete;
  WsServer& operator=(const WsServer&) = delete;

  std::uint16_t port() const;
  /// Queues a text or binary frame to a client, sent in order on the I/O thread; false when the
  /// client is gone. A frame for a client whose queue holds more than `max_queue_bytes` already is
  /// dropped there and counted in dropped() (a slow client loses frames, the others go on).
  bool SendText(ClientId client, const std::string& text);
  bool SendBinary(ClientId client, const std::vector<std::uint8_t>& data);
  std::uint64_t dropped() const;
  static constexpr std::size_t max_queue_bytes = 8u << 20;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace palm::foxglove
