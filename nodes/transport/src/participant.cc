#include <fnmatch.h>

#include <cstdlib>
#include <mutex>
#include <stdexcept>

#include "backends.h"
#include "palm/transport/transport.h"

namespace palm::transport {

bool PartitionsMatch(const std::string& writer, const std::string& reader) {
  if (writer == reader) return true;
  return fnmatch(reader.c_str(), writer.c_str(), 0) == 0 ||
         fnmatch(writer.c_str(), reader.c_str(), 0) == 0;
}

std::string_view ToString(Backend backend) {
  switch (backend) {
    case Backend::kFastDds:
      return "fastdds";
    case Backend::kCyclone:
      return "cyclone";
    case Backend::kInMemory:
      return "inmemory";
  }
  return "?";
}

Backend ParseBackend(std::string_view name) {
  for (Backend b : {Backend::kFastDds, Backend::kCyclone, Backend::kInMemory}) {
    if (name == ToString(b)) return b;
  }
  throw std::invalid_argument("unknown DDS backend '" + std::string(name) +
                              "' (expected fastdds, cyclone or inmemory)");
}

namespace {
std::string DeployDir() {
  if (const char* dir = std::getenv("PALM_DEPLOY_DIR"); dir != nullptr && *dir != '\0') return dir;
  return PALM_DEFAULT_DEPLOY_DIR;
}
}  // namespace

std::string DefaultQosFile() {
  return DeployDir() + "/dds/palm_qos.xml";
}

std::string CycloneConfigFile(std::string_view network) {
  return DeployDir() + "/dds/cyclone-" + std::string(network) + ".xml";
}

struct Participant::ErrorSink {
  std::mutex mutex;
  std::uint64_t count = 0;
  std::exception_ptr first;
};

Participant::Participant(ParticipantOptions options)
    : options_(std::move(options)), errors_(std::make_unique<ErrorSink>()) {
  if (options_.qos_file.empty()) options_.qos_file = DefaultQosFile();
}

Participant::~Participant() = default;

std::uint64_t Participant::listener_errors() const {
  std::lock_guard lock(errors_->mutex);
  return errors_->count;
}

void Participant::RethrowListenerError() {
  std::exception_ptr error;
  {
    std::lock_guard lock(errors_->mutex);
    std::swap(error, errors_->first);
  }
  if (error) std::rethrow_exception(error);
}

void Participant::KeepListenerError(std::exception_ptr error) noexcept {
  std::lock_guard lock(errors_->mutex);
  ++errors_->count;
  if (!errors_->first) errors_->first = std::move(error);
}

std::unique_ptr<Participant> Participant::Create(const ParticipantOptions& options) {
  if (options.domain_id < 0 || options.domain_id > 230) {
    throw std::invalid_argument("DDS domain id " + std::to_string(options.domain_id) +
                                " is out of range 0..230");
  }
  if (options.network != "loopback" && options.network != "shm" && options.network != "default" &&
      options.network != "udp") {
    throw std::invalid_argument("unknown network profile '" + options.network +
                                "' (expected loopback, shm, default or udp)");
  }
  if (options.security.enabled()) {
    if (options.backend == Backend::kInMemory) {
      throw std::invalid_argument("DDS-Security needs a DDS backend (fastdds or cyclone)");
    }
    CheckSecurityFiles(ResolveSecurityFiles(options.security));
  }
  switch (options.backend) {
    case Backend::kFastDds:
      return detail::CreateFastDdsParticipant(options);
    case Backend::kCyclone:
      return detail::CreateCycloneParticipant(options);
    case Backend::kInMemory:
      return detail::CreateInMemoryParticipant(options);
  }
  throw std::invalid_argument("unknown backend");
}

namespace detail {
std::string PolicyName(unsigned id) {
  static const char* const kNames[] = {"INVALID",
                                       "USERDATA",
                                       "DURABILITY",
                                       "PRESENTATION",
                                       "DEADLINE",
                                       "LATENCYBUDGET",
                                       "OWNERSHIP",
                                       "OWNERSHIPSTRENGTH",
                                       "LIVELINESS",
                                       "TIMEBASEDFILTER",
                                       "PARTITION",
                                       "RELIABILITY",
                                       "DESTINATIONORDER",
                                       "HISTORY",
                                       "RESOURCELIMITS",
                                       "ENTITYFACTORY",
                                       "WRITERDATALIFECYCLE",
                                       "READERDATALIFECYCLE",
                                       "TOPICDATA",
                                       "GROUPDATA",
                                       "TRANSPORTPRIORITY",
                                       "LIFESPAN",
                                       "DURABILITYSERVICE",
                                       "DATAREPRESENTATION",
                                       "TYPECONSISTENCYENFORCEMENT"};
  if (id < std::size(kNames)) return kNames[id];
  return "POLICY_" + std::to_string(id);
}
}  // namespace detail

// Type-erased operations of every message type.
namespace {
template <class M>
void CopyKey(const void* from, void* to) {
  if constexpr (msg::KeyTraits<M>::kKeyed) {
    msg::KeyTraits<M>::Key(*static_cast<M*>(to)) =
        msg::KeyTraits<M>::Key(*static_cast<const M*>(from));
  }
}
template <class M>
bool SameKey(const void* a, const void* b) {
  if constexpr (msg::KeyTraits<M>::kKeyed) {
    return msg::KeyTraits<M>::Key(*static_cast<const M*>(a)) ==
           msg::KeyTraits<M>::Key(*static_cast<const M*>(b));
  } else {
    return true;
  }
}
}  // namespace

#define PALM_DEFINE_OPS(T)                                                                         \
  template <>                                                                                      \
  const MessageOps& OpsOf<msg::T>() {                                                              \
    static const MessageOps ops{                                                                   \
        msg::TypeName<msg::T>(),                                                                   \
        msg::KeyTraits<msg::T>::kKeyed,                                                            \
        [] { return static_cast<void*>(new msg::T()); },                                           \
        [](void* p) { delete static_cast<msg::T*>(p); },                                           \
        [](const void* f, void* t) { *static_cast<msg::T*>(t) = *static_cast<const msg::T*>(f); }, \
        &CopyKey<msg::T>,                                                                          \
        &SameKey<msg::T>};                                                                         \
    return ops;                                                                                    \
  }
PALM_ALL_MESSAGES(PALM_DEFINE_OPS)
#undef PALM_DEFINE_OPS

}  // namespace palm::transport
