#include "quadsmc/sim/lineup.hpp"

namespace quadsmc::sim {

ControllerLineup LineupOf(const config::Scenario& sc) {
  ControllerLineup l;
  for (const controller::VariantKind k : sc.HotVariants()) {
    l.variants.push_back(controller::VariantId(k));
    l.names.emplace_back(sc.NameOf(k));
  }
  for (const config::SwapAt& s : sc.SwapSchedule()) l.schedule.push_back({s.step, controller::VariantId(s.to)});
  return l;
}

plant::ArbiterConfig ArbiterConfigOf(const config::Scenario& sc) {
  const ControllerLineup l = LineupOf(sc);
  plant::ArbiterConfig c;
  c.priority = l.variants;
  c.schedule = l.schedule;
  c.failover_timeout_s = sc.dds.failover_timeout_s;
  return c;
}

}  // namespace quadsmc::sim
