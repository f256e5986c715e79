#pragma once
/// Fleets in process (docs/fleet.md): every vehicle of a scenario's `fleet:` block run with the
/// in-process runner, in parallel over the cores, each exactly its one-vehicle run (the file
/// with the vehicle's overrides, config/fleet.hpp); then the fleet's minimum separation over the
/// run and the fleet verdict (every vehicle passes, and the separation bound when one is set).
#include <cstdint>
#include <functional>
#include <map>
#include <utility>
#include <string>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/sim/runner.hpp"

namespace quadsmc::sim {

/// One vehicle, loaded: its plan (id, offsets, overrides) and its scenario.
struct FleetVehicleRun {
  config::VehiclePlan plan;
  config::Scenario scenario;
};

/// Loads every vehicle of `base`'s fleet (read from `parsed` with the run's `sets`), each by the
/// file's rules. Throws ConfigError listing every vehicle's problems, each line prefixed with the
/// vehicle ("fleet vehicle 4 (id 5, fleet.vehicles.0): ..."): nothing runs.
std::vector<FleetVehicleRun> LoadFleet(const config::ParsedScenario& parsed, const std::vector<std::string>& sets,
                                       const config::Scenario& base);

struct FleetOptions {
  std::string out;       // per vehicle OUT/vehicles/ID/{telemetry.csv,summary.json} ("" : nothing)
  int jobs{0};           // threads (0: the machine's cores)
  /// Called from the runs' threads, serialised, after each vehicle's run: (done, vehicles).
  std::function<void(std::size_t, std::size_t)> progress;
};

struct FleetVehicleResult {
  config::VehiclePlan plan;
  RunResult result;
};

struct FleetResult {
  std::vector<FleetVehicleResult> vehicles;  // in index order
  // The smallest distance between two vehicles over the run (3-D, at one step), its step and
  // the two vehicle ids (-1 with one vehicle: +inf).
  double min_separation_m{0};
  Tick min_separation_step{-1};
  std::int32_t min_pair_a{-1};
  std::int32_t min_pair_b{-1};
  std::vector<double> separation;  // per step: the fleet's minimum separation [m]
  std::int32_t passed{0};          // vehicles whose verdict passes
  bool separation_ok{true};        // fleet.min_separation_m respected (or no bound)
  bool pass{false};                // every vehicle passes and separation_ok
  double wall_s{0};
  double cpu_s{0};                 // the runs' thread CPU time, summed
};

/// Runs the vehicles (telemetry and summary per vehicle when options.out is set); the result
/// does not depend on `jobs`.
FleetResult RunFleet(const std::vector<FleetVehicleRun>& vehicles, const config::FleetBlock& fleet,
                     const FleetOptions& options);

/// Fills the fleet part of *r from r->vehicles (their results) and `tracks` (per vehicle, x y z
/// of every step, as RunFleet records them; the distributed monitor does the same): passed, the
/// separation and the fleet verdict; with `out`, OUT/fleet_tracks.csv for the top view.
void FinishFleet(const std::vector<FleetVehicleRun>& vehicles, const config::FleetBlock& fleet,
                 const std::vector<std::vector<double>>& tracks, const std::string& out, FleetResult* r);

/// OUT/summary.json (the fleet: per vehicle id, verdict and key metrics; the separation; the
/// fleet verdict) and OUT/separation.csv (t, the minimum separation per step).
void WriteFleetSummary(const std::string& out, const config::Scenario& base, const FleetResult& r,
                       const std::string& kind = "fleet, in-process");

/// The fleet's report on stdout: the verdict, the separation, the failing vehicles (ten at most),
/// the cost, where the outputs are.
void PrintFleetReport(const config::Scenario& base, const FleetResult& r, const std::string& out,
                      const std::vector<std::string>& figs);

/// The fleet's top view (every vehicle's track in x-y, start and end marked) as OUT/fleet_top.png,
/// from the vehicles' telemetry.csv; returns the file.
std::string RenderFleetTopView(const std::string& out, const FleetResult& r);

/// A fleet over DDS (docs/fleet.md, distributed): the vehicles every role process loads as
/// `quadsmc sim` does (the same file and overrides: the same vehicles, each exactly its
/// one-vehicle scenario), and which of them each controller shard serves.
struct DistributedFleet {
  std::vector<FleetVehicleRun> vehicles;  // in index order
  std::map<std::int32_t, std::size_t> index_of;  // vehicle id -> index
  /// Every vehicle's lineup (sim/lineup.hpp, variant ids: initial, then the standbys), one per
  /// vehicle; all of the same length (the controller processes per shard).
  std::vector<std::vector<std::int32_t>> lineups;
  /// The index of vehicle `id`, or -1 if it is not in the fleet.
  [[nodiscard]] std::int64_t IndexOf(std::int32_t id) const {
    const auto it = index_of.find(id);
    return it == index_of.end() ? -1 : static_cast<std::int64_t>(it->second);
  }
};

/// Loads the fleet of `base` (the file and the run's --set overrides) for `shards` controller
/// shards and checks what a distributed fleet runs: ConfigError naming the vehicle and the key
/// otherwise (docs/fleet.md, "distributed": lockstep or real time on one host, no events, no
/// follow law, no position feedback, no plugin, no security, the same duration and step for
/// every vehicle).
DistributedFleet LoadDistributedFleet(const config::Scenario& base, const std::vector<std::string>& sets,
                                      std::int32_t shards);

/// The vehicle indices [first, end) that controller shard `shard` of `shards` serves: contiguous
/// slices of the index order, sizes differing by at most one.
std::pair<std::size_t, std::size_t> ShardRange(std::size_t vehicles, std::int32_t shard, std::int32_t shards);

}  // namespace quadsmc::sim
