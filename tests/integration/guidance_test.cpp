// Guidance beyond the paper's straight line (docs/guidance.md): rotation invariance of the
// heading-frame chained coordinates, and the path scenarios of configs/ closed-loop.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "../support/paper.hpp"

namespace quadsmc {
namespace {

using Columns = std::map<std::string, std::vector<double>>;

/// Runs `sc` in process and reads back the named telemetry columns.
Columns RunColumns(const config::Scenario& sc, const std::vector<std::string>& names,
                   sim::RunResult* result = nullptr) {
  const std::string path = std::string(QUADSMC_BINARY_DIR) + "/guidance_test_" +
                           sc.scenario.name + "_" + std::to_string(::getpid()) + ".csv";
  {
    monitor::TelemetryWriter w(path);
    sim::RunResult r = sim::RunInProcess(sc, &w);
    w.Flush();
    if (result != nullptr) *result = r;
  }
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    for (std::string h; std::getline(ss, h, ',');) header.push_back(h);
  }
  Columns cols;
  for (const std::string& n : names) cols[n];
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::size_t i = 0;
    for (std::string v; std::getline(ss, v, ','); ++i) {
      auto it = cols.find(header[i]);
      if (it != cols.end()) it->second.push_back(std::strtod(v.c_str(), nullptr));
    }
  }
  std::remove(path.c_str());
  return cols;
}

std::string Str(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// max |a - b| / max |a|.
double RelativeError(const std::vector<double>& a, const std::vector<double>& b) {
  double num = 0.0;
  double den = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num = std::max(num, std::fabs(a[i] - b[i]));
    den = std::max(den, std::fabs(a[i]));
  }
  return num / den;
}

// The paper scenario rotated about the vertical axis by th (initial position, heading, psi*, v*)
// flies the same chained-state series and the rotated path. Angles beyond +-pi/2 included (the
// world-frame coordinates had d2 = cos psi* = 0 at pi/2 and diverged for any psi* != 0).
TEST(GuidanceRotation, PaperScenarioIsInvariantUnderRotation) {
  const std::vector<std::string> names{"x0", "x1", "x2", "s2", "x", "y"};
  sim::RunResult base_result;
  const Columns base = RunColumns(testing::Paper(), names, &base_result);
  ASSERT_TRUE(base_result.verdict.pass);
  const double v = M_PI / 2;
  for (double th : {M_PI / 6, 2.0, -2.5, M_PI}) {
    const double c = std::cos(th);
    const double s = std::sin(th);
    const config::Scenario sc = testing::Paper(
        {"initial.position=[" + Str(2.5 * c) + ", " + Str(2.5 * s) + ", 6.0]",
         "initial.psi=" + Str(-M_PI / 4 + th), "guidance.constant.psi=" + Str(th),
         "guidance.constant.vx=" + Str(v * c), "guidance.constant.vy=" + Str(v * s)});
    sim::RunResult r;
    const Columns rot = RunColumns(sc, names, &r);
    EXPECT_TRUE(r.verdict.pass) << "th=" << th
                                << (r.verdict.failures.empty() ? "" : r.verdict.failures[0]);
    ASSERT_EQ(rot.at("x0").size(), base.at("x0").size());
    for (const char* n : {"x0", "x1", "x2", "s2"}) {
      EXPECT_LT(RelativeError(base.at(n), rot.at(n)), 1e-6) << n << " th=" << th;
    }
    // The path is the paper's path rotated by th.
    std::vector<double> xr;
    std::vector<double> yr;
    const std::vector<double>& bx = base.at("x");
    const std::vector<double>& by = base.at("y");
    for (std::size_t i = 0; i < bx.size(); ++i) {
      xr.push_back(c * bx[i] - s * by[i]);
      yr.push_back(s * bx[i] + c * by[i]);
    }
    EXPECT_LT(RelativeError(xr, rot.at("x")), 1e-6) << "x th=" << th;
    EXPECT_LT(RelativeError(yr, rot.at("y")), 1e-6) << "y th=" << th;
  }
}

config::Scenario Config(const std::string& name, const std::vector<std::string>& sets = {}) {
  return config::LoadScenario(std::string(QUADSMC_SOURCE_DIR) + "/configs/" + name, sets);
}

TEST(GuidanceScenarios, Rotated30PassesItsVerdict) {
  const sim::RunResult r = sim::RunInProcess(Config("paper_rotated30.yaml"), nullptr);
  EXPECT_TRUE(r.verdict.pass) << (r.verdict.failures.empty() ? "" : r.verdict.failures[0]);
  EXPECT_NEAR(r.monitor.m.x_end, 49.5 * std::cos(M_PI / 6), 0.5);
  EXPECT_NEAR(r.monitor.m.y_end, 49.5 * std::sin(M_PI / 6), 0.5);
}


// The path scenarios of configs/ pass their own verdicts (path criteria included) in process.
class PathScenario : public ::testing::TestWithParam<const char*> {};

TEST_P(PathScenario, PassesItsVerdict) {
  const sim::RunResult r = sim::RunInProcess(Config(GetParam()), nullptr);
  EXPECT_TRUE(r.monitor.m.all_finite);
  EXPECT_TRUE(r.verdict.pass) << GetParam() << ": "
                              << (r.verdict.failures.empty() ? "" : r.verdict.failures[0]);
}

INSTANTIATE_TEST_SUITE_P(Configs, PathScenario,
                         ::testing::Values("orbit.yaml", "figure8.yaml", "sine_heading.yaml",
                                           "pursuit.yaml", "square.yaml"),
                         [](const auto& param_info) {
                           std::string n = param_info.param;
                           return n.substr(0, n.find('.'));
                         });

// Cross-track below 0.1 m after settling, at about 2 m/s with the paper's disturbances (issue 12).
TEST(GuidanceScenarios, OrbitAndFigureEightTrackThePath) {
  for (const char* name : {"orbit.yaml", "figure8.yaml"}) {
    const sim::RunResult r = sim::RunInProcess(Config(name), nullptr);
    const monitor::Metrics& m = r.monitor.m;
    ASSERT_TRUE(m.has_path) << name;
    EXPECT_LT(m.cross_track_rms_after, 0.1) << name;
    EXPECT_LT(m.cross_track_max_after, 0.1) << name;
    EXPECT_GE(m.settling_time_s, 0.0) << name;
    EXPECT_LT(m.heading_error_rms_after, 1e-3) << name;
  }
}

// Position feedback: orbit and figure 8 start 2 m / 1 m off the path and settle into the band.
TEST(GuidanceScenarios, PositionFeedbackSettlesOntoThePath) {
  for (const char* name : {"orbit.yaml", "figure8.yaml"}) {
    const sim::RunResult r = sim::RunInProcess(Config(name), nullptr);
    EXPECT_GT(r.monitor.m.settling_time_s, 0.5) << name;  // it did start outside the band
    EXPECT_LT(r.monitor.m.settling_time_s, 5.0) << name;
  }
  // Without feedback the initial offset stays: never inside the 0.1 m band.
  const sim::RunResult open =
      sim::RunInProcess(Config("orbit.yaml", {"guidance.position_gain=0"}), nullptr);
  EXPECT_LT(open.monitor.m.settling_time_s, 0.0);
}

// Pursuit captures the target within the configured radius and closes the range further.
TEST(GuidanceScenarios, PursuitCapturesTheTarget) {
  const config::Scenario sc = Config("pursuit.yaml");
  const sim::RunResult r = sim::RunInProcess(sc, nullptr);
  EXPECT_GT(r.monitor.m.capture_time_s, 5.0);  // 22 m at a closing speed below 2 m/s
  EXPECT_LT(r.monitor.m.capture_time_s, sc.monitor.capture.max_time_s);
  EXPECT_LT(r.monitor.m.range_end, 1e-3);
}

// Why the turning law: the paper's scaled law (alpha1 = k1 x1 / (k0 x0)) on the orbit divides
// psi*' x2 by x0 -> 0 and does not track (docs/guidance.md section 4).
TEST(GuidanceScenarios, ScaledLawFailsOnTheOrbit) {
  const sim::RunResult r =
      sim::RunInProcess(Config("orbit.yaml", {"controller.turning.enabled=false"}), nullptr);
  EXPECT_FALSE(r.verdict.pass);
}

// The square waypoint mission (configs/square.yaml): cross-track below 0.1 m after settling on
// the straight legs (and everywhere), with the automatic switch flying each part with its law:
// the paper's law (lambda = 0: |psi*'| <= rate_low) on most of the legs, the turning law alone
// (|psi*'| >= rate_high) in the turns, blended in between.
TEST(GuidanceScenarios, SquareFliesItsLegsAndTurnsWithTheRightLaw) {
  const config::Scenario sc = Config("square.yaml");
  sim::RunResult r;
  const Columns c = RunColumns(sc, {"t", "psi_rate", "cross_track"}, &r);
  const monitor::Metrics& m = r.monitor.m;
  ASSERT_TRUE(r.verdict.pass) << r.verdict.failures[0];
  EXPECT_GT(m.cross_track_rms_straight, 0.0);  // measured over the legs
  EXPECT_LT(m.cross_track_rms_straight, 0.1);
  EXPECT_LT(m.cross_track_rms_after, 0.1);
  EXPECT_EQ(m.infeasible_steps, 0);
  const controller::TurningParams& tp = sc.controller.turning;
  int paper = 0;
  int turning = 0;
  for (std::size_t i = 0; i < c.at("t").size(); ++i) {
    if (c.at("t")[i] < sc.monitor.path.after_s) continue;
    const double w = std::fabs(c.at("psi_rate")[i]);  // Level K: psi*' + u0, u0 ~ 1e-6 rad/s
    paper += w <= tp.rate_low - 1e-3 ? 1 : 0;
    turning += w >= tp.rate_high + 1e-3 ? 1 : 0;
  }
  EXPECT_GT(paper, 8000);    // the legs: 4 s each
  EXPECT_GT(turning, 8000);  // the turns
  // Either law alone: the paper's scaled law cannot turn (it divides psi*' x2 by x0), so the
  // square fails without the switch.
  const sim::RunResult paper_only = sim::RunInProcess(
      Config("square.yaml", {"controller.turning.automatic=false"}), nullptr);
  EXPECT_FALSE(paper_only.verdict.pass);
}

// The run-time feasibility flag: started 5 m off the first leg, the position feedback commands
// |v_c' + D v_c| = 2.7 m/s^2 at step 0, beyond limits.max_accel = 2 though the nominal path
// (1.4 m/s^2) passes the config check. The verdict names the rule and the step; the run does not
// blow up.
TEST(GuidanceScenarios, RunTimeInfeasibleReferenceIsFlaggedWithItsStep) {
  const config::Scenario sc =
      Config("square.yaml", {"guidance.limits.max_accel=2",
                             "initial.position=[6.066270108876572, -5.0, 6.0]"});
  const sim::RunResult r = sim::RunInProcess(sc, nullptr);
  const monitor::Metrics& m = r.monitor.m;
  EXPECT_EQ(m.first_infeasible_step, 0);
  EXPECT_GT(m.infeasible_steps, 0);
  EXPECT_NE(m.first_infeasible_rule.find("limits.max_accel"), std::string::npos);
  EXPECT_GT(m.first_infeasible_value, 2.0);
  EXPECT_TRUE(m.all_finite);
  ASSERT_FALSE(r.verdict.pass);
  EXPECT_EQ(r.verdict.failures[0].rfind("reference not flyable from step 0 (t = 0 s): ", 0), 0u)
      << r.verdict.failures[0];
  // The same mission started near the path is never flagged.
  EXPECT_EQ(sim::RunInProcess(Config("square.yaml", {"guidance.limits.max_accel=2"}), nullptr)
                .monitor.m.infeasible_steps,
            0);
}

// The figure 8 needs drag: without it the heading is undefined where the turn rate changes sign,
// and the config check refuses the scenario, naming the key and the time.
TEST(GuidanceScenarios, FigureEightWithoutDragIsRefused) {
  try {
    (void)Config("figure8.yaml", {"plant.drag=0"});
    FAIL() << "accepted";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("guidance.lemniscate: heading undefined at t = "), std::string::npos)
        << what;
  }
}

}  // namespace
}  // namespace quadsmc
