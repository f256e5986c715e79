// The steady-state lockstep step allocates nothing: every global operator new of this executable
// is counted, and after a warm-up the components' Step calls of the paper scenario (guidance,
// the controller bank with its hot standby, disturbance, monitor, plant: the in-process step and
// the pure parts of the plant's and the controller's node step) must not call it once.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <optional>
#include <vector>

#include "../../support/paper_config.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/monitor/monitor.hpp"
#include "quadsmc/plant/plant.hpp"
#include "quadsmc/sim/runner.hpp"

#include "../../support/counting_new.hpp"

using quadsmc::testing::g_allocations;
using quadsmc::testing::g_counting;

namespace quadsmc {
namespace {

TEST(StepAllocation, SteadyStateLockstepStepAllocatesNothing) {
  // GIVEN the paper scenario's components, in the order of one lockstep tick
  const config::Scenario sc = testing::Paper();
  const guidance::Guidance guid(sc.guidance);
  const controller::VariantBank bank(sc.HotVariants(), sc.controller, sc.variants.params,
                                     sc.vehicle());
  const disturbance::Disturbance dist(sc.disturbance);
  const plant::Plant plant(sc.plant);
  const monitor::Monitor mon(sc.monitor);
  const double h = sc.dt();
  PlantState ps = sc.InitialPlantState();
  guidance::GuidanceState gs;
  disturbance::DisturbanceState ds = dist.MakeInitialState();
  monitor::MonitorState ms;
  controller::BankState cs;
  auto tick = [&](Tick k) {
    const double t = sc.TimeOf(k);
    const Reference ref = guid.Step({k, t}, h, &gs);
    const controller::AmsmcInput cin{ps, ref, t};
    if (k == 0) cs = bank.MakeInitialState(cin);
    const controller::AmsmcOutput cout = bank.Step(cin, h, std::nullopt, &cs);
    const DisturbanceSample dsm = dist.Step({k, t}, h, &ds);
    const monitor::TelemetryRow row{t, ps, cout.surfaces, cout.command, dsm.start,
                                    controller::VariantId(bank.Active(cs)), false, {}, {}};
    mon.Step(row, &ms);
    plant.Step({cout.command, dsm}, h, &ps);
  };
  for (Tick k = 0; k < 1000; ++k) tick(k);  // warm-up: initial states, the transient
  // WHEN 5000 steady-state steps run with every allocation counted
  g_allocations = 0;
  g_counting = true;
  for (Tick k = 1000; k < 6000; ++k) tick(k);
  g_counting = false;
  // THEN none allocated
  EXPECT_EQ(g_allocations.load(), 0) << "heap allocations in 5000 steady-state steps";
  EXPECT_TRUE(std::isfinite(ps.x));
}

TEST(StepAllocation, InProcessRunThroughThePlantStepperAllocatesNothingPerStep) {
  // GIVEN the paper scenario run by `quadsmc sim`'s own function (the PlantStepper with the
  // in-process transport), counting from step 2048 to step 6144 (its progress callback is
  // called every 1024 steps)
  const config::Scenario sc = testing::Paper();
  long counted = 0;
  const sim::RunResult r = sim::RunInProcess(sc, nullptr, [&counted](Tick k, Tick /*last*/) {
    if (k == 2048) {
      g_allocations = 0;
      g_counting = true;
    }
    if (k == 6144) {
      g_counting = false;
      counted = g_allocations.load();
    }
  });
  g_counting = false;
  // THEN the run is the paper's (it passes) and 4096 steps allocated nothing
  EXPECT_TRUE(r.verdict.pass);
  EXPECT_EQ(counted, 0) << "heap allocations in 4096 steady-state in-process steps";
}

TEST(StepAllocation, TheCounterSeesAnAllocation) {
  g_allocations = 0;
  g_counting = true;
  auto* p = new std::vector<int>(100);
  g_counting = false;
  delete p;
  EXPECT_GE(g_allocations.load(), 2);  // the vector and its buffer
}

}  // namespace
}  // namespace quadsmc
