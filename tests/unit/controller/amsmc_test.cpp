// The AMSMC law (paper Section IV) step by step: initial values, d2, the delta1 structure,
// the Fourier basis and the phases.
#include "quadsmc/controller/amsmc.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "../../support/paper_config.hpp"
#include "quadsmc/controller/chained.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/plant/plant.hpp"

namespace quadsmc::controller {
namespace {

class AmsmcTest : public ::testing::Test {
 protected:
  config::Scenario sc_ = quadsmc::testing::Paper();
  AmsmcInput FirstInput(const config::Scenario& sc) const {
    const guidance::Guidance g(sc.guidance);
    guidance::GuidanceState gs;
    return {sc.InitialPlantState(), g.Step({0, 0.0}, sc.dt(), &gs), 0.0};
  }
};

TEST_F(AmsmcTest, PaperInitialSurfacesAndControl) {
  const AmsmcController c(sc_.controller, sc_.vehicle());
  const AmsmcInput in = FirstInput(sc_);
  AmsmcState st = c.MakeInitialState(in);
  const AmsmcOutput out = c.Step(in, sc_.dt(), &st);
  // [x0, x1, x2](0) = [-pi/4, 0.5, 0.5] (paper V-B)
  EXPECT_NEAR(out.surfaces.x0, -M_PI / 4, 1e-15);
  EXPECT_NEAR(out.surfaces.x1, 0.5, 1e-15);
  EXPECT_NEAR(out.surfaces.x2, 0.5, 1e-15);
  EXPECT_NEAR(out.surfaces.s2, 13.232, 0.001);
  EXPECT_NEAR(out.surfaces.u1, -2696.5, 0.5);
  EXPECT_EQ(out.surfaces.sigma_max, out.surfaces.s2);  // sigma_M(t0) = s2(t0)
  EXPECT_NEAR(out.surfaces.u0, 5.0 * M_PI / 4, 1e-12);
  EXPECT_EQ(out.surfaces.phase, Phase::kNormal);
  EXPECT_EQ(out.command.forward_accel, out.surfaces.u1);
  EXPECT_NEAR(out.command.yaw_rate, out.surfaces.u0, 1e-15);  // psi_dot* = 0
}

TEST_F(AmsmcTest, HeadingFrameChainedStatesAreBodyFrameErrors) {
  // x2 is the forward and -x1 the lateral body-frame velocity error whatever psi*, and u1 enters
  // with unit gain (d2 = 1): the world-frame version had d2 = cos psi*.
  Reference r;
  r.psi = 2.3;
  r.vx = 0.4;
  r.vy = -1.1;
  PlantState s;
  s.psi = 1.9;
  s.vx = 1.0;
  s.vy = 0.3;
  const Chained ch = ToChained(s, r);
  const double ex = s.vx - r.vx;
  const double ey = s.vy - r.vy;
  EXPECT_NEAR(ch.x2, ex * std::cos(s.psi) + ey * std::sin(s.psi), 1e-15);
  EXPECT_NEAR(ch.x1, ex * std::sin(s.psi) - ey * std::cos(s.psi), 1e-15);
  EXPECT_EQ(ch.d2, 1.0);
  double vx = 0;
  double vy = 0;
  VelocityFromChained(s.psi, r, ch.x1, ch.x2, &vx, &vy);
  EXPECT_NEAR(vx, s.vx, 1e-15);
  EXPECT_NEAR(vy, s.vy, 1e-15);
  EXPECT_NEAR(WrapAngle(3 * M_PI), M_PI, 1e-12);
  EXPECT_NEAR(WrapAngle(-M_PI), M_PI, 1e-12);  // (-pi, pi]
}

TEST_F(AmsmcTest, ChainedStatesAreInvariantUnderARotationOfTheScene) {
  Reference r;
  r.psi = 0.2;
  r.vx = 1.2;
  r.vy = 0.1;
  r.ax = 0.3;
  r.ay = -0.2;
  PlantState s;
  s.psi = -0.5;
  s.vx = 0.7;
  s.vy = -0.4;
  const Chained a = ToChained(s, r, 0.3);
  for (double th : {0.5, 2.0, -2.8, M_PI}) {
    const double c = std::cos(th);
    const double sn = std::sin(th);
    Reference rr = r;
    PlantState ss = s;
    rr.psi += th;
    rr.vx = c * r.vx - sn * r.vy;
    rr.vy = sn * r.vx + c * r.vy;
    rr.ax = c * r.ax - sn * r.ay;
    rr.ay = sn * r.ax + c * r.ay;
    ss.psi += th;
    ss.vx = c * s.vx - sn * s.vy;
    ss.vy = sn * s.vx + c * s.vy;
    const Chained b = ToChained(ss, rr, 0.3);
    EXPECT_NEAR(a.x0, b.x0, 1e-14);
    EXPECT_NEAR(a.x1, b.x1, 1e-14);
    EXPECT_NEAR(a.x2, b.x2, 1e-14);
    EXPECT_NEAR(a.a_f, b.a_f, 1e-14);
    EXPECT_NEAR(a.a_l, b.a_l, 1e-14);
  }
}

// delta1 = x1_dot - x2 u0, computed from the plant's own derivative by the chain rule.
double Delta1(const plant::Plant& p, const PlantState& s, const Command& u, const Wrench& w,
              const Reference& r) {
  const plant::PlantDerivative d = p.Derivative(s, u, w);
  const Chained c = ToChained(s, r);
  const double x0_dot = d.psi - r.psi_rate;
  const double sx = std::sin(c.x0);
  const double cx = std::cos(c.x0);
  const double x1_dot = (d.vx - r.ax) * sx + (s.vx - r.vx) * cx * x0_dot - (d.vy - r.ay) * cx +
                        (s.vy - r.vy) * sx * x0_dot;
  return x1_dot - c.x2 * x0_dot;
}

TEST_F(AmsmcTest, Delta1VanishesUnderMatchedDisturbancesWithPsiStarZero) {
  const plant::Plant p(sc_.plant);
  Reference r;  // psi* = 0, constant velocity
  r.vx = M_PI / 2;
  std::mt19937_64 rng(7);
  auto uni = [&rng](double a, double b) {
    return a + (b - a) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
  };
  for (int i = 0; i < 200; ++i) {
    PlantState s;
    s.psi = uni(-1.0, 1.0);
    s.theta = uni(-0.5, 0.5);
    s.vx = uni(-3, 3);
    s.vy = uni(-3, 3);
    Command u;
    u.forward_accel = uni(-100, 100);
    u.yaw_rate = uni(-5, 5);
    u.tau1 = 4.9;
    Wrench matched;
    matched.tau_d1 = uni(-1, 1);
    matched.tau_d3 = uni(-1e-4, 1e-4);
    EXPECT_NEAR(Delta1(p, s, u, matched, r), 0.0, 1e-12 * (1 + std::fabs(u.forward_accel)));
    // A lateral (unmatched) world force breaks the structure: delta1 = -fy c_x0 / m.
    Wrench lateral = matched;
    lateral.fy = 0.05;
    EXPECT_NEAR(Delta1(p, s, u, lateral, r), -0.05 / 0.5 * std::cos(s.psi),
                1e-9 * (1 + std::fabs(u.forward_accel)));
  }
}

TEST_F(AmsmcTest, FourierBasisMatchesDirectEvaluation) {
  const AmsmcController c(sc_.controller, sc_.vehicle());
  BasisVec b;
  BasisVec bd;
  const double t = 12.345;
  c.Basis(t, &b, &bd);
  ASSERT_EQ(b.size(), 11);  // 2N + 1 (E9)
  const double w = 2 * M_PI / 30.0;
  EXPECT_EQ(b(0), 1.0);
  for (int k = 1; k <= 5; ++k) {
    EXPECT_NEAR(b(2 * k - 1), std::cos(k * w * t), 1e-13);
    EXPECT_NEAR(b(2 * k), std::sin(k * w * t), 1e-13);
    EXPECT_NEAR(bd(2 * k - 1), -k * w * std::sin(k * w * t), 1e-13);
    EXPECT_NEAR(bd(2 * k), k * w * std::cos(k * w * t), 1e-13);
  }
}

TEST_F(AmsmcTest, AdaptationIntegratesPlusQInverseBS) {
  const AmsmcController c(sc_.controller, sc_.vehicle());
  const AmsmcInput in = FirstInput(sc_);
  AmsmcState st = c.MakeInitialState(in);
  const AmsmcOutput out = c.Step(in, sc_.dt(), &st);
  // After one step w2 = h q2 b(0) s2(0): positive along b(0) for s2 > 0 (E10: + sign).
  BasisVec b;
  BasisVec bd;
  c.Basis(0.0, &b, &bd);
  for (int i = 0; i < b.size(); ++i) {
    EXPECT_NEAR(st.w2_hat(i), sc_.dt() * 100.0 * b(i) * out.surfaces.s2, 1e-12);
    EXPECT_NEAR(st.w1_hat(i), sc_.dt() * 100.0 * b(i) * out.surfaces.s1, 1e-12);
  }
}

TEST_F(AmsmcTest, PreliminaryLawWhenX0StartsAtZero) {
  // x0(t0) = 0 violates A3: u0 = u0* for T_p, then the normal law.
  const config::Scenario sc = quadsmc::testing::Paper({"initial.psi=0.0"});
  const AmsmcController c(sc.controller, sc.vehicle());
  const AmsmcInput in = FirstInput(sc);
  AmsmcState st = c.MakeInitialState(in);
  EXPECT_EQ(st.phase, Phase::kPreliminary);
  const AmsmcOutput out = c.Step(in, sc.dt(), &st);
  EXPECT_EQ(out.surfaces.u0, 0.5);
  EXPECT_EQ(out.surfaces.alpha1, 0.0);
  EXPECT_EQ(out.surfaces.s2, out.surfaces.x2);
  EXPECT_EQ(out.surfaces.u1_tilde, 0.0);
}

/// Level D closed loop (plant and controller, no disturbance) with eps0 = 1e-3 until the
/// terminal phase latches: |du1| and |ds2| of the entry step, the largest |du1| of the 100 steps
/// before it, the alpha1 those steps used, and alpha1 over the 3 steps after the entry.
struct TerminalEntry {
  double du1{0}, ds2{0}, du1_before{0}, alpha1_before{0};
  std::vector<double> alpha1_after;
};
TerminalEntry RunToTerminalEntry(double blend_s) {
  const config::Scenario sc = quadsmc::testing::Paper(
      {"plant.model=level_d", "controller.terminal.eps0=1e-3",
       "controller.terminal.blend_s=" + std::to_string(blend_s)});
  const plant::Plant plant(sc.plant);
  const guidance::Guidance g(sc.guidance);
  guidance::GuidanceState gs;
  const AmsmcController c(sc.controller, sc.vehicle());
  PlantState s = sc.InitialPlantState();
  AmsmcState st;
  TerminalEntry e;
  std::vector<AmsmcOutput> outs;
  for (Tick k = 0; k < 5000; ++k) {
    s.tick = k;
    const double t = sc.TimeOf(k);
    const AmsmcInput in{s, g.Step({k, t}, sc.dt(), &gs), t};
    if (k == 0) st = c.MakeInitialState(in);
    outs.push_back(c.Step(in, sc.dt(), &st));
    const std::size_t n = outs.size();
    if (n >= 102 && outs[n - 4].surfaces.phase == Phase::kTerminal &&
        outs[n - 5].surfaces.phase == Phase::kNormal) {
      const AmsmcOutput& entry = outs[n - 4];
      const AmsmcOutput& prev = outs[n - 5];
      e.du1 = std::fabs(entry.surfaces.u1 - prev.surfaces.u1);
      e.ds2 = std::fabs(entry.surfaces.s2 - prev.surfaces.s2);
      e.alpha1_before = prev.surfaces.alpha1;
      for (std::size_t i = n - 100; i < n - 4; ++i) {
        e.du1_before = std::max(e.du1_before, std::fabs(outs[i].surfaces.u1 - outs[i - 1].surfaces.u1));
      }
      for (std::size_t i = n - 4; i < n - 1; ++i) e.alpha1_after.push_back(outs[i].surfaces.alpha1);
      return e;
    }
    plant.Step({outs.back().command, DisturbanceSample{}}, sc.dt(), &s);
  }
  ADD_FAILURE() << "the terminal phase never latched";
  return e;
}

TEST(AmsmcTerminalEntry, AlphaOneDropsAtOnceWithoutBlendAndDecaysFromItsLastValueWithIt) {
  // The paper's guard sets alpha1 := 0 at the entry: s2 = x2 - alpha1 jumps by alpha1 and u1 by
  // about k2 alpha1 (Level D, eps0 = 1e-3: far above the monitor's 0.1 m/s^2 per step).
  const TerminalEntry hard = RunToTerminalEntry(0.0);
  ASSERT_GT(std::fabs(hard.alpha1_before), 1e-3);
  EXPECT_NEAR(hard.ds2, std::fabs(hard.alpha1_before), 0.1 * std::fabs(hard.alpha1_before));
  EXPECT_GT(hard.du1, 0.5 * 200.0 * std::fabs(hard.alpha1_before));
  EXPECT_GT(hard.du1, 0.1);
  EXPECT_EQ(hard.alpha1_after[0], 0.0);
  // terminal.blend_s: the entry step keeps the last alpha1, which then decays as exp(-h/blend_s):
  // the entry step's du1 is no larger than the normal phase's own steps.
  const double blend_s = 0.1;
  const TerminalEntry soft = RunToTerminalEntry(blend_s);
  EXPECT_EQ(soft.alpha1_after[0], soft.alpha1_before);
  EXPECT_LT(soft.ds2, 0.01 * std::fabs(soft.alpha1_before));
  EXPECT_LE(soft.du1, std::max(soft.du1_before, 1e-2));
  EXPECT_NEAR(soft.alpha1_after[1] / soft.alpha1_after[0], std::exp(-1e-3 / blend_s), 1e-12);
  EXPECT_NEAR(soft.alpha1_after[2] / soft.alpha1_after[1], std::exp(-1e-3 / blend_s), 1e-12);
}

TEST_F(AmsmcTest, TelemetryStaysFiniteWhenX0GoesSubnormalInALongRun) {
  // x0 = x0(0) e^(-k0 t) is subnormal after ~140 s; x1 / x0 then overflows. In the terminal phase
  // z1 is only logged, and the monitor rejects a non-finite Telemetry sample (a soak died of it).
  const AmsmcController c(sc_.controller, sc_.vehicle());
  AmsmcInput in = FirstInput(sc_);
  AmsmcState st = c.MakeInitialState(in);
  st.phase = Phase::kTerminal;
  in.measured.psi = -1e-320;  // psi* = 0: x0 = psi
  st.x0_prev = in.measured.psi;
  const AmsmcOutput out = c.Step(in, sc_.dt(), &st);
  ASSERT_NE(out.surfaces.x1, 0.0);
  EXPECT_TRUE(std::isfinite(out.surfaces.z1)) << out.surfaces.z1;
  EXPECT_TRUE(std::isfinite(out.command.forward_accel));
}

TEST(AmsmcParamsTest, NegativeTerminalBlendIsRejected) {
  AmsmcParams p;
  p.terminal.blend_s = -0.1;
  const std::vector<FieldError> e = p.Validate();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].path, "terminal.blend_s");
}

TEST(AmsmcParamsTest, ValidateNamesEveryBadValue) {
  AmsmcParams p;
  p.k0 = 0;
  p.k1 = -1;
  p.gamma = 0;
  p.fourier.period_s = 0;
  const std::vector<FieldError> e = p.Validate();
  std::vector<std::string> paths;
  for (const FieldError& fe : e) paths.push_back(fe.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"k0", "k1", "gamma", "fourier.period_s"}));
  EXPECT_THROW(AmsmcController(p, VehicleConstants{}), ConfigError);
}

}  // namespace
}  // namespace quadsmc::controller

namespace quadsmc::controller {
namespace {

// The turning law's model of the heading-frame error dynamics is exact for a constant-speed
// orbit without disturbances (a_f constant, a_l = 0): at the first step (u1_tilde = 0,
// Delta2_hat = 0) the true s2' obtained by moving the plant along its own derivative is -k2 s2,
// and x1' = -(k + D) x1 + psi' s2 up to the eps regularisation. A wrong sign in the psi*'
// coupling, a derivative off by a factor or a missing feed-forward term breaks these equalities.
class TurningLawModel : public ::testing::TestWithParam<double> {};

VehicleConstants VehicleWithDrag(double drag) {
  VehicleConstants v;
  v.drag = drag;
  return v;
}
plant::Plant PlantWithDrag(double drag) {
  plant::PlantParams pp;
  pp.drag = drag;
  return plant::Plant(pp);
}

/// The first step's output at (s, r, t), and the rates of s2 and x1 when the plant moves along
/// its own derivative under that command (no disturbance) and the reference along t.
struct FirstStep {
  AmsmcOutput out;
  double s2_dot{0}, x1_dot{0};
};
FirstStep MoveAlong(const AmsmcController& ctl, const plant::Plant& plant,
                    const guidance::Guidance& guid, const PlantState& s, const Reference& r,
                    double t, double dt) {
  guidance::GuidanceState gs;
  FirstStep f;
  AmsmcState st = ctl.MakeInitialState({s, r, t});
  f.out = ctl.Step({s, r, t}, dt, &st);
  const double delta = 1e-7;
  const plant::PlantDerivative d = plant.Derivative(s, f.out.command, Wrench{});
  PlantState s2 = s;
  s2.vx += delta * d.vx;
  s2.vy += delta * d.vy;
  s2.psi += delta * d.psi;
  const Reference r2 = guid.Step({0, t + delta}, dt, &gs);
  AmsmcState st2 = ctl.MakeInitialState({s2, r2, t + delta});
  const AmsmcOutput out2 = ctl.Step({s2, r2, t + delta}, dt, &st2);
  f.s2_dot = (out2.surfaces.s2 - f.out.surfaces.s2) / delta;
  f.x1_dot = (out2.surfaces.x1 - f.out.surfaces.x1) / delta;
  return f;
}

TEST_P(TurningLawModel, ClosedLoopSurfaceDynamicsMatchTheDesign) {
  const double drag = GetParam();
  guidance::GuidanceParams gp;
  gp.law = guidance::GuidanceLaw::kOrbit;
  gp.orbit.radius = 8.0;
  gp.orbit.speed = 2.0;
  gp.orbit.direction = -1;
  const guidance::Guidance guid(gp, drag);
  AmsmcParams p = quadsmc::testing::Paper().controller;
  p.turning.enabled = true;
  const plant::Plant plant = PlantWithDrag(drag);
  const AmsmcController ctl(p, VehicleWithDrag(drag));
  guidance::GuidanceState gs;
  const double t = 3.0;
  const double dt = 1e-3;
  const Reference r = guid.Step({0, t}, dt, &gs);
  PlantState s;
  s.z = 6.0;
  s.psi = r.psi + 0.2;
  s.vx = r.vx + 0.05;
  s.vy = r.vy - 0.08;
  const FirstStep f = MoveAlong(ctl, plant, guid, s, r, t, dt);
  const AmsmcOutput& out = f.out;
  ASSERT_EQ(out.surfaces.u1_tilde, 0.0);
  ASSERT_GT(std::fabs(out.surfaces.x1), 1e-2);
  const double s2_dot = f.s2_dot;
  const double x1_dot = f.x1_dot;
  // The half-step psi*'' term of the yaw command is 0 on an orbit (psi*'' = 0).
  EXPECT_NEAR(s2_dot, -p.k2 * out.surfaces.s2, 1e-4 * (1.0 + std::fabs(p.k2 * out.surfaces.s2)));
  // x2 = alpha1 + s2, alpha1 = N g(psi'): x1' = -(k G + D) x1 + (G - 1)(a_f s_x0 - a_l c_x0)
  // + psi' s2 with G = psi' g(psi') = psi'^2 / (psi'^2 + eps^2) (1 without the regularisation).
  const double w = out.command.yaw_rate;  // psi' (Level K)
  const double big_g = w * w / (w * w + p.turning.rate_eps * p.turning.rate_eps);
  const Chained c = ToChained(s, r, drag);
  const double x1_dot_design =
      -(p.turning.k * big_g + drag) * c.x1 +
      (big_g - 1.0) * (c.a_f * std::sin(c.x0) - c.a_l * std::cos(c.x0)) + w * out.surfaces.s2;
  EXPECT_NEAR(x1_dot, x1_dot_design, 1e-4 * (1.0 + std::fabs(x1_dot_design)))
      << "x1 " << out.surfaces.x1 << " s2 " << out.surfaces.s2;
}

INSTANTIATE_TEST_SUITE_P(Drag, TurningLawModel, ::testing::Values(0.0, 0.5));

}  // namespace
}  // namespace quadsmc::controller

namespace quadsmc::controller {
namespace {

// The automatic switch (TurningParams::automatic): the weight lambda of the turning law.
TEST(TurningSwitch, WeightIsZeroOnStraightsOneInTurnsAndSmoothBetween) {
  TurningParams p;
  p.automatic = true;
  EXPECT_EQ(TurningWeight(p, 0.0, 5.0).lambda, 0.0);
  EXPECT_EQ(TurningWeight(p, -p.rate_low, 5.0).lambda, 0.0);
  EXPECT_EQ(TurningWeight(p, p.rate_high, 5.0).lambda, 1.0);
  EXPECT_EQ(TurningWeight(p, -2.0, 5.0).lambda, 1.0);
  EXPECT_EQ(TurningWeight(p, 2.0, 5.0).lambda_dot, 0.0);
  // lambda' = d lambda / d|psi*'| * d|psi*'|/dt, against a central difference along a ramp.
  for (double w : {0.03, 0.08, 0.11, 0.15, 0.19, -0.05, -0.13}) {
    const double acc = w > 0 ? 0.7 : -0.7;  // |psi*'| growing
    const double e = 1e-6;
    const double a = TurningWeight(p, w - e * acc, acc).lambda;
    const double b = TurningWeight(p, w + e * acc, acc).lambda;
    const TurningBlend m = TurningWeight(p, w, acc);
    EXPECT_GT(m.lambda, 0.0);
    EXPECT_LT(m.lambda, 1.0);
    EXPECT_NEAR(m.lambda_dot, (b - a) / (2 * e), 1e-6) << w;
  }
}

// Where lambda = 0 the automatic controller is the paper's law bit for bit, where lambda = 1 the
// turning law bit for bit (the same state in, the same command out).
TEST(TurningSwitch, IsExactlyThePaperLawOnStraightsAndTheTurningLawInTurns) {
  const config::Scenario sc = quadsmc::testing::Paper();
  AmsmcParams paper = sc.controller;
  AmsmcParams autom = sc.controller;
  autom.turning.automatic = true;
  const guidance::Guidance g(sc.guidance);
  guidance::GuidanceState gs;
  AmsmcInput in{sc.InitialPlantState(), g.Step({0, 0.0}, sc.dt(), &gs), 0.0};
  {
    const AmsmcController a(paper, sc.vehicle());
    const AmsmcController b(autom, sc.vehicle());
    AmsmcState sa = a.MakeInitialState(in);
    AmsmcState sb = b.MakeInitialState(in);
    for (int k = 0; k < 50; ++k) {
      const AmsmcOutput oa = a.Step(in, sc.dt(), &sa);
      const AmsmcOutput ob = b.Step(in, sc.dt(), &sb);
      ASSERT_EQ(oa.command.forward_accel, ob.command.forward_accel) << k;
      ASSERT_EQ(oa.command.yaw_rate, ob.command.yaw_rate) << k;
      ASSERT_EQ(oa.surfaces.s2, ob.surfaces.s2) << k;
      ASSERT_EQ(oa.surfaces.phase, ob.surfaces.phase) << k;
    }
  }
  // A turning reference (|psi*'| = 0.5 rad/s >= rate_high) from a state off it.
  guidance::GuidanceParams gp;
  gp.law = guidance::GuidanceLaw::kOrbit;
  gp.orbit.radius = 4.0;
  gp.orbit.speed = 2.0;
  const guidance::Guidance orbit(gp, 0.5);
  VehicleConstants v = sc.vehicle();
  v.drag = 0.5;
  in.reference = orbit.Step({0, 1.0}, sc.dt(), &gs);
  in.measured.psi = in.reference.psi + 0.1;
  in.measured.vx = in.reference.vx + 0.03;
  in.measured.vy = in.reference.vy - 0.02;
  AmsmcParams turning = sc.controller;
  turning.turning.enabled = true;
  const AmsmcController a(turning, v);
  const AmsmcController b(autom, v);
  AmsmcState sa = a.MakeInitialState(in);
  AmsmcState sb = b.MakeInitialState(in);
  EXPECT_EQ(sb.phase, Phase::kTerminal);  // no scaled phase in a turn
  for (int k = 0; k < 50; ++k) {
    const AmsmcOutput oa = a.Step(in, sc.dt(), &sa);
    const AmsmcOutput ob = b.Step(in, sc.dt(), &sb);
    ASSERT_EQ(oa.command.forward_accel, ob.command.forward_accel) << k;
    ASSERT_EQ(oa.command.yaw_rate, ob.command.yaw_rate) << k;
    ASSERT_EQ(oa.surfaces.alpha1, ob.surfaces.alpha1) << k;
  }
}

// In the blend (0 < lambda < 1, a waypoint turn's curvature ramp) the surface s2 obeys the
// design s2' = -k2 s2 - (1 - lambda)(k1 x2 + u0 x1) at the first step (Delta2_hat = 0,
// u1_tilde = 0, no disturbance), which needs alpha1' = lambda alpha1_T' + lambda' alpha1_T: a
// missing lambda' term, or a blend of the feed-forward that does not match alpha1, fails.
TEST(TurningSwitch, BlendedSurfaceDynamicsMatchTheDesign) {
  const double drag = 0.5;
  guidance::GuidanceParams gp;
  gp.law = guidance::GuidanceLaw::kWaypoints;
  const guidance::Guidance guid(gp, drag);
  AmsmcParams p = quadsmc::testing::Paper().controller;
  p.turning.automatic = true;
  const plant::Plant plant = PlantWithDrag(drag);
  const AmsmcController ctl(p, VehicleWithDrag(drag));
  guidance::GuidanceState gs;
  // The first turn's entry ramp: the first t with lambda in (0.3, 0.7).
  double t = 0.0;
  Reference r;
  for (; t < 20.0; t += 1e-3) {
    r = guid.Step({0, t}, 1e-3, &gs);
    const double l = TurningWeight(p.turning, r.psi_rate, r.psi_accel).lambda;
    if (l > 0.3 && l < 0.7) break;
  }
  ASSERT_LT(t, 20.0);
  const TurningBlend blend = TurningWeight(p.turning, r.psi_rate, r.psi_accel);
  ASSERT_GT(std::fabs(blend.lambda_dot), 1.0);  // a fast ramp: lambda' matters
  PlantState s;
  s.z = 6.0;
  s.psi = r.psi + 1e-4;  // small: the model neglects a_f' sin x0 (docs/guidance.md section 4)
  s.vx = r.vx + 0.05;
  s.vy = r.vy - 0.08;
  const double dt = 1e-9;  // the half-step psi*'' term of the yaw command vanishes
  const FirstStep f = MoveAlong(ctl, plant, guid, s, r, t, dt);
  const AmsmcOutput& out = f.out;
  ASSERT_EQ(out.surfaces.u1_tilde, 0.0);
  const double s2_dot = f.s2_dot;
  const SlidingTelemetry& o = out.surfaces;
  const double design = -p.k2 * o.s2 - (1.0 - blend.lambda) * (p.k1 * o.x2 + o.u0 * o.x1);
  EXPECT_NEAR(s2_dot, design, 1e-4 * (1.0 + std::fabs(design)))
      << "lambda " << blend.lambda << " lambda' " << blend.lambda_dot;
}

}  // namespace
}  // namespace quadsmc::controller
