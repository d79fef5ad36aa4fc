// palm_foxglove: palm's topics live in Foxglove, over the Foxglove WebSocket protocol
// (foxglove.websocket.v1). Every palm topic of a domain (either DDS vendor) is a channel with the
// MCAP recordings' schema (encoding omgidl: the text of idl/palm.idl, named palm::Type) and its
// messages are the CDR bytes as a DDS writer sends them (encoding cdr); channel "palm/scene" is
// the hand as a foxglove.SceneUpdate (JSON), built from the descriptors and states at --scene-rate
// (palm/foxglove/scene.h). Clients subscribe and unsubscribe per channel; a malformed request,
// an unknown channel or subscription id, or a binary frame (client publishing is not offered) is
// answered with a status message of level error and counted.
//
//   palm_foxglove --config SCENARIO [--dds fastdds|cyclone] [--domain ID] [--network ...]
//                 [--address 127.0.0.1] [--port 8765] [--scene-rate HZ] [--duration S]
//
// Logs "palm_foxglove: serving ws://ADDRESS:PORT" once it listens (--port 0: a free port) and
// prints one JSON line at the end: {"palm_foxglove":{"clients":N,"messages_sent":N,
// "scenes_sent":N,"bad_requests":N,"frames_dropped":N,"bad_connections":N}} (bad connections:
// handshakes refused, connections ended by a malformed frame).

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include "palm/cdr.h"
#include "palm/common/flags.h"
#include "palm/common/json.h"
#include "palm/foxglove/protocol.h"
#include "palm/foxglove/scene.h"
#include "palm/foxglove/ws_server.h"
#include "palm/hand/scenario.h"
#include "palm/messages.h"
#include "palm/record/idl_text.h"
#include "palm/transport/participant_flags.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"

namespace palm {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

constexpr char kSceneTopic[] = "palm/scene";

// The clients, their subscriptions, and what goes to them. Callbacks of the WebSocket thread and
// the DDS listeners meet here, under one mutex.
class Bridge {
 public:
  explicit Bridge(const hand::Scenario& s) : scene_(s.world.object.shape) {}

  void Start(foxglove::WsServer* ws) { ws_ = ws; }
  std::uint32_t AddChannel(foxglove::Channel c) {
    std::lock_guard lock(mutex_);
    c.id = static_cast<std::uint32_t>(channels_.size() + 1);
    ids_.insert(c.id);
    channels_.push_back(std::move(c));
    return channels_.back().id;
  }

  void OnOpen(foxglove::ClientId id, const std::string& remote) {
    std::string advertise;
    {
      std::lock_guard lock(mutex_);
      clients_[id];
      ++clients_seen_;
      advertise = foxglove::AdvertiseJson(channels_);
    }
    std::fprintf(stderr, "palm_foxglove: client %llu from %s\n", static_cast<unsigned long long>(id),
                 remote.c_str());
    ws_->SendText(id, foxglove::ServerInfoJson("palm_foxglove", std::to_string(NowNs())));
    ws_->SendText(id, advertise);
  }
  void OnClose(foxglove::ClientId id) {
    std::lock_guard lock(mutex_);
    clients_.erase(id);
  }
  void OnText(foxglove::ClientId id, const std::string& text) {
    std::vector<std::string> errors;
    try {
      const foxglove::ClientRequest r = foxglove::ParseClientRequest(text);
      if (r.op == foxglove::ClientRequest::Op::kOther) {
        errors.push_back("operation '" + r.op_name + "' is not offered by palm_foxglove");
      } else {
        std::lock_guard lock(mutex_);
        auto c = clients_.find(id);
        if (c == clients_.end()) return;
        errors = c->second.Apply(r, ids_);
      }
    } catch (const std::exception& e) {
      errors.push_back(e.what());
    }
    Refuse(id, errors);
  }
  void OnRefused(const std::string& remote, const std::string& why) {
    if (++bad_connections_ <= 20) {
      std::fprintf(stderr, "palm_foxglove: connection from %s refused or ended: %s\n", remote.c_str(),
                   why.c_str());
    }
  }
  void OnBinary(foxglove::ClientId id, const std::vector<std::uint8_t>&) {
    Refuse(id, {"binary frames (client publishing) are not offered by palm_foxglove"});
  }

  /// A message of `channel`: its frame to every subscription of it. Queued under the lock, as the
  /// answers to requests are, so that no frame of a subscription a request ended follows its answer.
  void Publish(std::uint32_t channel, const std::uint8_t* data, std::size_t size, bool scene) {
    const auto now = static_cast<std::uint64_t>(NowNs());
    std::lock_guard lock(mutex_);
    for (const auto& [client, subs] : clients_) {
      for (std::uint32_t sub : subs.Of(channel)) {
        if (ws_->SendBinary(client, foxglove::MessageDataFrame(sub, now, data, size))) {
          ++(scene ? scenes_sent_ : messages_sent_);
        } else {
          ++dropped_;
        }
      }
    }
  }

  template <class F>
  void WithScene(F&& f) {
    std::lock_guard lock(scene_mutex_);
    f(scene_);
  }

  void Report(core::JsonWriter& j) {
    std::lock_guard lock(mutex_);
    j.Field("clients", clients_seen_).Field("messages_sent", messages_sent_.load());
    j.Field("scenes_sent", scenes_sent_.load()).Field("bad_requests", bad_requests_.load());
    j.Field("frames_dropped", dropped_.load() + ws_->dropped()).Field("bad_connections", bad_connections_.load());
  }

 private:
  void Refuse(foxglove::ClientId id, const std::vector<std::string>& errors) {
    std::lock_guard lock(mutex_);
    for (const auto& e : errors) {
      if (++bad_requests_ <= 20) {
        std::fprintf(stderr, "palm_foxglove: client %llu: refused: %s\n",
                     static_cast<unsigned long long>(id), e.c_str());
      }
      ws_->SendText(id, foxglove::StatusJson(foxglove::StatusLevel::kError, e));
    }
  }

  foxglove::WsServer* ws_ = nullptr;
  std::mutex mutex_;
  std::vector<foxglove::Channel> channels_;
  std::set<std::uint32_t> ids_;
  std::map<foxglove::ClientId, foxglove::Subscriptions> clients_;
  std::uint64_t clients_seen_ = 0;
  std::atomic<std::uint64_t> messages_sent_{0}, scenes_sent_{0}, bad_requests_{0}, dropped_{0},
      bad_connections_{0};
  std::mutex scene_mutex_;
  foxglove::HandScene scene_;
};

constexpr const char* kSummary =
    "Serves palm's topics on the Foxglove WebSocket protocol (omgidl schemas, cdr messages) and the "
    "hand as a foxglove.SceneUpdate, for a live view in Foxglove.";

int Main(int argc, char** argv) {
  transport::ParticipantOptions o;
  o.backend = transport::Backend::kCyclone;
  o.name = "palm_foxglove";
  std::string config, address = "127.0.0.1";
  long port = 8765;
  double scene_rate = 30.0, duration = 0.0;
  core::Flags flags("palm_foxglove", kSummary);
  flags.Add("--config", "SCENARIO", "the scenario (the object's shape for the scene; required)",
            [&](const std::string& v) { config = v; });
  transport::AddParticipantFlags(flags, &o);
  flags.Add("--address", "IP", "the address to listen on (default 127.0.0.1; 0.0.0.0: every one)",
            [&](const std::string& v) { address = v; });
  flags.Add("--port", "N", "the TCP port, 0..65535 (default 8765; 0: a free one)",
            [&](const std::string& v) { port = core::ParseCount("--port", v, 0, 65535); });
  flags.Add("--scene-rate", "HZ", "scene updates per second, 0.1..200 (default 30)",
            [&](const std::string& v) { scene_rate = core::ParseDoubleIn("--scene-rate", v, 0.1, 200); });
  flags.Add("--duration", "SECONDS", "stop after this long (default: until SIGINT or SIGTERM)",
            [&](const std::string& v) { duration = core::ParseDoubleIn("--duration", v, 0, 1e7); });
  if (!flags.Parse(argc, argv)) return 0;
  if (config.empty()) throw std::invalid_argument("--config SCENARIO is required");
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const hand::Scenario scenario = hand::LoadScenario(config);

  Bridge bridge(scenario);
  std::map<std::string, std::uint32_t> channel_of;
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char*) {
    using M = decltype(type);
    channel_of[topic] = bridge.AddChannel({0, topic, "cdr", msg::TypeName<M>(), record::kPalmIdl, "omgidl"});
  });
  const std::uint32_t scene_channel = bridge.AddChannel(
      {0, kSceneTopic, "json", foxglove::kSceneSchemaName, foxglove::SceneUpdateJsonSchema(), "jsonschema"});

  foxglove::WsServer ws(address, static_cast<std::uint16_t>(port), foxglove::kSubprotocol,
                        {.on_open = [&](foxglove::ClientId id, const std::string& r) { bridge.OnOpen(id, r); },
                         .on_close = [&](foxglove::ClientId id) { bridge.OnClose(id); },
                         .on_text = [&](foxglove::ClientId id, const std::string& t) { bridge.OnText(id, t); },
                         .on_binary = [&](foxglove::ClientId id, const std::vector<std::uint8_t>& b) {
                           bridge.OnBinary(id, b);
                         },
                         .on_refused = [&](const std::string& remote, const std::string& why) {
                           bridge.OnRefused(remote, why);
                         }});
  bridge.Start(&ws);

  // Secured, the live view reads as the monitor does (read everything, write nothing).
  o.security.identity = "monitor";
  auto p = transport::Participant::Create(o);
  std::vector<std::shared_ptr<void>> readers;
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char* profile) {
    using M = decltype(type);
    const std::uint32_t channel = channel_of.at(topic);
    transport::ReaderCallbacks<M> cb;
    cb.on_data = [&bridge, channel](const M& m, const transport::SampleInfo&) {
      const auto bytes = msg::EncodeCdr(m);
      bridge.Publish(channel, bytes.data(), bytes.size(), false);
      if constexpr (std::is_same_v<M, msg::ObjectState>) {
        bridge.WithScene([&](foxglove::HandScene& s) { s.OnObject(m); });
      } else if constexpr (std::is_same_v<M, msg::JointState>) {
        bridge.WithScene([&](foxglove::HandScene& s) { s.OnJoints(m); });
      } else if constexpr (std::is_same_v<M, msg::FingerDescriptor>) {
        bridge.WithScene([&](foxglove::HandScene& s) { s.OnDescriptor(m); });
      } else if constexpr (std::is_same_v<M, msg::FingerState>) {
        if (m.mode == msg::FingerMode::kLeaving) {
          bridge.WithScene([&](foxglove::HandScene& s) { s.OnFingerGone(m.finger_id); });
        }
      }
    };
    if constexpr (std::is_same_v<M, msg::FingerDescriptor>) {
      cb.on_instance_end = [&bridge](const M& key, transport::InstanceEnd) {
        bridge.WithScene([&](foxglove::HandScene& s) { s.OnFingerGone(key.finger_id); });
      };
    }
    readers.push_back(std::shared_ptr<void>(
        p->CreateReader<M>(topic, profile, std::move(cb), {.partition = topics::WatchPartition(topic)})));
  });
  std::fprintf(stderr, "palm_foxglove: serving ws://%s:%u (domain %d, %s)\n", address.c_str(), ws.port(),
               o.domain_id, std::string(transport::ToString(o.backend)).c_str());

  const auto start = std::chrono::steady_clock::now();
  const auto period = std::chrono::duration<double>(1.0 / scene_rate);
  auto next = start;
  while (!g_stop) {
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
    std::this_thread::sleep_until(next);
    std::string scene;
    bridge.WithScene([&](foxglove::HandScene& s) { scene = s.Update(NowNs()); });
    bridge.Publish(scene_channel, reinterpret_cast<const std::uint8_t*>(scene.data()), scene.size(), true);
    const auto now = std::chrono::steady_clock::now();
    if (duration > 0 && now - start >= std::chrono::duration<double>(duration)) break;
    if (now > next + std::chrono::seconds(1)) next = now;  // a stalled host: no burst of scenes
    p->RethrowListenerError();
  }
  readers.clear();  // no listener runs on the bridge past here
  core::JsonWriter j;
  j.BeginObject().Key("palm_foxglove").BeginObject();
  bridge.Report(j);
  j.EndObject().EndObject();
  std::printf("%s\n", j.str().c_str());
  return 0;
}

}  // namespace
}  // namespace palm

int main(int argc, char** argv) {
  return palm::transport::RunTool("palm_foxglove", [&] { return palm::Main(argc, argv); });
}
