// The in-memory backend: participants that share an InMemoryBus exchange palm messages directly,
// with the same matching rules as DDS for the policies palm uses (reliability, durability,
// deadline and ownership compatibility; TRANSIENT_LOCAL replay of the last sample of each instance;
// disposal when a writer goes). Callbacks run on the writer's thread, synchronously. Deadline
// timers are not emulated: a test of deadline events runs over a real DDS backend.
//
// EXCLUSIVE ownership, per instance and per reader, as the DDS specification has it: a sample is
// delivered when its writer owns the instance, or is stronger than the owner, or the owner has
// gone (its writer destroyed) or missed the reader's deadline (checked when the next sample of
// another writer comes, with the steady clock: no timer); its writer then owns the instance. Equal
// strengths keep the current owner.

#include <algorithm>
#include <chrono>
#include <map>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "backends.h"
#include "qos_profile.h"

namespace palm::transport {

class InMemoryBus {
 public:
  struct WriterEnd;
  // The owner of one instance at one reader (EXCLUSIVE ownership).
  struct Owner {
    void* key;                // the instance's key fields (a message of the reader's type)
    const WriterEnd* writer;  // null: none (the owner went)
    int strength;
    std::chrono::steady_clock::time_point last;  // its last delivered sample
  };
  struct ReaderEnd {
    const MessageOps* ops;
    detail::EndpointQos qos;
    RawReaderCallbacks callbacks;
    std::mutex mutex;  // serialises deliveries, as a DDS listener does
    int matched = 0;
    std::vector<Owner> owners;  // under mutex; EXCLUSIVE readers only
    ~ReaderEnd() {
      for (auto& o : owners) ops->destroy(o.key);
    }
  };
  struct WriterEnd {
    const MessageOps* ops;
    detail::EndpointQos qos;
    WriterCallbacks callbacks;
    std::vector<void*> instances;  // last sample of each instance written
    int matched = 0;
  };
  struct Topic {
    std::string type_name;
    std::vector<std::shared_ptr<WriterEnd>> writers;
    std::vector<std::shared_ptr<ReaderEnd>> readers;
  };

  std::mutex mutex;
  std::map<std::string, Topic> topics;
  std::map<std::string, int> failing_writes;  // under mutex: FailInMemoryWrites
};

std::shared_ptr<InMemoryBus> MakeInMemoryBus() {
  return std::make_shared<InMemoryBus>();
}

void FailInMemoryWrites(InMemoryBus& bus, const std::string& topic, int count) {
  std::lock_guard lock(bus.mutex);
  bus.failing_writes[topic] = count;
}

namespace detail {
namespace {

using ReaderEnd = InMemoryBus::ReaderEnd;
using WriterEnd = InMemoryBus::WriterEnd;

// The first policy that makes an offer incompatible with a request, or "" when they match.
std::string Incompatibility(const EndpointQos& offered, const EndpointQos& requested) {
  if (requested.reliable && !offered.reliable) return "RELIABILITY";
  if (requested.transient_local && !offered.transient_local) return "DURABILITY";
  if (offered.deadline_s > requested.deadline_s) return "DEADLINE";
  if (offered.liveliness_lease_s > requested.liveliness_lease_s ||
      (requested.manual_by_topic && !offered.manual_by_topic)) {
    return "LIVELINESS";
  }
  if (offered.exclusive != requested.exclusive) return "OWNERSHIP";
  return "";
}

EndpointQos WithOptions(EndpointQos qos, const EndpointOptions& options) {
  qos.partition = options.partition;
  if (options.deadline_s > 0.0) qos.deadline_s = options.deadline_s;
  if (options.deadline_s < 0.0) qos.deadline_s = std::numeric_limits<double>::infinity();
  if (options.ownership_strength >= 0) qos.ownership_strength = options.ownership_strength;
  return qos;
}

// EXCLUSIVE ownership: whether `w`'s sample of the instance of `msg` reaches `r`, making `w` its
// owner. Under r.mutex.
bool TakesOwnership(ReaderEnd& r, const WriterEnd& w, const void* msg) {
  const auto now = std::chrono::steady_clock::now();
  for (auto& o : r.owners) {
    if (!r.ops->same_key(o.key, msg)) continue;
    const bool owner_late = std::chrono::duration<double>(now - o.last).count() > r.qos.deadline_s;
    if (o.writer == &w || o.writer == nullptr || w.qos.ownership_strength > o.strength ||
        owner_late) {
      o.writer = &w;
      o.strength = w.qos.ownership_strength;
      o.last = now;
      return true;
    }
    return false;
  }
  void* key = r.ops->create();
  r.ops->copy_key(msg, key);
  r.owners.push_back({key, &w, w.qos.ownership_strength, now});
  return true;
}

InMemoryBus::Topic& TopicFor(InMemoryBus& bus, const MessageOps& ops, const std::string& name) {
  auto& topic = bus.topics[name];
  if (topic.type_name.empty()) topic.type_name = ops.type_name;
  if (topic.type_name != ops.type_name) {
    throw std::invalid_argument("topic '" + name + "' already has type " + topic.type_name);
  }
  return topic;
}

void Deliver(ReaderEnd& r, const WriterEnd& w, const void* msg) {
  std::lock_guard lock(r.mutex);
  if (r.qos.exclusive && !TakesOwnership(r, w, msg)) return;
  if (r.callbacks.on_data) r.callbacks.on_data(msg, {});
}

// The instance of `key` ends at `r` because `w` disposed it or went. With EXCLUSIVE ownership only
// the owner's dispose counts, and a writer that goes only frees its instances for the next writer
// (`others_write`: another writer has written the instance, which stays alive).
void EndInstance(ReaderEnd& r, const WriterEnd& w, const void* key, bool others_write) {
  std::lock_guard lock(r.mutex);
  if (r.qos.exclusive) {
    for (auto& o : r.owners) {
      if (!r.ops->same_key(o.key, key)) continue;
      if (o.writer != &w && o.writer != nullptr) return;  // not the owner's
      o.writer = nullptr;
    }
    if (others_write) return;
  }
  if (r.callbacks.on_instance_end) r.callbacks.on_instance_end(key, InstanceEnd::kDisposed);
}

void Notify(WriterEnd& w, int change) {
  w.matched += change;
  if (w.callbacks.on_matched) w.callbacks.on_matched({w.matched, change});
}

void Notify(ReaderEnd& r, int change) {
  std::lock_guard lock(r.mutex);
  r.matched += change;
  if (r.callbacks.on_matched) r.callbacks.on_matched({r.matched, change});
}

void Refuse(WriterEnd& w, ReaderEnd& r, const std::string& policy) {
  if (w.callbacks.on_incompatible_qos) w.callbacks.on_incompatible_qos({1, policy});
  std::lock_guard lock(r.mutex);
  if (r.callbacks.on_incompatible_qos) r.callbacks.on_incompatible_qos({1, policy});
}

class InMemoryWriter final : public RawWriter {
 public:
  InMemoryWriter(std::shared_ptr<InMemoryBus> bus, const MessageOps& ops, std::string topic,
                 EndpointQos qos, WriterCallbacks callbacks)
      : bus_(std::move(bus)), topic_(std::move(topic)), end_(std::make_shared<WriterEnd>()) {
    end_->ops = &ops;
    end_->qos = qos;
    end_->callbacks = std::move(callbacks);
    std::lock_guard lock(bus_->mutex);
    auto& t = TopicFor(*bus_, ops, topic_);
    t.writers.push_back(end_);
    for (auto& r : t.readers) {
      if (!PartitionsMatch(end_->qos.partition, r->qos.partition)) continue;
      if (const std::string bad = Incompatibility(end_->qos, r->qos); !bad.empty()) {
        Refuse(*end_, *r, bad);
        continue;
      }
      Notify(*end_, +1);
      Notify(*r, +1);
    }
  }

  ~InMemoryWriter() override {
    std::vector<std::shared_ptr<ReaderEnd>> readers;
    std::vector<bool> others_write;  // per instance of this writer
    {
      std::lock_guard lock(bus_->mutex);
      auto& t = bus_->topics[topic_];
      t.writers.erase(std::find(t.writers.begin(), t.writers.end(), end_));
      readers = Matched(t);
      for (void* instance : end_->instances) {
        bool other = false;
        for (const auto& w : t.writers) {
          for (void* i : w->instances) other = other || end_->ops->same_key(i, instance);
        }
        others_write.push_back(other);
      }
    }
    for (auto& r : readers) {
      for (std::size_t i = 0; i < end_->instances.size(); ++i) {
        EndInstance(*r, *end_, end_->instances[i], others_write[i]);
      }
      Notify(*r, -1);
    }
    for (void* instance : end_->instances) end_->ops->destroy(instance);
  }

  bool Write(const void* msg) override {
    std::vector<std::shared_ptr<ReaderEnd>> readers;
    {
      std::lock_guard lock(bus_->mutex);
      if (auto f = bus_->failing_writes.find(topic_);
          f != bus_->failing_writes.end() && f->second > 0) {
        --f->second;
        return false;
      }
      Remember(msg);
      readers = Matched(bus_->topics[topic_]);
    }
    for (auto& r : readers) Deliver(*r, *end_, msg);
    return true;
  }

  bool Dispose(const void* key) override {
    std::vector<std::shared_ptr<ReaderEnd>> readers;
    {
      std::lock_guard lock(bus_->mutex);
      Forget(key);
      readers = Matched(bus_->topics[topic_]);
    }
    for (auto& r : readers) EndInstance(*r, *end_, key, /*others_write=*/false);
    return true;
  }

  int matched() const override {
    std::lock_guard lock(bus_->mutex);
    return end_->matched;
  }
  int ownership_strength() const override { return end_->qos.ownership_strength; }

 private:
  std::vector<std::shared_ptr<ReaderEnd>> Matched(const InMemoryBus::Topic& t) const {
    std::vector<std::shared_ptr<ReaderEnd>> out;
    for (const auto& r : t.readers) {
      if (PartitionsMatch(end_->qos.partition, r->qos.partition) &&
          Incompatibility(end_->qos, r->qos).empty()) {
        out.push_back(r);
      }
    }
    return out;
  }

  void Remember(const void* msg) {
    for (void* instance : end_->instances) {
      if (end_->ops->same_key(instance, msg)) {
        end_->ops->copy(msg, instance);
        return;
      }
    }
    void* copy = end_->ops->create();
    end_->ops->copy(msg, copy);
    end_->instances.push_back(copy);
  }

  void Forget(const void* key) {
    auto& v = end_->instances;
    for (auto it = v.begin(); it != v.end(); ++it) {
      if (end_->ops->same_key(*it, key)) {
        end_->ops->destroy(*it);
        v.erase(it);
        return;
      }
    }
  }

  std::shared_ptr<InMemoryBus> bus_;
  std::string topic_;
  std::shared_ptr<WriterEnd> end_;
};

class InMemoryReader final : public RawReader {
 public:
  InMemoryReader(std::shared_ptr<InMemoryBus> bus, const MessageOps& ops, std::string topic,
                 EndpointQos qos, RawReaderCallbacks callbacks)
      : bus_(std::move(bus)), topic_(std::move(topic)), end_(std::make_shared<ReaderEnd>()) {
    end_->ops = &ops;
    end_->qos = qos;
    end_->callbacks = std::move(callbacks);
    std::lock_guard lock(bus_->mutex);
    auto& t = TopicFor(*bus_, ops, topic_);
    t.readers.push_back(end_);
    for (auto& w : t.writers) {
      if (!PartitionsMatch(w->qos.partition, end_->qos.partition)) continue;
      if (const std::string bad = Incompatibility(w->qos, end_->qos); !bad.empty()) {
        Refuse(*w, *end_, bad);
        continue;
      }
      Notify(*w, +1);
      Notify(*end_, +1);
      if (end_->qos.transient_local) {
        for (void* instance : w->instances) Deliver(*end_, *w, instance);
      }
    }
  }

  ~InMemoryReader() override {
    std::lock_guard lock(bus_->mutex);
    auto& t = bus_->topics[topic_];
    t.readers.erase(std::find(t.readers.begin(), t.readers.end(), end_));
    for (auto& w : t.writers) {
      if (PartitionsMatch(w->qos.partition, end_->qos.partition) &&
          Incompatibility(w->qos, end_->qos).empty()) {
        Notify(*w, -1);
      }
    }
  }

  int matched() const override {
    std::lock_guard lock(end_->mutex);
    return end_->matched;
  }

 private:
  std::shared_ptr<InMemoryBus> bus_;
  std::string topic_;
  std::shared_ptr<ReaderEnd> end_;
};

class InMemoryParticipant final : public ParticipantBase {
 public:
  explicit InMemoryParticipant(const ParticipantOptions& options)
      : ParticipantBase(options),
        bus_(options.bus),
        profiles_(QosProfiles::Load(this->options().qos_file)) {
    if (!bus_) throw std::invalid_argument("the in-memory backend needs ParticipantOptions::bus");
  }

 protected:
  std::unique_ptr<RawWriter> CreateRawWriter(const MessageOps& ops, const std::string& topic,
                                             const std::string& profile, WriterCallbacks callbacks,
                                             const EndpointOptions& options) override {
    return std::make_unique<InMemoryWriter>(
        bus_, ops, topic, WithOptions(profiles_.Writer(profile), options), std::move(callbacks));
  }
  std::unique_ptr<RawReader> CreateRawReader(const MessageOps& ops, const std::string& topic,
                                             const std::string& profile,
                                             RawReaderCallbacks callbacks,
                                             const EndpointOptions& options) override {
    return std::make_unique<InMemoryReader>(
        bus_, ops, topic, WithOptions(profiles_.Reader(profile), options), std::move(callbacks));
  }

 private:
  std::shared_ptr<InMemoryBus> bus_;
  QosProfiles profiles_;
};

}  // namespace

std::unique_ptr<Participant> CreateInMemoryParticipant(const ParticipantOptions& options) {
  return std::make_unique<InMemoryParticipant>(options);
}

}  // namespace detail
}  // namespace palm::transport
