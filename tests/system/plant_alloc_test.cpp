// The plant's steady-state lockstep step over DDS allocates nothing: the real node loop
// (plant_node::Run, the body of quadsmc-plant) runs in this process against the other four roles
// started as processes on a tag of their own; every global operator new of this process is
// counted between steps 2000 and 7000. Cyclone's own C allocations (malloc in its write path) are
// not operator new and are not counted: see docs/architecture.md, "Allocations".
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include "plant_run.hpp"
#include "quadsmc/sim/lineup.hpp"

extern char** environ;

#include "../support/counting_new.hpp"

using quadsmc::testing::g_allocations;
using quadsmc::testing::g_counting;

namespace quadsmc {
namespace {

const std::string kBinDir = std::string(QUADSMC_BINARY_DIR) + "/bin/";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

pid_t Spawn(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

/// Waits for the child; its exit code, or -1 if it had to be killed after `timeout_s` (a hang).
int Reap(pid_t pid, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return -1;
}

TEST(PlantNodeAllocation, SteadyStateLockstepStepOverDdsAllocatesNothing) {
  // GIVEN the paper scenario, 8 s, its other roles as processes on a tag of this test's own
  const std::string tag = "plant-alloc-" + std::to_string(::getpid());
  const std::string dir = ::testing::TempDir() + tag;
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  const std::vector<std::string> sets = {"scenario.duration_s=8"};
  const config::Scenario sc = config::LoadScenario(kPaper, sets);
  std::vector<pid_t> kids;
  auto start = [&](const std::string& role, std::vector<std::string> extra) {
    std::vector<std::string> argv = {kBinDir + "quadsmc-" + role, kPaper, "--tag", tag};
    for (const std::string& s : sets) {
      argv.push_back("--set");
      argv.push_back(s);
    }
    argv.insert(argv.end(), extra.begin(), extra.end());
    const pid_t p = Spawn(argv, dir + "/" + role + std::to_string(kids.size()) + ".log");
    ASSERT_GT(p, 0) << argv[0];
    kids.push_back(p);
  };
  start("monitor", {"--out", dir + "/out"});
  for (const std::string& v : sim::LineupOf(sc).names) start("controller", {"--variant", v});
  start("guidance", {});
  start("disturbance", {});
  // WHEN the plant's node loop runs here, every allocation counted from step 2000 to 7000
  long counted_steps = 0;
  plant_node::Hooks hooks;
  hooks.on_step = [&counted_steps](Tick k) {
    if (k == 2000) g_counting = true;
    if (g_counting) ++counted_steps;
    if (k == 7000) g_counting = false;
  };
  runtime::NodeArgs args;
  args.config = kPaper;
  args.sets = sets;
  args.tag = tag;
  int rc = -1;
  try {
    rc = plant_node::Run(sc, args, hooks);
  } catch (const std::exception& e) {
    g_counting = false;
    ADD_FAILURE() << "the plant stopped: " << e.what();
  }
  g_counting = false;
  for (pid_t p : kids) EXPECT_EQ(Reap(p, 120), 0) << "a role failed or hung; logs in " << dir;
  // THEN the run completed (the monitor logged every step) and those 5001 steps allocated nothing
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(counted_steps, 5001);
  EXPECT_EQ(g_allocations.load(), 0) << "operator new calls in 5001 steady-state steps over DDS";
  std::ifstream csv(dir + "/out/telemetry.csv");
  long rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 8002);  // header + steps 0..8000
}

TEST(PlantNodeAllocation, TheCounterSeesAnAllocation) {
  g_allocations = 0;
  g_counting = true;
  auto* p = new std::vector<int>(100);
  g_counting = false;
  delete p;
  EXPECT_GE(g_allocations.load(), 2);
}

}  // namespace
}  // namespace quadsmc
