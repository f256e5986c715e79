#include "quadsmc/sim/uncertainty.hpp"

#include <algorithm>
#include <cmath>

namespace quadsmc::sim {
namespace {

double Limit(double v, double limit) { return limit > 0 ? std::clamp(v, -limit, limit) : v; }
double LagGain(double tau, double dt) { return tau > 0 ? 1.0 - std::exp(-dt / tau) : 1.0; }

}  // namespace

Sensor::Sensor(const config::SensorBlock& params, std::uint64_t seed)
    : p_(params),
      seed_(seed),
      ideal_(params.ideal()),
      ring_(static_cast<std::size_t>(std::max(0, params.delay_steps)) + 1) {
  for (PlantState& s : ring_) s.tick = -1;
}

const PlantState& Sensor::Measure(const PlantState& truth) {
  if (ideal_) return truth;
  const auto n = static_cast<Tick>(ring_.size());
  ring_[static_cast<std::size_t>(truth.tick % n)] = truth;
  // The newest stored state at or before k - delay, else the oldest stored one (the start).
  const Tick want = truth.tick - p_.delay_steps;
  const PlantState* best = nullptr;
  const PlantState* oldest = &truth;
  for (const PlantState& s : ring_) {
    if (s.tick < 0) continue;
    if (s.tick <= want && (best == nullptr || s.tick > best->tick)) best = &s;
    if (s.tick < oldest->tick) oldest = &s;
  }
  out_ = best != nullptr ? *best : *oldest;
  out_.tick = truth.tick;
  const config::NoiseBlock& nz = p_.noise;
  const std::pair<double*, double> fields[] = {
      {&out_.x, nz.position},      {&out_.y, nz.position},     {&out_.z, nz.position},
      {&out_.vx, nz.velocity},     {&out_.vy, nz.velocity},    {&out_.vz, nz.velocity},
      {&out_.theta, nz.theta},     {&out_.theta_rate, nz.theta_rate},
      {&out_.psi, nz.psi},         {&out_.psi_rate, nz.psi_rate}};
  for (std::size_t i = 0; i < std::size(fields); ++i) {
    if (fields[i].second == 0) continue;
    *fields[i].first += fields[i].second * config::UncertaintyGauss(
                                               seed_, config::UncertaintyStream::kNoise,
                                               static_cast<std::uint64_t>(truth.tick), i);
  }
  return out_;
}

Actuator::Actuator(const config::ActuatorBlock& params, double dt)
    : p_(params),
      ideal_(params.ideal()),
      a_u1_(LagGain(params.u1_tau_s, dt)),
      a_yaw_(LagGain(params.yaw_rate_tau_s, dt)) {}

const Command& Actuator::Apply(const Command& c) {
  if (ideal_) return c;
  const double u1 = Limit(c.forward_accel, p_.u1_limit);
  const double yaw = Limit(c.yaw_rate, p_.yaw_rate_limit);
  if (!started_) {
    out_ = c;
    out_.forward_accel = u1;
    out_.yaw_rate = yaw;
    started_ = true;
    return out_;
  }
  const double u1_prev = out_.forward_accel;
  const double yaw_prev = out_.yaw_rate;
  out_ = c;
  out_.forward_accel = u1_prev + a_u1_ * (u1 - u1_prev);
  out_.yaw_rate = yaw_prev + a_yaw_ * (yaw - yaw_prev);
  return out_;
}

}  // namespace quadsmc::sim
