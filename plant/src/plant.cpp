#include "quadsmc/plant/plant.hpp"

#include <Eigen/Core>
#include <cmath>
#include <cstring>

#include "quadsmc/memo_math.hpp"

namespace quadsmc::plant {
namespace {
using Vec = Eigen::Matrix<double, 10, 1>;

Vec ToVec(const PlantState& s) {
  Vec v;
  v << s.x, s.y, s.z, s.vx, s.vy, s.vz, s.theta, s.theta_rate, s.psi, s.psi_rate;
  return v;
}
PlantState FromVec(const Vec& v, Tick tick) {
  PlantState s;
  s.tick = tick;
  s.x = v(0);
  s.y = v(1);
  s.z = v(2);
  s.vx = v(3);
  s.vy = v(4);
  s.vz = v(5);
  s.theta = v(6);
  s.theta_rate = v(7);
  s.psi = v(8);
  s.psi_rate = v(9);
  return s;
}
Vec ToVec(const PlantDerivative& d) {
  Vec v;
  v << d.x, d.y, d.z, d.vx, d.vy, d.vz, d.theta, d.theta_rate, d.psi, d.psi_rate;
  return v;
}
}  // namespace

std::vector<FieldError> PlantParams::Validate() const {
  std::vector<FieldError> e;
  Require(&e, mass > 0, "mass", "> 0", mass);
  Require(&e, ix > 0, "ix", "> 0", ix);
  Require(&e, iy > 0, "iy", "> 0", iy);
  Require(&e, iz > 0, "iz", "> 0", iz);
  Require(&e, arm_length > 0, "arm_length", "> 0", arm_length);
  Require(&e, gravity >= 0, "gravity", ">= 0", gravity);
  Require(&e, drag >= 0, "drag", ">= 0 [1/s]", drag);
  return e;
}

Plant::Plant(PlantParams params) : params_(params) { ThrowIfAny(params_.Validate(), "plant"); }

namespace {
/// The plant's derivative with sin/cos of psi and theta given (Plant::Derivative's arithmetic).
PlantDerivative DerivativeOf(const PlantParams& params, const PlantState& s, const Command& u,
                             const Wrench& w, const memo::SinCos& psi, const memo::SinCos& theta) {
  const double m = params.mass;
  const double cpsi = psi.cos;
  const double spsi = psi.sin;
  const double cth = theta.cos;
  const double sth = theta.sin;
  PlantDerivative d{};
  d.x = s.vx;
  d.y = s.vy;
  d.z = s.vz;
  const double thrust_dist_horizontal = w.tau_d1 * sth / m;  // d_x = tau_d1 c_psi s_theta / m
  d.vx = u.forward_accel * cpsi + thrust_dist_horizontal * cpsi + w.fx / m;
  d.vy = u.forward_accel * spsi + thrust_dist_horizontal * spsi + w.fy / m;
  if (params.drag != 0.0) {  // an optional model term: absent (not "times zero") in the paper
    d.vx -= params.drag * s.vx;
    d.vy -= params.drag * s.vy;
  }
  d.vz = (u.tau1 + w.tau_d1) * cth / m - params.gravity + w.fz / m;
  d.theta = s.theta_rate;
  d.theta_rate = (u.tau3 + w.tau_d3) / params.iy;
  if (params.model == PlantModel::kLevelK) {
    d.psi = u.yaw_rate;
    d.psi_rate = 0.0;
  } else {
    d.psi = s.psi_rate;
    d.psi_rate = (u.tau4 + w.tau_d4) / params.iz;
  }
  return d;
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// sin/cos of the angles of RK4's stages: an angle with the same bits as an earlier stage's
/// (the heading of stages 2 and 3 under a constant yaw rate) reuses that stage's values.
class StageTrig {
 public:
  memo::SinCos Of(double a) {
    for (int i = 0; i < n_; ++i) {
      if (SameBits(a, arg_[i])) return val_[i];
    }
    const memo::SinCos v{std::sin(a), std::cos(a)};
    arg_[n_] = a;
    val_[n_] = v;
    ++n_;
    return v;
  }
  /// The first stage's angle: from the thread's memo (the controller took sin/cos of the same
  /// measured heading and pitch this step).
  memo::SinCos First(double a) {
    const memo::SinCos v = memo::SinCosOf(a);
    arg_[0] = a;
    val_[0] = v;
    n_ = 1;
    return v;
  }

 private:
  double arg_[4]{};
  memo::SinCos val_[4]{};
  int n_{0};
};
}  // namespace

PlantDerivative Plant::Derivative(const PlantState& s, const Command& u, const Wrench& w) const {
  return DerivativeOf(params_, s, u, w, memo::SinCosOf(s.psi), memo::SinCosOf(s.theta));
}

void Plant::Step(const PlantInput& in, double dt, PlantState* state) const {
  const Command& u = in.command;
  const Vec y = ToVec(*state);
  const Tick k = state->tick;
  StageTrig psi, theta;
  const Vec k1 = ToVec(DerivativeOf(params_, *state, u, in.disturbance.start,
                                    psi.First(state->psi), theta.First(state->theta)));
  const Vec y2 = y + (0.5 * dt) * k1;
  const PlantState s2 = FromVec(y2, k);
  const Vec k2 = ToVec(
      DerivativeOf(params_, s2, u, in.disturbance.mid, psi.Of(s2.psi), theta.Of(s2.theta)));
  const Vec y3 = y + (0.5 * dt) * k2;
  const PlantState s3 = FromVec(y3, k);
  const Vec k3 = ToVec(
      DerivativeOf(params_, s3, u, in.disturbance.mid, psi.Of(s3.psi), theta.Of(s3.theta)));
  const Vec y4 = y + dt * k3;
  const PlantState s4 = FromVec(y4, k);
  const Vec k4 = ToVec(
      DerivativeOf(params_, s4, u, in.disturbance.end, psi.Of(s4.psi), theta.Of(s4.theta)));
  const Vec next = y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  *state = FromVec(next, k + 1);
  if (params_.model == PlantModel::kLevelK) state->psi_rate = u.yaw_rate;
}

}  // namespace quadsmc::plant
