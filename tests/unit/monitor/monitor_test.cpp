#include "quadsmc/monitor/monitor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <string>

namespace quadsmc::monitor {
namespace {

// A synthetic converging run: s2 = s0 e^{-20 t}, x-states decaying, u1 smooth.
MonitorState Feed(const Monitor& m, double (*u1)(double), double nan_at = -1) {
  MonitorState st;
  for (int k = 0; k <= 10000; ++k) {
    const double t = k * 1e-3;
    TelemetryRow r;
    r.t = t;
    r.state.tick = k;
    r.state.z = 6.0;
    r.surfaces.s2 = 10.0 * std::exp(-20 * t);
    r.surfaces.x0 = -0.7 * std::exp(-5 * t);
    r.surfaces.x1 = 0.5 * std::exp(-30 * t);
    r.surfaces.x2 = 0.5 * std::exp(-30 * t);
    r.surfaces.u1 = u1(t);
    if (nan_at >= 0 && std::fabs(t - nan_at) < 1e-9) {
      r.state.x = std::numeric_limits<double>::quiet_NaN();
    }
    m.Step(r, &st);
  }
  return st;
}

MonitorParams Criteria() {
  MonitorParams c;
  c.max_reaching_time_s = 1.0;
  c.x0_bound = 0.1;
  c.x1_bound = 1e-3;
  c.x2_bound = 1e-2;
  return c;
}

TEST(Monitor, ConvergingRunPasses) {
  const Monitor m(Criteria());
  const MonitorState st = Feed(m, [](double t) { return std::sin(t); });
  const Verdict v = m.Judge(st);
  EXPECT_TRUE(v.pass) << (v.failures.empty() ? "" : v.failures[0]);
  // |s2| <= 1e-3 first at t = ln(1e4)/20 = 0.4605 s
  EXPECT_NEAR(st.m.reaching_time_s, 0.461, 1e-3);
  EXPECT_EQ(st.m.steps, 10001);
  EXPECT_NEAR(st.m.s2_0, 10.0, 0);
}

TEST(Monitor, DiscontinuousU1Fails) {
  const Monitor m(Criteria());
  const MonitorState st = Feed(m, [](double t) { return t > 5.0 ? 1.0 : 0.0; });
  const Verdict v = m.Judge(st);
  ASSERT_FALSE(v.pass);
  EXPECT_NE(v.failures[0].find("u1 discontinuity"), std::string::npos) << v.failures[0];
}

TEST(Monitor, NonFiniteValueFailsAndNamesTheStep) {
  const Monitor m(Criteria());
  const MonitorState st = Feed(m, [](double) { return 0.0; }, 2.0);
  const Verdict v = m.Judge(st);
  ASSERT_FALSE(v.pass);
  EXPECT_EQ(st.m.first_nonfinite_step, 2000);
  EXPECT_NE(v.failures[0].find("step 2000"), std::string::npos);
}

TEST(Monitor, TooSlowReachingFails) {
  MonitorParams c = Criteria();
  c.max_reaching_time_s = 0.3;
  const Monitor m(c);
  const Verdict v = m.Judge(Feed(m, [](double) { return 0.0; }));
  ASSERT_FALSE(v.pass);
  EXPECT_NE(v.failures[0].find("reaching time"), std::string::npos);
}

TEST(TelemetryWriterTest, HeaderHasThePaperColumnsAndRowsMatch) {
  const std::string path = ::testing::TempDir() + "/tel_test.csv";
  {
    TelemetryWriter w(path);
    TelemetryRow r;
    r.t = 0.001;
    r.state.tick = 1;
    r.surfaces.s2 = 0.1 + 1e-17 * 7;  // the next doubles after 0.1 must stay distinct
    w.Write(r);
  }
  std::ifstream in(path);
  std::string header;
  std::string row;
  std::getline(in, header);
  std::getline(in, row);
  for (const char* col : {"t", "x", "y", "z", "vx", "vy", "vz", "theta", "psi", "x0", "x1", "x2",
                          "s1", "s2", "s2dot", "u0", "u1", "u1_bar", "u1_tilde", "sigma_max",
                          "delta1_hat", "delta2_hat", "tau1", "tau3", "terminal"}) {
    EXPECT_NE(("," + header + ",").find("," + std::string(col) + ","), std::string::npos) << col;
  }
  EXPECT_NE(row.find(",0.10000000000000007,"), std::string::npos) << row;
  EXPECT_EQ(row.rfind("1,", 0), 0u);
  EXPECT_THROW(TelemetryWriter("/nonexistent-dir/x.csv"), std::runtime_error);
}

// A run with a controller swap at step 500: u1 ripples by 0.01 per step, jumps by `jump` at the
// swap, s2 leaves the reach band for 50 steps after it.
MonitorState FeedSwap(const Monitor& m, double jump, std::int32_t to = 3) {
  MonitorState st;
  for (int k = 0; k <= 2000; ++k) {
    TelemetryRow r;
    r.t = k * 1e-3;
    r.state.tick = k;
    r.variant = k >= 500 ? to : 0;
    r.surfaces.u1 = 0.01 * (k % 2) + (k >= 500 ? jump : 0.0);
    r.surfaces.s2 = (k >= 500 && k < 550) ? 5e-3 * (k == 520 ? 2.0 : 1.0) : 1e-4;
    m.Step(r, &st);
  }
  return st;
}

TEST(MonitorSwaps, MeasuresTheTransferTransientOfEachSwap) {
  const Monitor m(Criteria());
  const MonitorState st = FeedSwap(m, 0.5);
  ASSERT_EQ(st.m.swaps.size(), 1u);
  const SwapTransient& w = st.m.swaps[0];
  EXPECT_EQ(w.step, 500);
  EXPECT_NEAR(w.t, 0.5, 1e-12);
  EXPECT_EQ(w.from, 0);
  EXPECT_EQ(w.to, 3);
  EXPECT_NEAR(w.max_du1_before, 0.01, 1e-12);
  EXPECT_NEAR(w.du1_at_swap, 0.49, 1e-12);  // step 500: u1 goes 0.01 -> 0.5
  EXPECT_NEAR(w.ratio, 49.0, 1e-9);
  EXPECT_NEAR(w.max_du1_after, 0.49, 1e-12);
  EXPECT_NEAR(w.peak_abs_s2_after, 1e-2, 1e-15);
  // |s2| back under 1e-3 at step 550 and staying there for 0.1 s
  EXPECT_NEAR(w.resettle_time_s, 0.05, 1e-9);
  // The verdict itself is not changed by a swap
  EXPECT_EQ(st.m.steps, 2001);
}

TEST(MonitorSwaps, NoSwapNoRecordAndNeverResettlingIsMinusOne) {
  const Monitor m(Criteria());
  EXPECT_TRUE(Feed(m, [](double t) { return std::sin(t); }).m.swaps.empty());
  MonitorState st;
  for (int k = 0; k <= 300; ++k) {
    TelemetryRow r;
    r.t = k * 1e-3;
    r.state.tick = k;
    r.variant = k >= 200 ? 4 : 0;
    r.surfaces.s2 = k >= 200 ? 0.5 : 0.0;
    m.Step(r, &st);
  }
  ASSERT_EQ(st.m.swaps.size(), 1u);
  EXPECT_EQ(st.m.swaps[0].resettle_time_s, -1.0);
  EXPECT_EQ(st.m.swaps[0].ratio, 0.0);  // u1 never moved: 0 / 0 is reported as 0
}

TEST(TelemetryWriterTest, VariantAndSwapColumnsComeLast) {
  const std::string path = ::testing::TempDir() + "/tel_swap.csv";
  {
    TelemetryWriter w(path);
    TelemetryRow r;
    for (int k = 0; k < 4; ++k) {
      r.state.tick = k;
      r.variant = k >= 2 ? 2 : 0;
      w.Write(r);
    }
  }
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.substr(line.size() - std::string(",phase,variant,swap").size()),
            ",phase,variant,swap");
  const char* tails[] = {",0,0", ",0,0", ",2,1", ",2,0"};
  for (const char* tail : tails) {
    std::getline(in, line);
    EXPECT_EQ(line.substr(line.size() - 4), tail) << line;
  }
}

}  // namespace
}  // namespace quadsmc::monitor

namespace quadsmc::monitor {
namespace {

// A path run: cross-track 1 m decaying at 1/s, the reference point moving east; the target range
// is the same offset.
MonitorState FeedPath(const Monitor& m) {
  MonitorState st;
  for (int k = 0; k <= 10000; ++k) {
    const double t = k * 1e-3;
    TelemetryRow r;
    r.t = t;
    r.state.tick = k;
    r.surfaces.u1 = 2.0;
    r.surfaces.u0 = 0.1;
    r.surfaces.x0 = 1e-4;
    r.path.valid = true;
    r.path.x_ref = t;
    r.path.cross_track = std::exp(-t);
    m.Step(r, &st);
  }
  return st;
}

TEST(MonitorPath, CrossTrackSettlingHeadingAndEffort) {
  MonitorParams c;
  c.path.enabled = true;
  c.path.after_s = 5.0;
  c.path.settle_band = 0.1;
  c.capture.radius = 0.5;
  const Monitor m(c);
  const MonitorState st = FeedPath(m);
  EXPECT_TRUE(st.m.has_path);
  EXPECT_NEAR(st.m.settling_time_s, std::log(10.0), 1.5e-3);  // e^-t <= 0.1 from t = ln 10
  EXPECT_NEAR(st.m.cross_track_max_after, std::exp(-5.0), 1e-12);
  EXPECT_LT(st.m.cross_track_rms_after, st.m.cross_track_max_after);
  EXPECT_NEAR(st.m.heading_error_rms_after, 1e-4, 1e-12);
  EXPECT_NEAR(st.m.effort_u1_after, 4.0 * 5.0, 1e-6);  // u1^2 = 4 over [5, 10] s
  EXPECT_NEAR(st.m.effort_u0_after, 0.01 * 5.0, 1e-6);
  EXPECT_NEAR(st.m.capture_time_s, std::log(2.0), 1.5e-3);  // range e^-t <= 0.5
  EXPECT_NEAR(st.m.range_end, std::exp(-10.0), 1e-12);
  const Verdict v = m.Judge(st);
  EXPECT_TRUE(v.pass) << (v.failures.empty() ? "" : v.failures[0]);

  c.path.max_settling_time_s = 2.0;  // settles at 2.3 s
  c.path.cross_track_rms_bound = 1e-3;
  c.capture.enabled = true;
  c.capture.max_time_s = 0.5;  // captured at 0.69 s
  const Monitor strict(c);
  const Verdict f = strict.Judge(FeedPath(strict));
  ASSERT_EQ(f.failures.size(), 3u);
  EXPECT_NE(f.failures[0].find("cross-track rms for t >= 5 s"), std::string::npos) << f.failures[0];
  EXPECT_NE(f.failures[1].find("settling time (band 0.1 m) 2.30"), std::string::npos) << f.failures[1];
  EXPECT_NE(f.failures[2].find("capture (range <= 0.5 m) at t = 0.69"), std::string::npos)
      << f.failures[2];
}

TEST(MonitorPath, EnabledWithoutAPathFails) {
  MonitorParams c;
  c.path.enabled = true;
  c.capture.enabled = true;
  const Monitor m(c);
  MonitorState st;
  TelemetryRow r;
  m.Step(r, &st);
  const Verdict v = m.Judge(st);
  bool path = false;
  bool capture = false;
  for (const std::string& f : v.failures) {
    path = path || f.find("monitor.path.enabled but the guidance law has no reference") == 0;
    capture = capture || f.find("monitor.capture.enabled but the guidance law has no target") == 0;
  }
  EXPECT_TRUE(path && capture);
}

TEST(MonitorPath, CriteriaErrorsNameTheKey) {
  MonitorParams c;
  c.path.settle_band = 0;
  c.capture.radius = -1;
  const auto e = c.Validate();
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].path, "path.settle_band");
  EXPECT_EQ(e[1].path, "capture.radius");
}

TEST(TelemetryWriterTest, PathColumnsOnlyForPathRuns) {
  const std::string plain = std::string(QUADSMC_BINARY_DIR) + "/writer_plain.csv";
  const std::string path = std::string(QUADSMC_BINARY_DIR) + "/writer_path.csv";
  {
    TelemetryWriter w(plain);
    w.Write(TelemetryRow{});
  }
  {
    TelemetryWriter w(path);
    TelemetryRow r;
    r.path = {true, 1.5, -2.0, 0.25, -0.5};
    w.Write(r);
  }
  std::ifstream a(plain);
  std::ifstream b(path);
  std::string ha;
  std::string hb;
  std::string row;
  std::getline(a, ha);
  std::getline(b, hb);
  std::getline(b, row);
  EXPECT_EQ(ha, TelemetryWriter::Header());
  EXPECT_EQ(hb, std::string(TelemetryWriter::Header()) + TelemetryWriter::PathHeader());
  EXPECT_EQ(row.substr(row.size() - 17), ",1.5,-2,0.25,-0.5");
}

// The run-time feasibility flag (ReferenceFlag, filled by the drivers from
// guidance::Guidance::CheckReference): the first flagged step, its rule and value are kept, every
// flagged step counted, and the verdict fails naming them; an unflagged run has none.
TEST(Monitor, InfeasibleReferenceIsNamedWithItsFirstStep) {
  const Monitor mon(Criteria());
  MonitorState st;
  for (int k = 0; k <= 3000; ++k) {
    TelemetryRow r;
    r.t = k * 1e-3;
    r.state.tick = k;
    r.surfaces.s2 = 10.0 * std::exp(-20 * r.t);
    if (k >= 1234 && k < 1240) r.flyable = {"|psi*'| beyond limits.max_yaw_rate", 3.5 + k, 3.0};
    mon.Step(r, &st);
  }
  EXPECT_EQ(st.m.first_infeasible_step, 1234);
  EXPECT_EQ(st.m.infeasible_steps, 6);
  EXPECT_EQ(st.m.first_infeasible_value, 3.5 + 1234);
  const Verdict v = mon.Judge(st);
  ASSERT_FALSE(v.pass);
  EXPECT_EQ(v.failures[0],
            "reference not flyable from step 1234 (t = 1.234 s): |psi*'| beyond "
            "limits.max_yaw_rate 3 (got 1237.5); 6 step(s) flagged");
  EXPECT_EQ(InfeasibleLine(st.m), v.failures[0]);
  EXPECT_EQ(InfeasibleLine(Feed(mon, [](double) { return 1.0; }).m), "");
}

}  // namespace
}  // namespace quadsmc::monitor
