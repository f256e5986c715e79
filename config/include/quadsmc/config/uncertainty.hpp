#pragma once
/// The `uncertainty:` block: realism the paper leaves out, every option off by default (the
/// paper scenario). Model error between the controllers and the plant, what the controllers
/// measure (a delay of whole steps, seeded white noise per state), the plant's actuators (limits
/// and a first-order lag on u1 and the yaw rate) and random draws of the disturbance's
/// amplitudes and phases. Every random value comes from scenario.random_seed through
/// UncertaintyHash (a counter-based generator: a value depends on the seed and on what it is
/// for, never on the order of the calls), so a `sim` and a `launch` of the same file draw the
/// same numbers in whichever process needs them. docs/robustness.md.
#include <cstdint>
#include <vector>

#include "quadsmc/config.hpp"
#include "quadsmc/disturbance/disturbance.hpp"

namespace quadsmc::config {

/// The controllers' model of the vehicle: plant value x factor (1: exact).
struct ModelErrorBlock {
  double mass_factor{1.0};
  double iy_factor{1.0};
  double iz_factor{1.0};
  template <class A>
  void Visit(A& a) {
    a("mass_factor", mass_factor);
    a("iy_factor", iy_factor);
    a("iz_factor", iz_factor);
  }
};

/// Standard deviations of the white measurement noise, per state (0: none).
struct NoiseBlock {
  double position{0};    // x, y, z [m]
  double velocity{0};    // vx, vy, vz [m/s]
  double theta{0};       // [rad]
  double theta_rate{0};  // [rad/s]
  double psi{0};         // [rad]
  double psi_rate{0};    // [rad/s]
  template <class A>
  void Visit(A& a) {
    a("position", position);
    a("velocity", velocity);
    a("theta", theta);
    a("theta_rate", theta_rate);
    a("psi", psi);
    a("psi_rate", psi_rate);
  }
};

/// What every controller sees of PlantState(k): the state of step k - delay_steps (the initial
/// one before that), plus noise. Guidance and the monitor see the true state.
struct SensorBlock {
  std::int32_t delay_steps{0};
  NoiseBlock noise;
  template <class A>
  void Visit(A& a) {
    a("delay_steps", delay_steps);
    a("noise", noise);
  }
  [[nodiscard]] bool ideal() const;
};

/// The plant's actuators on the applied command: each of u1 and the yaw rate is limited to
/// |.| <= limit (0: none), then follows a first-order lag of time constant tau (0: none).
struct ActuatorBlock {
  double u1_limit{0};        // [m/s^2]
  double u1_tau_s{0};        // [s]
  double yaw_rate_limit{0};  // [rad/s]
  double yaw_rate_tau_s{0};  // [s]
  template <class A>
  void Visit(A& a) {
    a("u1_limit", u1_limit);
    a("u1_tau_s", u1_tau_s);
    a("yaw_rate_limit", yaw_rate_limit);
    a("yaw_rate_tau_s", yaw_rate_tau_s);
  }
  [[nodiscard]] bool ideal() const;
};

/// Random draws of the disturbance, once per run: every sinusoid's amplitude is multiplied by a
/// uniform draw in [amplitude_min, amplitude_max] and its phase shifted by a uniform draw in
/// [-phase_spread, phase_spread].
struct DisturbanceDrawBlock {
  double amplitude_min{1.0};
  double amplitude_max{1.0};
  double phase_spread{0};  // [rad]
  template <class A>
  void Visit(A& a) {
    a("amplitude_min", amplitude_min);
    a("amplitude_max", amplitude_max);
    a("phase_spread", phase_spread);
  }
  [[nodiscard]] bool ideal() const;
};

struct UncertaintyBlock {
  ModelErrorBlock model;
  SensorBlock sensor;
  ActuatorBlock actuator;
  DisturbanceDrawBlock disturbance;
  template <class A>
  void Visit(A& a) {
    a("model", model);
    a("sensor", sensor);
    a("actuator", actuator);
    a("disturbance", disturbance);
  }
  /// Range problems, paths relative to the block ("sensor.delay_steps").
  [[nodiscard]] std::vector<FieldError> Validate() const;
};

/// What a random value is for (the streams of UncertaintyHash).
enum class UncertaintyStream : std::uint64_t { kNoise = 1, kAmplitude = 2, kPhase = 3 };

/// A 64-bit value of (seed, stream, a, b), well mixed (splitmix64 rounds).
[[nodiscard]] std::uint64_t UncertaintyHash(std::uint64_t seed, UncertaintyStream stream,
                                            std::uint64_t a, std::uint64_t b);
/// Uniform in [0, 1) and standard normal (Box-Muller on two hashes) of the same arguments.
[[nodiscard]] double UncertaintyUniform(std::uint64_t seed, UncertaintyStream stream,
                                        std::uint64_t a, std::uint64_t b);
[[nodiscard]] double UncertaintyGauss(std::uint64_t seed, UncertaintyStream stream,
                                      std::uint64_t a, std::uint64_t b);

/// Applies the disturbance draws of `u` (seeded by `seed`) to every sinusoid of *d; a no-op when
/// they are ideal.
void DrawDisturbance(const DisturbanceDrawBlock& u, std::uint64_t seed,
                     disturbance::DisturbanceParams* d);

}  // namespace quadsmc::config
