// A controller plugin in a distributed run (docs/control-room.md, Controller plugins): the example plugin
// (examples/plugin, built in tree) as a hot standby of `quadsmc launch` (lockstep, its own
// discovery tag), a live `quadsmc swap my-pd` and back; the telemetry byte-identical to
// `quadsmc sim` with the same swaps scheduled at the announced steps.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fcntl.h>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/plugin_scenario.hpp"

namespace {

using quadsmc::testing::ReadAll;

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";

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

int Wait(pid_t pid, double timeout_s) {  // the deadline only catches a hang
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

bool WaitFor(const std::string& log, const std::string& needle, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(timeout_s)) {
    if (ReadAll(log).find(needle) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

std::vector<int> VariantColumn(const std::string& csv) {
  std::vector<int> out;
  std::istringstream in(ReadAll(csv));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    const std::size_t a = line.rfind(',');
    const std::size_t b = line.rfind(',', a - 1);
    out.push_back(std::stoi(line.substr(b + 1, a - b - 1)));
  }
  return out;
}

/// `quadsmc swap ...`: the announced effective step, or -1 (the output in *log).
long long SwapAt(const std::vector<std::string>& args, const std::string& log_path, std::string* log) {
  const int rc = Wait(Start(args, log_path), 120);
  *log = ReadAll(log_path);
  std::smatch m;
  if (rc != 0 || !std::regex_search(*log, m, std::regex("effective at step ([0-9]+)"))) return -1;
  return std::stoll(m[1]);
}

TEST(PluginLaunch, LiveSwapToAHotPluginAndBackIsByteIdenticalToSim) {
  const std::string dir = ::testing::TempDir() + "/quadsmc_plugin_launch_" + std::to_string(::getpid());
  const std::string sc = quadsmc::testing::WritePluginScenario(
      dir, "  plugins:\n    - {name: my-pd, library: plugins/libmy_pd.so, params: " +
               std::string(quadsmc::testing::kMyPdParams) + "}\n",
      {"libmy_pd.so"});
  const std::string standbys = "variants.standbys=[hover, my-pd]";
  const std::string tag = "plugin-launch-" + std::to_string(::getpid());
  const std::string out = dir + "/launch";
  const pid_t p = Start({kBin, "launch", sc, "--out", out, "--tag", tag, "--set", standbys, "--no-mcap"},
                        dir + "/launch.log");
  KillOnExit g{p};
  ASSERT_TRUE(WaitFor(dir + "/launch.log", "launch: step ", 90)) << ReadAll(dir + "/launch.log");
  EXPECT_NE(ReadAll(dir + "/launch.log").find("started quadsmc-controller[my-pd]"), std::string::npos);
  // Both swaps at definite steps after the reaching phase (the paper's law swapped out while it
  // reaches fails the verdict, whatever replaces it), ahead of the run: from the step the
  // launcher last printed, at least 5000 steps on. A slower machine only makes the margin larger.
  std::smatch m;
  const std::string progress = ReadAll(dir + "/launch.log");
  ASSERT_TRUE(std::regex_search(progress, m, std::regex("launch: step ([0-9]+)/"))) << progress;
  const long long now = std::stoll(m[1]);
  const long long at1 = std::max(12000LL, (now + 5000) / 1000 * 1000);
  const long long at2 = at1 + 8000;
  ASSERT_LE(at2, 29000) << "the run went on too fast for this test (step " << now << ")";
  // The plugin's name comes from its scenario: --config (with the run's --set).
  std::string log;
  const long long k1 = SwapAt({kBin, "swap", "my-pd", "--at-step", std::to_string(at1), "--tag", tag,
                               "--config", sc, "--set", standbys, "--timeout", "60"},
                              dir + "/swap1.log", &log);
  ASSERT_EQ(k1, at1) << log;
  EXPECT_NE(log.find("amsmc-ssosm -> my-pd"), std::string::npos) << log;
  const long long k2 = SwapAt({kBin, "swap", "amsmc-ssosm", "--at-step", std::to_string(at2), "--tag",
                               tag, "--timeout", "60"}, dir + "/swap2.log", &log);
  ASSERT_EQ(k2, at2) << log;
  ASSERT_EQ(Wait(p, 180), 0) << ReadAll(dir + "/launch.log");  // the verdict passes
  // Bumpless by the criterion of docs/variants.md: |du1| at each swap <= 10x the max of the 100
  // steps before.
  const nlohmann::json summary = nlohmann::json::parse(ReadAll(out + "/summary.json"));
  ASSERT_EQ(summary["swaps"].size(), 2u) << summary.dump(1);
  EXPECT_EQ(summary["swaps"][0]["to"], "my-pd");
  for (const auto& w : summary["swaps"]) {
    EXPECT_LE(w["du1_at_swap"].get<double>(), 10.0 * w["max_du1_100_before"].get<double>()) << w.dump();
  }
  const std::vector<int> v = VariantColumn(out + "/telemetry.csv");
  ASSERT_EQ(v.size(), 30001u);
  EXPECT_EQ(v[k1 - 1], 0);
  EXPECT_EQ(v[k1], 100);  // the plugin from the announced step on
  EXPECT_EQ(v[k2 - 1], 100);
  EXPECT_EQ(v[k2], 0);

  // The same swaps scheduled in process: the same bytes.
  auto t = [](long long k) { return std::to_string(k / 1000) + "." + std::to_string(k % 1000 / 100) +
                                    std::to_string(k % 100 / 10) + std::to_string(k % 10); };
  const std::string sched = "variants.schedule=[{t_s: " + t(k1) + ", variant: my-pd}, {t_s: " + t(k2) +
                            ", variant: amsmc-ssosm}]";
  const std::string in = dir + "/sim";
  ASSERT_EQ(Wait(Start({kBin, "sim", sc, "--out", in, "--no-figures", "--no-mcap", "--set", standbys,
                        "--set", sched}, dir + "/sim.log"), 150), 0)
      << ReadAll(dir + "/sim.log");
  EXPECT_TRUE(ReadAll(in + "/telemetry.csv") == ReadAll(out + "/telemetry.csv"))
      << "launch and sim differ (swaps at steps " << k1 << ", " << k2 << ")";
}

TEST(PluginLaunch, APluginThatIsNotRunningJoinsTheRunningLaunchOnASwapAndIsSwappedOutAgain) {
  // The plugin is not in the lineup: `quadsmc swap my-pd` (no --config: the launcher knows the
  // run's names) has the launcher start its controller process, which re-syncs by replay and is
  // swapped in once in sync, then swapped out; the run is replayed from its event log.
  const std::string dir = ::testing::TempDir() + "/quadsmc_plugin_join_" + std::to_string(::getpid());
  const std::string sc = quadsmc::testing::WritePluginScenario(
      dir, "  plugins:\n    - {name: my-pd, library: plugins/libmy_pd.so, params: " +
               std::string(quadsmc::testing::kMyPdParams) + "}\n",
      {"libmy_pd.so"});
  const std::string tag = "plugin-join-" + std::to_string(::getpid());
  const std::string out = dir + "/launch";
  const pid_t p = Start({kBin, "launch", sc, "--out", out, "--tag", tag}, dir + "/launch.log");
  KillOnExit g{p};
  ASSERT_TRUE(WaitFor(dir + "/launch.log", "launch: step ", 90)) << ReadAll(dir + "/launch.log");
  EXPECT_EQ(ReadAll(dir + "/launch.log").find("started quadsmc-controller[my-pd]"), std::string::npos);
  std::smatch m;
  const std::string progress = ReadAll(dir + "/launch.log");
  ASSERT_TRUE(std::regex_search(progress, m, std::regex("launch: step ([0-9]+)/"))) << progress;
  const long long now = std::stoll(m[1]);
  const long long at1 = std::max(12000LL, (now + 5000) / 1000 * 1000);
  const long long at2 = at1 + 8000;
  ASSERT_LE(at2, 29000) << "the run went on too fast for this test (step " << now << ")";
  std::string log;
  const long long k1 = SwapAt({kBin, "swap", "my-pd", "--at-step", std::to_string(at1), "--tag", tag,
                               "--timeout", "60"}, dir + "/swap1.log", &log);
  ASSERT_EQ(k1, at1) << log;
  EXPECT_NE(log.find("swap: my-pd was not running: started quadsmc-controller[my-pd]"), std::string::npos) << log;
  EXPECT_NE(log.find("swap: my-pd in sync as a standby"), std::string::npos) << log;
  const long long k2 = SwapAt({kBin, "swap", "amsmc-ssosm", "--at-step", std::to_string(at2), "--tag",
                               tag, "--timeout", "60"}, dir + "/swap2.log", &log);
  ASSERT_EQ(k2, at2) << log;
  ASSERT_EQ(Wait(p, 180), 0) << ReadAll(dir + "/launch.log");  // the verdict passes
  const nlohmann::json summary = nlohmann::json::parse(ReadAll(out + "/summary.json"));
  ASSERT_EQ(summary["swaps"].size(), 2u) << summary.dump(1);
  EXPECT_EQ(summary["swaps"][0]["to"], "my-pd");
  for (const auto& w : summary["swaps"]) {
    EXPECT_LE(w["du1_at_swap"].get<double>(), 10.0 * w["max_du1_100_before"].get<double>()) << w.dump();
  }
  ASSERT_TRUE(summary.contains("events_as_run")) << summary.dump(1);
  EXPECT_EQ(summary["events_as_run"][0]["action"], "start my-pd");
  const std::vector<int> v = VariantColumn(out + "/telemetry.csv");
  ASSERT_EQ(v.size(), 30001u);
  EXPECT_EQ(v[k1 - 1], 0);
  EXPECT_EQ(v[k1], 100);
  EXPECT_EQ(v[k2], 0);
  const std::string in = dir + "/sim";
  ASSERT_EQ(Wait(Start({kBin, "sim", sc, "--out", in, "--no-figures", "--no-mcap", "--events-from",
                        out + "/summary.json"}, dir + "/sim.log"), 150), 0)
      << ReadAll(dir + "/sim.log");
  EXPECT_TRUE(ReadAll(in + "/telemetry.csv") == ReadAll(out + "/telemetry.csv"))
      << "launch and its replay differ (swaps at steps " << k1 << ", " << k2 << ")";
}

TEST(PluginLaunch, ARefusingPluginWithholdsItsCommandExitsAndThePlantFailsOver) {
  // The faulty test plugin, scheduled to take over at step 5000, throws in its step 5000: its
  // controller withholds that command and exits (code 4, not restarted: a replay would refuse
  // again); the plant fails over to the paper's law, which flies the run to its verdict.
  const std::string dir = ::testing::TempDir() + "/quadsmc_plugin_refuse_" + std::to_string(::getpid());
  const std::string sc = quadsmc::testing::WritePluginScenario(
      dir, "  plugins: [{name: faulty, library: plugins/libqp_faulty.so, params: {fail: step, at_step: 5000}}]\n",
      {"libqp_faulty.so"});
  const std::string out = dir + "/launch";
  const pid_t p = Start({kBin, "launch", sc, "--out", out, "--tag", "plugin-refuse-" + std::to_string(::getpid()),
                         "--no-mcap", "--set", "variants.standbys=[hover, faulty]", "--set",
                         "variants.schedule=[{t_s: 5.0, variant: faulty}]"},
                        dir + "/launch.log");
  KillOnExit g{p};
  ASSERT_EQ(Wait(p, 180), 0) << ReadAll(dir + "/launch.log");
  const std::string log = ReadAll(dir + "/launch.log");
  EXPECT_NE(log.find("quadsmc-controller: plugin faulty (variants.plugins.0, "), std::string::npos) << log;
  EXPECT_NE(log.find("step 5000 threw: faulty plugin: step() fails on purpose; this step's command is withheld"),
            std::string::npos) << log;
  EXPECT_NE(log.find("exited with code 4"), std::string::npos) << log;
  EXPECT_NE(log.find("its plugin refused a step: not restarted"), std::string::npos) << log;
  EXPECT_NE(log.find("failover 100 -> 0 at step 5000"), std::string::npos) << log;
  const std::vector<int> v = VariantColumn(out + "/telemetry.csv");
  ASSERT_EQ(v.size(), 30001u);
  for (std::size_t k = 0; k < v.size(); ++k) ASSERT_NE(v[k], 100) << "step " << k << ": the refused plugin was applied";
}

}  // namespace
