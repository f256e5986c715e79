// Live controller swaps in process (issue "Swapping controller variants live"): the paper
// scenario with a swap at t = 10 s to each variant, with and without bumpless transfer; the
// default run untouched by the hot standby; determinism of swap runs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

#include "../support/paper.hpp"
#include "quadsmc/controller/amsmc.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/plant/plant.hpp"
#include "quadsmc/sim/lineup.hpp"

namespace quadsmc {
namespace {
using controller::VariantKind;

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string SwapAt10(const char* variant) {
  return std::string("variants.schedule=[{t_s: 10.0, variant: ") + variant + "}]";
}

struct SwapRun {
  sim::RunResult with;     // bumpless transfer on (the default)
  sim::RunResult without;  // bumpless transfer off
};

/// One run per (variant, bumpless), shared by the tests below.
class SwapAtTenSeconds : public ::testing::TestWithParam<VariantKind> {
 protected:
  static void SetUpTestSuite() {
    runs_ = new std::map<VariantKind, SwapRun>;
    for (VariantKind k : {VariantKind::kAmsmcFosm, VariantKind::kAmsmcSta, VariantKind::kPid,
                          VariantKind::kHover}) {
      const std::string sw = SwapAt10(controller::VariantName(k));
      (*runs_)[k] = {quadsmc::testing::RunPaper({sw}),
                     quadsmc::testing::RunPaper({sw, "variants.bumpless.enabled=false"})};
    }
  }
  static void TearDownTestSuite() { delete runs_; }
  static const SwapRun& Run(VariantKind k) { return runs_->at(k); }
  static std::map<VariantKind, SwapRun>* runs_;
};
std::map<VariantKind, SwapRun>* SwapAtTenSeconds::runs_ = nullptr;

TEST_P(SwapAtTenSeconds, PassesTheVerdictWithOneMeasuredSwap) {
  const sim::RunResult& r = Run(GetParam()).with;
  EXPECT_TRUE(r.verdict.pass) << (r.verdict.failures.empty() ? "" : r.verdict.failures[0]);
  ASSERT_EQ(r.monitor.m.swaps.size(), 1u);
  const monitor::SwapTransient& w = r.monitor.m.swaps[0];
  EXPECT_EQ(w.step, 10000);
  EXPECT_NEAR(w.t, 10.0, 1e-9);
  EXPECT_EQ(w.from, controller::VariantId(VariantKind::kAmsmcSsosm));
  EXPECT_EQ(w.to, controller::VariantId(GetParam()));
  // s2 stays within the verdict's reach band through the transfer
  EXPECT_LT(w.peak_abs_s2_after, 1e-3);
  EXPECT_GE(w.resettle_time_s, 0.0);
  EXPECT_LE(w.resettle_time_s, 0.5);
}

TEST_P(SwapAtTenSeconds, BumplessTransferKeepsTheSwapStepWithinTenTimesTheOrdinaryDu1) {
  const monitor::SwapTransient& w = Run(GetParam()).with.monitor.m.swaps.at(0);
  EXPECT_GT(w.max_du1_before, 1e-3);  // the SSOSM's nu h = 0.01 ripple
  EXPECT_LE(w.du1_at_swap, 10.0 * w.max_du1_before) << w.du1_at_swap;
  EXPECT_LE(w.ratio, 10.0);
  // and no jump hidden in the steps right after it either
  EXPECT_LE(w.max_du1_after, 10.0 * w.max_du1_before) << w.max_du1_after;
}

TEST_P(SwapAtTenSeconds, WithoutBumplessTheRatioIsReportedAndLarger) {
  const SwapRun& r = Run(GetParam());
  ASSERT_EQ(r.without.monitor.m.swaps.size(), 1u);
  const monitor::SwapTransient& on = r.with.monitor.m.swaps[0];
  const monitor::SwapTransient& off = r.without.monitor.m.swaps[0];
  EXPECT_TRUE(std::isfinite(off.ratio));
  EXPECT_EQ(off.max_du1_before, on.max_du1_before);  // same run up to the swap
  if (GetParam() != VariantKind::kPid && GetParam() != VariantKind::kHover) {
    // The AMSMC variants: their robust terms differ from the SSOSM's integral u1_tilde.
    EXPECT_GT(off.ratio, 10.0) << off.ratio;
    EXPECT_GT(off.ratio, on.ratio);
  }
  if (GetParam() == VariantKind::kPid) {
    EXPECT_GT(off.ratio, on.ratio);  // the integral wound up as a standby
  }
}

INSTANTIATE_TEST_SUITE_P(EachVariant, SwapAtTenSeconds,
                         ::testing::Values(VariantKind::kAmsmcFosm, VariantKind::kAmsmcSta,
                                           VariantKind::kPid, VariantKind::kHover),
                         [](const ::testing::TestParamInfo<VariantKind>& i) {
                           std::string n = controller::VariantName(i.param);
                           for (char& ch : n) ch = ch == '-' ? '_' : ch;
                           return n;
                         });

TEST(Variants, DefaultRunAppliesThePapersLawUnchangedAlongsideTheHotStandby) {
  // GIVEN the paper scenario as shipped (hover hot standby, no schedule)
  const config::Scenario sc = quadsmc::testing::Paper({"scenario.duration_s=5.0"});
  ASSERT_EQ(sc.HotVariants(),
            (std::vector<VariantKind>{VariantKind::kAmsmcSsosm, VariantKind::kHover}));
  const std::string a = ::testing::TempDir() + "/variants_runner.csv";
  const std::string b = ::testing::TempDir() + "/variants_direct.csv";
  {
    monitor::TelemetryWriter w(a);
    sim::RunInProcess(sc, &w);
  }
  // WHEN the same loop is written out by hand with AmsmcController alone
  {
    monitor::TelemetryWriter w(b);
    const guidance::Guidance guid(sc.guidance);
    const controller::AmsmcController ctrl(sc.controller, sc.vehicle());
    const disturbance::Disturbance dist(sc.disturbance);
    const plant::Plant plant(sc.plant);
    PlantState ps = sc.InitialPlantState();
    guidance::GuidanceState gs;
    disturbance::DisturbanceState ds = dist.MakeInitialState();
    controller::AmsmcState cs;
    for (Tick k = 0; k <= sc.last_tick(); ++k) {
      const double t = sc.TimeOf(k);
      const Reference ref = guid.Step({k, t}, sc.dt(), &gs);
      const controller::AmsmcInput cin{ps, ref, t};
      if (k == 0) cs = ctrl.MakeInitialState(cin);
      const controller::AmsmcOutput out = ctrl.Step(cin, sc.dt(), &cs);
      const DisturbanceSample dsm = dist.Step({k, t}, sc.dt(), &ds);
      w.Write({t, ps, out.surfaces, out.command, dsm.start, 0, false, {}, {}});
      if (k < sc.last_tick()) plant.Step({out.command, dsm}, sc.dt(), &ps);
    }
  }
  // THEN the traces are byte-identical (variant column 0, swap column 0 throughout)
  const std::string ta = Slurp(a);
  EXPECT_GT(ta.size(), 100000u);
  EXPECT_TRUE(ta == Slurp(b));
  EXPECT_NE(ta.find(",variant,swap\n"), std::string::npos);
  EXPECT_EQ(ta.find(",1\n"), std::string::npos);  // no row has swap = 1
}

TEST(Variants, SwapRunIsDeterministicAndMarksTheSwapRow) {
  const config::Scenario sc = quadsmc::testing::Paper(
      {"scenario.duration_s=3.0",
       "variants.schedule=[{t_s: 1.0, variant: pid}, {t_s: 2.0, variant: amsmc-sta}]"});
  std::string text[2];
  for (int i = 0; i < 2; ++i) {
    const std::string path = ::testing::TempDir() + "/variants_det" + std::to_string(i) + ".csv";
    {
      monitor::TelemetryWriter w(path);
      const sim::RunResult r = sim::RunInProcess(sc, &w);
      ASSERT_EQ(r.monitor.m.swaps.size(), 2u);
      EXPECT_EQ(r.monitor.m.swaps[1].from, controller::VariantId(VariantKind::kPid));
      EXPECT_EQ(r.monitor.m.swaps[1].to, controller::VariantId(VariantKind::kAmsmcSta));
    }
    text[i] = Slurp(path);
  }
  EXPECT_TRUE(text[0] == text[1]);
  // Rows 1000 and 2000 carry swap = 1 and the new variant id; no other row does.
  std::istringstream in(text[0]);
  std::string line;
  std::getline(in, line);
  int swaps = 0;
  while (std::getline(in, line)) {
    const std::size_t comma = line.find(',');
    const long step = std::stol(line.substr(0, comma));
    const std::string tail = line.substr(line.rfind(',', line.size() - 3));
    if (line.back() == '1') {
      ++swaps;
      EXPECT_TRUE(step == 1000 || step == 2000) << step;
      EXPECT_EQ(tail, step == 1000 ? ",3,1" : ",2,1");
    }
  }
  EXPECT_EQ(swaps, 2);
}

TEST(Variants, PidFlownFromTheStartStaysBounded) {
  const sim::RunResult r = quadsmc::testing::RunPaper({"variants.initial=pid", "variants.standbys=[]"});
  const monitor::Metrics& m = r.monitor.m;
  EXPECT_TRUE(m.all_finite);
  EXPECT_TRUE(m.swaps.empty());
  EXPECT_LT(m.max_abs_x2_after, 0.05);  // the speed loop holds x2
  EXPECT_LT(std::fabs(m.psi_end), 1e-3);  // and the heading
  EXPECT_NEAR(m.x_end, 49.5, 0.5);
  EXPECT_GT(m.z_min, 5.5);
  EXPECT_LT(m.z_max, 6.5);
  // A smooth static law cannot remove the lateral error of this nonholonomic-like plant
  // (Brockett): x1 stays near its initial 0.5, bounded.
  EXPECT_LT(m.max_abs_x1_after, 1.0);
}

TEST(Variants, SwapChainThroughEveryVariantAndBackPasses) {
  const sim::RunResult r = quadsmc::testing::RunPaper(
      {"variants.schedule=[{t_s: 10.0, variant: pid}, {t_s: 15.0, variant: amsmc-ssosm}, "
       "{t_s: 20.0, variant: hover}, {t_s: 25.0, variant: amsmc-sta}, "
       "{t_s: 27.5, variant: amsmc-fosm}]"});
  EXPECT_TRUE(r.verdict.pass) << (r.verdict.failures.empty() ? "" : r.verdict.failures[0]);
  ASSERT_EQ(r.monitor.m.swaps.size(), 5u);
  for (const monitor::SwapTransient& w : r.monitor.m.swaps) {
    EXPECT_LT(w.du1_at_swap, 1e-9) << w.t;
    EXPECT_LT(w.peak_abs_s2_after, 1e-2) << w.t;
  }
}


// ------------------------------------------------------- variants.external (external processes)

std::string ConfigErrorOf(const std::vector<std::string>& sets) {
  try {
    (void)quadsmc::testing::Paper(sets);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ExternalVariants, HaveWireIdsFrom200JoinTheLineupAndAreNamedEverywhere) {
  const config::Scenario sc = quadsmc::testing::Paper({"variants.external=[c-pd, rust-lqr]"});
  EXPECT_EQ(sim::VariantIdOf(sc, "c-pd"), 200);
  EXPECT_EQ(sim::VariantIdOf(sc, "rust-lqr"), 201);
  EXPECT_EQ(sim::VariantIdOf(sc, "pid"), controller::VariantId(VariantKind::kPid));
  EXPECT_EQ(sim::VariantIdOf(sc, "nope"), -1);
  EXPECT_TRUE(sim::IsExternalVariant(sc, 201));
  EXPECT_FALSE(sim::IsExternalVariant(sc, 202));
  EXPECT_FALSE(sim::IsExternalVariant(sc, 3));
  const sim::ControllerLineup l = sim::LineupOf(sc);
  // Not hot (nobody starts them), but the plant accepts their commands: joinable, after the builtins.
  EXPECT_EQ(l.variants, (std::vector<std::int32_t>{0, 4}));
  ASSERT_GE(l.joinable.size(), 2u);
  EXPECT_EQ(l.joinable[l.joinable.size() - 2], 200);
  EXPECT_EQ(l.joinable.back(), 201);
  EXPECT_EQ(l.joinable_names.back(), "rust-lqr");
  const std::vector<std::int32_t> known = l.known();
  EXPECT_NE(std::find(known.begin(), known.end(), 200), known.end());
  const plant::ArbiterConfig a = sim::ArbiterConfigOf(sc);
  EXPECT_EQ(a.joinable.back(), 201);
  EXPECT_NE(sim::VariantNamesOf(sc).find("c-pd (external)"), std::string::npos);
  EXPECT_EQ(config::VariantNameOfId(200, sc), "c-pd");
  EXPECT_EQ(config::VariantNameOfId(0, sc), "amsmc-ssosm");
  // Without the scenario, tools say what the id is until they learn the names.
  EXPECT_EQ(config::VariantNameOfId(205), "external variant 205");
  // The paper's lineup is untouched by an empty list.
  const sim::ControllerLineup paper = sim::LineupOf(quadsmc::testing::Paper());
  EXPECT_EQ(std::count_if(paper.joinable.begin(), paper.joinable.end(), [](std::int32_t id) { return id >= 200; }), 0);
}

TEST(ExternalVariants, ValidationNamesTheKey) {
  std::string e = ConfigErrorOf({"variants.external=[pid]"});
  EXPECT_NE(e.find("variants.external.0: 'pid' is a builtin variant's name"), std::string::npos) << e;
  e = ConfigErrorOf({"variants.external=[a, b, a]"});
  EXPECT_NE(e.find("variants.external.2: 'a' is listed twice"), std::string::npos) << e;
  e = ConfigErrorOf({"variants.external=['']"});
  EXPECT_NE(e.find("variants.external.0: a name of 1..63 characters"), std::string::npos) << e;
  e = ConfigErrorOf({"variants.external=[a, b, c, d, e, f, g, h, i]"});
  EXPECT_NE(e.find("variants.external: at most 8 external variants (got 9)"), std::string::npos) << e;
  EXPECT_EQ(ConfigErrorOf({"variants.external=[a, b, c, d, e, f, g, h]"}), "");
}

TEST(ExternalVariants, CannotBeInTheLaunchTimeLineup) {
  const std::string why = "is an external variant (variants.external): its process is not started by quadsmc";
  std::string e = ConfigErrorOf({"variants.external=[c-pd]", "variants.standbys=[hover, c-pd]"});
  EXPECT_NE(e.find("variants.standbys.1: 'c-pd' " + why), std::string::npos) << e;
  e = ConfigErrorOf({"variants.external=[c-pd]", "variants.schedule=[{t_s: 10.0, variant: c-pd}]"});
  EXPECT_NE(e.find("variants.schedule.0.variant: 'c-pd' " + why), std::string::npos) << e;
  e = ConfigErrorOf({"variants.external=[c-pd]", "events=[{t_s: 10.0, action: 'swap c-pd'}]"});
  EXPECT_NE(e.find("events.0.action: 'c-pd' " + why), std::string::npos) << e;
  e = ConfigErrorOf({"variants.external=[c-pd]", "variants.initial=c-pd"});
  EXPECT_NE(e.find("variants.initial: must be one of"), std::string::npos) << e;
}

}  // namespace
}  // namespace quadsmc
