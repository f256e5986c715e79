// Where the time of one in-process step goes (docs/batch.md, "Speed"): the paper run's own inputs
// are recorded once through a SampleObserver, then each component is stepped alone over them,
// 30001 steps per iteration; and the whole loop with and without the hover standby. Every
// benchmark reports ns_per_step.
#include <benchmark/benchmark.h>

#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/plant/plant.hpp"
#include "quadsmc/sim/runner.hpp"

namespace {
using namespace quadsmc;
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

/// One paper run's samples: per step the state, reference, applied command (of step k-1), the
/// active variant's output and the disturbance.
struct Recorded final : sim::SampleObserver {
  std::vector<PlantState> states;
  std::vector<Reference> refs;
  std::vector<AppliedCommand> applied;
  std::vector<controller::AmsmcOutput> outputs;
  std::vector<DisturbanceSample> disturbances;
  void PlantStateOut(Tick, const PlantState& ps, std::int32_t, const AppliedCommand& a) override {
    states.push_back(ps);
    applied.push_back(a);
  }
  void ReferenceOut(Tick, const Reference& r) override { refs.push_back(r); }
  void ControllerOut(Tick, std::int32_t variant, const controller::AmsmcOutput& out) override {
    if (variant == 0) outputs.push_back(out);  // amsmc-ssosm, the active one
  }
  void DisturbanceOut(Tick, const DisturbanceSample& d) override { disturbances.push_back(d); }
};

const config::Scenario& Paper() {
  static const config::Scenario sc = config::LoadScenario(kPaper);
  return sc;
}
const Recorded& Samples() {
  static const Recorded r = [] {
    Recorded rec;
    (void)sim::RunInProcess(Paper(), nullptr, {}, &rec);
    return rec;
  }();
  return r;
}

void PerStep(benchmark::State& state, std::size_t steps) {
  state.counters["ns_per_step"] = benchmark::Counter(
      static_cast<double>(steps) * static_cast<double>(state.iterations()) * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Guidance(benchmark::State& state) {
  const config::Scenario& sc = Paper();
  const guidance::Guidance g(sc.guidance, sc.plant.drag);
  const Recorded& r = Samples();
  for (auto _ : state) {
    guidance::GuidanceState gs;
    for (std::size_t k = 0; k < r.states.size(); ++k) {
      const auto t = sc.TimeOf(static_cast<Tick>(k));
      benchmark::DoNotOptimize(g.Step({static_cast<Tick>(k), t}, sc.dt(), &gs, &r.states[k]));
    }
  }
  PerStep(state, r.states.size());
}
BENCHMARK(BM_Guidance);

void Controller(benchmark::State& state, controller::VariantKind kind) {
  const config::Scenario& sc = Paper();
  const controller::VariantController law(kind, sc.controller, sc.variants.params, sc.vehicle());
  const Recorded& r = Samples();
  for (auto _ : state) {
    controller::HotState hot;
    for (std::size_t k = 0; k < r.states.size(); ++k) {
      const controller::AmsmcInput in{r.states[k], r.refs[k], sc.TimeOf(static_cast<Tick>(k))};
      benchmark::DoNotOptimize(law.StepHot(in, r.applied[k], false, sc.dt(), &hot));
    }
  }
  PerStep(state, r.states.size());
}
void BM_ControllerSsosm(benchmark::State& s) { Controller(s, controller::VariantKind::kAmsmcSsosm); }
void BM_ControllerHoverStandby(benchmark::State& s) { Controller(s, controller::VariantKind::kHover); }
BENCHMARK(BM_ControllerSsosm);
BENCHMARK(BM_ControllerHoverStandby);

void BM_Disturbance(benchmark::State& state) {
  const config::Scenario& sc = Paper();
  const disturbance::Disturbance d(sc.disturbance);
  const std::size_t n = Samples().states.size();
  for (auto _ : state) {
    disturbance::DisturbanceState ds = d.MakeInitialState();
    for (std::size_t k = 0; k < n; ++k) {
      benchmark::DoNotOptimize(d.Step({static_cast<Tick>(k), sc.TimeOf(static_cast<Tick>(k))}, sc.dt(), &ds));
    }
  }
  PerStep(state, n);
}
BENCHMARK(BM_Disturbance);

void BM_Monitor(benchmark::State& state) {
  const config::Scenario& sc = Paper();
  const monitor::Monitor mon(sc.monitor);
  const Recorded& r = Samples();
  for (auto _ : state) {
    monitor::MonitorState ms;
    for (std::size_t k = 0; k < r.states.size(); ++k) {
      const monitor::TelemetryRow row{sc.TimeOf(static_cast<Tick>(k)), r.states[k], r.outputs[k].surfaces,
                                      r.outputs[k].command, r.disturbances[k].start, 0, false, {}, {}};
      mon.Step(row, &ms);
    }
    benchmark::DoNotOptimize(ms.m.rms_s2_after);
  }
  PerStep(state, r.states.size());
}
BENCHMARK(BM_Monitor);

void BM_Plant(benchmark::State& state) {
  const config::Scenario& sc = Paper();
  const plant::Plant p(sc.plant);
  const Recorded& r = Samples();
  for (auto _ : state) {
    PlantState s = r.states[0];
    for (std::size_t k = 0; k + 1 < r.states.size(); ++k) {
      p.Step({r.outputs[k].command, r.disturbances[k]}, sc.dt(), &s);
    }
    benchmark::DoNotOptimize(s.x);
  }
  PerStep(state, r.states.size() - 1);
}
BENCHMARK(BM_Plant);

/// The whole loop (the stepper with the in-process transport), as a batch cell runs it.
void Loop(benchmark::State& state, const std::vector<std::string>& sets) {
  const config::Scenario sc = config::LoadScenario(kPaper, sets);
  for (auto _ : state) {
    sim::RunResult r = sim::RunInProcess(sc, nullptr);
    benchmark::DoNotOptimize(r.monitor.m.x_end);
  }
  PerStep(state, static_cast<std::size_t>(sc.last_tick() + 1));
}
void BM_LoopPaper(benchmark::State& s) { Loop(s, {}); }
void BM_LoopPaperNoStandby(benchmark::State& s) { Loop(s, {"variants.standbys=[]"}); }
BENCHMARK(BM_LoopPaper)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_LoopPaperNoStandby)->Unit(benchmark::kMillisecond);

/// What a batch cell costs before its loop: reading and checking the scenario file.
void BM_LoadScenario(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(config::LoadScenario(kPaper).config_hash);
}
BENCHMARK(BM_LoadScenario)->Unit(benchmark::kMillisecond);

/// The same with the file parsed once (what `quadsmc batch` does per cell), one override.
void BM_LoadScenarioReusingParse(benchmark::State& state) {
  const config::ParsedScenario parsed = config::ParseScenario(kPaper);
  const std::vector<std::string> sets = {"disturbance.tau_d1.0.amplitude=0.7"};
  for (auto _ : state) {
    benchmark::DoNotOptimize(config::LoadScenarioReusingParse(parsed, sets).config_hash);
  }
}
BENCHMARK(BM_LoadScenarioReusingParse)->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
