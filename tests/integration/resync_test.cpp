// Re-sync by replay (docs/faults.md): a controller restarted mid-run replays steps 0 .. k-1 in
// process (sim::ReplayStandby) and must then answer step k exactly as a process that ran since
// step 0 does. The reference is what the full in-process run shows its observer: the offer of
// every hot variant at every step, which is what each controller process publishes.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "../support/paper.hpp"

namespace quadsmc {
namespace {

/// PlantState(k), the applied command of k-1, Reference(k) and every variant's output at the
/// chosen steps of a full run.
class AtSteps final : public sim::SampleObserver {
 public:
  explicit AtSteps(std::vector<Tick> steps) : steps_(std::move(steps)) {}
  struct Seen {
    PlantState ps;
    AppliedCommand applied_prev;
    Reference ref;
    std::map<std::int32_t, controller::AmsmcOutput> out;
  };
  std::map<Tick, Seen> seen;

  void PlantStateOut(Tick k, const PlantState& ps, std::int32_t /*active*/,
                     const AppliedCommand& applied_prev) override {
    if (!Wanted(k)) return;
    seen[k].ps = ps;
    seen[k].applied_prev = applied_prev;
  }
  void ReferenceOut(Tick k, const Reference& ref) override {
    if (Wanted(k)) seen[k].ref = ref;
  }
  void ControllerOut(Tick k, std::int32_t variant, const controller::AmsmcOutput& out) override {
    if (Wanted(k)) seen[k].out[variant] = out;
  }
  void DisturbanceOut(Tick /*k*/, const DisturbanceSample& /*d*/) override {}

 private:
  [[nodiscard]] bool Wanted(Tick k) const {
    for (const Tick s : steps_) {
      if (s == k) return true;
    }
    return false;
  }
  std::vector<Tick> steps_;
};

bool SameBits(const Command& a, const Command& b) {
  return std::memcmp(&a.yaw_rate, &b.yaw_rate, sizeof a.yaw_rate) == 0 &&
         std::memcmp(&a.forward_accel, &b.forward_accel, sizeof a.forward_accel) == 0 &&
         std::memcmp(&a.tau1, &b.tau1, sizeof a.tau1) == 0 &&
         std::memcmp(&a.tau3, &b.tau3, sizeof a.tau3) == 0 &&
         std::memcmp(&a.tau4, &b.tau4, sizeof a.tau4) == 0;
}

TEST(Resync, ReplayedStandbyAnswersItsFirstStepAsIfItHadRunSinceStepZero) {
  // Three variants hot, a parameter change before both joins, a little sensor noise and delay
  // (the replayed sensor must carry its ring of delayed states).
  const config::Scenario sc = testing::Paper(
      {"scenario.duration_s=6", "variants.standbys=[amsmc-sta, amsmc-fosm]",
       "events=[{t_s: 1.0, action: 'set controller.gamma=200'}]",
       "uncertainty.sensor.delay_steps=2", "uncertainty.sensor.noise.position=0.001"});
  const std::vector<Tick> joins = {1640, 4321};
  AtSteps obs(joins);
  sim::RunInProcess(sc, nullptr, {}, &obs);
  int compared = 0;
  for (const controller::VariantKind kind : sc.HotVariants()) {
    const std::int32_t id = controller::VariantId(kind);
    for (const Tick k : joins) {
      SCOPED_TRACE(std::string(controller::VariantName(kind)) + " joining at step " + std::to_string(k));
      const AtSteps::Seen& s = obs.seen.at(k);
      ASSERT_EQ(s.ps.tick, k);
      sim::Replayed r = sim::ReplayStandby(sc, kind, k);
      // As the controller node does: its law with the last parameter change before k.
      controller::VariantController law(kind, sc.controller, sc.variants.params, sc.vehicle());
      std::size_t next = 0;
      if (const controller::AmsmcParams* p = sc.ParamsDueAt(k - 1, &next)) law.SetAmsmcParams(*p);
      const controller::AmsmcInput in{r.sensor.Measure(s.ps), s.ref, sc.TimeOf(k)};
      const controller::AmsmcOutput out = law.StepHot(in, s.applied_prev, true, sc.dt(), &r.hot);
      const controller::AmsmcOutput& want = s.out.at(id);
      EXPECT_TRUE(SameBits(out.command, want.command))
          << "u1 " << out.command.forward_accel << " vs " << want.command.forward_accel << ", yaw rate "
          << out.command.yaw_rate << " vs " << want.command.yaw_rate;
      EXPECT_EQ(std::memcmp(&out.surfaces.s2, &want.surfaces.s2, sizeof want.surfaces.s2), 0);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 6);
}

TEST(Resync, TheDefaultHoverStandbyReplaysExactly) {
  const config::Scenario sc = testing::Paper({"scenario.duration_s=4"});
  const std::vector<Tick> joins = {1100, 1916, 2692};
  AtSteps obs(joins);
  sim::RunInProcess(sc, nullptr, {}, &obs);
  const controller::VariantKind kind = controller::VariantKind::kHover;
  for (const Tick k : joins) {
    SCOPED_TRACE("hover joining at step " + std::to_string(k));
    const AtSteps::Seen& s = obs.seen.at(k);
    sim::Replayed r = sim::ReplayStandby(sc, kind, k);
    const controller::VariantController law(kind, sc.controller, sc.variants.params, sc.vehicle());
    const controller::AmsmcInput in{r.sensor.Measure(s.ps), s.ref, sc.TimeOf(k)};
    const controller::AmsmcOutput out = law.StepHot(in, s.applied_prev, true, sc.dt(), &r.hot);
    const controller::AmsmcOutput& want = s.out.at(controller::VariantId(kind));
    EXPECT_TRUE(SameBits(out.command, want.command)) << "tau3 " << out.command.tau3 << " vs " << want.command.tau3;
  }
}

TEST(Resync, AReplayOneStepShortDoesNotMatch) {
  // The test above can fail: the state of step k-1 does not answer step k.
  const config::Scenario sc = testing::Paper({"scenario.duration_s=3"});
  const Tick k = 1640;
  AtSteps obs({k});
  sim::RunInProcess(sc, nullptr, {}, &obs);
  const AtSteps::Seen& s = obs.seen.at(k);
  const controller::VariantKind kind = sc.HotVariants().front();
  sim::Replayed r = sim::ReplayStandby(sc, kind, k - 1);
  const controller::VariantController law(kind, sc.controller, sc.variants.params, sc.vehicle());
  const controller::AmsmcInput in{r.sensor.Measure(s.ps), s.ref, sc.TimeOf(k)};
  const controller::AmsmcOutput out = law.StepHot(in, s.applied_prev, true, sc.dt(), &r.hot);
  EXPECT_FALSE(SameBits(out.command, s.out.at(controller::VariantId(kind)).command));
}

TEST(Resync, RefusesAStepOutsideTheRun) {
  const config::Scenario sc = testing::Paper({"scenario.duration_s=1"});
  EXPECT_THROW(sim::ReplayStandby(sc, sc.HotVariants().front(), 0), std::invalid_argument);
  EXPECT_THROW(sim::ReplayStandby(sc, sc.HotVariants().front(), sc.last_tick() + 1), std::invalid_argument);
}

TEST(Resync, AVariantStartedDuringTheRunReplaysAsAStandbyFromStepZero) {
  // `quadsmc start pid` on the default lineup (ssosm + hover): pid was never hot, and its replay
  // must give the state of a pid standby that ran since step 0, i.e. its offer in a run whose
  // lineup has pid as a standby (a standby does not change the applied commands).
  const config::Scenario sc = testing::Paper({"scenario.duration_s=4"});
  const config::Scenario with_pid = testing::Paper({"scenario.duration_s=4", "variants.standbys=[hover, pid]"});
  const Tick k = 2345;
  AtSteps obs({k});
  sim::RunInProcess(with_pid, nullptr, {}, &obs);
  const AtSteps::Seen& s = obs.seen.at(k);
  const controller::VariantKind kind = controller::VariantKind::kPid;
  sim::Replayed r = sim::ReplayStandby(sc, kind, k);
  const controller::VariantController law(kind, sc.controller, sc.variants.params, sc.vehicle());
  const controller::AmsmcInput in{r.sensor.Measure(s.ps), s.ref, sc.TimeOf(k)};
  const controller::AmsmcOutput out = law.StepHot(in, s.applied_prev, true, sc.dt(), &r.hot);
  EXPECT_TRUE(SameBits(out.command, s.out.at(controller::VariantId(kind)).command))
      << "u1 " << out.command.forward_accel << " vs " << s.out.at(controller::VariantId(kind)).command.forward_accel;
  // And it is pid's state, not another variant's: hover's replay does not give pid's offer.
  sim::Replayed h = sim::ReplayStandby(sc, controller::VariantKind::kHover, k);
  const controller::AmsmcOutput other = law.StepHot(in, s.applied_prev, true, sc.dt(), &h.hot);
  EXPECT_FALSE(SameBits(other.command, s.out.at(controller::VariantId(kind)).command));
}

}  // namespace
}  // namespace quadsmc
