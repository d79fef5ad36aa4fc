#include "palm/monitor/book.h"

#include <algorithm>
#include <cstdio>
#include <limits>
#include <utility>

#include "palm/common/json.h"

namespace palm::monitor {
namespace {

constexpr double kNs = 1e-9;

double Quantile(std::vector<double>& v, double q) {
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
  return v[k];
}

const char* EndName(End e) {
  return e == End::kDisposed ? "disposed" : "lease lost";
}

// The short name of a per-finger topic (its last path element): "palm/finger/state" -> "state".
std::string Short(const std::string& topic) {
  const auto slash = topic.rfind('/');
  return slash == std::string::npos ? topic : topic.substr(slash + 1);
}

}  // namespace

const char* LoopMeasures(const std::string& node) {
  return node.rfind("palm_world", 0) == 0 ? "period" : "compute";
}

std::string SenderOf(const std::string& topic, std::optional<std::uint32_t> finger) {
  if (topic == "palm/finger/command" || topic == "palm/grasp/feasibility")
    return "palm_coordinator";
  if (topic == "palm/finger/joint_state" || topic == "palm/object/state") return "palm_world";
  if (topic == "palm/object/wrench" || topic == "palm/object/reference") return "palm_planner";
  if (topic == "palm/diagnostics") return "every node";
  if (finger) return "palm_finger_" + std::to_string(*finger);
  return "?";
}

Book::Book(BookOptions options, Clock clock)
    : options_(options), clock_(std::move(clock)), window_start_ns_(clock_()) {}

Book::Entry& Book::At(const std::string& topic, std::optional<std::uint32_t> finger) {
  return entries_[{topic, finger ? static_cast<std::int64_t>(*finger) : -1}];
}

void Book::Receive(Entry& e, std::uint64_t step, std::int64_t publish_ns, std::int64_t now) {
  ++e.samples;
  ++e.window;
  e.last_step = step;
  e.last_receipt_ns = now;
  e.ended.reset();
  if (publish_ns > 0) {
    const double latency = static_cast<double>(now - publish_ns) * kNs;
    // A latched sample may have been written long before this reader matched: no latency, but a
    // stamp ahead of its receipt still is.
    if (!e.latched && e.latencies.size() < 100000) e.latencies.push_back(latency);
    e.most_ahead_s = std::max(e.most_ahead_s, -latency);
  }
}

void Book::OnSample(const std::string& topic, std::optional<std::uint32_t> finger,
                    std::uint64_t step, std::int64_t publish_ns,
                    std::optional<std::uint32_t> replica) {
  const std::int64_t now = clock_();
  Entry& e = At(topic, finger);
  Receive(e, step, publish_ns, now);
  ++totals_[topic];
  if (replica) {
    if (e.owner && *e.owner != *replica) ++e.owner_changes;
    e.owner = replica;
  }
  if (finger) {
    Finger& f = fingers_[*finger];
    f.last_ns = now;
    // A finger that went silent and speaks again is back; one whose descriptor was disposed or
    // lost comes back with its next descriptor (a new incarnation announces itself).
  }
}

void Book::OnDescriptor(const std::string& topic, std::uint32_t finger, const std::string& host,
                        const std::string& kind, std::uint64_t step, std::int64_t publish_ns,
                        const std::string& process) {
  const std::int64_t now = clock_();
  Entry& e = At(topic, finger);
  e.latched = true;
  Receive(e, step, publish_ns, now);
  ++totals_[topic];
  Finger& f = fingers_[finger];
  f.host = host;
  f.kind = kind;
  f.process = process;
  f.last_ns = now;
  f.ended.reset();
}

void Book::OnFingerEnd(const std::string& topic, std::uint32_t finger, End end, bool descriptor) {
  const std::int64_t now = clock_();
  Entry& e = At(topic, finger);
  e.ended = end;
  e.ended_ns = now;
  if (descriptor) {
    Finger& f = fingers_[finger];
    f.ended = end;
    f.ended_ns = now;
  }
}

void Book::OnDeadlineMissed(const std::string& topic, std::optional<std::uint32_t> finger,
                            std::uint32_t change) {
  At(topic, finger).deadline_missed += change;
}

void Book::SetDeadlineWatched(const std::string& topic, bool watched) {
  deadline_watched_[topic] = watched;
}

void Book::OnNode(const std::string& node, const NodeHealth& health, std::int64_t publish_ns) {
  const std::int64_t now = clock_();
  Node& n = nodes_[node];
  n.health = health;
  n.last_receipt_ns = now;
  n.ended.reset();
  if (publish_ns > 0) {
    n.latency_s = static_cast<double>(now - publish_ns) * kNs;
    n.most_ahead_s = std::max(n.most_ahead_s, -n.latency_s);
  }
  Receive(At("palm/diagnostics", std::nullopt), health.cycles, publish_ns, now);
  ++totals_["palm/diagnostics"];
}

void Book::OnStatisticsLatency(const std::string& topic, std::optional<std::uint32_t> finger,
                               const std::string& reader, double latency_s) {
  ++statistics_samples_;
  auto it = entries_.find({topic, finger ? static_cast<std::int64_t>(*finger) : -1});
  if (it == entries_.end()) return;  // a stream this monitor does not read (yet)
  Entry::Statistics& s = it->second.statistics[reader];
  s.max_s = s.samples == 0 ? latency_s : std::max(s.max_s, latency_s);
  ++s.samples;
  s.sum_s += latency_s;
}

void Book::OnNodeEnd(const std::string& node, End end) {
  auto it = nodes_.find(node);
  if (it == nodes_.end()) return;
  it->second.ended = end;
  it->second.ended_ns = clock_();
}

std::uint64_t Book::Total(const std::string& topic) const {
  auto it = totals_.find(topic);
  return it == totals_.end() ? 0 : it->second;
}

std::optional<std::int64_t> Book::WentAt(std::int64_t last_ns, const std::optional<End>& ended,
                                         std::int64_t ended_ns, std::int64_t now,
                                         std::string* reason) const {
  if (ended) {
    *reason = EndName(*ended);
    return ended_ns;
  }
  const auto silent_ns = static_cast<std::int64_t>(options_.gone_after_s * 1e9);
  if (last_ns > 0 && now - last_ns > silent_ns) {
    *reason = "silent";
    return last_ns + silent_ns;
  }
  return std::nullopt;
}

StreamView Book::ViewOf(const Key& key, Entry& e, std::int64_t now, double window_s) const {
  StreamView s;
  s.topic = key.first;
  if (key.second >= 0) s.finger = static_cast<std::uint32_t>(key.second);
  s.sender = SenderOf(s.topic, s.finger);
  s.rate_hz = window_s > 0 ? static_cast<double>(e.window) / window_s : 0.0;
  if (!e.latencies.empty()) {
    s.latency.samples = e.latencies.size();
    s.latency.min_s = *std::min_element(e.latencies.begin(), e.latencies.end());
    s.latency.max_s = *std::max_element(e.latencies.begin(), e.latencies.end());
    s.latency.p50_s = Quantile(e.latencies, 0.50);
    s.latency.p99_s = Quantile(e.latencies, 0.99);
  }
  if (e.last_receipt_ns > 0) s.age_s = static_cast<double>(now - e.last_receipt_ns) * kNs;
  s.samples = e.samples;
  s.last_step = e.last_step;
  s.deadline_missed = e.deadline_missed;
  const auto watched = deadline_watched_.find(s.topic);
  s.deadline_watched = watched != deadline_watched_.end() && watched->second;
  s.owner_changes = e.owner_changes;
  s.ahead_s = e.most_ahead_s;
  s.clock_ahead = e.most_ahead_s > options_.clock_tolerance_s;
  for (const auto& [reader, st] : e.statistics) {
    s.statistics.push_back(
        {reader, st.samples, st.sum_s / static_cast<double>(st.samples), st.max_s});
  }
  std::string reason;
  if (WentAt(e.latched ? 0 : e.last_receipt_ns, e.ended, e.ended_ns, now, &reason)) {
    s.gone = true;
    s.gone_reason = reason;
  } else {
    s.owner = e.owner;
  }
  return s;
}

View Book::Snapshot() {
  const std::int64_t now = clock_();
  const auto drop_ns = static_cast<std::int64_t>(options_.drop_after_s * 1e9);
  View v;
  v.time_ns = now;
  v.window_s = static_cast<double>(now - window_start_ns_) * kNs;
  window_start_ns_ = now;
  v.statistics_samples = statistics_samples_;
  v.statistics_unnamed = statistics_unnamed_;

  // Each stream at the nodes that read it, as their diagnostics report it (nodes still there).
  std::map<Key, std::vector<ReceiverView>> receivers;
  for (const auto& [name, n] : nodes_) {
    std::string reason;
    if (WentAt(n.last_receipt_ns, n.ended, n.ended_ns, now, &reason)) continue;
    for (const ReportedStream& r : n.health.streams) {
      receivers[{r.topic, r.finger ? static_cast<std::int64_t>(*r.finger) : -1}].push_back(
          {name, r});
    }
  }

  // Fingers first: a finger that went takes its streams with it.
  std::map<std::uint32_t, FingerView> fingers;
  for (auto it = fingers_.begin(); it != fingers_.end();) {
    Finger& f = it->second;
    std::string reason;
    const auto went = WentAt(f.last_ns, f.ended, f.ended_ns, now, &reason);
    if (went && now - *went > drop_ns) {
      for (auto e = entries_.begin(); e != entries_.end();) {
        e = e->first.second == static_cast<std::int64_t>(it->first) ? entries_.erase(e)
                                                                    : std::next(e);
      }
      it = fingers_.erase(it);
      continue;
    }
    FingerView fv;
    fv.id = it->first;
    fv.host = f.host;
    fv.kind = f.kind;
    fv.process = f.process;
    if (went) {
      fv.gone = true;
      fv.gone_reason = reason;
      fv.gone_for_s = static_cast<double>(now - *went) * kNs;
    }
    fingers.emplace(it->first, std::move(fv));
    ++it;
  }
  for (auto it = entries_.begin(); it != entries_.end();) {
    Entry& e = it->second;
    StreamView s = ViewOf(it->first, e, now, v.window_s);
    std::string reason;
    const auto went = WentAt(e.latched ? 0 : e.last_receipt_ns, e.ended, e.ended_ns, now, &reason);
    if (went && now - *went > drop_ns && !s.finger) {
      it = entries_.erase(it);
      continue;
    }
    e.window = 0;
    e.latencies.clear();
    e.most_ahead_s = 0.0;
    e.statistics.clear();
    if (auto r = receivers.find(it->first); r != receivers.end() && !s.gone) {
      s.receivers = std::move(r->second);
    }
    if (s.finger) {
      auto f = fingers.find(*s.finger);
      if (f != fingers.end()) {
        if (f->second.gone) {
          s.gone = true;
          if (s.gone_reason.empty()) s.gone_reason = "finger " + f->second.gone_reason;
          s.owner.reset();  // a finger that left has no owner of its commands
        }
        if (s.topic == "palm/finger/command") f->second.owner = s.owner;
        if (s.clock_ahead && s.sender == "palm_finger_" + std::to_string(*s.finger)) {
          f->second.clock_ahead = true;
        }
        f->second.streams.push_back(s);
      }
    }
    v.streams.push_back(std::move(s));
    ++it;
  }
  for (auto& [id, f] : fingers) v.fingers.push_back(std::move(f));

  for (auto it = nodes_.begin(); it != nodes_.end();) {
    Node& n = it->second;
    std::string reason;
    const auto went = WentAt(n.last_receipt_ns, n.ended, n.ended_ns, now, &reason);
    if (went && now - *went > drop_ns) {
      it = nodes_.erase(it);
      continue;
    }
    NodeView nv;
    nv.node = it->first;
    nv.health = n.health;
    nv.loop_measures = LoopMeasures(it->first);
    if (n.last_receipt_ns > 0) nv.age_s = static_cast<double>(now - n.last_receipt_ns) * kNs;
    nv.latency_s = n.latency_s;
    nv.ahead_s = n.most_ahead_s;
    nv.clock_ahead = n.most_ahead_s > options_.clock_tolerance_s;
    n.most_ahead_s = 0.0;
    if (went) {
      nv.gone = true;
      nv.gone_reason = reason;
      nv.gone_for_s = static_cast<double>(now - *went) * kNs;
    }
    v.nodes.push_back(std::move(nv));
    ++it;
  }
  return v;
}

namespace {

void Optional(core::JsonWriter& j, std::string_view key, const std::optional<double>& v) {
  j.Key(key);
  if (v) {
    j.Value(*v);
  } else {
    j.Value(std::numeric_limits<double>::quiet_NaN());  // written as null
  }
}

void StreamJson(core::JsonWriter& j, const StreamView& s) {
  j.BeginObject().Field("topic", s.topic);
  j.Key("finger");
  if (s.finger) {
    j.Value(*s.finger);
  } else {
    j.Value(std::numeric_limits<double>::quiet_NaN());
  }
  j.Field("sender", s.sender).Field("rate_hz", s.rate_hz);
  j.Key("latency")
      .BeginObject()
      .Field("samples", s.latency.samples)
      .Field("p50_ms", s.latency.p50_s * 1e3)
      .Field("p99_ms", s.latency.p99_s * 1e3)
      .Field("max_ms", s.latency.max_s * 1e3)
      .Field("min_ms", s.latency.min_s * 1e3)
      .EndObject();
  Optional(j, "age_ms", s.age_s ? std::optional<double>(*s.age_s * 1e3) : std::nullopt);
  j.Field("samples", s.samples)
      .Field("step", s.last_step)
      .Field("deadline_missed", s.deadline_missed);
  j.Field("deadline_watched", s.deadline_watched);
  Optional(j, "owner", s.owner ? std::optional<double>(*s.owner) : std::nullopt);
  j.Field("owner_changes", s.owner_changes)
      .Field("clock_ahead", s.clock_ahead)
      .Field("ahead_ms", s.ahead_s * 1e3)
      .Field("gone", s.gone)
      .Field("gone_reason", s.gone_reason);
  j.Key("receivers").BeginArray();
  for (const auto& r : s.receivers) {
    j.BeginObject()
        .Field("node", r.node)
        .Field("samples", r.stream.samples)
        .Field("rate_hz", r.stream.rate_hz)
        .Field("p50_ms", r.stream.p50_s * 1e3)
        .Field("p99_ms", r.stream.p99_s * 1e3)
        .Field("max_ms", r.stream.max_s * 1e3)
        .Field("deadline_missed", r.stream.deadline_missed)
        .EndObject();
  }
  j.EndArray();
  j.Key("fastdds_statistics").BeginArray();
  for (const auto& st : s.statistics) {
    j.BeginObject()
        .Field("reader", st.reader)
        .Field("samples", st.samples)
        .Field("mean_ms", st.mean_s * 1e3)
        .Field("max_ms", st.max_s * 1e3)
        .EndObject();
  }
  j.EndArray();
  j.EndObject();
}

}  // namespace

std::string ToJson(const View& v, const std::string& vendor, int domain) {
  core::JsonWriter j;
  j.BeginObject()
      .Field("palm_monitor", 1)
      .Field("vendor", vendor)
      .Field("domain", domain)
      .Field("time_ns", v.time_ns)
      .Field("window_s", v.window_s)
      .Field("statistics_samples", v.statistics_samples)
      .Field("statistics_unnamed", v.statistics_unnamed);
  j.Key("fingers").BeginArray();
  for (const auto& f : v.fingers) {
    j.BeginObject()
        .Field("id", f.id)
        .Field("host", f.host)
        .Field("process", f.process)
        .Field("kind", f.kind);
    j.Field("gone", f.gone).Field("gone_reason", f.gone_reason).Field("gone_for_s", f.gone_for_s);
    Optional(j, "owner", f.owner ? std::optional<double>(*f.owner) : std::nullopt);
    j.Field("clock_ahead", f.clock_ahead);
    j.Key("streams").BeginObject();
    for (const auto& s : f.streams) {
      j.Key(Short(s.topic));
      StreamJson(j, s);
    }
    j.EndObject().EndObject();
  }
  j.EndArray();
  j.Key("nodes").BeginArray();
  for (const auto& n : v.nodes) {
    const NodeHealth& h = n.health;
    j.BeginObject()
        .Field("node", n.node)
        .Field("cycles", h.cycles)
        .Field("deadline_missed", h.deadline_missed)
        .Field("offered_deadline_missed", h.offered_deadline_missed)
        .Field("rejected", h.rejected_samples)
        .Field("listener_errors", h.listener_errors)
        .Field("incompatible_qos", h.incompatible_qos)
        .Field("live_fingers", h.live_fingers)
        .Field("loop_p50_ms", h.loop_p50_s * 1e3)
        .Field("loop_p99_ms", h.loop_p99_s * 1e3)
        .Field("loop_max_ms", h.loop_max_s * 1e3)
        .Field("loop_measures", n.loop_measures)
        .Field("streams", h.streams.size());
    Optional(j, "age_ms", n.age_s ? std::optional<double>(*n.age_s * 1e3) : std::nullopt);
    j.Field("latency_ms", n.latency_s * 1e3)
        .Field("clock_ahead", n.clock_ahead)
        .Field("ahead_ms", n.ahead_s * 1e3)
        .Field("gone", n.gone)
        .Field("gone_reason", n.gone_reason)
        .Field("gone_for_s", n.gone_for_s)
        .EndObject();
  }
  j.EndArray();
  j.Key("streams").BeginArray();
  for (const auto& s : v.streams) StreamJson(j, s);
  j.EndArray();
  j.EndObject();
  return j.str();
}

namespace {

void Append(std::string& out, const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  out += buf;
}

std::string Ms(const std::optional<double>& s) {
  if (!s) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", *s * 1e3);
  return buf;
}

// A stream at its readers: as each reports it, and Fast DDS's statistics.
void AppendReaders(std::string& out, const StreamView& s) {
  for (const auto& r : s.receivers) {
    Append(out, "        at %-18s %7.1f Hz  latency p50 %.2f p99 %.2f max %.2f ms  misses %llu\n",
           r.node.c_str(), r.stream.rate_hz, r.stream.p50_s * 1e3, r.stream.p99_s * 1e3,
           r.stream.max_s * 1e3, static_cast<unsigned long long>(r.stream.deadline_missed));
  }
  for (const auto& st : s.statistics) {
    Append(out, "        fastdds %-13s history latency mean %.2f max %.2f ms (%llu samples)\n",
           st.reader.c_str(), st.mean_s * 1e3, st.max_s * 1e3,
           static_cast<unsigned long long>(st.samples));
  }
}

}  // namespace

std::string ToText(const View& v, const std::string& vendor, int domain) {
  std::string out;
  Append(out, "--- palm_monitor (%s, domain %d), rates over the last %.2f s\n", vendor.c_str(),
         domain, v.window_s);
  // Each topic summed over its fingers.
  std::map<std::string, std::pair<double, std::uint64_t>> topics;
  std::map<std::string, std::uint64_t> steps;
  for (const auto& s : v.streams) {
    auto& t = topics[s.topic];
    t.first += s.rate_hz;
    t.second += s.samples;
    steps[s.topic] = std::max(steps[s.topic], s.last_step);
  }
  for (const auto& [topic, t] : topics) {
    Append(out, "  %-26s %8.1f Hz  step %-10llu total %llu\n", topic.c_str(), t.first,
           static_cast<unsigned long long>(steps[topic]),
           static_cast<unsigned long long>(t.second));
  }
  std::string owners;
  for (const auto& s : v.streams) {
    if (!s.owner) continue;
    const std::string name = s.finger ? "command " + std::to_string(*s.finger) : Short(s.topic);
    Append(owners, "  %s: %u", name.c_str(), *s.owner);
    if (s.owner_changes > 0) {
      Append(owners, " (%llu changes)", static_cast<unsigned long long>(s.owner_changes));
    }
  }
  if (!owners.empty()) out += "  owners (replica = ownership strength):" + owners + "\n";
  std::size_t present = 0;
  for (const auto& f : v.fingers) present += f.gone ? 0 : 1;
  Append(out, "  fingers: %zu\n", present);
  for (const auto& f : v.fingers) {
    Append(out, "    finger %u on %s", f.id, f.host.c_str());
    if (!f.process.empty()) Append(out, " in %s", f.process.c_str());
    Append(out, " %s", f.kind.c_str());
    if (f.gone) Append(out, "  GONE (%s, %.1f s ago)", f.gone_reason.c_str(), f.gone_for_s);
    if (f.clock_ahead) out += "  CLOCK AHEAD";
    out += "\n";
    for (const auto& s : f.streams) {
      Append(out, "      %-12s %7.1f Hz  latency p50 %s p99 %s max %s ms  age %s ms  misses %llu",
             Short(s.topic).c_str(), s.rate_hz,
             Ms(s.latency.samples ? std::optional(s.latency.p50_s) : std::nullopt).c_str(),
             Ms(s.latency.samples ? std::optional(s.latency.p99_s) : std::nullopt).c_str(),
             Ms(s.latency.samples ? std::optional(s.latency.max_s) : std::nullopt).c_str(),
             Ms(s.age_s).c_str(), static_cast<unsigned long long>(s.deadline_missed));
      if (s.owner) Append(out, "  owner %u", *s.owner);
      if (s.clock_ahead)
        Append(out, "  clock ahead %.2f ms (%s)", s.ahead_s * 1e3, s.sender.c_str());
      out += "\n";
      AppendReaders(out, s);
    }
  }
  for (const auto& s : v.streams) {
    if (s.finger || (s.receivers.empty() && s.statistics.empty())) continue;
    Append(out, "  %s\n", s.topic.c_str());
    AppendReaders(out, s);
  }
  for (const auto& n : v.nodes) {
    const NodeHealth& h = n.health;
    Append(out, "  %-18s cycles %llu  deadline misses %llu  rejected %llu  loop p99 %.3f ms (%s)",
           n.node.c_str(), static_cast<unsigned long long>(h.cycles),
           static_cast<unsigned long long>(h.deadline_missed),
           static_cast<unsigned long long>(h.rejected_samples), h.loop_p99_s * 1e3,
           n.loop_measures);
    if (n.clock_ahead) Append(out, "  CLOCK AHEAD %.2f ms", n.ahead_s * 1e3);
    if (n.gone) Append(out, "  GONE (%s, %.1f s ago)", n.gone_reason.c_str(), n.gone_for_s);
    out += "\n";
  }
  return out;
}

}  // namespace palm::monitor
