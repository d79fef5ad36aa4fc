#include <arpa/inet.h>
#include <fnmatch.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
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

ShareDir FindShareDir(const std::string& flag) {
  if (!flag.empty()) return {flag, "--share-dir"};
  if (const char* dir = std::getenv("PALM_SHARE_DIR"); dir != nullptr && *dir != '\0') {
    return {dir, "$PALM_SHARE_DIR"};
  }
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return {"share/palm", "the working directory (/proc/self/exe unreadable)"};
  std::filesystem::path prefix = exe.parent_path().parent_path();
  std::string first;
  for (int up = 0; up < 3 && !prefix.empty(); ++up, prefix = prefix.parent_path()) {
    const std::filesystem::path dir = prefix / "share" / "palm";
    if (first.empty()) first = dir.string();
    if (std::filesystem::is_regular_file(dir / "dds" / "palm_qos.xml", error)) {
      return {dir.string(), "the executable's prefix"};
    }
    if (prefix == prefix.root_path()) break;
  }
  return {first, "the executable's prefix"};
}

std::string VendorName(std::uint8_t high, std::uint8_t low) {
  if (high == 0x01 && low == 0x0f) return "fastdds";
  if (high == 0x01 && low == 0x10) return "cyclone";
  char text[8];
  std::snprintf(text, sizeof text, "0x%02x%02x", high, low);
  return text;
}

std::vector<std::string> ParsePeers(const std::string& text) {
  std::vector<std::string> peers;
  std::size_t start = 0;
  while (start <= text.size() && !text.empty()) {
    const std::size_t end = std::min(text.find(',', start), text.size());
    const std::string peer = text.substr(start, end - start);
    in_addr address{};
    if (peer.empty() || ::inet_pton(AF_INET, peer.c_str(), &address) != 1) {
      throw std::invalid_argument("--peers: '" + peer +
                                  "' is not an IPv4 address (expected ADDR[,ADDR...])");
    }
    peers.push_back(peer);
    start = end + 1;
  }
  return peers;
}

std::string DefaultQosFile(const std::string& share_dir) {
  return FindShareDir(share_dir).path + "/dds/palm_qos.xml";
}

std::string CycloneConfigFile(std::string_view network, const std::string& share_dir) {
  return FindShareDir(share_dir).path + "/dds/cyclone-" + std::string(network) + ".xml";
}

namespace {
// A file the participant needs: readable, or an error naming the path and what sets it.
void CheckReadable(const std::string& path, const char* what, const std::string& share_dir,
                   bool from_share_dir) {
  std::ifstream in(path);
  if (in) return;
  std::string message = "cannot read " + std::string(what) + " " + path;
  if (from_share_dir) {
    const ShareDir dir = FindShareDir(share_dir);
    message +=
        " (the share directory " + dir.path + ", from " + dir.from + "; " + kShareDirHint + ")";
  } else {
    message += " (given by --qos)";
  }
  throw std::runtime_error(message);
}
}  // namespace

struct Participant::ErrorSink {
  std::mutex mutex;
  std::uint64_t count = 0;
  std::exception_ptr first;
};

Participant::Participant(ParticipantOptions options)
    : options_(std::move(options)), errors_(std::make_unique<ErrorSink>()) {
  if (options_.qos_file.empty()) options_.qos_file = DefaultQosFile(options_.share_dir);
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
      options.network != "udp" && options.network != "unicast") {
    throw std::invalid_argument("unknown network profile '" + options.network +
                                "' (expected loopback, shm, default, udp or unicast)");
  }
  if (!options.peers.empty() && options.network != "unicast") {
    throw std::invalid_argument("--peers is for --network unicast (the network profile is '" +
                                options.network + "')");
  }
  if (options.security.enabled()) {
    if (options.backend == Backend::kInMemory) {
      throw std::invalid_argument("DDS-Security needs a DDS backend (fastdds or cyclone)");
    }
    CheckSecurityFiles(ResolveSecurityFiles(options.security));
  }
  CheckReadable(options.qos_file.empty() ? DefaultQosFile(options.share_dir) : options.qos_file,
                "the QoS profiles", options.share_dir, options.qos_file.empty());
  if (options.backend == Backend::kCyclone) {
    CheckReadable(CycloneConfigFile(options.network, options.share_dir),
                  "the Cyclone DDS configuration", options.share_dir, true);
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
