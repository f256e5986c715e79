#pragma once
/// quadsmc batch: many in-process runs of one scenario over a grid (docs/batch.md).
/// The grid is the product variants x sweeps (in the order given) x seeds; cell i of it is the
/// scenario with the --set overrides of the user, then one value of every sweep, then
/// scenario.random_seed and variants.initial, so a cell is exactly the `quadsmc sim` run with
/// those --set values. Cells run on a pool of threads; each writes only its own slot, and the
/// rows of results.csv are written in cell order, so the file is the same bytes for any --jobs
/// and for any --shard split joined by `batch merge`.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <stdexcept>
#include <string>
#include <vector>

namespace quadsmc::batch {

/// A bad sweep, shard or grid: the message names the option and the key.
class BatchError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// --sweep key=lo:hi:n: n values from lo to hi, evenly spaced (n = 1: lo alone), each as the
/// shortest text that reads back as the same double.
struct Sweep {
  std::string spec;  // as given
  std::string key;
  double lo{0}, hi{0};
  int n{1};
  std::vector<std::string> values;
};
/// Throws BatchError("--sweep SPEC: why") for bad syntax, lo > hi, n < 1, non-finite bounds.
Sweep ParseSweep(const std::string& spec);

/// --shard i/n: slice i (1 <= i <= n) of n contiguous slices of the grid.
struct Shard {
  int index{1};
  int count{1};
};
Shard ParseShard(const std::string& text);  // throws BatchError
/// Cells [first, last) of slice s of a grid of `total` cells.
void ShardRange(const Shard& s, std::size_t total, std::size_t* first, std::size_t* last);

struct Grid {
  std::vector<Sweep> sweeps;
  std::vector<std::uint64_t> seeds;    // scenario.random_seed of each run
  std::vector<std::string> variants;   // variants.initial of each run
  [[nodiscard]] std::size_t size() const;
};

/// One run of the grid.
struct Cell {
  std::size_t index{0};
  std::vector<std::string> values;  // one per sweep
  std::uint64_t seed{0};
  std::string variant;
};
[[nodiscard]] Cell CellAt(const Grid& g, std::size_t index);
/// The --set overrides of a cell after the user's own.
[[nodiscard]] std::vector<std::string> CellOverrides(const Grid& g, const Cell& c,
                                                     const std::vector<std::string>& user_sets);

struct BatchArgs {
  std::string config;
  std::vector<std::string> sets;
  std::vector<std::string> sweeps;
  int seeds{0};                       // 0: the config's own scenario.random_seed only
  std::vector<std::string> variants;  // empty: the config's variants.initial only
  int jobs{0};                        // 0: every core
  std::string shard;                  // "" = 1/1
  bool keep_telemetry{false};
  bool plot{false};
  std::string metric{"pass"};         // of --plot
  std::string out;
};

/// Runs the batch; writes OUT/results.csv and OUT/batch.json (and OUT/cells/N/ with
/// --keep-telemetry). Progress and problems go to `err`. Returns the exit code: 0 done (the
/// verdicts are in results.csv), 2 bad input (nothing run), 3 runtime failure.
int RunBatch(const BatchArgs& a, std::ostream& err);

/// batch merge --out DIR SHARD_DIR...: joins the shards of one batch (same grid and config hash,
/// every cell exactly once) into DIR/results.csv and DIR/batch.json. 0 done, 2 bad input.
int MergeBatch(const std::string& out, const std::vector<std::string>& dirs, std::ostream& err);

/// batch plot DIR: the maps of DIR/results.csv (python3-matplotlib): with two or more sweeps a
/// heat map of `metric` over the first two per variant, with one a line plot with the seed
/// spread. Returns 0, 2 (bad directory or metric) or 3 (the plot failed).
int PlotBatch(const std::string& dir, const std::string& metric, std::ostream& err);

}  // namespace quadsmc::batch
