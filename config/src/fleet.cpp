#include "quadsmc/config/fleet.hpp"

#include <charconv>
#include <cmath>
#include <map>

namespace quadsmc::config {
namespace {
/// The shortest text that reads back as v (an override's value must be the exact double).
std::string Exact(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}
}  // namespace

std::vector<FieldError> FleetBlock::Validate() const {
  std::vector<FieldError> e;
  Require(&e, count >= 1 && count <= kMaxFleet, "count", "in [1, " + std::to_string(kMaxFleet) + "]", count);
  Require(&e, spacing_m > 0 && std::isfinite(spacing_m), "spacing_m", "> 0 [m]", spacing_m);
  Require(&e, columns >= 0, "columns", ">= 0 (0: ceil(sqrt(count)))", columns);
  Require(&e, min_separation_m >= 0 && std::isfinite(min_separation_m), "min_separation_m",
          ">= 0 [m] (0: no bound)", min_separation_m);
  std::map<std::int32_t, std::size_t> seen;
  for (std::size_t j = 0; j < vehicles.size(); ++j) {
    const FleetVehicle& v = vehicles[j];
    const std::string path = "vehicles." + std::to_string(j);
    if (v.index < 0 || v.index >= count) {
      e.push_back({path + ".index", "must be a vehicle of the fleet, in [0, count - 1 = " + std::to_string(count - 1) +
                                        "] (got " + std::to_string(v.index) + ")"});
    } else if (seen.count(v.index) != 0) {
      e.push_back({path + ".index", "vehicle " + std::to_string(v.index) + " already has its overrides (vehicles." +
                                        std::to_string(seen[v.index]) + ")"});
    } else {
      seen[v.index] = j;
    }
    for (std::size_t i = 0; i < v.set.size(); ++i) {
      const std::string& s = v.set[i];
      const std::string where = path + ".set." + std::to_string(i);
      const auto eq = s.find('=');
      if (eq == std::string::npos || eq == 0) {
        e.push_back({where, "must be KEY=VALUE, as --set takes (got '" + s + "')"});
      } else if (s.rfind("fleet.", 0) == 0 || s.rfind("scenario.vehicle_id", 0) == 0) {
        e.push_back({where, "a vehicle cannot change the fleet or its own id (got '" + s + "')"});
      }
    }
  }
  return e;
}

std::vector<VehiclePlan> PlanFleet(const FleetBlock& fleet, std::int32_t first_id,
                                   const std::array<double, 3>& position) {
  std::vector<VehiclePlan> plan;
  const std::int32_t n = fleet.count;
  const std::int32_t columns =
      fleet.columns > 0 ? fleet.columns : static_cast<std::int32_t>(std::ceil(std::sqrt(static_cast<double>(n))));
  std::map<std::int32_t, std::size_t> own;
  for (std::size_t j = 0; j < fleet.vehicles.size(); ++j) own[fleet.vehicles[j].index] = j;
  plan.reserve(static_cast<std::size_t>(n));
  for (std::int32_t i = 0; i < n; ++i) {
    VehiclePlan v;
    v.index = i;
    v.id = first_id + i;
    // Grid: rows of `columns` along +y, each row behind the one before (along -x, the paper's
    // flight direction being +x); line: along +y. Vehicle 0 is the file's own start.
    if (fleet.pattern == FleetPattern::kGrid) {
      v.dx = -static_cast<double>(i / columns) * fleet.spacing_m;
      v.dy = static_cast<double>(i % columns) * fleet.spacing_m;
    } else {
      v.dy = static_cast<double>(i) * fleet.spacing_m;
    }
    v.overrides = {"fleet.count=1", "fleet.vehicles=[]"};
    if (i != 0) v.overrides.push_back("scenario.vehicle_id=" + std::to_string(v.id));
    if (v.dx != 0 || v.dy != 0) {
      v.overrides.push_back("initial.position=[" + Exact(position[0] + v.dx) + ", " + Exact(position[1] + v.dy) +
                            ", " + Exact(position[2]) + "]");
    }
    const auto it = own.find(i);
    if (it != own.end()) {
      const FleetVehicle& fv = fleet.vehicles[it->second];
      v.overrides.insert(v.overrides.end(), fv.set.begin(), fv.set.end());
      v.origin = "fleet.vehicles." + std::to_string(it->second);
    }
    plan.push_back(std::move(v));
  }
  return plan;
}

}  // namespace quadsmc::config
