// Wrapper lifecycle, configuration, errors and QoS plumbing.
#include "quadsmc/dds/wrapper.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "quadsmc/msg/codec.hpp"
#include "test_support.hpp"

namespace quadsmc::dds {
namespace {
using namespace ::quadsmc::msg;  // the codecs of the wire types under test

using test::kTestDomain;
using test::kTimeout;
using test::TestXml;
using test::UniqueTag;

TEST(LoopbackConfigTest, ContainsTheRequestedSettings) {
  LoopbackOptions options;
  options.lease = std::chrono::milliseconds(1500);
  options.external_domain_id = 12;
  const std::string xml = LoopbackConfigXml("run<&>\"'1", options);
  for (const char* part :
       {"<NetworkInterface name=\"lo\"/>", "<AllowMulticast>false</AllowMulticast>",
        "<ParticipantIndex>auto</ParticipantIndex>",
        "<MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>", "<Peer Address=\"127.0.0.1\"/>",
        "<Tag>run&lt;&amp;&gt;&quot;&apos;1</Tag>", "<LeaseDuration>1500 ms</LeaseDuration>",
        "<ExternalDomainId>12</ExternalDomainId>", "<Verbosity>warning</Verbosity>",
        "<OutputFile>stderr</OutputFile>"}) {
    EXPECT_NE(xml.find(part), std::string::npos) << part << "\nin " << xml;
  }
  EXPECT_EQ(LoopbackConfigXml("t").find("ExternalDomainId"), std::string::npos);
}

TEST(LoopbackConfigTest, IsAcceptedByCyclone) {
  // GIVEN the default loopback config (warnings would go to stderr: expect none)
  testing::internal::CaptureStderr();
  {
    const Participant participant(kTestDomain, TestXml(UniqueTag("accepted")));
    EXPECT_GT(participant.handle(), 0);
    EXPECT_GT(participant.domain_handle(), 0);
    EXPECT_EQ(participant.domain_id(), kTestDomain);
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(LoopbackConfigTest, CycloneRejectsUnknownElements) {
  // The acceptance test above only means something if Cyclone rejects misspelt elements.
  std::string xml = TestXml(UniqueTag("rejected"));
  const std::string tag = "<Tag>";
  xml.insert(xml.find(tag), "<NoSuchSetting>1</NoSuchSetting>");
  testing::internal::CaptureStderr();  // Cyclone explains the error on stderr
  try {
    const Participant participant(kTestDomain, xml);
    ADD_FAILURE() << "config with an unknown element was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.call(), "dds_create_domain");
    EXPECT_LT(e.retcode(), 0);
  }
  const std::string log = testing::internal::GetCapturedStderr();
  EXPECT_NE(log.find("NoSuchSetting"), std::string::npos) << log;
}

TEST(ErrorTest, CheckPassesCountsAndThrowsOnNegative) {
  EXPECT_EQ(Check(0, "dds_x"), 0);
  EXPECT_EQ(Check(17, "dds_x"), 17);
  try {
    Check(retcode::kTimeout, "dds_write", "topic T");
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_EQ(e.retcode(), retcode::kTimeout);
    EXPECT_EQ(e.call(), "dds_write");
    EXPECT_EQ(e.retcode_text(), "Timeout");
    EXPECT_STREQ(e.what(), "dds_write: Timeout (retcode -10); topic T");
  }
  EXPECT_EQ(RetcodeText(retcode::kBadParameter), "Bad Parameter");
  EXPECT_EQ(RetcodeText(retcode::kPreconditionNotMet), "Precondition Not Met");
}

TEST(ErrorTest, ReaderOnDeletedParticipantCarriesRetcodeText) {
  // GIVEN a participant whose topic handle outlives it (deleted recursively with it)
  Participant first(kTestDomain, TestXml(UniqueTag("deleted")));
  const Topic<quadsmc_msg_PlantState> stale_topic(first);
  first.Close();
  EXPECT_EQ(first.handle(), 0);
  // WHEN readers are created on the closed participant or with the deleted topic
  const Participant second(kTestDomain, TestXml(UniqueTag("deleted2")));
  for (const Participant* owner : {static_cast<const Participant*>(&first), &second}) {
    try {
      const Reader<quadsmc_msg_PlantState> reader(*owner, stale_topic);
      ADD_FAILURE() << "reader created on a deleted entity";
    } catch (const Error& e) {
      // THEN the error names the call, the code and Cyclone's text for it
      EXPECT_EQ(e.call(), "dds_create_reader");
      EXPECT_EQ(e.retcode(), retcode::kBadParameter);
      EXPECT_EQ(e.retcode_text(), "Bad Parameter");
      const std::string what = e.what();
      EXPECT_NE(what.find("dds_create_reader: Bad Parameter (retcode -3)"), std::string::npos)
          << what;
      EXPECT_NE(what.find("quadsmc_PlantState"), std::string::npos) << what;
    }
  }
}

TEST(ParticipantTest, SecondConfiguredDomainOnSameIdIsRefusedButJoiningWorks) {
  const Participant first(kTestDomain, TestXml(UniqueTag("twice")));
  try {
    const Participant again(kTestDomain, TestXml(UniqueTag("twice2")));
    ADD_FAILURE() << "second dds_create_domain on the same id succeeded";
  } catch (const Error& e) {
    EXPECT_EQ(e.call(), "dds_create_domain");
    EXPECT_EQ(e.retcode(), retcode::kPreconditionNotMet);
    EXPECT_NE(std::string(e.what()).find("already exists"), std::string::npos);
  }
  const Participant joined(kTestDomain);
  EXPECT_GT(joined.handle(), 0);
  EXPECT_EQ(joined.domain_handle(), 0);
}

TEST(EntityTest, MoveTransfersOwnershipAndResetDeletes) {
  const Participant participant(kTestDomain, TestXml(UniqueTag("entity")));
  // An Entity adopting a joined participant's handle; `extra` keeps a handle it will find gone.
  const Participant extra(kTestDomain);
  Entity a(extra.handle());
  ASSERT_TRUE(a.valid());
  const Handle h = a.handle();
  Entity b(std::move(a));
  EXPECT_FALSE(a.valid());  // NOLINT(bugprone-use-after-move): moved-from is empty by contract
  EXPECT_EQ(b.handle(), h);
  Entity c;
  c = std::move(b);
  EXPECT_EQ(c.handle(), h);
  c.Reset();
  EXPECT_FALSE(c.valid());
  EXPECT_THROW(Topic<quadsmc_msg_Command> topic(extra), Error);  // really deleted
  c.Reset();                                                     // idempotent
  EXPECT_EQ(Entity(-3).handle(), 0);                             // an error code is not adopted
}

struct AllTopics {
  explicit AllTopics(const Participant& p)
      : plant(p), reference(p), disturbance(p), command(p), telemetry(p), status(p) {}
  Topic<quadsmc_msg_PlantState> plant;
  Topic<quadsmc_msg_Reference> reference;
  Topic<quadsmc_msg_Disturbance> disturbance;
  Topic<quadsmc_msg_Command> command;
  Topic<quadsmc_msg_Telemetry> telemetry;
  Topic<quadsmc_msg_Status> status;
};

TEST(LifecycleTest, CreateAndDestroyEverythingRepeatedly) {
  testing::internal::CaptureStderr();
  for (int round = 0; round < 5; ++round) {
    // GIVEN a domain, all six topics and a writer and reader on each (parent -> child order)
    const Participant participant(kTestDomain, TestXml(UniqueTag("life")));
    const AllTopics topics(participant);
    EXPECT_EQ(topics.plant.name(), "quadsmc_PlantState");
    EXPECT_EQ(topics.reference.name(), "quadsmc_Reference");
    EXPECT_EQ(topics.disturbance.name(), "quadsmc_Disturbance");
    EXPECT_EQ(topics.command.name(), "quadsmc_Command");
    EXPECT_EQ(topics.telemetry.name(), "quadsmc_Telemetry");
    EXPECT_EQ(topics.status.name(), "quadsmc_Status");
    const Qos qos = Qos().Reliable().KeepLast(1);
    Writer<quadsmc_msg_PlantState> w1(participant, topics.plant, qos);
    Reader<quadsmc_msg_PlantState> r1(participant, topics.plant, qos);
    Writer<quadsmc_msg_Reference> w2(participant, topics.reference, qos);
    Reader<quadsmc_msg_Reference> r2(participant, topics.reference, qos);
    Writer<quadsmc_msg_Disturbance> w3(participant, topics.disturbance, qos);
    Reader<quadsmc_msg_Disturbance> r3(participant, topics.disturbance, qos);
    Writer<quadsmc_msg_Command> w4(participant, topics.command, qos);
    Reader<quadsmc_msg_Command> r4(participant, topics.command, qos);
    Writer<quadsmc_msg_Telemetry> w5(participant, topics.telemetry, qos);
    Reader<quadsmc_msg_Telemetry> r5(participant, topics.telemetry, qos);
    const Qos status_qos = Qos().Reliable().TransientLocal(1).KeepLast(1);
    Writer<quadsmc_msg_Status> w6(participant, topics.status, status_qos);
    Reader<quadsmc_msg_Status> r6(participant, topics.status, status_qos);
    for (const Handle h :
         {w1.handle(), r1.handle(), w2.handle(), r2.handle(), w3.handle(), r3.handle(), w4.handle(),
          r4.handle(), w5.handle(), r5.handle(), w6.handle(), r6.handle()}) {
      EXPECT_GT(h, 0);
    }
    // WHEN the scope ends THEN everything is deleted child-first (checked by the next round
    // re-creating the same domain id with its own dds_create_domain)
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(LifecycleTest, ParentDeletedFirstLeavesChildrenHarmless) {
  testing::internal::CaptureStderr();
  for (int round = 0; round < 3; ++round) {
    auto participant = std::make_unique<Participant>(kTestDomain, TestXml(UniqueTag("orphan")));
    auto topic = std::make_unique<Topic<quadsmc_msg_Command>>(*participant);
    auto writer = std::make_unique<Writer<quadsmc_msg_Command>>(*participant, *topic);
    auto reader = std::make_unique<Reader<quadsmc_msg_Command>>(*participant, *topic);
    WaitSet waitset;
    waitset.AttachReadCondition(*reader);
    // WHEN the participant (and its domain) goes first, children hold stale handles
    participant.reset();
    EXPECT_THROW(writer->Write(Encode(Command{}, 1, 0, 0.0)), Error);
    EXPECT_TRUE(waitset.Wait(std::chrono::milliseconds(1)).empty());
    // THEN their destructors are silent no-ops (BAD_PARAMETER / ALREADY_DELETED ignored)
    reader.reset();
    writer.reset();
    topic.reset();
  }
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

TEST(QosTest, ComposesCopiesAndReachesCyclone) {
  const Participant participant(kTestDomain, TestXml(UniqueTag("qos")));
  const Topic<quadsmc_msg_PlantState> topic(participant);
  Qos base = Qos().Reliable().KeepAll();
  Qos copy = base;
  copy.KeepLast(4).Deadline(std::chrono::milliseconds(500));
  EXPECT_NE(copy.get(), base.get());
  const Qos full = Qos()
                       .Reliable(std::chrono::milliseconds(50))
                       .KeepLast(2)
                       .TransientLocal(2)
                       .Liveliness(LivelinessKind::kAutomatic, std::chrono::milliseconds(300))
                       .Deadline(std::chrono::seconds(1))
                       .ExclusiveOwnership(20)
                       .ResourceLimits(100, 10, 10)
                       .AutodisposeUnregistered(false)
                       .Partition("quadsmc");
  const Writer<quadsmc_msg_PlantState> w(participant, topic, full);
  const Reader<quadsmc_msg_PlantState> r(participant, topic, full);
  const Writer<quadsmc_msg_PlantState> w_copy(participant, topic, copy);
  EXPECT_TRUE(w.WaitForReaders(1, kTimeout));
  // An inconsistent policy must surface as an Error from the create call.
  const Qos inconsistent = Qos().KeepLast(5).ResourceLimits(100, 10, 2);
  try {
    const Writer<quadsmc_msg_PlantState> bad(participant, topic, inconsistent);
    ADD_FAILURE() << "history depth > max_samples_per_instance accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.call(), "dds_create_writer");
    EXPECT_EQ(e.retcode(), retcode::kInconsistentPolicy) << e.what();
  }
}

TEST(QosTest, IncompatibleReliabilityIsReportedOnBothSides) {
  const Participant participant(kTestDomain, TestXml(UniqueTag("incompatible")));
  const Topic<quadsmc_msg_Command> topic(participant);
  const Writer<quadsmc_msg_Command> writer(participant, topic, Qos().BestEffort());
  const Reader<quadsmc_msg_Command> reader(participant, topic, Qos().Reliable());
  const auto deadline = std::chrono::steady_clock::now() + kTimeout;
  IncompatibleQosStatus requested;
  while (requested.total_count == 0 && std::chrono::steady_clock::now() < deadline) {
    requested = reader.RequestedIncompatibleQos();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(requested.total_count, 1u);
  EXPECT_EQ(requested.last_policy_id, 11u);  // RELIABILITY_QOS_POLICY_ID
  EXPECT_EQ(writer.OfferedIncompatibleQos().total_count, 1u);
  EXPECT_EQ(reader.MatchedCount(), 0u);
  EXPECT_EQ(writer.MatchedCount(), 0u);
}

TEST(QosTest, TransientLocalServesLateJoiner) {
  const Participant participant(kTestDomain, TestXml(UniqueTag("late")));
  const Topic<quadsmc_msg_Status> topic(participant);
  const Qos qos = Qos().Reliable().TransientLocal(1).KeepLast(1);
  Writer<quadsmc_msg_Status> writer(participant, topic, qos);
  quadsmc_msg_Status status{};
  status.vehicle_id = 1;
  for (std::int64_t tick = 0; tick < 3; ++tick) {
    status.tick = tick;
    writer.Write(status);
  }
  // WHEN a reader joins after the writes
  Reader<quadsmc_msg_Status> reader(participant, topic, qos);
  WaitSet waitset;
  const Handle data = waitset.AttachReadCondition(reader);
  const std::vector<Handle> fired = waitset.Wait(kTimeout);
  ASSERT_EQ(fired.size(), 1u);
  EXPECT_EQ(fired[0], data);
  // THEN it gets the last sample only (durability depth 1)
  std::vector<quadsmc_msg_Status> got;
  EXPECT_EQ(reader.Take(&got, 10), 1u);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0].tick, 2);
}

}  // namespace
}  // namespace quadsmc::dds
