// Cross-vendor interop: for every topic type, a Fast DDS writer to a Cyclone reader and a Cyclone
// writer to a Fast DDS reader, each side its own process (palm_interop_peer). Same-vendor pairs run
// too, as the reference the cross pairs must equal. Traffic stays on 127.0.0.1 (the loopback
// network profile), on a domain id of this test process's own; every process is ended by PID.

#include <gtest/gtest.h>
#include <signal.h>

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "support/json.h"
#include "support/process.h"

namespace palm::testing {
namespace {

using namespace std::chrono_literals;

struct Pair {
  const char* writer;
  const char* reader;
};

std::string Name(const Pair& p) {
  return std::string(p.writer) + "_to_" + p.reader;
}

// Runs a reader and a writer process and expects both to exit 0 within the bound.
void RunPair(const std::string& type, const std::string& scenario, const Pair& pair) {
  const std::string dir = MakeTempDir("palm_interop_");
  const int domain = TestDomainId();
  const ShmWatch shm;
  auto args = [&](const char* role, const char* backend, const char* peer) {
    return std::vector<std::string>{"--backend",    backend,  "--peer",   peer,
                                    "--role",       role,     "--type",   type,
                                    "--scenario",   scenario, "--domain", std::to_string(domain),
                                    "--timeout-ms", "15000"};
  };
  Process reader = Process::Start(PALM_INTEROP_PEER, args("reader", pair.reader, pair.writer),
                                  dir + "/reader.log");
  Process writer = Process::Start(PALM_INTEROP_PEER, args("writer", pair.writer, pair.reader),
                                  dir + "/writer.log");
  const auto reader_rc = reader.WaitFor(25s);
  const auto writer_rc = writer.WaitFor(10s);
  EXPECT_EQ(reader_rc, 0) << "reader (" << pair.reader << ") log:\n" << reader.Log();
  EXPECT_EQ(writer_rc, 0) << "writer (" << pair.writer << ") log:\n" << writer.Log();
  reader.Stop();
  writer.Stop();
  EXPECT_TRUE(shm.NewSegments().empty()) << "shared-memory segments were left behind";
  shm.Remove();
  if (!::testing::Test::HasFailure()) std::filesystem::remove_all(dir);
}

constexpr Pair kPairs[] = {
    {"fastdds", "cyclone"}, {"cyclone", "fastdds"}, {"fastdds", "fastdds"}, {"cyclone", "cyclone"}};

const char* const kTypes[] = {
    "ObjectState", "ObjectReference", "WrenchCommand", "FingerDescriptor", "FingerCommand",
    "FingerState", "FingerActuation", "JointState",    "NodeDiagnostics",  "GraspFeasibility"};

class Fields : public ::testing::TestWithParam<std::tuple<const char*, Pair>> {};

TEST_P(Fields, EverySampleArrivesBitForBitAndInstancesStayApart) {
  RunPair(std::get<0>(GetParam()), "fields", std::get<1>(GetParam()));
}

INSTANTIATE_TEST_SUITE_P(
    AllTypes, Fields, ::testing::Combine(::testing::ValuesIn(kTypes), ::testing::ValuesIn(kPairs)),
    [](const auto& info) {
      return std::string(std::get<0>(info.param)) + "_" + Name(std::get<1>(info.param));
    });

class Events : public ::testing::TestWithParam<Pair> {};

TEST_P(Events, RequestedDeadlineMissedWhenTheWriterStops) {
  RunPair("FingerActuation", "deadline", GetParam());
}

TEST_P(Events, DeadlineMismatchIsReportedAsIncompatibleQos) {
  RunPair("FingerCommand", "qos", GetParam());
}

INSTANTIATE_TEST_SUITE_P(Pairs, Events, ::testing::ValuesIn(kPairs),
                         [](const auto& info) { return Name(info.param); });

// ---- exclusive ownership (hot standby) ---------------------------------------------------------

// Two writers of strengths 20 and 10 and a reader, each its own process, on the hot-standby
// profile: the reader gets only 20's samples; after 20 ends (`event`), 10's take over. The
// takeover is measured from the event (the test's steady clock, the same clock the reader
// stamps arrivals with) to the reader's first sample of 10, and printed; the bound asserted is
// loose (measured: ~50 ms, the writers' MANUAL_BY_TOPIC lease and the readers' deadline of the
// profile; the bound is 1.5 s), not a timing target.
constexpr long long kLeaseNs = 50'000'000;  // palm.cycle.*.exclusive writers' liveliness lease
struct Trio {
  const char* reader;
  const char* strong;  // strength 20
  const char* weak;    // strength 10
};
std::string Name(const Trio& t) {
  return std::string(t.strong) + "20_" + t.weak + "10_to_" + t.reader;
}

struct OwnerChange {
  unsigned owner = 0, previous = 0;
  long long at_ns = 0, previous_last_ns = 0;
};

std::vector<OwnerChange> OwnerChanges(const std::string& log) {
  std::vector<OwnerChange> out;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    OwnerChange c;
    unsigned long long n = 0;
    if (std::sscanf(line.c_str(), "owner %u at %lld after %u (its last sample at %lld, %llu",
                    &c.owner, &c.at_ns, &c.previous, &c.previous_last_ns, &n) == 5) {
      out.push_back(c);
    }
  }
  return out;
}

// True once a writer peer said, in its JSON line, that it writes (its writer matched).
bool Writing(const Process& p) {
  try {
    return Json::LastObjectWith(p.Log(), "writer")["writer"]["writing"].AsBool();
  } catch (const std::invalid_argument&) {
    return false;  // not yet
  }
}

long long SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

enum class End { kSigkill, kDestroyed, kStopsWriting, kSigstop };
const char* ToString(End e) {
  switch (e) {
    case End::kSigkill:
      return "SIGKILL";
    case End::kDestroyed:
      return "writer destroyed";
    case End::kStopsWriting:
      return "stops writing (deadline)";
    case End::kSigstop:
      return "SIGSTOP";
  }
  return "?";
}

void RunOwnership(const Trio& t, End end) {
  const std::string dir = MakeTempDir("palm_ownership_");
  const int domain = TestDomainId();
  const ShmWatch shm;
  auto args = [&](const char* role, const char* backend, int strength) {
    return std::vector<std::string>{"--backend",  backend,
                                    "--peer",     backend,
                                    "--role",     role,
                                    "--type",     "WrenchCommand",
                                    "--scenario", "ownership",
                                    "--domain",   std::to_string(domain),
                                    "--strength", std::to_string(strength)};
  };
  Process reader =
      Process::Start(PALM_INTEROP_PEER, args("reader", t.reader, 0), dir + "/reader.log");
  Process strong =
      Process::Start(PALM_INTEROP_PEER, args("writer", t.strong, 20), dir + "/w20.log");
  Process weak = Process::Start(PALM_INTEROP_PEER, args("writer", t.weak, 10), dir + "/w10.log");
  auto logs = [&] {
    return "reader:\n" + reader.Log() + "w20:\n" + strong.Log() + "w10:\n" + weak.Log();
  };
  auto owner_now = [&] {
    const auto c = OwnerChanges(reader.Log());
    return c.empty() ? 0u : c.back().owner;
  };
  // Both writers matched and 20 owns (while writers discover each other the reader may get 10's
  // samples first).
  ASSERT_TRUE(WaitUntil([&] { return Writing(weak) && Writing(strong) && owner_now() == 20; }, 15s))
      << logs();
  // Both writers write all along: 10's samples may arrive only after 20's have stopped for the
  // owner's lease (a stall of 20's process on this shared machine: it then takes the instance
  // back with its next sample), never while 20's keep coming.
  std::this_thread::sleep_for(300ms);
  const std::size_t settled = OwnerChanges(reader.Log()).size();
  std::this_thread::sleep_for(1000ms);
  int stalls = 0;
  const auto changes = OwnerChanges(reader.Log());
  for (std::size_t i = settled; i < changes.size(); ++i) {
    if (changes[i].owner != 10) continue;
    ++stalls;
    EXPECT_GE(changes[i].at_ns - changes[i].previous_last_ns, kLeaseNs * 8 / 10)
        << "10's samples came while 20's did\n"
        << logs();
  }
  if (stalls > 0)
    std::printf("[ measure  ] %d stall(s) of the owner moved ownership for a while\n", stalls);
  ASSERT_TRUE(WaitUntil([&] { return owner_now() == 20; }, 2s)) << logs();

  const long long event_ns = SteadyNs();
  switch (end) {
    case End::kSigkill:
      strong.Signal(SIGKILL);
      break;
    case End::kDestroyed:
      strong.Signal(SIGUSR1);
      break;
    case End::kStopsWriting:
      strong.Signal(SIGUSR2);
      break;
    case End::kSigstop:
      strong.Signal(SIGSTOP);
      break;
  }
  ASSERT_TRUE(WaitUntil([&] { return owner_now() == 10; }, 5s))
      << "10 never took over after " << ToString(end) << "\n"
      << logs();
  const OwnerChange c = OwnerChanges(reader.Log()).back();
  const double takeover_ms = (c.at_ns - event_ns) * 1e-6;
  const double gap_ms = (c.at_ns - c.previous_last_ns) * 1e-6;
  std::printf(
      "[ measure  ] ownership takeover, %s of the owner (owner %s, standby %s, reader %s): "
      "%.1f ms after the event, %.1f ms since the owner's last sample\n",
      ToString(end), t.strong, t.weak, t.reader, takeover_ms, gap_ms);
  EXPECT_LT(takeover_ms, 1500.0) << logs();
  EXPECT_GT(c.at_ns, event_ns - 5'000'000) << logs();

  if (end == End::kSigstop) {
    // A writer that comes back is the stronger one again: its first sample takes the instance
    // back (palm's replicas delay that sample until they are warm, see StandbyGate).
    const long long resume_ns = SteadyNs();
    strong.Signal(SIGCONT);
    ASSERT_TRUE(WaitUntil([&] { return owner_now() == 20; }, 5s)) << logs();
    std::printf("[ measure  ] after SIGCONT the stronger writer owns again %.1f ms later\n",
                (OwnerChanges(reader.Log()).back().at_ns - resume_ns) * 1e-6);
  }
  for (Process* p : {&reader, &strong, &weak}) p->Stop();
  EXPECT_TRUE(shm.NewSegments().empty()) << "shared-memory segments were left behind";
  shm.Remove();
  if (!::testing::Test::HasFailure()) std::filesystem::remove_all(dir);
}

constexpr Trio kTrios[] = {{"fastdds", "fastdds", "fastdds"}, {"cyclone", "cyclone", "cyclone"},
                           {"cyclone", "fastdds", "fastdds"}, {"fastdds", "cyclone", "cyclone"},
                           {"fastdds", "fastdds", "cyclone"}, {"cyclone", "cyclone", "fastdds"}};

class Ownership : public ::testing::TestWithParam<Trio> {};

TEST_P(Ownership, OnlyTheStrongerWritersSamplesThenTheWeakerAfterASigkill) {
  RunOwnership(GetParam(), End::kSigkill);
}
TEST_P(Ownership, TheWeakerTakesOverWhenTheStrongerWriterIsDestroyed) {
  RunOwnership(GetParam(), End::kDestroyed);
}
TEST_P(Ownership, TheWeakerTakesOverWhenTheStrongerMissesItsDeadline) {
  RunOwnership(GetParam(), End::kStopsWriting);
}
TEST_P(Ownership, TheWeakerTakesOverFromAFrozenOwnerWhichTakesBackWhenItResumes) {
  RunOwnership(GetParam(), End::kSigstop);
}

INSTANTIATE_TEST_SUITE_P(Trios, Ownership, ::testing::ValuesIn(kTrios),
                         [](const auto& info) { return Name(info.param); });

}  // namespace
}  // namespace palm::testing
