#include "quadsmc/guidance/guidance.hpp"

#include <algorithm>
#include <cmath>

namespace quadsmc::guidance {
namespace {
constexpr double kTwoPi = 6.283185307179586;
}

std::vector<FieldError> GuidanceParams::Validate() const {
  std::vector<FieldError> e;
  Require(&e, sine_heading.speed >= 0, "sine_heading.speed", ">= 0", sine_heading.speed);
  Require(&e, sine_heading.amplitude >= 0, "sine_heading.amplitude", ">= 0",
          sine_heading.amplitude);
  Require(&e, sine_heading.frequency_hz >= 0, "sine_heading.frequency_hz", ">= 0",
          sine_heading.frequency_hz);
  return e;
}

double GuidanceParams::MinAbsCosPsi() const {
  if (law == GuidanceLaw::kConstant) return std::fabs(std::cos(constant.psi));
  // psi* sweeps [psi0 - A, psi0 + A]; |cos| is smallest at an end or where it crosses pi/2 + n pi.
  const double lo = sine_heading.psi0 - sine_heading.amplitude;
  const double hi = sine_heading.psi0 + sine_heading.amplitude;
  const double half_pi = kTwoPi / 4.0;
  const double n = std::ceil((lo - half_pi) / (kTwoPi / 2.0));
  if (half_pi + n * (kTwoPi / 2.0) <= hi) return 0.0;
  return std::min(std::fabs(std::cos(lo)), std::fabs(std::cos(hi)));
}

Guidance::Guidance(GuidanceParams params) : params_(params) {
  ThrowIfAny(params_.Validate(), "guidance");
}

Reference Guidance::Step(const GuidanceInput& in, double /*dt*/, GuidanceState* /*state*/) const {
  Reference r;
  r.tick = in.tick;
  if (params_.law == GuidanceLaw::kConstant) {
    r.vx = params_.constant.vx;
    r.vy = params_.constant.vy;
    r.psi = params_.constant.psi;
    r.theta = params_.constant.theta;
    return r;
  }
  const SineHeadingLaw& p = params_.sine_heading;
  const double w = kTwoPi * p.frequency_hz;
  const double sw = std::sin(w * in.t);
  const double cw = std::cos(w * in.t);
  r.psi = p.psi0 + p.amplitude * sw;
  r.psi_rate = p.amplitude * w * cw;
  r.psi_accel = -p.amplitude * w * w * sw;
  const double cp = std::cos(r.psi);
  const double sp = std::sin(r.psi);
  r.vx = p.speed * cp;
  r.vy = p.speed * sp;
  r.ax = -p.speed * sp * r.psi_rate;
  r.ay = p.speed * cp * r.psi_rate;
  return r;
}

}  // namespace quadsmc::guidance
