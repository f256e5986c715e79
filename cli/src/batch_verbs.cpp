#include "batch_verbs.hpp"

#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "quadsmc/batch/batch.hpp"

namespace quadsmc::cli {
namespace {

constexpr const char* kExit =
    "Exit codes: 0 done (each run's verdict is in results.csv), 2 bad input (arguments, config, a "
    "sweep: nothing run), 3 runtime failure (I/O, a run that threw, the plot).";

int Parse(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  return -1;
}

}  // namespace

int BatchMain(int argc, char** argv) {
  const std::string sub = argc > 1 ? argv[1] : "";
  if (sub == "merge") {
    CLI::App app{"Join the shards of one batch (--shard i/n) into one results.csv and batch.json",
                 "quadsmc batch merge"};
    std::string out;
    std::vector<std::string> dirs;
    app.add_option("shards", dirs, "the --out directories of the shards")->required();
    app.add_option("--out", out, "output directory")->required();
    app.footer("Exit codes: 0 merged, 2 bad input (not shards of one batch: other config hash or "
               "grid, a cell missing or twice; the file and line are named), 3 I/O failure.");
    if (const int rc = Parse(app, argc - 1, argv + 1); rc >= 0) return rc;
    return batch::MergeBatch(out, dirs, std::cerr);
  }
  if (sub == "plot") {
    CLI::App app{"Draw the maps of a batch's results.csv (heat map per variant for two swept "
                 "keys, line plot with the seed spread for one)", "quadsmc batch plot"};
    std::string dir, metric = "pass";
    app.add_option("dir", dir, "a batch --out directory")->required();
    app.add_option("--metric", metric, "a column of results.csv: pass (default), rms_s2_after, "
                   "max_abs_x2, reaching_time_s, ...");
    app.footer("Writes DIR/map_METRIC.png (two or more sweeps) or DIR/line_METRIC.png (one). Exit "
               "codes: 0 drawn, 2 bad input (no results.csv, unknown metric), 3 the plot failed.");
    if (const int rc = Parse(app, argc - 1, argv + 1); rc >= 0) return rc;
    return batch::PlotBatch(dir, metric, std::cerr);
  }
  CLI::App app{"Run a scenario over a grid: sweeps x seeds x variants, in process, in parallel "
               "(docs/batch.md); also `batch merge` and `batch plot`", "quadsmc batch"};
  batch::BatchArgs a;
  std::string variants;
  app.add_option("config", a.config, "scenario YAML")->required();
  app.add_option("--sweep", a.sweeps, "key=lo:hi:n: n values of a config key from lo to hi "
                 "(repeatable; the grid is their product)");
  app.add_option("--seeds", a.seeds, "N: run each cell with scenario.random_seed = 1..N (default: "
                 "the config's seed)");
  app.add_option("--variants", a.variants, "controller variants as variants.initial, e.g. "
                 "amsmc-ssosm,pid (default: the config's)")->delimiter(',');
  app.add_option("--set", a.sets, "override a config value in every run: key.path=value");
  app.add_option("--jobs", a.jobs, "worker threads (default: every core)");
  app.add_option("--shard", a.shard, "i/n: run slice i of n of the grid (join with batch merge)");
  app.add_flag("--keep-telemetry", a.keep_telemetry,
               "also write OUT/cells/NNNNNN/telemetry.csv and summary.json per run");
  app.add_flag("--plot", a.plot, "draw the maps when done (as batch plot)");
  app.add_option("--metric", a.metric, "the metric of --plot (default pass)");
  app.add_option("--out", a.out, "output directory (results.csv, batch.json)")->required();
  app.footer(kExit);
  if (const int rc = Parse(app, argc, argv); rc >= 0) return rc;
  return batch::RunBatch(a, std::cerr);
}

}  // namespace quadsmc::cli
