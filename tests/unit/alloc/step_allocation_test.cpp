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

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};

void* Allocate(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return Allocate(n); }
void* operator new[](std::size_t n) { return Allocate(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return Allocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace quadsmc {
namespace {

TEST(StepAllocation, SteadyStateLockstepStepAllocatesNothing) {
  // GIVEN the paper scenario's components, in the order of one lockstep tick
  const app::Scenario sc = testing::Paper();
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
                                    controller::VariantId(bank.Active(cs))};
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
