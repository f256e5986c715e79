#include "quadsmc/disturbance/disturbance.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace quadsmc::disturbance {
namespace {

TEST(Disturbance, DisabledDisturbanceGivesZeroWrench) {
  const Disturbance d(DisturbanceParams{});
  DisturbanceState s = d.MakeInitialState();
  const DisturbanceSample x = d.Step({5, 0.005}, 1e-3, &s);
  for (const Wrench* w : {&x.start, &x.mid, &x.end}) {
    EXPECT_EQ(w->tau_d1, 0.0);
    EXPECT_EQ(w->tau_d3, 0.0);
    EXPECT_EQ(w->fy, 0.0);
  }
}

TEST(Disturbance, SumsOfSinusoidsSampledAtTheRk4Instants) {
  DisturbanceParams p;
  p.tau_d1 = {{0.5, 0.1, 0.0}, {0.2, 0.0, M_PI / 2}};  // a sine plus a constant 0.2
  p.wind_y = {{0.05, 0.0, M_PI / 2}};
  const Disturbance d(p);
  DisturbanceState s = d.MakeInitialState();
  const double t = 2.5;
  const double h = 0.01;
  const DisturbanceSample x = d.Step({2500, t}, h, &s);
  auto f = [](double tt) { return 0.5 * std::sin(2 * M_PI * 0.1 * tt) + 0.2; };
  EXPECT_NEAR(x.start.tau_d1, f(t), 1e-15);
  EXPECT_NEAR(x.mid.tau_d1, f(t + h / 2), 1e-15);
  EXPECT_NEAR(x.end.tau_d1, f(t + h), 1e-15);
  EXPECT_NEAR(x.mid.fy, 0.05, 1e-17);
  EXPECT_EQ(x.tick, 2500);
}

TEST(Disturbance, RandomPhasesAreSeededAndDeterministic) {
  DisturbanceParams p;
  p.tau_d1 = {{1.0, 0.1, 0.0}, {1.0, 0.2, 0.0}};
  p.random_phases = true;
  p.seed = 42;
  const DisturbanceState a = Disturbance(p).MakeInitialState();
  const DisturbanceState b = Disturbance(p).MakeInitialState();
  EXPECT_EQ(a.phase[kTauD1], b.phase[kTauD1]);
  EXPECT_NE(a.phase[kTauD1][0], 0.0);
  EXPECT_NE(a.phase[kTauD1][0], a.phase[kTauD1][1]);
  p.seed = 43;
  const DisturbanceState c = Disturbance(p).MakeInitialState();
  EXPECT_NE(a.phase[kTauD1][0], c.phase[kTauD1][0]);
}

TEST(Disturbance, RejectsNegativeFrequency) {
  DisturbanceParams p;
  p.tau_d3 = {{1.0, -0.1, 0.0}};
  const std::vector<FieldError> e = p.Validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].path, "tau_d3.0.frequency_hz");
}

}  // namespace
}  // namespace quadsmc::disturbance
