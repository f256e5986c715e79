#pragma once
/// Quadrotor plant of the paper in the reduced form (3), roll held at zero.
///
/// Level K (default, docs/reproduction.md errata E3/E20): u1 is applied directly as the forward acceleration along the
/// heading and the yaw rate is commanded (psi_dot = psi_dot* + u0, an ideal inner yaw loop):
///   vx' = u1 c_psi + tau_d1 c_psi s_theta / m + fx / m - D vx
///   vy' = u1 s_psi + tau_d1 s_psi s_theta / m + fy / m - D vy
/// (D >= 0: optional linear horizontal drag [1/s], 0 in the paper; with D > 0 straight flight
/// needs u1 = D V along the course, so the heading points along the velocity, docs/guidance.md)
///   vz' = (tau1 + tau_d1) c_theta / m - g + fz / m          (gravity kept, E2)
///   theta'' = (tau3 + tau_d3) / Iy                          (7c)
///   psi' = yaw_rate                                          (Level K)
///   psi'' = (tau4 + tau_d4) / Iz                            (Level D: yaw through tau4)
/// Integrated by fixed-step RK4; the command is held over the step, the disturbance is sampled at
/// t_k, t_k + h/2 and t_k + h.
#include <vector>

#include "quadsmc/config.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::plant {

enum class PlantModel { kLevelK, kLevelD };

struct PlantParams {
  PlantModel model{PlantModel::kLevelK};
  double mass{0.5};        // m [kg], Table I
  double ix{1.5e-3};       // roll inertia [kg m^2], Table I (unused: roll held at zero)
  double iy{1.5e-3};       // pitch inertia [kg m^2], Table I
  double iz{2.8e-3};       // yaw inertia [kg m^2], Table I
  double arm_length{8.84e-2};  // L [m], Table I (unused by the reduced model)
  double gravity{9.81};    // g [m/s^2]
  double drag{0.0};        // D: linear horizontal drag [1/s] (not in the paper)

  template <class A>
  void Visit(A& a) {
    static constexpr EnumName<PlantModel> kModels[] = {{"level_k", PlantModel::kLevelK},
                                                       {"level_d", PlantModel::kLevelD}};
    a.Enum("model", model, kModels);
    a("mass", mass);
    a("ix", ix);
    a("iy", iy);
    a("iz", iz);
    a("arm_length", arm_length);
    a("gravity", gravity);
    a("drag", drag);
  }
  [[nodiscard]] std::vector<FieldError> Validate() const;
};

struct PlantInput {
  Command command;
  DisturbanceSample disturbance;
};

/// d/dt of the plant state, in the PlantState layout (tick unused).
struct PlantDerivative {
  double x, y, z, vx, vy, vz, theta, theta_rate, psi, psi_rate;
};

class Plant {
 public:
  explicit Plant(PlantParams params);  // throws ConfigError
  [[nodiscard]] const PlantParams& params() const { return params_; }

  [[nodiscard]] PlantDerivative Derivative(const PlantState& s, const Command& u,
                                           const Wrench& w) const;
  /// Integrates one step of length dt [s] from *state (tick k) to tick k+1.
  void Step(const PlantInput& in, double dt, PlantState* state) const;

 private:
  PlantParams params_;
};

}  // namespace quadsmc::plant
