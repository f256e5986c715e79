// The waypoints law (guidance/waypoints.hpp, docs/guidance.md section 5): the path's geometry,
// the continuity of psi*, psi*', psi*'', v*' at every leg/turn junction, derivatives against
// finite differences, the run-time feasibility rule and the parameter errors.
#include "quadsmc/guidance/waypoints.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "quadsmc/guidance/guidance.hpp"

namespace quadsmc::guidance {
namespace {

constexpr double kDrag = 0.5;

GuidanceParams Square(double turn_radius = 4.0, double switching_radius = 0.0) {
  GuidanceParams p;
  p.law = GuidanceLaw::kWaypoints;
  p.waypoints.points = {{0, 0}, {20, 0}, {20, 20}, {0, 20}};
  p.waypoints.closed = true;
  p.waypoints.speed = 2.0;
  p.waypoints.turn_radius = turn_radius;
  p.waypoints.switching_radius = switching_radius;
  p.waypoints.transition_length = 2.0;
  return p;
}

WaypointPath PathOf(const WaypointsLaw& law) {
  std::vector<FieldError> e;
  WaypointPath path(law, &e);
  EXPECT_TRUE(e.empty()) << (e.empty() ? "" : e[0].path + ": " + e[0].message);
  return path;
}

// Every junction of the path (the ends of each turn, and the ramp ends inside it found by a
// dense scan): psi*, psi*', psi*'' and v*' change by no more than their smooth rate allows over
// a step. A curvature that jumps (a circular fillet) or whose slope jumps (a clothoid) makes
// psi*' or psi*'' jump there and fails.
TEST(Waypoints, ReferenceIsContinuousThroughEveryJunction) {
  for (const GuidanceParams& p : {Square(), Square(0.0, 5.0)}) {
    const Guidance g(p, kDrag);
    const WaypointPath path = PathOf(p.waypoints);
    ASSERT_EQ(path.Turns().size(), 4u);
    GuidanceState s;
    const double h = 1e-4;  // [s]
    double worst[4] = {0, 0, 0, 0};
    Reference prev = g.Step({0, 0.0}, h, &s);
    const double lap_s = path.length() / p.waypoints.speed;
    for (double t = h; t <= lap_s + 1.0; t += h) {
      const Reference r = g.Step({0, t}, h, &s);
      const double d[4] = {std::fabs(std::remainder(r.psi - prev.psi, 2 * M_PI)),
                           std::fabs(r.psi_rate - prev.psi_rate),
                           std::fabs(r.psi_accel - prev.psi_accel),
                           std::hypot(r.ax - prev.ax, r.ay - prev.ay)};
      for (int i = 0; i < 4; ++i) worst[i] = std::max(worst[i], d[i]);
      prev = r;
    }
    // Bounds per step of 0.1 ms: |psi*'| < 3 rad/s, |psi*''| < 20 rad/s^2, |psi*'''| and
    // |v*''| of the smooth profile well below 200 rad/s^3 and 5 m/s^3.
    EXPECT_LT(worst[0], 3.0 * h);
    EXPECT_LT(worst[1], 20.0 * h);
    EXPECT_LT(worst[2], 200.0 * h);
    EXPECT_LT(worst[3], 5.0 * h);
    // And right at the leg/turn junctions: the one-sided values agree.
    for (const auto& [s0, s1] : path.Turns()) {
      for (double sj : {s0, s1}) {
        const double tj = sj / p.waypoints.speed;
        const double e = 1e-7;
        const Reference a = g.Step({0, tj - e}, h, &s);
        const Reference b = g.Step({0, tj + e}, h, &s);
        EXPECT_NEAR(std::remainder(b.psi - a.psi, 2 * M_PI), 0.0, 1e-6) << "t=" << tj;
        EXPECT_NEAR(b.psi_rate, a.psi_rate, 1e-5) << "t=" << tj;
        EXPECT_NEAR(b.psi_accel, a.psi_accel, 1e-4) << "t=" << tj;
        EXPECT_NEAR(b.ax, a.ax, 1e-6) << "t=" << tj;
        EXPECT_NEAR(b.ay, a.ay, 1e-6) << "t=" << tj;
      }
    }
  }
}

// psi*', psi*'', v*' and v* against central differences of psi*, psi*', v* and p*, on legs,
// on ramps, on arcs and just around the junctions.
TEST(Waypoints, DerivativesMatchFiniteDifferences) {
  const GuidanceParams p = Square();
  const Guidance g(p, kDrag);
  const WaypointPath path = PathOf(p.waypoints);
  GuidanceState s;
  std::vector<double> times = {0.5, 3.0};
  for (const auto& [s0, s1] : path.Turns()) {
    const double t0 = s0 / p.waypoints.speed;
    const double t1 = s1 / p.waypoints.speed;
    for (double f : {0.01, 0.2, 0.4, 0.5, 0.6, 0.8, 0.99}) times.push_back(t0 + f * (t1 - t0));
    times.push_back(t0 + 1e-3);
    times.push_back(t1 - 1e-3);
  }
  const double e = 1e-5;
  for (double t : times) {
    const Reference a = g.Step({0, t - e}, 0, &s);
    const Reference b = g.Step({0, t + e}, 0, &s);
    const Reference r = g.Step({0, t}, 0, &s);
    EXPECT_NEAR(r.psi_rate, std::remainder(b.psi - a.psi, 2 * M_PI) / (2 * e),
                1e-6 * (1 + std::fabs(r.psi_rate)))
        << "t=" << t;
    EXPECT_NEAR(r.psi_accel, (b.psi_rate - a.psi_rate) / (2 * e),
                1e-5 * (1 + std::fabs(r.psi_accel)))
        << "t=" << t;
    EXPECT_NEAR(r.ax, (b.vx - a.vx) / (2 * e), 1e-6) << "t=" << t;
    EXPECT_NEAR(r.ay, (b.vy - a.vy) / (2 * e), 1e-6) << "t=" << t;
    const PathPoint pa = g.Path(t - e);
    const PathPoint pb = g.Path(t + e);
    EXPECT_NEAR(r.vx, (pb.x - pa.x) / (2 * e), 1e-6) << "t=" << t;
    EXPECT_NEAR(r.vy, (pb.y - pa.y) / (2 * e), 1e-6) << "t=" << t;
  }
  EXPECT_TRUE(g.CheckFlyable(60.0, 1e-3).empty());
}

// The geometry: turns symmetric about the corner (start d before it on the incoming leg, end d
// after it on the outgoing one), the switching radius is that d, the loop closes, straight legs
// are flagged straight, an open path runs on along its last leg.
TEST(Waypoints, GeometryOfTheTurnsAndTheLoop) {
  for (double r : {3.0, 6.0}) {
    WaypointsLaw law = Square(0.0, r).waypoints;
    const WaypointPath path = PathOf(law);
    const auto turns = path.Turns();
    ASSERT_EQ(turns.size(), 4u);
    const PathState a = path.At(turns[0].first);
    const PathState b = path.At(turns[0].second);
    EXPECT_NEAR(a.x, 20.0 - r, 1e-9);  // corner (20, 0), incoming along +x
    EXPECT_NEAR(a.y, 0.0, 1e-9);
    EXPECT_NEAR(b.x, 20.0, 1e-9);  // outgoing along +y
    EXPECT_NEAR(b.y, r, 1e-9);
    EXPECT_NEAR(std::remainder(b.chi - M_PI / 2, 2 * M_PI), 0.0, 1e-12);
  }
  const WaypointPath loop = PathOf(Square().waypoints);
  const PathState p0 = loop.At(0.0);
  const PathState p1 = loop.At(loop.length());
  EXPECT_NEAR(p0.x, p1.x, 1e-9);
  EXPECT_NEAR(p0.y, p1.y, 1e-9);
  EXPECT_GT(p0.x, 0.0);  // a closed path starts where the turn at points[0] ends
  EXPECT_NEAR(p0.y, 0.0, 1e-12);
  const Guidance g(Square(), kDrag);
  EXPECT_TRUE(g.Path(0.1).straight);
  const auto t0 = loop.Turns()[0];
  EXPECT_FALSE(g.Path(0.5 * (t0.first + t0.second) / 2.0).straight);

  WaypointsLaw open = Square().waypoints;
  open.closed = false;
  open.points = {{0, 0}, {10, 0}, {10, 10}};
  const WaypointPath op = PathOf(open);
  const PathState start = op.At(0.0);
  EXPECT_EQ(start.x, 0.0);
  EXPECT_EQ(start.y, 0.0);
  const PathState past = op.At(op.length() + 5.0);
  EXPECT_NEAR(past.x, 10.0, 1e-9);
  EXPECT_NEAR(past.y, 15.0, 1e-9);
  EXPECT_EQ(op.Turns().size(), 1u);
}

TEST(Waypoints, ParameterErrorsNameTheKey) {
  auto errors = [](const WaypointsLaw& law) {
    GuidanceParams p;
    p.law = GuidanceLaw::kWaypoints;
    p.waypoints = law;
    return p.Validate();
  };
  WaypointsLaw w = Square().waypoints;
  w.points = {{0, 0}, {10, 0}};
  auto e = errors(w);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].path, "waypoints.points");
  EXPECT_NE(e[0].message.find("at least 3"), std::string::npos) << e[0].message;

  w = Square().waypoints;
  w.points[2] = w.points[1];
  e = errors(w);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].path, "waypoints.points.2");
  EXPECT_NE(e[0].message.find("repeats"), std::string::npos) << e[0].message;

  w = Square().waypoints;
  w.points = {{0, 0}, {20, 0}, {0, 0.5}};  // a hairpin at point 1
  e = errors(w);
  ASSERT_FALSE(e.empty());
  EXPECT_EQ(e[0].path, "waypoints.points.1");
  EXPECT_NE(e[0].message.find("at most 160 deg"), std::string::npos) << e[0].message;

  w = Square().waypoints;
  w.points[1] = {6, 0};  // the leg 0 -> 1 is too short for the turns at both its ends
  e = errors(w);
  ASSERT_FALSE(e.empty());
  EXPECT_EQ(e[0].path, "waypoints.points.1");
  EXPECT_NE(e[0].message.find("lower turn_radius or transition_length"), std::string::npos)
      << e[0].message;

  w = Square().waypoints;
  w.switching_radius = 3.0;  // with turn_radius 4: both set
  e = errors(w);
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].path, "waypoints.turn_radius");
  EXPECT_NE(e[0].message.find("exactly one"), std::string::npos) << e[0].message;

  w = Square().waypoints;
  w.speed = 0;
  w.transition_length = -1;
  e = errors(w);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].path, "waypoints.speed");
  EXPECT_EQ(e[1].path, "waypoints.transition_length");

  // Without drag the straight legs have no required acceleration: refused before the run.
  const auto f = Guidance(Square(), 0.0).CheckFlyable(30.0, 1e-3);
  ASSERT_FALSE(f.empty());
  EXPECT_EQ(f[0].path, "waypoints");
  EXPECT_NE(f[0].message.find("heading undefined at t = 0 s"), std::string::npos) << f[0].message;
}

// The run-time rule: under position feedback the commanded reference depends on the measured
// state; one far from the path asks for more than the limits, and CheckReference names it.
TEST(Waypoints, RunTimeFeasibilityOfTheCommandedReference) {
  GuidanceParams p = Square();
  p.position_gain = 1.0;
  p.limits.max_accel = 2.0;
  const Guidance g(p, kDrag);
  ASSERT_TRUE(g.FeedsBackPosition());
  ASSERT_TRUE(g.CheckFlyable(40.0, 1e-3).empty());  // nominally flyable
  GuidanceState s;
  const PathPoint pp = g.Path(1.0);
  PlantState on;
  on.x = pp.x;
  on.y = pp.y;
  const Reference r0 = g.Step({0, 1.0}, 1e-3, &s);
  on.vx = r0.vx;
  on.vy = r0.vy;
  EXPECT_EQ(g.CheckReference(g.Step({1000, 1.0}, 1e-3, &s, &on)).rule, nullptr);
  PlantState off = on;
  off.y -= 5.0;  // 5 m right of the path: v_c = v* + K (p* - p) asks 2.7 m/s^2
  const Feasibility f = g.CheckReference(g.Step({1000, 1.0}, 1e-3, &s, &off));
  ASSERT_NE(f.rule, nullptr);
  EXPECT_NE(std::string(f.rule).find("limits.max_accel"), std::string::npos) << f.rule;
  EXPECT_EQ(f.limit, 2.0);
  EXPECT_GT(f.value, 2.0);
  // The constant law holds the heading it is given: never flagged.
  EXPECT_EQ(Guidance(GuidanceParams{}).CheckReference(Reference{}).rule, nullptr);
}

}  // namespace
}  // namespace quadsmc::guidance
