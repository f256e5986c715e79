#pragma once
/// Adaptive multiple-surface sliding mode controller with SSOSM (paper Section IV), plus the
/// pitch loop R_theta(s) and an altitude hold (which the paper leaves unspecified).
///
/// Per step t_k (ZOH, period h):
///   x0, x1, x2, d2 = 1                                  chained coordinates (7a), written in
///                                                        the desired-heading frame (chained.hpp)
///   u0 = -k0 x0                                          (12)
///   s1 = z1 = x1 / x0                                    (13a)
///   alpha1 = (k1 s1 + Delta1_hat) / k0                   (14)
///   s2 = x2 - alpha1                                     (13b)
///   u1_bar = -(k2 s2 + Delta2_hat + k1 x2) / d2 + ff     (18), ff = psi*' x1 + a_f c_x0 +
///            a_l s_x0 + D x2: the known terms of x2' (0 in the paper scenario)
///   u1 = u1_bar + u1_tilde,  u1_tilde' = nu              (17), SSOSM (21)/(23)
///   Delta_i_hat = w_i' b(t), w_i' = +q_i b(t) s_i        Fourier FAT estimates (E9, E10)
/// Phases: preliminary (x0(t0) = 0: u0 = u0* for T_p, A3/E22), normal, terminal (|x0| < eps0 or a
/// sign change of x0: s1 := 0, alpha1 := 0 (or, with terminal.blend_s, decaying from its last value),
/// w1 frozen, sigma_M re-initialised; docs/reproduction.md#terminal-phase).
/// Outputs: Command (yaw rate, u1, tau1, tau3, tau4) and the sliding telemetry. Units SI.
///
/// The robustifying term u1_tilde of (17) is the paper's SSOSM by default. `RobustTerm` selects an
/// alternative with everything else of the law unchanged (used by the amsmc-fosm and amsmc-sta
/// controller variants, variants.hpp):
///   first order:    u1_tilde = -(K / d2) sat(s2 / phi)                           (no state)
///   super-twisting: u1_tilde = (-k_a |s2|^(1/2) sign(s2) + v) / d2,  v' = -k_b sign(s2)
/// Dividing by d2 (known, |d2| >= d2_min) applies the standard unit-gain laws to
/// s2' = -k2 s2 + d2 u1_tilde + eps2 (Proposition 2); it carries sign(d2) as (23) does.
/// In the preliminary phase every robust term is off, as the SSOSM is. Telemetry: `nu` is the
/// integrator input (SSOSM nu, super-twisting -k_b sign(s2)/d2, first order 0) and `sigma_max`
/// is logged only by the SSOSM (0 otherwise).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "quadsmc/config.hpp"
#include "quadsmc/controller/ssosm.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::controller {

constexpr int kMaxHarmonics = 20;
constexpr int kMaxBasis = 2 * kMaxHarmonics + 1;
using BasisVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxBasis, 1>;

struct FourierParams {
  int harmonics{5};      // N: 2N+1 basis functions (E9)
  double period_s{30.0}; // T_s [s] (A2)
  template <class A>
  void Visit(A& a) {
    a("harmonics", harmonics);
    a("period_s", period_s);
  }
};

struct AdaptationParams {
  double gain1{100.0};  // Q1^-1 = gain1 I
  double gain2{100.0};  // Q2^-1 = gain2 I
  double leakage{0.0};  // sigma-modification sigma_l (0 = faithful)
  template <class A>
  void Visit(A& a) {
    a("gain1", gain1);
    a("gain2", gain2);
    a("leakage", leakage);
  }
};

/// The terminal-phase guard. With blend_s > 0 the entry is bumpless: instead of alpha1 := 0 at
/// once (a step of k2 alpha1 in u1), alpha1 is held at the value the previous step used and decays
/// to 0 as exp(-(t - t_entry) / blend_s); nothing of it depends on x0 any more. 0 = the paper's
/// guard (docs/reproduction.md#terminal-phase).
struct TerminalParams {
  bool enabled{true};
  double eps0{1e-6};    // |x0| threshold [rad]
  double blend_s{0.0};  // decay time of alpha1 after the entry [s] (0 = alpha1 := 0 at once)
  template <class A>
  void Visit(A& a) {
    a("enabled", enabled);
    a("eps0", eps0);
    a("blend_s", blend_s);
  }
};

struct PreliminaryParams {
  double u0{0.5};          // u0* [rad/s]
  double duration_s{0.2};  // T_p [s]
  template <class A>
  void Visit(A& a) {
    a("u0", u0);
    a("duration_s", duration_s);
  }
};

/// The options of docs/reproduction.md#options, all off by default.
struct OptionParams {
  bool o1_k0z1_compensation{false};     // alpha1 = ((k1 + k0) s1 + Delta1_hat) / k0 (E7)
  bool o2_delta1_dot_compensation{false};  // add Delta1_hat_dot / k0 to u1_bar (E14)
  double dsc_tau_s{0.0};                // O3: dynamic-surface filter on alpha1 (0 = off)
  double u1_tilde_limit{0.0};           // clamp |u1_tilde| with anti-windup (0 = off)
  double u1_limit{0.0};                 // saturate |u1| (0 = off; not in the paper)
  double detector_deadband{0.0};        // SSOSM extremum detector dead band eta (0 = off)
  template <class A>
  void Visit(A& a) {
    a("o1_k0z1_compensation", o1_k0z1_compensation);
    a("o2_delta1_dot_compensation", o2_delta1_dot_compensation);
    a("dsc_tau_s", dsc_tau_s);
    a("u1_tilde_limit", u1_tilde_limit);
    a("u1_limit", u1_limit);
    a("detector_deadband", detector_deadband);
  }
};

/// The turning law (docs/guidance.md section 4): on a curve psi' -> psi*' != 0, so the scaled
/// Delta1 = delta1 / x0 contains psi*' x2 / x0 and the paper's design cannot converge. Instead x2
/// steers x1 through the yaw rate (x1' = psi' x2 - a_f s_x0 + a_l c_x0 - D x1):
///   alpha1 = N g(psi'),  N = -k x1 + a_f s_x0 - a_l c_x0,  g(w) = w / (w^2 + eps^2)
/// g is the regularised inverse of the yaw rate: exactly 1/psi' for |psi'| >> eps, continuous and
/// 0 at psi' = 0 (then alpha1 = 0, the paper's terminal-phase rule), so it never divides by a
/// vanishing psi' or x0 and a turn-rate sign change (figure 8) passes bumplessly. alpha1' is fed
/// forward analytically; with drag D > 0, x1 also decays by itself where psi' ~ 0.
///   s2 = x2 - alpha1,  u1_bar = -(k2 s2 + Delta2_hat) + psi' x1 + a_f c_x0 + a_l s_x0 + D x2 +
///   alpha1'  (then the SSOSM on s2 as in the paper). No preliminary or terminal phase.
///
/// The automatic switch (`automatic: true`, docs/guidance.md section 4): the law is chosen per
/// step from the reference's turn rate, with a weight lambda = S(u), u = (|psi*'| - rate_low) /
/// (rate_high - rate_low) clamped to [0, 1], S the C2 smoothstep 10u^3 - 15u^4 + 6u^5:
///   lambda = 0 (|psi*'| <= rate_low, e.g. a straight leg): exactly the paper's law, phases and all;
///   lambda > 0: the paper's terminal phase is latched (alpha1 = 0, w1 frozen, no division by x0)
///   and the turning law is blended in,
///     alpha1 = lambda alpha1_T,  alpha1' = lambda alpha1_T' + lambda' alpha1_T,
///     bracket = k2 s2 + Delta2_hat + (1 - lambda) k1 x2 - alpha1',  yaw-rate feed-forward
///     psi*' + lambda u0,
///   so u1 is continuous in lambda, which is continuous in psi*'; lambda = 1 is the turning law.
struct TurningParams {
  bool enabled{false};    // on: the turning law always; off: the paper's law (or the switch)
  double k{2.0};          // x1 decay rate [1/s], > 0
  double rate_eps{0.05};  // eps [rad/s], > 0
  bool automatic{false};  // the switch above (with enabled: false)
  double rate_low{0.02};  // [rad/s] >= 0: at or below, the paper's law
  double rate_high{0.2};  // [rad/s] > rate_low: at or above, the turning law alone
  template <class A>
  void Visit(A& a) {
    a("enabled", enabled);
    a("k", k);
    a("rate_eps", rate_eps);
    a("automatic", automatic);
    a("rate_low", rate_low);
    a("rate_high", rate_high);
  }
};

/// The switch weight lambda of TurningParams and its time derivative (from psi*'').
struct TurningBlend {
  double lambda{0}, lambda_dot{0};
};
[[nodiscard]] TurningBlend TurningWeight(const TurningParams& p, double psi_rate, double psi_accel);

/// R_theta(s) = gain_over_iy * Iy * (1 + zero_s s) / (1 + pole_s s), tau3 = R_theta (theta* - theta).
struct PitchParams {
  double gain_over_iy{0.09};
  double zero_s{10.0};
  double pole_s{0.1};
  template <class A>
  void Visit(A& a) {
    a("gain_over_iy", gain_over_iy);
    a("zero_s", zero_s);
    a("pole_s", pole_s);
  }
};

/// tau1 = m (g + a_z) / cos(theta), a_z = -kp (z - z_ref) - kd z_dot.
struct AltitudeParams {
  double z_ref{6.0};
  double kp{4.0};
  double kd{4.0};
  template <class A>
  void Visit(A& a) {
    a("z_ref", z_ref);
    a("kp", kp);
    a("kd", kd);
  }
};

struct AmsmcParams {
  double k0{5.0};      // x0 decay rate [1/s], > 0
  double k1{100.0};    // s1 gain [1/s], > k0
  double k2{200.0};    // s2 gain [1/s], > 0
  double gamma{10.0};  // SSOSM gain [m/s^3], > 2 f_bar
  double alpha_star{1.0};
  double d2_min{0.2};  // G1: smallest admissible |d2| (d2 = 1 in the heading frame, so always met)
  FourierParams fourier;
  AdaptationParams adaptation;
  TerminalParams terminal;
  PreliminaryParams preliminary;
  OptionParams options;
  TurningParams turning;
  PitchParams pitch;
  AltitudeParams altitude;
  double yaw_rate_gain{50.0};  // k_r of the Level D yaw-rate loop [1/s] (E20)

  template <class A>
  void Visit(A& a) {
    a("k0", k0);
    a("k1", k1);
    a("k2", k2);
    a("gamma", gamma);
    a("alpha_star", alpha_star);
    a("d2_min", d2_min);
    a("fourier", fourier);
    a("adaptation", adaptation);
    a("terminal", terminal);
    a("preliminary", preliminary);
    a("options", options);
    a("turning", turning);
    a("pitch", pitch);
    a("altitude", altitude);
    a("yaw_rate_gain", yaw_rate_gain);
  }
  [[nodiscard]] std::vector<FieldError> Validate() const;
};

/// Vehicle constants the controller needs (from the plant block of the scenario).
struct VehicleConstants {
  double mass{0.5};
  double iy{1.5e-3};
  double iz{2.8e-3};
  double gravity{9.81};
  bool yaw_through_tau4{false};  // Level D plant
  double drag{0.0};              // plant linear drag D [1/s] (plant.drag)
};

/// Which robustifying term u1_tilde the law uses (see the file comment).
enum class RobustLaw : std::int32_t { kSsosm = 0, kFirstOrder = 1, kSuperTwisting = 2 };

struct RobustTerm {
  RobustLaw law{RobustLaw::kSsosm};
  double gain{0.0};            // first order: K [m/s^2]; super-twisting: k_a [m^(1/2) s^(-3/2)]
  double boundary_layer{1.0};  // first order: phi [m/s]
  double integral_gain{0.0};   // super-twisting: k_b [m/s^3]
  /// Ranges of the fields the selected law uses (paths "gain", "boundary_layer", ...).
  [[nodiscard]] std::vector<FieldError> Validate() const;
};

struct AmsmcInput {
  PlantState measured;
  Reference reference;
  double t{0};  // simulated time of measured.tick [s]
};

struct AmsmcState {
  Phase phase{Phase::kNormal};
  double preliminary_end_t{0};
  BasisVec w1_hat, w2_hat;
  SsosmState ssosm;
  double x0_prev{0};
  double s2_prev{0};
  bool has_prev{false};
  double alpha1_filtered{0};  // O3 state
  double alpha1_used{0};      // the alpha1 s2 used at the last step
  double alpha1_hold{0};      // terminal phase with blend_s > 0: the decaying alpha1
  double pitch_q{0};          // R_theta lag state
  double sta_v{0};            // super-twisting integrator v [m/s^2] (RobustLaw::kSuperTwisting)
};

struct AmsmcOutput {
  Command command;
  SlidingTelemetry surfaces;
};

/// The loops every controller variant shares (not part of the paper's law):
/// pitch R_theta(s) (paper V-B, E21) and the altitude hold (docs/reproduction.md#defaults). Fills cmd->tau3 and
/// cmd->tau1 from the measured state and advances the R_theta lag state *pitch_q (exact ZOH).
void PitchAndAltitude(const AmsmcParams& p, const VehicleConstants& vehicle, const AmsmcInput& in,
                      double dt, double* pitch_q, Command* cmd);

/// Level D yaw moment (E20): tau4 = Iz (psi_ddot* + u0_dot_desired - k_r (u0_measured - u0)),
/// u0_measured = psi_dot - psi_dot*. `u0` is the commanded yaw rate relative to psi_dot* [rad/s].
[[nodiscard]] double YawMoment(const AmsmcParams& p, const VehicleConstants& vehicle,
                               const AmsmcInput& in, double u0, double u0_dot_desired);

class AmsmcController {
 public:
  /// `robust` selects u1_tilde; the default is the paper's SSOSM. Throws ConfigError.
  AmsmcController(AmsmcParams params, VehicleConstants vehicle, RobustTerm robust = {});
  [[nodiscard]] const AmsmcParams& params() const { return params_; }
  [[nodiscard]] const VehicleConstants& vehicle() const { return vehicle_; }
  [[nodiscard]] const RobustTerm& robust() const { return robust_; }
  [[nodiscard]] AmsmcState MakeInitialState(const AmsmcInput& first) const;
  [[nodiscard]] AmsmcOutput Step(const AmsmcInput& in, double dt, AmsmcState* state) const;

  /// Fourier basis b(t) and its time derivative (A2), 2N+1 entries.
  void Basis(double t, BasisVec* b, BasisVec* b_dot) const;

 private:
  AmsmcParams params_;
  VehicleConstants vehicle_;
  RobustTerm robust_;
  SsosmParams ssosm_;
};

}  // namespace quadsmc::controller
