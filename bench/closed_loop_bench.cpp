// Speed of the in-process closed loop (issue 2 target: <= 1 us per simulated step, one core).
#include <benchmark/benchmark.h>

#include "quadsmc/sim/runner.hpp"
#include "quadsmc/config/scenario.hpp"

namespace {
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

// The full 30 s paper scenario without I/O: reports ns per simulated step.
void BM_PaperScenario30s(benchmark::State& state) {
  const quadsmc::app::Scenario sc = quadsmc::app::LoadScenario(kPaper);
  const double steps = static_cast<double>(sc.last_tick() + 1);
  for (auto _ : state) {
    quadsmc::app::RunResult r = quadsmc::app::RunInProcess(sc, nullptr);
    benchmark::DoNotOptimize(r.monitor.m.x_end);
  }
  // inverted rate: elapsed / (steps * iterations * 1e-9) = ns per simulated step
  state.counters["ns_per_step"] = benchmark::Counter(
      steps * static_cast<double>(state.iterations()) * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PaperScenario30s)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// A path law closed loop (orbit: guidance evaluation, turning law, path metrics) against the
// paper's constant law above; issue 12 target: within 1.5x of BM_PaperScenario30s.
void BM_OrbitScenario30s(benchmark::State& state) {
  const quadsmc::app::Scenario sc =
      quadsmc::app::LoadScenario(std::string(QUADSMC_SOURCE_DIR) + "/configs/orbit.yaml");
  const double steps = static_cast<double>(sc.last_tick() + 1);
  for (auto _ : state) {
    quadsmc::app::RunResult r = quadsmc::app::RunInProcess(sc, nullptr);
    benchmark::DoNotOptimize(r.monitor.m.x_end);
  }
  state.counters["ns_per_step"] = benchmark::Counter(
      steps * static_cast<double>(state.iterations()) * 1e-9,
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_OrbitScenario30s)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// The same with the CSV trace written (what `quadsmc sim` does).
void BM_PaperScenario30sWithTelemetry(benchmark::State& state) {
  const quadsmc::app::Scenario sc = quadsmc::app::LoadScenario(kPaper);
  for (auto _ : state) {
    quadsmc::monitor::TelemetryWriter w("/tmp/quadsmc_bench_telemetry.csv");
    quadsmc::app::RunResult r = quadsmc::app::RunInProcess(sc, &w);
    benchmark::DoNotOptimize(r.monitor.m.x_end);
  }
}
BENCHMARK(BM_PaperScenario30sWithTelemetry)->Unit(benchmark::kMillisecond)->MinTime(2.0);
}  // namespace

BENCHMARK_MAIN();
