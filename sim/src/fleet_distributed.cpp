#include "quadsmc/sim/fleet.hpp"

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/sim/lineup.hpp"

namespace quadsmc::sim {

DistributedFleet LoadDistributedFleet(const config::Scenario& base, const std::vector<std::string>& sets,
                                      std::int32_t shards) {
  const config::ParsedScenario parsed = config::ParseScenario(base.source);
  DistributedFleet f;
  f.vehicles = LoadFleet(parsed, sets, base);
  std::string errors;
  const config::Scenario& first = f.vehicles.front().scenario;
  if (!base.security.dir.empty()) {
    errors += base.source + ": security.dir: a distributed fleet does not run secured yet (docs/fleet.md)\n";
  }
  if (!base.hosts.empty()) {
    errors += base.source + ": hosts: a distributed fleet runs on one host yet (docs/fleet.md)\n";
  }
  for (const FleetVehicleRun& v : f.vehicles) {
    const config::Scenario& s = v.scenario;
    std::string who = "fleet vehicle " + std::to_string(v.plan.index) + " (id " + std::to_string(v.plan.id) + ")";
    auto refuse = [&](const std::string& key, const std::string& why) {
      errors += who + ": " + key + ": " + why + " (docs/fleet.md, distributed)\n";
    };
    if (!s.events.empty()) refuse("events", "a distributed fleet runs no events yet (quadsmc sim runs them)");
    if (!s.variants.schedule.empty()) refuse("variants.schedule", "a distributed fleet runs no swap schedule yet");
    if (!s.variants.external.empty()) refuse("variants.external", "a distributed fleet runs no external variant");
    if (controller::IsPlugin(s.variants.initial)) refuse("variants.initial", "a distributed fleet runs builtin variants only");
    if (s.guidance.law == guidance::GuidanceLaw::kFollow) {
      refuse("guidance.law", "follow: a coupled fleet runs in process only yet (quadsmc sim)");
    } else if (guidance::Guidance(s.guidance, s.plant.drag).FeedsBackPosition()) {
      refuse("guidance.position_gain", "position feedback: a distributed fleet publishes guidance ahead, without it");
    }
    if (s.last_tick() != first.last_tick() || s.scenario.tick_ns != first.scenario.tick_ns ||
        s.scenario.mode != first.scenario.mode || s.scenario.speed_factor != first.scenario.speed_factor ||
        s.dds.window != first.dds.window) {
      refuse("scenario", "every vehicle of a distributed fleet has the first one's duration, step, mode, speed and dds.window");
    }
    f.lineups.push_back(LineupOf(s).variants);
    if (f.lineups.back().size() != f.lineups.front().size()) {
      refuse("variants.standbys", "every vehicle of a distributed fleet has as many standbys as the first (" +
                                      std::to_string(f.lineups.front().size() - 1) + ")");
    }
    if (f.index_of.count(v.plan.id) != 0) refuse("scenario.vehicle_id", "two vehicles have id " + std::to_string(v.plan.id));
    f.index_of[v.plan.id] = f.vehicles.size() > 0 ? static_cast<std::size_t>(&v - f.vehicles.data()) : 0;
  }
  if (shards < 1 || static_cast<std::size_t>(shards) > f.vehicles.size()) {
    errors += base.source + ": --shards " + std::to_string(shards) + ": must be in [1, " +
              std::to_string(f.vehicles.size()) + "] (the fleet's vehicles)\n";
  }
  if (!errors.empty()) throw ConfigError(errors);
  return f;
}

std::pair<std::size_t, std::size_t> ShardRange(std::size_t vehicles, std::int32_t shard, std::int32_t shards) {
  const auto s = static_cast<std::size_t>(shard);
  const auto n = static_cast<std::size_t>(shards);
  return {vehicles * s / n, vehicles * (s + 1) / n};
}

}  // namespace quadsmc::sim
