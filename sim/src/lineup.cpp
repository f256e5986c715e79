#include "quadsmc/sim/lineup.hpp"

#include <algorithm>

namespace quadsmc::sim {

ControllerLineup LineupOf(const config::Scenario& sc) {
  ControllerLineup l;
  for (const controller::VariantKind k : sc.HotVariants()) {
    l.variants.push_back(controller::VariantId(k));
    l.names.emplace_back(sc.NameOf(k));
  }
  for (const config::SwapAt& s : sc.SwapSchedule()) l.schedule.push_back({s.step, controller::VariantId(s.to)});
  for (const controller::VariantKind k : controller::kAllVariants) {
    const std::int32_t id = controller::VariantId(k);
    if (std::find(l.variants.begin(), l.variants.end(), id) != l.variants.end()) continue;
    l.joinable.push_back(id);
    l.joinable_names.emplace_back(controller::VariantName(k));
  }
  // Plugins (variants.plugins) not in the lineup: `quadsmc start NAME` starts them.
  for (const controller::PluginSpec& p : sc.variants.params.plugins) {
    const auto k = sc.KindOf(p.name);
    if (!k || std::find(l.variants.begin(), l.variants.end(), controller::VariantId(*k)) != l.variants.end()) continue;
    l.joinable.push_back(controller::VariantId(*k));
    l.joinable_names.push_back(p.name);
  }
  // External variants (variants.external): after the builtins, by index.
  for (const std::string& name : sc.variants.external) {
    l.joinable.push_back(sc.ExternalVariantId(name));
    l.joinable_names.push_back(name);
  }
  return l;
}

std::vector<std::int32_t> ControllerLineup::known() const {
  std::vector<std::int32_t> all = variants;
  all.insert(all.end(), joinable.begin(), joinable.end());
  return all;
}

std::int32_t VariantIdOf(const config::Scenario& sc, const std::string& name) {
  const auto k = sc.KindOf(name);  // a builtin or a plugin
  return k ? controller::VariantId(*k) : sc.ExternalVariantId(name);
}

bool IsExternalVariant(const config::Scenario& sc, std::int32_t id) {
  return sc.ExternalVariantName(id) != nullptr;
}

std::string VariantNamesOf(const config::Scenario& sc) {
  std::string s = sc.VariantNames();  // builtins and plugins
  for (const std::string& name : sc.variants.external) s += ", " + name + " (external)";
  return s;
}

plant::ArbiterConfig ArbiterConfigOf(const config::Scenario& sc) {
  const ControllerLineup l = LineupOf(sc);
  plant::ArbiterConfig c;
  c.priority = l.variants;
  c.schedule = l.schedule;
  c.joinable = l.joinable;
  c.failover_timeout_s = sc.dds.failover_timeout_s;
  return c;
}

}  // namespace quadsmc::sim
