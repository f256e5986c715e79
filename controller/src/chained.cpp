#include "quadsmc/controller/chained.hpp"

#include <cmath>

#include "quadsmc/memo_math.hpp"

namespace quadsmc::controller {
namespace {
constexpr double kPi = 3.141592653589793;
}

double WrapAngle(double a) {
  double w = std::remainder(a, 2.0 * kPi);  // [-pi, pi]
  if (w <= -kPi) w += 2.0 * kPi;
  return w;
}

Chained ToChained(const PlantState& s, const Reference& r, double drag) {
  Chained c;
  c.x0 = WrapAngle(s.psi - r.psi);
  // eps = R(psi*)^T (v - v*). Written out so that psi* = 0 (cos = 1, sin = 0) reproduces the
  // paper's world-frame arithmetic exactly: 1 * e + 0 * e' == e.
  const memo::SinCos ref = memo::SinCosOf(r.psi);
  const double cp = ref.cos;
  const double sp = ref.sin;
  const double ex = s.vx - r.vx;
  const double ey = s.vy - r.vy;
  const double ef = cp * ex + sp * ey;
  const double el = cp * ey - sp * ex;
  const memo::SinCos x0 = memo::SinCosOf(c.x0);
  const double sx0 = x0.sin;
  const double cx0 = x0.cos;
  c.sx0 = sx0;
  c.cx0 = cx0;
  c.x1 = ef * sx0 - el * cx0;
  c.x2 = ef * cx0 + el * sx0;
  c.d2 = 1.0;
  double ax = r.ax;
  double ay = r.ay;
  if (drag != 0.0) {
    ax += drag * r.vx;
    ay += drag * r.vy;
  }
  c.a_f = cp * ax + sp * ay;
  c.a_l = cp * ay - sp * ax;
  return c;
}

void VelocityFromChained(double psi, const Reference& r, double x1, double x2, double* vx,
                         double* vy) {
  // v - v* = R(psi*) eps with eps from (x1, x2); R(psi*) R(x0) = R(psi* + x0), so in world
  // components the body direction psi* + x0 appears (for psi* = 0 exactly the paper's E24 map).
  const double x0 = WrapAngle(psi - r.psi);
  const double h = x0 + r.psi;
  const double sh = std::sin(h);
  const double ch = std::cos(h);
  *vx = r.vx + x1 * sh + x2 * ch;
  *vy = r.vy - x1 * ch + x2 * sh;
}

}  // namespace quadsmc::controller
