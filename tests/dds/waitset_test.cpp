// WaitSet wake-ups: guard conditions, the SIGINT shutdown guard, read and status conditions.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <thread>
#include <vector>

#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/wrapper.hpp"
#include "test_support.hpp"

namespace quadsmc::dds {
namespace {
using namespace ::quadsmc::msg;  // the codecs of the wire types under test

using test::kTestDomain;
using test::kTimeout;
using test::TestXml;
using test::UniqueTag;
using Clock = std::chrono::steady_clock;

TEST(WaitSetTest, TimesOutWhenNothingTriggers) {
  WaitSet waitset;
  GuardCondition guard;
  waitset.Attach(guard);
  const auto start = Clock::now();
  std::vector<Handle> fired{123};
  EXPECT_EQ(waitset.Wait(std::chrono::milliseconds(50), &fired), 0u);
  EXPECT_TRUE(fired.empty());
  EXPECT_GE(Clock::now() - start, std::chrono::milliseconds(45));
}

TEST(WaitSetTest, GuardTriggeredFromAnotherThreadWakesWait) {
  // GIVEN a waitset blocked on a guard condition with a long timeout
  WaitSet waitset;
  GuardCondition guard;
  const Handle attached = waitset.Attach(guard);
  EXPECT_EQ(attached, guard.handle());
  EXPECT_FALSE(guard.triggered());
  std::thread trigger([&guard] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    guard.Trigger();
  });
  // WHEN another thread triggers it THEN Wait returns that guard (a timeout returns none)
  const std::vector<Handle> fired = waitset.Wait(kTimeout);
  trigger.join();
  ASSERT_EQ(fired.size(), 1u);
  EXPECT_EQ(fired[0], guard.handle());
  EXPECT_TRUE(guard.triggered());
  // A guard stays triggered until reset.
  EXPECT_EQ(waitset.Wait(std::chrono::milliseconds(1)).size(), 1u);
  guard.Reset();
  EXPECT_TRUE(waitset.Wait(std::chrono::milliseconds(1)).empty());
}

TEST(WaitSetTest, SigintTriggersShutdownGuard) {
  // GIVEN installed handlers and a waitset on the shutdown guard plus an idle guard
  InstallSignalHandlers();
  InstallSignalHandlers();  // idempotent
  ClearShutdownRequest();
  WaitSet waitset;
  GuardCondition idle;
  waitset.Attach(idle);
  const Handle shutdown = waitset.AttachShutdown();
  EXPECT_EQ(shutdown, ShutdownGuard());
  EXPECT_FALSE(ShutdownRequested());
  EXPECT_TRUE(waitset.Wait(std::chrono::milliseconds(1)).empty());
  // WHEN SIGINT arrives (from another thread, while Wait blocks)
  std::thread sender([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::raise(SIGINT);
  });
  const std::vector<Handle> fired = waitset.Wait(kTimeout);
  sender.join();
  // THEN the process survives, the flag is set and Wait reports the shutdown guard
  EXPECT_TRUE(ShutdownRequested());
  ASSERT_EQ(fired.size(), 1u);
  EXPECT_EQ(fired[0], shutdown);
  ClearShutdownRequest();
  EXPECT_FALSE(ShutdownRequested());
  EXPECT_TRUE(waitset.Wait(std::chrono::milliseconds(1)).empty());
}

TEST(WaitSetTest, RequestShutdownWakesWaitAndDetachStopsIt) {
  ClearShutdownRequest();
  WaitSet waitset;
  const Handle shutdown = waitset.AttachShutdown();
  std::thread requester([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    RequestShutdown();
  });
  const std::vector<Handle> fired = waitset.Wait(kTimeout);
  requester.join();
  ASSERT_EQ(fired.size(), 1u);
  EXPECT_EQ(fired[0], shutdown);
  EXPECT_TRUE(ShutdownRequested());
  waitset.Detach(shutdown);
  EXPECT_EQ(waitset.attached(), 0u);
  GuardCondition idle;
  waitset.Attach(idle);
  EXPECT_TRUE(waitset.Wait(std::chrono::milliseconds(1)).empty());  // still triggered, detached
  ClearShutdownRequest();
}

TEST(WaitSetTest, ReadAndStatusConditionsReportTheirHandles) {
  const Participant participant(kTestDomain, TestXml(UniqueTag("conditions")));
  const Topic<quadsmc_msg_PlantState> topic(participant);
  const Qos qos = Qos().Reliable().KeepLast(1);
  Writer<quadsmc_msg_PlantState> writer(participant, topic, qos);
  WaitSet waitset;
  const Handle matched =
      waitset.AttachStatusCondition(writer.handle(), status::kPublicationMatched);
  EXPECT_EQ(matched, writer.handle());
  EXPECT_TRUE(waitset.Wait(std::chrono::milliseconds(1)).empty());

  // WHEN a reader appears THEN the writer's publication-matched status condition fires
  Reader<quadsmc_msg_PlantState> reader(participant, topic, qos);
  std::vector<Handle> fired = waitset.Wait(kTimeout);
  ASSERT_EQ(fired.size(), 1u);
  EXPECT_EQ(fired[0], writer.handle());
  EXPECT_EQ(writer.MatchedCount(), 1u);  // reading the status clears the trigger
  EXPECT_TRUE(waitset.Wait(std::chrono::milliseconds(1)).empty());

  // WHEN a sample is written THEN the read condition fires until the sample is taken
  const Handle data = waitset.AttachReadCondition(reader);
  writer.Write(Encode(PlantState{}, 3, 0.0));
  fired = waitset.Wait(kTimeout);
  ASSERT_EQ(fired.size(), 1u);
  EXPECT_EQ(fired[0], data);
  quadsmc_msg_PlantState got{};
  EXPECT_TRUE(reader.TakeOne(&got));
  EXPECT_EQ(got.vehicle_id, 3);
  EXPECT_TRUE(waitset.Wait(std::chrono::milliseconds(1)).empty());
}

}  // namespace
}  // namespace quadsmc::dds
