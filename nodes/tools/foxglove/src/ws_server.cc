// Compiled as C++17: websocketpp 0.8 does not build as C++20 (see CMakeLists.txt).
#define ASIO_STANDALONE
#include "palm/foxglove/ws_server.h"

#include <atomic>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

namespace palm::foxglove {

using Server = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;

struct WsServer::Impl {
  Server server;
  std::string subprotocol;
  WsCallbacks cb;
  std::thread io;
  std::mutex mutex;  // the maps
  std::map<ClientId, Hdl> clients;
  std::map<Hdl, ClientId, std::owner_less<Hdl>> ids;
  ClientId next = 1;

  ClientId IdOf(Hdl h) {
    std::lock_guard lock(mutex);
    auto it = ids.find(h);
    return it == ids.end() ? 0 : it->second;
  }
  // Every send runs on the I/O thread (posted, in order): no other thread takes websocketpp's
  // locks, which its handlers hold while they call back into palm (a send from a DDS listener
  // under palm's lock and a close handler waiting for that lock deadlocked).
  bool Send(ClientId client, std::string payload, websocketpp::frame::opcode::value op) {
    Hdl h;
    {
      std::lock_guard lock(mutex);
      auto it = clients.find(client);
      if (it == clients.end()) return false;
      h = it->second;
    }
    asio::post(server.get_io_service(), [this, h, payload = std::move(payload), op] {
      websocketpp::lib::error_code ec;
      auto con = server.get_con_from_hdl(h, ec);
      if (ec || con->get_state() != websocketpp::session::state::open ||
          con->get_buffered_amount() > max_queue_bytes) {
        ++dropped;
        return;
      }
      if (con->send(payload, op)) ++dropped;
    });
    return true;
  }
  std::atomic<std::uint64_t> dropped{0};
  std::atomic<bool> stopping{false};  // the pending accept's abort at shutdown is no bad client
};

WsServer::WsServer(const std::string& address, std::uint16_t port, std::string subprotocol,
                   WsCallbacks cb)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.subprotocol = std::move(subprotocol);
  m.cb = std::move(cb);
  Server& s = m.server;
  s.clear_access_channels(websocketpp::log::alevel::all);
  s.clear_error_channels(websocketpp::log::elevel::all);
  s.set_error_channels(websocketpp::log::elevel::fatal);
  s.init_asio();
  s.set_reuse_addr(true);
  s.set_max_message_size(1u << 16);  // a client sends small JSON requests only
  s.set_validate_handler([&m](Hdl h) {
    auto con = m.server.get_con_from_hdl(h);
    for (const auto& p : con->get_requested_subprotocols()) {
      if (p == m.subprotocol) {
        con->select_subprotocol(p);
        return true;
      }
    }
    return false;  // HTTP 400: not our protocol
  });
  if (m.cb.on_http_get) {
    // A request without an upgrade: palm's page (or 404); other methods get 405.
    s.set_http_handler([&m](Hdl h) {
      auto con = m.server.get_con_from_hdl(h);
      namespace code = websocketpp::http::status_code;
      if (con->get_request().get_method() != "GET") {
        con->set_status(code::method_not_allowed);
        con->append_header("Allow", "GET");
        return;
      }
      std::string type = "text/plain; charset=utf-8";
      std::string body = m.cb.on_http_get(con->get_resource(), type);
      if (body.empty()) {
        con->set_status(code::not_found);
        con->set_body("not found: " + con->get_resource() + "\n");
        con->append_header("Content-Type", "text/plain; charset=utf-8");
        return;
      }
      con->set_status(code::ok);
      con->append_header("Content-Type", type);
      con->append_header("Cache-Control", "no-store");
      con->set_body(std::move(body));
    });
  }
  s.set_open_handler([&m](Hdl h) {
    ClientId id = 0;
    {
      std::lock_guard lock(m.mutex);
      id = m.next++;
      m.clients[id] = h;
      m.ids[h] = id;
    }
    std::string remote;
    websocketpp::lib::error_code ec;
    auto con = m.server.get_con_from_hdl(h, ec);
    if (!ec) remote = con->get_remote_endpoint();
    if (m.cb.on_open) m.cb.on_open(id, remote);
  });
  s.set_fail_handler([&m](Hdl h) {
    if (m.stopping) return;
    websocketpp::lib::error_code ec;
    auto con = m.server.get_con_from_hdl(h, ec);
    if (!ec && m.cb.on_refused)
      m.cb.on_refused(con->get_remote_endpoint(), con->get_ec().message());
  });
  s.set_close_handler([&m](Hdl h) {
    websocketpp::lib::error_code ec;
    auto con = m.server.get_con_from_hdl(h, ec);
    if (!ec && m.cb.on_refused) {
      // Ended by an error of its own (a malformed frame: closed by us with a protocol-level code).
      namespace status = websocketpp::close::status;
      const auto code = con->get_local_close_code();
      if (con->get_ec()) {
        m.cb.on_refused(con->get_remote_endpoint(), con->get_ec().message());
      } else if (code == status::protocol_error || code == status::unsupported_data ||
                 code == status::invalid_payload || code == status::message_too_big) {
        m.cb.on_refused(con->get_remote_endpoint(),
                        "closed (" + std::to_string(code) + "): " + con->get_local_close_reason());
      }
    }
    ClientId id = 0;
    {
      std::lock_guard lock(m.mutex);
      auto it = m.ids.find(h);
      if (it == m.ids.end()) return;
      id = it->second;
      m.clients.erase(id);
      m.ids.erase(it);
    }
    if (m.cb.on_close) m.cb.on_close(id);
  });
  s.set_message_handler([&m](Hdl h, Server::message_ptr msg) {
    const ClientId id = m.IdOf(h);
    if (id == 0) return;
    if (msg->get_opcode() == websocketpp::frame::opcode::text) {
      if (m.cb.on_text) m.cb.on_text(id, msg->get_payload());
    } else if (m.cb.on_binary) {
      const std::string& p = msg->get_payload();
      m.cb.on_binary(id, std::vector<std::uint8_t>(p.begin(), p.end()));
    }
  });
  websocketpp::lib::error_code ec;
  const auto ip = asio::ip::make_address(address, ec);
  if (ec) throw std::runtime_error("WebSocket address '" + address + "': " + ec.message());
  s.listen(asio::ip::tcp::endpoint(ip, port), ec);
  if (ec) {
    throw std::runtime_error("cannot listen on " + address + ":" + std::to_string(port) + ": " +
                             ec.message());
  }
  s.start_accept(ec);
  if (ec) throw std::runtime_error("cannot accept WebSocket connections: " + ec.message());
  m.io = std::thread([&m] {
    for (;;) {
      try {
        m.server.run();
        return;
      } catch (const std::exception& e) {
        // A handler's exception: the connection it came from is dropped by websocketpp; serve on.
        if (m.cb.on_refused) m.cb.on_refused("(I/O thread)", std::string("exception: ") + e.what());
      }
    }
  });
}

WsServer::~WsServer() {
  Impl& m = *impl_;
  m.stopping = true;
  asio::post(m.server.get_io_service(), [&m] {
    websocketpp::lib::error_code ec;
    m.server.stop_listening(ec);
    std::map<ClientId, Hdl> clients;
    {
      std::lock_guard lock(m.mutex);
      clients = m.clients;
    }
    for (auto& [id, h] : clients)
      m.server.close(h, websocketpp::close::status::going_away, "bye", ec);
  });
  // Give the closes a moment on the I/O thread, then stop it whatever the clients do.
  asio::steady_timer timer(m.server.get_io_service(), std::chrono::milliseconds(200));
  timer.async_wait([&m](const websocketpp::lib::error_code&) { m.server.stop(); });
  if (m.io.joinable()) m.io.join();
}

std::uint16_t WsServer::port() const {
  websocketpp::lib::error_code ec;
  const auto ep = impl_->server.get_local_endpoint(ec);
  return ec ? 0 : ep.port();
}

bool WsServer::SendText(ClientId client, const std::string& text) {
  return impl_->Send(client, text, websocketpp::frame::opcode::text);
}

bool WsServer::SendBinary(ClientId client, const std::vector<std::uint8_t>& data) {
  return impl_->Send(client, std::string(data.begin(), data.end()),
                     websocketpp::frame::opcode::binary);
}

std::uint64_t WsServer::dropped() const {
  return impl_->dropped.load();
}

}  // namespace palm::foxglove
