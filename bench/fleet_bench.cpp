// Fleets in process (docs/fleet.md, issue 13): the cost per vehicle-step of a fleet of N paper
// vehicles on a grid, each run in process without I/O (sim::RunFleet: the vehicles over the
// threads, their tracks kept, the fleet's separation computed step by step). The paper run
// shortened to 3 s (3001 steps) so that N = 1000 fits in a few seconds per iteration.
// Counters: ns of wall time and of CPU (all threads) per vehicle-step. Linear cost: the CPU per
// vehicle-step stays the same from N = 10 to N = 1000; the wall per vehicle-step falls with
// the threads (--jobs, here the machine's cores).
#include <benchmark/benchmark.h>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/sim/fleet.hpp"

namespace {
const std::string kFleet = std::string(QUADSMC_SOURCE_DIR) + "/configs/fleet.yaml";

void BM_FleetInProcess(benchmark::State& state) {
  const std::vector<std::string> sets = {"fleet.count=" + std::to_string(state.range(0)), "scenario.duration_s=3"};
  const quadsmc::config::Scenario base = quadsmc::config::LoadScenario(kFleet, sets);
  const quadsmc::config::ParsedScenario parsed = quadsmc::config::ParseScenario(kFleet);
  const std::vector<quadsmc::sim::FleetVehicleRun> vehicles = quadsmc::sim::LoadFleet(parsed, sets, base);
  const double vehicle_steps = static_cast<double>(base.last_tick() + 1) * static_cast<double>(vehicles.size());
  double cpu = 0;
  double wall = 0;
  for (auto _ : state) {
    const quadsmc::sim::FleetResult r = quadsmc::sim::RunFleet(vehicles, base.fleet, {});
    if (!r.pass) state.SkipWithError("a vehicle failed the paper verdict");
    cpu += r.cpu_s;
    wall += r.wall_s;
    benchmark::DoNotOptimize(r.min_separation_m);
  }
  const double n = static_cast<double>(state.iterations()) * vehicle_steps;
  state.counters["wall_ns_per_vehicle_step"] = 1e9 * wall / n;
  state.counters["cpu_ns_per_vehicle_step"] = 1e9 * cpu / n;
  state.counters["vehicles"] = static_cast<double>(vehicles.size());
}
BENCHMARK(BM_FleetInProcess)->Arg(1)->Arg(10)->Arg(100)->Arg(1000)->Unit(benchmark::kMillisecond)->UseRealTime()
    ->MinTime(1.0);
}  // namespace

BENCHMARK_MAIN();
