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
  const sim::RunResult r = RunPaper({"disturbance.wind_x=[{amplitude: 0.05, frequency_hz: 0, phase: 1.5707963267948966}]",
                                     "controller.adaptation.gain1=0", "controller.adaptation.gain2=0"});
  EXPECT_LT(r.monitor.m.rms_s2_after, 1e-4);
  EXPECT_TRUE(r.monitor.m.all_finite);
}

TEST(Robustness, AdaptationLearnsTheLumpedUncertaintyWithoutSsosmHelp) {
  // Forward drift, SSOSM gain negligible, no terminal phase: the lumped Delta2_bar is a constant
  // the Fourier estimate Delta2_hat must learn (measured: rms s2 2.1e-3 with, 1.03e-2 without).
  const char* wind = "disturbance.wind_x=[{amplitude: 0.05, frequency_hz: 0, phase: 1.5707963267948966}]";
  const sim::RunResult with = RunPaper({wind, "controller.gamma=1e-6", "controller.terminal.enabled=false"});
  const sim::RunResult without = RunPaper({wind, "controller.gamma=1e-6", "controller.terminal.enabled=false",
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
  const sim::RunResult guarded = RunPaper({lateral, "controller.terminal.eps0=1e-3"});
  EXPECT_TRUE(guarded.monitor.m.all_finite);
  EXPECT_LT(guarded.monitor.m.max_abs_x2_after, 25.0);
  const sim::RunResult early = RunPaper({lateral, "controller.terminal.eps0=1e-2"});
  EXPECT_TRUE(early.monitor.m.all_finite);
  EXPECT_LT(early.monitor.m.max_abs_x2_after, 2.5);
  EXPECT_NEAR(early.monitor.m.y_end, 0.05 * 30 * 30 / (2 * 0.5), 10.0);
  const sim::RunResult unguarded = RunPaper({lateral, "controller.terminal.enabled=false"});
  EXPECT_TRUE(!unguarded.monitor.m.all_finite || unguarded.monitor.m.max_abs_x2 > 1e3)
      << "max |x2| = " << unguarded.monitor.m.max_abs_x2;
  EXPECT_FALSE(unguarded.verdict.pass);
}

TEST(Robustness, LevelDWithYawMomentNeedsTheGuard) {
  const char* level_d[] = {"plant.model=level_d",
                           "disturbance.tau_d4=[{amplitude: 1.0e-4, frequency_hz: 0.1, phase: 0}]"};
  const sim::RunResult ok = RunPaper({level_d[0], level_d[1], "controller.terminal.eps0=1e-3"});
  EXPECT_TRUE(ok.monitor.m.all_finite);
  EXPECT_LT(ok.monitor.m.rms_s2_after, 1e-3);
  const sim::RunResult bad = RunPaper({level_d[0], level_d[1], "controller.terminal.enabled=false"});
  EXPECT_TRUE(!bad.monitor.m.all_finite || bad.monitor.m.max_abs_x2 > 1e3)
      << "max |x2| = " << bad.monitor.m.max_abs_x2;
}

// Level D (plant.model: level_d): the documented setting of docs/reproduction.md#level-d.
const std::vector<std::string> kLevelD = {"plant.model=level_d", "controller.yaw_rate_gain=100",
                                          "controller.terminal.eps0=1e-3",
                                          "controller.terminal.blend_s=0.1"};

TEST(Robustness, LevelDDefaultsMissTheX0BoundByTheYawLoopLag) {
  // psi'(0) = 0, and the yaw-rate loop (E20) makes x0'' + (k0 + kr) x0' + k0 kr x0 = 0: x0(t) =
  // x0(0) (kr e^(-k0 t) - k0 e^(-kr t)) / (kr - k0), slower than Level K's x0(0) e^(-k0 t) whose
  // -0.0645 at 0.5 s the 0.07 bound was set from. kr = 50 misses it, kr = 100 meets it.
  for (const double kr : {50.0, 100.0}) {
    const sim::RunResult r = RunPaper({"plant.model=level_d", "controller.yaw_rate_gain=" + std::to_string(kr)});
    const double k0 = 5.0;
    const double t = 0.5;
    const double x0 = -M_PI / 4 * (kr * std::exp(-k0 * t) - k0 * std::exp(-kr * t)) / (kr - k0);
    EXPECT_NEAR(r.monitor.m.max_abs_x0_after, std::fabs(x0), 1e-2 * std::fabs(x0)) << "kr " << kr;
    EXPECT_EQ(r.monitor.m.max_abs_x0_after <= 0.07, kr > 63.0) << "kr " << kr;
  }
}

TEST(Robustness, LevelDTerminalEntryIsBumplessWithTheBlend) {
  // eps0 = 1e-3 (the Level D value) latches the terminal phase at t = 1.35 s, while alpha1 is
  // still 9e-3: alpha1 := 0 at once steps u1 by k2 alpha1 = 1.9 m/s^2; blend_s = 0.1 lets it
  // decay instead.
  std::vector<std::string> hard = kLevelD;
  hard.back() = "controller.terminal.blend_s=0";
  const sim::RunResult h = RunPaper(hard);
  EXPECT_GT(h.monitor.m.max_du1_after_transient, 1.0);
  EXPECT_FALSE(h.verdict.pass);
  const sim::RunResult b = RunPaper(kLevelD);
  EXPECT_NEAR(b.monitor.m.terminal_time_s, h.monitor.m.terminal_time_s, 1e-9);
  EXPECT_LT(b.monitor.m.max_du1_after_transient, 0.1);
}

TEST(Robustness, LevelDPassesWithTheDocumentedSetting) {
  for (const bool yaw_moment : {false, true}) {
    std::vector<std::string> sets = kLevelD;
    if (yaw_moment) sets.emplace_back("disturbance.tau_d4=[{amplitude: 1.0e-4, frequency_hz: 0.1, phase: 0}]");
    const sim::RunResult r = RunPaper(sets);
    EXPECT_TRUE(r.verdict.pass) << "yaw moment " << yaw_moment;
    for (const std::string& f : r.verdict.failures) ADD_FAILURE() << f;
  }
}

TEST(Robustness, PreliminaryLawNeedsLeakageAfterTheSwitchBump) {
  // x0(t0) = 0: u0* = 0.5 rad/s for 0.2 s, then z1 = x1/x0 = 5 makes s2 jump to -100 at the
  // switch (u1 = 2e4). The Fourier weights soak up that transient and keep oscillating faster
  // than gamma can follow, unless sigma-modification bleeds them off.
  const sim::RunResult faithful = RunPaper({"initial.psi=0.0"});
  EXPECT_TRUE(faithful.monitor.m.all_finite);
  EXPECT_GT(faithful.monitor.m.rms_s2_after, 1e-3);
  const sim::RunResult leaky = RunPaper({"initial.psi=0.0", "controller.adaptation.leakage=0.05"});
  EXPECT_TRUE(leaky.monitor.m.all_finite);
  EXPECT_LT(leaky.monitor.m.rms_s2_after, 1e-4);
  EXPECT_LT(std::fabs(leaky.monitor.m.psi_end), 1e-3);
}

}  // namespace
}  // namespace quadsmc
