#include "quadsmc/controller/chained.hpp"

#include <cmath>

namespace quadsmc::controller {
namespace {
constexpr double kPi = 3.141592653589793;
}

double WrapAngle(double a) {
  double w = std::remainder(a, 2.0 * kPi);  // [-pi, pi]
  if (w <= -kPi) w += 2.0 * kPi;
  return w;
}

Chained ToChained(const PlantState& s, const Reference& r) {
  Chained c;
  c.x0 = WrapAngle(s.psi - r.psi);
  const double ex = s.vx - r.vx;
  const double ey = s.vy - r.vy;
  const double sx0 = std::sin(c.x0);
  const double cx0 = std::cos(c.x0);
  c.x1 = ex * sx0 - ey * cx0;
  c.x2 = ex * cx0 + ey * sx0;
  c.d2 = std::cos(r.psi);
  return c;
}

void VelocityFromChained(double psi, const Reference& r, double x1, double x2, double* vx,
                         double* vy) {
  const double x0 = WrapAngle(psi - r.psi);
  const double sx0 = std::sin(x0);
  const double cx0 = std::cos(x0);
  *vx = r.vx + x1 * sx0 + x2 * cx0;
  *vy = r.vy - x1 * cx0 + x2 * sx0;
}

}  // namespace quadsmc::controller
