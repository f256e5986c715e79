// Real publish/subscribe between two participants in one process, in both topologies:
// - kSameDomain: both participants in one domain (Cyclone's in-process delivery path);
// - kLoopbackUdp: two domains made one on the wire by ExternalDomainId, so samples travel as
//   RTPS over UDP on lo exactly as between two processes.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "quadsmc/dds/builtin.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/wrapper.hpp"
#include "test_support.hpp"

namespace quadsmc::dds {
namespace {
using namespace ::quadsmc::msg;  // the codecs of the wire types under test

using test::Bits;
using test::kTestDomain;
using test::kTimeout;
using test::TestXml;
using test::UniqueTag;

enum class Topology { kSameDomain, kLoopbackUdp };

// Two participants: `a` publishes, `b` subscribes. Declared parent -> child.
struct Pair {
  explicit Pair(Topology topology, const std::string& what) {
    const std::string tag = UniqueTag(what);
    if (topology == Topology::kSameDomain) {
      a = std::make_unique<Participant>(kTestDomain, TestXml(tag));
      b = std::make_unique<Participant>(kTestDomain);  // joins a's domain
    } else {
      const auto external = static_cast<std::int32_t>(kTestDomain);
      a = std::make_unique<Participant>(kTestDomain + 1, TestXml(tag, external));
      b = std::make_unique<Participant>(kTestDomain + 2, TestXml(tag, external));
    }
  }
  ~Pair() {
    b.reset();  // b may be a joiner of a's domain: it goes first
    a.reset();
  }
  Pair(const Pair&) = delete;
  Pair& operator=(const Pair&) = delete;
  std::unique_ptr<Participant> a;
  std::unique_ptr<Participant> b;
};

class PubSubTest : public testing::TestWithParam<Topology> {};

quadsmc_msg_PlantState SampleFor(std::int64_t k) {
  PlantState s;
  s.tick = k;
  s.x = 0.1 * static_cast<double>(k);
  s.y = -1.0 / static_cast<double>(k + 3);
  s.z = k % 2 == 0 ? -0.0 : 5e-324;
  s.vx = static_cast<double>(k) * 1e300;
  s.psi = std::nextafter(static_cast<double>(k), 0.0);
  return Encode(s, 1, TimeOf(k, 1'000'000));
}

void ExpectBitEqual(const quadsmc_msg_PlantState& got, const quadsmc_msg_PlantState& want) {
  EXPECT_EQ(got.vehicle_id, want.vehicle_id);
  EXPECT_EQ(got.tick, want.tick);
  for (const auto field :
       {&quadsmc_msg_PlantState::t, &quadsmc_msg_PlantState::x, &quadsmc_msg_PlantState::y,
        &quadsmc_msg_PlantState::z, &quadsmc_msg_PlantState::vx, &quadsmc_msg_PlantState::vy,
        &quadsmc_msg_PlantState::vz, &quadsmc_msg_PlantState::theta,
        &quadsmc_msg_PlantState::theta_rate, &quadsmc_msg_PlantState::psi,
        &quadsmc_msg_PlantState::psi_rate}) {
    EXPECT_EQ(Bits(got.*field), Bits(want.*field)) << "tick " << want.tick;
  }
}

TEST_P(PubSubTest, ReliableKeepAllDeliversThousandSamplesInOrder) {
  constexpr std::int64_t kSamples = 1000;
  // GIVEN a reliable KEEP_ALL writer on a and reader on b that discovered each other
  const Pair pair(GetParam(), "stream");
  const Qos qos = Qos().Reliable().KeepAll();
  const Topic<quadsmc_msg_PlantState> topic_a(*pair.a);
  const Topic<quadsmc_msg_PlantState> topic_b(*pair.b);
  Writer<quadsmc_msg_PlantState> writer(*pair.a, topic_a, qos);
  Reader<quadsmc_msg_PlantState> reader(*pair.b, topic_b, qos);
  ASSERT_TRUE(writer.WaitForReaders(1, kTimeout));
  ASSERT_TRUE(reader.WaitForWriters(1, kTimeout));
  EXPECT_EQ(writer.MatchedCount(), 1u);
  EXPECT_EQ(reader.MatchedCount(), 1u);

  // WHEN 1000 samples are written back to back
  for (std::int64_t k = 0; k < kSamples; ++k) {
    writer.Write(SampleFor(k));
  }

  // THEN all arrive, in order and bit-exact (waits bounded by the waitset timeout)
  WaitSet waitset;
  const Handle data = waitset.AttachReadCondition(reader);
  std::vector<quadsmc_msg_PlantState> received;
  std::vector<quadsmc_msg_PlantState> batch;
  batch.reserve(256);
  std::vector<Handle> fired;
  const auto deadline = std::chrono::steady_clock::now() + 2 * kTimeout;
  while (static_cast<std::int64_t>(received.size()) < kSamples &&
         std::chrono::steady_clock::now() < deadline) {
    if (waitset.Wait(kTimeout, &fired) == 0) {
      break;
    }
    EXPECT_EQ(fired[0], data);
    reader.Take(&batch, 256);
    received.insert(received.end(), batch.begin(), batch.end());
  }
  ASSERT_EQ(static_cast<std::int64_t>(received.size()), kSamples);
  for (std::int64_t k = 0; k < kSamples; ++k) {
    ASSERT_EQ(received[static_cast<std::size_t>(k)].tick, k) << "out of order or lost";
    ExpectBitEqual(received[static_cast<std::size_t>(k)], SampleFor(k));
  }
  EXPECT_EQ(reader.SampleLost().total_count, 0u);
  EXPECT_EQ(reader.invalid_samples(), 0u);
  PlantState decoded;
  EXPECT_TRUE(Decode(received.back(), &decoded));
  EXPECT_EQ(decoded.tick, kSamples - 1);
}

TEST_P(PubSubTest, InvalidSamplesAreSkippedAndLatestIsKept) {
  const Pair pair(GetParam(), "instances");
  const Qos qos = Qos().Reliable().KeepAll();
  const Topic<quadsmc_msg_Command> topic_a(*pair.a);
  const Topic<quadsmc_msg_Command> topic_b(*pair.b);
  Writer<quadsmc_msg_Command> writer(*pair.a, topic_a, qos);
  Reader<quadsmc_msg_Command> reader(*pair.b, topic_b, qos);
  ASSERT_TRUE(writer.WaitForReaders(1, kTimeout));
  ASSERT_TRUE(reader.WaitForWriters(1, kTimeout));

  WaitSet waitset;
  waitset.AttachReadCondition(reader);
  std::vector<quadsmc_msg_Command> got;
  std::vector<quadsmc_msg_Command> batch;
  const auto deadline = std::chrono::steady_clock::now() + 2 * kTimeout;
  // Collects until `done(got)` holds or the deadline passes.
  const auto collect = [&](auto done) {
    while (!done(got) && std::chrono::steady_clock::now() < deadline) {
      if (waitset.Wait(kTimeout).empty()) {
        break;
      }
      reader.Take(&batch, 4);  // small batches exercise the chunked take
      got.insert(got.end(), batch.begin(), batch.end());
    }
  };

  // GIVEN vehicle 1 commands at ticks 0..4, all taken
  Command c;
  for (Tick k = 0; k < 5; ++k) {
    c.tick = k;
    writer.Write(Encode(c, 1, 0, 0.0));
  }
  collect([](const auto& v) { return v.size() >= 5; });
  ASSERT_EQ(got.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(got[i].tick, static_cast<std::int64_t>(i));
    EXPECT_EQ(got[i].vehicle_id, 1);
  }
  EXPECT_EQ(reader.invalid_samples(), 0u);

  // WHEN vehicle 1 is disposed (on an empty instance Cyclone queues an invalid sample) and a
  // vehicle 2 command follows as an end marker
  writer.Dispose(Encode(c, 1, 0, 0.0));
  c.tick = 100;
  writer.Write(Encode(c, 2, 0, 0.0));
  collect([](const auto& v) { return v.size() >= 6; });

  // THEN only the valid marker comes out, and the dispose was counted as invalid
  ASSERT_EQ(got.size(), 6u);
  EXPECT_EQ(got[5].vehicle_id, 2);
  EXPECT_EQ(got[5].tick, 100);
  EXPECT_EQ(reader.invalid_samples(), 1u);

  // WHEN several commands queue up, TakeLatest returns the last and drains the reader
  for (Tick k = 200; k < 205; ++k) {
    c.tick = k;
    writer.Write(Encode(c, 2, 0, 0.0));
  }
  std::optional<quadsmc_msg_Command> latest;
  while (std::chrono::steady_clock::now() < deadline + kTimeout) {
    ASSERT_FALSE(waitset.Wait(kTimeout).empty());
    if (const auto l = reader.TakeLatest()) {
      latest = l;
    }
    if (latest && latest->tick == 204) {
      break;
    }
  }
  ASSERT_TRUE(latest.has_value());
  EXPECT_EQ(latest->tick, 204);
  EXPECT_FALSE(reader.TakeLatest().has_value());
  quadsmc_msg_Command one{};
  EXPECT_FALSE(reader.TakeOne(&one));
}

TEST_P(PubSubTest, ReaderSeesWriterLeave) {
  const Pair pair(GetParam(), "leave");
  const Topic<quadsmc_msg_Reference> topic_a(*pair.a);
  const Topic<quadsmc_msg_Reference> topic_b(*pair.b);
  Reader<quadsmc_msg_Reference> reader(*pair.b, topic_b, Qos().Reliable().KeepLast(1));
  {
    Writer<quadsmc_msg_Reference> writer(*pair.a, topic_a, Qos().Reliable().KeepLast(1));
    // Both sides: a writer that has not yet matched the reader sends to nobody (volatile).
    ASSERT_TRUE(reader.WaitForWriters(1, kTimeout));
    ASSERT_TRUE(writer.WaitForReaders(1, kTimeout));
    writer.Write(Encode(Reference{}, 1, 0.0));
    quadsmc_msg_Reference got{};
    const auto deadline = std::chrono::steady_clock::now() + kTimeout;
    bool taken = false;
    while (!(taken = reader.TakeOne(&got)) && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    EXPECT_TRUE(taken);
  }
  // The writer's graceful deletion unmatches it at once (no lease wait).
  const auto deadline = std::chrono::steady_clock::now() + kTimeout;
  while (reader.MatchedCount() != 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(reader.MatchedCount(), 0u);
  const MatchedStatus matched = reader.SubscriptionMatched();
  EXPECT_EQ(matched.total_count, 1u);
}

TEST_P(PubSubTest, KeepAllWriterRetriesTimeoutsThenThrows) {
  // GIVEN a reliable KEEP_ALL stream whose reader holds at most 5 samples and never takes, so
  // the writer's unacknowledged history fills up
  const Pair pair(GetParam(), "flow");
  const Topic<quadsmc_msg_Command> topic_a(*pair.a);
  const Topic<quadsmc_msg_Command> topic_b(*pair.b);
  Writer<quadsmc_msg_Command> writer(*pair.a, topic_a,
                                     Qos().Reliable(std::chrono::milliseconds(20)).KeepAll());
  Reader<quadsmc_msg_Command> reader(
      *pair.b, topic_b, Qos().Reliable().KeepAll().ResourceLimits(5, kUnlimited, kUnlimited));
  ASSERT_TRUE(writer.WaitForReaders(1, kTimeout));
  writer.set_timeout_retries(2);
  // WHEN it keeps writing THEN dds_write times out, is retried twice, and Write throws TIMEOUT
  Command c;
  bool threw = false;
  const auto deadline = std::chrono::steady_clock::now() + kTimeout;
  Tick k = 0;
  for (; !threw && std::chrono::steady_clock::now() < deadline; ++k) {
    c.tick = k;
    try {
      writer.Write(Encode(c, 1, 0, 0.0));
    } catch (const Error& e) {
      threw = true;
      EXPECT_EQ(e.call(), "dds_write");
      EXPECT_EQ(e.retcode(), retcode::kTimeout);
      EXPECT_NE(std::string(e.what()).find("gave up after 3 attempts"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_TRUE(threw) << k << " writes, " << writer.timeouts() << " timeouts";
  EXPECT_GE(writer.timeouts(), 2u);  // earlier writes may have succeeded on a retry

  // Cleanup: over UDP, Cyclone 0.10.2's receive thread keeps retrying delivery into the full
  // reader, and deleting the reader would wait for it forever. Drain until the stream is quiet.
  std::vector<quadsmc_msg_Command> drain;
  auto quiet_since = std::chrono::steady_clock::now();
  const auto drain_deadline = quiet_since + kTimeout;
  while (std::chrono::steady_clock::now() < drain_deadline &&
         std::chrono::steady_clock::now() - quiet_since < std::chrono::milliseconds(100)) {
    if (reader.Take(&drain, 64) > 0) {
      quiet_since = std::chrono::steady_clock::now();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

TEST(DiscoveryTagTest, DifferentTagsDoNotSeeEachOther) {
  // GIVEN two domains on the same wire domain (as two processes would be) but different tags
  const auto external = static_cast<std::int32_t>(kTestDomain);
  const Participant a(kTestDomain + 1, TestXml(UniqueTag("tag-a"), external));
  const Participant b(kTestDomain + 2, TestXml(UniqueTag("tag-b"), external));
  const Topic<quadsmc_msg_PlantState> topic_a(a);
  const Topic<quadsmc_msg_PlantState> topic_b(b);
  const Writer<quadsmc_msg_PlantState> writer(a, topic_a);
  const Reader<quadsmc_msg_PlantState> reader(b, topic_b);
  // THEN they never match (same-tag pairs above match within milliseconds)
  EXPECT_FALSE(writer.WaitForReaders(1, std::chrono::milliseconds(1500)));
  EXPECT_EQ(reader.MatchedCount(), 0u);
}

TEST_P(PubSubTest, StartUpCountsRoleReadersOnlyNotAToolsReader) {
  // GIVEN a writer, a monitoring tool's reader (USER_DATA kToolUserData) and later a role's
  Pair p(GetParam(), "tool-reader");
  const Topic<quadsmc_msg_PlantState> topic_a(*p.a);
  const Topic<quadsmc_msg_PlantState> topic_b(*p.b);
  const Writer<quadsmc_msg_PlantState> writer(*p.a, topic_a, Qos().Reliable().KeepAll());
  const Reader<quadsmc_msg_PlantState> tool(*p.b, topic_b,
                                            Qos().BestEffort().KeepLast(4).UserData(kToolUserData));
  ASSERT_TRUE(writer.WaitForReaders(1, kTimeout));
  // THEN the tool's reader matches but is no role reader
  EXPECT_EQ(writer.MatchedCount(), 1u);
  EXPECT_EQ(MatchedRoleReaders(writer), 0u);
  const Reader<quadsmc_msg_PlantState> role(*p.b, topic_b, Qos().Reliable().KeepAll());
  ASSERT_TRUE(writer.WaitForReaders(2, kTimeout));
  EXPECT_EQ(MatchedRoleReaders(writer), 1u);
  // AND discovery shows the mark on the tool's reader only
  Discovery d(*p.a);
  int marked = 0;
  int unmarked = 0;
  for (int i = 0; i < 200 && marked + unmarked < 2; ++i) {
    d.Poll();
    marked = unmarked = 0;
    for (const auto& [guid, r] : d.readers()) {
      if (r.topic != "quadsmc_PlantState") continue;
      (r.qos.user_data == kToolUserData ? marked : unmarked) += 1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(marked, 1);
  EXPECT_EQ(unmarked, 1);
}

std::string TopologyName(const testing::TestParamInfo<Topology>& param_info) {
  return param_info.param == Topology::kSameDomain ? "SameDomain" : "LoopbackUdp";
}

INSTANTIATE_TEST_SUITE_P(Topologies, PubSubTest,
                         testing::Values(Topology::kSameDomain, Topology::kLoopbackUdp),
                         TopologyName);

}  // namespace
}  // namespace quadsmc::dds
