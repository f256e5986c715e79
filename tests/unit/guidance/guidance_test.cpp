#include "quadsmc/guidance/guidance.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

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
  EXPECT_FALSE(g.Path(0.123).valid);
}

GuidanceParams Law(GuidanceLaw law) {
  GuidanceParams p;
  p.law = law;
  p.orbit.center_x = 3.0;
  p.orbit.center_y = -2.0;
  p.orbit.radius = 7.0;
  p.orbit.direction = -1;
  p.orbit.phase = 0.4;
  p.lemniscate.phase = 0.3;
  p.sine_heading.psi0 = 2.0;
  return p;
}

struct LawCase {
  GuidanceLaw law;
  double drag;
  const char* name;
};

class CurvedLaws : public ::testing::TestWithParam<LawCase> {};

// Every derivative the controller uses matches a central difference of the quantity it is the
// derivative of (a derivative off by a factor fails here), at several instants.
TEST_P(CurvedLaws, DerivativesMatchFiniteDifferences) {
  const LawCase c = GetParam();
  const Guidance g(Law(c.law), c.drag);
  GuidanceState s;
  const double e = 1e-5;
  for (double t : {0.0, 1.3, 3.7, 7.9, 12.2, 21.4}) {
    const Reference a = g.Step({0, t - e}, 0, &s);
    const Reference b = g.Step({0, t + e}, 0, &s);
    const Reference r = g.Step({0, t}, 0, &s);
    const double dpsi = std::remainder(b.psi - a.psi, 2 * M_PI);
    EXPECT_NEAR(r.psi_rate, dpsi / (2 * e), 1e-6 * (1 + std::fabs(r.psi_rate))) << c.name << " t=" << t;
    EXPECT_NEAR(r.psi_accel, (b.psi_rate - a.psi_rate) / (2 * e),
                1e-5 * (1 + std::fabs(r.psi_accel)))
        << c.name << " t=" << t;
    EXPECT_NEAR(r.ax, (b.vx - a.vx) / (2 * e), 1e-6) << c.name << " t=" << t;
    EXPECT_NEAR(r.ay, (b.vy - a.vy) / (2 * e), 1e-6) << c.name << " t=" << t;
    const PathPoint pa = g.Path(t - e);
    const PathPoint pb = g.Path(t + e);
    const PathPoint pp = g.Path(t);
    if (pp.valid) {
      EXPECT_NEAR(r.vx, (pb.x - pa.x) / (2 * e), 1e-6) << c.name << " t=" << t;
      EXPECT_NEAR(r.vy, (pb.y - pa.y) / (2 * e), 1e-6) << c.name << " t=" << t;
      EXPECT_NEAR(pp.tx * r.vy - pp.ty * r.vx, 0.0, 1e-12);  // tangent along v*
    }
  }
}

// psi* is the direction of the required acceleration v*' + D v*, not the course: in the psi*
// frame it has no lateral part (else no u1 along the heading can fly it), and it points forward.
TEST_P(CurvedLaws, HeadingIsTheRequiredAccelerationDirection) {
  const LawCase c = GetParam();
  const Guidance g(Law(c.law), c.drag);
  GuidanceState s;
  for (double t = 0.0; t < 30.0; t += 0.77) {
    const Reference r = g.Step({0, t}, 0, &s);
    const double ax = r.ax + c.drag * r.vx;
    const double ay = r.ay + c.drag * r.vy;
    const double lateral = -std::sin(r.psi) * ax + std::cos(r.psi) * ay;
    const double forward = std::cos(r.psi) * ax + std::sin(r.psi) * ay;
    EXPECT_NEAR(lateral, 0.0, 1e-12) << c.name << " t=" << t;
    EXPECT_GT(forward, 0.0) << c.name << " t=" << t;
  }
}

TEST_P(CurvedLaws, FlyableWithDragOverTheRun) {
  const LawCase c = GetParam();
  const Guidance g(Law(c.law), c.drag);
  const auto e = g.CheckFlyable(30.0, 1e-3);
  EXPECT_TRUE(e.empty()) << c.name << ": " << (e.empty() ? "" : e[0].message);
}

INSTANTIATE_TEST_SUITE_P(Laws, CurvedLaws,
                         ::testing::Values(LawCase{GuidanceLaw::kOrbit, 0.0, "orbit_D0"},
                                           LawCase{GuidanceLaw::kOrbit, 0.5, "orbit_D05"},
                                           LawCase{GuidanceLaw::kLemniscate, 0.5, "lemniscate"},
                                           LawCase{GuidanceLaw::kSineHeading, 0.5, "sine"}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(Guidance, OrbitFlyableWithoutDragPointsAtTheCentre) {
  // D = 0: the only required acceleration is centripetal, so the vehicle points at the centre.
  GuidanceParams p = Law(GuidanceLaw::kOrbit);
  const Guidance g(p, 0.0);
  GuidanceState s;
  const Reference r = g.Step({0, 2.0}, 0, &s);
  const PathPoint pp = g.Path(2.0);
  EXPECT_NEAR(std::remainder(r.psi - std::atan2(p.orbit.center_y - pp.y, p.orbit.center_x - pp.x),
                             2 * M_PI),
              0.0, 1e-12);
  EXPECT_NEAR(r.psi_rate, -p.orbit.speed / p.orbit.radius, 1e-12);  // clockwise
}

TEST(Guidance, FigureEightWithoutDragIsRefusedNamingTheTime) {
  // The turn rate changes sign at the crossing: with D = 0 the required acceleration vanishes
  // there and psi* would jump by pi.
  GuidanceParams p = Law(GuidanceLaw::kLemniscate);
  p.lemniscate.phase = 0.0;
  const auto e = Guidance(p, 0.0).CheckFlyable(30.0, 1e-3);
  ASSERT_FALSE(e.empty());
  EXPECT_EQ(e[0].path, "lemniscate");
  EXPECT_NE(e[0].message.find("heading undefined at t = 0 s"), std::string::npos) << e[0].message;
  EXPECT_NE(e[0].message.find("plant.drag"), std::string::npos);
}

TEST(Guidance, TightOrbitIsRefusedByTheLimits) {
  GuidanceParams p = Law(GuidanceLaw::kOrbit);
  p.orbit.radius = 0.5;
  p.orbit.speed = 4.0;  // 8 rad/s and 32 m/s^2
  const auto e = Guidance(p, 0.0).CheckFlyable(1.0, 1e-3);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_NE(e[0].message.find("limits.max_yaw_rate"), std::string::npos) << e[0].message;
  EXPECT_NE(e[1].message.find("limits.max_accel"), std::string::npos) << e[1].message;
}

TEST(Guidance, ConstantWithDragMustFlyAlongItsCourse) {
  GuidanceParams p;
  p.constant.vx = 1.0;
  p.constant.vy = 1.0;
  p.constant.psi = 0.0;
  EXPECT_TRUE(Guidance(p, 0.0).CheckFlyable(30.0, 1e-3).empty());  // no drag: any heading
  const auto e = Guidance(p, 0.5).CheckFlyable(30.0, 1e-3);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].path, "constant.psi");
  EXPECT_NE(e[0].message.find("0.785398"), std::string::npos) << e[0].message;
  p.constant.psi = M_PI / 4;
  EXPECT_TRUE(Guidance(p, 0.5).CheckFlyable(30.0, 1e-3).empty());
}

TEST(Guidance, ParameterErrorsNameTheKey) {
  GuidanceParams p;
  p.orbit.radius = 0.0;
  p.orbit.direction = 0;
  p.lemniscate.period_s = -1;
  p.limits.max_yaw_rate = 0;
  const auto e = p.Validate();
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e[0].path, "orbit.radius");
  EXPECT_EQ(e[1].path, "orbit.direction");
  EXPECT_EQ(e[2].path, "lemniscate.period_s");
  EXPECT_EQ(e[3].path, "limits.max_yaw_rate");
}

TEST(Guidance, PathErrorIsSignedLeftOfTheTangent) {
  PathPoint p;
  p.valid = true;
  p.x = 1.0;
  p.y = 2.0;
  p.tx = 0.0;
  p.ty = 1.0;  // heading north: left is -x
  const PathError e = ErrorFrom(p, 0.5, 2.25);
  EXPECT_NEAR(e.cross, 0.5, 1e-15);
  EXPECT_NEAR(e.along, 0.25, 1e-15);
}

}  // namespace
}  // namespace quadsmc::guidance

namespace quadsmc::guidance {
namespace {

TEST(GuidancePositionFeedback, CommandsTheVelocityThatClosesThePositionError) {
  GuidanceParams p = Law(GuidanceLaw::kOrbit);
  p.position_gain = 0.8;
  const Guidance g(p, 0.5);
  ASSERT_TRUE(g.FeedsBackPosition());
  GuidanceState s;
  const double t = 4.2;
  const Reference nominal = g.Step({0, t}, 0, &s);  // no measured state: the nominal reference
  const PathPoint pp = g.Path(t);
  // On the path at the reference velocity: v_c = v*, a_c = a*.
  PlantState on;
  on.x = pp.x;
  on.y = pp.y;
  on.vx = nominal.vx;
  on.vy = nominal.vy;
  const Reference r0 = g.Step({0, t}, 0, &s, &on);
  EXPECT_NEAR(r0.vx, nominal.vx, 1e-12);
  EXPECT_NEAR(r0.ay, nominal.ay, 1e-12);
  EXPECT_NEAR(r0.psi, nominal.psi, 1e-12);
  // Off the path and slow: v_c = v* + K (p* - p), a_c = a* + K (v* - v), heading along a_c + D v_c.
  PlantState off = on;
  off.x += 0.5;
  off.y -= 0.25;
  off.vx -= 0.1;
  const Reference r = g.Step({0, t}, 0, &s, &off);
  EXPECT_NEAR(r.vx, nominal.vx - 0.8 * 0.5, 1e-12);
  EXPECT_NEAR(r.vy, nominal.vy + 0.8 * 0.25, 1e-12);
  EXPECT_NEAR(r.ax, nominal.ax + 0.8 * 0.1, 1e-12);
  EXPECT_NEAR(r.ay, nominal.ay, 1e-12);
  const double lateral =
      -std::sin(r.psi) * (r.ax + 0.5 * r.vx) + std::cos(r.psi) * (r.ay + 0.5 * r.vy);
  EXPECT_NEAR(lateral, 0.0, 1e-12);
}

TEST(GuidancePositionFeedback, OnlyForLawsWithAReferencePosition) {
  GuidanceParams p;
  p.position_gain = 1.0;  // constant law
  const auto e = p.Validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].path, "position_gain");
  p.position_gain = -1.0;
  p.law = GuidanceLaw::kOrbit;
  ASSERT_EQ(p.Validate().size(), 1u);
  EXPECT_NE(p.Validate()[0].message.find(">= 0"), std::string::npos);
  p.position_gain = 0.0;
  EXPECT_FALSE(Guidance(p, 0.0).FeedsBackPosition());
}

}  // namespace
}  // namespace quadsmc::guidance
