// The Cyclone DDS 0.10 (C API) backend of the transport seam. Entity QoS comes from the same
// profile file as Fast DDS's (read by QosProfiles); network settings from cyclone-<network>.xml.

#include <dds/dds.h>
#include <dlfcn.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <vector>

#include "backends.h"
#include "cyclone/palm.h"
#include "field_convert.h"
#include "qos_profile.h"

namespace palm::transport::detail {
namespace {

// --- palm <-> Cyclone generated types, from the field lists of messages.h ------------------------

#define PALM_TO_CYCLONE(type, name) ConvertField(in.name, out.name);
#define PALM_FROM_CYCLONE(type, name) ConvertField(in.name, out.name);
#define PALM_DEFINE_CYCLONE_CONVERSION(T)               \
  void ToCyclone(const msg::T& in, ::palm_##T& out) {   \
    PALM_FIELDS_##T(PALM_TO_CYCLONE)                    \
  }                                                     \
  void FromCyclone(const ::palm_##T& in, msg::T& out) { \
    PALM_FIELDS_##T(PALM_FROM_CYCLONE)                  \
  }
PALM_ALL_MESSAGES(PALM_DEFINE_CYCLONE_CONVERSION)
#undef PALM_DEFINE_CYCLONE_CONVERSION
#undef PALM_FROM_CYCLONE
#undef PALM_TO_CYCLONE

// palm's types hold no pointers on the Cyclone side (arrays and bounded strings are inline), so a
// sample is a flat block of `size` bytes.
struct CycloneType {
  const dds_topic_descriptor_t* descriptor;
  std::size_t size;
  void (*to_vendor)(const void* palm, void* vendor);
  void (*from_vendor)(const void* vendor, void* palm);
};

const CycloneType& FindCycloneType(std::string_view type_name) {
  static const std::map<std::string_view, CycloneType> kTypes = {
#define PALM_CYCLONE_TYPE_ENTRY(T)                                                          \
  {msg::TypeName<msg::T>(),                                                                 \
   CycloneType{&::palm_##T##_desc, sizeof(::palm_##T),                                      \
               [](const void* p, void* v) {                                                 \
                 ToCyclone(*static_cast<const msg::T*>(p), *static_cast<::palm_##T*>(v));   \
               },                                                                           \
               [](const void* v, void* p) {                                                 \
                 FromCyclone(*static_cast<const ::palm_##T*>(v), *static_cast<msg::T*>(p)); \
               }}},
      PALM_ALL_MESSAGES(PALM_CYCLONE_TYPE_ENTRY)
#undef PALM_CYCLONE_TYPE_ENTRY
  };
  auto it = kTypes.find(type_name);
  if (it == kTypes.end())
    throw std::invalid_argument("no Cyclone type for " + std::string(type_name));
  return it->second;
}

void Check(dds_return_t rc, const std::string& what) {
  if (rc == DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) {
    throw SecurityError("Cyclone DDS: " + what + ": not allowed by this identity's permissions");
  }
  if (rc < 0) throw std::runtime_error("Cyclone DDS: " + what + ": " + dds_strretcode(rc));
}

dds_duration_t ToDuration(double seconds) {
  if (!(seconds < 1e9)) return DDS_INFINITY;
  return static_cast<dds_duration_t>(seconds * 1e9);
}

// Cyclone 0.10 meets Fast DDS 2.9 late when the Cyclone participant is the newcomer (measured on
// loopback: 1.0 s in about two runs of three, 10-30 ms otherwise). A Fast participant answers a
// new participant's announcement (SPDP) with its own and, at once, a HEARTBEAT of its
// endpoint-discovery writers. Cyclone handles the announcement on its builtin delivery thread and
// the HEARTBEAT on its receive thread, so the HEARTBEAT often comes from a writer Cyclone does not
// know yet and is dropped. Cyclone's pre-emptive ACKNACK then carries count 0, which Fast DDS 2.9
// ignores (it accepts only counts above the last one, initially 0), and Fast repeats that
// HEARTBEAT only once a second (fixed in 2.9). A Cyclone domain, though, learns the participants
// that announce themselves before it has a participant of its own: palm waits a little over two
// announcement periods of its Fast DDS profiles (leaseAnnouncement, 100 ms in palm_qos.xml) after
// creating the domain, so every Fast peer is known when the first participant announces itself
// and their HEARTBEATs are not lost (measured: 0.13-0.33 s from process start to the first sample
// a Fast reader receives). Once per process and domain. (A short-lived first participant does not
// work: Cyclone lets a later participant's builtin readers start "in sync" with the first one's,
// and if that one missed the data, the later one never asks for it.)
constexpr auto kLearnPeersBeforeFirstParticipant = std::chrono::milliseconds(250);

// A Cyclone domain may be created once per process; palm's participants on one domain share it.
constexpr const char* kPeersMark = "<!--PALM_PEERS-->";

class DomainRegistry {
 public:
  static DomainRegistry& Get() {
    static DomainRegistry registry;
    return registry;
  }
  // `peers`: the addresses that replace the configuration's <!--PALM_PEERS--> (unicast).
  void Acquire(int domain_id, const std::string& config_file,
               const std::vector<std::string>& peers) {
    std::lock_guard lock(mutex_);
    auto& d = domains_[domain_id];
    std::string key = config_file;
    for (const auto& p : peers) key += " " + p;
    if (d.users++ > 0) {
      if (d.config_file != key) {
        --d.users;
        throw std::invalid_argument("domain " + std::to_string(domain_id) +
                                    " is already used in this process with " + d.config_file);
      }
      return;
    }
    std::ifstream in(config_file);
    if (!in) {
      --d.users;
      throw std::runtime_error("cannot read Cyclone configuration '" + config_file + "'");
    }
    std::stringstream read;
    read << in.rdbuf();
    std::string text = read.str();
    if (const std::size_t at = text.find(kPeersMark); at != std::string::npos) {
      std::string list;
      for (const auto& p : peers.empty() ? std::vector<std::string>{"127.0.0.1"} : peers) {
        list += "<Peer Address=\"" + p + "\"/>";
      }
      text.replace(at, std::strlen(kPeersMark), list);
    }
    d.entity = dds_create_domain(static_cast<dds_domainid_t>(domain_id), text.c_str());
    if (d.entity < 0) {
      --d.users;
      Check(d.entity, "create domain " + std::to_string(domain_id) + " from " + config_file);
    }
    d.config_file = key;
    std::this_thread::sleep_for(kLearnPeersBeforeFirstParticipant);
  }
  void Release(int domain_id) {
    std::lock_guard lock(mutex_);
    auto it = domains_.find(domain_id);
    if (it == domains_.end() || --it->second.users > 0) return;
    dds_delete(it->second.entity);
    domains_.erase(it);
  }

 private:
  struct Domain {
    dds_entity_t entity = 0;
    int users = 0;
    std::string config_file;
  };
  std::mutex mutex_;
  std::map<int, Domain> domains_;
};

struct CycloneCore {
  int domain_id = -1;  // set once the domain is acquired
  dds_entity_t participant = 0;
  std::mutex mutex;
  std::map<std::string, dds_entity_t> topics;
  QosProfiles profiles;

  ~CycloneCore() {
    if (participant > 0) dds_delete(participant);
    if (domain_id >= 0) DomainRegistry::Get().Release(domain_id);
  }

  dds_entity_t TopicFor(const CycloneType& type, const std::string& name) {
    std::lock_guard lock(mutex);
    if (auto it = topics.find(name); it != topics.end()) return it->second;
    dds_entity_t topic =
        dds_create_topic(participant, type.descriptor, name.c_str(), nullptr, nullptr);
    Check(topic, "create topic '" + name + "'");
    topics.emplace(name, topic);
    return topic;
  }

  // The publisher (subscriber) of a partition, made on first use and kept (deleted with the
  // participant); "" is the participant itself (its implicit default-partition ones).
  dds_entity_t PublisherFor(const std::string& partition) {
    return EntityFor(partition, publishers, true);
  }
  dds_entity_t SubscriberFor(const std::string& partition) {
    return EntityFor(partition, subscribers, false);
  }
  std::map<std::string, dds_entity_t> publishers, subscribers;  // under mutex, by partition

 private:
  dds_entity_t EntityFor(const std::string& partition, std::map<std::string, dds_entity_t>& cache,
                         bool publisher) {
    if (partition.empty()) return participant;
    std::lock_guard lock(mutex);
    if (auto it = cache.find(partition); it != cache.end()) return it->second;
    dds_qos_t* qos = dds_create_qos();
    dds_qset_partition1(qos, partition.c_str());
    const dds_entity_t e = publisher ? dds_create_publisher(participant, qos, nullptr)
                                     : dds_create_subscriber(participant, qos, nullptr);
    dds_delete_qos(qos);
    Check(e, std::string(publisher ? "create publisher" : "create subscriber") + " in '" +
                 partition + "'");
    cache.emplace(partition, e);
    return e;
  }
};

// Cyclone's DDS-Security plugins: Debian installs them in the library's private folder
// (libddsc0debian/ beside libddsc.so), where the loader does not look; elsewhere they are beside
// it. Their full path, from where this process loaded libddsc.
std::string CyclonePluginPath(const char* name) {
  Dl_info info{};
  std::string dir;
  if (dladdr(reinterpret_cast<void*>(&dds_create_participant), &info) != 0 &&
      info.dli_fname != nullptr) {
    dir = info.dli_fname;
    dir.erase(dir.find_last_of('/') + 1);
  }
  const std::string file = std::string("lib") + name + ".so";
  for (const std::string& candidate : {dir + "libddsc0debian/" + file, dir + file}) {
    if (!dir.empty() && ::access(candidate.c_str(), R_OK) == 0) return candidate;
  }
  return name;  // the loader's search path
}

// The participant properties of Cyclone's builtin DDS-Security plugins (the plugins by path and
// entry points, as Cyclone needs them when security comes from the QoS); file: URIs.
void AddSecurity(const SecurityOptions& security, dds_qos_t* qos) {
  const SecurityFiles f = ResolveSecurityFiles(security);
  auto uri = [](const std::string& path) { return "file:" + path; };
  const std::pair<const char*, std::string> kProperties[] = {
      {"dds.sec.auth.library.path", CyclonePluginPath("dds_security_auth")},
      {"dds.sec.auth.library.init", "init_authentication"},
      {"dds.sec.auth.library.finalize", "finalize_authentication"},
      {"dds.sec.crypto.library.path", CyclonePluginPath("dds_security_crypto")},
      {"dds.sec.crypto.library.init", "init_crypto"},
      {"dds.sec.crypto.library.finalize", "finalize_crypto"},
      {"dds.sec.access.library.path", CyclonePluginPath("dds_security_ac")},
      {"dds.sec.access.library.init", "init_access_control"},
      {"dds.sec.access.library.finalize", "finalize_access_control"},
      {"dds.sec.auth.identity_ca", uri(f.identity_ca)},
      {"dds.sec.auth.identity_certificate", uri(f.certificate)},
      {"dds.sec.auth.private_key", uri(f.private_key)},
      {"dds.sec.access.permissions_ca", uri(f.permissions_ca)},
      {"dds.sec.access.governance", uri(f.governance)},
      {"dds.sec.access.permissions", uri(f.permissions)},
  };
  for (const auto& [name, value] : kProperties) dds_qset_prop(qos, name, value.c_str());
  // Cyclone's authentication refuses a peer whose certificate the list revokes (Fast DDS 2.9 has
  // no such property: there only palm's own check, CheckSecurityFiles, refuses a revoked identity).
  if (!f.crl.empty()) dds_qset_prop(qos, "org.eclipse.cyclonedds.sec.auth.crl", uri(f.crl).c_str());
}

// A dds_qos_t with the policies of a profile, deleted with the object.
class Qos {
 public:
  Qos(const EndpointQos& q, const EndpointOptions& options) : qos_(dds_create_qos()) {
    dds_qset_reliability(qos_, q.reliable ? DDS_RELIABILITY_RELIABLE : DDS_RELIABILITY_BEST_EFFORT,
                         ToDuration(q.max_blocking_s));
    dds_qset_durability(
        qos_, q.transient_local ? DDS_DURABILITY_TRANSIENT_LOCAL : DDS_DURABILITY_VOLATILE);
    dds_qset_history(qos_, q.keep_all ? DDS_HISTORY_KEEP_ALL : DDS_HISTORY_KEEP_LAST, q.depth);
    dds_qset_deadline(qos_,
                      ToDuration(options.deadline_s < 0.0 ? std::numeric_limits<double>::infinity()
                                 : options.deadline_s > 0.0 ? options.deadline_s
                                                            : q.deadline_s));
    dds_qset_liveliness(
        qos_, q.manual_by_topic ? DDS_LIVELINESS_MANUAL_BY_TOPIC : DDS_LIVELINESS_AUTOMATIC,
        ToDuration(q.liveliness_lease_s));
    dds_qset_resource_limits(qos_, q.max_samples, q.max_instances, q.max_samples_per_instance);
    dds_qset_ownership(qos_, q.exclusive ? DDS_OWNERSHIP_EXCLUSIVE : DDS_OWNERSHIP_SHARED);
    if (q.exclusive) dds_qset_ownership_strength(qos_, StrengthOf(q, options));
  }
  /// The OWNERSHIP_STRENGTH a writer of this profile offers.
  static int StrengthOf(const EndpointQos& q, const EndpointOptions& options) {
    return options.ownership_strength >= 0 ? options.ownership_strength : q.ownership_strength;
  }
  ~Qos() { dds_delete_qos(qos_); }
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  const dds_qos_t* get() const { return qos_; }

 private:
  dds_qos_t* qos_;
};

class Listener {
 public:
  explicit Listener(void* arg) : listener_(dds_create_listener(arg)) {}
  ~Listener() { dds_delete_listener(listener_); }
  Listener(const Listener&) = delete;
  Listener& operator=(const Listener&) = delete;
  dds_listener_t* get() { return listener_; }

 private:
  dds_listener_t* listener_;
};

class CycloneWriter final : public RawWriter {
 public:
  CycloneWriter(std::shared_ptr<CycloneCore> core, const MessageOps& ops, const std::string& topic,
                const std::string& profile, WriterCallbacks callbacks,
                const EndpointOptions& options)
      : core_(std::move(core)),
        type_(FindCycloneType(ops.type_name)),
        callbacks_(std::move(callbacks)),
        sample_((type_.size + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t)) {
    const EndpointQos& q = core_->profiles.Writer(profile);
    const Qos qos(q, options);
    strength_ = Qos::StrengthOf(q, options);
    const dds_entity_t t = core_->TopicFor(type_, topic);
    Listener listener(this);
    dds_lset_publication_matched(listener.get(), &OnMatched);
    dds_lset_offered_deadline_missed(listener.get(), &OnDeadline);
    dds_lset_offered_incompatible_qos(listener.get(), &OnIncompatible);
    writer_ =
        dds_create_writer(core_->PublisherFor(options.partition), t, qos.get(), listener.get());
    Check(writer_, "create writer on '" + topic + "' in partition '" + options.partition + "'");
  }

  ~CycloneWriter() override { dds_delete(writer_); }

  bool Write(const void* msg) override {
    std::lock_guard lock(mutex_);
    type_.to_vendor(msg, sample_.data());
    return dds_write(writer_, sample_.data()) == DDS_RETCODE_OK;
  }

  bool Dispose(const void* key) override {
    std::lock_guard lock(mutex_);
    type_.to_vendor(key, sample_.data());
    // Unregistered too: the writer is done with the instance (its offered deadline ends).
    const bool disposed = dds_dispose(writer_, sample_.data()) == DDS_RETCODE_OK;
    const bool unregistered = dds_unregister_instance(writer_, sample_.data()) == DDS_RETCODE_OK;
    return disposed && unregistered;
  }

  int matched() const override { return matched_.load(); }
  int ownership_strength() const override { return strength_; }

 private:
  static void OnMatched(dds_entity_t, const dds_publication_matched_status_t s, void* arg) {
    auto* self = static_cast<CycloneWriter*>(arg);
    self->matched_ = static_cast<int>(s.current_count);
    if (self->callbacks_.on_matched) {
      self->callbacks_.on_matched(
          {static_cast<std::int32_t>(s.current_count), s.current_count_change});
    }
  }
  static void OnDeadline(dds_entity_t, const dds_offered_deadline_missed_status_t s, void* arg) {
    auto* self = static_cast<CycloneWriter*>(arg);
    if (self->callbacks_.on_deadline_missed) {
      self->callbacks_.on_deadline_missed(
          {static_cast<std::int32_t>(s.total_count), s.total_count_change});
    }
  }
  static void OnIncompatible(dds_entity_t, const dds_offered_incompatible_qos_status_t s,
                             void* arg) {
    auto* self = static_cast<CycloneWriter*>(arg);
    if (self->callbacks_.on_incompatible_qos) {
      self->callbacks_.on_incompatible_qos(
          {static_cast<std::int32_t>(s.total_count), PolicyName(s.last_policy_id)});
    }
  }

  std::shared_ptr<CycloneCore> core_;
  const CycloneType& type_;
  WriterCallbacks callbacks_;
  std::vector<std::max_align_t> sample_;
  dds_entity_t writer_ = 0;
  int strength_ = 0;
  std::mutex mutex_;
  std::atomic<int> matched_{0};
};

class CycloneReader final : public RawReader {
 public:
  CycloneReader(std::shared_ptr<CycloneCore> core, const MessageOps& ops, const std::string& topic,
                const std::string& profile, RawReaderCallbacks callbacks,
                const EndpointOptions& options)
      : core_(std::move(core)),
        ops_(ops),
        type_(FindCycloneType(ops.type_name)),
        callbacks_(std::move(callbacks)),
        message_(ops_.create()),
        key_(ops_.create()),
        key_sample_((type_.size + sizeof(std::max_align_t) - 1) / sizeof(std::max_align_t)) {
    const Qos qos(core_->profiles.Reader(profile), options);
    const dds_entity_t t = core_->TopicFor(type_, topic);
    Listener listener(this);
    dds_lset_data_available(listener.get(), &OnData);
    dds_lset_subscription_matched(listener.get(), &OnMatched);
    dds_lset_requested_deadline_missed(listener.get(), &OnDeadline);
    dds_lset_liveliness_changed(listener.get(), &OnLiveliness);
    dds_lset_requested_incompatible_qos(listener.get(), &OnIncompatible);
    reader_ =
        dds_create_reader(core_->SubscriberFor(options.partition), t, qos.get(), listener.get());
    if (reader_ < 0) {
      ops_.destroy(message_);
      ops_.destroy(key_);
      Check(reader_, "create reader on '" + topic + "' in partition '" + options.partition + "'");
    }
  }

  ~CycloneReader() override {
    dds_delete(reader_);  // returns once no listener call is in progress
    ops_.destroy(message_);
    ops_.destroy(key_);
  }

  int matched() const override { return matched_.load(); }

 private:
  static constexpr int kBatch = 16;

  static void OnData(dds_entity_t reader, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    std::lock_guard lock(self->mutex_);
    void* samples[kBatch] = {};
    dds_sample_info_t infos[kBatch];
    for (;;) {
      const dds_return_t n = dds_take(reader, samples, infos, kBatch, kBatch);
      if (n <= 0) break;
      for (int i = 0; i < n; ++i) self->Deliver(samples[i], infos[i]);
      dds_return_loan(reader, samples, n);
    }
  }

  void Deliver(const void* sample, const dds_sample_info_t& info) {
    if (info.valid_data) {
      type_.from_vendor(sample, message_);
      if (callbacks_.on_data) callbacks_.on_data(message_, {info.source_timestamp});
      return;
    }
    if (info.instance_state == DDS_IST_ALIVE || !ops_.keyed) return;
    // Cyclone fills the key fields of an invalid sample.
    type_.from_vendor(sample, message_);
    ops_.destroy(key_);
    key_ = ops_.create();
    ops_.copy_key(message_, key_);
    if (callbacks_.on_instance_end) {
      callbacks_.on_instance_end(key_, info.instance_state == DDS_IST_NOT_ALIVE_DISPOSED
                                           ? InstanceEnd::kDisposed
                                           : InstanceEnd::kNoWriters);
    }
  }

  static void OnMatched(dds_entity_t, const dds_subscription_matched_status_t s, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    self->matched_ = static_cast<int>(s.current_count);
    if (self->callbacks_.on_matched) {
      self->callbacks_.on_matched(
          {static_cast<std::int32_t>(s.current_count), s.current_count_change});
    }
  }
  static void OnDeadline(dds_entity_t reader, const dds_requested_deadline_missed_status_t s,
                         void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    if (!self->callbacks_.on_deadline_missed) return;
    std::lock_guard lock(self->mutex_);
    const void* key = nullptr;
    if (self->ops_.keyed && s.last_instance_handle != 0 &&
        dds_instance_get_key(reader, s.last_instance_handle, self->key_sample_.data()) ==
            DDS_RETCODE_OK) {
      self->type_.from_vendor(self->key_sample_.data(), self->message_);
      self->ops_.destroy(self->key_);
      self->key_ = self->ops_.create();
      self->ops_.copy_key(self->message_, self->key_);
      key = self->key_;
    }
    self->callbacks_.on_deadline_missed(
        key, {static_cast<std::int32_t>(s.total_count), s.total_count_change});
  }
  static void OnLiveliness(dds_entity_t, const dds_liveliness_changed_status_t s, void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    if (self->callbacks_.on_liveliness_changed) {
      self->callbacks_.on_liveliness_changed({static_cast<std::int32_t>(s.alive_count),
                                              static_cast<std::int32_t>(s.not_alive_count),
                                              s.alive_count_change, s.not_alive_count_change});
    }
  }
  static void OnIncompatible(dds_entity_t, const dds_requested_incompatible_qos_status_t s,
                             void* arg) {
    auto* self = static_cast<CycloneReader*>(arg);
    if (self->callbacks_.on_incompatible_qos) {
      self->callbacks_.on_incompatible_qos(
          {static_cast<std::int32_t>(s.total_count), PolicyName(s.last_policy_id)});
    }
  }

  std::shared_ptr<CycloneCore> core_;
  const MessageOps& ops_;
  const CycloneType& type_;
  RawReaderCallbacks callbacks_;
  void* message_;
  void* key_;
  std::vector<std::max_align_t> key_sample_;  // vendor sample for dds_instance_get_key
  dds_entity_t reader_ = 0;
  std::mutex mutex_;
  std::atomic<int> matched_{0};
};

class CycloneParticipant final : public ParticipantBase {
 public:
  explicit CycloneParticipant(const ParticipantOptions& options) : ParticipantBase(options) {
    core_ = std::make_shared<CycloneCore>();
    core_->profiles = QosProfiles::Load(this->options().qos_file);
    DomainRegistry::Get().Acquire(
        this->options().domain_id,
        CycloneConfigFile(this->options().network, this->options().share_dir),
        this->options().peers);
    core_->domain_id = this->options().domain_id;
    dds_qos_t* qos = dds_create_qos();
    dds_qset_entity_name(qos, this->options().name.c_str());
    const SecurityOptions& security = this->options().security;
    if (security.enabled()) AddSecurity(security, qos);
    core_->participant = dds_create_participant(
        static_cast<dds_domainid_t>(this->options().domain_id), qos, nullptr);
    dds_delete_qos(qos);
    if (core_->participant < 0 && security.enabled()) {
      throw SecurityError("Cyclone DDS's security plugins refused the participant of identity '" +
                          security.identity + "' from " + security.dir + " (" +
                          dds_strretcode(core_->participant) +
                          "; its reason is in the vendor's log)");
    }
    Check(core_->participant,
          "create participant on domain " + std::to_string(this->options().domain_id));
  }

  std::vector<PeerParticipant> DiscoveredParticipants() const override {
    std::lock_guard lock(builtin_mutex_);
    if (builtin_reader_ == 0) {
      builtin_reader_ = dds_create_reader(core_->participant, DDS_BUILTIN_TOPIC_DCPSPARTICIPANT,
                                          nullptr, nullptr);
      if (builtin_reader_ < 0) {
        builtin_reader_ = 0;
        return {};
      }
    }
    dds_guid_t own{};
    dds_get_guid(core_->participant, &own);
    constexpr std::size_t kMost = 256;
    void* samples[kMost] = {nullptr};
    dds_sample_info_t infos[kMost];
    const dds_return_t n = dds_read(builtin_reader_, samples, infos, kMost, kMost);
    std::vector<PeerParticipant> peers;
    for (dds_return_t i = 0; i < n; ++i) {
      const auto* p = static_cast<const dds_builtintopic_participant_t*>(samples[i]);
      if (!infos[i].valid_data || infos[i].instance_state != DDS_IST_ALIVE) continue;
      if (std::memcmp(p->key.v, own.v, 12) == 0) continue;  // this participant itself
      PeerParticipant peer;
      char* name = nullptr;
      if (p->qos != nullptr && dds_qget_entity_name(p->qos, &name) && name != nullptr) {
        peer.name = name;
        dds_free(name);
      }
      peer.vendor = VendorName(p->key.v[0], p->key.v[1]);
      char hex[3];
      for (int b = 0; b < 12; ++b) {
        std::snprintf(hex, sizeof hex, "%02x", static_cast<unsigned>(p->key.v[b]));
        peer.guid += hex;
      }
      peers.push_back(std::move(peer));
    }
    if (n > 0) dds_return_loan(builtin_reader_, samples, n);
    return peers;
  }

 protected:
  std::unique_ptr<RawWriter> CreateRawWriter(const MessageOps& ops, const std::string& topic,
                                             const std::string& profile, WriterCallbacks callbacks,
                                             const EndpointOptions& options) override {
    return std::make_unique<CycloneWriter>(core_, ops, topic, profile, std::move(callbacks),
                                           options);
  }
  std::unique_ptr<RawReader> CreateRawReader(const MessageOps& ops, const std::string& topic,
                                             const std::string& profile,
                                             RawReaderCallbacks callbacks,
                                             const EndpointOptions& options) override {
    return std::make_unique<CycloneReader>(core_, ops, topic, profile, std::move(callbacks),
                                           options);
  }

 private:
  std::shared_ptr<CycloneCore> core_;
  // The reader of the builtin participant topic, made at the first DiscoveredParticipants() (a
  // child of the participant: deleted with it).
  mutable std::mutex builtin_mutex_;
  mutable dds_entity_t builtin_reader_ = 0;
};

}  // namespace

std::unique_ptr<Participant> CreateCycloneParticipant(const ParticipantOptions& options) {
  return std::make_unique<CycloneParticipant>(options);
}

}  // namespace palm::transport::detail
