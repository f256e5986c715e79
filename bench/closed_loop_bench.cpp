// Speed of the in-process closed loop (issue 2 target: <= 1 us per simulated step, one core).
#include <benchmark/benchmark.h>

#include "quadsmc/sim/runner.hpp"
#include "quadsmc/config/scenario.hpp"

namespace {
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

/// One 30 s scenario in process without I/O, repeated: reports ns per simulated step.
void Scenario30s(benchmark::State& state, const std::string& config) {
  const quadsmc::config::Scenario sc = quadsmc::config::LoadScenario(config);
  const double steps = static_cast<double>(sc.last_tick() + 1);
  for (auto _ : state) {
    quadsmc::sim::RunResult r = quadsmc::sim::RunInProcess(sc, nullptr);
    benchmark::DoNotOptimize(r.monitor.m.x_end);
  }
  // inverted rate: elapsed / (steps * iterations * 1e-9) = ns per simulated step
  state.counters["ns_per_step"] = benchmark::Counter(
      steps * static_cast<double>(state.iterations()) * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

// The full 30 s paper scenario.
void BM_PaperScenario30s(benchmark::State& state) { Scenario30s(state, kPaper); }
BENCHMARK(BM_PaperScenario30s)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Path-law closed loops against the paper's constant law above; issue 12 target: each within
// 1.5x of BM_PaperScenario30s. Orbit: guidance evaluation, turning law, path metrics.
void BM_OrbitScenario30s(benchmark::State& state) {
  Scenario30s(state, std::string(QUADSMC_SOURCE_DIR) + "/configs/orbit.yaml");
}
BENCHMARK(BM_OrbitScenario30s)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The square waypoint mission: the path lookup and turn integration, the automatic switch, the
// run-time feasibility check.
void BM_SquareScenario30s(benchmark::State& state) {
  Scenario30s(state, std::string(QUADSMC_SOURCE_DIR) + "/configs/square.yaml");
}
BENCHMARK(BM_SquareScenario30s)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The same with the CSV trace written (what `quadsmc sim` does).
void BM_PaperScenario30sWithTelemetry(benchmark::State& state) {
  const quadsmc::config::Scenario sc = quadsmc::config::LoadScenario(kPaper);
  for (auto _ : state) {
    quadsmc::monitor::TelemetryWriter w("/tmp/quadsmc_bench_telemetry.csv");
    quadsmc::sim::RunResult r = quadsmc::sim::RunInProcess(sc, &w);
    benchmark::DoNotOptimize(r.monitor.m.x_end);
  }
}
BENCHMARK(BM_PaperScenario30sWithTelemetry)->Unit(benchmark::kMillisecond)->MinTime(2.0);
}  // namespace

BENCHMARK_MAIN();
