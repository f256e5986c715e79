// The strict YAML reader on its own (any block by name, without the scenario), and the two
// halves of the scenario loaded separately: the simulation config and the deployment config.
#include "quadsmc/config/yaml_reader.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "quadsmc/config/deployment.hpp"
#include "quadsmc/config/sim_config.hpp"
#include "../../support/paper_config.hpp"

namespace quadsmc::config {
namespace {

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

enum class Shape { kRound, kSquare };

/// A block of a tool that is not part of the scenario: the reader knows nothing about it.
struct Point {
  double x{0};
  double y{0};
  template <class A>
  void Visit(A& a) {
    a("x", x);
    a("y", y);
  }
};
struct ToolBlock {
  std::string name;
  std::int32_t count{0};
  bool enabled{false};
  Shape shape{Shape::kRound};
  std::array<double, 2> range{{0, 0}};
  std::vector<Point> points;
  template <class A>
  void Visit(A& a) {
    static constexpr EnumName<Shape> kShapes[] = {{"round", Shape::kRound},
                                                  {"square", Shape::kSquare}};
    a("name", name);
    a("count", count);
    a("enabled", enabled);
    a.Enum("shape", shape, kShapes);
    a("range", range);
    a("points", points);
  }
};

std::string ErrorsOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(YamlReader, ReadsAnyBlockByNameAndIgnoresTheOthers) {
  const std::string path = WriteTemp("tool.yaml",
                                     "other: {anything: [1, 2]}\n"
                                     "tool:\n  name: probe\n  count: 3\n  enabled: true\n"
                                     "  shape: square\n  range: [1.5, 2.5]\n"
                                     "  points: [{x: 1, y: 2}, {x: 3, y: 4}]\n");
  Document doc = Document::Load(path);
  ToolBlock t;
  doc.Read("tool", t);
  EXPECT_TRUE(doc.ok());
  EXPECT_NO_THROW(doc.ThrowIfErrors());
  EXPECT_EQ(t.name, "probe");
  EXPECT_EQ(t.count, 3);
  EXPECT_TRUE(t.enabled);
  EXPECT_EQ(t.shape, Shape::kSquare);
  EXPECT_EQ(t.range[1], 2.5);
  ASSERT_EQ(t.points.size(), 2u);
  EXPECT_EQ(t.points[1].y, 4.0);
  // The whole-file check names the block nobody read.
  doc.RejectUnreadBlocks();
  EXPECT_NE(ErrorsOf([&] { doc.ThrowIfErrors(); }).find(path + ":1:1: other: unknown key"),
            std::string::npos);
}

TEST(YamlReader, NamesEveryProblemWithFileLineColumnAndKeyPath) {
  const std::string path = WriteTemp("bad_tool.yaml",
                                     "tool:\n  name: probe\n  count: many\n  enabled: true\n"
                                     "  shape: oval\n  range: [1]\n"
                                     "  points: [{x: 1, z: 2}]\n  extra: 1\n");
  Document doc = Document::Load(path);
  ToolBlock t;
  doc.Read("tool", t);
  EXPECT_FALSE(doc.ok());
  const std::string all = ErrorsOf([&] { doc.ThrowIfErrors(); });
  EXPECT_NE(all.find(path + ":3:10: tool.count: expected an integer (got 'many')"),
            std::string::npos) << all;
  EXPECT_NE(all.find(path + ":5:10: tool.shape: must be one of round, square (got 'oval')"),
            std::string::npos) << all;
  EXPECT_NE(all.find(path + ":6:10: tool.range: expected a list of 2 values"), std::string::npos)
      << all;
  EXPECT_NE(all.find("tool.points.0.y: missing key"), std::string::npos) << all;
  EXPECT_NE(all.find("tool.points.0.z: unknown key"), std::string::npos) << all;
  EXPECT_NE(all.find(path + ":8:3: tool.extra: unknown key"), std::string::npos) << all;
}

TEST(YamlReader, OverridesAreAppliedAndNamedInErrors) {
  const std::string path = WriteTemp("tool2.yaml",
                                     "tool: {name: a, count: 1, enabled: false, shape: round, "
                                     "range: [0, 1], points: []}\n");
  Document doc = Document::Load(path, {"tool.count=7", "tool.enabled=maybe"});
  ToolBlock t;
  doc.Read("tool", t);
  EXPECT_EQ(t.count, 7);
  EXPECT_NE(ErrorsOf([&] { doc.ThrowIfErrors(); })
                .find("--set tool.enabled=maybe: tool.enabled: expected true or false"),
            std::string::npos);
  // Validation problems are located at the key they name.
  Document doc2 = Document::Load(path);
  doc2.Read("tool", t);
  doc2.Check({{"tool.range.1", "must be > 5"}});
  EXPECT_NE(ErrorsOf([&] { doc2.ThrowIfErrors(); }).find(path + ":1:"), std::string::npos);
  EXPECT_NE(ErrorsOf([&] { doc2.ThrowIfErrors(); }).find("tool.range.1: must be > 5"),
            std::string::npos);
  EXPECT_EQ(doc.EffectiveYaml().find("count: 7") != std::string::npos, true);
  EXPECT_EQ(Document::HashOf("a").size(), 16u);
  EXPECT_NE(Document::HashOf("a"), Document::HashOf("b"));
}

TEST(YamlReader, SimulationAndDeploymentLoadSeparately) {
  const std::string paper = quadsmc::testing::PaperConfig();
  // A bad deployment block does not stop a process that needs only the simulation ...
  const config::SimConfig s = config::LoadSimConfig(paper, {"dds.window=1"});
  EXPECT_EQ(s.plant.mass, 0.5);
  EXPECT_EQ(s.disturbance.seed, s.scenario.random_seed);
  // ... and a bad simulation block does not stop one that needs only the deployment.
  const config::Deployment d = config::LoadDeployment(paper, {"plant.mass=-1"});
  EXPECT_GE(d.dds.window, 256);
  EXPECT_TRUE(d.hosts.empty());
  // Each reports its own problems, named.
  EXPECT_NE(ErrorsOf([&] { config::LoadDeployment(paper, {"dds.window=1"}); })
                .find("--set dds.window=1: dds.window: must be in [256, 100000] (got 1)"),
            std::string::npos);
  EXPECT_NE(ErrorsOf([&] { config::LoadSimConfig(paper, {"plant.mass=-1"}); }).find("plant.mass"),
            std::string::npos);
}

}  // namespace
}  // namespace quadsmc::config

namespace quadsmc::config {
namespace {

/// A block with a free-form mapping (a plugin's params: docs/control-room.md).
struct FreeBlock {
  FlatParams params;
  template <class A>
  void Visit(A& a) {
    a("params", params);
  }
};

TEST(YamlReader, AFreeMappingIsFlattenedInFileOrderAndItsKeysAreLocated) {
  const std::string path = WriteTemp("free.yaml",
                                     "free:\n"
                                     "  params:\n"
                                     "    gain: 2.5\n"
                                     "    limits: {low: -1, high: 1}\n"
                                     "    taps: [1, 2]\n"
                                     "    mode: fast\n");
  Document doc = Document::Load(path);
  FreeBlock b;
  doc.Read("free", b);
  ASSERT_TRUE(doc.ok());
  const std::vector<std::pair<std::string, std::string>> want = {
      {"gain", "2.5"}, {"limits.low", "-1"}, {"limits.high", "1"}, {"taps.0", "1"}, {"taps.1", "2"},
      {"mode", "fast"}};
  EXPECT_EQ(b.params.entries, want);
  // A problem its owner finds with one of them is located at that key.
  doc.Check({{"free.params.limits.high", "must be > low"}, {"free.params.nokey", "missing key"}});
  const std::string e = ErrorsOf([&] { doc.ThrowIfErrors(); });
  EXPECT_NE(e.find(path + ":4:29: free.params.limits.high: must be > low"), std::string::npos) << e;
  EXPECT_NE(e.find(path + ":3:5: free.params.nokey: missing key"), std::string::npos) << e;
}

TEST(YamlReader, AFreeMappingMustBeAMapping) {
  const std::string path = WriteTemp("free_bad.yaml", "free:\n  params: [1, 2]\n");
  Document doc = Document::Load(path);
  FreeBlock b;
  doc.Read("free", b);
  EXPECT_NE(ErrorsOf([&] { doc.ThrowIfErrors(); }).find("free.params: expected a mapping (use {} for none)"),
            std::string::npos);
}

}  // namespace
}  // namespace quadsmc::config
