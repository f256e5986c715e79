#include "quadsmc/config/scenario.hpp"

#include <algorithm>
#include <map>
#include <optional>

namespace quadsmc::config {
namespace {

/// Every hot variant placed on exactly one host, and nothing else (a multi-host run).
std::vector<FieldError> ValidatePlacement(const Scenario& s) {
  std::vector<FieldError> e;
  if (s.hosts.empty()) return e;  // the deployment's own check: placement must be empty

  const std::vector<controller::VariantKind> hot = s.HotVariants();
  std::map<controller::VariantKind, std::string> placed;
  for (std::size_t i = 0; i < s.placement.controllers.size(); ++i) {
    const ControllerPlacement& c = s.placement.controllers[i];
    const std::string path = "placement.controllers." + std::to_string(i) + ".variant";
    const std::optional<controller::VariantKind> k = s.KindOf(c.variant);
    if (!k) {
      e.push_back({path, "must be one of " + s.VariantNames() + " (got '" +
                             c.variant + "')"});
    } else if (std::find(hot.begin(), hot.end(), *k) == hot.end()) {
      e.push_back({path, c.variant +
                             " is not hot (variants.initial, variants.standbys or "
                             "variants.schedule): nothing would run it"});
    } else if (placed.count(*k) != 0) {
      e.push_back({path, c.variant + " is already placed (" + placed[*k] + ")"});
    } else {
      placed[*k] = "placement.controllers." + std::to_string(i);
    }
  }
  for (const controller::VariantKind k : hot) {
    if (placed.count(k) == 0) {
      e.push_back({"placement.controllers",
                   "hot variant " + s.NameOf(k) +
                       " has no host: add {variant: " + s.NameOf(k) +
                       ", host: NAME}"});
    }
  }
  return e;
}

}  // namespace

namespace {
Scenario LoadFrom(config::Document doc, const std::vector<std::string>& overrides,
                  const ParsedFile* parsed) {
  const std::string path = doc.path();
  Scenario s;
  s.source = path;
  ReadSimBlocks(&doc, &s);
  ReadDeploymentBlocks(&doc, &s);
  doc.Read("fleet", s.fleet);
  doc.RejectUnreadBlocks();  // the whole file: a block nobody reads is a typo
  doc.ThrowIfErrors();
  doc.Check(ValidateSim(s));
  doc.Check(ValidateDeployment(s));
  doc.Check(ValidatePlacement(s));
  std::vector<FieldError> fleet;
  AppendPrefixed(&fleet, "fleet", s.fleet.Validate());
  doc.Check(fleet);
  doc.ThrowIfErrors();
  LoadPlugins(&doc, &s);  // opens each plugin and has it validate its params
  doc.ThrowIfErrors();
  FinishSim(&s);
  ExpandParamEvents(path, overrides, &doc, &s, parsed);
  doc.ThrowIfErrors();
  s.effective_yaml = doc.EffectiveYaml();
  s.config_hash = config::Document::HashOf(s.effective_yaml);
  return s;
}
}  // namespace

Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  return LoadFrom(config::Document::Load(path, overrides), overrides, nullptr);
}

Scenario LoadScenarioReusingParse(const ParsedScenario& parsed,
                                  const std::vector<std::string>& overrides) {
  return LoadFrom(config::Document::Load(parsed, overrides), overrides, &parsed);
}

}  // namespace quadsmc::config
