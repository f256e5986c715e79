#pragma once
/// The nonholonomic (chained) coordinates of Section III:
///   x0 = wrap(psi - psi*)                                   (E25: wrapped to (-pi, pi])
///   x1 = (x_dot - x_dot*) s_x0 - (y_dot - y_dot*) c_x0
///   x2 = (x_dot - x_dot*) c_x0 + (y_dot - y_dot*) s_x0
///   d2 = c_psi c_x0 + s_psi s_x0 = cos(psi*)                (E6)
#include "quadsmc/types.hpp"

namespace quadsmc::controller {

struct Chained {
  double x0{0}, x1{0}, x2{0};
  double d2{1};
};

/// Wraps an angle to (-pi, pi].
double WrapAngle(double a);

Chained ToChained(const PlantState& s, const Reference& r);

/// Inverse map at one instant: the world velocity that has chained states (x1, x2) for heading
/// psi (used to turn the paper's initial [x0, x1, x2](0) into a plant initial velocity, E24).
void VelocityFromChained(double psi, const Reference& r, double x1, double x2, double* vx,
                         double* vy);

}  // namespace quadsmc::controller
