// DDS-Security of the node set (issue 16), each vendor on its own: a PKI made at test time by
// deploy/security/make_pki.sh into the test's temporary directory; every node its own process on
// 127.0.0.1, on a domain id of this test, ended by PID.

#include <gtest/gtest.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <thread>

#include "integration/node_set.h"
#include "palm/transport/topics.h"

namespace palm::testing {
namespace {

using namespace std::chrono_literals;

const std::string kSource = PALM_SOURCE_DIR;
const std::string kScenarios = kSource + "/deploy/scenarios/";

double Seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// A PKI of make_pki.sh for 4 fingers with `flags`.
std::string MakePki(std::vector<std::string> flags) {
  const std::string root = MakeTempDir("palm_pki_");
  const std::string pki = root + "/pki";
  std::vector<std::string> args = {kSource + "/deploy/security/make_pki.sh", pki, "--fingers", "4"};
  args.insert(args.end(), flags.begin(), flags.end());
  Process make = Process::Start("/bin/bash", args, root + "/make_pki.log");
  const auto rc = make.WaitFor(120s);
  if (rc != 0) throw std::runtime_error("make_pki.sh failed: " + make.Log());
  return pki;
}

// One PKI for the whole test program (signed topics, and the flawed identities).
const std::string& Pki() {
  static const std::string dir = MakePki({"--protection", "sign", "--bad"});
  return dir;
}

// The realtime holds run encrypted: on this 2-core machine Fast DDS 2.9 secured is at its limit
// at 200 Hz, and its encrypted cycle is the shorter one (bench/security_bench.py, one run: p50
// 2.98 ms encrypted against 4.01 ms signed, p99 4.4 against 7.6 ms for the 5 ms period).
const std::string& EncryptedPki() {
  static const std::string dir = MakePki({"--protection", "encrypt"});
  return dir;
}

transport::Backend BackendOf(const std::string& dds) {
  return transport::ParseBackend(dds);
}

class Secured : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    ASSERT_NO_THROW(Pki());
    dir_ = MakeTempDir("palm_security_");
    domain_ = TestDomainId();
  }
  void TearDown() override {
    shm_.Remove();
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  std::string dds() const { return GetParam(); }
  std::vector<std::string> Security(const std::string& pki = Pki()) const {
    return {"--security", pki};
  }
  // A participant of this test on the node set's vendor, with `identity` of the PKI ("" none).
  std::unique_ptr<transport::Participant> Participant(const std::string& identity) const {
    transport::ParticipantOptions o;
    o.backend = BackendOf(dds());
    o.domain_id = domain_;
    o.name = "palm_test_" + (identity.empty() ? std::string("intruder") : identity);
    if (!identity.empty()) o.security = {Pki(), identity};
    return transport::Participant::Create(o);
  }
  void RecordInProcess(const std::string& scenario) { testing::RecordInProcess(scenario, dir_); }
  // The object's largest state difference between the world's recording and the in-process one.
  double LargestDifferenceFromInProcess() {
    return LargestStateDifference(dir_ + "/inprocess.csv", dir_ + "/world.csv");
  }
  // The lockstep grab of exp1 with three fingers, every node secured.
  Process& StartLockstep(NodeSet& nodes) {
    nodes.AddCommonFlags(Security());
    nodes.StartPlanner(dds());
    nodes.StartCoordinator(dds());
    for (std::uint32_t i = 0; i < 3; ++i) nodes.StartFinger(i, dds());
    return nodes.StartWorld(dds());
  }
  std::string dir_;
  int domain_ = 0;
  ShmWatch shm_;
};

// ---- the secured run is the run -------------------------------------------------------------

TEST_P(Secured, LockstepRunEqualsTheInProcessRunBitForBit) {
  const std::string scenario = kScenarios + "exp1_grab_sine_angle.yaml";
  ASSERT_NO_FATAL_FAILURE(RecordInProcess(scenario));
  NodeSet nodes(scenario, domain_, "lockstep", dir_);
  Process& world = StartLockstep(nodes);
  ASSERT_EQ(world.WaitFor(120s), 0) << nodes.Logs();
  const double worst = LargestDifferenceFromInProcess();
  EXPECT_EQ(worst, 0.0) << "largest difference of the object's state";
  std::printf("[ measure  ] %s secured: largest state difference %.3g\n", dds().c_str(), worst);
}

// ---- an unauthenticated participant --------------------------------------------------------

// A participant without a certificate on the secured domain: none of its readers or writers ever
// matches a palm endpoint, and what it writes (values every node would refuse, count and log:
// NaN torques and commands, an unknown finger, NaN object states) reaches nobody: no node logs
// a refusal and the run equals the in-process run.
TEST_P(Secured, AnUnauthenticatedParticipantDiscoversNothingAndReachesNobody) {
  const std::string scenario = kScenarios + "exp1_grab_sine_angle.yaml";
  ASSERT_NO_FATAL_FAILURE(RecordInProcess(scenario));
  auto intruder = Participant("");
  auto in = [](std::uint32_t id) {
    return transport::EndpointOptions{.partition = topics::FingerPartition(id)};
  };
  auto actuation = intruder->CreateWriter<msg::FingerActuation>(topics::kFingerActuation,
                                                                topics::kCycleReliable, {}, in(0));
  auto actuation99 = intruder->CreateWriter<msg::FingerActuation>(
      topics::kFingerActuation, topics::kCycleReliable, {}, in(99));
  auto command = intruder->CreateWriter<msg::FingerCommand>(
      topics::kFingerCommand, topics::kCycleReliableExclusive, {},
      {.ownership_strength = 1000, .partition = topics::FingerPartition(0)});
  auto object =
      intruder->CreateWriter<msg::ObjectState>(topics::kObjectState, topics::kCycleReliable);
  // Its readers are on streams it does not write (its own writers would match them).
  std::atomic<int> heard{0};
  auto joints = intruder->CreateReader<msg::JointState>(
      topics::kJointState, topics::kMonitorProfile,
      {.on_data = [&](const msg::JointState&, const transport::SampleInfo&) { ++heard; }},
      {.partition = topics::kEveryFingerPartition});
  auto wrenches = intruder->CreateReader<msg::WrenchCommand>(
      topics::kWrench, topics::kMonitorExclusiveProfile,
      {.on_data = [&](const msg::WrenchCommand&, const transport::SampleInfo&) { ++heard; }});
  auto states = intruder->CreateReader<msg::FingerState>(
      topics::kFingerState, topics::kMonitorProfile,
      {.on_data = [&](const msg::FingerState&, const transport::SampleInfo&) { ++heard; }},
      {.partition = topics::kEveryFingerPartition});

  NodeSet nodes(scenario, domain_, "lockstep", dir_);
  Process& world = StartLockstep(nodes);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  int matched = 0, rounds = 0;
  for (std::uint64_t k = 0; world.Running() && rounds < 20000; ++k, ++rounds) {
    EXPECT_TRUE(actuation->Write({.finger_id = 0, .step = k, .torque = {nan, 0.1}}));
    EXPECT_TRUE(actuation99->Write({.finger_id = 99, .step = k, .torque = {0.1, 0.1}}));
    EXPECT_TRUE(command->Write({.finger_id = 0, .step = k, .force = {nan, 0.0}}));
    EXPECT_TRUE(object->Write({.step = k, .x = nan}));
    matched =
        std::max({matched, actuation->matched(), actuation99->matched(), command->matched(),
                  object->matched(), joints->matched(), wrenches->matched(), states->matched()});
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_EQ(world.WaitFor(120s), 0) << nodes.Logs();
  std::printf("[ measure  ] %s: %d rounds of injection, %d matches, %d samples heard\n",
              dds().c_str(), rounds, matched, heard.load());
  EXPECT_GT(rounds, 50) << "the run ended before the intruder wrote";
  EXPECT_EQ(matched, 0) << "an endpoint of the unauthenticated participant matched a palm node";
  EXPECT_EQ(heard.load(), 0);
  // What each injected sample would make a node log (tests/integration/nodes_test.cc,
  // BadSamplesAreRefusedCountedAndChangeNothing: the same samples unsecured).
  for (const char* node : {"world", "planner", "coordinator", "finger0", "finger1", "finger2"}) {
    const std::string log = nodes.Get(node).Log();
    for (const char* sign : {"non-finite", "finger 99", "refused an object state"}) {
      EXPECT_EQ(log.find(sign), std::string::npos)
          << node << " received an intruder's sample (" << sign << "):\n"
          << log;
    }
  }
  EXPECT_EQ(LargestDifferenceFromInProcess(), 0.0) << "the intruder changed the run";
}

// ---- a valid certificate with a finger's permissions ---------------------------------------

// Finger 1's identity may write finger 1's state and actuation, and nothing of finger 0's, nor
// any command: the writers it is not allowed are refused where they are made (its own access
// control, from the signed permissions every peer checks as well).
TEST_P(Secured, AFingersIdentityCannotCommandNorWriteAnotherFingersStreams) {
  auto finger1 = Participant("finger_1");
  auto in = [](const std::string& partition) {
    return transport::EndpointOptions{.partition = partition};
  };
  // Allowed: its own streams (the control that the identity works at all).
  EXPECT_NO_THROW(finger1->CreateWriter<msg::FingerActuation>(
      topics::kFingerActuation, topics::kCycleReliable, {}, in(topics::FingerPartition(1))));
  EXPECT_NO_THROW(finger1->CreateWriter<msg::FingerState>(
      topics::kFingerState, topics::kCycleReliable, {}, in(topics::FingerPartition(1))));
  EXPECT_NO_THROW(finger1->CreateReader<msg::FingerCommand>(
      topics::kFingerCommand, topics::kCycleReliableExclusive, {}, in(topics::FingerPartition(1))));
  // Refused: commands (its own partition's or another's), another finger's actuation and state,
  // the object state, and reading another finger's commands.
  EXPECT_THROW(finger1->CreateWriter<msg::FingerCommand>(
                   topics::kFingerCommand, topics::kCycleReliableExclusive, {},
                   {.ownership_strength = 1000, .partition = topics::FingerPartition(0)}),
               std::runtime_error);
  EXPECT_THROW(finger1->CreateWriter<msg::FingerCommand>(
                   topics::kFingerCommand, topics::kCycleReliableExclusive, {},
                   {.ownership_strength = 1000, .partition = topics::FingerPartition(1)}),
               std::runtime_error);
  EXPECT_THROW(
      finger1->CreateWriter<msg::FingerActuation>(topics::kFingerActuation, topics::kCycleReliable,
                                                  {}, in(topics::FingerPartition(0))),
      std::runtime_error);
  EXPECT_THROW(
      finger1->CreateWriter<msg::FingerActuation>(topics::kFingerActuation, topics::kCycleReliable,
                                                  {}, in(topics::kEveryFingerPartition)),
      std::runtime_error);
  EXPECT_THROW(finger1->CreateWriter<msg::FingerState>(topics::kFingerState, topics::kCycleReliable,
                                                       {}, in(topics::FingerPartition(0))),
               std::runtime_error);
  EXPECT_THROW(
      finger1->CreateWriter<msg::ObjectState>(topics::kObjectState, topics::kCycleReliable),
      std::runtime_error);
  EXPECT_THROW(finger1->CreateReader<msg::FingerCommand>(topics::kFingerCommand,
                                                         topics::kCycleReliableExclusive, {},
                                                         in(topics::FingerPartition(0))),
               std::runtime_error);
}

// ---- a revoked peer ------------------------------------------------------------------------

// A peer that holds a revoked certificate and skips palm's own check (its copy of the deployment
// has no revocation list): Cyclone's nodes give the list to their authentication plugin and
// refuse its handshake, so it matches nothing; Fast DDS 2.9 reads no revocation list and its
// nodes accept it (docs/security.md, "Revoking an identity": a new identity CA shuts a key
// out). The node set's own list (Pki()/identity_crl.pem) revokes bad/revoked's finger_0
// certificate.
TEST_P(Secured, ARevokedPeerIsRefusedByCycloneNodesAndNotByFastDds) {
  const std::string copy = dir_ + "/revoked_without_list";
  std::filesystem::copy(Pki() + "/bad/revoked", copy, std::filesystem::copy_options::recursive);
  ASSERT_TRUE(std::filesystem::remove(copy + "/identity_crl.pem"));
  transport::ParticipantOptions o;
  o.backend = BackendOf(dds());
  o.domain_id = domain_;
  o.name = "palm_test_revoked";
  o.security = {copy, "finger_0"};
  auto revoked = transport::Participant::Create(o);  // palm's check passes: no list in its copy
  std::atomic<int> heard{0};
  auto objects = revoked->CreateReader<msg::ObjectState>(
      topics::kObjectState, topics::kMonitorProfile,
      {.on_data = [&](const msg::ObjectState&, const transport::SampleInfo&) { ++heard; }});
  const std::string scenario = kScenarios + "exp1_grab_sine_angle.yaml";
  NodeSet nodes(scenario, domain_, "lockstep", dir_);
  Process& world = StartLockstep(nodes);
  int matched = 0;
  for (int k = 0; world.Running() && k < 60000; ++k) {
    matched = std::max(matched, objects->matched());
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_EQ(world.WaitFor(120s), 0) << nodes.Logs();
  std::printf("[ measure  ] %s: the revoked peer matched %d writers, heard %d object states\n",
              dds().c_str(), matched, heard.load());
  if (dds() == "cyclone") {
    EXPECT_EQ(matched, 0);
    EXPECT_EQ(heard.load(), 0);
  } else {
    EXPECT_GT(heard.load(), 0) << "Fast DDS refused the revoked peer: update docs/security.md";
  }
}

// ---- refused identities --------------------------------------------------------------------

struct BadIdentity {
  const char* kind;     // bad/<kind> of the PKI, or "missing"
  const char* message;  // in the node's one-line refusal
};

class Refused : public Secured {
 protected:
  // palm_finger --id 0 with the identity of bad/<kind>: it exits with status 3 and says why.
  void ExpectRefused(const BadIdentity& bad) {
    const std::string pki =
        std::string(bad.kind) == "missing" ? dir_ + "/no_such_pki" : Pki() + "/bad/" + bad.kind;
    NodeSet nodes(kScenarios + "hold_4f.yaml", domain_, "realtime", dir_);
    nodes.AddCommonFlags(Security(pki));
    Process& finger = nodes.StartFinger(0, dds());
    const auto rc = finger.WaitFor(30s);
    ASSERT_TRUE(rc.has_value()) << "the finger runs with a bad identity:\n" << finger.Log();
    EXPECT_EQ(*rc, 3) << finger.Log();
    const std::string log = finger.Log();
    const std::size_t at = log.find("error: security: ");
    ASSERT_NE(at, std::string::npos) << log;
    const std::string line = log.substr(at, log.find('\n', at) - at);
    std::printf("[ measure  ] %s %s: %s\n", dds().c_str(), bad.kind, line.c_str());
    EXPECT_NE(line.find(bad.message), std::string::npos) << line;
  }
};

TEST_P(Refused, AnExpiredCertificate) {
  ExpectRefused({"expired", "certificate has expired"});
}
TEST_P(Refused, ACertificateNotYetValid) {
  ExpectRefused({"not_yet_valid", "certificate is not yet valid"});
}
TEST_P(Refused, ACertificateOfAnotherCa) {
  ExpectRefused({"wrong_ca", "not signed by the identity CA"});
}
TEST_P(Refused, TamperedPermissions) {
  ExpectRefused({"tampered", "does not verify against the permissions CA"});
}
TEST_P(Refused, PermissionsOfAnotherIdentity) {
  ExpectRefused({"other_permissions", "not the subject of the certificate"});
}
TEST_P(Refused, ARevokedCertificate) {
  ExpectRefused({"revoked", "certificate revoked"});
}
TEST_P(Refused, AMissingDirectory) {
  ExpectRefused({"missing", "no security directory"});
}

// ---- membership while secured ---------------------------------------------------------------

class SecuredHold : public Secured {
 protected:
  // Four-finger hold of hold_4f in realtime at 200 Hz for `seconds`, fingers `ids`, all secured
  // (encrypted: EncryptedPki()). Fast DDS secured is near its limit at 200 Hz on a 2-core machine
  // (cycle p99 4.4-7.6 ms against the 5 ms period, docs/performance.md "DDS-Security"); Cyclone
  // has p99 3.3-3.6 ms. These tests run alone (RUN_SERIAL, cmake/palm_gtest.cmake): the object
  // dropped in fresh-clone CI runs when a test ran beside them on the two cores.
  void StartHold(NodeSet& nodes, const std::vector<std::uint32_t>& ids, double seconds) {
    nodes.AddCommonFlags(Security(EncryptedPki()));
    nodes.StartPlanner(dds());
    nodes.StartCoordinator(dds());
    for (std::uint32_t id : ids) nodes.StartFinger(id, dds());
    nodes.StartWorld(dds(), {"--steps", std::to_string(static_cast<int>(seconds * 200)),
                             "--wait-fingers", std::to_string(ids.size())});
  }
  std::unique_ptr<Observer> Watch() {
    return std::make_unique<Observer>(
        domain_, 0.0, transport::SecurityOptions{EncryptedPki(), "monitor"}, BackendOf(dds()));
  }
  // The coordinator's live fingers in its newest health report (about once a second; 0 before
  // the first).
  static std::uint32_t LiveFingers(const Observer& o) {
    const auto d = o.Diagnostics("palm_coordinator");
    return d ? d->live_fingers : 0u;
  }
  const std::string scenario_ = kScenarios + "hold_4f.yaml";
};

// As unsecured (nodes_test.cc, Hold: within 1 s), a finger started mid-run is admitted and
// commanded while the object is held, later by its handshakes with every node: within 6 s
// (bench/security_bench.py on this machine: 0.6-4.9 s on Fast DDS, 0.73-0.99 s on Cyclone,
// against 0.22-0.37 s and 0.43-1.0 s unsecured in the same run).
TEST_P(SecuredHold, AFingerStartedMidRunIsUsedWithinSixSeconds) {
  NodeSet nodes(scenario_, domain_, "realtime", dir_);
  auto observer = Watch();
  StartHold(nodes, {0, 1, 2}, 12.0);  // long enough for a slow handshake
  ASSERT_TRUE(HeldFor(*observer, 2.0)) << nodes.Logs();
  const auto start = Clock::now();
  nodes.StartFinger(3, dds());
  ASSERT_TRUE(WaitUntil([&] { return observer->Finger(3).first_command.has_value(); }, 10s))
      << nodes.Logs();
  const double join = Seconds(*observer->Finger(3).first_command - start);
  std::printf("[ measure  ] %s secured join: process start to first command %.3f s\n",
              dds().c_str(), join);
  EXPECT_LT(join, 6.0) << nodes.Logs();
  ExpectWorldNotDropped(nodes);
}

// As unsecured: a finger SIGKILLed leaves the distribution within 0.25 s, then the set; held.
TEST_P(SecuredHold, AFingerKilledBySigkillLeavesTheDistributionThenTheSet) {
  NodeSet nodes(scenario_, domain_, "realtime", dir_);
  auto observer = Watch();
  StartHold(nodes, {0, 1, 2, 3}, 6.0);
  ASSERT_TRUE(HeldFor(*observer, 2.5)) << nodes.Logs();
  const auto kill = Clock::now();
  nodes.Get("finger2").Signal(SIGKILL);
  ASSERT_TRUE(nodes.Get("finger2").WaitFor(5s).has_value());
  // Commands to finger 2 stop: none newer than 0.25 s after the kill within the next second.
  std::this_thread::sleep_for(1s);
  const auto last = observer->Finger(2).last_command;
  ASSERT_TRUE(last.has_value());
  const double exclusion = std::max(0.0, Seconds(*last - kill));
  std::printf("[ measure  ] %s secured SIGKILL: last command %.4f s after the kill\n",
              dds().c_str(), exclusion);
  EXPECT_LT(exclusion, 0.25);
  EXPECT_TRUE(WaitUntil([&] { return LiveFingers(*observer) == 3u; }, 5s))
      << "the coordinator still has finger 2\n"
      << nodes.Logs();
  ExpectWorldNotDropped(nodes);
}

// As unsecured (nodes_test.cc, Hold): a finger stopped by SIGTERM leaves cleanly (its LEAVING
// state, then its instances disposed): no command to it 0.1 s after it ended, out of the set, held.
TEST_P(SecuredHold, AFingerStoppedBySigtermLeavesTheSet) {
  NodeSet nodes(scenario_, domain_, "realtime", dir_);
  auto observer = Watch();
  StartHold(nodes, {0, 1, 2, 3}, 6.0);
  ASSERT_TRUE(HeldFor(*observer, 2.5)) << nodes.Logs();
  const auto stop = Clock::now();
  nodes.Get("finger2").Signal(SIGTERM);
  ASSERT_EQ(nodes.Get("finger2").WaitFor(5s), 0) << nodes.Logs();
  const auto ended = Clock::now();
  EXPECT_TRUE(WaitUntil([&] { return LiveFingers(*observer) == 3u; }, 5s))
      << "the coordinator still has finger 2\n"
      << nodes.Logs();
  const double out = Seconds(Clock::now() - ended);
  const auto last = observer->Finger(2).last_command;
  ASSERT_TRUE(last.has_value());
  const double exclusion = std::max(0.0, Seconds(*last - stop));
  std::printf(
      "[ measure  ] %s secured SIGTERM: process ended %.3f s after the signal, out of the "
      "coordinator's reported set (once a second) %.3f s after that, last command %.4f s after the "
      "signal\n",
      dds().c_str(), Seconds(ended - stop), out, exclusion);
  EXPECT_LT(Seconds(*last - ended), 0.1) << "commands kept coming after the finger ended";
  ExpectWorldNotDropped(nodes);
}

auto VendorName = [](const auto& p) { return std::string(p.param); };
INSTANTIATE_TEST_SUITE_P(Vendors, Secured, ::testing::Values("fastdds", "cyclone"), VendorName);
INSTANTIATE_TEST_SUITE_P(Vendors, Refused, ::testing::Values("fastdds", "cyclone"), VendorName);
INSTANTIATE_TEST_SUITE_P(Vendors, SecuredHold, ::testing::Values("fastdds", "cyclone"), VendorName);

// ---- across vendors ---------------------------------------------------------------------------

// A secured Fast DDS participant and a secured Cyclone one, both with valid identities of one
// PKI (the world's, writing, and the monitor's, reading): does the monitor get the world's samples
// within 10 s? This test asserts what is with Debian 12's Fast DDS 2.9.1 and Cyclone 0.10.2, so
// that a vendor update shows here. Measured: a pair works only when the Cyclone participant is the
// handshake's initiator; when it has to reply to Fast DDS's request, Cyclone logs "Begin handshake
// reply failed: Failed to convert octet sequence to ASN1 integer" every second and the pair never
// matches. Which one initiates follows the two participants' GUIDs, which DDS-Security derives
// from a hash of each certificate's subject: for the world and the monitor, a Fast world with a
// Cyclone monitor works and a Cyclone world with a Fast monitor does not, whichever participant is
// made first and whichever side writes. A node set of both vendors has such a failing pair
// (docs/interop.md, "DDS-Security across vendors").
struct Pairing {
  const char* name;
  const char* writer;
  const char* reader;
  bool reader_first;  // the reader's participant is made first
  bool matches;
};
class CrossVendor : public ::testing::TestWithParam<Pairing> {};

TEST_P(CrossVendor, SecuredPairing) {
  const Pairing& p = GetParam();
  const int domain = TestDomainId();
  auto make = [&](const char* dds, const char* identity) {
    transport::ParticipantOptions o;
    o.backend = transport::ParseBackend(dds);
    o.domain_id = domain;
    o.name = std::string("palm_test_") + identity;
    o.security = {Pki(), identity};
    return transport::Participant::Create(o);
  };
  std::unique_ptr<transport::Participant> world, monitor;
  if (p.reader_first) monitor = make(p.reader, "monitor");
  world = make(p.writer, "world");
  if (!p.reader_first) monitor = make(p.reader, "monitor");
  std::atomic<int> received{0};
  auto reader = monitor->CreateReader<msg::ObjectState>(
      topics::kObjectState, topics::kMonitorProfile,
      {.on_data = [&](const msg::ObjectState&, const transport::SampleInfo&) { ++received; }});
  auto writer = world->CreateWriter<msg::ObjectState>(topics::kObjectState, topics::kCycleReliable);
  const bool matched = WaitUntil(
      [&] {
        EXPECT_TRUE(writer->Write({.step = 1}));
        return received.load() > 0;
      },
      10s, 50ms);
  std::printf("[ measure  ] secured %s writer -> %s reader (%s participant first): %s\n", p.writer,
              p.reader, p.reader_first ? p.reader : p.writer,
              matched ? "samples delivered" : "no match within 10 s");
  EXPECT_EQ(matched, p.matches);
}

INSTANTIATE_TEST_SUITE_P(
    Pairings, CrossVendor,
    ::testing::Values(Pairing{"fastdds_to_fastdds", "fastdds", "fastdds", false, true},
                      Pairing{"cyclone_to_cyclone", "cyclone", "cyclone", false, true},
                      Pairing{"fastdds_to_cyclone", "fastdds", "cyclone", false, true},
                      Pairing{"fastdds_to_cyclone_reader_first", "fastdds", "cyclone", true, true},
                      Pairing{"cyclone_to_fastdds", "cyclone", "fastdds", false, false},
                      Pairing{"cyclone_to_fastdds_reader_first", "cyclone", "fastdds", true,
                              false}),
    [](const auto& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace palm::testing
