// my_pd: an example controller plugin for quadsmc (docs/control-room.md, Controller plugins).
//
// A PD heading law and a PI speed law on the paper's chained states, as the builtin `pid`:
//   u0 = -(kp x0 + kd x0_dot) - k_lat x1 x2                (|u0| <= yaw_rate_limit)
//   u1 = a_fwd + (-kv x2 + I) / d2,   I' = -ki x2          (|u1| <= accel_limit, |I| <= integral_limit)
// x0_dot is a filtered backward difference (time constant derivative_tau_s); the integrator is
// frozen while u1 saturates in the direction it would push (anti-windup). At a take-over the
// integrator absorbs the jump to the applied command (Align), so the swap is bumpless.
//
// Build it out of tree against an installed quadsmc:
//   cmake -S examples/plugin -B build-plugin -DCMAKE_PREFIX_PATH=/path/to/prefix && cmake --build build-plugin
#include <quadsmc/plugin/plugin.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace {

double Clamp(double v, double limit) { return std::max(-limit, std::min(limit, v)); }
double Wrap(double a) { return std::remainder(a, 2.0 * 3.14159265358979323846); }

class MyPd {
 public:
  struct State {
    double x0_prev;
    double x0_dot;
    double integral;
    int has_prev;
  };

  MyPd(quadsmc::plugin::Params& p, const quadsmc_plugin_context& /*context*/)
      : kp_(p.Number("heading_kp")),
        kd_(p.Number("heading_kd", 0.0)),
        tau_(p.Number("derivative_tau_s", 0.01)),
        k_lat_(p.Number("lateral_gain", 0.0)),
        yaw_limit_(p.Number("yaw_rate_limit")),
        kv_(p.Number("speed_kp")),
        ki_(p.Number("speed_ki", 0.0)),
        i_limit_(p.Number("integral_limit", 5.0)),
        a_limit_(p.Number("accel_limit")) {
    p.Require(kp_ > 0, "heading_kp", "must be > 0");
    p.Require(kd_ >= 0, "heading_kd", "must be >= 0");
    p.Require(tau_ > 0, "derivative_tau_s", "must be > 0");
    p.Require(k_lat_ >= 0, "lateral_gain", "must be >= 0");
    p.Require(yaw_limit_ > 0, "yaw_rate_limit", "must be > 0");
    p.Require(kv_ > 0, "speed_kp", "must be > 0");
    p.Require(ki_ >= 0, "speed_ki", "must be >= 0");
    p.Require(i_limit_ >= 0, "integral_limit", "must be >= 0");
    p.Require(a_limit_ > 0, "accel_limit", "must be > 0");
  }

  void Init(State* s, const quadsmc_plugin_input& first) const {
    *s = State{first.chained.x0, 0.0, 0.0, 0};
  }

  void Step(State* s, const quadsmc_plugin_input& in, quadsmc_plugin_output* out) const {
    const quadsmc_plugin_chained& c = in.chained;
    const double dt = in.dt_s;
    const double raw_rate = s->has_prev ? Wrap(c.x0 - s->x0_prev) / dt : 0.0;
    s->x0_dot += (dt / (tau_ + dt)) * (raw_rate - s->x0_dot);
    s->x0_prev = c.x0;
    s->has_prev = 1;
    out->u0 = Clamp(-(kp_ * c.x0 + kd_ * s->x0_dot) - k_lat_ * c.x1 * c.x2, yaw_limit_);
    const double u1_bar = c.a_fwd - kv_ * c.x2 / c.d2;
    const double unsat = u1_bar + s->integral / c.d2;
    out->u1 = Clamp(unsat, a_limit_);
    out->u1_bar = u1_bar;
    out->u1_tilde = s->integral / c.d2;
    const double push = -dt * ki_ * c.x2 / c.d2;
    const bool deepens = (unsat > a_limit_ && push > 0.0) || (unsat < -a_limit_ && push < 0.0);
    if (!deepens) {
      s->integral = Clamp(s->integral - dt * ki_ * c.x2, i_limit_);
      out->nu = push / dt;
    }
  }

  /// The integrator takes the difference between the applied command and what this law would
  /// give now (the host's transfer offset covers what a clamp leaves).
  void Align(State* s, const quadsmc_plugin_input& at_k) const {
    if (!at_k.has_applied) return;
    State dry = *s;
    quadsmc_plugin_output o{};
    Step(&dry, at_k, &o);
    s->integral = Clamp(s->integral + (at_k.applied.forward_accel - o.u1) * at_k.chained.d2, i_limit_);
  }

 private:
  double kp_, kd_, tau_, k_lat_, yaw_limit_, kv_, ki_, i_limit_, a_limit_;
};

}  // namespace

QUADSMC_PLUGIN_EXPORT(MyPd, "my_pd: PD heading + PI speed on the chained states")
