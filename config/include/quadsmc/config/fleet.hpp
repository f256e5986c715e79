#pragma once
/// The `fleet:` block (docs/fleet.md): many vehicles in one run. Each vehicle is the scenario
/// file itself with a few overrides: its id, its start position on the block's pattern (a grid or
/// a line of `spacing_m` about initial.position) and its own `set` list (any `KEY=VALUE` a
/// `--set` takes: initial state, guidance, disturbance, variants, ...), applied in that order and
/// validated by the file's rules; a problem names the vehicle. A vehicle's run is therefore the
/// one-vehicle run of the file with those overrides, bit for bit.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/config.hpp"

namespace quadsmc::config {

enum class FleetPattern { kGrid, kLine };

/// Per-vehicle overrides: vehicle `index` (0 .. count-1) gets `set` after the pattern's.
struct FleetVehicle {
  std::int32_t index{0};
  std::vector<std::string> set;  // "initial.psi=0.3", "variants.initial=pid", ...
  template <class A>
  void Visit(A& a) {
    a("index", index);
    a("set", set);
  }
};

struct FleetBlock {
  std::int32_t count{1};  // vehicles; 1: a one-vehicle run (no fleet outputs)
  FleetPattern pattern{FleetPattern::kGrid};
  double spacing_m{5.0};   // > 0: distance between neighbours of the pattern
  std::int32_t columns{0};  // grid: vehicles per row along y (0: ceil(sqrt(count)))
  std::vector<FleetVehicle> vehicles;
  double min_separation_m{0.0};  // > 0: the fleet verdict fails when two vehicles come closer
  template <class A>
  void Visit(A& a) {
    static constexpr EnumName<FleetPattern> kPatterns[] = {{"grid", FleetPattern::kGrid},
                                                           {"line", FleetPattern::kLine}};
    a("count", count);
    a.Enum("pattern", pattern, kPatterns);
    a("spacing_m", spacing_m);
    a("columns", columns);
    a("vehicles", vehicles);
    a("min_separation_m", min_separation_m);
  }
  /// Ranges and the vehicles' indices (paths relative to the block).
  [[nodiscard]] std::vector<FieldError> Validate() const;
};

/// The largest fleet a run may hold (vehicle ids are int32; the in-process run keeps every
/// vehicle's track).
constexpr std::int32_t kMaxFleet = 10000;

/// One vehicle of a fleet: how to load it.
struct VehiclePlan {
  std::int32_t index{0};      // 0 .. count-1
  std::int32_t id{0};         // scenario.vehicle_id + index
  double dx{0}, dy{0};        // its pattern offset from initial.position [m]
  std::vector<std::string> overrides;  // after the file's --set: fleet off, id, position, its set
  std::string origin;         // "fleet.vehicles.J" when it has its own set, else ""
};

/// The vehicles of a fleet with `count` vehicles (pattern offsets about `position`, the
/// scenario's initial.position; first vehicle id `first_id`), in index order.
[[nodiscard]] std::vector<VehiclePlan> PlanFleet(const FleetBlock& fleet, std::int32_t first_id,
                                                 const std::array<double, 3>& position);

}  // namespace quadsmc::config
