#include "quadsmc/controller/amsmc.hpp"

#include <algorithm>
#include <cmath>

#include "quadsmc/controller/chained.hpp"
#include "surface_record.hpp"
#include "quadsmc/memo_math.hpp"

namespace quadsmc::controller {
namespace {
constexpr double kTwoPi = 6.283185307179586;

struct Surfaces {
  double z1{0}, s1{0}, alpha1{0};
};

double Clamp(double v, double limit) { return std::max(-limit, std::min(limit, v)); }
}  // namespace

std::vector<FieldError> AmsmcParams::Validate() const {
  std::vector<FieldError> e;
  Require(&e, k0 > 0, "k0", "> 0", k0);
  Require(&e, k1 > k0, "k1", "> k0 = " + Num(k0), k1);
  Require(&e, k2 > 0, "k2", "> 0", k2);
  Require(&e, gamma > 0, "gamma", "> 0", gamma);
  Require(&e, alpha_star > 0 && alpha_star <= 1, "alpha_star", "in (0, 1]", alpha_star);
  Require(&e, d2_min > 0 && d2_min <= 1, "d2_min", "in (0, 1]", d2_min);
  Require(&e, fourier.harmonics >= 0 && fourier.harmonics <= kMaxHarmonics, "fourier.harmonics",
          "in [0, " + std::to_string(kMaxHarmonics) + "]", fourier.harmonics);
  Require(&e, fourier.period_s > 0, "fourier.period_s", "> 0", fourier.period_s);
  Require(&e, adaptation.gain1 >= 0, "adaptation.gain1", ">= 0", adaptation.gain1);
  Require(&e, adaptation.gain2 >= 0, "adaptation.gain2", ">= 0", adaptation.gain2);
  Require(&e, adaptation.leakage >= 0, "adaptation.leakage", ">= 0", adaptation.leakage);
  Require(&e, terminal.eps0 >= 0, "terminal.eps0", ">= 0", terminal.eps0);
  Require(&e, terminal.blend_s >= 0, "terminal.blend_s", ">= 0 [s] (0 = off)", terminal.blend_s);
  Require(&e, preliminary.u0 != 0, "preliminary.u0", "!= 0", preliminary.u0);
  Require(&e, preliminary.duration_s > 0, "preliminary.duration_s", "> 0",
          preliminary.duration_s);
  Require(&e, options.dsc_tau_s >= 0, "options.dsc_tau_s", ">= 0 (0 = off)", options.dsc_tau_s);
  Require(&e, options.u1_tilde_limit >= 0, "options.u1_tilde_limit", ">= 0 (0 = off)",
          options.u1_tilde_limit);
  Require(&e, options.u1_limit >= 0, "options.u1_limit", ">= 0 (0 = off)", options.u1_limit);
  Require(&e, options.detector_deadband >= 0, "options.detector_deadband", ">= 0",
          options.detector_deadband);
  Require(&e, turning.k > 0, "turning.k", "> 0 [1/s]", turning.k);
  Require(&e, turning.rate_eps > 0, "turning.rate_eps", "> 0 [rad/s]", turning.rate_eps);
  Require(&e, turning.rate_low >= 0, "turning.rate_low", ">= 0 [rad/s]", turning.rate_low);
  Require(&e, turning.rate_high > turning.rate_low, "turning.rate_high",
          "> turning.rate_low = " + Num(turning.rate_low) + " [rad/s]", turning.rate_high);
  if (turning.automatic && turning.enabled) {
    e.push_back({"turning.automatic", "true with turning.enabled: true; choose one (enabled: the "
                                      "turning law always, automatic: switched by psi*')"});
  }
  if (turning.automatic && (options.dsc_tau_s > 0 || options.o2_delta1_dot_compensation)) {
    e.push_back({"turning.automatic", "not with options.dsc_tau_s > 0 or "
                                      "options.o2_delta1_dot_compensation (paper-law options the "
                                      "turning law has no counterpart of)"});
  }
  Require(&e, pitch.gain_over_iy > 0, "pitch.gain_over_iy", "> 0", pitch.gain_over_iy);
  Require(&e, pitch.zero_s >= 0, "pitch.zero_s", ">= 0", pitch.zero_s);
  Require(&e, pitch.pole_s > 0, "pitch.pole_s", "> 0", pitch.pole_s);
  Require(&e, altitude.kp >= 0, "altitude.kp", ">= 0", altitude.kp);
  Require(&e, altitude.kd >= 0, "altitude.kd", ">= 0", altitude.kd);
  Require(&e, yaw_rate_gain > 0, "yaw_rate_gain", "> 0", yaw_rate_gain);
  return e;
}

std::vector<FieldError> RobustTerm::Validate() const {
  std::vector<FieldError> e;
  if (law == RobustLaw::kFirstOrder) {
    Require(&e, gain >= 0, "gain", ">= 0", gain);
    Require(&e, boundary_layer > 0, "boundary_layer", "> 0", boundary_layer);
  } else if (law == RobustLaw::kSuperTwisting) {
    Require(&e, gain >= 0, "gain", ">= 0", gain);
    Require(&e, integral_gain >= 0, "integral_gain", ">= 0", integral_gain);
  }
  return e;
}

void PitchAndAltitude(const AmsmcParams& p, const VehicleConstants& vehicle, const AmsmcInput& in,
                      double dt, double* pitch_q, Command* cmd) {
  // Pitch loop: tau3 = K (ratio e + (1 - ratio) q), q' = (e - q) / pole (exact under ZOH).
  const double e_theta = in.reference.theta - in.measured.theta;
  const double k_theta = p.pitch.gain_over_iy * vehicle.iy;
  const double ratio = p.pitch.zero_s / p.pitch.pole_s;
  cmd->tau3 = k_theta * (ratio * e_theta + (1.0 - ratio) * *pitch_q);
  *pitch_q += (1.0 - memo::Exp(-dt / p.pitch.pole_s)) * (e_theta - *pitch_q);

  // Altitude hold (not given by the paper; docs/reproduction.md#defaults).
  const double a_z = -p.altitude.kp * (in.measured.z - p.altitude.z_ref) -
                     p.altitude.kd * in.measured.vz;
  cmd->tau1 = vehicle.mass * (vehicle.gravity + a_z) / memo::Cos(in.measured.theta);
}

double YawMoment(const AmsmcParams& p, const VehicleConstants& vehicle, const AmsmcInput& in,
                 double u0, double u0_dot_desired) {
  const double u0_measured = in.measured.psi_rate - in.reference.psi_rate;
  return vehicle.iz *
         (in.reference.psi_accel + u0_dot_desired - p.yaw_rate_gain * (u0_measured - u0));
}

AmsmcController::AmsmcController(AmsmcParams params, VehicleConstants vehicle, RobustTerm robust)
    : params_(params), vehicle_(vehicle), robust_(robust) {
  ThrowIfAny(params_.Validate(), "controller");
  ThrowIfAny(robust_.Validate(), "controller.robust");
  ssosm_.gamma = params_.gamma;
  ssosm_.alpha_star = params_.alpha_star;
  ssosm_.deadband = params_.options.detector_deadband;
}

void AmsmcController::Basis(double t, BasisVec* b, BasisVec* b_dot) const {
  const int n = params_.fourier.harmonics;
  const double w = kTwoPi / params_.fourier.period_s;
  b->resize(2 * n + 1);
  b_dot->resize(2 * n + 1);
  (*b)(0) = 1.0;
  (*b_dot)(0) = 0.0;
  if (n == 0) return;
  const double c1 = std::cos(w * t);
  const double s1 = std::sin(w * t);
  double ck = c1;
  double sk = s1;
  for (int k = 1; k <= n; ++k) {
    (*b)(2 * k - 1) = ck;
    (*b)(2 * k) = sk;
    (*b_dot)(2 * k - 1) = -k * w * sk;
    (*b_dot)(2 * k) = k * w * ck;
    const double cn = ck * c1 - sk * s1;  // angle addition: cos((k+1) w t), sin((k+1) w t)
    sk = sk * c1 + ck * s1;
    ck = cn;
  }
}

TurningBlend TurningWeight(const TurningParams& p, double psi_rate, double psi_accel) {
  TurningBlend b;
  const double width = p.rate_high - p.rate_low;
  const double u = (std::fabs(psi_rate) - p.rate_low) / width;
  if (!(u > 0.0)) return b;
  if (u >= 1.0) {
    b.lambda = 1.0;
    return b;
  }
  b.lambda = u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
  const double du = (psi_rate >= 0.0 ? psi_accel : -psi_accel) / width;
  b.lambda_dot = 30.0 * u * u * (1.0 - u) * (1.0 - u) * du;
  return b;
}

namespace {
Surfaces ComputeSurfaces(const AmsmcParams& p, Phase phase, double x0, double x1,
                         double delta1_hat) {
  Surfaces s;
  s.z1 = (x0 != 0.0) ? x1 / x0 : 0.0;
  // Past the normal phase z1 is telemetry only; x0 = x0(0) e^(-k0 t) goes subnormal after
  // ~140 s and x1 / x0 overflows (the monitor rejects a non-finite sample): log 0 then.
  if (phase != Phase::kNormal && !std::isfinite(s.z1)) s.z1 = 0.0;
  if (phase == Phase::kNormal) {
    s.s1 = s.z1;
    const double k1_eff = p.options.o1_k0z1_compensation ? p.k1 + p.k0 : p.k1;
    s.alpha1 = (k1_eff * s.s1 + delta1_hat) / p.k0;
  }
  return s;
}

/// psi' = psi*' + u0 (Level K: the commanded rate, u0 = -k0 x0) or the measured rate (Level D).
double YawRate(const AmsmcParams& p, const VehicleConstants& v, const AmsmcInput& in, double x0) {
  if (v.yaw_through_tau4) return in.measured.psi_rate;
  return in.reference.psi_rate - p.k0 * x0;
}

/// The turning law's surfaces (amsmc.hpp, TurningParams) and alpha1' [m/s^2].
Surfaces TurningSurfaces(const AmsmcParams& p, const VehicleConstants& v, const AmsmcInput& in,
                         const Chained& c, double* alpha1_dot) {
  const double k = p.turning.k;
  const double eps2 = p.turning.rate_eps * p.turning.rate_eps;
  const double sx0 = c.sx0;
  const double cx0 = c.cx0;
  const double u0 = -p.k0 * c.x0;
  const double w = YawRate(p, v, in, c.x0);
  const double w_dot = in.reference.psi_accel - p.k0 * u0;  // u0' = -k0 x0' = -k0 u0
  const double den = w * w + eps2;
  const double g = w / den;
  const double g_dot = (eps2 - w * w) / (den * den) * w_dot;
  const double n = -k * c.x1 + c.a_f * sx0 - c.a_l * cx0;
  // N' from the model x1' (disturbance-free; a_f' and a_l' are neglected: they enter through
  // s_x0 -> 0 and a_l = 0 for a flyable reference).
  const double x1_dot = w * c.x2 - c.a_f * sx0 + c.a_l * cx0 - v.drag * c.x1;
  const double n_dot = -k * x1_dot + (c.a_f * cx0 + c.a_l * sx0) * u0;
  Surfaces s;
  s.z1 = 0.0;
  s.s1 = c.x1;
  s.alpha1 = n * g;
  *alpha1_dot = n_dot * g + n * g_dot;
  return s;
}
}  // namespace

AmsmcState AmsmcController::MakeInitialState(const AmsmcInput& first) const {
  AmsmcState st;
  const Chained c = ToChained(first.measured, first.reference, vehicle_.drag);
  const int nb = 2 * params_.fourier.harmonics + 1;
  st.w1_hat = BasisVec::Zero(nb);
  st.w2_hat = BasisVec::Zero(nb);
  const TurningParams& tp = params_.turning;
  const double lambda =
      tp.automatic ? TurningWeight(tp, first.reference.psi_rate, first.reference.psi_accel).lambda
                   : 0.0;
  if (lambda > 0.0) st.phase = Phase::kTerminal;  // a turn from the start: no scaled phases
  if (!tp.enabled && st.phase == Phase::kNormal && std::fabs(c.x0) <= params_.terminal.eps0) {
    st.phase = Phase::kPreliminary;  // A3 violated: move x0 away from zero first
    st.preliminary_end_t = first.t + params_.preliminary.duration_s;
  }
  Surfaces s = ComputeSurfaces(params_, st.phase, c.x0, c.x1, 0.0);
  if (tp.enabled || lambda > 0.0) {
    double unused = 0.0;
    s = TurningSurfaces(params_, vehicle_, first, c, &unused);
    s.alpha1 *= tp.enabled ? 1.0 : lambda;
  }
  st.alpha1_filtered = s.alpha1;
  st.alpha1_used = s.alpha1;
  st.ssosm = MakeSsosmState(c.x2 - s.alpha1);
  st.x0_prev = c.x0;
  return st;
}

AmsmcOutput AmsmcController::Step(const AmsmcInput& in, double dt, AmsmcState* st) const {
  const AmsmcParams& p = params_;
  const Reference& r = in.reference;
  const Chained c = ToChained(in.measured, r, vehicle_.drag);

  bool reinit_detector = false;
  if (st->phase == Phase::kPreliminary && in.t >= st->preliminary_end_t) {
    st->phase = Phase::kNormal;
    st->ssosm.u_tilde = 0.0;
    st->sta_v = 0.0;
    st->x0_prev = c.x0;
    reinit_detector = true;
  }
  if (st->phase == Phase::kNormal && p.terminal.enabled && !p.turning.enabled &&
      (std::fabs(c.x0) < p.terminal.eps0 || c.x0 * st->x0_prev <= 0.0)) {
    st->phase = Phase::kTerminal;  // latched for the rest of the run
    reinit_detector = true;
    // Bumpless entry: s2 keeps the alpha1 of the last step (computed while |x0| was still above
    // eps0 and of the same sign), which then decays; the paper's guard drops it at once.
    st->alpha1_hold = p.terminal.blend_s > 0.0 ? st->alpha1_used : 0.0;
  }
  // The automatic switch (TurningParams): a turn latches the paper's terminal phase.
  const TurningBlend blend = p.turning.automatic
                                 ? TurningWeight(p.turning, r.psi_rate, r.psi_accel)
                                 : TurningBlend{};
  if (blend.lambda > 0.0 && st->phase != Phase::kTerminal) {
    if (st->phase == Phase::kPreliminary) {
      st->ssosm.u_tilde = 0.0;
      st->sta_v = 0.0;
    }
    st->phase = Phase::kTerminal;
    reinit_detector = true;
  }
  const bool blended = blend.lambda > 0.0;
  if (blended) st->alpha1_hold = 0.0;  // the turning law's alpha1 takes over

  BasisVec b;
  BasisVec b_dot;
  Basis(in.t, &b, &b_dot);
  const double delta1_hat = st->w1_hat.dot(b);
  const double delta2_hat = st->w2_hat.dot(b);
  Surfaces sf = ComputeSurfaces(p, st->phase, c.x0, c.x1, delta1_hat);
  if (st->phase == Phase::kTerminal && st->alpha1_hold != 0.0) sf.alpha1 = st->alpha1_hold;
  double alpha1_dot_turning = 0.0;
  if (p.turning.enabled) sf = TurningSurfaces(p, vehicle_, in, c, &alpha1_dot_turning);
  if (blended) {
    const Surfaces turn = TurningSurfaces(p, vehicle_, in, c, &alpha1_dot_turning);
    sf.s1 = blend.lambda * turn.s1;
    sf.alpha1 = blend.lambda * turn.alpha1;
    alpha1_dot_turning =
        blend.lambda * alpha1_dot_turning + blend.lambda_dot * turn.alpha1;
  }

  // s2 = z2 - alpha1, or z2 - alpha1_filtered with the dynamic-surface option O3.
  double alpha_used = sf.alpha1;
  double alpha_dot_known = 0.0;
  const bool dsc = p.options.dsc_tau_s > 0.0 && !p.turning.enabled;
  if (dsc) {
    if (reinit_detector) st->alpha1_filtered = sf.alpha1;
    alpha_used = st->alpha1_filtered;
    alpha_dot_known = (sf.alpha1 - st->alpha1_filtered) / p.options.dsc_tau_s;
  }
  const double s2 = c.x2 - alpha_used;
  if (reinit_detector) st->ssosm = MakeSsosmState(s2, st->ssosm.u_tilde);

  const double u0 = (st->phase == Phase::kPreliminary) ? p.preliminary.u0 : -p.k0 * c.x0;

  // (18); with O3 the known filter derivative replaces the analytic k1 z2 term of (16).
  double bracket = p.k2 * s2 + delta2_hat + (dsc ? -alpha_dot_known : p.k1 * c.x2);
  if (p.turning.enabled) bracket = p.k2 * s2 + delta2_hat - alpha1_dot_turning;
  if (blended) {
    bracket = p.k2 * s2 + delta2_hat + (1.0 - blend.lambda) * p.k1 * c.x2 - alpha1_dot_turning;
  }
  BasisVec w1_dot = p.adaptation.gain1 * (b * sf.s1 - p.adaptation.leakage * st->w1_hat);
  if (p.options.o2_delta1_dot_compensation && st->phase == Phase::kNormal && !dsc &&
      !p.turning.enabled) {
    const double delta1_hat_dot = w1_dot.dot(b) + st->w1_hat.dot(b_dot);
    bracket -= delta1_hat_dot / p.k0;
  }
  // Known terms of x2' in the heading frame (chained.hpp), fed forward: the psi*' coupling of the
  // rotating frame (psi*' x1), the required acceleration (a_f c_x0 + a_l s_x0) and the drag D x2.
  // All are 0 for the paper's constant reference (psi*' = 0, v*' = 0, D = 0); the u0 x1 part of
  // psi' x1 stays lumped in Delta2 as in the paper.
  // The turning law feeds forward all of psi' x1 (psi' = psi*' + u0 is known there).
  double yaw_rate_ff = p.turning.enabled ? YawRate(p, vehicle_, in, c.x0) : r.psi_rate;
  if (blended) yaw_rate_ff += blend.lambda * (YawRate(p, vehicle_, in, c.x0) - r.psi_rate);
  const double feed_forward =
      yaw_rate_ff * c.x1 + c.a_f * c.cx0 + c.a_l * c.sx0 + vehicle_.drag * c.x2;
  const double u1_bar = -bracket / c.d2 + feed_forward;

  SsosmOutput so;
  if (st->phase != Phase::kPreliminary) {
    const double limit = p.options.u1_tilde_limit;
    switch (robust_.law) {
      case RobustLaw::kSsosm:
        so = SsosmStep(ssosm_, s2, Sgn(c.d2), dt, &st->ssosm);
        if (limit > 0.0) st->ssosm.u_tilde = Clamp(st->ssosm.u_tilde, limit);
        break;
      case RobustLaw::kFirstOrder: {
        const double ratio = s2 / robust_.boundary_layer;
        const double sat = std::max(-1.0, std::min(1.0, ratio));
        so.u_tilde = -(robust_.gain / c.d2) * sat;
        if (limit > 0.0) so.u_tilde = Clamp(so.u_tilde, limit);
        break;
      }
      case RobustLaw::kSuperTwisting: {
        const double sg = Sgn(s2);
        so.u_tilde = (-robust_.gain * std::sqrt(std::fabs(s2)) * sg + st->sta_v) / c.d2;
        so.nu = -robust_.integral_gain * sg / c.d2;
        st->sta_v -= dt * robust_.integral_gain * sg;
        if (limit > 0.0) {  // anti-windup on v, and the applied term within the same limit
          st->sta_v = Clamp(st->sta_v, limit * std::fabs(c.d2));
          so.u_tilde = Clamp(so.u_tilde, limit);
        }
        break;
      }
    }
  }
  double u1 = u1_bar + so.u_tilde;
  if (p.options.u1_limit > 0.0) u1 = Clamp(u1, p.options.u1_limit);

  // Adaptation (E10): w_dot = +Q^-1 b s (Euler at the control period); w1 frozen off-phase.
  if (st->phase == Phase::kNormal && !p.turning.enabled) st->w1_hat += dt * w1_dot;
  st->w2_hat += (dt * p.adaptation.gain2) * (b * s2 - p.adaptation.leakage * st->w2_hat);
  if (dsc) st->alpha1_filtered += dt * alpha_dot_known;
  st->alpha1_used = alpha_used;
  if (st->alpha1_hold != 0.0) st->alpha1_hold *= memo::Exp(-dt / p.terminal.blend_s);

  AmsmcOutput out;
  SlidingTelemetry& tel = out.surfaces;
  detail::RecordSurfaces(in.measured.tick, c,
                         {sf.z1, sf.s1, s2, alpha_used, u0, u1, u1_bar, so.u_tilde, so.nu}, dt,
                         st, &tel);
  tel.sigma_max = robust_.law == RobustLaw::kSsosm ? st->ssosm.sigma_max : 0.0;
  tel.delta1_hat = delta1_hat;
  tel.delta2_hat = delta2_hat;

  Command& cmd = out.command;
  cmd.tick = in.measured.tick;
  cmd.forward_accel = u1;
  PitchAndAltitude(p, vehicle_, in, dt, &st->pitch_q, &cmd);

  // Yaw: Level K commands the rate directly; Level D tracks u0 through tau4 (E20). The rate is held
  // over the step while psi* advances by h psi*' + (h^2/2) psi*'': the half-step term keeps x0
  // from lagging a turning reference by ~h psi*''/(2 k0) (0 for the paper's psi*'' = 0).
  cmd.yaw_rate = r.psi_rate + 0.5 * dt * r.psi_accel + u0;
  if (vehicle_.yaw_through_tau4) {
    const double u0_measured = in.measured.psi_rate - r.psi_rate;
    const double u0_dot_desired = (st->phase == Phase::kPreliminary) ? 0.0 : -p.k0 * u0_measured;
    cmd.tau4 = YawMoment(p, vehicle_, in, u0, u0_dot_desired);
  }
  return out;
}

}  // namespace quadsmc::controller
