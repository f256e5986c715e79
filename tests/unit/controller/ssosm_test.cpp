// The SSOSM law alone (docs/reproduction.md#ssosm): finite-time convergence on a double integrator with a
// bounded drift, residual ~ h^2, and the signed extremum detector.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "quadsmc/controller/ssosm.hpp"

namespace quadsmc::controller {
namespace {

struct DoubleIntegratorRun {
  double reach_time{-1};      // first t after which |sigma| stays below 100 h^2
  double residual{0};         // max |sigma| over the last second
};

// GIVEN y1' = y2, y2' = f(t) + nu with |f| <= F = 1, V_M = 2.5 F (> 2F), controller at period h,
// plant integrated with 20 sub-steps per control step (nu held, f sampled at each sub-step).
DoubleIntegratorRun Simulate(double h, double t_end) {
  const SsosmParams p{2.5, 1.0, 0.0};
  double y1 = 1.0;
  double y2 = 0.0;
  SsosmState s = MakeSsosmState(y1);
  const int n = static_cast<int>(std::lround(t_end / h));
  const int sub = 20;
  const double hs = h / sub;
  DoubleIntegratorRun r;
  const double band = 100.0 * h * h;
  double last_exceed = 0.0;
  for (int k = 0; k < n; ++k) {
    const double t = k * h;
    const SsosmOutput o = SsosmStep(p, y1, 1.0, h, &s);
    for (int j = 0; j < sub; ++j) {
      const double tj = t + j * hs;
      const double f = 0.8 * std::sin(3.0 * tj) + 0.2;  // |f| <= 1
      // exact integration of the double integrator over the sub-step with constant accel
      const double a = f + o.nu;
      y1 += y2 * hs + 0.5 * a * hs * hs;
      y2 += a * hs;
    }
    const double tn = (k + 1) * h;
    if (std::fabs(y1) > band) last_exceed = tn;
    if (tn > t_end - 1.0) r.residual = std::max(r.residual, std::fabs(y1));
  }
  r.reach_time = last_exceed;
  return r;
}

TEST(Ssosm, DoubleIntegratorConvergesInFiniteTime) {
  // WHEN the law runs at h = 1 ms for 8 s
  const DoubleIntegratorRun r = Simulate(1e-3, 8.0);
  // THEN sigma enters a band of 100 h^2 and never leaves it, well before the end
  EXPECT_LT(r.reach_time, 5.0);
  EXPECT_LT(r.residual, 1e-4);
}

TEST(Ssosm, ResidualShrinksAboutAsHSquared) {
  const double r3 = Simulate(1e-3, 8.0).residual;
  const double r4 = Simulate(1e-4, 8.0).residual;
  ASSERT_GT(r4, 0.0);
  const double ratio = r3 / r4;  // h^2 scaling: 100
  EXPECT_GT(ratio, 30.0) << "r(1e-3) = " << r3 << ", r(1e-4) = " << r4;
  EXPECT_LT(ratio, 300.0) << "r(1e-3) = " << r3 << ", r(1e-4) = " << r4;
}

TEST(Ssosm, DetectorKeepsTheSignedLastExtremum) {
  const SsosmParams p{1.0, 1.0, 0.0};
  // GIVEN a sequence rising to a peak of 3 then falling to a trough of -2 then rising again
  const std::vector<double> seq = {1.0, 2.0, 3.0, 2.5, 1.0, -1.0, -2.0, -1.5, 0.0};
  SsosmState s = MakeSsosmState(seq[0]);
  EXPECT_EQ(s.sigma_max, 1.0);  // initialised to sigma(t0)
  std::vector<double> seen;
  for (double v : seq) {
    SsosmStep(p, v, 1.0, 1e-3, &s);
    seen.push_back(s.sigma_max);
  }
  // THEN the peak is recognised one sample late (at 2.5) and the trough too (at -1.5)
  EXPECT_EQ(seen[2], 1.0);
  EXPECT_EQ(seen[3], 3.0);
  EXPECT_EQ(seen[6], 3.0);
  EXPECT_EQ(seen[7], -2.0);  // signed: the trough, not max |sigma|
  EXPECT_EQ(seen[8], -2.0);
}

TEST(Ssosm, FlatStepsAreIgnoredAndDeadbandSuppressesWiggles) {
  SsosmParams p{1.0, 1.0, 0.0};
  SsosmState s = MakeSsosmState(0.0);
  for (double v : {1.0, 2.0, 2.0, 2.0, 1.0}) SsosmStep(p, v, 1.0, 1e-3, &s);
  EXPECT_EQ(s.sigma_max, 2.0);  // the flat top counts as one extremum
  p.deadband = 0.5;
  SsosmState q = MakeSsosmState(0.0);
  for (double v : {1.0, 2.0, 1.9, 2.0, 3.0}) SsosmStep(p, v, 1.0, 1e-3, &q);
  EXPECT_EQ(q.sigma_max, 0.0);  // the 0.1 wiggle is below the dead band
}

TEST(Ssosm, LawSignsAndAlphaStar) {
  SsosmParams p{4.0, 0.5, 0.0};
  // sigma_M = 2 (t0), sigma = 2: e = 1 > 0 and (e)(sM - sigma) = 0 -> alpha = 1, nu = -gamma
  SsosmState s = MakeSsosmState(2.0);
  EXPECT_EQ(SsosmStep(p, 2.0, 1.0, 1e-3, &s).nu, -4.0);
  // between sigma_M and sigma_M/2 (sigma = 1.5): alpha = alpha* -> nu = -2
  EXPECT_EQ(SsosmStep(p, 1.5, 1.0, 1e-3, &s).nu, -2.0);
  // below sigma_M/2: full braking the other way
  EXPECT_EQ(SsosmStep(p, 0.5, 1.0, 1e-3, &s).nu, 4.0);
  // a negative control gain flips the sign
  EXPECT_EQ(SsosmStep(p, 0.4, -1.0, 1e-3, &s).nu, -4.0);
  // u_tilde integrates nu exactly under ZOH: -4 -2 +4 -4 (each times 1e-3)
  EXPECT_NEAR(s.u_tilde, -6e-3, 1e-15);
}

}  // namespace
}  // namespace quadsmc::controller
