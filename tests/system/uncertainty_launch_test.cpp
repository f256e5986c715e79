// The uncertainty: block acts the same in a distributed lockstep run as in process: model error
// (the controller processes' vehicle constants), the sensor (each controller process measures),
// the actuator (the plant node's stepper) and the disturbance draws (every process's config).
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "../support/process.hpp"

namespace {

using quadsmc::testing::KillOnExit;
using quadsmc::testing::Slurp;
using quadsmc::testing::StartLogged;
using quadsmc::testing::WaitExit;

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

std::string Tmp(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_unc_" + std::to_string(::getpid()) + "_" + name;
}

int RunVerb(const std::string& verb, const std::string& out, const std::vector<std::string>& sets) {
  std::vector<std::string> args = {kBin, verb, kPaper, "--out", out};
  if (verb == "sim") args.push_back("--no-figures");
  for (const std::string& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  pid_t pid = StartLogged(args, out + ".log");
  KillOnExit guard{pid};
  const int rc = WaitExit(&pid, 180);
  guard.pid = pid;
  return rc;
}

const std::vector<std::string> kShort = {"scenario.duration_s=5", "scenario.random_seed=7"};

TEST(LaunchUncertainty, EveryOptionOnIsByteIdenticalToTheInProcessRun) {
  std::vector<std::string> sets = kShort;
  // Options at which the paper's law still converges (velocity or heading noise of even 1e-4
  // does not: docs/robustness.md), so that both runs finish.
  for (const char* s : {"uncertainty.model.mass_factor=1.2", "uncertainty.model.iy_factor=0.8",
                        "uncertainty.sensor.delay_steps=1",
                        "uncertainty.sensor.noise.position=0.01",
                        "uncertainty.sensor.noise.theta=0.001",
                        "uncertainty.actuator.u1_tau_s=0.002",
                        "uncertainty.actuator.yaw_rate_limit=5",
                        "uncertainty.actuator.yaw_rate_tau_s=0.02",
                        "uncertainty.disturbance.amplitude_min=0.5",
                        "uncertainty.disturbance.amplitude_max=1.5",
                        "uncertainty.disturbance.phase_spread=1.0"}) {
    sets.push_back(s);
  }
  const std::string in = Tmp("inproc");
  const std::string dist = Tmp("dist");
  const std::string ideal = Tmp("ideal");
  // Exit 0 or 1 (the verdict may fail with these errors); not a crash, a stall or bad input.
  const int rc_in = RunVerb("sim", in, sets);
  ASSERT_TRUE(rc_in == 0 || rc_in == 1) << Slurp(in + ".log");
  const int rc_dist = RunVerb("launch", dist, sets);
  ASSERT_EQ(rc_dist, rc_in) << Slurp(dist + ".log");
  const int rc_ideal = RunVerb("sim", ideal, kShort);
  ASSERT_EQ(rc_ideal, 0) << Slurp(ideal + ".log");
  const std::string a = Slurp(in + "/telemetry.csv");
  EXPECT_GT(a.size(), 100000u);
  EXPECT_TRUE(a == Slurp(dist + "/telemetry.csv"))
      << "distributed telemetry with uncertainty differs from the in-process run";
  EXPECT_FALSE(a == Slurp(ideal + "/telemetry.csv")) << "the options changed nothing";
}

}  // namespace
