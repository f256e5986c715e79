// The decision part of the plant's step protocol (plant/step_protocol.hpp), driven without DDS
// and without a clock: the caller's times are plain numbers.
#include "quadsmc/plant/step_protocol.hpp"

#include <gtest/gtest.h>

namespace quadsmc::plant {
namespace {

constexpr std::int32_t kSsosm = 0;
constexpr std::int32_t kHover = 4;
constexpr std::int32_t kPid = 3;

StepProtocolConfig Lockstep() {
  StepProtocolConfig c;
  c.heartbeat_stale_s = 0.6;
  c.watchdog_s = 2.0;
  c.invalid_hold_steps = 2;
  return c;
}

StepProtocolConfig Realtime() {
  StepProtocolConfig c = Lockstep();
  c.realtime = true;
  c.wall_per_step_s = 0.001;
  return c;
}

ArbiterConfig Lineup(double failover_timeout_s = 0.1) {
  ArbiterConfig a;
  a.priority = {kSsosm, kHover, kPid};
  a.failover_timeout_s = failover_timeout_s;
  return a;
}

AnswerSet Of(std::initializer_list<std::int32_t> ids) {
  AnswerSet s;
  for (std::int32_t v : ids) EXPECT_TRUE(s.Insert(v));
  return s;
}

StepTimes Lock(double waited, double heartbeat_age = 0.0) {
  StepTimes t;
  t.waited_s = waited;
  t.run_s = waited;
  t.active_heartbeat_age_s = heartbeat_age;
  return t;
}

TEST(AnswerSet, HoldsEachVariantOnceUpToItsCapacity) {
  AnswerSet s;
  EXPECT_FALSE(s.Contains(3));
  EXPECT_TRUE(s.Insert(3));
  EXPECT_TRUE(s.Insert(3));
  EXPECT_EQ(s.size(), 1u);
  EXPECT_TRUE(s.Contains(3));
  for (std::int32_t v = 10; s.size() < AnswerSet::kCapacity; ++v) EXPECT_TRUE(s.Insert(v));
  EXPECT_FALSE(s.Insert(99));  // full: refused, not silently dropped
  EXPECT_FALSE(s.Contains(99));
  s.Clear();
  EXPECT_EQ(s.size(), 0u);
  EXPECT_FALSE(s.Contains(3));
}

TEST(StepProtocol, LockstepIntegratesOnlyWithTheActivesCommandAndTheDisturbance) {
  StepProtocol p(Lockstep(), Lineup());
  EXPECT_FALSE(p.BeginStep(0));
  const AnswerSet none;
  const AnswerSet standby_only = Of({kHover});
  const AnswerSet active = Of({kSsosm, kHover});
  // Nothing yet, or only the disturbance, or only a standby: wait.
  EXPECT_EQ(p.Decide(0, {false, &none}, Lock(0)).action, StepAction::kWait);
  EXPECT_EQ(p.Decide(0, {true, &standby_only}, Lock(0.05)).action, StepAction::kWait);
  EXPECT_EQ(p.Decide(0, {false, &active}, Lock(0.05)).action, StepAction::kWait);
  // Both: integrate with the active's command, no failover.
  const StepDecision d = p.Decide(0, {true, &active}, Lock(0.05));
  EXPECT_EQ(d.action, StepAction::kIntegrate);
  ASSERT_TRUE(d.chosen);
  EXPECT_EQ(*d.chosen, kSsosm);
  EXPECT_FALSE(d.failover);
  const Settlement s = p.Settle(d, true, true, 0.05);
  EXPECT_EQ(s.command, CommandUse::kApply);
  EXPECT_FALSE(s.hold_disturbance);
  EXPECT_EQ(p.misses(), 0);
}

TEST(StepProtocol, LockstepWaitsForASlowActiveWhoseHeartbeatIsFresh) {
  StepProtocol p(Lockstep(), Lineup());
  p.BeginStep(5);
  const AnswerSet standby_only = Of({kHover});
  // Far past the failover timeout, but the active is alive (heartbeat 0.2 s old): keep waiting,
  // so that a loaded machine keeps the run deterministic.
  EXPECT_TRUE(p.WantsHeartbeatAge(0.5));
  EXPECT_FALSE(p.WantsHeartbeatAge(0.05));
  const StepDecision d = p.Decide(5, {true, &standby_only}, Lock(1.5, 0.2));
  EXPECT_EQ(d.action, StepAction::kWait);
  EXPECT_EQ(p.active(), kSsosm);
}

TEST(StepProtocol, LockstepFailsOverToTheFirstStandbyThatAnsweredWhenTheActiveIsGone) {
  StepProtocol p(Lockstep(), Lineup());
  p.BeginStep(7);
  const AnswerSet pid_only = Of({kPid});
  const AnswerSet both = Of({kPid, kHover});
  // The active's heartbeat is 0.9 s old (> 0.6 s): after the failover timeout, the first
  // standby in priority order that answered step 7 takes over at step 7.
  EXPECT_EQ(p.Decide(7, {false, &both}, Lock(0.05, 0.9)).action, StepAction::kWait);
  StepDecision d = p.Decide(7, {false, &both}, Lock(0.2, 0.9));
  EXPECT_EQ(d.action, StepAction::kWait);  // the disturbance is still missing
  EXPECT_EQ(p.active(), kHover);           // but the takeover is decided...
  d = p.Decide(7, {true, &both}, Lock(0.3, 0.9));
  EXPECT_EQ(d.action, StepAction::kIntegrate);
  ASSERT_TRUE(d.failover);                 // ...and reported with the step that integrates
  EXPECT_EQ(d.failover->from, kSsosm);
  EXPECT_EQ(d.failover->to, kHover);
  EXPECT_EQ(d.failover->step, 7);
  EXPECT_TRUE(d.failover->failover);
  EXPECT_DOUBLE_EQ(d.failover->detection_s, 0.2);
  ASSERT_TRUE(d.chosen);
  EXPECT_EQ(*d.chosen, kHover);
  // The next step starts clean: no second report of the same failover.
  p.BeginStep(8);
  const StepDecision next = p.Decide(8, {true, &pid_only}, Lock(0.0, 0.9));
  EXPECT_EQ(next.action, StepAction::kWait);
  EXPECT_FALSE(next.failover);
  (void)pid_only;
}

TEST(StepProtocol, LockstepStallsPastTheWatchdogWhenNobodyCanTakeOver) {
  StepProtocol p(Lockstep(), Lineup());
  p.BeginStep(3);
  const AnswerSet none;
  EXPECT_EQ(p.Decide(3, {true, &none}, Lock(1.9, 5.0)).action, StepAction::kWait);
  EXPECT_EQ(p.Decide(3, {true, &none}, Lock(2.1, 5.0)).action, StepAction::kStall);
}

TEST(StepProtocol, PlannedSwapsTakeEffectAtTheirStepAndRequestsAreChecked) {
  ArbiterConfig a = Lineup();
  a.schedule = {{10, kPid}};
  StepProtocol p(Lockstep(), a);
  EXPECT_FALSE(p.BeginStep(9));
  const std::optional<SwapEvent> e = p.BeginStep(10);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->from, kSsosm);
  EXPECT_EQ(e->to, kPid);
  EXPECT_EQ(e->step, 10);
  EXPECT_FALSE(e->failover);
  EXPECT_EQ(p.active(), kPid);
  // A request: refused for a variant that never answered, accepted two steps ahead otherwise.
  std::string why;
  EXPECT_EQ(p.Request(1, kHover, -1, 11, {{kSsosm, 11}, {kPid, 11}}, &why), -1);
  EXPECT_NE(why.find("not producing commands"), std::string::npos) << why;
  EXPECT_EQ(p.Request(2, 77, -1, 11, {}, &why), -1);
  EXPECT_NE(why.find("is not a variant of this run"), std::string::npos) << why;
  EXPECT_EQ(p.Request(3, kHover, -1, 11, {{kHover, 11}}, &why), 13);
  EXPECT_FALSE(p.BeginStep(12));
  const std::optional<SwapEvent> r = p.BeginStep(13);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->request_id, 3);
  EXPECT_EQ(p.active(), kHover);
}

TEST(StepProtocol, InvalidCommandsAreHeldThenStopTheRun) {
  StepProtocol p(Lockstep(), Lineup());  // invalid_hold_steps = 2
  const AnswerSet active = Of({kSsosm});
  for (Tick k = 0; k < 2; ++k) {
    p.BeginStep(k);
    const StepDecision d = p.Decide(k, {true, &active}, Lock(0));
    ASSERT_EQ(d.action, StepAction::kIntegrate);
    EXPECT_EQ(p.Settle(d, false, true, 0).command, CommandUse::kHoldInvalid);
    EXPECT_EQ(p.invalid_in_a_row(), k + 1);
  }
  // A valid one resets the count...
  p.BeginStep(2);
  StepDecision d = p.Decide(2, {true, &active}, Lock(0));
  EXPECT_EQ(p.Settle(d, true, true, 0).command, CommandUse::kApply);
  EXPECT_EQ(p.invalid_in_a_row(), 0);
  // ...and three invalid in a row (more than 2 held) stop the run.
  for (Tick k = 3; k < 6; ++k) {
    p.BeginStep(k);
    d = p.Decide(k, {true, &active}, Lock(0));
    const CommandUse use = p.Settle(d, false, true, 0).command;
    EXPECT_EQ(use, k < 5 ? CommandUse::kHoldInvalid : CommandUse::kFail) << "step " << k;
  }
  EXPECT_EQ(p.misses(), 0);  // invalid commands are not misses
}

TEST(StepProtocol, RealtimeIntegratesAtTheNextDueTimeWithWhatItHasAndCountsMisses) {
  StepProtocol p(Realtime(), Lineup(0.05));  // 1 ms per step, failover after 50 ms of silence
  const AnswerSet none;
  const AnswerSet active = Of({kSsosm});
  StepTimes t;
  p.BeginStep(0);
  t.run_s = 0.0004;
  EXPECT_EQ(p.Decide(0, {true, &none}, t).action, StepAction::kWait);
  EXPECT_FALSE(p.WantsHeartbeatAge(10.0));  // real time never looks at heartbeats
  t.run_s = 0.0010;  // step 1 is due: step 0 integrates without a command, holding the last one
  StepDecision d = p.Decide(0, {false, &none}, t);
  EXPECT_EQ(d.action, StepAction::kIntegrate);
  EXPECT_FALSE(d.chosen);
  Settlement s = p.Settle(d, false, false, t.run_s);
  EXPECT_EQ(s.command, CommandUse::kHoldMissing);
  EXPECT_TRUE(s.hold_disturbance);
  EXPECT_EQ(p.misses(), 2);  // the command and the disturbance
  // In time: applied, and the active counts as seen now.
  p.BeginStep(1);
  t.run_s = 0.0012;
  d = p.Decide(1, {true, &active}, t);
  EXPECT_EQ(d.action, StepAction::kIntegrate);
  EXPECT_EQ(p.Settle(d, true, true, t.run_s).command, CommandUse::kApply);
  EXPECT_EQ(p.misses(), 2);
  // Silent for more than 50 ms: the first standby that answered takes over.
  const AnswerSet hover = Of({kHover});
  p.BeginStep(60);
  t.run_s = 0.0600;
  d = p.Decide(60, {true, &hover}, t);
  EXPECT_EQ(d.action, StepAction::kIntegrate);
  ASSERT_TRUE(d.failover);
  EXPECT_EQ(d.failover->to, kHover);
  EXPECT_DOUBLE_EQ(d.failover->detection_s, 0.0600 - 0.0012);  // the caller-given times
  // Real time never stalls: there is no watchdog, only misses.
  p.BeginStep(61);
  t.run_s = 100.0;
  EXPECT_NE(p.Decide(61, {false, &none}, t).action, StepAction::kStall);
}

}  // namespace
}  // namespace quadsmc::plant
