#include "plugin_law.hpp"

#include <cmath>
#include <cstring>

namespace quadsmc::controller {
namespace {

constexpr std::size_t kErrSize = 512;

struct Reports {
  std::vector<FieldError> errors;
};

void Collect(void* sink, const char* key, const char* message) {
  auto* r = static_cast<Reports*>(sink);
  const std::string k = key != nullptr ? key : "";
  r->errors.push_back({k.empty() ? "params" : "params." + k,
                       message != nullptr ? message : "refused (no message)"});
}

/// Creates an instance, or returns null with the reports (an exception is one report).
void* Create(const PluginSpec& spec, const VehicleConstants& vehicle, Reports* reports) {
  const quadsmc_plugin_v1* api = spec.loaded->api;
  std::vector<quadsmc_plugin_param> params;
  params.reserve(spec.params.entries.size());
  for (const auto& [k, v] : spec.params.entries) params.push_back({k.c_str(), v.c_str()});
  quadsmc_plugin_context ctx{};
  ctx.dt_s = spec.dt_s;
  ctx.mass = vehicle.mass;
  ctx.gravity = vehicle.gravity;
  ctx.iy = vehicle.iy;
  ctx.iz = vehicle.iz;
  ctx.drag = vehicle.drag;
  ctx.level_d = vehicle.yaw_through_tau4 ? 1 : 0;
  void* instance = nullptr;
  try {
    instance = api->create(params.data(), params.size(), &ctx, &Collect, reports);
  } catch (const std::exception& e) {
    reports->errors.push_back({"params", std::string("create() threw: ") + e.what()});
    return nullptr;
  } catch (...) {
    reports->errors.push_back({"params", "create() threw an unknown exception"});
    return nullptr;
  }
  if (instance == nullptr && reports->errors.empty()) {
    reports->errors.push_back({"params", "create() refused the parameters (no reason given)"});
  }
  if (instance != nullptr && !reports->errors.empty()) {  // reported yet created: refused
    try {
      api->destroy(instance);
    } catch (...) {
    }
    instance = nullptr;
  }
  return instance;
}

std::string Suffix(const PluginSpec& spec) {
  return " (plugin " + spec.name + ", " + (spec.loaded ? spec.loaded->path : spec.library) + ")";
}

}  // namespace

std::vector<FieldError> PluginLaw::Probe(const PluginSpec& spec, int /*index*/,
                                         const VehicleConstants& vehicle) {
  if (!spec.loaded || spec.loaded->api == nullptr) {
    return {{"library", "not loaded" + Suffix(spec)}};
  }
  Reports r;
  void* instance = Create(spec, vehicle, &r);
  if (instance != nullptr) {
    try {
      spec.loaded->api->destroy(instance);
    } catch (...) {
    }
  }
  for (FieldError& e : r.errors) e.message += Suffix(spec);
  return r.errors;
}

std::vector<FieldError> ProbePlugin(const PluginSpec& spec, int index,
                                    const VehicleConstants& vehicle) {
  return PluginLaw::Probe(spec, index, vehicle);
}

PluginLaw::PluginLaw(const PluginSpec& spec, int index, const VehicleConstants& vehicle)
    : lib_(spec.loaded), name_(spec.name), index_(index) {
  const std::string at = "variants.plugins." + std::to_string(index);
  if (!lib_ || lib_->api == nullptr) {
    throw ConfigError(at + ".library: plugin " + spec.name + " is not loaded\n");
  }
  api_ = lib_->api;
  Reports r;
  instance_ = Create(spec, vehicle, &r);
  if (instance_ == nullptr) {
    std::string all;
    for (const FieldError& e : r.errors) all += at + "." + e.path + ": " + e.message + Suffix(spec) + "\n";
    throw ConfigError(all);
  }
}

PluginLaw::~PluginLaw() {
  if (instance_ != nullptr) {
    try {
      api_->destroy(instance_);
    } catch (...) {
    }
  }
}

std::string PluginLaw::Who() const {
  return "plugin " + name_ + " (variants.plugins." + std::to_string(index_) + ", " + lib_->path + ")";
}

namespace {
/// "step 500", "init at step 0", "align at step 10000".
std::string At(const char* what, std::int64_t tick) {
  return std::string(what) == "step" ? "step " + std::to_string(tick)
                                     : std::string(what) + " at step " + std::to_string(tick);
}

template <class F>
void Call(const PluginLaw& law, const char* what, std::int64_t tick, F&& f) {
  char err[kErrSize];
  err[0] = '\0';
  int rc = 0;
  try {
    rc = f(err, sizeof err);
  } catch (const std::exception& e) {
    throw PluginError(law.Who() + ": " + At(what, tick) +
                      " threw: " + e.what());
  } catch (...) {
    throw PluginError(law.Who() + ": " + At(what, tick) +
                      " threw an unknown exception");
  }
  if (rc != 0) {
    err[sizeof err - 1] = '\0';
    throw PluginError(law.Who() + ": " + At(what, tick) +
                      " refused: " + (err[0] != '\0' ? err : "(no message)"));
  }
}
}  // namespace

void PluginLaw::Init(PluginState* st, const quadsmc_plugin_input& first) const {
  st->bytes.fill(0);
  Call(*this, "init", first.tick, [&](char* err, std::size_t n) {
    return api_->init(instance_, st->bytes.data(), &first, err, n);
  });
}

void PluginLaw::Step(PluginState* st, const quadsmc_plugin_input& in,
                     quadsmc_plugin_output* out) const {
  *out = quadsmc_plugin_output{};
  Call(*this, "step", in.tick, [&](char* err, std::size_t n) {
    return api_->step(instance_, st->bytes.data(), &in, out, err, n);
  });
  const double values[] = {out->u0, out->u1, out->u0_dot_desired, out->u1_bar, out->u1_tilde,
                           out->nu, out->sigma_max, out->delta1_hat, out->delta2_hat};
  const char* names[] = {"u0", "u1", "u0_dot_desired", "u1_bar", "u1_tilde", "nu", "sigma_max",
                         "delta1_hat", "delta2_hat"};
  for (std::size_t i = 0; i < sizeof values / sizeof values[0]; ++i) {
    if (!std::isfinite(values[i])) {
      throw PluginError(Who() + ": step " + std::to_string(in.tick) + " returned a non-finite " +
                        names[i] + " (" + std::to_string(values[i]) + "): its command is not applied");
    }
  }
  const bool own_pa = (api_->flags & QUADSMC_PLUGIN_OWN_PITCH_ALTITUDE) != 0;
  const bool own_yaw = (api_->flags & QUADSMC_PLUGIN_OWN_YAW_MOMENT) != 0;
  if ((own_pa && !(std::isfinite(out->tau1) && std::isfinite(out->tau3))) ||
      (own_yaw && !std::isfinite(out->tau4))) {
    throw PluginError(Who() + ": step " + std::to_string(in.tick) +
                      " returned a non-finite tau1/tau3/tau4: its command is not applied");
  }
}

void PluginLaw::Align(PluginState* st, const quadsmc_plugin_input& at_k) const {
  if (api_->align == nullptr) return;
  Call(*this, "align", at_k.tick, [&](char* err, std::size_t n) {
    return api_->align(instance_, st->bytes.data(), &at_k, err, n);
  });
}

}  // namespace quadsmc::controller
