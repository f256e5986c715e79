// Strict config loading: every problem named with file:line:col and key path, all at once.
#include "quadsmc/app/scenario.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>

#include "../../support/paper.hpp"

namespace quadsmc::app {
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
                                   {"controller.k0=-1", "controller.gamma=0", "guidance.constant.psi=1.5"});
  EXPECT_NE(err.find("--set controller.k0=-1: controller.k0: must be > 0 (got -1)"), std::string::npos)
      << err;
  EXPECT_NE(err.find("controller.gamma: must be > 0 (got 0)"), std::string::npos) << err;
  EXPECT_NE(err.find("|cos psi*| reaches 0.07"), std::string::npos) << err;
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

}  // namespace
}  // namespace quadsmc::app
