// quadsmc batch as a user runs it: the grid checked before anything runs, results.csv the same
// bytes for any --jobs and any sharding (also through GNU parallel), a cell equal to `sim` with
// the same --set values, merge refusing what is not one batch, the maps drawn.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../support/process.hpp"
#include "quadsmc/batch/batch.hpp"

namespace {

using quadsmc::testing::Slurp;

using Result = quadsmc::testing::ShellResult;
using quadsmc::testing::Shell;

const std::string kBin = std::string(QUADSMC_BINARY_DIR) + "/bin/quadsmc";
const std::string kPaper = std::string(QUADSMC_SOURCE_DIR) + "/configs/paper.yaml";

std::string Tmp(const std::string& name) {
  return ::testing::TempDir() + "/quadsmc_batch_" + std::to_string(::getpid()) + "_" + name;
}

/// A small grid: 2 variants x 3 amplitudes x 2 noise levels x 2 seeds = 24 runs of 1 s.
const std::string kGrid =
    kPaper + " --set scenario.duration_s=1 --sweep disturbance.tau_d1.0.amplitude=0:1:3"
             " --sweep uncertainty.sensor.noise.position=0:0.02:2 --seeds 2"
             " --variants amsmc-ssosm,pid";

Result Batch(const std::string& args) { return Shell(kBin + " batch " + args); }

TEST(BatchGrid, SweepsParseAndBadOnesNameTheKey) {
  using quadsmc::batch::BatchError;
  using quadsmc::batch::ParseSweep;
  const quadsmc::batch::Sweep s = ParseSweep("plant.mass=0.4:0.6:3");
  EXPECT_EQ(s.key, "plant.mass");
  EXPECT_EQ(s.values, (std::vector<std::string>{"0.4", "0.5", "0.6"}));
  EXPECT_EQ(ParseSweep("a=1:1:1").values, std::vector<std::string>{"1"});
  auto message = [](const std::string& spec) {
    try {
      (void)ParseSweep(spec);
    } catch (const BatchError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(message("plant.mass=0.6:0.4:3"), "--sweep plant.mass=0.6:0.4:3: plant.mass: lo > hi");
  EXPECT_EQ(message("plant.mass=0.4:0.6:0"), "--sweep plant.mass=0.4:0.6:0: plant.mass: n must be >= 1");
  EXPECT_NE(message("plant.mass=0.4:x:3").find("plant.mass: hi is not a number"), std::string::npos);
  EXPECT_NE(message("plant.mass").find("expected key=lo:hi:n"), std::string::npos);
}

TEST(BatchGrid, ShardsCoverTheGridOnceInOrder) {
  quadsmc::batch::Grid g;
  g.sweeps.push_back(quadsmc::batch::ParseSweep("a=0:1:5"));
  g.seeds = {1, 2, 3};
  g.variants = {"pid"};
  std::size_t next = 0;
  for (int i = 1; i <= 4; ++i) {
    std::size_t first = 0, last = 0;
    quadsmc::batch::ShardRange(quadsmc::batch::ParseShard(std::to_string(i) + "/4"), g.size(),
                               &first, &last);
    EXPECT_EQ(first, next);
    next = last;
  }
  EXPECT_EQ(next, g.size());
  const quadsmc::batch::Cell c = quadsmc::batch::CellAt(g, 7);  // seeds vary fastest
  EXPECT_EQ(c.values[0], "0.5");
  EXPECT_EQ(c.seed, 2u);
  EXPECT_THROW(quadsmc::batch::ParseShard("0/4"), quadsmc::batch::BatchError);
  EXPECT_THROW(quadsmc::batch::ParseShard("5/4"), quadsmc::batch::BatchError);
}

TEST(Batch, BadSweepsAreRefusedBeforeAnythingRuns) {
  const std::string out = Tmp("bad");
  const struct {
    const char* sweep;
    const char* names;
  } cases[] = {
      {"plant.masss=0.4:0.6:2", "plant.masss"},
      {"plant.mass=0.6:0.4:2", "plant.mass: lo > hi"},
      {"plant.mass=0.4:0.6:0", "plant.mass: n must be >= 1"},
      {"controller.gamma=-1:1:3", "controller.gamma: must be > 0"},     // refused by the config check
      {"uncertainty.sensor.delay_steps=0:3:3", "uncertainty.sensor.delay_steps"},  // 1.5: not an integer
  };
  for (const auto& c : cases) {
    const Result r = Batch(kPaper + " --sweep " + c.sweep + " --out " + out);
    EXPECT_EQ(r.code, 2) << c.sweep << "\n" << r.out;
    EXPECT_NE(r.out.find(c.names), std::string::npos) << c.sweep << "\n" << r.out;
    EXPECT_FALSE(std::ifstream(out + "/results.csv").good()) << c.sweep;
  }
  EXPECT_EQ(Batch(kPaper + " --variants amsmc-ssosm,nosuch --out " + out).code, 2);
  EXPECT_EQ(Batch(kPaper + " --shard 3/2 --out " + out).code, 2);
  const Result help = Batch("--help");
  EXPECT_EQ(help.code, 0);
  EXPECT_NE(help.out.find("--sweep"), std::string::npos);
  EXPECT_NE(help.out.find("Exit codes"), std::string::npos);
  EXPECT_EQ(Batch("merge --help").code, 0);
  EXPECT_EQ(Batch("plot --help").code, 0);
}

TEST(Batch, ResultsAreTheSameBytesForAnyJobsAndAnySharding) {
  const std::string one = Tmp("j1"), two = Tmp("j2");
  const Result r1 = Batch(kGrid + " --jobs 1 --out " + one);
  ASSERT_EQ(r1.code, 0) << r1.out;
  ASSERT_EQ(Batch(kGrid + " --jobs 2 --out " + two).code, 0);
  const std::string ref = Slurp(one + "/results.csv");
  EXPECT_EQ(std::count(ref.begin(), ref.end(), '\n'), 25);  // header + 24 runs
  EXPECT_TRUE(ref == Slurp(two + "/results.csv"));
  // Five uneven shards, merged in another order.
  std::string dirs;
  for (int i = 5; i >= 1; --i) {
    const std::string d = Tmp("s" + std::to_string(i));
    ASSERT_EQ(Batch(kGrid + " --jobs 1 --shard " + std::to_string(i) + "/5 --out " + d).code, 0);
    dirs += " " + d;
  }
  const std::string merged = Tmp("merged");
  const Result m = Batch("merge --out " + merged + dirs);
  ASSERT_EQ(m.code, 0) << m.out;
  EXPECT_TRUE(ref == Slurp(merged + "/results.csv"));
  const nlohmann::json j = nlohmann::json::parse(Slurp(merged + "/batch.json"));
  EXPECT_EQ(j["grid"]["cells"], 24);
  EXPECT_EQ(j["merged"].size(), 5u);
  // A shard missing, a shard twice, a shard of another batch: refused, naming why.
  const Result missing = Batch("merge --out " + Tmp("m2") + " " + Tmp("s1") + " " + Tmp("s2"));
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.out.find("is in no shard"), std::string::npos) << missing.out;
  const Result twice = Batch("merge --out " + Tmp("m3") + dirs + " " + Tmp("s3"));
  EXPECT_EQ(twice.code, 2);
  EXPECT_NE(twice.out.find("is in two shards"), std::string::npos) << twice.out;
  const Result other = Batch("merge --out " + Tmp("m4") + dirs + " " + one);
  EXPECT_EQ(other.code, 2);
}

TEST(Batch, ShardsRunThroughGnuParallelMergeToTheUnshardedResults) {
  const std::string whole = Tmp("gp_whole"), base = Tmp("gp");
  ASSERT_EQ(Batch(kGrid + " --jobs 1 --out " + whole).code, 0);
  const Result p = Shell("/usr/bin/parallel --will-cite -j 2 " + kBin + " batch " + kGrid +
                         " --jobs 1 --shard {}/3 --out " + base + "_{} ::: 1 2 3");
  ASSERT_EQ(p.code, 0) << p.out;
  const Result m = Batch("merge --out " + base + "_merged " + base + "_1 " + base + "_2 " + base + "_3");
  ASSERT_EQ(m.code, 0) << m.out;
  EXPECT_TRUE(Slurp(whole + "/results.csv") == Slurp(base + "_merged/results.csv"));
}

/// The value of column `name` in row `row` (1 = the first run) of a results.csv.
std::string Column(const std::string& csv, int row, const std::string& name) {
  std::istringstream in(csv);
  std::string header, line;
  std::getline(in, header);
  for (int i = 0; i < row; ++i) std::getline(in, line);
  auto split = [](const std::string& s) {
    std::vector<std::string> v;
    std::stringstream ss(s);
    for (std::string f; std::getline(ss, f, ',');) v.push_back(f);
    return v;
  };
  const std::vector<std::string> h = split(header), f = split(line);
  for (std::size_t i = 0; i < h.size() && i < f.size(); ++i) {
    if (h[i] == name) return f[i];
  }
  return "(no " + name + ")";
}

TEST(Batch, ACellIsTheSimRunWithTheSameSetValues) {
  const std::string out = Tmp("cell");
  const std::string grid = kPaper + " --set scenario.duration_s=6 --sweep uncertainty.model.mass_factor=1:1.5:2"
                                    " --sweep uncertainty.actuator.u1_tau_s=0:0.002:2 --seeds 2"
                                    " --variants amsmc-fosm --keep-telemetry --jobs 2";
  const Result b = Batch(grid + " --out " + out);
  ASSERT_EQ(b.code, 0) << b.out;
  // Cell 7: mass_factor 1.5, u1_tau_s 0.002, seed 2 (seeds fastest).
  const std::string sim = Tmp("cell_sim");
  const Result s = Shell(kBin + " sim " + kPaper + " --out " + sim +
                         " --no-figures --set scenario.duration_s=6"
                         " --set uncertainty.model.mass_factor=1.5 --set uncertainty.actuator.u1_tau_s=0.002"
                         " --set scenario.random_seed=2 --set variants.initial=amsmc-fosm");
  ASSERT_LE(s.code, 1) << s.out;
  const std::string cell_csv = Slurp(out + "/cells/000007/telemetry.csv");
  EXPECT_GT(cell_csv.size(), 100000u);
  EXPECT_TRUE(cell_csv == Slurp(sim + "/telemetry.csv"));
  const std::string results = Slurp(out + "/results.csv");
  EXPECT_EQ(Column(results, 8, "uncertainty.model.mass_factor"), "1.5");
  EXPECT_EQ(Column(results, 8, "seed"), "2");
  const nlohmann::json sum = nlohmann::json::parse(Slurp(sim + "/summary.json"));
  for (const char* m : {"rms_s2_after", "max_abs_x2", "z_min", "reaching_time_s"}) {
    EXPECT_EQ(std::stod(Column(results, 8, m)), sum["metrics"][m].get<double>()) << m;
  }
  EXPECT_EQ(Column(results, 8, "pass"), sum["verdict"]["pass"].get<bool>() ? "1" : "0");
}

TEST(Batch, PlotDrawsAHeatMapPerVariantAndALinePlotWithTheSeedSpread) {
  const std::string two = Tmp("plot2"), one = Tmp("plot1");
  ASSERT_EQ(Batch(kGrid + " --out " + two + " --plot").code, 0);
  EXPECT_TRUE(std::ifstream(two + "/map_pass.png").good());
  ASSERT_EQ(Batch("plot " + two + " --metric rms_s2_after").code, 0);
  EXPECT_TRUE(std::ifstream(two + "/map_rms_s2_after.png").good());
  ASSERT_EQ(Batch(kPaper + " --set scenario.duration_s=1 --sweep uncertainty.sensor.noise.theta=0:0.01:3"
                           " --seeds 3 --variants amsmc-ssosm,pid --out " + one).code, 0);
  ASSERT_EQ(Batch("plot " + one + " --metric max_abs_x2").code, 0);
  EXPECT_TRUE(std::ifstream(one + "/line_max_abs_x2.png").good());
  const Result bad = Batch("plot " + one + " --metric nosuch");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("--metric nosuch: not a column"), std::string::npos) << bad.out;
}

}  // namespace
