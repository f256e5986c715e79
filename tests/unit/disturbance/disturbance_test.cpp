#include "quadsmc/disturbance/disturbance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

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


// Step shares one sin between terms with the same argument and takes a step's start from the
// last step's end when the instants have the same bits: every sample must still be the sum of
// a sin(2 pi f t + phi) computed directly, bit for bit, in order and out of order.
TEST(Disturbance, SharedSinsAndTheCarriedEndAreBitForBitTheDirectSums) {
  DisturbanceParams p;
  p.tau_d1 = {{0.5, 0.1, 0.0}, {0.2, 0.0, M_PI / 2}};
  p.tau_d3 = {{2e-5, 0.1, 0.0}};  // the same argument as tau_d1's first term
  p.wind_x = {{0.3, 0.7, 0.25}};
  const Disturbance d(p);
  DisturbanceState s = d.MakeInitialState();
  auto direct = [&](const std::vector<Sinusoid>& ch, double t) {
    double v = 0.0;
    for (const Sinusoid& term : ch) {
      v += term.amplitude * std::sin(6.283185307179586 * term.frequency_hz * t + term.phase);
    }
    return v;
  };
  const double h = 1e-3;
  std::vector<Tick> ticks;
  for (Tick k = 0; k < 3000; ++k) ticks.push_back(k);
  for (Tick k : {Tick{17}, Tick{16}, Tick{16}, Tick{2999}, Tick{0}}) ticks.push_back(k);
  for (const Tick k : ticks) {
    const double t = static_cast<double>(k) * h;
    const DisturbanceSample x = d.Step({k, t}, h, &s);
    const double at[3] = {t, t + 0.5 * h, t + h};
    const Wrench* w[3] = {&x.start, &x.mid, &x.end};
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(w[i]->tau_d1, direct(p.tau_d1, at[i])) << k << " " << i;
      ASSERT_EQ(w[i]->tau_d3, direct(p.tau_d3, at[i])) << k << " " << i;
      ASSERT_EQ(w[i]->fx, direct(p.wind_x, at[i])) << k << " " << i;
      ASSERT_EQ(w[i]->fy, 0.0);
    }
  }
}

}  // namespace
}  // namespace quadsmc::disturbance
