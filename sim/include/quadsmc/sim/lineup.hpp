#pragma once
/// The controllers of a run: which variants run (the initial one first, then the standbys in
/// failover priority order) and the scheduled swaps, as variant ids and steps.
#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/plant/arbiter.hpp"

namespace quadsmc::sim {

struct ControllerLineup {
  std::vector<std::int32_t> variants;      // ids; [0] is active at t0
  std::vector<std::string> names;          // the same, by name
  std::vector<std::pair<Tick, std::int32_t>> schedule;
  /// The variants not started with the run that may join it (on demand: `quadsmc start`, a
  /// start event, an external controller), by id and name: every other variant the scenario
  /// knows, in id order.
  std::vector<std::int32_t> joinable;
  std::vector<std::string> joinable_names;
  /// variants then joinable: every variant whose commands the plant accepts.
  [[nodiscard]] std::vector<std::int32_t> known() const;
};

ControllerLineup LineupOf(const config::Scenario& sc);
/// The wire id of the variant named `name` in scenario `sc` (a builtin variant, or one of
/// variants.external: 200 + its index), or -1.
std::int32_t VariantIdOf(const config::Scenario& sc, const std::string& name);
/// Whether `id` is one of sc's external variants (variants.external: its process is not ours).
bool IsExternalVariant(const config::Scenario& sc, std::int32_t id);
/// "amsmc-ssosm, amsmc-fosm, ..." (every variant `sc` knows, for error messages).
std::string VariantNamesOf(const config::Scenario& sc);
plant::ArbiterConfig ArbiterConfigOf(const config::Scenario& sc);

}  // namespace quadsmc::sim
