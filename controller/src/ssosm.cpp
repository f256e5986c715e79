#include "quadsmc/controller/ssosm.hpp"

#include <cmath>

namespace quadsmc::controller {

SsosmState MakeSsosmState(double sigma, double u_tilde) {
  SsosmState s;
  s.sigma_max = sigma;
  s.s_prev = sigma;
  s.d_prev = 0.0;
  s.u_tilde = u_tilde;
  return s;
}

SsosmOutput SsosmStep(const SsosmParams& p, double sigma, double sign_g, double h,
                      SsosmState* s) {
  SsosmOutput out;
  const double d = sigma - s->s_prev;
  const bool significant = std::fabs(d) > p.deadband;
  if (significant && s->d_prev != 0.0 && d * s->d_prev < 0.0) {
    s->sigma_max = s->s_prev;  // the extremum happened at t_{k-1}
    out.extremum = true;
  }
  if (significant && d != 0.0) s->d_prev = d;
  s->s_prev = sigma;
  const double e = sigma - 0.5 * s->sigma_max;
  const double alpha = (e * (s->sigma_max - sigma) > 0.0) ? p.alpha_star : 1.0;
  out.nu = -alpha * p.gamma * sign_g * Sgn(e);
  out.u_tilde = s->u_tilde;
  s->u_tilde += h * out.nu;
  return out;
}

}  // namespace quadsmc::controller
