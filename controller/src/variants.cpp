#include "quadsmc/controller/variants.hpp"

#include <algorithm>
#include <cmath>

#include "quadsmc/controller/chained.hpp"
#include "plugin_law.hpp"
#include "surface_record.hpp"
#include "quadsmc/memo_math.hpp"

namespace quadsmc::controller {
namespace {

constexpr const char* kNames[kVariantCount] = {"amsmc-ssosm", "amsmc-fosm", "amsmc-sta", "pid",
                                               "hover"};
// Transfer offsets below this are dropped (m/s^2, rad/s): far under any command resolution, and it
// ends the per-step exp() once a transfer is over.
constexpr double kOffsetFloor = 1e-15;

double Clamp(double v, double limit) { return std::max(-limit, std::min(limit, v)); }

bool IsAmsmc(VariantKind k) {
  return k == VariantKind::kAmsmcSsosm || k == VariantKind::kAmsmcFosm ||
         k == VariantKind::kAmsmcSta;
}

RobustTerm RobustFor(VariantKind kind, const VariantsParams& v) {
  RobustTerm r;
  if (kind == VariantKind::kAmsmcFosm) {
    r.law = RobustLaw::kFirstOrder;
    r.gain = v.fosm.gain;
    r.boundary_layer = v.fosm.boundary_layer;
  } else if (kind == VariantKind::kAmsmcSta) {
    r.law = RobustLaw::kSuperTwisting;
    r.gain = v.sta.k_a;
    r.integral_gain = v.sta.k_b;
  }
  return r;
}

/// Validates the variants' parameters before the AMSMC part is built (which validates its own).
const AmsmcParams& Checked(const AmsmcParams& amsmc, const VariantsParams& variants) {
  ThrowIfAny(variants.Validate(), "variants");
  return amsmc;
}

}  // namespace

const char* VariantName(VariantKind kind) {
  if (IsPlugin(kind)) return "plugin";
  const auto i = static_cast<std::size_t>(kind);
  return i < static_cast<std::size_t>(kVariantCount) ? kNames[i] : "unknown";
}

std::optional<VariantKind> ParseVariant(std::string_view name) {
  for (VariantKind k : kAllVariants) {
    if (name == VariantName(k)) return k;
  }
  return std::nullopt;
}

std::optional<VariantKind> VariantFromId(std::int32_t id) {
  if (IsPlugin(static_cast<VariantKind>(id))) return static_cast<VariantKind>(id);
  if (id < 0 || id >= kVariantCount) return std::nullopt;
  return static_cast<VariantKind>(id);
}

std::string VariantNameList() {
  std::string s;
  for (VariantKind k : kAllVariants) s += (s.empty() ? "" : ", ") + std::string(VariantName(k));
  return s;
}

std::vector<FieldError> VariantsParams::Validate() const {
  std::vector<FieldError> e;
  Require(&e, bumpless.offset_tau_s > 0, "bumpless.offset_tau_s", "> 0", bumpless.offset_tau_s);
  Require(&e, fosm.gain >= 0, "fosm.gain", ">= 0", fosm.gain);
  Require(&e, fosm.boundary_layer > 0, "fosm.boundary_layer", "> 0", fosm.boundary_layer);
  Require(&e, sta.k_a >= 0, "sta.k_a", ">= 0", sta.k_a);
  Require(&e, sta.k_b >= 0, "sta.k_b", ">= 0", sta.k_b);
  Require(&e, pid.heading_kp > 0, "pid.heading_kp", "> 0", pid.heading_kp);
  Require(&e, pid.heading_kd >= 0, "pid.heading_kd", ">= 0", pid.heading_kd);
  Require(&e, pid.derivative_tau_s > 0, "pid.derivative_tau_s", "> 0", pid.derivative_tau_s);
  Require(&e, pid.lateral_gain >= 0, "pid.lateral_gain", ">= 0", pid.lateral_gain);
  Require(&e, pid.yaw_rate_limit > 0, "pid.yaw_rate_limit", "> 0", pid.yaw_rate_limit);
  Require(&e, pid.speed_kp > 0, "pid.speed_kp", "> 0", pid.speed_kp);
  Require(&e, pid.speed_ki >= 0, "pid.speed_ki", ">= 0", pid.speed_ki);
  Require(&e, pid.integral_limit >= 0, "pid.integral_limit", ">= 0", pid.integral_limit);
  Require(&e, pid.accel_limit > 0, "pid.accel_limit", "> 0", pid.accel_limit);
  Require(&e, hover.heading_gain > 0, "hover.heading_gain", "> 0", hover.heading_gain);
  Require(&e, hover.yaw_rate_limit > 0, "hover.yaw_rate_limit", "> 0", hover.yaw_rate_limit);
  Require(&e, hover.speed_gain > 0, "hover.speed_gain", "> 0", hover.speed_gain);
  Require(&e, hover.accel_limit > 0, "hover.accel_limit", "> 0", hover.accel_limit);
  return e;
}

// ---------------------------------------------------------------------------------------------

VariantController::VariantController(VariantKind kind, AmsmcParams amsmc, VariantsParams variants,
                                     VehicleConstants vehicle)
    : kind_(kind),
      variants_(variants),
      amsmc_(Checked(amsmc, variants), vehicle, RobustFor(kind, variants)) {
  if (IsPlugin(kind)) {
    const int i = PluginIndex(kind);
    if (i >= static_cast<int>(variants_.plugins.size())) {
      throw ConfigError("variants.plugins: no plugin with wire id " +
                        std::to_string(VariantId(kind)) + " (" +
                        std::to_string(variants_.plugins.size()) + " plugin(s) in the scenario)\n");
    }
    plugin_ = std::make_shared<const PluginLaw>(variants_.plugins[static_cast<std::size_t>(i)], i,
                                                vehicle);
  }
}

namespace {
/// What a plugin's step sees (quadsmc_plugin_input) at `in`, with the applied command of `ps`.
quadsmc_plugin_input PluginInput(const AmsmcInput& in, const Chained& c, double dt,
                                 const PluginState& ps) {
  quadsmc_plugin_input q{};
  const PlantState& m = in.measured;
  const Reference& r = in.reference;
  q.tick = m.tick;
  q.t = in.t;
  q.dt_s = dt;
  q.measured = {m.x, m.y, m.z, m.vx, m.vy, m.vz, m.theta, m.theta_rate, m.psi, m.psi_rate};
  q.reference = {r.vx, r.vy, r.ax, r.ay, r.psi, r.psi_rate, r.psi_accel,
                 r.theta, r.theta_rate, r.theta_accel};
  q.chained = {c.x0, c.x1, c.x2, c.d2, (c.a_f * c.cx0 + c.a_l * c.sx0) / c.d2};
  q.has_applied = ps.has_applied ? 1 : 0;
  q.applied_variant = ps.applied_variant;
  const Command& a = ps.applied;
  q.applied = {a.yaw_rate, a.forward_accel, a.tau1, a.tau3, a.tau4};
  return q;
}

void SetApplied(PluginState* ps, std::int32_t variant, const Command& applied) {
  ps->has_applied = true;
  ps->applied_variant = variant;
  ps->applied = applied;
}
}  // namespace

void VariantController::SetAmsmcParams(const AmsmcParams& amsmc) {
  if (amsmc.fourier.harmonics != amsmc_.params().fourier.harmonics) {
    throw ConfigError("controller.fourier.harmonics sizes the adaptive state: it needs a restart");
  }
  amsmc_ = AmsmcController(Checked(amsmc, variants_), amsmc_.vehicle(), RobustFor(kind_, variants_));
}

void VariantBank::SetAmsmcParams(const AmsmcParams& amsmc) {
  std::vector<VariantController> next = members_;
  for (VariantController& m : next) m.SetAmsmcParams(amsmc);
  members_ = std::move(next);
}

VariantState VariantController::MakeInitialState(const AmsmcInput& first) const {
  VariantState st;
  if (IsAmsmc(kind_)) {
    st.amsmc = amsmc_.MakeInitialState(first);
  } else {
    const Chained c = ToChained(first.measured, first.reference, amsmc_.vehicle().drag);
    st.base.x0_prev = c.x0;
    if (plugin_) {
      const double dt = variants_.plugins[static_cast<std::size_t>(PluginIndex(kind_))].dt_s;
      plugin_->Init(&st.plugin, PluginInput(first, c, dt, st.plugin));
    }
  }
  return st;
}

AmsmcOutput VariantController::StepBaseline(const AmsmcInput& in, double dt,
                                            VariantState* vs) const {
  const AmsmcParams& p = amsmc_.params();
  const VehicleConstants& vehicle = amsmc_.vehicle();
  const Reference& r = in.reference;
  BaselineState* st = &vs->base;
  const Chained c = ToChained(in.measured, r, vehicle.drag);

  // The paper's surfaces, with the AMSMC's terminal rule, for the telemetry and the monitor.
  if (st->phase == Phase::kNormal && p.terminal.enabled &&
      (std::fabs(c.x0) < p.terminal.eps0 || c.x0 * st->x0_prev <= 0.0)) {
    st->phase = Phase::kTerminal;
  }
  double z1 = (c.x0 != 0.0) ? c.x1 / c.x0 : 0.0;
  if (st->phase != Phase::kNormal && !std::isfinite(z1)) z1 = 0.0;  // x0 subnormal (AmsmcController)
  double s1 = 0.0;
  double alpha1 = 0.0;
  if (st->phase == Phase::kNormal) {
    s1 = z1;
    const double k1_eff = p.options.o1_k0z1_compensation ? p.k1 + p.k0 : p.k1;
    alpha1 = k1_eff * s1 / p.k0;
  }
  const double s2 = c.x2 - alpha1;

  double u0 = 0.0;
  double u0_dot_desired = 0.0;
  double u1 = 0.0;
  double u1_bar = 0.0;
  double u1_tilde = 0.0;
  double nu = 0.0;
  const double u0_measured = in.measured.psi_rate - r.psi_rate;
  if (kind_ == VariantKind::kPid) {
    const PidParams& q = variants_.pid;
    const double raw_rate = st->has_prev ? WrapAngle(c.x0 - st->x0_prev) / dt : 0.0;
    st->x0_dot += (dt / (q.derivative_tau_s + dt)) * (raw_rate - st->x0_dot);
    u0 = Clamp(-(q.heading_kp * c.x0 + q.heading_kd * st->x0_dot) - q.lateral_gain * c.x1 * c.x2,
               q.yaw_rate_limit);
    // Forward: feed-forward of the reference acceleration along the x2 direction (delta2 of (7a)),
    // then PI on x2 through the known gain d2.
    const double ff = (c.a_f * c.cx0 + c.a_l * c.sx0) / c.d2;
    u1_bar = ff - q.speed_kp * c.x2 / c.d2;
    u1_tilde = st->integral / c.d2;
    const double unsat = u1_bar + u1_tilde;
    u1 = Clamp(unsat, q.accel_limit);
    // Anti-windup: conditional integration, then the integrator's own clamp.
    const double d_integral = -dt * q.speed_ki * c.x2;
    const double push = d_integral / c.d2;
    const bool deepens = (unsat > q.accel_limit && push > 0.0) ||
                         (unsat < -q.accel_limit && push < 0.0);
    if (!deepens) {
      st->integral = Clamp(st->integral + d_integral, q.integral_limit);
      nu = push / dt;
    }
  } else {  // hover
    const HoverParams& q = variants_.hover;
    u0 = Clamp(-q.heading_gain * c.x0, q.yaw_rate_limit);
    u0_dot_desired = -q.heading_gain * u0_measured;
    u1 = Clamp(-q.speed_gain * c.x2 / c.d2, q.accel_limit);
    u1_bar = u1;
  }

  AmsmcOutput out;
  detail::RecordSurfaces(in.measured.tick, c, {z1, s1, s2, alpha1, u0, u1, u1_bar, u1_tilde, nu},
                         dt, st, &out.surfaces);

  Command& cmd = out.command;
  cmd.tick = in.measured.tick;
  cmd.forward_accel = u1;
  PitchAndAltitude(p, vehicle, in, dt, &st->pitch_q, &cmd);
  cmd.yaw_rate = r.psi_rate + u0;
  if (vehicle.yaw_through_tau4) cmd.tau4 = YawMoment(p, vehicle, in, u0, u0_dot_desired);
  return out;
}

AmsmcOutput VariantController::StepPlugin(const AmsmcInput& in, double dt,
                                          VariantState* vs) const {
  // The surfaces exactly as StepBaseline computes them (the monitor's metrics mean the same).
  const AmsmcParams& p = amsmc_.params();
  const VehicleConstants& vehicle = amsmc_.vehicle();
  const Reference& r = in.reference;
  BaselineState* st = &vs->base;
  const Chained c = ToChained(in.measured, r, vehicle.drag);
  if (st->phase == Phase::kNormal && p.terminal.enabled &&
      (std::fabs(c.x0) < p.terminal.eps0 || c.x0 * st->x0_prev <= 0.0)) {
    st->phase = Phase::kTerminal;
  }
  double z1 = (c.x0 != 0.0) ? c.x1 / c.x0 : 0.0;
  if (st->phase != Phase::kNormal && !std::isfinite(z1)) z1 = 0.0;
  double s1 = 0.0;
  double alpha1 = 0.0;
  if (st->phase == Phase::kNormal) {
    s1 = z1;
    const double k1_eff = p.options.o1_k0z1_compensation ? p.k1 + p.k0 : p.k1;
    alpha1 = k1_eff * s1 / p.k0;
  }
  const double s2 = c.x2 - alpha1;

  quadsmc_plugin_output po{};
  plugin_->Step(&vs->plugin, PluginInput(in, c, dt, vs->plugin), &po);  // throws on a refusal
  vs->plugin.u0_dot_desired = po.u0_dot_desired;

  AmsmcOutput out;
  detail::RecordSurfaces(in.measured.tick, c,
                         {z1, s1, s2, alpha1, po.u0, po.u1, po.u1_bar, po.u1_tilde, po.nu}, dt, st,
                         &out.surfaces);
  out.surfaces.sigma_max = po.sigma_max;
  out.surfaces.delta1_hat = po.delta1_hat;
  out.surfaces.delta2_hat = po.delta2_hat;

  Command& cmd = out.command;
  cmd.tick = in.measured.tick;
  cmd.forward_accel = po.u1;
  if ((plugin_->flags() & QUADSMC_PLUGIN_OWN_PITCH_ALTITUDE) != 0) {
    cmd.tau1 = po.tau1;
    cmd.tau3 = po.tau3;
  } else {
    PitchAndAltitude(p, vehicle, in, dt, &st->pitch_q, &cmd);
  }
  cmd.yaw_rate = r.psi_rate + po.u0;
  if (vehicle.yaw_through_tau4) {
    cmd.tau4 = (plugin_->flags() & QUADSMC_PLUGIN_OWN_YAW_MOMENT) != 0
                   ? po.tau4
                   : YawMoment(p, vehicle, in, po.u0, po.u0_dot_desired);
  }
  return out;
}

AmsmcOutput VariantController::Step(const AmsmcInput& in, double dt, VariantState* st) const {
  AmsmcOutput out = IsAmsmc(kind_)  ? amsmc_.Step(in, dt, &st->amsmc)
                    : plugin_ ? StepPlugin(in, dt, st)
                              : StepBaseline(in, dt, st);
  if (st->u1_offset == 0.0 && st->yaw_offset == 0.0) return out;  // the usual case

  // A transfer is under way: add the decaying offsets (after the law's own limits).
  out.command.forward_accel += st->u1_offset;
  out.surfaces.u1 = out.command.forward_accel;
  if (st->yaw_offset != 0.0) {
    out.command.yaw_rate += st->yaw_offset;
    out.surfaces.u0 += st->yaw_offset;
    const VehicleConstants& vehicle = amsmc_.vehicle();
    if (vehicle.yaw_through_tau4) {
      const AmsmcParams& p = amsmc_.params();
      const double u0_measured = in.measured.psi_rate - in.reference.psi_rate;
      double u0_dot_desired = 0.0;
      if (IsAmsmc(kind_) && st->amsmc.phase != Phase::kPreliminary) {
        u0_dot_desired = -p.k0 * u0_measured;
      } else if (kind_ == VariantKind::kHover) {
        u0_dot_desired = -variants_.hover.heading_gain * u0_measured;
      } else if (plugin_) {
        u0_dot_desired = st->plugin.u0_dot_desired;
      }
      if (!plugin_ || (plugin_->flags() & QUADSMC_PLUGIN_OWN_YAW_MOMENT) == 0) {
        out.command.tau4 = YawMoment(p, vehicle, in, out.surfaces.u0, u0_dot_desired);
      }
    }
  }
  const double decay = memo::Exp(-dt / variants_.bumpless.offset_tau_s);
  st->u1_offset *= decay;
  st->yaw_offset *= decay;
  if (std::fabs(st->u1_offset) < kOffsetFloor) st->u1_offset = 0.0;
  if (std::fabs(st->yaw_offset) < kOffsetFloor) st->yaw_offset = 0.0;
  return out;
}

void VariantController::AlignTo(const AmsmcInput& at_k, const Command& applied_prev, double dt,
                                VariantState* st) const {
  st->u1_offset = 0.0;
  st->yaw_offset = 0.0;
  if (plugin_) SetApplied(&st->plugin, st->plugin.applied_variant, applied_prev);
  // Dry run on a copy (value types with inline storage: no allocation).
  VariantState dry = *st;
  const AmsmcOutput first = Step(at_k, dt, &dry);
  const double du1 = applied_prev.forward_accel - first.command.forward_accel;
  const double d2 = first.surfaces.d2;

  // Integrators absorb the difference where the law has one (and it is running).
  bool integrated = false;
  if (plugin_) {
    if (plugin_->has_align()) {
      const Chained c = ToChained(at_k.measured, at_k.reference, amsmc_.vehicle().drag);
      plugin_->Align(&st->plugin, PluginInput(at_k, c, dt, st->plugin));
      integrated = true;
    }
  } else switch (kind_) {
    case VariantKind::kAmsmcSsosm:
      if (st->amsmc.phase != Phase::kPreliminary) {
        st->amsmc.ssosm = MakeSsosmState(first.surfaces.s2, st->amsmc.ssosm.u_tilde + du1);
        integrated = true;
      }
      break;
    case VariantKind::kAmsmcSta:
      if (st->amsmc.phase != Phase::kPreliminary) {
        st->amsmc.sta_v += du1 * d2;
        integrated = true;
      }
      break;
    case VariantKind::kPid:
      st->base.integral =
          Clamp(st->base.integral + du1 * d2, variants_.pid.integral_limit);
      integrated = true;
      break;
    case VariantKind::kAmsmcFosm:
    case VariantKind::kHover:
      break;
  }
  // Whatever is left (no integrator, a clamp, a limit, a phase change): a decaying offset.
  double residual = du1;
  if (integrated) {
    dry = *st;
    residual = applied_prev.forward_accel - Step(at_k, dt, &dry).command.forward_accel;
    if (std::fabs(residual) <= 1e-12 * std::max(1.0, std::fabs(applied_prev.forward_accel))) {
      residual = 0.0;  // rounding of the integrator shift
    }
  }
  st->u1_offset = residual;
  st->yaw_offset = applied_prev.yaw_rate - first.command.yaw_rate;
}

// ---------------------------------------------------------------------------------------------

VariantBank::VariantBank(const std::vector<VariantKind>& hot, const AmsmcParams& amsmc,
                         const VariantsParams& variants, const VehicleConstants& vehicle)
    : hot_(hot) {
  std::vector<FieldError> e;
  if (hot_.empty()) e.push_back({"hot", "at least one variant is needed"});
  for (std::size_t i = 0; i < hot_.size(); ++i) {
    if (!VariantFromId(VariantId(hot_[i]))) {
      e.push_back({"hot." + std::to_string(i), "unknown variant id " +
                                                   std::to_string(VariantId(hot_[i]))});
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (hot_[j] == hot_[i]) {
        e.push_back({"hot." + std::to_string(i),
                     std::string(VariantName(hot_[i])) + " is listed twice"});
      }
    }
  }
  ThrowIfAny(e, "variants");
  members_.reserve(hot_.size());
  for (VariantKind k : hot_) members_.emplace_back(k, amsmc, variants, vehicle);
}

int VariantBank::IndexOf(VariantKind kind) const {
  for (std::size_t i = 0; i < hot_.size(); ++i) {
    if (hot_[i] == kind) return static_cast<int>(i);
  }
  return -1;
}

AmsmcOutput VariantController::StepTakingOver(const AmsmcInput& at_k, const Command& applied_prev,
                                              double dt, VariantState* state) const {
  AlignTo(at_k, applied_prev, dt, state);
  return Step(at_k, dt, state);
}

AmsmcOutput VariantController::StepHot(const AmsmcInput& in, const AppliedCommand& prev, bool offer,
                                       double dt, HotState* st) const {
  const std::int32_t me = VariantId(kind_);
  if (!st->initialised) {
    st->own = MakeInitialState(in);
    st->initialised = true;
  }
  // The plant applied the aligned command offered at k-1: that copy is now the trajectory.
  if (st->offered_aligned && prev.variant == me) st->own = st->aligned;
  if (plugin_ && prev.variant >= 0) SetApplied(&st->own.plugin, prev.variant, prev.command);
  const bool standby = prev.variant >= 0 && prev.variant != me;
  if (standby && offer && variants_.bumpless.enabled) {
    st->aligned = st->own;
    const AmsmcOutput out = StepTakingOver(in, prev.command, dt, &st->aligned);
    (void)Step(in, dt, &st->own);
    st->offered_aligned = true;
    return out;
  }
  st->offered_aligned = false;
  return Step(in, dt, &st->own);
}

BankState VariantBank::MakeInitialState(const AmsmcInput& first) const {
  BankState st;
  st.members.resize(members_.size());
  for (std::size_t i = 0; i < members_.size(); ++i) {
    st.members[i].own = members_[i].MakeInitialState(first);
    st.members[i].initialised = true;
  }
  return st;
}

AmsmcOutput VariantBank::Step(const AmsmcInput& in, double dt,
                              std::optional<VariantKind> take_over, BankState* st) const {
  int next = st->active;
  if (take_over) {
    const int i = IndexOf(*take_over);
    if (i >= 0) next = i;
  }
  AppliedCommand prev;
  if (st->has_applied) prev = {VariantId(hot_[st->active]), st->applied};
  AmsmcOutput result;
  for (std::size_t i = 0; i < members_.size(); ++i) {
    // Only the variant taking over offers its take-over output; the other standbys track the
    // plant with their output discarded.
    const bool mine = static_cast<int>(i) == next;
    const AmsmcOutput out = members_[i].StepHot(in, prev, mine && next != st->active, dt,
                                                &st->members[i]);
    if (mine) result = out;
  }
  st->active = next;
  st->applied = result.command;
  st->has_applied = true;
  return result;
}

}  // namespace quadsmc::controller
