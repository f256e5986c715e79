// Where the method holds and where it breaks (docs/reproduction.md, "Where the method breaks"), each shown with a run.
#include <gtest/gtest.h>

#include <cmath>

#include "../support/paper.hpp"

namespace quadsmc {
namespace {
using quadsmc::testing::RunPaper;

TEST(Robustness, SsosmRejectsAConstantForwardDrift) {
  // A constant forward force 0.05 N, adaptation off: Delta2 = fx/m = 0.1 m/s^2. Without the SSOSM
  // term u1_bar alone leaves s2 = -0.1/k2 = -5e-4; with it s2 goes to the gamma h^2 level.
  const app::RunResult r = RunPaper({"disturbance.wind_x=[{amplitude: 0.05, frequency_hz: 0, phase: 1.5707963267948966}]",
                                     "controller.adaptation.gain1=0", "controller.adaptation.gain2=0"});
  EXPECT_LT(r.monitor.m.rms_s2_after, 1e-4);
  EXPECT_TRUE(r.monitor.m.all_finite);
}

TEST(Robustness, AdaptationLearnsTheLumpedUncertaintyWithoutSsosmHelp) {
  // Forward drift, SSOSM gain negligible, no terminal phase: the lumped Delta2_bar is a constant
  // the Fourier estimate Delta2_hat must learn (measured: rms s2 2.1e-3 with, 1.03e-2 without).
  const char* wind = "disturbance.wind_x=[{amplitude: 0.05, frequency_hz: 0, phase: 1.5707963267948966}]";
  const app::RunResult with = RunPaper({wind, "controller.gamma=1e-6", "controller.terminal.enabled=false"});
  const app::RunResult without = RunPaper({wind, "controller.gamma=1e-6", "controller.terminal.enabled=false",
                                           "controller.adaptation.gain1=0", "controller.adaptation.gain2=0"});
  EXPECT_LT(with.monitor.m.rms_s2_after, 0.3 * without.monitor.m.rms_s2_after)
      << with.monitor.m.rms_s2_after << " vs " << without.monitor.m.rms_s2_after;
}

TEST(Robustness, TerminalGuardKeepsALateralForceRunBounded) {
  // A lateral world force makes delta1 -> -fy != 0 and Delta1 = delta1/x0 unbounded (E11).
  const char* lateral = "disturbance.wind_y=[{amplitude: 0.05, frequency_hz: 0, phase: 1.5707963267948966}]";
  // Before the guard engages x2 follows Delta1/k0 = fy/(m k0 x0): the guard caps it near
  // fy/(m k0 eps0) = 20 m/s for eps0 = 1e-3 and 2 m/s for eps0 = 1e-2. After it, nothing opposes
  // the lateral force (u1 acts along the heading): y drifts as fy t^2/(2m) -- a limit of the method.
  const app::RunResult guarded = RunPaper({lateral, "controller.terminal.eps0=1e-3"});
  EXPECT_TRUE(guarded.monitor.m.all_finite);
  EXPECT_LT(guarded.monitor.m.max_abs_x2_after, 25.0);
  const app::RunResult early = RunPaper({lateral, "controller.terminal.eps0=1e-2"});
  EXPECT_TRUE(early.monitor.m.all_finite);
  EXPECT_LT(early.monitor.m.max_abs_x2_after, 2.5);
  EXPECT_NEAR(early.monitor.m.y_end, 0.05 * 30 * 30 / (2 * 0.5), 10.0);
  const app::RunResult unguarded = RunPaper({lateral, "controller.terminal.enabled=false"});
  EXPECT_TRUE(!unguarded.monitor.m.all_finite || unguarded.monitor.m.max_abs_x2 > 1e3)
      << "max |x2| = " << unguarded.monitor.m.max_abs_x2;
  EXPECT_FALSE(unguarded.verdict.pass);
}

TEST(Robustness, LevelDWithYawMomentNeedsTheGuard) {
  const char* level_d[] = {"plant.model=level_d",
                           "disturbance.tau_d4=[{amplitude: 1.0e-4, frequency_hz: 0.1, phase: 0}]"};
  const app::RunResult ok = RunPaper({level_d[0], level_d[1], "controller.terminal.eps0=1e-3"});
  EXPECT_TRUE(ok.monitor.m.all_finite);
  EXPECT_LT(ok.monitor.m.rms_s2_after, 1e-3);
  const app::RunResult bad = RunPaper({level_d[0], level_d[1], "controller.terminal.enabled=false"});
  EXPECT_TRUE(!bad.monitor.m.all_finite || bad.monitor.m.max_abs_x2 > 1e3)
      << "max |x2| = " << bad.monitor.m.max_abs_x2;
}

TEST(Robustness, PreliminaryLawNeedsLeakageAfterTheSwitchBump) {
  // x0(t0) = 0: u0* = 0.5 rad/s for 0.2 s, then z1 = x1/x0 = 5 makes s2 jump to -100 at the
  // switch (u1 = 2e4). The Fourier weights soak up that transient and keep oscillating faster
  // than gamma can follow, unless sigma-modification bleeds them off.
  const app::RunResult faithful = RunPaper({"initial.psi=0.0"});
  EXPECT_TRUE(faithful.monitor.m.all_finite);
  EXPECT_GT(faithful.monitor.m.rms_s2_after, 1e-3);
  const app::RunResult leaky = RunPaper({"initial.psi=0.0", "controller.adaptation.leakage=0.05"});
  EXPECT_TRUE(leaky.monitor.m.all_finite);
  EXPECT_LT(leaky.monitor.m.rms_s2_after, 1e-4);
  EXPECT_LT(std::fabs(leaky.monitor.m.psi_end), 1e-3);
}

}  // namespace
}  // namespace quadsmc
