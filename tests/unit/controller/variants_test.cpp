// Controller variants (controller/variants.hpp): names and ids, each law's defining property,
// bumpless alignment, and the hot-set bank.
#include "quadsmc/controller/variants.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "../../support/paper_config.hpp"
#include "quadsmc/controller/chained.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/plant/plant.hpp"

namespace quadsmc::controller {
namespace {

class VariantsTest : public ::testing::Test {
 protected:
  config::Scenario sc_ = quadsmc::testing::Paper();
  double h_ = sc_.dt();

  VariantController Make(VariantKind k, const VariantsParams* vp = nullptr) const {
    return VariantController(k, sc_.controller, vp ? *vp : sc_.variants.params, sc_.vehicle());
  }
  /// The paper's reference (psi* = 0, x_dot* = pi/2) and a plant state with chained (x0, x1, x2).
  AmsmcInput InputWith(double x0, double x1, double x2, double t = 0.0, Tick tick = 0) const {
    AmsmcInput in;
    in.reference.vx = M_PI / 2;
    in.measured.tick = tick;
    in.measured.psi = x0;
    in.measured.z = 6.0;
    VelocityFromChained(x0, in.reference, x1, x2, &in.measured.vx, &in.measured.vy);
    in.t = t;
    return in;
  }
  AmsmcInput PaperFirstInput() const {
    const guidance::Guidance g(sc_.guidance);
    guidance::GuidanceState gs;
    return {sc_.InitialPlantState(), g.Step({0, 0.0}, h_, &gs), 0.0};
  }
};

TEST(VariantNames, RoundTripAndStableIds) {
  const char* names[] = {"amsmc-ssosm", "amsmc-fosm", "amsmc-sta", "pid", "hover"};
  for (int i = 0; i < kVariantCount; ++i) {
    const VariantKind k = kAllVariants[i];
    EXPECT_EQ(VariantId(k), i);
    EXPECT_STREQ(VariantName(k), names[i]);
    ASSERT_TRUE(ParseVariant(names[i]).has_value());
    EXPECT_EQ(*ParseVariant(names[i]), k);
    ASSERT_TRUE(VariantFromId(i).has_value());
    EXPECT_EQ(*VariantFromId(i), k);
  }
  EXPECT_FALSE(ParseVariant("AMSMC-SSOSM").has_value());
  EXPECT_FALSE(ParseVariant("").has_value());
  EXPECT_FALSE(VariantFromId(5).has_value());
  EXPECT_FALSE(VariantFromId(-1).has_value());
  EXPECT_EQ(VariantNameList(), "amsmc-ssosm, amsmc-fosm, amsmc-sta, pid, hover");
}

TEST_F(VariantsTest, SsosmVariantIsBitIdenticalToAmsmcControllerInClosedLoop) {
  // GIVEN the paper's law directly and through the variant wrapper
  const AmsmcController direct(sc_.controller, sc_.vehicle());
  const VariantController wrapped = Make(VariantKind::kAmsmcSsosm);
  const plant::Plant plant(sc_.plant);
  const guidance::Guidance g(sc_.guidance);
  guidance::GuidanceState gs;
  PlantState ps = sc_.InitialPlantState();
  AmsmcState a;
  VariantState b;
  // WHEN both run 3000 steps on the same inputs (the direct one drives the plant)
  for (Tick k = 0; k < 3000; ++k) {
    const AmsmcInput in{ps, g.Step({k, sc_.TimeOf(k)}, h_, &gs), sc_.TimeOf(k)};
    if (k == 0) {
      a = direct.MakeInitialState(in);
      b = wrapped.MakeInitialState(in);
    }
    const AmsmcOutput oa = direct.Step(in, h_, &a);
    const AmsmcOutput ob = wrapped.Step(in, h_, &b);
    // THEN every command and telemetry value is the same double
    ASSERT_EQ(std::memcmp(&oa.command, &ob.command, sizeof(Command)), 0) << "step " << k;
    ASSERT_EQ(oa.surfaces.u1, ob.surfaces.u1) << "step " << k;
    ASSERT_EQ(oa.surfaces.s2, ob.surfaces.s2) << "step " << k;
    ASSERT_EQ(oa.surfaces.sigma_max, ob.surfaces.sigma_max) << "step " << k;
    plant::PlantInput pin;
    pin.command = oa.command;
    plant.Step(pin, h_, &ps);
  }
}

TEST_F(VariantsTest, FosmTermIsLinearInsideTheBoundaryLayerAndSaturatesOutside) {
  VariantsParams vp = sc_.variants.params;
  vp.fosm.gain = 2.0;
  vp.fosm.boundary_layer = 0.01;
  const VariantController c = Make(VariantKind::kAmsmcFosm, &vp);
  // x1 = 0 and w_hat = 0 at t0: s1 = 0, alpha1 = 0, so s2 = x2.
  auto term = [&](double s2) {
    const AmsmcInput in = InputWith(-0.3, 0.0, s2);
    VariantState st = c.MakeInitialState(in);
    const AmsmcOutput out = c.Step(in, h_, &st);
    EXPECT_NEAR(out.surfaces.s2, s2, 1e-14);
    EXPECT_NEAR(out.surfaces.u1, out.surfaces.u1_bar + out.surfaces.u1_tilde, 1e-12);
    return out.surfaces.u1_tilde;
  };
  // Inside |s2| < phi: -(K/d2) s2/phi, d2 = 1
  for (double s2 : {-0.009, -0.004, 0.001, 0.005, 0.0099}) {
    EXPECT_NEAR(term(s2), -2.0 * s2 / 0.01, 1e-11) << s2;
  }
  EXPECT_NEAR(term(0.002) / term(0.004), 0.5, 1e-9);
  // Outside: -K sign(s2)
  EXPECT_NEAR(term(0.5), -2.0, 1e-15);
  EXPECT_NEAR(term(-0.02), 2.0, 1e-15);
}

TEST_F(VariantsTest, StaUpdatesItsIntegratorWithMinusKbSignS2) {
  const VariantController c = Make(VariantKind::kAmsmcSta);
  const double ka = sc_.variants.params.sta.k_a;
  const double kb = sc_.variants.params.sta.k_b;
  const AmsmcInput in = InputWith(-0.3, 0.0, 0.04);  // s2 = 0.04 > 0
  VariantState st = c.MakeInitialState(in);
  st.amsmc.sta_v = 0.25;
  const AmsmcOutput out = c.Step(in, h_, &st);
  // u1_tilde uses v before the update; v' = -k_b sign(s2)
  EXPECT_NEAR(out.surfaces.u1_tilde, -ka * std::sqrt(out.surfaces.s2) + 0.25, 1e-14);
  EXPECT_NEAR(st.amsmc.sta_v, 0.25 - h_ * kb, 1e-15);
  EXPECT_NEAR(out.surfaces.nu, -kb, 1e-15);
  EXPECT_EQ(out.surfaces.sigma_max, 0.0);
  // Negative s2: the integrator moves the other way
  const AmsmcInput neg = InputWith(-0.3, 0.0, -0.09);
  VariantState st2 = c.MakeInitialState(neg);
  const AmsmcOutput out2 = c.Step(neg, h_, &st2);
  EXPECT_NEAR(out2.surfaces.u1_tilde, ka * std::sqrt(-out2.surfaces.s2), 1e-14);
  EXPECT_NEAR(st2.amsmc.sta_v, h_ * kb, 1e-15);
}

TEST_F(VariantsTest, PidIntegratorFreezesWhileSaturatedAndStaysWithinItsLimit) {
  const VariantController c = Make(VariantKind::kPid);
  const PidParams& q = sc_.variants.params.pid;
  // GIVEN a speed error so large that the proportional part alone exceeds accel_limit
  const AmsmcInput big = InputWith(-0.3, 0.0, -10.0);  // kp_v * 10 = 200 > 50
  VariantState st = c.MakeInitialState(big);
  for (int i = 0; i < 1000; ++i) {
    const AmsmcOutput out = c.Step(big, h_, &st);
    // THEN u1 is held at the limit and the integrator does not wind up
    EXPECT_EQ(out.command.forward_accel, q.accel_limit);
    EXPECT_EQ(st.base.integral, 0.0);
  }
  // GIVEN an error the integrator can act on without saturating u1
  const AmsmcInput small = InputWith(-0.3, 0.0, -0.5);  // P = 10 m/s^2
  VariantState st2 = c.MakeInitialState(small);
  double prev = 0.0;
  for (int i = 0; i < 20000; ++i) {
    const AmsmcOutput out = c.Step(small, h_, &st2);
    EXPECT_GE(st2.base.integral, prev);  // integrates -ki x2 > 0 ...
    EXPECT_LE(st2.base.integral, q.integral_limit);  // ... up to its clamp
    EXPECT_LE(std::fabs(out.command.forward_accel), q.accel_limit);
    prev = st2.base.integral;
  }
  EXPECT_EQ(st2.base.integral, q.integral_limit);
  // Yaw: PD on the heading error (x1 = 0: no lateral term), limited
  EXPECT_GT(c.Step(InputWith(-0.3, 0.0, 0.0), h_, &st2).surfaces.u0, 0.0);
  VariantState st3 = c.MakeInitialState(InputWith(-3.0, 0.0, 0.0));
  EXPECT_EQ(c.Step(InputWith(-3.0, 0.0, 0.0), h_, &st3).surfaces.u0, q.yaw_rate_limit);
}

TEST_F(VariantsTest, PidLateralTermMakesX1SquaredNonIncreasing) {
  VariantsParams vp = sc_.variants.params;
  vp.pid.heading_kp = 1e-9;  // isolate the lateral correction
  vp.pid.heading_kd = 0.0;
  const VariantController c = Make(VariantKind::kPid, &vp);
  for (double x1 : {-0.4, 0.3}) {
    for (double x2 : {-0.7, 0.5}) {
      const AmsmcInput in = InputWith(-0.2, x1, x2);
      VariantState st = c.MakeInitialState(in);
      const double u0 = c.Step(in, h_, &st).surfaces.u0;
      EXPECT_LT(x1 * u0 * x2, 0.0);  // (x1^2/2)' = x1 x1' = x1 u0 x2 in the scenario
    }
  }
}

TEST_F(VariantsTest, HoverSaturatesItsAccelerationAndYawRate) {
  const VariantController c = Make(VariantKind::kHover);
  const HoverParams& q = sc_.variants.params.hover;
  const AmsmcInput fast = InputWith(-2.0, 0.0, 3.0);
  VariantState st = c.MakeInitialState(fast);
  const AmsmcOutput out = c.Step(fast, h_, &st);
  EXPECT_EQ(out.command.forward_accel, -q.accel_limit);
  EXPECT_EQ(out.surfaces.u0, q.yaw_rate_limit);
  EXPECT_EQ(out.surfaces.u1_tilde, 0.0);
  // Inside the limits it is the linear law u1 = -k_v x2, u0 = -k_h x0
  const AmsmcInput near = InputWith(-0.1, 0.0, 0.01);
  VariantState st2 = c.MakeInitialState(near);
  const AmsmcOutput o2 = c.Step(near, h_, &st2);
  EXPECT_NEAR(o2.command.forward_accel, -q.speed_gain * 0.01, 1e-12);
  EXPECT_NEAR(o2.surfaces.u0, q.heading_gain * 0.1, 1e-12);
  // The shared loops are the AMSMC's: same tau1 and tau3 for the same state
  const AmsmcController paper(sc_.controller, sc_.vehicle());
  AmsmcState ps = paper.MakeInitialState(near);
  const AmsmcOutput op = paper.Step(near, h_, &ps);
  EXPECT_EQ(o2.command.tau1, op.command.tau1);
  EXPECT_EQ(o2.command.tau3, op.command.tau3);
}

TEST_F(VariantsTest, EveryVariantLogsThePapersChainedStatesAndSurfaces) {
  const AmsmcInput in = InputWith(-0.4, 0.2, 0.3);
  for (VariantKind k : kAllVariants) {
    const VariantController c = Make(k);
    VariantState st = c.MakeInitialState(in);
    const AmsmcOutput out = c.Step(in, h_, &st);
    EXPECT_NEAR(out.surfaces.x0, -0.4, 1e-15) << VariantName(k);
    EXPECT_NEAR(out.surfaces.x1, 0.2, 1e-15) << VariantName(k);
    EXPECT_NEAR(out.surfaces.x2, 0.3, 1e-15) << VariantName(k);
    EXPECT_NEAR(out.surfaces.s1, 0.2 / -0.4, 1e-15) << VariantName(k);
    // alpha1 = k1 s1 / k0 (w1_hat = 0 at t0), s2 = x2 - alpha1
    EXPECT_NEAR(out.surfaces.s2, 0.3 - 100.0 * (0.2 / -0.4) / 5.0, 1e-12) << VariantName(k);
    EXPECT_EQ(out.surfaces.u1, out.command.forward_accel) << VariantName(k);
    EXPECT_NEAR(out.command.yaw_rate, out.surfaces.u0, 1e-15) << VariantName(k);
  }
}

/// Each variant runs as a standby while the paper's law flies for 1.5 s, then takes over aligned
/// to a command 0.7 m/s^2 and 0.05 rad/s away from the paper's.
class AlignTest : public VariantsTest, public ::testing::WithParamInterface<VariantKind> {};

TEST_P(AlignTest, FirstCommandAfterAlignToEqualsTheAppliedOne) {
  const VariantKind kind = GetParam();
  const VariantController c = Make(kind);
  const AmsmcController paper(sc_.controller, sc_.vehicle());
  const plant::Plant plant(sc_.plant);
  const guidance::Guidance g(sc_.guidance);
  guidance::GuidanceState gs;
  PlantState ps = sc_.InitialPlantState();
  AmsmcState pst;
  VariantState st;
  Command applied;
  Tick k = 0;
  AmsmcInput in;
  for (; k < 1500; ++k) {  // the standby tracks while the paper's law flies
    in = {ps, g.Step({k, sc_.TimeOf(k)}, h_, &gs), sc_.TimeOf(k)};
    if (k == 0) {
      pst = paper.MakeInitialState(in);
      st = c.MakeInitialState(in);
    }
    applied = paper.Step(in, h_, &pst).command;
    (void)c.Step(in, h_, &st);
    plant::PlantInput pin;
    pin.command = applied;
    plant.Step(pin, h_, &ps);
  }
  in = {ps, g.Step({k, sc_.TimeOf(k)}, h_, &gs), sc_.TimeOf(k)};
  // An applied command well away from what this variant would do
  applied.forward_accel += 0.7;
  applied.yaw_rate += 0.05;
  VariantState probe = st;
  const Command own = c.Step(in, h_, &probe).command;
  c.AlignTo(in, applied, h_, &st);
  const AmsmcOutput out = c.Step(in, h_, &st);
  const double decay = std::exp(-h_ / sc_.variants.params.bumpless.offset_tau_s);
  EXPECT_NEAR(out.command.forward_accel, applied.forward_accel, 1e-12);
  EXPECT_NEAR(out.command.yaw_rate, applied.yaw_rate, 1e-12);
  EXPECT_EQ(out.surfaces.u1, out.command.forward_accel);
  // Where an integrator exists it took the difference: no lasting u1 offset.
  if (kind == VariantKind::kAmsmcSsosm || kind == VariantKind::kAmsmcSta ||
      kind == VariantKind::kPid) {
    EXPECT_EQ(st.u1_offset, 0.0);
  } else {
    // No integrator: the whole difference is an offset, decaying with offset_tau_s
    EXPECT_NEAR(st.u1_offset, (applied.forward_accel - own.forward_accel) * decay, 1e-12);
  }
  if (kind == VariantKind::kAmsmcSsosm) {
    EXPECT_EQ(out.surfaces.sigma_max, out.surfaces.s2);  // sigma_M := s2 at the take-over
  }
  EXPECT_NEAR(st.yaw_offset, (applied.yaw_rate - own.yaw_rate) * decay, 1e-12);
  if (kind == VariantKind::kAmsmcFosm || kind == VariantKind::kAmsmcSta) {
    // u0 = -k0 x0 as the paper's: only the 0.05 and one step of x0 decay to absorb
    EXPECT_NEAR(st.yaw_offset, 0.05 * decay, 1e-4);
  }
}

INSTANTIATE_TEST_SUITE_P(AllVariants, AlignTest, ::testing::ValuesIn(kAllVariants),
                         [](const ::testing::TestParamInfo<VariantKind>& i) {
                           std::string n = VariantName(i.param);
                           for (char& ch : n) ch = ch == '-' ? '_' : ch;
                           return n;
                         });

TEST_F(VariantsTest, TransferOffsetsDecayExponentially) {
  const VariantController c = Make(VariantKind::kHover);
  const AmsmcInput in = InputWith(-0.1, 0.0, 0.0);
  VariantState st = c.MakeInitialState(in);
  st.u1_offset = 1.0;
  const double tau = sc_.variants.params.bumpless.offset_tau_s;
  const double base = -sc_.variants.params.hover.speed_gain * 0.0;
  for (int i = 0; i < 5; ++i) {
    const AmsmcOutput out = c.Step(in, h_, &st);
    EXPECT_NEAR(out.command.forward_accel - base, std::exp(-i * h_ / tau), 1e-12);
  }
}

TEST_F(VariantsTest, BankAppliesTheActiveVariantAndSwapsAtTheRequestedStep) {
  const VariantBank bank({VariantKind::kAmsmcSsosm, VariantKind::kHover, VariantKind::kPid},
                         sc_.controller, sc_.variants.params, sc_.vehicle());
  EXPECT_EQ(bank.IndexOf(VariantKind::kPid), 2);
  EXPECT_EQ(bank.IndexOf(VariantKind::kAmsmcSta), -1);
  const AmsmcController paper(sc_.controller, sc_.vehicle());
  const AmsmcInput in0 = PaperFirstInput();
  BankState bs = bank.MakeInitialState(in0);
  AmsmcState ps = paper.MakeInitialState(in0);
  ASSERT_EQ(bs.members.size(), 3u);
  const AmsmcOutput a = bank.Step(in0, h_, std::nullopt, &bs);
  const AmsmcOutput b = paper.Step(in0, h_, &ps);
  EXPECT_EQ(std::memcmp(&a.command, &b.command, sizeof(Command)), 0);
  EXPECT_EQ(bank.Active(bs), VariantKind::kAmsmcSsosm);
  // A variant that is not hot is ignored; a hot one takes over at this very step, aligned.
  AmsmcInput in1 = in0;
  in1.measured.tick = 1;
  in1.t = h_;
  (void)bank.Step(in1, h_, VariantKind::kAmsmcSta, &bs);
  EXPECT_EQ(bank.Active(bs), VariantKind::kAmsmcSsosm);
  const Command before = bs.applied;
  in1.measured.tick = 2;
  in1.t = 2 * h_;
  const AmsmcOutput c = bank.Step(in1, h_, VariantKind::kPid, &bs);
  EXPECT_EQ(bank.Active(bs), VariantKind::kPid);
  EXPECT_NEAR(c.command.forward_accel, before.forward_accel, 1e-9);
  EXPECT_NEAR(c.command.yaw_rate, before.yaw_rate, 1e-12);
}

TEST_F(VariantsTest, BankWithoutBumplessAppliesTheIncomingLawAsIs) {
  VariantsParams vp = sc_.variants.params;
  vp.bumpless.enabled = false;
  const VariantBank bank({VariantKind::kAmsmcSsosm, VariantKind::kHover}, sc_.controller, vp,
                         sc_.vehicle());
  const VariantController hover = Make(VariantKind::kHover, &vp);
  const AmsmcInput in = PaperFirstInput();
  BankState bs = bank.MakeInitialState(in);
  VariantState hs = hover.MakeInitialState(in);
  (void)hover.Step(in, h_, &hs);
  (void)bank.Step(in, h_, std::nullopt, &bs);
  AmsmcInput in1 = in;
  in1.measured.tick = 1;
  in1.t = h_;
  const AmsmcOutput o = bank.Step(in1, h_, VariantKind::kHover, &bs);
  EXPECT_EQ(o.command.forward_accel, hover.Step(in1, h_, &hs).command.forward_accel);
}

TEST_F(VariantsTest, BadParametersAndHotSetsAreConfigErrors) {
  VariantsParams vp;
  vp.fosm.boundary_layer = 0.0;
  vp.sta.k_b = -1.0;
  vp.pid.accel_limit = 0.0;
  vp.hover.speed_gain = 0.0;
  vp.bumpless.offset_tau_s = 0.0;
  std::vector<std::string> paths;
  for (const FieldError& e : vp.Validate()) paths.push_back(e.path);
  EXPECT_EQ(paths, (std::vector<std::string>{"bumpless.offset_tau_s", "fosm.boundary_layer",
                                             "sta.k_b", "pid.accel_limit", "hover.speed_gain"}));
  EXPECT_THROW(Make(VariantKind::kPid, &vp), ConfigError);
  EXPECT_THROW(VariantBank({}, sc_.controller, sc_.variants.params, sc_.vehicle()), ConfigError);
  try {
    const VariantBank b({VariantKind::kHover, VariantKind::kHover}, sc_.controller,
                        sc_.variants.params, sc_.vehicle());
    FAIL() << "duplicates accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("variants.hot.1: hover is listed twice"),
              std::string::npos)
        << e.what();
  }
}

TEST_F(VariantsTest, PluginIdsAreAboveTheBuiltinsAndNeedTheirScenariosPlugin) {
  // Ids 100..199 denote variants.plugins[id - 100]; the builtins keep 0..4.
  EXPECT_EQ(VariantFromId(100), PluginKind(0));
  EXPECT_EQ(VariantFromId(199), PluginKind(99));
  EXPECT_FALSE(VariantFromId(200).has_value());
  EXPECT_FALSE(VariantFromId(5).has_value());
  EXPECT_TRUE(IsPlugin(PluginKind(3)));
  EXPECT_EQ(PluginIndex(PluginKind(3)), 3);
  for (VariantKind k : kAllVariants) EXPECT_FALSE(IsPlugin(k));
  EXPECT_STREQ(VariantName(PluginKind(0)), "plugin");
  EXPECT_FALSE(ParseVariant("plugin").has_value());
  // Without that plugin in the scenario (or not loaded) a plugin variant is refused.
  try {
    (void)Make(PluginKind(0));
    FAIL() << "no variants.plugins: must throw";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("no plugin with wire id 100"), std::string::npos) << e.what();
  }
  VariantsParams vp = sc_.variants.params;
  vp.plugins.push_back({});
  vp.plugins.back().name = "x";
  try {
    (void)Make(PluginKind(0), &vp);
    FAIL() << "an unloaded plugin: must throw";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("variants.plugins.0.library: plugin x is not loaded"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace quadsmc::controller
