#include "quadsmc/config/uncertainty.hpp"

#include <cmath>
#include <iterator>
#include <utility>

namespace quadsmc::config {
namespace {

std::uint64_t Mix(std::uint64_t z) {  // splitmix64's finaliser
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

void NonNegative(std::vector<FieldError>* e, const std::string& path, double v) {
  Require(e, std::isfinite(v) && v >= 0, path, ">= 0", v);
}

}  // namespace

bool SensorBlock::ideal() const {
  return delay_steps == 0 && noise.position == 0 && noise.velocity == 0 && noise.theta == 0 &&
         noise.theta_rate == 0 && noise.psi == 0 && noise.psi_rate == 0;
}

bool ActuatorBlock::ideal() const {
  return u1_limit == 0 && u1_tau_s == 0 && yaw_rate_limit == 0 && yaw_rate_tau_s == 0;
}

bool DisturbanceDrawBlock::ideal() const {
  return amplitude_min == 1.0 && amplitude_max == 1.0 && phase_spread == 0;
}

std::vector<FieldError> UncertaintyBlock::Validate() const {
  std::vector<FieldError> e;
  const std::pair<const char*, double> factors[] = {{"model.mass_factor", model.mass_factor},
                                                    {"model.iy_factor", model.iy_factor},
                                                    {"model.iz_factor", model.iz_factor}};
  for (const auto& [path, v] : factors) {
    Require(&e, std::isfinite(v) && v >= 0.1 && v <= 10, path, "in [0.1, 10]", v);
  }
  Require(&e, sensor.delay_steps >= 0 && sensor.delay_steps <= 10000, "sensor.delay_steps",
          "in [0, 10000]", sensor.delay_steps);
  NonNegative(&e, "sensor.noise.position", sensor.noise.position);
  NonNegative(&e, "sensor.noise.velocity", sensor.noise.velocity);
  NonNegative(&e, "sensor.noise.theta", sensor.noise.theta);
  NonNegative(&e, "sensor.noise.theta_rate", sensor.noise.theta_rate);
  NonNegative(&e, "sensor.noise.psi", sensor.noise.psi);
  NonNegative(&e, "sensor.noise.psi_rate", sensor.noise.psi_rate);
  NonNegative(&e, "actuator.u1_limit", actuator.u1_limit);
  NonNegative(&e, "actuator.u1_tau_s", actuator.u1_tau_s);
  NonNegative(&e, "actuator.yaw_rate_limit", actuator.yaw_rate_limit);
  NonNegative(&e, "actuator.yaw_rate_tau_s", actuator.yaw_rate_tau_s);
  NonNegative(&e, "disturbance.amplitude_min", disturbance.amplitude_min);
  Require(&e, std::isfinite(disturbance.amplitude_max) &&
                  disturbance.amplitude_max >= disturbance.amplitude_min,
          "disturbance.amplitude_max", ">= amplitude_min = " + Num(disturbance.amplitude_min),
          disturbance.amplitude_max);
  Require(&e, std::isfinite(disturbance.phase_spread) && disturbance.phase_spread >= 0 &&
                  disturbance.phase_spread <= 3.141592653589793,
          "disturbance.phase_spread", "in [0, pi]", disturbance.phase_spread);
  return e;
}

std::uint64_t UncertaintyHash(std::uint64_t seed, UncertaintyStream stream, std::uint64_t a,
                              std::uint64_t b) {
  return Mix(Mix(Mix(Mix(seed) ^ static_cast<std::uint64_t>(stream)) ^ a) ^ b);
}

double UncertaintyUniform(std::uint64_t seed, UncertaintyStream stream, std::uint64_t a,
                          std::uint64_t b) {
  return static_cast<double>(UncertaintyHash(seed, stream, a, b) >> 11) * 0x1.0p-53;
}

double UncertaintyGauss(std::uint64_t seed, UncertaintyStream stream, std::uint64_t a,
                        std::uint64_t b) {
  const double u1 = 1.0 - UncertaintyUniform(seed, stream, a, 2 * b);  // (0, 1]
  const double u2 = UncertaintyUniform(seed, stream, a, 2 * b + 1);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.141592653589793 * u2);
}

void DrawDisturbance(const DisturbanceDrawBlock& u, std::uint64_t seed,
                     disturbance::DisturbanceParams* d) {
  if (u.ideal()) return;
  std::vector<disturbance::Sinusoid>* channels[] = {&d->tau_d1, &d->tau_d2, &d->tau_d3,
                                                     &d->tau_d4, &d->wind_x, &d->wind_y,
                                                     &d->wind_z};  // in Channel order
  for (std::size_t c = 0; c < std::size(channels); ++c) {
    std::vector<disturbance::Sinusoid>& terms = *channels[c];
    for (std::size_t i = 0; i < terms.size(); ++i) {
      const std::uint64_t key = c;
      const double ua = UncertaintyUniform(seed, UncertaintyStream::kAmplitude, key, i);
      const double up = UncertaintyUniform(seed, UncertaintyStream::kPhase, key, i);
      terms[i].amplitude *= u.amplitude_min + (u.amplitude_max - u.amplitude_min) * ua;
      terms[i].phase += u.phase_spread * (2.0 * up - 1.0);
    }
  }
}

}  // namespace quadsmc::config
