// Controller plugins (docs/control-room.md, Controller plugins) as a user runs them: `quadsmc sim` with the
// example plugin (examples/plugin, built in tree) as a standby and swaps to it and back; the
// refusals at load time (exit 2, nothing runs) and in a step (exit 3, the command never
// applied), each naming the scenario key and the plugin.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "../support/plugin_scenario.hpp"
#include "../support/process.hpp"

namespace {

using quadsmc::testing::ReadAll;
using quadsmc::testing::Shell;
using quadsmc::testing::ShellResult;

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

std::string Dir(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_plugin_" + std::to_string(::getpid()) + "_" + name;
}

/// A scenario with one plugin `name` of `library` (copied to DIR/plugins) and `params`.
std::string Scenario(const std::string& dir, const std::string& name, const std::string& library,
                     const std::string& params, bool copy = true) {
  return quadsmc::testing::WritePluginScenario(
      dir, "  plugins:\n    - name: " + name + "\n      library: plugins/" + library +
               "\n      params: " + params + "\n",
      copy ? std::vector<std::string>{library} : std::vector<std::string>{});
}

ShellResult Sim(const std::string& scenario, const std::string& out, const std::string& sets) {
  return Shell(kBin + " sim " + scenario + " --out " + out + " --no-figures --no-mcap " + sets);
}

/// Step and variant id of every telemetry row.
std::vector<std::pair<long long, int>> Variants(const std::string& csv) {
  std::vector<std::pair<long long, int>> out;
  std::istringstream in(ReadAll(csv));
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    const std::size_t a = line.rfind(',');
    const std::size_t b = line.rfind(',', a - 1);
    out.push_back({std::stoll(line.substr(0, line.find(','))), std::stoi(line.substr(b + 1, a - b - 1))});
  }
  return out;
}

/// The telemetry rows without their last two columns (variant, swap).
std::vector<std::string> RowsWithoutVariant(const std::string& csv) {
  std::vector<std::string> out;
  std::istringstream in(ReadAll(csv));
  for (std::string line; std::getline(in, line);) {
    const std::size_t a = line.rfind(',');
    out.push_back(line.substr(0, line.rfind(',', a - 1)));
  }
  return out;
}

const std::string kSwaps =
    "--set 'variants.standbys=[hover, my-pd]' "
    "--set 'variants.schedule=[{t_s: 10.0, variant: my-pd}, {t_s: 20.0, variant: amsmc-ssosm}]'";

TEST(Plugins, SimSwapsToThePluginAndBackBumplesslyAndPassesItsVerdict) {
  const std::string dir = Dir("swap");
  const std::string sc = Scenario(dir, "my-pd", "libmy_pd.so", quadsmc::testing::kMyPdParams);
  const ShellResult r = Sim(sc, dir + "/out", kSwaps);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("verdict: PASS"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("amsmc-ssosm -> my-pd"), std::string::npos) << r.out;
  const nlohmann::json j = nlohmann::json::parse(ReadAll(dir + "/out/summary.json"));
  ASSERT_EQ(j["swaps"].size(), 2u) << j.dump(1);
  EXPECT_EQ(j["swaps"][0]["to"], "my-pd");
  EXPECT_EQ(j["swaps"][0]["to_id"], 100);
  EXPECT_EQ(j["swaps"][1]["from_id"], 100);
  EXPECT_EQ(j["variants"]["hot"], nlohmann::json::parse(R"(["amsmc-ssosm", "hover", "my-pd"])"));
  for (const auto& w : j["swaps"]) {  // the criterion of docs/variants.md
    EXPECT_LE(w["du1_at_swap"].get<double>(), 10.0 * w["max_du1_100_before"].get<double>()) << w.dump();
  }
  const auto v = Variants(dir + "/out/telemetry.csv");
  ASSERT_EQ(v.size(), 30001u);
  EXPECT_EQ(v[9999].second, 0);
  EXPECT_EQ(v[10000].second, 100);  // the plugin's wire id: 100 + its index
  EXPECT_EQ(v[19999].second, 100);
  EXPECT_EQ(v[20000].second, 0);
}

TEST(Plugins, WithThePidsGainsTheExampleFliesExactlyAsTheBuiltinPid) {
  // The example is the builtin pid's law written as a plugin: the same swap gives the same
  // rows, bit for bit, but for the variant column (3 against 100).
  const std::string dir = Dir("aspid");
  const std::string sc = Scenario(dir, "my-pd", "libmy_pd.so", quadsmc::testing::kMyPdParams);
  const std::string base = "--set scenario.duration_s=12 --set 'variants.standbys=[hover, my-pd]' ";
  ASSERT_EQ(Sim(sc, dir + "/plugin", base + "--set 'variants.schedule=[{t_s: 5.0, variant: my-pd}]'").code, 0);
  ASSERT_EQ(Sim(sc, dir + "/pid", base + "--set 'variants.schedule=[{t_s: 5.0, variant: pid}]'").code, 0);
  const auto a = RowsWithoutVariant(dir + "/plugin/telemetry.csv");
  const auto b = RowsWithoutVariant(dir + "/pid/telemetry.csv");
  ASSERT_EQ(a.size(), 12002u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a[i], b[i]) << "row " << i;
}

TEST(Plugins, AHotPluginThatIsNeverAppliedLeavesTheRunByteIdentical) {
  const std::string dir = Dir("unused");
  const std::string sc = Scenario(dir, "my-pd", "libmy_pd.so", quadsmc::testing::kMyPdParams);
  ASSERT_EQ(Sim(sc, dir + "/with", "--set scenario.duration_s=5 --set 'variants.standbys=[hover, my-pd]'").code, 0);
  ASSERT_EQ(Sim(kPaper, dir + "/without", "--set scenario.duration_s=5").code, 0);
  EXPECT_TRUE(ReadAll(dir + "/with/telemetry.csv") == ReadAll(dir + "/without/telemetry.csv"));
}

struct LoadRefusal {
  const char* test;
  const char* library;
  const char* params;
  const char* name;
  const char* expect;  // a regex over the output
};

void PrintTo(const LoadRefusal& c, std::ostream* os) { *os << c.test; }

class PluginLoadRefusal : public ::testing::TestWithParam<LoadRefusal> {};

TEST_P(PluginLoadRefusal, ExitsTwoNamingTheKeyAndThePluginAndRunsNothing) {
  const LoadRefusal& c = GetParam();
  const std::string dir = Dir(std::string("load_") + c.test);
  const bool copy = std::string(c.library) != "nope.so";
  const std::string sc = Scenario(dir, c.name, c.library, c.params, copy);
  const ShellResult r = Sim(sc, dir + "/out", "--set 'variants.standbys=[hover, " + std::string(c.name) + "]'");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(c.expect))) << r.out;
  EXPECT_FALSE(std::ifstream(dir + "/out/telemetry.csv").good()) << "nothing may run";
}

// Each message starts with the scenario's FILE:LINE:COL and names the key.
INSTANTIATE_TEST_SUITE_P(
    Each, PluginLoadRefusal,
    ::testing::Values(
        LoadRefusal{"missing_library", "nope.so", "{}", "bad",
                    R"(scenario\.yaml:[0-9]+:[0-9]+: variants\.plugins\.0\.library: plugin bad: cannot open the library 'plugins/nope\.so')"},
        LoadRefusal{"no_entry_point", "libqp_noentry.so", "{}", "bad",
                    R"(scenario\.yaml:[0-9]+:[0-9]+: variants\.plugins\.0\.library: plugin bad: .*libqp_noentry\.so has no entry point quadsmc_plugin_entry)"},
        LoadRefusal{"other_abi_version", "libqp_badversion.so", "{}", "bad",
                    R"(variants\.plugins\.0\.library: plugin bad: .*incompatible plugin: ABI version 99, .* needs version 1)"},
        LoadRefusal{"param_out_of_range", "libmy_pd.so",
                    "{heading_kp: -1.0, yaw_rate_limit: 10.0, speed_kp: 20.0, accel_limit: 50.0}", "bad",
                    R"(scenario\.yaml:[0-9]+:[0-9]+: variants\.plugins\.0\.params\.heading_kp: must be > 0 \(plugin bad, )"},
        LoadRefusal{"unknown_param", "libmy_pd.so",
                    "{heading_kp: 5.0, yaw_rate_limit: 10.0, speed_kp: 20.0, accel_limit: 50.0, gian: 3}", "bad",
                    R"(scenario\.yaml:[0-9]+:[0-9]+: variants\.plugins\.0\.params\.gian: unknown key \(plugin bad, )"},
        LoadRefusal{"missing_param", "libmy_pd.so", "{heading_kp: 5.0, speed_kp: 20.0, accel_limit: 50.0}", "bad",
                    R"(variants\.plugins\.0\.params\.yaw_rate_limit: missing key \(plugin bad, )"},
        LoadRefusal{"create_throws", "libqp_faulty.so", "{fail: create}", "bad",
                    R"(variants\.plugins\.0\.params: create\(\) threw: faulty plugin: create\(\) fails on purpose \(plugin bad, )"},
        LoadRefusal{"builtin_name", "libqp_faulty.so", "{}", "pid",
                    R"(variants\.plugins\.0\.name: 'pid' is a builtin variant's name)"}),
    [](const ::testing::TestParamInfo<LoadRefusal>& p) { return std::string(p.param.test); });

struct StepRefusal {
  const char* test;
  const char* params;
  const char* expect;
};

void PrintTo(const StepRefusal& c, std::ostream* os) { *os << c.test; }

class PluginStepRefusal : public ::testing::TestWithParam<StepRefusal> {};

TEST_P(PluginStepRefusal, StopsTheRunNamingThePluginAndTheStepAndNeverAppliesIt) {
  const StepRefusal& c = GetParam();
  const std::string dir = Dir(std::string("step_") + c.test);
  const std::string sc = Scenario(dir, "faulty", "libqp_faulty.so", c.params);
  // Swapped in at step 1000, the step it fails at (init: at step 0, as a standby).
  const ShellResult r = Sim(sc, dir + "/out",
                            "--set scenario.duration_s=2 --set 'variants.standbys=[hover, faulty]' "
                            "--set 'variants.schedule=[{t_s: 1.0, variant: faulty}]'");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(c.expect))) << r.out;
  for (const auto& [step, variant] : Variants(dir + "/out/telemetry.csv")) {
    ASSERT_NE(variant, 100) << "step " << step << ": a refused plugin's command was applied";
  }
}

INSTANTIATE_TEST_SUITE_P(
    Each, PluginStepRefusal,
    ::testing::Values(
        StepRefusal{"throws", "{fail: step, at_step: 1000}",
                    R"(plugin faulty \(variants\.plugins\.0, .*libqp_faulty\.so\): step 1000 threw: faulty plugin: step\(\) fails on purpose)"},
        StepRefusal{"non_finite", "{fail: nan, at_step: 1000}",
                    R"(plugin faulty \(variants\.plugins\.0, .*\): step 1000 returned a non-finite u1 \(nan\): its command is not applied)"},
        StepRefusal{"error_code", "{fail: code, at_step: 1000}",
                    R"(plugin faulty \(variants\.plugins\.0, .*\): step 1000 refused: faulty plugin: sensor out of range)"},
        StepRefusal{"init_throws", "{fail: init}",
                    R"(plugin faulty \(variants\.plugins\.0, .*\): init at step 0 threw: faulty plugin: init\(\) fails on purpose)"}),
    [](const ::testing::TestParamInfo<StepRefusal>& p) { return std::string(p.param.test); });

TEST(Plugins, ABareLibraryNameIsSearchedInQuadsmcPluginPath) {
  const std::string dir = Dir("bare");
  const std::string sc = quadsmc::testing::WritePluginScenario(
      dir, "  plugins: [{name: f, library: qp_faulty, params: {}}]\n", {});
  const std::string sets = "--set scenario.duration_s=1 --set 'variants.standbys=[hover, f]'";
  const ShellResult without = Sim(sc, dir + "/a", sets);
  EXPECT_EQ(without.code, 2) << without.out;
  EXPECT_NE(without.out.find("cannot open the library 'qp_faulty' (tried qp_faulty, libqp_faulty.so, qp_faulty.so)"),
            std::string::npos) << without.out;
  const ShellResult with = Shell("QUADSMC_PLUGIN_PATH=/nonexistent:" + std::string(QUADSMC_BINARY_DIR) +
                                 "/test-plugins " + kBin + " sim " + sc + " --out " + dir +
                                 "/b --no-figures --no-mcap " + sets);
  EXPECT_TRUE(with.code == 0 || with.code == 1) << with.out;  // it ran (a 1 s run's verdict aside)
}

TEST(Plugins, APluginNameIsKnownOnlyThroughItsScenario) {
  const std::string controller = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc-controller";
  if (!std::ifstream(controller).good()) GTEST_SKIP() << "a build without DDS (no " << controller << ")";
  const std::string dir = Dir("names");
  const std::string sc = Scenario(dir, "my-pd", "libmy_pd.so", quadsmc::testing::kMyPdParams);
  // quadsmc swap without --config asks the run's launcher for the name: no run, no answer (3);
  // with --config a name the scenario does not know is a bad argument at once, with the names.
  const ShellResult s = Shell(kBin + " swap my-pd --tag nobody-runs-this --timeout 1");
  EXPECT_EQ(s.code, 3) << s.out;
  EXPECT_NE(s.out.find("no plant found"), std::string::npos) << s.out;
  const ShellResult u = Shell(kBin + " swap my-pdd --config " + sc + " --tag nobody-runs-this --timeout 1");
  EXPECT_EQ(u.code, 2) << u.out;
  EXPECT_NE(u.out.find("unknown variant 'my-pdd' (known: amsmc-ssosm, amsmc-fosm, amsmc-sta, pid, hover, my-pd"),
            std::string::npos) << u.out;
  // quadsmc-controller: an unknown --variant lists the scenario's plugins among the names.
  const ShellResult c = Shell(controller + " " + sc +
                              " --variant my-pdd --tag nobody-runs-this");
  EXPECT_EQ(c.code, 2) << c.out;
  EXPECT_NE(c.out.find("unknown variant 'my-pdd' (known: amsmc-ssosm, amsmc-fosm, amsmc-sta, pid, hover, my-pd)"),
            std::string::npos) << c.out;
  // An event "swap NAME" takes the plugin's name as a schedule does.
  const ShellResult e = Sim(sc, dir + "/ev", "--set scenario.duration_s=3 --set 'events=[{t_s: 1.5, action: \"swap my-pd\"}]'");
  EXPECT_TRUE(e.code == 0 || e.code == 1) << e.out;
  EXPECT_EQ(Variants(dir + "/ev/telemetry.csv")[1500].second, 100);
}

}  // namespace
