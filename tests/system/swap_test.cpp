// Hot standby, planned swaps and failover with real processes over Cyclone DDS.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <chrono>
#include <fcntl.h>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace {

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

pid_t Start(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

int Wait(pid_t pid, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (true) {
    int st = 0;
    if (::waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    if (std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(timeout_s)) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &st, 0);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

struct KillOnExit {
  pid_t pid;
  ~KillOnExit() {
    if (pid > 0 && ::kill(pid, SIGKILL) == 0) ::waitpid(pid, nullptr, 0);
  }
};

std::string Tmp(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_swap_" + std::to_string(::getpid()) + "_" + name;
}

pid_t LaunchBg(const std::string& out, const std::string& tag, std::vector<std::string> sets) {
  std::vector<std::string> args = {kBin, "launch", kPaper, "--out", out, "--tag", tag};
  for (const std::string& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return Start(args, out + ".log");
}

pid_t PidOf(const std::string& log, const std::string& name) {
  std::smatch m;
  const std::string text = Slurp(log);
  const std::regex re("started " + std::regex_replace(name, std::regex("[\\[\\]]"), "\\$&") +
                      " pid ([0-9]+)");
  return std::regex_search(text, m, re) ? static_cast<pid_t>(std::stol(m[1])) : -1;
}

bool WaitFor(const std::string& log, const std::string& needle, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(timeout_s)) {
    if (Slurp(log).find(needle) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// Steps and variant column of a telemetry file.
struct Trace {
  std::vector<long long> steps;
  std::vector<int> variant;
};
Trace ReadTrace(const std::string& csv) {
  Trace t;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    t.steps.push_back(std::stoll(line.substr(0, line.find(','))));
    const std::size_t a = line.rfind(',');
    const std::size_t b = line.rfind(',', a - 1);
    t.variant.push_back(std::stoi(line.substr(b + 1, a - b - 1)));
  }
  return t;
}

void ExpectNoLostStep(const Trace& t, long long last) {
  ASSERT_EQ(static_cast<long long>(t.steps.size()), last + 1);
  for (std::size_t i = 0; i < t.steps.size(); ++i) ASSERT_EQ(t.steps[i], static_cast<long long>(i));
}

/// A scheduled swap from the paper's law to each other variant, with real processes: the same
/// telemetry, byte for byte, as the in-process run, and the variant changes at the exact step.
class PlannedSwap : public ::testing::TestWithParam<std::pair<const char*, int>> {};

TEST_P(PlannedSwap, IsByteIdenticalToTheInProcessRun) {
  const std::string variant = GetParam().first;
  const int id = GetParam().second;
  const std::string sched = "variants.schedule=[{t_s: 2.0, variant: " + variant + "}]";
  const std::vector<std::string> sets = {"scenario.duration_s=4", sched};
  const std::string in = Tmp("sched_in_" + variant);
  std::vector<std::string> sim = {kBin, "sim", kPaper, "--out", in, "--no-figures"};
  for (const std::string& s : sets) {
    sim.push_back("--set");
    sim.push_back(s);
  }
  // A 4 s run with a swap at 2 s may fail the paper's verdict (its bounds are for 30 s): the
  // point is that both runs agree, verdict included.
  const int sim_rc = Wait(Start(sim, in + ".log"), 150);
  ASSERT_TRUE(sim_rc == 0 || sim_rc == 1) << Slurp(in + ".log");
  const std::string out = Tmp("sched_" + variant);
  const pid_t p = LaunchBg(out, "swap-sched-" + variant + "-" + std::to_string(::getpid()), sets);
  KillOnExit g{p};
  ASSERT_EQ(Wait(p, 150), sim_rc) << Slurp(out + ".log");
  EXPECT_TRUE(Slurp(in + "/telemetry.csv") == Slurp(out + "/telemetry.csv"));
  const Trace t = ReadTrace(out + "/telemetry.csv");
  EXPECT_EQ(t.variant[1999], 0);
  EXPECT_EQ(t.variant[2000], id);  // the new variant from step 2000 exactly
  EXPECT_NE(Slurp(out + "/summary.json").find("\"swaps\""), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(EachVariant, PlannedSwap,
                         ::testing::Values(std::make_pair("amsmc-fosm", 1),
                                           std::make_pair("amsmc-sta", 2),
                                           std::make_pair("pid", 3), std::make_pair("hover", 4)),
                         [](const ::testing::TestParamInfo<std::pair<const char*, int>>& param_info) {
                           std::string name = param_info.param.first;  // a stable test name, no address
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

TEST(Swap, CliSwapTakesEffectAtOneStepAndRefusesBadTargets) {
  const std::string out = Tmp("cli");
  const std::string tag = "swap-cli-" + std::to_string(::getpid());
  const pid_t p = LaunchBg(out, tag, {"variants.standbys=[hover, pid]", "dds.watchdog_s=10"});
  KillOnExit g{p};
  ASSERT_TRUE(WaitFor(out + ".log", "launch: step ", 60)) << Slurp(out + ".log");
  // unknown name: bad argument, nothing sent
  EXPECT_EQ(Wait(Start({kBin, "swap", "warp-drive", "--tag", tag}, out + ".bad"), 60), 2);
  // the variant already active: refused with the reason (a variant that is not running is
  // started first: tests/system/ondemand_test.cpp)
  EXPECT_EQ(Wait(Start({kBin, "swap", "amsmc-ssosm", "--tag", tag, "--timeout", "60"}, out + ".dead"), 120), 1)
      << Slurp(out + ".dead");
  EXPECT_NE(Slurp(out + ".dead").find("refused: variant 0 is already active"), std::string::npos) << Slurp(out + ".dead");
  // a running standby: done, at a definite step
  ASSERT_EQ(Wait(Start({kBin, "swap", "pid", "--tag", tag, "--timeout", "60"}, out + ".ok"), 120), 0)
      << Slurp(out + ".ok");
  std::smatch m;
  const std::string ok = Slurp(out + ".ok");
  ASSERT_TRUE(std::regex_search(ok, m, std::regex("effective at step ([0-9]+), wall latency ([0-9.]+) ms")))
      << ok;
  const long long step = std::stoll(m[1]);
  const int rc = Wait(p, 150);
  EXPECT_TRUE(rc == 0 || rc == 1) << Slurp(out + ".log");
  const Trace t = ReadTrace(out + "/telemetry.csv");
  ExpectNoLostStep(t, 30000);
  EXPECT_EQ(t.variant[step - 1], 0);
  EXPECT_EQ(t.variant[step], 3);  // pid applied from the announced step on
}

TEST(Swap, Kill9OfTheActiveControllerFailsOverWithoutLosingAStep) {
  const std::string out = Tmp("failover9");
  const pid_t p = LaunchBg(out, "swap-kill-" + std::to_string(::getpid()), {});
  KillOnExit g{p};
  ASSERT_TRUE(WaitFor(out + ".log", "launch: step ", 60)) << Slurp(out + ".log");
  const pid_t active = PidOf(out + ".log", "quadsmc-controller[amsmc-ssosm]");
  ASSERT_GT(active, 0);
  ASSERT_EQ(::kill(active, SIGKILL), 0);
  const int rc = Wait(p, 150);
  const std::string log = Slurp(out + ".log");
  EXPECT_TRUE(rc == 0 || rc == 1) << log;
  EXPECT_NE(log.find("failover 0 -> 4"), std::string::npos) << log;
  const Trace t = ReadTrace(out + "/telemetry.csv");
  ExpectNoLostStep(t, 30000);
  EXPECT_EQ(t.variant.back(), 4);  // hover to the end
}

TEST(Swap, SigstopOfTheActiveControllerFailsOver) {
  const std::string out = Tmp("failoverstop");
  const pid_t p = LaunchBg(out, "swap-stop-" + std::to_string(::getpid()), {});
  KillOnExit g{p};
  ASSERT_TRUE(WaitFor(out + ".log", "launch: step ", 60)) << Slurp(out + ".log");
  const pid_t active = PidOf(out + ".log", "quadsmc-controller[amsmc-ssosm]");
  ASSERT_GT(active, 0);
  ASSERT_EQ(::kill(active, SIGSTOP), 0);
  const int rc = Wait(p, 150);
  const std::string log = Slurp(out + ".log");
  EXPECT_TRUE(rc == 0 || rc == 1) << log;
  std::smatch m;
  // Lockstep replaces only a controller whose heartbeat (every 0.25 s) also stopped; how soon
  // (about the 1 s staleness plus one heartbeat on a quiet machine) is bench/failover.sh's figure.
  ASSERT_TRUE(std::regex_search(log, m, std::regex("failover 0 -> 4 at step [0-9]+ \\(detection ([0-9.]+) ms\\)")))
      << log;
  ExpectNoLostStep(ReadTrace(out + "/telemetry.csv"), 30000);
  EXPECT_FALSE(::kill(active, 0) == 0) << "the stopped controller was left behind";
}

}  // namespace
