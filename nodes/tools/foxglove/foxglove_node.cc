// palm_foxglove: palm's topics live in Foxglove, over the Foxglove WebSocket protocol
// (foxglove.websocket.v1). Every palm topic of a domain (either DDS vendor) is a channel with the
// MCAP recordings' schema (encoding omgidl: the text of idl/palm.idl, named palm::Type) and its
// messages are the CDR bytes as a DDS writer sends them (encoding cdr); channel "palm/scene" is
// the hand as a foxglove.SceneUpdate (JSON), built from the descriptors and states at --scene-rate
// (palm/foxglove/scene.h). Clients subscribe and unsubscribe per channel; a malformed request,
// an unknown channel or subscription id, or a binary frame (client publishing is not offered) is
// answered with a status message of level error and counted.
//
// Latched channels: the TRANSIENT_LOCAL topics (palm/finger/descriptor, palm/diagnostics) keep
// the newest sample of each instance (finger, node); a subscription to one gets them at once,
// however late it comes (an instance disposed or without a writer is forgotten).
// Time (capability "time"): the server's time is the world's clock, step x --period of the newest
// palm/object/state (the live world's in a run, the recording's in a replay), sent to every client
// as it advances (at most at --scene-rate) and on connecting; every message is stamped with its
// own step on that clock (a message of step 0, a descriptor say, with the world's time then).
//
//   palm_foxglove --config SCENARIO [--dds fastdds|cyclone] [--domain ID] [--network ...]
//                 [--address 127.0.0.1] [--port 8765] [--scene-rate HZ] [--period S]
//                 [--duration S]
//
// A plain HTTP GET of / on the same port returns palm's page (palm/foxglove/page.h: the hand drawn
// live in a browser from this server's channels); other paths get 404.
//
// Logs "palm_foxglove: serving ws://ADDRESS:PORT" once it listens (--port 0: a free port) and
// prints one JSON line at the end: {"palm_foxglove":{"clients":N,"messages_sent":N,
// "scenes_sent":N,"latched_sent":N,"times_sent":N,"bad_requests":N,"frames_dropped":N,
// "bad_connections":N}} (bad connections: handshakes refused, connections ended by a malformed
// frame).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <thread>

#include "palm/cdr.h"
#include "palm/common/flags.h"
#include "palm/common/json.h"
#include "palm/foxglove/page.h"
#include "palm/foxglove/protocol.h"
#include "palm/foxglove/scene.h"
#include "palm/foxglove/ws_server.h"
#include "palm/hand/scenario.h"
#include "palm/messages.h"
#include "palm/record/idl_text.h"
#include "palm/record/version.h"
#include "palm/transport/participant_flags.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"

namespace palm {
namespace {

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

constexpr char kSceneTopic[] = "palm/scene";

/// The TRANSIENT_LOCAL topics' reader profiles: their channels are latched.
bool IsLatched(std::string_view profile) {
  return profile == topics::kDescriptorProfile || profile == topics::kDiagnosticsProfile;
}

// The clients, their subscriptions, and what goes to them. Callbacks of the WebSocket thread and
// the DDS listeners meet here, under one mutex.
class Bridge {
 public:
  Bridge(const hand::Scenario& s, double period_s)
      : period_ns_(static_cast<std::uint64_t>(period_s * 1e9 + 0.5)),
        scene_(s.world.object.shape) {}

  void Start(foxglove::WsServer* ws) { ws_ = ws; }
  std::uint32_t AddChannel(foxglove::Channel c, bool latched = false) {
    std::lock_guard lock(mutex_);
    c.id = static_cast<std::uint32_t>(channels_.size() + 1);
    ids_.insert(c.id);
    if (latched) latched_channels_.insert(c.id);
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
    std::fprintf(stderr, "palm_foxglove: client %llu from %s\n",
                 static_cast<unsigned long long>(id), remote.c_str());
    std::lock_guard lock(mutex_);  // no time frame of the world's before the server's info
    ws_->SendText(id, foxglove::ServerInfoJson(
                          "palm_foxglove", std::to_string(NowNs()), {"time"},
                          {{"clock", "world step x period"},
                           {"period_s", std::to_string(1e-9 * static_cast<double>(period_ns_))},
                           {"palm_version", record::PalmVersion()},
                           {"palm_commit", record::PalmCommit()}}));
    ws_->SendText(id, advertise);
    const std::int64_t t = world_ns_.load();
    if (t >= 0 && ws_->SendBinary(id, foxglove::TimeFrame(static_cast<std::uint64_t>(t))))
      ++times_sent_;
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
        std::set<std::uint32_t> before;
        for (const auto& [sub, ch] : r.subscribe) {
          if (!c->second.Of(ch).empty()) before.insert(sub);
        }
        errors = c->second.Apply(r, ids_);
        // A new subscription to a latched channel: its instances' newest samples at once (under
        // the lock: before any newer sample Publish queues).
        for (const auto& [sub, ch] : r.subscribe) {
          if (latched_channels_.count(ch) == 0 || before.count(sub) != 0) continue;
          const auto subs = c->second.Of(ch);
          if (std::find(subs.begin(), subs.end(), sub) == subs.end()) continue;
          for (const auto* l : latched_.Of(ch)) {
            if (ws_->SendBinary(id, foxglove::MessageDataFrame(sub, l->time_ns, l->data.data(),
                                                               l->data.size()))) {
              ++latched_sent_;
            }
          }
        }
      }
    } catch (const std::exception& e) {
      errors.push_back(e.what());
    }
    Refuse(id, errors);
  }
  void OnRefused(const std::string& remote, const std::string& why) {
    if (++bad_connections_ <= 20) {
      std::fprintf(stderr, "palm_foxglove: connection from %s refused or ended: %s\n",
                   remote.c_str(), why.c_str());
    }
  }
  void OnBinary(foxglove::ClientId id, const std::vector<std::uint8_t>&) {
    Refuse(id, {"binary frames (client publishing) are not offered by palm_foxglove"});
  }

  /// The world's clock [ns] at `step`.
  std::uint64_t AtStep(std::uint64_t step) const { return step * period_ns_; }
  /// The world's clock now (the newest object state's step), -1 before the first.
  std::int64_t WorldNs() const { return world_ns_.load(); }
  /// The newest object state's step: the world's clock advances (never back: an older sample
  /// late is no step back).
  void OnWorldStep(std::uint64_t step) {
    const auto t = static_cast<std::int64_t>(AtStep(step));
    std::int64_t old = world_ns_.load();
    while (t > old && !world_ns_.compare_exchange_weak(old, t)) {
    }
  }
  /// Sends the world's clock to every client when it advanced since the last call.
  void SendTime() {
    const std::int64_t t = world_ns_.load();
    if (t < 0 || t == time_sent_) return;
    time_sent_ = t;
    const auto frame = foxglove::TimeFrame(static_cast<std::uint64_t>(t));
    std::lock_guard lock(mutex_);
    for (const auto& [client, subs] : clients_) {
      if (ws_->SendBinary(client, frame)) ++times_sent_;
    }
  }

  /// A message of `channel` at `time_ns` (the world's clock): its frame to every subscription of
  /// it. Queued under the lock, as the answers to requests are, so that no frame of a subscription
  /// a request ended follows its answer. `latch_key`: the instance of a latched channel.
  void Publish(std::uint32_t channel, std::uint64_t time_ns, const std::uint8_t* data,
               std::size_t size, bool scene, const std::string* latch_key = nullptr) {
    std::lock_guard lock(mutex_);
    if (latch_key != nullptr) latched_.Put(channel, *latch_key, time_ns, data, size);
    for (const auto& [client, subs] : clients_) {
      for (std::uint32_t sub : subs.Of(channel)) {
        if (ws_->SendBinary(client, foxglove::MessageDataFrame(sub, time_ns, data, size))) {
          ++(scene ? scenes_sent_ : messages_sent_);
        } else {
          ++dropped_;
        }
      }
    }
  }

  /// An instance of a latched channel ended: a later subscription no longer gets it.
  void Unlatch(std::uint32_t channel, const std::string& key) {
    std::lock_guard lock(mutex_);
    latched_.Erase(channel, key);
  }

  template <class F>
  void WithScene(F&& f) {
    std::lock_guard lock(scene_mutex_);
    f(scene_);
  }

  void Report(core::JsonWriter& j) {
    std::lock_guard lock(mutex_);
    j.Field("clients", clients_seen_).Field("messages_sent", messages_sent_.load());
    j.Field("scenes_sent", scenes_sent_.load()).Field("latched_sent", latched_sent_.load());
    j.Field("times_sent", times_sent_.load()).Field("bad_requests", bad_requests_.load());
    j.Field("frames_dropped", dropped_.load() + ws_->dropped())
        .Field("bad_connections", bad_connections_.load());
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

  const std::uint64_t period_ns_;
  std::atomic<std::int64_t> world_ns_{-1};
  std::int64_t time_sent_ = -1;  // the main loop's only
  foxglove::WsServer* ws_ = nullptr;
  std::mutex mutex_;
  std::set<std::uint32_t> latched_channels_;
  foxglove::Latched latched_;
  std::vector<foxglove::Channel> channels_;
  std::set<std::uint32_t> ids_;
  std::map<foxglove::ClientId, foxglove::Subscriptions> clients_;
  std::uint64_t clients_seen_ = 0;
  std::atomic<std::uint64_t> messages_sent_{0}, scenes_sent_{0}, latched_sent_{0}, times_sent_{0},
      bad_requests_{0}, dropped_{0}, bad_connections_{0};
  std::mutex scene_mutex_;
  foxglove::HandScene scene_;
};

constexpr const char* kSummary =
    "Serves palm's topics on the Foxglove WebSocket protocol (omgidl schemas, cdr messages) and "
    "the "
    "hand as a foxglove.SceneUpdate, for a live view in Foxglove.";

int Main(int argc, char** argv) {
  // Secured, the live view reads as the monitor does (read everything, write nothing).
  transport::Tool tool("palm_foxglove", "monitor", kSummary);
  const transport::ParticipantOptions& o = tool.options;
  core::Flags& flags = tool.flags;
  std::string config, address = "127.0.0.1";
  long port = 8765;
  double scene_rate = 30.0, period = 0.0;
  flags.Add("--config", "SCENARIO", "the scenario (the object's shape for the scene; required)",
            [&](const std::string& v) { config = v; });
  tool.AddParticipantFlags();
  flags.Add("--address", "IP", "the address to listen on (default 127.0.0.1; 0.0.0.0: every one)",
            [&](const std::string& v) { address = v; });
  flags.Add("--port", "N", "the TCP port, 0..65535 (default 8765; 0: a free one)",
            [&](const std::string& v) { port = core::ParseCount("--port", v, 0, 65535); });
  flags.Add(
      "--scene-rate", "HZ", "scene updates per second, 0.1..200 (default 30)",
      [&](const std::string& v) { scene_rate = core::ParseDoubleIn("--scene-rate", v, 0.1, 200); });
  flags.Add("--period", "S",
            "the world's step [s] for its clock (time = step x period), 1e-5..10 (default: the "
            "scenario's time_step)",
            [&](const std::string& v) { period = core::ParseDoubleIn("--period", v, 1e-5, 10); });
  tool.AddDuration();
  if (!tool.Parse(argc, argv)) return 0;
  if (config.empty()) throw std::invalid_argument("--config SCENARIO is required");
  const hand::Scenario scenario = hand::LoadScenario(config);

  if (period <= 0) period = scenario.time_step;
  Bridge bridge(scenario, period);
  std::map<std::string, std::uint32_t> channel_of;
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char* profile) {
    using M = decltype(type);
    channel_of[topic] = bridge.AddChannel(
        {0, topic, "cdr", msg::TypeName<M>(), record::kPalmIdl, "omgidl"}, IsLatched(profile));
  });
  const std::uint32_t scene_channel =
      bridge.AddChannel({0, kSceneTopic, "json", foxglove::kSceneSchemaName,
                         foxglove::SceneUpdateJsonSchema(), "jsonschema"});

  foxglove::WsServer ws(
      address, static_cast<std::uint16_t>(port), foxglove::kSubprotocol,
      {.on_open = [&](foxglove::ClientId id, const std::string& r) { bridge.OnOpen(id, r); },
       .on_close = [&](foxglove::ClientId id) { bridge.OnClose(id); },
       .on_text = [&](foxglove::ClientId id, const std::string& t) { bridge.OnText(id, t); },
       .on_binary = [&](foxglove::ClientId id,
                        const std::vector<std::uint8_t>& b) { bridge.OnBinary(id, b); },
       .on_refused = [&](const std::string& remote,
                         const std::string& why) { bridge.OnRefused(remote, why); },
       .on_http_get =
           [](const std::string& resource, std::string& type) {
             if (resource != "/" && resource != "/index.html") return std::string();
             type = "text/html; charset=utf-8";
             return std::string(foxglove::PageHtml());
           }});
  bridge.Start(&ws);

  auto p = transport::Participant::Create(o);
  std::vector<std::shared_ptr<void>> readers;
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char* profile) {
    using M = decltype(type);
    const std::uint32_t channel = channel_of.at(topic);
    transport::ReaderCallbacks<M> cb;
    const bool latched = IsLatched(profile);
    cb.on_data = [&bridge, channel, latched](const M& m, const transport::SampleInfo&) {
      const auto bytes = msg::EncodeCdr(m);
      if constexpr (std::is_same_v<M, msg::ObjectState>) bridge.OnWorldStep(m.step);
      const std::int64_t world = bridge.WorldNs();
      const std::uint64_t t =
          m.step > 0 || world < 0 ? bridge.AtStep(m.step) : static_cast<std::uint64_t>(world);
      if (latched) {
        const std::string key = msg::KeyText(m);
        bridge.Publish(channel, t, bytes.data(), bytes.size(), false, &key);
      } else {
        bridge.Publish(channel, t, bytes.data(), bytes.size(), false);
      }
      if constexpr (std::is_same_v<M, msg::ObjectState>) {
        bridge.WithScene([&](foxglove::HandScene& s) { s.OnObject(m); });
      } else if constexpr (std::is_same_v<M, msg::JointState>) {
        bridge.WithScene([&](foxglove::HandScene& s) { s.OnJoints(m); });
      } else if constexpr (std::is_same_v<M, msg::FingerDescriptor>) {
        bridge.WithScene([&](foxglove::HandScene& s) { s.OnDescriptor(m); });
      } else if constexpr (std::is_same_v<M, msg::FingerState>) {
        if (m.mode == msg::FingerMode::kLeaving) {
          bridge.WithScene([&](foxglove::HandScene& s) { s.OnFingerGone(m.finger_id); });
        } else {
          bridge.WithScene([&](foxglove::HandScene& s) { s.OnState(m); });
        }
      }
    };
    if constexpr (msg::KeyTraits<M>::kKeyed) {
      if (latched) {
        cb.on_instance_end = [&bridge, channel](const M& key, transport::InstanceEnd) {
          bridge.Unlatch(channel, msg::KeyText(key));
          if constexpr (std::is_same_v<M, msg::FingerDescriptor>) {
            bridge.WithScene([&](foxglove::HandScene& s) { s.OnFingerGone(key.finger_id); });
          }
        };
      }
    }
    readers.push_back(std::shared_ptr<void>(p->CreateReader<M>(
        topic, profile, std::move(cb), {.partition = topics::WatchPartition(topic)})));
  });
  std::fprintf(stderr, "palm_foxglove: serving ws://%s:%u (domain %d, %s)\n", address.c_str(),
               ws.port(), o.domain_id, std::string(transport::ToString(o.backend)).c_str());

  const auto start = std::chrono::steady_clock::now();
  const auto tick = std::chrono::duration<double>(1.0 / scene_rate);
  auto next = start;
  while (!transport::Tool::Stopping()) {
    next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(tick);
    std::this_thread::sleep_until(next);
    bridge.SendTime();
    std::string scene;
    const std::int64_t world = bridge.WorldNs();
    const std::uint64_t t = world < 0 ? 0 : static_cast<std::uint64_t>(world);
    bridge.WithScene(
        [&](foxglove::HandScene& s) { scene = s.Update(static_cast<std::int64_t>(t)); });
    bridge.Publish(scene_channel, t, reinterpret_cast<const std::uint8_t*>(scene.data()),
                   scene.size(), true);
    const auto now = std::chrono::steady_clock::now();
    if (tool.DurationPassed(start)) break;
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
