#pragma once
/// quadsmc controller plugins: "bring your own controller" (docs/control-room.md, Controller plugins).
///
/// A plugin is a shared library with one C entry point,
///
///   extern "C" QUADSMC_PLUGIN_API const quadsmc_plugin_v1* quadsmc_plugin_entry(uint32_t host_abi_version);
///
/// returning a table of plain C function pointers (below), or NULL when it cannot serve that ABI
/// version. Nothing but C types crosses the boundary (no yaml-cpp, Eigen or std:: types), so a
/// plugin may be built by another compiler or another project: find_package(quadsmc) and link
/// quadsmc::plugin (this header only).
///
/// What the host (quadsmc sim / quadsmc-controller) does around a plugin law, exactly as for the
/// builtin variants pid and hover (controller/variants.hpp):
///  - it computes the paper's chained states x0, x1, x2, d2 and the feed-forward a_fwd and hands
///    them in with the measured plant state, the reference and the command applied at k-1;
///  - the law returns u0 (yaw rate relative to psi_dot*) and u1 (forward acceleration);
///  - the host adds the shared pitch loop R_theta and the altitude hold (tau1, tau3) and, on a
///    Level D plant, the yaw moment tau4 (unless the plugin sets the OWN_* flags and fills them);
///  - the host computes the telemetry's surfaces z1, s1, s2, alpha1 with the same phase rules
///    as pid/hover, so the monitor's metrics mean the same thing; the law may fill the
///    law-specific telemetry (u1_bar, u1_tilde, nu, sigma_max, delta1_hat, delta2_hat; 0 when
///    unknown — that is what the host pre-fills);
///  - bumpless transfer: before the plugin takes over at step k the host calls `align` (if not
///    NULL) so the law can shift its own integrator towards the applied command, then whatever
///    difference remains becomes the host's decaying transfer offset (variants.bumpless), as for
///    the builtin variants.
///
/// The law's state lives in a host-owned block of `state_bytes` bytes (<= QUADSMC_PLUGIN_MAX_
/// STATE_BYTES, aligned for any scalar type): the host copies it freely (a standby keeps its own
/// trajectory and an aligned copy), so it must be trivially copyable (no pointers into itself,
/// no heap). The instance (what `create` returns: the validated parameters) is read-only after
/// `create`: one instance may step several state blocks. Keep no global mutable state: `quadsmc
/// batch` runs one instance per run on several threads.
///
/// Refusals (the host never applies a refused command): `create` returning NULL (its reports
/// name the parameter keys), any function returning non-zero (the message in `err`), an escaping
/// C++ exception (caught by the host), a non-finite u0/u1 (or owned tau, or telemetry value).
/// A refusal at load time stops everything before anything runs (exit 2); in a step the run
/// stops with an error naming the plugin and the step (sim), or the controller process withholds
/// that step's command and exits with code 4, not restarted (launch: the plant fails over).
#include <stddef.h>
#include <stdint.h>

#define QUADSMC_PLUGIN_ABI_VERSION 1u
#define QUADSMC_PLUGIN_ENTRY_SYMBOL "quadsmc_plugin_entry"
/// The largest state block a plugin may ask for.
#define QUADSMC_PLUGIN_MAX_STATE_BYTES 256u
/// flags: the plugin computes tau1 (thrust) and tau3 (pitch moment) itself.
#define QUADSMC_PLUGIN_OWN_PITCH_ALTITUDE 0x1u
/// flags: the plugin computes tau4 (the Level D yaw moment) itself.
#define QUADSMC_PLUGIN_OWN_YAW_MOMENT 0x2u

/// Marks the entry point exported even when the plugin is built with hidden visibility.
#if defined(_WIN32)
#define QUADSMC_PLUGIN_API __declspec(dllexport)
#else
#define QUADSMC_PLUGIN_API __attribute__((visibility("default")))
#endif

#ifdef __cplusplus
extern "C" {
#endif

/// One parameter of the scenario's `params:` block, flattened: a nested key is "a.b", a list
/// element "a.0"; the value is the YAML scalar's text ("2.5", "true", "fast").
typedef struct quadsmc_plugin_param {
  const char* key;
  const char* value;
} quadsmc_plugin_param;

/// How `create` reports a problem with a parameter: key as in quadsmc_plugin_param ("" for the
/// block as a whole, e.g. a missing key), message in plain words. The host prints it as
/// FILE:LINE:COL: variants.plugins.I.params.KEY: MESSAGE (plugin NAME).
typedef void (*quadsmc_plugin_report_fn)(void* sink, const char* key, const char* message);

/// The run's constants a law may need.
typedef struct quadsmc_plugin_context {
  double dt_s;       // step h [s]
  double mass;       // the controllers' model of the vehicle [kg]
  double gravity;    // [m/s^2]
  double iy, iz;     // [kg m^2]
  double drag;       // plant linear drag D [1/s]
  int32_t level_d;   // 1: a Level D plant (tau4 drives the yaw rate)
  int32_t reserved;
} quadsmc_plugin_context;

/// Measured plant state (world frame W), as the builtin variants see it.
typedef struct quadsmc_plugin_plant_state {
  double x, y, z;        // [m]
  double vx, vy, vz;     // [m/s]
  double theta, theta_rate;  // pitch [rad], [rad/s]
  double psi, psi_rate;      // yaw (not wrapped) [rad], [rad/s]
} quadsmc_plugin_plant_state;

/// The guidance reference of the step.
typedef struct quadsmc_plugin_reference {
  double vx, vy;          // desired velocity [m/s]
  double ax, ay;          // desired acceleration [m/s^2]
  double psi, psi_rate, psi_accel;        // [rad], [rad/s], [rad/s^2]
  double theta, theta_rate, theta_accel;  // [rad], [rad/s], [rad/s^2]
} quadsmc_plugin_reference;

/// The paper's chained states (7a) in the desired-heading frame, computed by the host.
typedef struct quadsmc_plugin_chained {
  double x0;     // heading error psi - psi*, wrapped [rad]
  double x1;     // lateral velocity error [m/s]
  double x2;     // forward velocity error [m/s]
  double d2;     // cos-like gain of u1 in x2' (1 in the heading frame)
  double a_fwd;  // feed-forward: the reference acceleration along x2's direction / d2 [m/s^2]
} quadsmc_plugin_chained;

/// A command as the plant applies it.
typedef struct quadsmc_plugin_command {
  double yaw_rate;       // absolute yaw rate psi_dot [rad/s]
  double forward_accel;  // u1 [m/s^2]
  double tau1, tau3, tau4;  // [N], [N m], [N m]
} quadsmc_plugin_command;

/// Everything a step sees.
typedef struct quadsmc_plugin_input {
  int64_t tick;   // step k
  double t;       // simulated time of step k [s]
  double dt_s;    // step h [s]
  quadsmc_plugin_plant_state measured;
  quadsmc_plugin_reference reference;
  quadsmc_plugin_chained chained;
  int32_t has_applied;       // 1: `applied` is the command the plant applied at k-1
  int32_t applied_variant;   // its variant's wire id (-1 unknown)
  quadsmc_plugin_command applied;
} quadsmc_plugin_input;

/// What a step returns. The host pre-fills every field with 0.
typedef struct quadsmc_plugin_output {
  double u0;             // yaw rate relative to psi_dot* [rad/s]
  double u1;             // forward acceleration [m/s^2]
  double u0_dot_desired; // Level D: feed-forward of the yaw loop (0 if unknown) [rad/s^2]
  double tau1, tau3;     // only with QUADSMC_PLUGIN_OWN_PITCH_ALTITUDE
  double tau4;           // only with QUADSMC_PLUGIN_OWN_YAW_MOMENT
  // Telemetry the law may fill (0: unknown / not applicable).
  double u1_bar, u1_tilde, nu, sigma_max, delta1_hat, delta2_hat;
} quadsmc_plugin_output;

/// The table a plugin exports. Every function returns 0 on success; non-zero is a refusal with a
/// NUL-terminated message written into err (err_size bytes, at least 256).
typedef struct quadsmc_plugin_v1 {
  uint32_t abi_version;  // QUADSMC_PLUGIN_ABI_VERSION the plugin was built against
  uint32_t struct_size;  // sizeof(quadsmc_plugin_v1)
  const char* law;       // a short description of the law, for messages ("PD heading + speed")
  uint32_t state_bytes;  // size of the state block (0..QUADSMC_PLUGIN_MAX_STATE_BYTES)
  uint32_t flags;        // QUADSMC_PLUGIN_OWN_*
  /// Validates `params` and returns the instance, or NULL after report()ing every problem.
  void* (*create)(const quadsmc_plugin_param* params, size_t count,
                  const quadsmc_plugin_context* context, quadsmc_plugin_report_fn report,
                  void* sink);
  void (*destroy)(void* instance);
  /// The state at the first step the law sees (the host zeroes the block first).
  int (*init)(const void* instance, void* state, const quadsmc_plugin_input* first, char* err,
              size_t err_size);
  /// Step k: advances `state`, fills `out`.
  int (*step)(const void* instance, void* state, const quadsmc_plugin_input* in,
              quadsmc_plugin_output* out, char* err, size_t err_size);
  /// Optional (NULL: none). Before taking over at step k: shift the law's own state (an
  /// integrator) so that its u1/u0 at `at_k` come close to `at_k->applied` (the command applied
  /// at k-1). The host covers any remaining difference with its decaying transfer offsets.
  int (*align)(const void* instance, void* state, const quadsmc_plugin_input* at_k, char* err,
               size_t err_size);
} quadsmc_plugin_v1;

typedef const quadsmc_plugin_v1* (*quadsmc_plugin_entry_fn)(uint32_t host_abi_version);

#ifdef __cplusplus
}  // extern "C"

// ---------------------------------------------------------------------------------------------
// Optional C++ convenience for plugin authors (header-only, nothing of it crosses the boundary):
// derive from quadsmc::plugin::Law<State>, then QUADSMC_PLUGIN_EXPORT(MyLaw, "description").
// Exceptions thrown by the law are turned into refusals with their what() as the message.
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace quadsmc::plugin {

/// The parameters of `create`, with typed getters that record what is wrong.
class Params {
 public:
  Params(const quadsmc_plugin_param* p, size_t n, quadsmc_plugin_report_fn report, void* sink)
      : report_(report), sink_(sink) {
    for (size_t i = 0; i < n; ++i) entries_.emplace_back(p[i].key, p[i].value);
    used_.assign(entries_.size(), false);
  }
  /// A required number; reports "missing key" or "expected a number".
  double Number(const char* key) {
    const std::string* v = Find(key);
    if (v == nullptr) {
      Report(key, "missing key");
      return 0.0;
    }
    char* end = nullptr;
    const double x = std::strtod(v->c_str(), &end);
    if (v->empty() || *end != '\0' || !(x == x) || x > 1.7e308 || x < -1.7e308) {
      Report(key, "expected a finite number (got '" + *v + "')");
      return 0.0;
    }
    return x;
  }
  /// A number with a default when the key is absent.
  double Number(const char* key, double fallback) { return Find(key) ? Number(key) : fallback; }
  /// Reports `message` at `key` unless `ok` (or `key` has been reported already: missing, not
  /// a number).
  void Require(bool ok, const char* key, const std::string& message) {
    if (!ok && !Reported(key)) Report(key, message);
  }
  void Report(const char* key, const std::string& message) {
    ok_ = false;
    reported_.emplace_back(key);
    report_(sink_, key, message.c_str());
  }
  [[nodiscard]] bool Reported(const char* key) const {
    for (const std::string& k : reported_) {
      if (k == key) return true;
    }
    return false;
  }
  /// Every key no getter asked for is reported as unknown (strict, like the scenario's blocks).
  bool Finish() {
    for (size_t i = 0; i < entries_.size(); ++i) {
      if (!used_[i]) Report(entries_[i].first.c_str(), "unknown key");
    }
    return ok_;
  }

 private:
  const std::string* Find(const char* key) {
    for (size_t i = 0; i < entries_.size(); ++i) {
      if (entries_[i].first == key) {
        used_[i] = true;
        return &entries_[i].second;
      }
    }
    return nullptr;
  }
  std::vector<std::pair<std::string, std::string>> entries_;
  std::vector<bool> used_;
  std::vector<std::string> reported_;
  quadsmc_plugin_report_fn report_;
  void* sink_;
  bool ok_{true};
};

namespace detail {
inline int Fail(char* err, size_t n, const char* what) {
  if (err != nullptr && n > 0) {
    std::strncpy(err, what, n - 1);
    err[n - 1] = '\0';
  }
  return 1;
}
template <class F>
int Guard(char* err, size_t n, F&& f) {
  try {
    f();
    return 0;
  } catch (const std::exception& e) {
    return Fail(err, n, e.what());
  } catch (...) {
    return Fail(err, n, "unknown exception");
  }
}
}  // namespace detail

}  // namespace quadsmc::plugin

/// Exports `LawT` as the plugin of this library. LawT needs:
///   using State = ...;  (trivially copyable, sizeof <= QUADSMC_PLUGIN_MAX_STATE_BYTES)
///   explicit LawT(quadsmc::plugin::Params& p, const quadsmc_plugin_context& c);  (reads and
///     validates its parameters with p; the host calls p.Finish() after it)
///   void Init(State* s, const quadsmc_plugin_input& first) const;
///   void Step(State* s, const quadsmc_plugin_input& in, quadsmc_plugin_output* out) const;
///   void Align(State* s, const quadsmc_plugin_input& at_k) const;  (may do nothing)
/// Throwing from any of them is a refusal with the exception's message.
#define QUADSMC_PLUGIN_EXPORT(LawT, DESCRIPTION)                                                   \
  static_assert(std::is_trivially_copyable<LawT::State>::value, "State must be trivially copyable"); \
  static_assert(sizeof(LawT::State) <= QUADSMC_PLUGIN_MAX_STATE_BYTES, "State too large");         \
  extern "C" QUADSMC_PLUGIN_API const quadsmc_plugin_v1* quadsmc_plugin_entry(                     \
      uint32_t host_abi_version) {                                                                 \
    static const quadsmc_plugin_v1 table = {                                                       \
        QUADSMC_PLUGIN_ABI_VERSION,                                                                \
        sizeof(quadsmc_plugin_v1),                                                                 \
        DESCRIPTION,                                                                               \
        sizeof(LawT::State),                                                                       \
        0u,                                                                                        \
        [](const quadsmc_plugin_param* p, size_t n, const quadsmc_plugin_context* c,              \
           quadsmc_plugin_report_fn report, void* sink) -> void* {                                 \
          try {                                                                                    \
            quadsmc::plugin::Params params(p, n, report, sink);                                    \
            LawT* law = new LawT(params, *c);                                                      \
            if (!params.Finish()) {                                                                \
              delete law;                                                                          \
              return nullptr;                                                                      \
            }                                                                                      \
            return law;                                                                            \
          } catch (const std::exception& e) {                                                      \
            report(sink, "", e.what());                                                            \
            return nullptr;                                                                        \
          }                                                                                        \
        },                                                                                         \
        [](void* instance) { delete static_cast<LawT*>(instance); },                               \
        [](const void* i, void* s, const quadsmc_plugin_input* in, char* err, size_t n) {          \
          return quadsmc::plugin::detail::Guard(err, n, [&] {                                      \
            static_cast<const LawT*>(i)->Init(static_cast<LawT::State*>(s), *in);                  \
          });                                                                                      \
        },                                                                                         \
        [](const void* i, void* s, const quadsmc_plugin_input* in, quadsmc_plugin_output* out,     \
           char* err, size_t n) {                                                                  \
          return quadsmc::plugin::detail::Guard(err, n, [&] {                                      \
            static_cast<const LawT*>(i)->Step(static_cast<LawT::State*>(s), *in, out);             \
          });                                                                                      \
        },                                                                                         \
        [](const void* i, void* s, const quadsmc_plugin_input* in, char* err, size_t n) {          \
          return quadsmc::plugin::detail::Guard(err, n, [&] {                                      \
            static_cast<const LawT*>(i)->Align(static_cast<LawT::State*>(s), *in);                 \
          });                                                                                      \
        }};                                                                                        \
    return host_abi_version == QUADSMC_PLUGIN_ABI_VERSION ? &table : nullptr;                      \
  }
#endif  // __cplusplus
