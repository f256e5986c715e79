#pragma once
/// Suboptimal second-order sliding mode (Bartolini, Ferrara, Usai 1998), the paper's (21)/(23).
///
/// For sigma' = sigma_dot, sigma_dot' = f + g nu with |f| <= F, 0 < G1 <= |g| <= G2:
///   nu = -alpha V_M sign(g) sign(sigma - sigma_M / 2)
///   alpha = alpha*  if (sigma - sigma_M/2)(sigma_M - sigma) > 0, 1 otherwise
/// sigma_M is the signed last extremal value of sigma, detected in discrete time as the previous
/// sample when successive increments change sign (docs/reproduction.md#ssosm). With alpha* = 1 this is the
/// paper's (23) and the gain condition reads V_M > 2F (E17). The control integral
/// u_tilde = integral nu dt is integrated exactly under a zero-order hold on nu.
namespace quadsmc::controller {

struct SsosmParams {
  double gamma{10.0};      // V_M [units of sigma / s^2]
  double alpha_star{1.0};  // in (0, 1]; 1 reproduces (23)
  double deadband{0.0};    // eta: accept an increment sign change only if |d| > eta (0 = off)
};

struct SsosmState {
  double sigma_max{0};  // sigma_M, the last extremum (signed), initialised to sigma(t0)
  double s_prev{0};     // previous sample of sigma
  double d_prev{0};     // last non-zero increment
  double u_tilde{0};    // integral of nu
};

struct SsosmOutput {
  double nu{0};          // auxiliary control (derivative of u_tilde)
  double u_tilde{0};     // value to apply this step (before this step's update)
  bool extremum{false};  // an extremum of sigma was detected at the previous sample
};

/// Resets the extremum detector at sigma (t0, or a phase switch); keeps u_tilde unless asked.
SsosmState MakeSsosmState(double sigma, double u_tilde = 0.0);

/// One step of period h: detects extrema, computes nu, advances u_tilde by h nu.
SsosmOutput SsosmStep(const SsosmParams& p, double sigma, double sign_g, double h,
                      SsosmState* s);

inline double Sgn(double v) { return (v > 0) - (v < 0); }

}  // namespace quadsmc::controller
