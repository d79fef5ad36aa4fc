// Cross-vendor interop: for every topic type, a Fast DDS writer to a Cyclone reader and a Cyclone
// writer to a Fast DDS reader, each side its own process (palm_interop_peer). Same-vendor pairs run
// too, as the reference the cross pairs must equal. Traffic stays on 127.0.0.1 (the loopback
// network profile), on a domain id of this test process's own; every process is ended by PID.

#include <gtest/gtest.h>

#include <filesystem>

#include <string>
#include <tuple>

#include "support/process.h"

namespace palm::testing {
namespace {

using namespace std::chrono_literals;

struct Pair {
  const char* writer;
  const char* reader;
};

std::string Name(const Pair& p) { return std::string(p.writer) + "_to_" + p.reader; }

// Runs a reader and a writer process and expects both to exit 0 within the bound.
void RunPair(const std::string& type, const std::string& scenario, const Pair& pair) {
  const std::string dir = MakeTempDir("palm_interop_");
  const int domain = TestDomainId();
  const ShmWatch shm;
  auto args = [&](const char* role, const char* backend, const char* peer) {
    return std::vector<std::string>{"--backend", backend, "--peer", peer, "--role", role,
                                    "--type", type, "--scenario", scenario,
                                    "--domain", std::to_string(domain), "--timeout-ms", "15000"};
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

const char* const kTypes[] = {"ObjectState",     "ObjectReference", "WrenchCommand",
                              "FingerDescriptor", "FingerCommand",   "FingerState",
                              "FingerActuation", "JointState",      "NodeDiagnostics"};

class Fields : public ::testing::TestWithParam<std::tuple<const char*, Pair>> {};

TEST_P(Fields, EverySampleArrivesBitForBitAndInstancesStayApart) {
  RunPair(std::get<0>(GetParam()), "fields", std::get<1>(GetParam()));
}

INSTANTIATE_TEST_SUITE_P(AllTypes, Fields,
                         ::testing::Combine(::testing::ValuesIn(kTypes), ::testing::ValuesIn(kPairs)),
                         [](const auto& info) {
                           return std::string(std::get<0>(info.param)) + "_" +
                                  Name(std::get<1>(info.param));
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

}  // namespace
}  // namespace palm::testing
