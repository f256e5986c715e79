#include "quadsmc/guidance/guidance.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace quadsmc::guidance {
namespace {

TEST(Guidance, ConstantLawIsThePapersReference) {
  const Guidance g(GuidanceParams{});
  GuidanceState s;
  const Reference r = g.Step({123, 0.123}, 1e-3, &s);
  EXPECT_EQ(r.tick, 123);
  EXPECT_EQ(r.vx, M_PI / 2);
  EXPECT_EQ(r.vy, 0.0);
  EXPECT_EQ(r.psi, 0.0);
  EXPECT_EQ(r.psi_rate, 0.0);
  EXPECT_EQ(r.ax, 0.0);
}

TEST(Guidance, SineHeadingDerivativesMatchFiniteDifferences) {
  GuidanceParams p;
  p.law = GuidanceLaw::kSineHeading;
  const Guidance g(p);
  GuidanceState s;
  const double t = 3.7;
  const double e = 1e-6;
  const Reference a = g.Step({0, t - e}, 0, &s);
  const Reference b = g.Step({0, t + e}, 0, &s);
  const Reference r = g.Step({0, t}, 0, &s);
  EXPECT_NEAR(r.psi_rate, (b.psi - a.psi) / (2 * e), 1e-7);
  EXPECT_NEAR(r.psi_accel, (b.psi_rate - a.psi_rate) / (2 * e), 1e-7);
  EXPECT_NEAR(r.ax, (b.vx - a.vx) / (2 * e), 1e-7);
  EXPECT_NEAR(r.ay, (b.vy - a.vy) / (2 * e), 1e-7);
  EXPECT_NEAR(std::hypot(r.vx, r.vy), p.sine_heading.speed, 1e-12);
}

TEST(Guidance, MinAbsCosPsiCoversTheHeadingSweep) {
  GuidanceParams p;
  p.constant.psi = 1.2;
  EXPECT_NEAR(p.MinAbsCosPsi(), std::cos(1.2), 1e-15);
  p.law = GuidanceLaw::kSineHeading;
  p.sine_heading.psi0 = 0.0;
  p.sine_heading.amplitude = 0.3;
  EXPECT_NEAR(p.MinAbsCosPsi(), std::cos(0.3), 1e-15);
  p.sine_heading.psi0 = 1.4;  // sweeps across pi/2
  EXPECT_EQ(p.MinAbsCosPsi(), 0.0);
}

}  // namespace
}  // namespace quadsmc::guidance
