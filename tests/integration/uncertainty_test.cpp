// The uncertainty: block (config/uncertainty.hpp, sim/uncertainty.hpp): validated, off by
// default, each option acting, every random value reproducible from scenario.random_seed.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "../support/paper.hpp"
#include "quadsmc/sim/uncertainty.hpp"

namespace quadsmc {
namespace {
using quadsmc::testing::Paper;
using quadsmc::testing::RunPaper;

std::string ErrorOf(const std::vector<std::string>& sets) {
  try {
    (void)Paper(sets);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Uncertainty, BadValuesAreNamedWithTheirKey) {
  const std::string e = ErrorOf({"uncertainty.model.mass_factor=0", "uncertainty.sensor.delay_steps=-1",
                                 "uncertainty.sensor.noise.psi=-0.1", "uncertainty.actuator.u1_tau_s=-1",
                                 "uncertainty.disturbance.amplitude_min=2",
                                 "uncertainty.disturbance.phase_spread=4"});
  EXPECT_NE(e.find("uncertainty.model.mass_factor: must be in [0.1, 10]"), std::string::npos) << e;
  EXPECT_NE(e.find("uncertainty.sensor.delay_steps: must be in [0, 10000]"), std::string::npos) << e;
  EXPECT_NE(e.find("uncertainty.sensor.noise.psi: must be >= 0"), std::string::npos) << e;
  EXPECT_NE(e.find("uncertainty.actuator.u1_tau_s: must be >= 0"), std::string::npos) << e;
  EXPECT_NE(e.find("uncertainty.disturbance.amplitude_max: must be >= amplitude_min = 2"),
            std::string::npos) << e;
  EXPECT_NE(e.find("uncertainty.disturbance.phase_spread: must be in [0, pi]"), std::string::npos) << e;
  EXPECT_NE(ErrorOf({"uncertainty.sensor.bogus=1"}).find("bogus"), std::string::npos);
}

TEST(Uncertainty, ModelErrorScalesTheControllersConstantsOnly) {
  const config::Scenario s = Paper({"uncertainty.model.mass_factor=1.25", "uncertainty.model.iz_factor=2"});
  EXPECT_DOUBLE_EQ(s.vehicle().mass, 1.25 * s.plant.mass);
  EXPECT_DOUBLE_EQ(s.vehicle().iy, s.plant.iy);
  EXPECT_DOUBLE_EQ(s.vehicle().iz, 2 * s.plant.iz);
  EXPECT_DOUBLE_EQ(s.plant.mass, Paper().plant.mass);
}

TEST(Uncertainty, DisturbanceDrawsAreInTheirRangesAndFollowTheSeed) {
  const std::vector<std::string> on = {"uncertainty.disturbance.amplitude_min=0.5",
                                       "uncertainty.disturbance.amplitude_max=1.5",
                                       "uncertainty.disturbance.phase_spread=0.5"};
  auto with_seed = [&](int seed) {
    std::vector<std::string> s = on;
    s.push_back("scenario.random_seed=" + std::to_string(seed));
    return Paper(s).disturbance.tau_d1.at(0);
  };
  const disturbance::Sinusoid a = with_seed(3), b = with_seed(3), c = with_seed(4);
  EXPECT_EQ(a.amplitude, b.amplitude);
  EXPECT_EQ(a.phase, b.phase);
  EXPECT_NE(a.amplitude, c.amplitude);
  for (int seed = 1; seed <= 50; ++seed) {
    const disturbance::Sinusoid d = with_seed(seed);
    EXPECT_GE(d.amplitude, 0.5 * 0.5);
    EXPECT_LE(d.amplitude, 1.5 * 0.5);
    EXPECT_LE(std::fabs(d.phase), 0.5);
  }
  EXPECT_EQ(Paper().disturbance.tau_d1.at(0).amplitude, 0.5);  // off: the configured value
}

TEST(Uncertainty, SensorDelaysByWholeStepsKeepsTheTickAndAddsSeededNoise) {
  config::SensorBlock p;
  p.delay_steps = 3;
  sim::Sensor delayed(p, 1);
  for (Tick k = 0; k < 10; ++k) {
    PlantState s;
    s.tick = k;
    s.x = static_cast<double>(k);
    const PlantState& m = delayed.Measure(s);
    EXPECT_EQ(m.tick, k);
    EXPECT_EQ(m.x, static_cast<double>(std::max<Tick>(0, k - 3))) << k;
  }
  p.delay_steps = 0;
  p.noise.velocity = 0.1;
  sim::Sensor n1(p, 5), n2(p, 5), n3(p, 6);
  double sum2 = 0, same = 0, other = 0;
  const int kN = 20000;
  for (Tick k = 0; k < kN; ++k) {
    PlantState s;
    s.tick = k;
    const double v1 = n1.Measure(s).vx;
    sum2 += v1 * v1;
    same += std::fabs(v1 - n2.Measure(s).vx);
    other += std::fabs(v1 - n3.Measure(s).vx);
    EXPECT_EQ(n1.Measure(s).x, 0.0);  // position noise off
  }
  EXPECT_NEAR(std::sqrt(sum2 / kN), 0.1, 0.005);
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(other, 0.0);
}

TEST(Uncertainty, ActuatorLimitsThenLags) {
  config::ActuatorBlock p;
  p.u1_limit = 2.0;
  p.yaw_rate_tau_s = 0.01;
  sim::Actuator act(p, 0.001);
  Command c;
  c.forward_accel = 5.0;
  c.yaw_rate = 0.0;
  EXPECT_EQ(act.Apply(c).forward_accel, 2.0);  // limited, no lag on u1
  c.yaw_rate = 1.0;                            // a step of the yaw rate
  double y = 0;
  for (int i = 0; i < 10; ++i) y = act.Apply(c).yaw_rate;  // one time constant
  EXPECT_NEAR(y, 1.0 - std::exp(-1.0), 1e-12);
  c.forward_accel = -7.0;
  EXPECT_EQ(act.Apply(c).forward_accel, -2.0);
}

TEST(Uncertainty, EachOptionChangesTheRunAndTheSameSeedRepeatsIt) {
  const std::vector<std::string> base = {"scenario.duration_s=6"};
  auto metrics = [](const sim::RunResult& r) { return sim::SummaryMetrics(r.monitor.m); };
  const auto ideal = metrics(RunPaper(base));
  for (const char* opt : {"uncertainty.model.mass_factor=1.3", "uncertainty.sensor.delay_steps=2",
                          "uncertainty.sensor.noise.theta=0.001",
                          "uncertainty.actuator.u1_tau_s=0.005",
                          "uncertainty.actuator.u1_limit=1.0",
                          "uncertainty.disturbance.amplitude_max=3"}) {
    std::vector<std::string> s = base;
    s.emplace_back(opt);
    s.emplace_back("scenario.random_seed=9");
    const auto a = metrics(RunPaper(s));
    EXPECT_NE(a, ideal) << opt;
    EXPECT_EQ(a, metrics(RunPaper(s))) << opt;
  }
}

}  // namespace
}  // namespace quadsmc
