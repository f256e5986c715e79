#pragma once
/// The nonholonomic (chained) coordinates of Section III, written in the desired-heading frame
/// (docs/guidance.md, section 2). With e = v - v* the world velocity error and R(psi*) the
/// rotation by psi*, eps = R(psi*)^T e = (eps_f, eps_l) is the error along and to the left of psi*:
///   x0 = wrap(psi - psi*)                                   (E25: wrapped to (-pi, pi])
///   x1 = eps_f s_x0 - eps_l c_x0      = -(lateral body-frame velocity error)
///   x2 = eps_f c_x0 + eps_l s_x0      =   forward body-frame velocity error
///   d2 = 1: u1 enters x2' with unit gain and x1' not at all (the paper's world-frame version had
///        d2 = cos psi* and a term -u1 sin psi* in x1', which made every psi* != 0 diverge).
/// For psi* = 0 the rotation is the identity and, computed as below (cos 0 = 1, sin 0 = 0), the
/// states are bit-identical to the paper's world-frame formulas.
///
/// Error dynamics (Level K, psi' = psi*' + u0, plant drag D >= 0, disturbance d in W):
///   x0' = u0
///   x1' = psi' x2 - a_f s_x0 + a_l c_x0 - D x1 + (R^T d) . (s_x0, -c_x0)
///   x2' = u1 - psi' x1 - a_f c_x0 - a_l s_x0 - D x2 + (R^T d) . (c_x0, s_x0)
/// where (a_f, a_l) = R(psi*)^T (v*' + D v*) is the required acceleration in the heading frame;
/// a flyable reference has a_l = 0 (guidance/include/quadsmc/guidance/guidance.hpp). The psi*'
/// coupling of the rotating frame, -psi*' J eps, is the psi*' part of psi' x2 and psi' x1 above.
#include "quadsmc/types.hpp"

namespace quadsmc::controller {

struct Chained {
  double x0{0}, x1{0}, x2{0};
  double sx0{0}, cx0{1};  // sin x0, cos x0
  double d2{1};
  double a_f{0};  // required acceleration along psi* [m/s^2]
  double a_l{0};  // required acceleration to the left of psi* [m/s^2] (0 when flyable)
};

/// Wraps an angle to (-pi, pi].
double WrapAngle(double a);

/// `drag` is the plant's linear drag D [1/s] (0 in the paper).
Chained ToChained(const PlantState& s, const Reference& r, double drag = 0.0);

/// Inverse map at one instant: the world velocity that has chained states (x1, x2) for heading
/// psi (used to turn the paper's initial [x0, x1, x2](0) into a plant initial velocity, E24).
void VelocityFromChained(double psi, const Reference& r, double x1, double x2, double* vx,
                         double* vy);

}  // namespace quadsmc::controller
