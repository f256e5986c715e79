#pragma once
/// Controller variants selectable by name, swappable live (issue "Swapping controller variants
/// live"). Every variant maps the same `AmsmcInput` to the same `AmsmcOutput` shape (Command +
/// SlidingTelemetry) and shares the pitch loop R_theta, the altitude hold and the Level D yaw-rate
/// loop (amsmc.hpp). Every variant computes and logs the paper's chained states and surfaces
/// x0, x1, x2, z1, s1, s2 (13), with the same phase rules, so the monitor's metrics keep their
/// meaning whichever variant is active. Units SI; u0 is the yaw rate relative to psi_dot* [rad/s],
/// u1 the forward acceleration [m/s^2].
///
///  id name         law
///  0  amsmc-ssosm  the paper's law (AmsmcController unchanged, bit for bit)
///  1  amsmc-fosm   same surfaces and u1_bar;  u1 = u1_bar - (K / d2) sat(s2 / phi)
///  2  amsmc-sta    same surfaces and u1_bar;  u1 = u1_bar + (-k_a |s2|^(1/2) sign(s2) + v) / d2,
///                  v' = -k_b sign(s2)  (super-twisting)
///  3  pid          classical baseline:
///                    u0 = -(kp_psi x0 + kd_psi x0_dot) - k_lat x1 x2      (|u0| <= yaw_rate_limit)
///                    u1 = a*_fwd + (-kp_v x2 + I) / d2,  I' = -ki_v x2    (|u1| <= accel_limit)
///                  x0_dot is a filtered backward difference; I is clamped to integral_limit and
///                  frozen while u1 saturates in the direction I would push it (anti-windup). The
///                  lateral term makes V = x1^2/2 non-increasing (x1' = u0 x2 in the scenario).
///  4  hover        safe fallback, no sliding mode:  u0 = -k_h x0 (|u0| <= yaw_rate_limit),
///                  u1 = sat(-k_v x2 / d2, accel_limit)
///
/// Telemetry of the baselines: u1_bar = the proportional part (pid) or the whole law (hover),
/// u1_tilde = the integral part I/d2 (pid) or 0, nu = its rate, sigma_max = delta hats = 0; their
/// surfaces use alpha1 = k1 s1 / k0 (no estimate of Delta1). In every variant telemetry u1 and u0
/// equal what the command applies (transfer offsets included).
///
/// Bumpless transfer. Standbys run `Step` on every input, exactly like the active variant, so
/// their surfaces, adaptive weights, phases and pitch-loop state track the plant. Before a variant
/// takes over at step k, `AlignTo(input_k, command_applied_at_k-1)` sets its internal state so the
/// command it computes at step k equals the one applied at k-1:
///   amsmc-ssosm: u1_tilde := u1_prev - u1_bar_k and the extremum detector restarts at s2_k
///                (sigma_M := s2_k);  amsmc-sta: v shifted by d2 (u1_prev - u1_k);
///   pid: the integrator I shifted by d2 (u1_prev - u1_k) (within integral_limit);
///   amsmc-fosm, hover (no integrator), and whatever an integrator could not absorb: a transfer
///   offset on u1 that decays as exp(-t / offset_tau_s).
/// The yaw rate of every variant gets such a decaying offset (it is 0 between the AMSMC variants,
/// whose u0 = -k0 x0 coincide). Offsets are added after the laws' own limits.
///
/// `VariantBank` runs a hot set (the active variant and its standbys) on the same input, applies
/// the active one and performs take-overs at a definite step. Pure library: std + Eigen +
/// quadsmc::types; `Step` and `AlignTo` neither allocate nor throw (a plugin variant's throw
/// PluginError when the plugin refuses: they call into its C table, quadsmc/plugin/plugin.hpp).
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "quadsmc/config.hpp"
#include "quadsmc/controller/amsmc.hpp"
#include "quadsmc/plugin/plugin.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::controller {

enum class VariantKind : std::int32_t {
  kAmsmcSsosm = 0,
  kAmsmcFosm = 1,
  kAmsmcSta = 2,
  kPid = 3,
  kHover = 4,
};
constexpr int kVariantCount = 5;
constexpr std::array<VariantKind, kVariantCount> kAllVariants{
    {VariantKind::kAmsmcSsosm, VariantKind::kAmsmcFosm, VariantKind::kAmsmcSta, VariantKind::kPid,
     VariantKind::kHover}};

/// Controller plugins (docs/control-room.md, Controller plugins): the scenario's variants.plugins[i] has
/// wire id kPluginIdBase + i, and VariantKind{kPluginIdBase + i} denotes it. Their names are the
/// scenario's (config::SimConfig::NameOf / KindOf); the builtin ids 0..4 never change.
constexpr std::int32_t kPluginIdBase = 100;
constexpr int kMaxPlugins = 100;  // ids 100..199
[[nodiscard]] constexpr bool IsPlugin(VariantKind kind) {
  return static_cast<std::int32_t>(kind) >= kPluginIdBase &&
         static_cast<std::int32_t>(kind) < kPluginIdBase + kMaxPlugins;
}
[[nodiscard]] constexpr VariantKind PluginKind(int index) {
  return static_cast<VariantKind>(kPluginIdBase + index);
}
[[nodiscard]] constexpr int PluginIndex(VariantKind kind) {
  return static_cast<int>(static_cast<std::int32_t>(kind) - kPluginIdBase);
}

/// "amsmc-ssosm", "amsmc-fosm", "amsmc-sta", "pid", "hover"; "plugin" for a plugin kind (its
/// name is the scenario's: config::SimConfig::NameOf).
[[nodiscard]] const char* VariantName(VariantKind kind);
/// The kind named `name` (exact spelling), or nullopt.
[[nodiscard]] std::optional<VariantKind> ParseVariant(std::string_view name);
/// Stable small integer for the wire and the telemetry `variant` column (0..4, table above).
[[nodiscard]] constexpr std::int32_t VariantId(VariantKind kind) {
  return static_cast<std::int32_t>(kind);
}
/// The kind with wire id `id` (a builtin, or a plugin id 100..199), or nullopt.
[[nodiscard]] std::optional<VariantKind> VariantFromId(std::int32_t id);
/// "amsmc-ssosm, amsmc-fosm, amsmc-sta, pid, hover" (for error messages).
[[nodiscard]] std::string VariantNameList();

struct FosmParams {
  double gain{0.5};              // K [m/s^2], >= 0
  double boundary_layer{2.0e-3}; // phi [m/s], > 0
  template <class A>
  void Visit(A& a) {
    a("gain", gain);
    a("boundary_layer", boundary_layer);
  }
};

struct StaParams {
  double k_a{3.3541019662496847};  // [m^(1/2) s^(-3/2)], >= 0
  double k_b{5.5};                 // [m/s^3], >= 0
  template <class A>
  void Visit(A& a) {
    a("k_a", k_a);
    a("k_b", k_b);
  }
};

struct PidParams {
  double heading_kp{5.0};         // kp_psi [1/s], > 0
  double heading_kd{0.02};        // kd_psi [-] (s * 1/s), >= 0
  double derivative_tau_s{0.01};  // first-order filter on x0_dot [s], > 0
  double lateral_gain{1.0};       // k_lat [s/m^2], >= 0
  double yaw_rate_limit{10.0};    // |u0| [rad/s], > 0
  double speed_kp{20.0};          // kp_v [1/s], > 0
  double speed_ki{100.0};         // ki_v [1/s^2], >= 0
  double integral_limit{5.0};     // |I| [m/s^2], >= 0
  double accel_limit{50.0};       // |u1| [m/s^2], > 0
  template <class A>
  void Visit(A& a) {
    a("heading_kp", heading_kp);
    a("heading_kd", heading_kd);
    a("derivative_tau_s", derivative_tau_s);
    a("lateral_gain", lateral_gain);
    a("yaw_rate_limit", yaw_rate_limit);
    a("speed_kp", speed_kp);
    a("speed_ki", speed_ki);
    a("integral_limit", integral_limit);
    a("accel_limit", accel_limit);
  }
};

struct HoverParams {
  double heading_gain{2.0};     // k_h [1/s], > 0
  double yaw_rate_limit{1.0};   // |u0| [rad/s], > 0
  double speed_gain{25.0};      // k_v [1/s], > 0
  double accel_limit{2.0};      // a_max [m/s^2], > 0
  template <class A>
  void Visit(A& a) {
    a("heading_gain", heading_gain);
    a("yaw_rate_limit", yaw_rate_limit);
    a("speed_gain", speed_gain);
    a("accel_limit", accel_limit);
  }
};

struct BumplessParams {
  bool enabled{true};        // AlignTo the previous command at every take-over
  double offset_tau_s{0.5};  // decay time of the transfer offsets [s], > 0
  template <class A>
  void Visit(A& a) {
    a("enabled", enabled);
    a("offset_tau_s", offset_tau_s);
  }
};

/// A loaded plugin library (kept open while any copy of this lives): the checked table of its
/// entry point. Filled by the scenario loader (plugin/loader.hpp), never read from YAML.
struct PluginLibrary {
  const quadsmc_plugin_v1* api{nullptr};
  std::shared_ptr<void> handle;  // the dlopen handle (dlclose on the last release)
  std::string path;              // the file opened
};

/// One entry of variants.plugins: {name, library, params}.
struct PluginSpec {
  std::string name;     // the variant name it is used by (standbys, schedule, swap, --variant)
  std::string library;  // relative to the scenario file's folder, or a bare name (searched)
  FlatParams params;    // validated by the plugin's create()
  // Filled by the loader:
  std::shared_ptr<const PluginLibrary> loaded;
  double dt_s{0};       // the run's step, for the plugin's context
  template <class A>
  void Visit(A& a) {
    a("name", name);
    a("library", library);
    a("params", params);
  }
};

/// A plugin refused a step (an error code, an exception, a non-finite value): its command is
/// never applied. what() names the plugin and the step.
class PluginError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class PluginLaw;  // controller/src/plugin_law.hpp: the host side of the C table

/// Creates and destroys one instance of plugin `index` with its params: the problems it reports,
/// paths "params.KEY" (empty: none). Used by the loader to validate at load time.
[[nodiscard]] std::vector<FieldError> ProbePlugin(const PluginSpec& spec, int index,
                                                  const VehicleConstants& vehicle);

/// Parameters of the non-paper parts of every variant (the AMSMC part is AmsmcParams).
struct VariantsParams {
  BumplessParams bumpless;
  FosmParams fosm;
  StaParams sta;
  PidParams pid;
  HoverParams hover;
  std::vector<PluginSpec> plugins;  // variants.plugins: wire ids 100 + index
  template <class A>
  void Visit(A& a) {
    a("bumpless", bumpless);
    a("fosm", fosm);
    a("sta", sta);
    a("pid", pid);
    a("hover", hover);
    a("plugins", plugins);
  }
  [[nodiscard]] std::vector<FieldError> Validate() const;
};

/// State of the classical variants (pid, hover).
struct BaselineState {
  Phase phase{Phase::kNormal};  // surfaces only: normal, or terminal (same rule as the AMSMC)
  double x0_prev{0};
  double s2_prev{0};
  bool has_prev{false};
  double x0_dot{0};     // filtered heading-error rate [rad/s] (pid)
  double integral{0};   // I [m/s^2] (pid)
  double pitch_q{0};    // R_theta lag state
};

/// A plugin law's host-owned state block and the command applied before its step.
struct PluginState {
  alignas(16) std::array<unsigned char, QUADSMC_PLUGIN_MAX_STATE_BYTES> bytes{};
  bool has_applied{false};
  std::int32_t applied_variant{-1};
  Command applied;
  double u0_dot_desired{0};  // the law's last, for the yaw moment of a transfer offset
};

struct VariantState {
  AmsmcState amsmc;     // amsmc-* variants
  BaselineState base;   // pid, hover, plugins (surfaces, pitch loop)
  PluginState plugin;   // plugins
  double u1_offset{0};  // bumpless transfer offset on u1 [m/s^2]
  double yaw_offset{0}; // bumpless transfer offset on the yaw rate [rad/s]
};

/// A hot member's state: its own trajectory and, while it is a standby, a copy aligned to the
/// applied command (the state it continues from if the plant applies the command it offered).
struct HotState {
  VariantState own;
  VariantState aligned;
  bool offered_aligned{false};  // the last output came from `aligned`
  bool initialised{false};
};

class VariantController {
 public:
  /// Throws ConfigError listing every problem of `amsmc` and `variants`.
  VariantController(VariantKind kind, AmsmcParams amsmc, VariantsParams variants,
                    VehicleConstants vehicle);
  [[nodiscard]] VariantKind kind() const { return kind_; }
  [[nodiscard]] VariantState MakeInitialState(const AmsmcInput& first) const;
  [[nodiscard]] AmsmcOutput Step(const AmsmcInput& in, double dt, VariantState* state) const;
  /// Bumpless transfer: call before `Step(at_k)` when this variant takes over at step k, with the
  /// command applied at step k-1. Afterwards Step(at_k) returns forward_accel and yaw_rate equal
  /// to applied_prev's (up to rounding), and the transfer offsets then decay.
  void AlignTo(const AmsmcInput& at_k, const Command& applied_prev, double dt,
               VariantState* state) const;
  /// The take-over step: AlignTo(at_k, applied_prev) then Step(at_k), on `state`. The one way a
  /// variant enters at a swap or failover, used by VariantBank (in-process) and by the
  /// controller node (on a copy of its own trajectory, every step it is a standby), so that both
  /// paths compute the same command.
  [[nodiscard]] AmsmcOutput StepTakingOver(const AmsmcInput& at_k, const Command& applied_prev,
                                           double dt, VariantState* state) const;
  /// Step k of a hot member, active or standby: the one way VariantBank (in process) and the
  /// controller node (distributed) step a variant, so both compute the same commands.
  ///  - The first call initialises the state from `in`.
  ///  - If the aligned output it offered at k-1 was applied (prev.variant is this variant), it
  ///    continues from that aligned copy.
  ///  - A standby (another variant's command applied at k-1) asked to `offer` returns the
  ///    take-over output: StepTakingOver on a copy of its own state (when bumpless transfer is
  ///    enabled), while its own state advances with Step as if it never took over.
  ///  - Otherwise: Step on its own state.
  [[nodiscard]] AmsmcOutput StepHot(const AmsmcInput& in, const AppliedCommand& prev, bool offer,
                                    double dt, HotState* state) const;
  /// Live parameters (docs/control-room.md): from the next Step on, the law runs with `amsmc`
  /// (its state carries over: same Fourier basis size). Throws ConfigError, changing nothing, if
  /// `amsmc` is invalid or sizes the state differently.
  void SetAmsmcParams(const AmsmcParams& amsmc);
  [[nodiscard]] const AmsmcParams& amsmc_params() const { return amsmc_.params(); }

 private:
  AmsmcOutput StepBaseline(const AmsmcInput& in, double dt, VariantState* state) const;
  AmsmcOutput StepPlugin(const AmsmcInput& in, double dt, VariantState* state) const;

  VariantKind kind_;
  VariantsParams variants_;
  AmsmcController amsmc_;
  std::shared_ptr<const PluginLaw> plugin_;  // plugin kinds only
};

/// State of a hot set (caller-owned).
struct BankState {
  std::vector<HotState> members;      // one per hot variant, sized by MakeInitialState
  int active{0};                      // index of the active variant in hot()
  Command applied;                    // command applied at the previous step
  bool has_applied{false};
};

/// The active variant plus hot standbys, all stepped on the same input each step; exactly one
/// command (the active one's) is returned.
class VariantBank {
 public:
  /// hot[0] is active at t0; the others are standbys (order = failover priority). Throws
  /// ConfigError if `hot` is empty or names a variant twice, or on bad parameters.
  VariantBank(const std::vector<VariantKind>& hot, const AmsmcParams& amsmc,
              const VariantsParams& variants, const VehicleConstants& vehicle);
  [[nodiscard]] const std::vector<VariantKind>& hot() const { return hot_; }
  [[nodiscard]] int IndexOf(VariantKind kind) const;  // -1 if not hot
  /// The controller of hot()[i].
  [[nodiscard]] const VariantController& member(std::size_t i) const { return members_[i]; }
  /// Every member's VariantController::SetAmsmcParams (all or none: checked first).
  void SetAmsmcParams(const AmsmcParams& amsmc);
  [[nodiscard]] BankState MakeInitialState(const AmsmcInput& first) const;
  /// Step k. When `take_over` names a hot variant other than the active one, it becomes active at
  /// this step: it is aligned to the previously applied command (when bumpless transfer is
  /// enabled) and its output is the one returned. A variant that is not hot is ignored.
  [[nodiscard]] AmsmcOutput Step(const AmsmcInput& in, double dt,
                                 std::optional<VariantKind> take_over, BankState* state) const;
  [[nodiscard]] VariantKind Active(const BankState& state) const { return hot_[state.active]; }

 private:
  std::vector<VariantKind> hot_;
  std::vector<VariantController> members_;
};

}  // namespace quadsmc::controller
