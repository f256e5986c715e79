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

}  // namespace
}  // namespace quadsmc::monitor
