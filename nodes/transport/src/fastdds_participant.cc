// The Fast DDS 2.9 backend of the transport seam.

#include <fastdds/rtps/common/Locator.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/utils/md5.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/log/Log.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/statistics/dds/domain/DomainParticipant.hpp>
#include <fastdds/statistics/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/statistics/topic_names.hpp>
#include <map>
#include <mutex>
#include <regex>
#include <set>
#include <stdexcept>

#include "backends.h"
#include "fastdds/palmPubSubTypes.h"
#include "fastdds/palmTypeObject.h"
#include "field_convert.h"
#include "palm/transport/vendor_cdr.h"

namespace palm::transport::detail {
namespace {

namespace dds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

// --- palm <-> Fast DDS generated types, from the field lists of messages.h -----------------------

#define PALM_TO_FAST(type, name) ConvertField(in.name, out.name());
#define PALM_FROM_FAST(type, name) ConvertField(in.name(), out.name);
#define PALM_DEFINE_FAST_CONVERSION(T)              \
  void ToFast(const msg::T& in, ::palm::T& out) {   \
    PALM_FIELDS_##T(PALM_TO_FAST)                   \
  }                                                 \
  void FromFast(const ::palm::T& in, msg::T& out) { \
    PALM_FIELDS_##T(PALM_FROM_FAST)                 \
  }
PALM_ALL_MESSAGES(PALM_DEFINE_FAST_CONVERSION)
#undef PALM_DEFINE_FAST_CONVERSION
#undef PALM_FROM_FAST
#undef PALM_TO_FAST

struct FastType {
  dds::TopicDataType* (*make)();
  void (*to_vendor)(const void* palm, void* vendor);
  void (*from_vendor)(const void* vendor, void* palm);
};

const FastType& FindFastType(std::string_view type_name) {
  static const std::map<std::string_view, FastType> kTypes = {
#define PALM_FAST_TYPE_ENTRY(T)                                                      \
  {msg::TypeName<msg::T>(),                                                          \
   FastType{[]() -> dds::TopicDataType* { return new ::palm::T##PubSubType(); },     \
            [](const void* p, void* v) {                                             \
              ToFast(*static_cast<const msg::T*>(p), *static_cast<::palm::T*>(v));   \
            },                                                                       \
            [](const void* v, void* p) {                                             \
              FromFast(*static_cast<const ::palm::T*>(v), *static_cast<msg::T*>(p)); \
            }}},
      PALM_ALL_MESSAGES(PALM_FAST_TYPE_ENTRY)
#undef PALM_FAST_TYPE_ENTRY
  };
  auto it = kTypes.find(type_name);
  if (it == kTypes.end()) {
    throw std::invalid_argument("no Fast DDS type for " + std::string(type_name));
  }
  return it->second;
}

// The participant properties of Fast DDS's builtin DDS-Security plugins (PKI-DH authentication,
// Access-Permissions access control, AES-GCM-GMAC crypto); Fast DDS wants file:/// URIs.
void AddSecurity(const SecurityOptions& security, dds::DomainParticipantQos& qos) {
  const SecurityFiles f = ResolveSecurityFiles(security);
  auto uri = [](const std::string& path) { return "file://" + path; };
  const std::pair<const char*, std::string> kProperties[] = {
      {"dds.sec.auth.plugin", "builtin.PKI-DH"},
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", uri(f.identity_ca)},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", uri(f.certificate)},
      {"dds.sec.auth.builtin.PKI-DH.private_key", uri(f.private_key)},
      {"dds.sec.access.plugin", "builtin.Access-Permissions"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca", uri(f.permissions_ca)},
      {"dds.sec.access.builtin.Access-Permissions.governance", uri(f.governance)},
      {"dds.sec.access.builtin.Access-Permissions.permissions", uri(f.permissions)},
      {"dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC"},
  };
  for (const auto& [name, value] : kProperties) {
    qos.properties().properties().emplace_back(name, value);
  }
}

eprosima::fastrtps::Duration_t ToDuration(double seconds) {
  return eprosima::fastrtps::Duration_t(seconds);
}

// Fast DDS 2.9 meets a Cyclone peer it rediscovers a second late in about two runs of three: it
// answers the peer's announcement (SPDP) at once with a HEARTBEAT of its endpoint-discovery
// writers, which Cyclone drops when it has not yet handled the announcement, and it repeats that
// HEARTBEAT only once a second (docs/decisions/0004-reannouncement-rounds-for-cyclone-peers.md,
// cyclone_participant.cc). So the Cyclone peer
// learns this participant's endpoints only then: measured with a Cyclone finger whose host's link
// was down 3 s, it was commanded again 1.03-1.10 s after the link's return in 5 runs of 6. New
// endpoint-discovery data, sent a little after the discovery, carries a HEARTBEAT Cyclone answers.
// The same holds for this participant coming back from a stall past its lease (Reannounce): its
// peers take it in anew as they hear its SPDP again, so the data sent at once can come too early.
// The listener (or Reannounce) marks when; the owner's loop announces (ReannounceIfDue), since
// the endpoints are made and deleted on that thread. Three rounds: the later ones cover a peer
// that was still busy at the first (a loaded host).
class PeerDiscovery final : public dds::DomainParticipantListener {
 public:
  static constexpr std::chrono::milliseconds kRounds[] = {std::chrono::milliseconds(50),
                                                          std::chrono::milliseconds(150),
                                                          std::chrono::milliseconds(400)};

  // Only a peer found again after it was lost: a first meeting is the Cyclone side's to get right
  // (cyclone_participant.cc), and rounds at every join of a Cyclone finger cost every Fast DDS node
  // three discovery bursts of all its endpoints in the middle of the run (seen: a HIL rotation
  // fell to 160 steps/s of 200 with them).
  void on_participant_discovery(
      dds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
    const auto& peer = info.info.m_guid.guidPrefix;
    std::lock_guard lock(mutex_);
    if (info.status == Status::DISCOVERED_PARTICIPANT &&
        (known_.size() < kMostLost || known_.count(peer) != 0)) {
      PeerParticipant& p = known_[peer];
      p.name = info.info.m_participantName.to_string();
      p.vendor = VendorName(info.info.m_VendorId[0], info.info.m_VendorId[1]);
      char hex[3];
      p.guid.clear();
      for (auto byte : peer.value) {
        std::snprintf(hex, sizeof hex, "%02x", static_cast<unsigned>(byte));
        p.guid += hex;
      }
    } else if (info.status == Status::REMOVED_PARTICIPANT ||
               info.status == Status::DROPPED_PARTICIPANT) {
      known_.erase(peer);
    }
    if (info.info.m_VendorId == eprosima::fastrtps::rtps::c_VendorId_eProsima) return;
    if (info.status == Status::REMOVED_PARTICIPANT || info.status == Status::DROPPED_PARTICIPANT) {
      if (lost_.size() < kMostLost) lost_.insert(peer);
    } else if (info.status == Status::DISCOVERED_PARTICIPANT && lost_.erase(peer) != 0) {
      Arm();
    }
  }

  // Writers of the domain as discovery announces them: the topic and first partition of each, for
  // naming the ends of Fast DDS's statistics samples (WatchRawStatistics). Bounded as known_ is.
  void on_publisher_discovery(dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
    std::lock_guard lock(mutex_);
    if (info.status == Status::REMOVED_WRITER) {
      writers_.erase(info.info.guid());
      return;
    }
    if (writers_.size() >= kMostEndpoints && writers_.count(info.info.guid()) == 0) return;
    const auto partitions = info.info.m_qos.m_partition.names();
    writers_[info.info.guid()] = {info.info.topicName().to_string(),
                                  partitions.empty() ? std::string() : partitions.front()};
  }

  // The topic and partition of a writer, and its participant's name, as discovered ("" when not).
  void Name(const eprosima::fastrtps::rtps::GUID_t& writer,
            const eprosima::fastrtps::rtps::GuidPrefix_t& reader, StatisticsLatency* out) const {
    std::lock_guard lock(mutex_);
    if (auto w = writers_.find(writer); w != writers_.end()) {
      out->topic = w->second.first;
      out->partition = w->second.second;
    }
    if (auto p = known_.find(writer.guidPrefix); p != known_.end()) out->writer = p->second.name;
    if (auto p = known_.find(reader); p != known_.end()) out->reader = p->second.name;
  }

  // The peers discovered and not lost (any thread).
  std::vector<PeerParticipant> Known() const {
    std::lock_guard lock(mutex_);
    std::vector<PeerParticipant> peers;
    for (const auto& [guid, p] : known_) peers.push_back(p);
    return peers;
  }

  // Rounds from now on (any thread).
  void Arm() { since_ns_.store(Now(), std::memory_order_release); }

  // On the owner's loop: whether a round is due (each once; rounds a late loop missed are one).
  bool Due() {
    const std::int64_t since = since_ns_.load(std::memory_order_acquire);
    if (since == 0) return false;
    if (since != served_for_) {
      served_for_ = since;
      next_round_ = 0;
    }
    const std::int64_t elapsed = Now() - since;
    std::size_t due = next_round_;
    while (due < std::size(kRounds) && elapsed >= std::chrono::nanoseconds(kRounds[due]).count())
      ++due;
    if (due == next_round_) return false;
    next_round_ = due;
    return true;
  }

 private:
  static std::int64_t Now() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }

  static constexpr std::size_t kMostLost = 1024;  // a bound on what a flood of peers can take
  static constexpr std::size_t kMostEndpoints = 16384;
  std::map<eprosima::fastrtps::rtps::GUID_t, std::pair<std::string, std::string>>
      writers_;  // topic, first partition
  mutable std::mutex mutex_;
  std::set<eprosima::fastrtps::rtps::GuidPrefix_t> lost_;  // foreign peers lost, not yet back
  std::map<eprosima::fastrtps::rtps::GuidPrefix_t, PeerParticipant> known_;  // every peer now
  std::atomic<std::int64_t> since_ns_{0};
  std::int64_t served_for_ = 0;  // the owner's loop's: the mark its rounds are for
  std::size_t next_round_ = 0;
};

// The DDS entities of one participant, shared by every endpoint made from it so that the
// participant outlives its endpoints whatever order the owner destroys them in.
struct FastCore {
  PeerDiscovery peers;  // the participant's listener: declared first, so it outlives it
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  std::mutex mutex;
  std::map<std::string, dds::Topic*> topics;
  std::map<std::string, dds::TypeSupport> types;
  std::string security_identity;  // DDS-Security on: the identity (a refusal names it); "" off

  // The error of an entity Fast DDS did not make: with security on, most likely its permissions.
  [[noreturn]] void Refused(const std::string& what) const {
    if (security_identity.empty()) throw std::runtime_error("Fast DDS could not " + what);
    throw SecurityError("Fast DDS could not " + what + ": not allowed by the permissions of '" +
                        security_identity + "' (or see Fast DDS's log)");
  }

  ~FastCore() {
    if (participant == nullptr) return;
    participant->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }

  dds::Topic* TopicFor(const MessageOps& ops, const std::string& name) {
    std::lock_guard lock(mutex);
    if (auto it = topics.find(name); it != topics.end()) {
      if (it->second->get_type_name() != ops.type_name) {
        throw std::invalid_argument("topic '" + name + "' already has type " +
                                    it->second->get_type_name());
      }
      return it->second;
    }
    if (types.find(ops.type_name) == types.end()) {
      dds::TypeSupport type(FindFastType(ops.type_name).make());
      // Cyclone 0.10 refuses Fast DDS 2.9's TYPE_INFORMATION discovery parameter (it drops the
      // whole endpoint as invalid), so announce the type object only: monitoring tools of Fast DDS
      // still see the types, and Cyclone ignores it.
      type->auto_fill_type_information(false);
      type->auto_fill_type_object(true);
      if (type.register_type(participant) != ReturnCode_t::RETCODE_OK) {
        throw std::runtime_error(std::string("Fast DDS refused type ") + ops.type_name);
      }
      types.emplace(ops.type_name, type);
    }
    dds::Topic* topic = participant->create_topic(name, ops.type_name, dds::TOPIC_QOS_DEFAULT);
    if (topic == nullptr) Refused("create topic '" + name + "'");
    topics.emplace(name, topic);
    return topic;
  }

  dds::TypeSupport Type(const MessageOps& ops) {
    std::lock_guard lock(mutex);
    return types.at(ops.type_name);
  }

  // The publisher (subscriber) of a partition, made on first use and kept: "" is the default one.
  dds::Publisher* PublisherFor(const std::string& partition) {
    return EntityFor(
        partition, publisher, publishers, dds::PUBLISHER_QOS_DEFAULT,
        [this](const dds::PublisherQos& q) { return participant->create_publisher(q); });
  }
  dds::Subscriber* SubscriberFor(const std::string& partition) {
    return EntityFor(
        partition, subscriber, subscribers, dds::SUBSCRIBER_QOS_DEFAULT,
        [this](const dds::SubscriberQos& q) { return participant->create_subscriber(q); });
  }
  std::vector<dds::Publisher*> AllPublishers() { return All(publisher, publishers); }
  std::vector<dds::Subscriber*> AllSubscribers() { return All(subscriber, subscribers); }

  template <class Entity, class Qos, class Create>
  Entity* EntityFor(const std::string& partition, Entity* default_entity,
                    std::map<std::string, Entity*>& cache, Qos qos, Create create) {
    if (partition.empty()) return default_entity;
    std::lock_guard lock(mutex);
    auto& e = cache[partition];
    if (e == nullptr) {
      qos.partition().push_back(partition.c_str());
      e = create(qos);
      if (e == nullptr) {
        throw std::runtime_error("Fast DDS could not create a publisher or subscriber in '" +
                                 partition + "'");
      }
    }
    return e;
  }
  template <class Entity>
  std::vector<Entity*> All(Entity* default_entity, const std::map<std::string, Entity*>& cache) {
    std::lock_guard lock(mutex);
    std::vector<Entity*> v{default_entity};
    for (const auto& [name, e] : cache) v.push_back(e);
    return v;
  }
  std::map<std::string, dds::Publisher*> publishers;    // under mutex, by partition
  std::map<std::string, dds::Subscriber*> subscribers;  // under mutex, by partition
};

class FastWriter final : public RawWriter, public dds::DataWriterListener {
 public:
  FastWriter(std::shared_ptr<FastCore> core, const MessageOps& ops, const std::string& topic,
             const std::string& profile, WriterCallbacks callbacks, const EndpointOptions& options)
      : core_(std::move(core)),
        type_(FindFastType(ops.type_name)),
        callbacks_(std::move(callbacks)) {
    dds::Topic* t = core_->TopicFor(ops, topic);
    support_ = core_->Type(ops);
    publisher_ = core_->PublisherFor(options.partition);
    dds::DataWriterQos qos;
    if (publisher_->get_datawriter_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
      throw std::invalid_argument("no data_writer profile '" + profile + "' in the QoS file");
    }
    if (options.deadline_s > 0.0) qos.deadline().period = ToDuration(options.deadline_s);
    if (options.ownership_strength >= 0) {
      qos.ownership_strength().value = static_cast<std::uint32_t>(options.ownership_strength);
    }
    strength_ = static_cast<int>(qos.ownership_strength().value);
    sample_ = support_.create_data();
    writer_ = publisher_->create_datawriter(t, qos, this, dds::StatusMask::all());
    if (writer_ == nullptr) {
      support_.delete_data(sample_);
      core_->Refused("create a writer on '" + topic + "' in partition '" + options.partition + "'");
    }
  }

  ~FastWriter() override {
    writer_->set_listener(nullptr);
    publisher_->delete_datawriter(writer_);
    support_.delete_data(sample_);
  }

  bool Write(const void* msg) override {
    std::lock_guard lock(mutex_);
    type_.to_vendor(msg, sample_);
    return writer_->write(sample_);
  }

  bool Dispose(const void* key) override {
    std::lock_guard lock(mutex_);
    type_.to_vendor(key, sample_);
    // Unregistered too: the writer is done with the instance, so its offered deadline no longer
    // applies to it (a left finger's instance kept counting misses at 20/s).
    const bool disposed = writer_->dispose(sample_, dds::HANDLE_NIL) == ReturnCode_t::RETCODE_OK;
    const bool unregistered =
        writer_->unregister_instance(sample_, dds::HANDLE_NIL) == ReturnCode_t::RETCODE_OK;
    return disposed && unregistered;
  }

  int matched() const override { return matched_.load(); }
  int ownership_strength() const override { return strength_; }

  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& s) override {
    matched_ = s.current_count;
    if (callbacks_.on_matched) callbacks_.on_matched({s.current_count, s.current_count_change});
  }
  void on_offered_deadline_missed(dds::DataWriter*,
                                  const dds::OfferedDeadlineMissedStatus& s) override {
    if (callbacks_.on_deadline_missed) {
      callbacks_.on_deadline_missed({static_cast<std::int32_t>(s.total_count),
                                     static_cast<std::int32_t>(s.total_count_change)});
    }
  }
  void on_offered_incompatible_qos(dds::DataWriter*,
                                   const dds::OfferedIncompatibleQosStatus& s) override {
    if (callbacks_.on_incompatible_qos) {
      callbacks_.on_incompatible_qos(
          {static_cast<std::int32_t>(s.total_count), PolicyName(s.last_policy_id)});
    }
  }

 private:
  std::shared_ptr<FastCore> core_;
  const FastType& type_;
  WriterCallbacks callbacks_;
  dds::TypeSupport support_;
  void* sample_ = nullptr;
  dds::Publisher* publisher_ = nullptr;  // its partition's (the core's)
  dds::DataWriter* writer_ = nullptr;
  int strength_ = 0;
  std::mutex mutex_;
  std::atomic<int> matched_{0};
};

class FastReader final : public RawReader, public dds::DataReaderListener {
 public:
  FastReader(std::shared_ptr<FastCore> core, const MessageOps& ops, const std::string& topic,
             const std::string& profile, RawReaderCallbacks callbacks,
             const EndpointOptions& options)
      : core_(std::move(core)),
        ops_(ops),
        type_(FindFastType(ops.type_name)),
        callbacks_(std::move(callbacks)) {
    dds::Topic* t = core_->TopicFor(ops, topic);
    support_ = core_->Type(ops);
    subscriber_ = core_->SubscriberFor(options.partition);
    dds::DataReaderQos qos;
    if (subscriber_->get_datareader_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
      throw std::invalid_argument("no data_reader profile '" + profile + "' in the QoS file");
    }
    if (options.deadline_s > 0.0) qos.deadline().period = ToDuration(options.deadline_s);
    if (options.deadline_s < 0.0) qos.deadline().period = eprosima::fastrtps::c_TimeInfinite;
    exclusive_ = qos.ownership().kind == dds::EXCLUSIVE_OWNERSHIP_QOS;
    sample_ = support_.create_data();
    message_ = ops_.create();
    reader_ = subscriber_->create_datareader(t, qos, this, dds::StatusMask::all());
    if (reader_ == nullptr) {
      support_.delete_data(sample_);
      ops_.destroy(message_);
      core_->Refused("create a reader on '" + topic + "' in partition '" + options.partition + "'");
    }
  }

  ~FastReader() override {
    reader_->set_listener(nullptr);
    {
      // Wait for a listener call in progress.
      std::lock_guard lock(mutex_);
    }
    subscriber_->delete_datareader(reader_);
    support_.delete_data(sample_);
    ops_.destroy(message_);
    for (auto& [handle, key] : keys_) ops_.destroy(key);
  }

  int matched() const override { return matched_.load(); }

  void on_data_available(dds::DataReader* reader) override {
    std::lock_guard lock(mutex_);
    dds::SampleInfo info;
    while (reader->take_next_sample(sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (info.valid_data) {
        type_.from_vendor(sample_, message_);
        if (ops_.keyed) {
          RememberKey(info.instance_handle);
          written_by_[info.publication_handle].insert(info.instance_handle);
        }
        if (callbacks_.on_data) callbacks_.on_data(message_, {info.source_timestamp.to_ns()});
      } else if (info.instance_state != dds::ALIVE_INSTANCE_STATE) {
        EndInstance(info);
      }
    }
  }

  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& s) override {
    matched_ = s.current_count;
    // With EXCLUSIVE ownership only the owner's samples arrive, so this reader cannot know which
    // other writers write an instance: while any writer is left, DDS's own instance state says
    // when an instance has no writers.
    if (s.current_count_change < 0 && !(exclusive_ && s.current_count > 0)) {
      WriterGone(s.last_publication_handle);
    }
    if (callbacks_.on_matched) callbacks_.on_matched({s.current_count, s.current_count_change});
  }
  void on_requested_deadline_missed(dds::DataReader*,
                                    const dds::RequestedDeadlineMissedStatus& s) override {
    if (!callbacks_.on_deadline_missed) return;
    std::lock_guard lock(mutex_);
    auto it = keys_.find(s.last_instance_handle);
    callbacks_.on_deadline_missed(it == keys_.end() ? nullptr : it->second,
                                  {static_cast<std::int32_t>(s.total_count),
                                   static_cast<std::int32_t>(s.total_count_change)});
  }
  void on_liveliness_changed(dds::DataReader*, const dds::LivelinessChangedStatus& s) override {
    if (callbacks_.on_liveliness_changed) {
      callbacks_.on_liveliness_changed(
          {s.alive_count, s.not_alive_count, s.alive_count_change, s.not_alive_count_change});
    }
  }
  void on_requested_incompatible_qos(dds::DataReader*,
                                     const dds::RequestedIncompatibleQosStatus& s) override {
    if (callbacks_.on_incompatible_qos) {
      callbacks_.on_incompatible_qos(
          {static_cast<std::int32_t>(s.total_count), PolicyName(s.last_policy_id)});
    }
  }

 private:
  // Fast DDS gives no key with an invalid sample: remember each instance's key when it is alive.
  void RememberKey(const dds::InstanceHandle_t& handle) {
    auto [it, inserted] = keys_.try_emplace(handle, nullptr);
    if (inserted) it->second = ops_.create();
    ops_.copy_key(message_, it->second);
  }

  // Fast DDS 2.9 does not always turn the loss of a writer (its participant's lease expired) into a
  // NOT_ALIVE_NO_WRITERS sample: end here every instance that writer alone wrote.
  void WriterGone(const dds::InstanceHandle_t& writer) {
    std::lock_guard lock(mutex_);
    auto gone = written_by_.find(writer);
    if (gone == written_by_.end()) return;
    const std::set<dds::InstanceHandle_t> instances = std::move(gone->second);
    written_by_.erase(gone);
    for (const auto& instance : instances) {
      bool other_writer = false;
      for (const auto& [w, written] : written_by_)
        other_writer = other_writer || written.count(instance);
      if (other_writer) continue;
      auto it = keys_.find(instance);
      if (it == keys_.end()) continue;
      if (callbacks_.on_instance_end)
        callbacks_.on_instance_end(it->second, InstanceEnd::kNoWriters);
      ops_.destroy(it->second);
      keys_.erase(it);
    }
  }

  void EndInstance(const dds::SampleInfo& info) {
    auto it = keys_.find(info.instance_handle);
    if (it == keys_.end()) return;  // an instance this reader never saw alive
    if (callbacks_.on_instance_end) {
      callbacks_.on_instance_end(it->second,
                                 info.instance_state == dds::NOT_ALIVE_DISPOSED_INSTANCE_STATE
                                     ? InstanceEnd::kDisposed
                                     : InstanceEnd::kNoWriters);
    }
    ops_.destroy(it->second);
    keys_.erase(it);
  }

  std::shared_ptr<FastCore> core_;
  const MessageOps& ops_;
  const FastType& type_;
  RawReaderCallbacks callbacks_;
  dds::TypeSupport support_;
  void* sample_ = nullptr;
  void* message_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;  // its partition's (the core's)
  dds::DataReader* reader_ = nullptr;
  bool exclusive_ = false;  // EXCLUSIVE ownership
  std::mutex mutex_;
  std::map<dds::InstanceHandle_t, void*> keys_;
  std::map<dds::InstanceHandle_t, std::set<dds::InstanceHandle_t>>
      written_by_;  // writer -> instances
  std::atomic<int> matched_{0};
};

// The statistics topics a participant with ParticipantOptions::statistics writes: every one.
constexpr const char* kFastDdsStatisticsTopicNames[] = {
    eprosima::fastdds::statistics::HISTORY_LATENCY_TOPIC,
    eprosima::fastdds::statistics::NETWORK_LATENCY_TOPIC,
    eprosima::fastdds::statistics::PUBLICATION_THROUGHPUT_TOPIC,
    eprosima::fastdds::statistics::SUBSCRIPTION_THROUGHPUT_TOPIC,
    eprosima::fastdds::statistics::RTPS_SENT_TOPIC,
    eprosima::fastdds::statistics::RTPS_LOST_TOPIC,
    eprosima::fastdds::statistics::HEARTBEAT_COUNT_TOPIC,
    eprosima::fastdds::statistics::ACKNACK_COUNT_TOPIC,
    eprosima::fastdds::statistics::NACKFRAG_COUNT_TOPIC,
    eprosima::fastdds::statistics::GAP_COUNT_TOPIC,
    eprosima::fastdds::statistics::DATA_COUNT_TOPIC,
    eprosima::fastdds::statistics::RESENT_DATAS_TOPIC,
    eprosima::fastdds::statistics::SAMPLE_DATAS_TOPIC,
    eprosima::fastdds::statistics::PDP_PACKETS_TOPIC,
    eprosima::fastdds::statistics::EDP_PACKETS_TOPIC,
    eprosima::fastdds::statistics::DISCOVERY_TOPIC,
    eprosima::fastdds::statistics::PHYSICAL_DATA_TOPIC,
};

// The writer-reader pairs a participant's statistics writer keeps (and 16 participants' a
// watching reader): one per input stream and writer of it.
constexpr std::int32_t kStatisticsInstances = 512;

// Fast DDS's statistics sample of a writer-reader latency: WriterReaderData of Fast DDS's
// statistics types.idl (the writer's GUID, the reader's GUID, a float: nanoseconds for the
// history-to-history latency), read from its bytes. Debian's libfastrtps has the type compiled in
// but installs no header for it, so this type of palm's carries the same name and layout: 12
// octets of GUID prefix and 4 of entity id twice, then the float, in XCDR1.
struct WriterReaderSample {
  std::array<std::uint8_t, 16> writer{}, reader{};
  float data = 0.0f;
};

class WriterReaderDataType final : public dds::TopicDataType {
 public:
  static constexpr std::uint32_t kSize = 4 + 16 + 16 + 4;  // encapsulation, two GUIDs, a float

  WriterReaderDataType() {
    setName("eprosima::fastdds::statistics::WriterReaderData");
    m_typeSize = kSize;
    m_isGetKeyDefined = true;  // both GUIDs are its key
    auto_fill_type_object(false);
    auto_fill_type_information(false);
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    if (payload->max_size < kSize) return false;
    const auto* s = static_cast<const WriterReaderSample*>(data);
    const std::uint8_t header[4] = {0x00, 0x01, 0x00, 0x00};  // CDR_LE
    std::memcpy(payload->data, header, 4);
    std::memcpy(payload->data + 4, s->writer.data(), 16);
    std::memcpy(payload->data + 20, s->reader.data(), 16);
    std::memcpy(payload->data + 36, &s->data, 4);
    payload->length = kSize;
    payload->encapsulation = CDR_LE;
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    if (payload->length < kSize || payload->data[0] != 0x00 || payload->data[1] > 0x01)
      return false;
    auto* s = static_cast<WriterReaderSample*>(data);
    std::memcpy(s->writer.data(), payload->data + 4, 16);
    std::memcpy(s->reader.data(), payload->data + 20, 16);
    std::uint8_t raw[4];
    std::memcpy(raw, payload->data + 36, 4);
    if (payload->data[1] == 0x00) std::reverse(raw, raw + 4);  // CDR_BE
    std::memcpy(&s->data, raw, 4);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void*) override {
    return [] { return kSize; };
  }
  void* createData() override { return new WriterReaderSample(); }
  void deleteData(void* data) override { delete static_cast<WriterReaderSample*>(data); }
  // A key of 32 octets: its MD5, as for every key longer than 16.
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle, bool) override {
    const auto* s = static_cast<const WriterReaderSample*>(data);
    MD5 md5;
    md5.init();
    md5.update(s->writer.data(), 16);
    md5.update(s->reader.data(), 16);
    md5.finalize();
    std::memcpy(handle->value, md5.digest, 16);
    return true;
  }
};

eprosima::fastrtps::rtps::GUID_t ToGuid(const std::array<std::uint8_t, 16>& raw) {
  eprosima::fastrtps::rtps::GUID_t g;
  std::memcpy(g.guidPrefix.value, raw.data(), 12);
  std::memcpy(g.entityId.value, raw.data() + 12, 4);
  return g;
}

// A reader of _fastdds_statistics_history2history_latency. Fast DDS's statistics writers publish in
// pull mode (their samples go out when a reader asks), so the reader is RELIABLE; it keeps the
// newest 100 of each writer-reader pair.
class FastStatisticsReader final : public dds::DataReaderListener {
 public:
  FastStatisticsReader(std::shared_ptr<FastCore> core,
                       std::function<void(const StatisticsLatency&)> on_latency)
      : core_(std::move(core)), on_latency_(std::move(on_latency)) {
    dds::TypeSupport type(new WriterReaderDataType());
    if (type.register_type(core_->participant) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("Fast DDS refused the statistics type " + type.get_type_name() +
                               " (is FASTDDS_STATISTICS set in this process's environment?)");
    }
    topic_ = core_->participant->create_topic(kTopic, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (topic_ == nullptr) core_->Refused(std::string("create topic '") + kTopic + "'");
    dds::DataReaderQos qos = dds::DATAREADER_QOS_DEFAULT;
    qos.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
    qos.durability().kind = dds::VOLATILE_DURABILITY_QOS;
    qos.history().kind = dds::KEEP_LAST_HISTORY_QOS;
    qos.history().depth = 100;
    // An instance per writer-reader pair of the domain (Fast DDS's default: 10).
    qos.resource_limits().max_instances = 16 * kStatisticsInstances;
    qos.resource_limits().max_samples_per_instance = 100;
    qos.resource_limits().max_samples = 16 * kStatisticsInstances * 100;
    reader_ =
        core_->subscriber->create_datareader(topic_, qos, this, dds::StatusMask::data_available());
    if (reader_ == nullptr) core_->Refused(std::string("create a reader on '") + kTopic + "'");
  }
  ~FastStatisticsReader() override {
    reader_->set_listener(nullptr);
    {
      std::lock_guard lock(mutex_);  // a listener call in progress
    }
    core_->subscriber->delete_datareader(reader_);
    core_->participant->delete_topic(topic_);
  }

  void on_data_available(dds::DataReader* reader) override {
    std::lock_guard lock(mutex_);
    dds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      StatisticsLatency l;
      core_->peers.Name(ToGuid(sample_.writer), ToGuid(sample_.reader).guidPrefix, &l);
      l.latency_s = 1e-9 * static_cast<double>(sample_.data);
      on_latency_(l);
    }
  }

 private:
  static constexpr const char* kTopic = "_fastdds_statistics_history2history_latency";
  std::shared_ptr<FastCore> core_;
  std::function<void(const StatisticsLatency&)> on_latency_;
  dds::Topic* topic_ = nullptr;
  dds::DataReader* reader_ = nullptr;
  std::mutex mutex_;
  WriterReaderSample sample_;
};

// Fast DDS logs "DATA_WRITER Error: Could not set the next deadline in the history" when the
// offered-deadline timer of a writer fires for an instance palm has unregistered (Dispose: a node
// leaving gracefully, a finger leaving the coordinator's set): the timer's instance is gone, so
// there is no next deadline to set. Nothing failed, and the line was a successful demo's only
// error; every other Fast DDS message is still printed.
void FilterUnregisteredDeadlineMessage() {
  static std::once_flag once;
  std::call_once(once, [] {
    eprosima::fastdds::dds::Log::SetErrorStringFilter(
        std::regex("^(?!Could not set the next deadline in the history)"));
  });
}

// Fast DDS 2.9 delivers between participants of one process on the writer's thread
// (intraprocess delivery), and two participants' liveliness announcements then deadlock (each
// event thread holds its participant's PDP mutex and waits for the other's: eProsima/Fast-DDS
// issue 1950). A finger host (several fingers, each its own participant) hung so at its start, 4
// participants of 4, every run. Off, samples between them go through the transport like any
// other's; a process of one participant is not changed by it (its endpoints' samples to each
// other, the only ones it delivered in-process, take the loopback).
void IntraprocessDeliveryOff() {
  static std::once_flag once;
  std::call_once(once, [] {
    eprosima::fastrtps::LibrarySettingsAttributes settings =
        eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings();
    settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
  });
}

class FastParticipant final : public ParticipantBase {
 public:
  explicit FastParticipant(const ParticipantOptions& options) : ParticipantBase(options) {
    FilterUnregisteredDeadlineMessage();
    auto* factory = dds::DomainParticipantFactory::get_instance();
    LoadProfilesOnce(this->options().qos_file);
    IntraprocessDeliveryOff();
    const std::string profile = "palm.participant." + this->options().network;
    dds::DomainParticipantQos qos;
    if (factory->get_participant_qos_from_profile(profile, qos) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("no participant profile '" + profile + "' in " +
                               this->options().qos_file);
    }
    qos.name(this->options().name);
    if (this->options().network == "unicast") {
      // Each peer address on the discovery ports of participant ids 0..maxInitialPeersRange-1.
      auto& peers = qos.wire_protocol().builtin.initialPeersList;
      peers.clear();
      for (const auto& p : this->options().peers.empty() ? std::vector<std::string>{"127.0.0.1"}
                                                         : this->options().peers) {
        eprosima::fastrtps::rtps::Locator_t locator;
        eprosima::fastrtps::rtps::IPLocator::setIPv4(locator, p);
        peers.push_back(locator);
      }
    }
    const SecurityOptions& security = this->options().security;
    if (security.enabled()) AddSecurity(security, qos);
    core_ = std::make_shared<FastCore>();
    if (security.enabled()) core_->security_identity = security.identity;
    core_->participant = factory->create_participant(this->options().domain_id, qos, &core_->peers,
                                                     dds::StatusMask::none());
    if (core_->participant == nullptr && security.enabled()) {
      throw SecurityError("Fast DDS's security plugins refused the participant of identity '" +
                          security.identity + "' from " + security.dir +
                          " (its reason is in the vendor's log)");
    }
    if (core_->participant == nullptr) {
      throw std::runtime_error("Fast DDS could not create a participant on domain " +
                               std::to_string(this->options().domain_id));
    }
    if (this->options().statistics) EnableStatistics();
    core_->publisher = core_->participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    core_->subscriber = core_->participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    if (core_->publisher == nullptr || core_->subscriber == nullptr) {
      throw std::runtime_error("Fast DDS could not create a publisher or subscriber");
    }
  }

  bool ReannounceIfDue() override {
    if (!core_->peers.Due()) return false;
    Announce();
    return true;
  }

  void Reannounce() override {
    Announce();
    core_->peers.Arm();  // and again in rounds, as the peers take this participant in anew
  }

  std::vector<PeerParticipant> DiscoveredParticipants() const override {
    return core_->peers.Known();
  }

  // Fast DDS's statistics writers (Debian's 2.9 is built with FASTDDS_STATISTICS), with Fast DDS's
  // recommended QoS (pull mode: a reader asks for the newest 10 samples of each writer-reader
  // pair, here at each heartbeat, 0.1 s) but room for every pair: the writers the property
  // fastdds.statistics (or the environment variable FASTDDS_STATISTICS) enables keep Fast DDS's
  // default of 10 instances and drop the 11th silently, and a palm_monitor beside a realtime
  // hold_4f set then read none of palm_world's readers. In push mode every latency of every sample
  // went to the monitor, which lost its peers' leases under them on a loaded host.
  void EnableStatistics() {
    namespace statistics = eprosima::fastdds::statistics;
    auto* participant = statistics::dds::DomainParticipant::narrow(core_->participant);
    if (participant == nullptr) {
      throw std::runtime_error("this Fast DDS is built without statistics (FASTDDS_STATISTICS)");
    }
    dds::DataWriterQos qos = statistics::dds::STATISTICS_DATAWRITER_QOS;
    qos.reliable_writer_qos().times.heartbeatPeriod = ToDuration(0.1);  // a pull every 0.1 s
    // One instance per writer-reader pair: Fast DDS's default of 10 drops the 11th silently.
    qos.resource_limits().max_instances = kStatisticsInstances;
    qos.resource_limits().max_samples_per_instance = qos.history().depth;
    qos.resource_limits().max_samples = kStatisticsInstances * qos.history().depth;
    for (const char* topic : kFastDdsStatisticsTopicNames) {
      if (participant->enable_statistics_datawriter(topic, qos) != ReturnCode_t::RETCODE_OK) {
        throw std::runtime_error(
            std::string("Fast DDS could not enable its statistics writer of ") + topic);
      }
    }
  }

  ~FastParticipant() override { statistics_.reset(); }  // before the core's entities go

 private:
  void Announce() {
    // A new USER_DATA value per round: set_qos with a changed policy makes Fast DDS publish the
    // endpoint's discovery data anew (an unacknowledged change, sent and repaired at once).
    const std::uint8_t round = ++reannounced_;
    auto touch = [round](auto* entity) {
      auto qos = entity->get_qos();
      qos.user_data().data_vec() = {'p', 'a', 'l', 'm', round};
      (void)entity->set_qos(qos);
    };
    for (dds::Publisher* p : core_->AllPublishers()) {
      std::vector<dds::DataWriter*> writers;
      p->get_datawriters(writers);
      for (auto* w : writers) touch(w);
    }
    for (dds::Subscriber* s : core_->AllSubscribers()) {
      std::vector<dds::DataReader*> readers;
      s->get_datareaders(readers);
      for (auto* r : readers) touch(r);
    }
  }

 protected:
  std::unique_ptr<RawWriter> CreateRawWriter(const MessageOps& ops, const std::string& topic,
                                             const std::string& profile, WriterCallbacks callbacks,
                                             const EndpointOptions& options) override {
    return std::make_unique<FastWriter>(core_, ops, topic, profile, std::move(callbacks), options);
  }
  std::unique_ptr<RawReader> CreateRawReader(const MessageOps& ops, const std::string& topic,
                                             const std::string& profile,
                                             RawReaderCallbacks callbacks,
                                             const EndpointOptions& options) override {
    return std::make_unique<FastReader>(core_, ops, topic, profile, std::move(callbacks), options);
  }
  bool WatchRawStatistics(std::function<void(const StatisticsLatency&)> on_latency) override {
    if (statistics_) throw std::logic_error("WatchStatistics called twice");
    statistics_ = std::make_unique<FastStatisticsReader>(core_, std::move(on_latency));
    return true;
  }

 private:
  // Fast DDS keeps loaded profiles for the life of the process and refuses a second load of the
  // same names; the type objects (for monitoring tools) are registered once as well.
  static void LoadProfilesOnce(const std::string& file) {
    static std::mutex mutex;
    static std::set<std::string> loaded;
    std::lock_guard lock(mutex);
    if (loaded.empty()) registerpalmTypes();
    if (loaded.count(file) != 0) return;
    if (dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) !=
        ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("Fast DDS could not load QoS profiles from '" + file + "'");
    }
    loaded.insert(file);
  }

  std::shared_ptr<FastCore> core_;
  std::unique_ptr<FastStatisticsReader> statistics_;
  std::uint8_t reannounced_ = 0;
};

}  // namespace

std::unique_ptr<Participant> CreateFastDdsParticipant(const ParticipantOptions& options) {
  return std::make_unique<FastParticipant>(options);
}

}  // namespace palm::transport::detail

namespace palm::transport {

std::vector<std::uint8_t> FastDdsCdr(const void* message, const char* type_name) {
  const detail::FastType& t = detail::FindFastType(type_name);
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type(t.make());
  void* sample = type->createData();
  t.to_vendor(message, sample);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type->getSerializedSizeProvider(sample)());
  const bool ok = type->serialize(sample, &payload);
  type->deleteData(sample);
  if (!ok) throw std::runtime_error(std::string("Fast DDS could not serialise a ") + type_name);
  return std::vector<std::uint8_t>(payload.data, payload.data + payload.length);
}

}  // namespace palm::transport
