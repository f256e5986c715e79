#pragma once
// Internal to controller/: the host side of a plugin's C table (quadsmc/plugin/plugin.hpp). One
// instance per VariantController (its validated parameters); every call is checked, an escaping
// exception caught, and a refusal thrown as PluginError (or ConfigError from Create) naming the
// plugin.
#include <memory>
#include <string>
#include <vector>

#include "quadsmc/controller/variants.hpp"

namespace quadsmc::controller {

class PluginLaw {
 public:
  /// Creates the instance of variants.plugins[index]. Throws ConfigError listing what the plugin
  /// reported (paths "variants.plugins.I.params.KEY").
  PluginLaw(const PluginSpec& spec, int index, const VehicleConstants& vehicle);
  ~PluginLaw();
  PluginLaw(const PluginLaw&) = delete;
  PluginLaw& operator=(const PluginLaw&) = delete;

  /// The problems create() reported (paths relative to the spec: "params.KEY"), or none.
  static std::vector<FieldError> Probe(const PluginSpec& spec, int index,
                                       const VehicleConstants& vehicle);

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] std::uint32_t flags() const { return api_->flags; }
  [[nodiscard]] bool has_align() const { return api_->align != nullptr; }
  void Init(PluginState* st, const quadsmc_plugin_input& first) const;
  void Step(PluginState* st, const quadsmc_plugin_input& in, quadsmc_plugin_output* out) const;
  void Align(PluginState* st, const quadsmc_plugin_input& at_k) const;
  /// "plugin NAME (variants.plugins.I, FILE)".
  [[nodiscard]] std::string Who() const;

 private:
  std::shared_ptr<const PluginLibrary> lib_;
  const quadsmc_plugin_v1* api_{nullptr};
  void* instance_{nullptr};
  std::string name_;
  int index_{0};
};

}  // namespace quadsmc::controller
