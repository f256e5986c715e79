// The user command as a user runs it: exit codes, error lines, outputs.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "../support/process.hpp"

namespace {

using Result = quadsmc::testing::ShellResult;

Result RunCli(const std::string& args) {
  return quadsmc::testing::Shell(std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc " + args);
}

const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

TEST(Cli, HelpExitsZero) {
  const Result r = RunCli("sim --help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("--set"), std::string::npos);
}

TEST(Cli, BadConfigExitsTwoNamingEveryProblemAndWritesNothing) {
  const std::string out = ::testing::TempDir() + "/cli_bad";
  const Result r = RunCli("sim " + kPaper + " --out " + out +
                       " --set controller.k1=1 --set controller.gamma=-2 --set scenario.tick_ns=0");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("controller.k1: must be > k0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("controller.gamma: must be > 0"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("scenario.tick_ns: must be > 0"), std::string::npos) << r.out;
  EXPECT_FALSE(std::ifstream(out + "/telemetry.csv").good());
}

// A fleet from the command line (docs/fleet.md): the fleet verdict is the exit code, one vehicle
// alone with --vehicle, a launch refused before anything starts.
TEST(Cli, AFleetRunsInProcessAndItsVerdictIsTheExitCode) {
  const std::string fleet = std::string(QUADSMC_SOURCE_DIR) + "/configs/fleet.yaml";
  const std::string out = ::testing::TempDir() + "/cli_fleet";
  Result r = RunCli("sim " + fleet + " --out " + out + " --no-figures --set fleet.count=3 --set scenario.duration_s=2");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("fleet verdict: PASS (3 of 3 vehicles pass the verdict; separation bound 4 m held)"),
            std::string::npos) << r.out;
  std::ifstream summary(out + "/summary.json");
  std::string s((std::istreambuf_iterator<char>(summary)), std::istreambuf_iterator<char>());
  EXPECT_NE(s.find("\"fleet_verdict\": \"PASS\""), std::string::npos) << s;
  EXPECT_TRUE(std::ifstream(out + "/vehicles/3/telemetry.csv").good());
  r = RunCli("sim " + fleet + " --out " + out + "_sep --no-figures --set fleet.count=3 --set scenario.duration_s=2 "
             "--set fleet.min_separation_m=6");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("separation bound 6 m BROKEN"), std::string::npos) << r.out;
  r = RunCli("sim " + fleet + " --out " + out + "_one --no-figures --no-mcap --vehicle 2 --set scenario.duration_s=2");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(std::ifstream(out + "_one/telemetry.csv").good());
  EXPECT_EQ(RunCli("sim " + fleet + " --out " + out + "_x --vehicle 99").code, 2);
  // launch of a fleet runs it distributed (tests/system/fleet_launch_test.cpp); a fleet it does
  // not run yet is refused before anything starts.
  r = RunCli("launch " + std::string(QUADSMC_SOURCE_DIR) + "/configs/formation.yaml --out " + out + "_launch");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("guidance.law: follow: a coupled fleet runs in process only yet"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("launch: started"), std::string::npos) << r.out;
}

TEST(Cli, UnknownOptionIsAUsageError) {
  EXPECT_EQ(RunCli("sim " + kPaper + " --bogus").code, 2);
  EXPECT_EQ(RunCli("nosuchverb").code, 2);
}

TEST(Cli, SimWritesTelemetrySummaryAndFigures) {
  const std::string out = ::testing::TempDir() + "/cli_sim";
  const Result r = RunCli("sim " + kPaper + " --out " + out + " --set scenario.duration_s=6");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("verdict: PASS"), std::string::npos) << r.out;
  std::ifstream csv(out + "/telemetry.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("step,t,x,y,z,", 0), 0u);
  std::size_t rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 6001u);
  std::ifstream summary(out + "/summary.json");
  std::string text((std::istreambuf_iterator<char>(summary)), {});
  EXPECT_NE(text.find("\"pass\": true"), std::string::npos);
  EXPECT_NE(text.find("\"config_hash\""), std::string::npos);
  for (int i = 2; i <= 5; ++i) {
    EXPECT_TRUE(std::ifstream(out + "/fig" + std::to_string(i) + ".png").good()) << i;
  }
}

TEST(Cli, FailingVerdictExitsOne) {
  const std::string out = ::testing::TempDir() + "/cli_fail";
  const Result r = RunCli("sim " + kPaper + " --out " + out +
                       " --no-figures --set scenario.duration_s=2 --set monitor.x1_bound=1e-12");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("verdict: FAIL"), std::string::npos);
  EXPECT_NE(r.out.find("max |x1|"), std::string::npos);
}

}  // namespace

namespace {

// `quadsmc param list|get` (docs/control-room.md): the controller parameters of a scenario from
// a step on, the events' changes applied, and which keys can change during a run.
TEST(Cli, ParamListAndGetShowTheValuesFromAStepOnAndWhatIsLive) {
  const std::string ev = " --set \"events=[{t_s: 1.0, action: 'set controller.gamma=200'}]\"";
  const Result list = RunCli("param list " + kPaper + ev);
  ASSERT_EQ(list.code, 0) << list.out;
  EXPECT_NE(list.out.find("controller.gamma = 10  live\n"), std::string::npos) << list.out;
  EXPECT_NE(list.out.find("controller.k1 = 100  live\n"), std::string::npos) << list.out;
  EXPECT_NE(list.out.find("controller.fourier.harmonics = 5  restart: "), std::string::npos) << list.out;
  const Result before = RunCli("param get controller.gamma " + kPaper + ev + " --at-step 999");
  EXPECT_EQ(before.code, 0) << before.out;
  EXPECT_EQ(before.out, "10\n");
  const Result after = RunCli("param get controller.gamma " + kPaper + ev + " --at-step 1000");
  EXPECT_EQ(after.out, "200\n");
  EXPECT_EQ(RunCli("param get controller.warp " + kPaper).code, 2);
  EXPECT_EQ(RunCli("param get controller.gamma " + kPaper + " --at-step 999999").code, 2);
  EXPECT_EQ(RunCli("param set controller.gamma=1 " + kPaper).code, 2);  // not a verb of it
  // A refused change in the events: exit 2 with the reason, nothing listed.
  const Result bad = RunCli("param list " + kPaper +
                            " --set \"events=[{t_s: 1.0, action: 'set controller.gamma=-1'}]\"");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("controller.gamma: must be > 0"), std::string::npos) << bad.out;
  EXPECT_EQ(bad.out.find(" = "), std::string::npos) << bad.out;
}

}  // namespace
