// The paper's Section V scenario in process: the numbers, determinism, and the
// mechanisms that the numbers depend on (adaptation sign, SSOSM term, terminal phase).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "../support/paper.hpp"

namespace quadsmc {
namespace {

class PaperScenario : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { result_ = new sim::RunResult(quadsmc::testing::RunPaper()); }
  static void TearDownTestSuite() { delete result_; }
  static const monitor::Metrics& M() { return result_->monitor.m; }
  static sim::RunResult* result_;
};
sim::RunResult* PaperScenario::result_ = nullptr;

TEST_F(PaperScenario, VerdictPasses) {
  EXPECT_TRUE(result_->verdict.pass)
      << (result_->verdict.failures.empty() ? "" : result_->verdict.failures[0]);
  EXPECT_EQ(M().steps, 30001);
  EXPECT_TRUE(M().all_finite);
}

TEST_F(PaperScenario, InitialValues) {
  EXPECT_NEAR(M().s2_0, 13.232, 0.001);
  EXPECT_NEAR(M().u1_0, -2696.5, 0.5);
}

TEST_F(PaperScenario, ChainedStatesConverge) {
  EXPECT_NEAR(M().x0_at_states_after, -0.064, 0.002);  // x0(0.5 s)
  EXPECT_LT(M().max_abs_x1_after, 1e-3);
  EXPECT_LT(M().max_abs_x2_after, 1e-2);
}

TEST_F(PaperScenario, SlidingVariableConvergesWithSecondOrderAccuracy) {
  EXPECT_LT(M().rms_s2_after, 1e-3);
  // gamma h^2 = 1e-5: the SSOSM residual is of that order (docs/reproduction.md: 1.97e-5), far below 1e-3.
  EXPECT_LT(M().rms_s2_after, 5e-5);
  EXPECT_GT(M().reaching_time_s, 0.0);
  EXPECT_LT(M().reaching_time_s, 2.0);
}

TEST_F(PaperScenario, TrajectoryEndpoints) {
  EXPECT_NEAR(M().x_end, 49.5, 0.3);
  EXPECT_GE(M().z_min, 5.5);
  EXPECT_LE(M().z_max, 6.5);
  EXPECT_LT(std::fabs(M().psi_end), 1e-3);
  EXPECT_NEAR(M().t_end, 30.0, 1e-9);
}

TEST_F(PaperScenario, TerminalPhaseEngagesAfterConvergence) {
  // |x0| = (pi/4)(1 - k0 h)^k < 1e-6 first at k = 2708 (t = 2.708 s)
  EXPECT_NEAR(M().terminal_time_s, 2.708, 0.002);
}

TEST_F(PaperScenario, U1IsContinuousAfterTheTransient) {
  EXPECT_LT(M().max_du1_after_transient, 0.1);
}

TEST(PaperDeterminism, TwoRunsGiveByteIdenticalTelemetry) {
  const config::Scenario sc = quadsmc::testing::Paper({"scenario.duration_s=3.0"});
  std::string text[2];
  for (int i = 0; i < 2; ++i) {
    const std::string path = ::testing::TempDir() + "/det" + std::to_string(i) + ".csv";
    {
      monitor::TelemetryWriter w(path);
      sim::RunInProcess(sc, &w);
    }
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    text[i] = ss.str();
  }
  EXPECT_GT(text[0].size(), 100000u);
  EXPECT_TRUE(text[0] == text[1]);
}

TEST(PaperPitchLoop, RThetaResponseWithoutPitchDisturbance) {
  // docs/reproduction.md E21: theta from pi/12 to 0.024 rad at 2 s, -0.020 rad at 5 s, -0.0014 rad at 30 s.
  const config::Scenario sc = quadsmc::testing::Paper({"disturbance.tau_d3=[]"});
  const double want[][2] = {{2.0, 0.024}, {5.0, -0.0205}, {30.0, -0.0014}};
  for (const auto& w : want) {
    config::Scenario s = sc;
    s.scenario.duration_s = w[0];
    const sim::RunResult r = sim::RunInProcess(s, nullptr);
    EXPECT_NEAR(r.monitor.m.theta_end, w[1], 0.0015) << "t = " << w[0];
  }
}

}  // namespace
}  // namespace quadsmc
