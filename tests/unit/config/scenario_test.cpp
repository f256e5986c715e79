// Strict config loading: every problem named with file:line:col and key path, all at once.
#include "quadsmc/config/scenario.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <thread>

#include "../../support/paper_config.hpp"

namespace quadsmc::config {
namespace {

std::string ReadPaper() {
  std::ifstream in(quadsmc::testing::PaperConfig());
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t p = s.find(from);
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

std::string ErrorsOf(const std::string& path, const std::vector<std::string>& sets = {}) {
  try {
    LoadScenario(path, sets);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, PaperConfigLoads) {
  const Scenario s = quadsmc::testing::Paper();
  EXPECT_EQ(s.scenario.tick_ns, 1000000);
  EXPECT_EQ(s.last_tick(), 30000);
  EXPECT_EQ(s.controller.k1, 100.0);
  EXPECT_EQ(s.disturbance.tau_d1.size(), 1u);
  EXPECT_EQ(s.config_hash.size(), 16u);
  const PlantState p0 = s.InitialPlantState();
  EXPECT_NEAR(p0.vx, M_PI / 2, 1e-12);             // E24
  EXPECT_NEAR(p0.vy, -std::sqrt(0.5), 1e-12);
}

TEST(Scenario, UnknownKeyNamesFileLineColumn) {
  const std::string path = WriteTemp(
      "unknown.yaml", Replace(ReadPaper(), "  k0: 5.0", "  k0: 5.0\n  k9: 1.0"));
  const std::string err = ErrorsOf(path);
  EXPECT_NE(err.find(path + ":"), std::string::npos) << err;
  EXPECT_TRUE(std::regex_search(err, std::regex(":[0-9]+:3: controller\\.k9: unknown key"))) << err;
}

TEST(Scenario, MissingKeyWrongTypeAndRangeAllReportedAtOnce) {
  std::string y = ReadPaper();
  y = Replace(y, "  k2: 200.0", "");                    // missing
  y = Replace(y, "  gamma: 10.0", "  gamma: fast");    // wrong type
  y = Replace(y, "  k1: 100.0", "  k1: 3.0");          // k1 <= k0 (range)
  y = Replace(y, "  tick_ns: 1000000", "  tick_ns: 0");  // dt <= 0
  const std::string path = WriteTemp("many.yaml", y);
  const std::string err = ErrorsOf(path);
  EXPECT_NE(err.find("controller.k2: missing key"), std::string::npos) << err;
  EXPECT_NE(err.find("controller.gamma: expected a number (got 'fast')"), std::string::npos) << err;
  // Range checks run only once every value decoded; the decode errors come first.
  const std::string path2 = WriteTemp("range.yaml", Replace(Replace(ReadPaper(), "  k1: 100.0",
                                                                    "  k1: 3.0"),
                                                            "  tick_ns: 1000000", "  tick_ns: 0"));
  const std::string err2 = ErrorsOf(path2);
  EXPECT_TRUE(std::regex_search(err2, std::regex(":[0-9]+:[0-9]+: controller\\.k1: must be > k0 = 5 \\(got 3\\)")))
      << err2;
  EXPECT_NE(err2.find("scenario.tick_ns: must be > 0"), std::string::npos) << err2;
}

TEST(Scenario, OutOfRangeValuesViaSet) {
  const std::string err = ErrorsOf(quadsmc::testing::PaperConfig(),
                                   {"controller.k0=-1", "controller.gamma=0", "guidance.constant.psi=1.5",
                                    "plant.drag=0.5"});
  EXPECT_NE(err.find("--set controller.k0=-1: controller.k0: must be > 0 (got -1)"), std::string::npos)
      << err;
  EXPECT_NE(err.find("controller.gamma: must be > 0 (got 0)"), std::string::npos) << err;
  // Any heading is flyable without drag (heading-frame coordinates, d2 = 1); with drag straight
  // flight must point along the course (docs/guidance.md).
  EXPECT_NE(err.find("guidance.constant.psi: not flyable with plant.drag = 0.5: straight flight "
                     "against drag needs psi* = atan2(vy, vx) = 0 (got 1.5)"),
            std::string::npos)
      << err;
}

TEST(Scenario, SetOverridesAndUnknownSetKey) {
  const Scenario s = quadsmc::testing::Paper({"controller.gamma=20", "disturbance.tau_d1.0.amplitude=0.1"});
  EXPECT_EQ(s.controller.gamma, 20.0);
  EXPECT_EQ(s.disturbance.tau_d1[0].amplitude, 0.1);
  EXPECT_NE(s.config_hash, quadsmc::testing::Paper().config_hash);
  const std::string err = ErrorsOf(quadsmc::testing::PaperConfig(), {"controller.gama=20"});
  EXPECT_NE(err.find("--set controller.gama=20: controller.gama: unknown key"), std::string::npos)
      << err;
  EXPECT_NE(ErrorsOf(quadsmc::testing::PaperConfig(), {"novalue"}).find("expected key.path=value"),
            std::string::npos);
}

TEST(Scenario, BadEnumAndSyntaxError) {
  const std::string err = ErrorsOf(quadsmc::testing::PaperConfig(), {"plant.model=level_z"});
  EXPECT_NE(err.find("plant.model: must be one of level_k, level_d (got 'level_z')"),
            std::string::npos)
      << err;
  const std::string path = WriteTemp("syntax.yaml", "scenario: [1, 2\n");
  EXPECT_NE(ErrorsOf(path).find("YAML syntax error"), std::string::npos);
  EXPECT_NE(ErrorsOf("/nonexistent.yaml").find("cannot open"), std::string::npos);
}

TEST(Scenario, EveryErrorIsOneLineEndingInANewlineWithControlCharactersEscaped) {
  const std::string syntax = ErrorsOf(WriteTemp("syntax2.yaml", "scenario: [1, 2\n"));
  const std::string missing = ErrorsOf("/nonexistent.yaml");
  const std::string set = ErrorsOf(quadsmc::testing::PaperConfig(), {"plant.\x1b[2Jmodel=level_k"});
  for (const std::string& err : {syntax, missing, set}) {
    ASSERT_FALSE(err.empty());
    EXPECT_EQ(err.back(), '\n') << err;
    EXPECT_EQ(err.find('\x1b'), std::string::npos) << "escape sequence echoed raw";
  }
  EXPECT_NE(set.find("plant.\\x1b[2Jmodel"), std::string::npos) << set;
}

TEST(ScenarioVariants, PaperDefaultsAndTheResolvedHotSet) {
  const Scenario s = quadsmc::testing::Paper();
  using controller::VariantKind;
  EXPECT_EQ(s.variants.initial, VariantKind::kAmsmcSsosm);
  EXPECT_EQ(s.variants.standbys, (std::vector<std::string>{"hover"}));
  EXPECT_TRUE(s.variants.schedule.empty());
  EXPECT_TRUE(s.variants.params.bumpless.enabled);
  EXPECT_EQ(s.HotVariants(), (std::vector<VariantKind>{VariantKind::kAmsmcSsosm, VariantKind::kHover}));
  EXPECT_TRUE(s.SwapSchedule().empty());
  // A scheduled variant outside initial + standbys joins the hot set, after the standbys.
  const Scenario t = quadsmc::testing::Paper(
      {"variants.schedule=[{t_s: 10.0, variant: pid}, {t_s: 12.5, variant: hover}, "
       "{t_s: 20.0, variant: pid}]"});
  EXPECT_EQ(t.HotVariants(),
            (std::vector<VariantKind>{VariantKind::kAmsmcSsosm, VariantKind::kHover, VariantKind::kPid}));
  const std::vector<SwapAt> sw = t.SwapSchedule();
  ASSERT_EQ(sw.size(), 3u);
  EXPECT_EQ(sw[0].step, 10000);
  EXPECT_EQ(sw[0].to, VariantKind::kPid);
  EXPECT_EQ(sw[1].step, 12500);
  EXPECT_EQ(sw[2].step, 20000);
  const Scenario u = quadsmc::testing::Paper({"variants.initial=pid", "variants.standbys=[amsmc-sta, amsmc-ssosm]"});
  EXPECT_EQ(u.HotVariants(),
            (std::vector<VariantKind>{VariantKind::kPid, VariantKind::kAmsmcSta, VariantKind::kAmsmcSsosm}));
}

TEST(ScenarioVariants, BadNamesInTheFileNameFileLineColumn) {
  std::string y = ReadPaper();
  y = Replace(y, "  initial: amsmc-ssosm", "  initial: amsmc-sosm");
  y = Replace(y, "  standbys: [hover]", "  standbys: [hover, pdi]");
  y = Replace(y, "  schedule: []", "  schedule:\n    - {t_s: 10.0, variant: hovr}");
  const std::string path = WriteTemp("variants_names.yaml", y);
  const std::string err = ErrorsOf(path);
  const std::string names = "amsmc-ssosm, amsmc-fosm, amsmc-sta, pid, hover";
  EXPECT_TRUE(std::regex_search(err, std::regex(":[0-9]+:12: variants\\.initial: must be one of " +
                                                names + " \\(got 'amsmc-sosm'\\)")))
      << err;
  // Names in lists are checked once every value decoded: fix the enum, keep the rest.
  const std::string path2 = WriteTemp("variants_names2.yaml",
                                       Replace(y, "  initial: amsmc-sosm", "  initial: amsmc-ssosm"));
  const std::string err2 = ErrorsOf(path2);
  EXPECT_TRUE(std::regex_search(err2, std::regex(":[0-9]+:[0-9]+: variants\\.standbys\\.1: must be one of " +
                                                 names + " \\(got 'pdi'\\)")))
      << err2;
  EXPECT_TRUE(std::regex_search(err2, std::regex(":[0-9]+:[0-9]+: variants\\.schedule\\.0\\.variant: must "
                                                 "be one of .* \\(got 'hovr'\\)")))
      << err2;
  EXPECT_NE(err2.find(path2 + ":"), std::string::npos) << err2;
}

TEST(ScenarioVariants, ScheduleTimesMustBeInsideTheRunOnWholeStepsAndIncreasing) {
  const std::string err = ErrorsOf(
      quadsmc::testing::PaperConfig(),
      {"variants.schedule=[{t_s: 10.0, variant: pid}, {t_s: 10.0, variant: hover}, "
       "{t_s: 12.0005, variant: amsmc-sta}, {t_s: 31.0, variant: amsmc-fosm}, "
       "{t_s: -1.0, variant: pid}]"});
  const std::string at = "--set variants.schedule=";
  EXPECT_NE(err.find("variants.schedule.1.t_s: must be after the previous swap's t_s = 10 (got 10)"),
            std::string::npos) << err;
  EXPECT_NE(err.find("variants.schedule.2.t_s: must be a whole number of tick_ns steps (got 12.0005)"),
            std::string::npos) << err;
  EXPECT_NE(err.find("variants.schedule.3.t_s: must be inside the run (0, duration_s = 30] (got 31)"),
            std::string::npos) << err;
  EXPECT_NE(err.find("variants.schedule.4.t_s: must be inside the run (0, duration_s = 30] (got -1)"),
            std::string::npos) << err;
  // Every line names its origin (here the --set override)
  std::istringstream lines(err);
  for (std::string l; std::getline(lines, l);) EXPECT_EQ(l.rfind(at, 0), 0u) << l;
}

TEST(ScenarioVariants, DuplicatesAndNoOpSwapsAreRejected) {
  const std::string err = ErrorsOf(
      quadsmc::testing::PaperConfig(),
      {"variants.standbys=[hover, pid, hover, amsmc-ssosm]",
       "variants.schedule=[{t_s: 5.0, variant: amsmc-ssosm}, {t_s: 6.0, variant: pid}, "
       "{t_s: 7.0, variant: pid}]"});
  EXPECT_NE(err.find("variants.standbys.2: hover is already hot (variants.standbys.0)"),
            std::string::npos) << err;
  EXPECT_NE(err.find("variants.standbys.3: amsmc-ssosm is already hot (variants.initial)"),
            std::string::npos) << err;
  EXPECT_NE(err.find("variants.schedule.0.variant: amsmc-ssosm is already active then (variants.initial)"),
            std::string::npos) << err;
  EXPECT_NE(err.find("variants.schedule.2.variant: pid is already active then (variants.schedule.1)"),
            std::string::npos) << err;
}

TEST(ScenarioVariants, ParameterRangesMissingAndUnknownKeys) {
  std::string y = ReadPaper();
  y = Replace(y, "    boundary_layer: 2.0e-3", "    boundary_layer: 0.0");
  y = Replace(y, "    offset_tau_s: 0.5", "    offset_tau_s: -1");
  const std::string path = WriteTemp("variants_range.yaml", y);
  const std::string err = ErrorsOf(path);
  EXPECT_TRUE(std::regex_search(err, std::regex(":[0-9]+:21: variants\\.fosm\\.boundary_layer: must be > 0 \\(got 0\\)")))
      << err;
  EXPECT_TRUE(std::regex_search(err, std::regex(":[0-9]+:19: variants\\.bumpless\\.offset_tau_s: must be > 0 \\(got -1\\)")))
      << err;
  std::string z = ReadPaper();
  z = Replace(z, "    speed_ki: 100.0", "    speed_kii: 100.0");
  z = Replace(z, "  schedule: []", "  schedule: [{t_s: 10.0}]");
  const std::string err2 = ErrorsOf(WriteTemp("variants_keys.yaml", z));
  EXPECT_NE(err2.find("variants.pid.speed_ki: missing key"), std::string::npos) << err2;
  EXPECT_NE(err2.find("variants.pid.speed_kii: unknown key"), std::string::npos) << err2;
  EXPECT_NE(err2.find("variants.schedule.0.variant: missing key"), std::string::npos) << err2;
  EXPECT_NE(ErrorsOf(quadsmc::testing::PaperConfig(), {"variants.standbys=hover"})
                .find("variants.standbys: expected a list (use [] for none)"),
            std::string::npos);
}

// ---------------------------------------------------------------- hosts and placement

constexpr const char* kThreeHosts =
    "hosts:\n"
    "  - {name: a, address: 10.0.0.1, interface: eth0}\n"
    "  - {name: b, address: 10.0.0.2, interface: \"\"}\n"
    "  - {name: c, address: 10.0.0.3, interface: wlan0}\n"
    "placement:\n"
    "  plant: a\n"
    "  guidance: a\n"
    "  disturbance: a\n"
    "  monitor: c\n"
    "  controllers: [{variant: amsmc-ssosm, host: b}, {variant: hover, host: c}]\n";

/// paper.yaml with its hosts/placement tail replaced by `tail`.
std::string WithHosts(const std::string& tail) {
  std::string y = ReadPaper();
  const std::size_t p = y.find("\nhosts: []");
  EXPECT_NE(p, std::string::npos);
  return y.substr(0, p + 1) + tail;
}

TEST(ScenarioHosts, PaperIsSingleMachine) {
  const Scenario s = quadsmc::testing::Paper();
  EXPECT_TRUE(s.hosts.empty());
  EXPECT_EQ(s.placement.plant, "");
  EXPECT_TRUE(s.placement.controllers.empty());
}

TEST(ScenarioHosts, ThreeHostsLoad) {
  const Scenario s = LoadScenario(WriteTemp("hosts3.yaml", WithHosts(kThreeHosts)));
  ASSERT_EQ(s.hosts.size(), 3u);
  EXPECT_EQ(s.hosts[1].address, "10.0.0.2");
  EXPECT_EQ(s.hosts[1].interface, "");
  ASSERT_NE(s.HostNamed("c"), nullptr);
  EXPECT_EQ(s.HostNamed("c")->interface, "wlan0");
  EXPECT_EQ(s.HostNamed("z"), nullptr);
  EXPECT_EQ(s.placement.monitor, "c");
  ASSERT_EQ(s.placement.controllers.size(), 2u);
  EXPECT_EQ(s.placement.controllers[1].host, "c");
}

TEST(ScenarioHosts, UnknownHostsDuplicatesAndColdVariantsAllReported) {
  std::string y = WithHosts(kThreeHosts);
  y = Replace(y, "address: 10.0.0.3", "address: 10.0.0.1");            // duplicate address
  y = Replace(y, "  monitor: c", "  monitor: laptop");                 // unknown host
  y = Replace(y, "{variant: hover, host: c}", "{variant: pid, host: d}");  // cold + unknown
  const std::string path = WriteTemp("hosts_bad.yaml", y);
  const std::string err = ErrorsOf(path);
  EXPECT_TRUE(std::regex_search(
      err, std::regex(":[0-9]+:[0-9]+: hosts\\.2\\.address: duplicate address 10\\.0\\.0\\.1 \\(hosts\\.0\\)")))
      << err;
  EXPECT_TRUE(std::regex_search(
      err, std::regex(":[0-9]+:[0-9]+: placement\\.monitor: unknown host 'laptop' \\(hosts: a, b, c\\)")))
      << err;
  EXPECT_NE(err.find("placement.controllers.1.host: unknown host 'd'"), std::string::npos) << err;
  EXPECT_NE(err.find("placement.controllers.1.variant: pid is not hot"), std::string::npos) << err;
  EXPECT_NE(err.find("placement.controllers: hot variant hover has no host"), std::string::npos)
      << err;
  EXPECT_EQ(err.find("placement.plant"), std::string::npos) << err;
}

TEST(ScenarioHosts, NamesAddressesAndRepeatsAreChecked) {
  std::string y = WithHosts(kThreeHosts);
  y = Replace(y, "name: c,", "name: a,");
  y = Replace(y, "address: 10.0.0.2", "address: 10.0.0.256");
  y = Replace(y, "{variant: hover, host: c}", "{variant: amsmc-ssosm, host: a}");
  const std::string err = ErrorsOf(WriteTemp("hosts_names.yaml", y));
  EXPECT_NE(err.find("hosts.2.name: duplicate host name 'a' (hosts.0)"), std::string::npos) << err;
  EXPECT_NE(err.find("hosts.1.address: an IPv4 address"), std::string::npos) << err;
  EXPECT_NE(err.find("placement.controllers.1.variant: amsmc-ssosm is already placed "
                     "(placement.controllers.0)"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("hot variant hover has no host"), std::string::npos) << err;
}

TEST(ScenarioHosts, ScheduledVariantsAreHotAndMayBePlaced) {
  std::string y = WithHosts(Replace(kThreeHosts, "{variant: hover, host: c}",
                                    "{variant: hover, host: c}, {variant: pid, host: b}"));
  y = Replace(y, "  schedule: []", "  schedule: [{t_s: 10.0, variant: pid}]");
  const Scenario s = LoadScenario(WriteTemp("hosts_sched.yaml", y));
  EXPECT_EQ(s.placement.controllers.size(), 3u);
}

TEST(ScenarioHosts, PlacementWithoutHostsAndHostKeysAreStrict) {
  const std::string err = ErrorsOf(quadsmc::testing::PaperConfig(),
                                   {"placement.plant=a", "placement.controllers=[{variant: hover, host: a}]"});
  EXPECT_NE(err.find("--set placement.plant=a: placement.plant: must be \"\" with hosts: []"),
            std::string::npos)
      << err;
  EXPECT_NE(err.find("placement.controllers: must be [] with hosts: []"), std::string::npos) << err;
  const std::string err2 = ErrorsOf(WriteTemp(
      "hosts_keys.yaml", WithHosts(Replace(kThreeHosts, "{name: a, address: 10.0.0.1, interface: eth0}",
                                           "{name: a, address: 10.0.0.1}"))));
  EXPECT_NE(err2.find("hosts.0.interface: missing key"), std::string::npos) << err2;
  // DDS Security across hosts (docs/multihost.md): security.dir is allowed with hosts.
  const Scenario sec = LoadScenario(WriteTemp("hosts_sec.yaml", Replace(WithHosts(kThreeHosts),
                                                                        "  dir: \"\"", "  dir: /x")));
  EXPECT_EQ(sec.security.dir, "/x");
  const std::string err3 = ErrorsOf(quadsmc::testing::PaperConfig(), {"dds.discovery=broadcast"});
  EXPECT_NE(err3.find("dds.discovery: must be unicast or multicast (got 'broadcast')"),
            std::string::npos)
      << err3;
}

}  // namespace
}  // namespace quadsmc::config

namespace quadsmc::config {
namespace {
TEST(ScenarioFuzzRegression, SetIntoAScalarIsAConfigError) {
  // fuzz/regressions/scenario/set-into-a-scalar: yaml-cpp threw through LoadScenario.
  std::string err;
  try {
    LoadScenario(quadsmc::testing::PaperConfig(), {"scenario.name.x=1"});
  } catch (const ConfigError& e) {
    err = e.what();
  }
  EXPECT_NE(err.find("--set scenario.name.x=1: scenario.name.x: the parent of 'x' is a scalar"),
            std::string::npos)
      << err;
}
}  // namespace
}  // namespace quadsmc::config

namespace quadsmc::config {
namespace {

// supervision: (docs/faults.md): only a controller can rejoin a running run.
TEST(Scenario, SupervisionRestartsOnlyControllersAndChecksItsNumbers) {
  const Scenario ok = LoadScenario(quadsmc::testing::PaperConfig());
  EXPECT_TRUE(ok.supervision.RestartsControllers());
  EXPECT_EQ(ok.supervision.plant, "never");
  EXPECT_FALSE(LoadScenario(quadsmc::testing::PaperConfig(), {"supervision.controller=never"})
                   .supervision.RestartsControllers());
  const std::string err = ErrorsOf(quadsmc::testing::PaperConfig(),
                                   {"supervision.plant=on-failure", "supervision.controller=always",
                                    "supervision.backoff_max_s=0.1", "supervision.stop_grace_s=0"});
  EXPECT_NE(err.find("supervision.plant: must be never: only a controller can rejoin a running run"),
            std::string::npos) << err;
  EXPECT_NE(err.find("supervision.controller: must be never or on-failure (got 'always')"),
            std::string::npos) << err;
  EXPECT_NE(err.find("supervision.backoff_max_s"), std::string::npos) << err;
  EXPECT_NE(err.find("supervision.stop_grace_s"), std::string::npos) << err;
}

// ------------------------------------------------------------------ events (docs/control-room.md)

TEST(ScenarioEvents, SwapsJoinTheScheduleAndTheHotSetAndSetsAreValidatedLikeTheFile) {
  const Scenario s = LoadScenario(
      quadsmc::testing::PaperConfig(),
      {"events=[{t_s: 2.0, action: 'swap pid'}, {t_s: 2.5, action: 'set controller.gamma=200'}, "
       "{t_s: 3.0, action: 'set controller.k2=150'}]"});
  const std::vector<SwapAt> swaps = s.SwapSchedule();
  ASSERT_EQ(swaps.size(), 1u);
  EXPECT_EQ(swaps[0].step, 2000);
  EXPECT_EQ(swaps[0].to, controller::VariantKind::kPid);
  const std::vector<controller::VariantKind> hot = s.HotVariants();
  EXPECT_NE(std::find(hot.begin(), hot.end(), controller::VariantKind::kPid), hot.end());
  ASSERT_EQ(s.param_changes.size(), 2u);
  EXPECT_EQ(s.param_changes[0].step, 2500);
  EXPECT_EQ(s.param_changes[0].controller.gamma, 200.0);
  EXPECT_EQ(s.param_changes[0].controller.k2, s.controller.k2);  // one change at a time
  EXPECT_EQ(s.param_changes[1].step, 3000);
  EXPECT_EQ(s.param_changes[1].controller.gamma, 200.0);         // the earlier one holds
  EXPECT_EQ(s.param_changes[1].controller.k2, 150.0);
  EXPECT_EQ(s.controller.gamma, 10.0);                           // until its step
  std::size_t next = 0;
  EXPECT_EQ(s.ParamsDueAt(2499, &next), nullptr);
  const controller::AmsmcParams* due = s.ParamsDueAt(2500, &next);
  ASSERT_NE(due, nullptr);
  EXPECT_EQ(due->gamma, 200.0);
  EXPECT_EQ(s.ParamsDueAt(2999, &next), nullptr);
  EXPECT_EQ(s.ParamsDueAt(5000, &next)->k2, 150.0);
}

// Live parameters (`quadsmc param set`): the timeline of the events and the live changes.
TEST(ScenarioLiveParams, MergedTimelineKeepsALiveKeyAcrossLaterEventsAndRefusesByTheFilesRules) {
  const std::vector<std::string> sets = {
      "events=[{t_s: 2.5, action: 'set controller.gamma=200'}, {t_s: 3.0, action: 'set controller.k2=150'}]"};
  const Scenario s = LoadScenario(quadsmc::testing::PaperConfig(), sets);
  const ParsedScenario parsed = ParseScenario(quadsmc::testing::PaperConfig());
  std::vector<ParamAt> t;
  // No live change: exactly the events' timeline.
  ASSERT_EQ(MergeLiveParams(parsed, sets, s, {}, &t), "");
  ASSERT_EQ(t.size(), s.param_changes.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_EQ(t[i].step, s.param_changes[i].step);
    EXPECT_EQ(t[i].controller.gamma, s.param_changes[i].controller.gamma);
    EXPECT_EQ(t[i].controller.k2, s.param_changes[i].controller.k2);
  }
  // A live k1 at 2700 (between the events) and a live gamma at 2500 (after the event there).
  ASSERT_EQ(MergeLiveParams(parsed, sets, s, {{2700, "controller.k1", "120"}, {2500, "controller.gamma", "300"}},
                            &t),
            "");
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[0].step, 2500);
  EXPECT_EQ(t[0].controller.gamma, 200.0);  // the event first at one step
  EXPECT_EQ(t[1].step, 2500);
  EXPECT_EQ(t[1].controller.gamma, 300.0);  // then the live one
  EXPECT_EQ(t[2].step, 2700);
  EXPECT_EQ(t[2].controller.k1, 120.0);
  EXPECT_EQ(t[2].controller.gamma, 300.0);
  EXPECT_EQ(t[3].step, 3000);  // the later event keeps both live keys
  EXPECT_EQ(t[3].controller.k2, 150.0);
  EXPECT_EQ(t[3].controller.k1, 120.0);
  EXPECT_EQ(t[3].controller.gamma, 300.0);
  EXPECT_EQ(ParamEpochAt(t, 2499), 0);
  EXPECT_EQ(ParamEpochAt(t, 2500), 2);
  EXPECT_EQ(ParamEpochAt(t, 30000), 4);
  // Refused as the events are, and *out untouched.
  const std::vector<ParamAt> before = t;
  std::string why = MergeLiveParams(parsed, sets, s, {{2600, "controller.gamma", "-1"}}, &t);
  EXPECT_NE(why.find("'set controller.gamma=-1' is refused: "), std::string::npos) << why;
  EXPECT_NE(why.find("controller.gamma: must be > 0 (got -1)"), std::string::npos) << why;
  EXPECT_EQ(t.size(), before.size());
  why = MergeLiveParams(parsed, sets, s, {{2600, "controller.k1", "1"}}, &t);
  EXPECT_NE(why.find("controller.k1: must be > k0 = 5 (got 1)"), std::string::npos) << why;
  why = MergeLiveParams(parsed, sets, s, {{2600, "controller.fourier.harmonics", "3"}}, &t);
  EXPECT_NE(why.find("needs a restart"), std::string::npos) << why;
  why = MergeLiveParams(parsed, sets, s, {{2600, "plant.mass", "3"}}, &t);
  EXPECT_NE(why.find("only controller.*, guidance.* and disturbance.* keys are live-settable"), std::string::npos)
      << why;
  // A live change that a later event's value would contradict: k0 = 150 is fine until the file's
  // k1 = 100 must exceed it.
  why = MergeLiveParams(parsed, sets, s, {{2600, "controller.k0", "150"}}, &t);
  EXPECT_NE(why.find("controller.k1: must be > k0"), std::string::npos) << why;
  EXPECT_EQ(t.size(), before.size());
}

// Guidance and disturbance keys are live too: each change carries its block, the consumers of a
// block see only its changes, the whole blocks accumulate, and what cannot change live says why.
TEST(ScenarioLiveParams, GuidanceAndDisturbanceChangesCarryTheirBlockAndAccumulate) {
  const std::vector<std::string> sets = {
      "events=[{t_s: 2.0, action: 'set disturbance.tau_d1.0.amplitude=1.0'}, "
      "{t_s: 3.0, action: 'set guidance.constant.vx=2.0'}, {t_s: 4.0, action: 'set controller.gamma=200'}]"};
  const Scenario s = LoadScenario(quadsmc::testing::PaperConfig(), sets);
  ASSERT_EQ(s.param_changes.size(), 3u);
  EXPECT_EQ(s.param_changes[0].block, ParamBlock::kDisturbance);
  EXPECT_EQ(s.param_changes[0].disturbance.tau_d1.at(0).amplitude, 1.0);
  EXPECT_EQ(s.param_changes[0].guidance.constant.vx, s.guidance.constant.vx);  // not yet
  EXPECT_EQ(s.param_changes[1].block, ParamBlock::kGuidance);
  EXPECT_EQ(s.param_changes[1].guidance.constant.vx, 2.0);
  EXPECT_EQ(s.param_changes[1].disturbance.tau_d1.at(0).amplitude, 1.0);  // kept
  EXPECT_EQ(s.param_changes[2].block, ParamBlock::kController);
  EXPECT_EQ(s.param_changes[2].guidance.constant.vx, 2.0);
  // Each block's consumer sees its own changes only.
  std::size_t next = 0;
  EXPECT_EQ(s.ParamsDueAt(3500, &next), nullptr);  // two changes due, neither the controller's
  EXPECT_EQ(s.ParamsDueAt(4000, &next)->gamma, 200.0);
  next = 0;
  const ParamAt* g = ParamDueAt(s.param_changes, 30000, &next, ParamBlock::kGuidance);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->step, 3000);
  next = 0;
  EXPECT_EQ(ParamDueAt(s.param_changes, 1999, &next, ParamBlock::kDisturbance), nullptr);
  ASSERT_NE(ParamDueAt(s.param_changes, 2000, &next, ParamBlock::kDisturbance), nullptr);
  EXPECT_EQ(ParamDueAt(s.param_changes, 30000, &next, ParamBlock::kDisturbance), nullptr);  // returned once
  // param list: the three blocks, values from a step on, and what needs a restart.
  auto row = [&](Tick k, const std::string& key) {
    for (const ParamRow& r : ParamTable(s, k)) {
      if (r.key == key) return r;
    }
    return ParamRow{key, "<missing>", ""};
  };
  EXPECT_EQ(row(2999, "guidance.constant.vx").value, "1.5707963267948966");  // reads back exactly
  EXPECT_EQ(row(3000, "guidance.constant.vx").value, "2");
  EXPECT_EQ(row(3000, "guidance.constant.vx").why_not_live, "");
  EXPECT_EQ(row(2000, "disturbance.tau_d1.0.amplitude").value, "1");
  EXPECT_EQ(row(0, "disturbance.random_phases").value, "false");
  EXPECT_EQ(row(0, "guidance.law").value, "constant");
  EXPECT_NE(row(0, "guidance.law").why_not_live.find("needs a restart"), std::string::npos);
  // The plant's rule for when a change can take effect: the feeders are dds.window ahead.
  EXPECT_EQ(EarliestStepOf(1024, "controller.gamma", 100), 101);
  EXPECT_EQ(EarliestStepOf(1024, "guidance.constant.vx", 100), 1126);
  EXPECT_EQ(EarliestStepOf(1024, "disturbance.tau_d1.0.amplitude", 100), 1126);
  // Refused: the law itself, a value the file's rules refuse, a switch of position feedback.
  const ParsedScenario parsed = ParseScenario(quadsmc::testing::PaperConfig());
  std::vector<ParamAt> t;
  std::string why = MergeLiveParams(parsed, sets, s, {{5000, "guidance.law", "orbit"}}, &t);
  EXPECT_NE(why.find("guidance.law decides whether guidance publishes ahead"), std::string::npos) << why;
  why = MergeLiveParams(parsed, sets, s, {{5000, "disturbance.tau_d1.0.frequency_hz", "-1"}}, &t);
  EXPECT_NE(why.find("'set disturbance.tau_d1.0.frequency_hz=-1' is refused: "), std::string::npos) << why;
  EXPECT_TRUE(t.empty());
  ASSERT_EQ(MergeLiveParams(parsed, sets, s, {{5000, "guidance.constant.psi", "0.5"}}, &t), "");
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t[3].guidance.constant.psi, 0.5);
  EXPECT_EQ(t[3].guidance.constant.vx, 2.0);  // the event's change kept
  const std::string orbit = std::string(QUADSMC_SOURCE_DIR) + "/configs/orbit.yaml";
  const Scenario o = LoadScenario(orbit);
  const ParsedScenario po = ParseScenario(orbit);
  why = MergeLiveParams(po, {}, o, {{5000, "guidance.position_gain", "0"}}, &t);
  EXPECT_NE(why.find("position feedback off"), std::string::npos) << why;
  ASSERT_EQ(MergeLiveParams(po, {}, o, {{5000, "guidance.orbit.radius", "12"}}, &t), "");
  const std::string err = ErrorsOf(orbit, {"events=[{t_s: 1.0, action: 'set guidance.position_gain=0'}]"});
  EXPECT_NE(err.find("events.0.action: 'set guidance.position_gain=0': it would switch"), std::string::npos) << err;
}

TEST(ScenarioEvents, RefusedValuesAndBadActionsNameTheEventAndTheRule) {
  const std::string err = ErrorsOf(
      quadsmc::testing::PaperConfig(),
      {"events=[{t_s: 1.0, action: 'set controller.gamma=-1'}, "
       "{t_s: 1.5, action: 'set controller.k1=1'}, {t_s: 1.7, action: 'set controller.gamma=200'}]"});
  EXPECT_TRUE(std::regex_search(err, std::regex("events\\.0\\.action: 'set controller\\.gamma=-1' is refused: "
                                                "[^\\n]*controller\\.gamma: must be > 0"))) << err;
  EXPECT_TRUE(std::regex_search(err, std::regex("events\\.1\\.action: 'set controller\\.k1=1' is refused: "
                                                "[^\\n]*controller\\.k1: must be > k0 = 5"))) << err;
  EXPECT_EQ(err.find("events.2"), std::string::npos) << err;  // a valid change after refused ones
}

TEST(ScenarioEvents, StartAndStopMakeRunningIntervalsThatSwapsAndStopsMustRespect) {
  // A valid sequence: pid starts, is swapped to, hover stops, back to the paper's law, pid stops.
  const Scenario ok = LoadScenario(
      quadsmc::testing::PaperConfig(),
      {"events=[{t_s: 2.0, action: 'start pid'}, {t_s: 4.0, action: 'swap pid'}, "
       "{t_s: 4.5, action: 'stop hover'}, {t_s: 6.0, action: 'swap amsmc-ssosm'}, "
       "{t_s: 7.0, action: 'stop pid'}]"});
  const std::vector<controller::VariantKind> hot = ok.HotVariants();
  EXPECT_EQ(std::find(hot.begin(), hot.end(), controller::VariantKind::kPid), hot.end());  // not at t0
  ASSERT_EQ(ok.StartedVariants().size(), 1u);
  EXPECT_EQ(ok.StartedVariants()[0], controller::VariantKind::kPid);
  EXPECT_EQ(ok.StartStepOf(controller::VariantKind::kPid), 2000);
  EXPECT_EQ(ok.StopStepOf(controller::VariantKind::kPid), 7000);
  EXPECT_EQ(ok.StartStepOf(controller::VariantKind::kHover), 0);
  EXPECT_EQ(ok.StopStepOf(controller::VariantKind::kHover), 4500);
  EXPECT_EQ(ok.StopStepOf(controller::VariantKind::kAmsmcSsosm), ok.last_tick() + 1);
  // Every rule broken once.
  const std::string err = ErrorsOf(
      quadsmc::testing::PaperConfig(),
      {"events=[{t_s: 1.0, action: 'start hover'}, {t_s: 1.2, action: 'stop amsmc-ssosm'}, "
       "{t_s: 1.5, action: 'swap pid'}, {t_s: 2.5, action: 'stop amsmc-sta'}, "
       "{t_s: 3.0, action: 'start pid'}, {t_s: 3.5, action: 'start pid'}, {t_s: 4.0, action: 'start warp'}]"});
  EXPECT_NE(err.find("events.0.action: hover runs from t0"), std::string::npos) << err;
  EXPECT_NE(err.find("events.1.action: amsmc-ssosm is the active variant at t_s = 1.2"), std::string::npos) << err;
  EXPECT_NE(err.find("events.2.action: pid is not running at t_s = 1.5 (start it first"), std::string::npos) << err;
  EXPECT_NE(err.find("events.3.action: amsmc-sta is not running then"), std::string::npos) << err;
  EXPECT_NE(err.find("events.5.action: pid is started a second time (events.4)"), std::string::npos) << err;
  EXPECT_NE(err.find("events.6.action: must be one of"), std::string::npos) << err;
  // The last controller cannot stop.
  const std::string last = ErrorsOf(
      quadsmc::testing::PaperConfig(),
      {"variants.standbys=[]", "events=[{t_s: 1.0, action: 'start pid'}, {t_s: 2.0, action: 'swap pid'}, "
       "{t_s: 3.0, action: 'stop amsmc-ssosm'}, {t_s: 4.0, action: 'stop pid'}]"});
  EXPECT_NE(last.find("events.3.action: pid is the active variant at t_s = 4"), std::string::npos) << last;
  EXPECT_NE(last.find("events.3.action: pid is the last controller at t_s = 4"), std::string::npos) << last;
  EXPECT_EQ(last.find("events.2"), std::string::npos) << last;
}

TEST(ScenarioEvents, BadTimesActionsAndKeysNameTheEvent) {
  const std::string err = ErrorsOf(
      quadsmc::testing::PaperConfig(),
      {"events=[{t_s: 1.0, action: 'set controller.gamma=20'}, "
       "{t_s: 1.5, action: 'set controller.gamma=30'}, {t_s: 2.0, action: 'set controller.fourier.harmonics=3'}, "
       "{t_s: 2.5, action: 'set plant.mass=1'}, {t_s: 3.0, action: 'warp 9'}, "
       "{t_s: 2.0, action: 'swap amsmc-ssosm'}, {t_s: 3.5, action: 'swap warp-drive'}, "
       "{t_s: 3.5001, action: 'set controller.k2=1'}]"});
  EXPECT_NE(err.find("events.2.action: 'set controller.fourier.harmonics=3': controller.fourier.harmonics "
                     "sizes the adaptive state (the Fourier basis): it needs a restart"),
            std::string::npos) << err;
  EXPECT_NE(err.find("events.3.action: 'set plant.mass=1': only controller.*, guidance.* and disturbance.* keys "
                     "are live-settable"),
            std::string::npos) << err;
  EXPECT_NE(err.find("events.4.action: must be 'swap VARIANT', 'set KEY=VALUE', 'start VARIANT' or "
                     "'stop VARIANT' (got 'warp 9')"),
            std::string::npos) << err;
  EXPECT_NE(err.find("events.5.t_s: must not be before the previous event's t_s = 3 (got 2)"),
            std::string::npos) << err;
  EXPECT_NE(err.find("events.5.action: amsmc-ssosm is already active then (variants.initial)"),
            std::string::npos) << err;
  EXPECT_NE(err.find("events.6.action: must be one of"), std::string::npos) << err;
  EXPECT_NE(err.find("events.7.t_s: must be a whole number of tick_ns steps (got 3.5001)"),
            std::string::npos) << err;
}


// The batch's one parse per file: LoadScenarioReusingParse gives what LoadScenario gives, for
// overrides applied in place and undone (an existing key), for those that need a fresh parse (a
// new key, a bad value) and for refused ones (the same text, FILE:LINE:COL or --set and key),
// in any order on one ParsedScenario (each load leaves the parsed tree as it found it).
TEST(ScenarioReusedParse, EqualsLoadScenarioForEveryOverrideSetAndGivesTheSameErrors) {
  const std::string paper = quadsmc::testing::PaperConfig();
  const ParsedScenario parsed = ParseScenario(paper);
  const std::vector<std::vector<std::string>> sets = {
      {},
      {"disturbance.tau_d1.0.amplitude=0.7", "scenario.random_seed=3"},
      {"controller.gamma=12", "variants.initial=pid"},
      {"disturbance.tau_d1.0.amplitude=0.7", "disturbance.tau_d1.0.amplitude=0.9"},
      {"disturbance.tau_d1.0={amplitude: 0.2, frequency_hz: 0.2, phase: 0.5}",
       "disturbance.tau_d1.0.phase=0.25"},
      {"events=[{t_s: 1.0, action: \"set controller.gamma=20\"}]"},
      {"controller.gamma=-1"},                       // refused by the check: --set ... message
      {"controller.no_such_key=1"},                  // a new key: a fresh parse, unknown key
      {"controller.gamma=12", "controller.gamma.x=1"},  // into a scalar, after an in-place one
      {"plant.mass=[1, 2"},                          // a value that does not parse
      {"disturbance.tau_d1.7.amplitude=1"},          // no such element
      {"noequals"},
      {"events=[{t_s: 1.0, action: \"set controller.gamma=-5\"}]"},  // an event refused
      {},
  };
  const Scenario reference = LoadScenario(paper);
  for (int round = 0; round < 2; ++round) {
    for (const std::vector<std::string>& set : sets) {
      std::string what;
      for (const std::string& o : set) what += o + " ";
      const std::string want_err = ErrorsOf(paper, set);
      std::string got_err;
      std::optional<Scenario> got;
      try {
        got = LoadScenarioReusingParse(parsed, set);
      } catch (const ConfigError& e) {
        got_err = e.what();
      }
      EXPECT_EQ(got_err, want_err) << what;
      if (!want_err.empty()) continue;
      ASSERT_TRUE(got.has_value()) << what;
      const Scenario want = LoadScenario(paper, set);
      EXPECT_EQ(got->effective_yaml, want.effective_yaml) << what;
      EXPECT_EQ(got->config_hash, want.config_hash) << what;
      EXPECT_EQ(got->source, want.source) << what;
      EXPECT_EQ(got->disturbance.tau_d1[0].amplitude, want.disturbance.tau_d1[0].amplitude) << what;
      EXPECT_EQ(got->controller.gamma, want.controller.gamma) << what;
      EXPECT_EQ(got->variants.initial, want.variants.initial) << what;
      EXPECT_EQ(got->param_changes.size(), want.param_changes.size()) << what;
    }
    // Nothing a load did stays in the parsed tree.
    EXPECT_EQ(LoadScenarioReusingParse(parsed).effective_yaml, reference.effective_yaml);
  }
}

TEST(ScenarioReusedParse, FileErrorsNameTheSameFileLineColumnAndKey) {
  const std::string bad = WriteTemp("reused_bad.yaml",
                                    Replace(ReadPaper(), "mass: ", "mass: -"));
  const ParsedScenario parsed = ParseScenario(bad);
  for (const std::vector<std::string>& set :
       std::vector<std::vector<std::string>>{{}, {"controller.gamma=3"}, {"plant.nope=1"}}) {
    std::string got;
    try {
      LoadScenarioReusingParse(parsed, set);
    } catch (const ConfigError& e) {
      got = e.what();
    }
    EXPECT_EQ(got, ErrorsOf(bad, set));
    if (set.empty() || set[0] != "plant.nope=1") {  // the bad --set alone is reported for that
      EXPECT_NE(got.find(bad + ":"), std::string::npos) << got;
    }
  }
  const std::string broken = WriteTemp("reused_syntax.yaml", "plant: {mass: [1,\n");
  std::string want = ErrorsOf(broken), got;
  try {
    (void)ParseScenario(broken);
  } catch (const ConfigError& e) {
    got = e.what();
  }
  EXPECT_EQ(got, want);
  EXPECT_NE(got.find("syntax error"), std::string::npos) << got;
  got.clear();
  try {
    (void)ParseScenario(::testing::TempDir() + "/no_such_dir/x.yaml");
  } catch (const ConfigError& e) {
    got = e.what();
  }
  EXPECT_EQ(got, ErrorsOf(::testing::TempDir() + "/no_such_dir/x.yaml"));
}

TEST(ScenarioReusedParse, ThreadsSharingOneParseGetTheirOwnOverrides) {
  const std::string paper = quadsmc::testing::PaperConfig();
  const ParsedScenario parsed = ParseScenario(paper);
  std::vector<std::string> hashes(40), want(40);
  for (std::size_t i = 0; i < want.size(); ++i) {
    want[i] = LoadScenario(paper, {"controller.gamma=" + std::to_string(i + 1)}).config_hash;
  }
  std::vector<std::thread> pool;
  for (std::size_t t = 0; t < 2; ++t) {
    pool.emplace_back([&, t] {
      for (std::size_t i = t; i < hashes.size(); i += 2) {
        hashes[i] = LoadScenarioReusingParse(parsed, {"controller.gamma=" + std::to_string(i + 1)})
                        .config_hash;
      }
    });
  }
  for (std::thread& th : pool) th.join();
  EXPECT_EQ(hashes, want);
}

}  // namespace
}  // namespace quadsmc::config
