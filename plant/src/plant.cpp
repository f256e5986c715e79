#include "quadsmc/plant/plant.hpp"

#include <Eigen/Core>
#include <cmath>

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

PlantDerivative Plant::Derivative(const PlantState& s, const Command& u, const Wrench& w) const {
  const double m = params_.mass;
  const double cpsi = std::cos(s.psi);
  const double spsi = std::sin(s.psi);
  const double cth = std::cos(s.theta);
  const double sth = std::sin(s.theta);
  PlantDerivative d{};
  d.x = s.vx;
  d.y = s.vy;
  d.z = s.vz;
  const double thrust_dist_horizontal = w.tau_d1 * sth / m;  // d_x = tau_d1 c_psi s_theta / m
  d.vx = u.forward_accel * cpsi + thrust_dist_horizontal * cpsi + w.fx / m;
  d.vy = u.forward_accel * spsi + thrust_dist_horizontal * spsi + w.fy / m;
  if (params_.drag != 0.0) {  // an optional model term: absent (not "times zero") in the paper
    d.vx -= params_.drag * s.vx;
    d.vy -= params_.drag * s.vy;
  }
  d.vz = (u.tau1 + w.tau_d1) * cth / m - params_.gravity + w.fz / m;
  d.theta = s.theta_rate;
  d.theta_rate = (u.tau3 + w.tau_d3) / params_.iy;
  if (params_.model == PlantModel::kLevelK) {
    d.psi = u.yaw_rate;
    d.psi_rate = 0.0;
  } else {
    d.psi = s.psi_rate;
    d.psi_rate = (u.tau4 + w.tau_d4) / params_.iz;
  }
  return d;
}

void Plant::Step(const PlantInput& in, double dt, PlantState* state) const {
  const Command& u = in.command;
  const Vec y = ToVec(*state);
  const Tick k = state->tick;
  const Vec k1 = ToVec(Derivative(*state, u, in.disturbance.start));
  const Vec y2 = y + (0.5 * dt) * k1;
  const Vec k2 = ToVec(Derivative(FromVec(y2, k), u, in.disturbance.mid));
  const Vec y3 = y + (0.5 * dt) * k2;
  const Vec k3 = ToVec(Derivative(FromVec(y3, k), u, in.disturbance.mid));
  const Vec y4 = y + dt * k3;
  const Vec k4 = ToVec(Derivative(FromVec(y4, k), u, in.disturbance.end));
  const Vec next = y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  *state = FromVec(next, k + 1);
  if (params_.model == PlantModel::kLevelK) state->psi_rate = u.yaw_rate;
}

}  // namespace quadsmc::plant
