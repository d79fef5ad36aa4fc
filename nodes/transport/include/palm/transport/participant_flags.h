#pragma once

// What every DDS tool shares (palm_monitor, palm_record, palm_replay, palm_foxglove): the
// participant flags --dds, --domain, --network, --peers, --share-dir and --security (each tool sets
// its own identity), with one text and one range; its command line, --duration and its stop on
// SIGINT and SIGTERM (Tool); its main's error handling (RunTool). Header-only: for programs that
// parse their flags with core::Flags (palm_common) and make a participant (palm_transport).

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <functional>
#include <string>

#include "palm/common/flags.h"
#include "palm/common/run_main.h"
#include "palm/transport/security.h"
#include "palm/transport/transport.h"

namespace palm::transport {

inline void AddParticipantFlags(core::Flags& flags, ParticipantOptions* o) {
  flags.Add("--dds", "fastdds|cyclone", "DDS implementation (default fastdds, as the nodes)",
            [o](const std::string& v) { o->backend = ParseBackend(v); });
  flags.Add("--domain", "ID", "DDS domain id, 0..230 (default 0)", [o](const std::string& v) {
    o->domain_id = static_cast<int>(core::ParseCount("--domain", v, 0, 230));
  });
  flags.Add("--network", "loopback|shm|default|udp|unicast", "network profile (default loopback)",
            [o](const std::string& v) { o->network = v; });
  flags.Add("--peers", "ADDR[,ADDR...]",
            "--network unicast: every host's IPv4 address (default and \"\": 127.0.0.1)",
            [o](const std::string& v) { o->peers = ParsePeers(v); });
  flags.Add(
      "--share-dir", "DIR",
      "palm's shared files (dds/ profiles; default: $PALM_SHARE_DIR, else <prefix>/share/palm "
      "of the executable's <prefix>/bin)",
      [o](const std::string& v) {
        if (v.empty()) throw std::invalid_argument("--share-dir: expected a directory");
        o->share_dir = v;
      });
  flags.Add("--security", "DIR",
            "DDS-Security on, with this tool's identity in DIR (deploy/security/make_pki.sh; "
            "default: off)",
            [o](const std::string& v) {
              if (v.empty()) throw std::invalid_argument("--security: expected a directory");
              o->security.dir = v;
            });
}

/// What the main of every DDS tool (palm_monitor, palm_record, palm_replay, palm_foxglove) shares:
/// its participant options (its name, its DDS-Security identity), its command line with the
/// participant flags and --duration, and the stop on SIGINT and SIGTERM.
class Tool {
 public:
  /// `identity`: the tool's DDS-Security identity in a --security directory ("" for none).
  Tool(const char* name, const char* identity, const char* summary) : flags(name, summary) {
    options.name = name;
    options.security.identity = identity;
  }
  core::Flags flags;
  ParticipantOptions options;
  double duration_s = 0.0;  // --duration: stop after this long; 0: until SIGINT or SIGTERM

  /// Adds --dds, --domain, --network, --peers, --share-dir and --security (AddParticipantFlags)
  /// where the tool's --help is to list them.
  void AddParticipantFlags() { transport::AddParticipantFlags(flags, &options); }
  /// Adds --duration SECONDS (duration_s).
  void AddDuration() {
    flags.Add("--duration", "SECONDS", "stop after this long (default: until SIGINT or SIGTERM)",
              [this](const std::string& v) {
                duration_s = core::ParseDoubleIn("--duration", v, 0, 1e7);
              });
  }
  /// Parses the command line (false: --help was printed, the tool exits 0; a bad flag throws
  /// std::invalid_argument), then stops on SIGINT and SIGTERM (Stopping()).
  bool Parse(int argc, char** argv) {
    if (!flags.Parse(argc, argv)) return false;
    std::signal(SIGINT, OnSignal);
    std::signal(SIGTERM, OnSignal);
    return true;
  }
  /// True once SIGINT or SIGTERM arrived, or Stop() was called.
  static bool Stopping() { return stop_.load(); }
  static void Stop() { stop_ = true; }
  /// Whether --duration has passed since `start` (never without --duration).
  bool DurationPassed(std::chrono::steady_clock::time_point start) const {
    return duration_s > 0 &&
           std::chrono::steady_clock::now() - start >= std::chrono::duration<double>(duration_s);
  }

 private:
  static void OnSignal(int) { stop_ = true; }
  static inline std::atomic<bool> stop_{false};
};

/// A DDS tool's main (palm_monitor, palm_record, palm_replay, palm_foxglove): core::RunMain (an
/// exception: "NAME: what", exit status 2), and a refused identity (SecurityError): "NAME: error:
/// security: ...", exit status kSecurityExitCode, as the nodes.
inline int RunTool(const char* name, const std::function<int()>& body) {
  return core::RunMain(name, [&] {
    try {
      return body();
    } catch (const SecurityError& e) {
      std::fprintf(stderr, "%s: error: %s\n", name, e.what());
      return kSecurityExitCode;
    }
  });
}

}  // namespace palm::transport
