#pragma once
/// Shared value types of quadsmc: the data exchanged between the component libraries.
///
/// Frames: world frame W is the paper's fixed triad (x_W forward, y_W left, z_W up), SI units.
/// Time is an integer step counter (`Tick`); the simulated time of step k is k * tick_ns * 1e-9 s.
#include <cstdint>

namespace quadsmc {

using Tick = std::int64_t;

/// Simulated time of step `k` for a base period of `tick_ns` nanoseconds [s].
inline double TimeOf(Tick k, std::int64_t tick_ns) {
  return static_cast<double>(k * tick_ns) * 1e-9;
}

/// Measured (true) plant state at a step. Paper eq. (3), roll held at zero.
struct PlantState {
  Tick tick{0};
  double x{0}, y{0}, z{0};        // position p in W [m]
  double vx{0}, vy{0}, vz{0};     // velocity in W [m/s] (x_l, y_l, z_l of eq. 6)
  double theta{0};                // pitch [rad]
  double theta_rate{0};           // pitch rate [rad/s]
  double psi{0};                  // yaw / heading [rad] (not wrapped: the plant integrates it)
  double psi_rate{0};             // yaw rate [rad/s] (a state only in Level D)
};

/// Actuation command applied by the plant over one step (zero-order hold).
struct Command {
  Tick tick{0};
  double yaw_rate{0};     // Level K: psi_dot = psi_dot* + u0 [rad/s]
  double forward_accel{0};// u1 = v_dot, applied along the heading [m/s^2]
  double tau1{0};         // total thrust [N]
  double tau3{0};         // pitch moment [N m]
  double tau4{0};         // yaw moment [N m] (Level D only)
};

/// The command the plant applied at a step and whose it was (variant -1: none yet, or a held
/// command). PlantState(k) carries the one applied at step k-1 (its applied_* fields).
struct AppliedCommand {
  std::int32_t variant{-1};
  Command command;
};

/// Reference produced by the velocity guidance law at a step.
struct Reference {
  Tick tick{0};
  double vx{0}, vy{0};           // desired velocity x_dot*, y_dot* in W [m/s]
  double ax{0}, ay{0};           // desired acceleration x_ddot*, y_ddot* in W [m/s^2]
  double psi{0};                 // desired heading psi* [rad]
  double psi_rate{0};            // psi_dot* [rad/s]
  double psi_accel{0};           // psi_ddot* [rad/s^2]
  double theta{0};               // desired pitch theta* [rad]
  double theta_rate{0};          // theta_dot* [rad/s]
  double theta_accel{0};         // theta_ddot* [rad/s^2]
};

/// Disturbance values at one instant. Matched terms of eq. (1)-(3) plus an unmatched wind force.
struct Wrench {
  double tau_d1{0};              // force along the thrust axis z_B [N]
  double tau_d2{0};              // roll moment [N m] (no effect: roll is held at zero)
  double tau_d3{0};              // pitch moment [N m]
  double tau_d4{0};              // yaw moment [N m] (Level D only)
  double fx{0}, fy{0}, fz{0};    // unmatched world-frame force (wind) [N]
};

/// Disturbance over one step [t_k, t_k + h]: values at the RK4 sample instants.
struct DisturbanceSample {
  Tick tick{0};
  Wrench start;                  // at t_k
  Wrench mid;                    // at t_k + h/2
  Wrench end;                    // at t_k + h
};

/// Controller phase (paper section IV plus the guards of docs/reproduction.md#terminal-phase).
enum class Phase : std::int32_t {
  kPreliminary = 0,  // x0(t0) = 0: open-loop u0* moves x0 away from zero (assumption A3)
  kNormal = 1,       // the paper's law
  kTerminal = 2,     // |x0| < eps0 or x0 changed sign: s1 := 0, alpha1 := 0
};

/// Sliding-mode internals of one controller step (what the monitor logs).
struct SlidingTelemetry {
  Tick tick{0};
  double x0{0}, x1{0}, x2{0};    // chained states (7a) [rad, m/s, m/s]
  double z1{0};                  // x1 / x0 [m/s/rad]
  double s1{0}, s2{0};           // sliding variables (13) [m/s]
  double s2dot{0};               // backward difference of s2 [m/s^2] (0 at the first step)
  double alpha1{0};              // virtual control (14) [m/s]
  double u0{0};                  // (12) [rad/s]
  double u1{0};                  // (17) [m/s^2]
  double u1_bar{0};              // (18) [m/s^2]
  double u1_tilde{0};            // SSOSM component [m/s^2]
  double nu{0};                  // d(u1_tilde)/dt (23) [m/s^3]
  double sigma_max{0};           // last extremal value of s2 (signed) [m/s]
  double delta1_hat{0};          // Fourier estimate of Delta1
  double delta2_hat{0};          // Fourier estimate of lumped Delta2_bar
  double d2{1};                  // cos(psi*)
  Phase phase{Phase::kNormal};
};

}  // namespace quadsmc
