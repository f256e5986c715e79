#pragma once
// results.csv and batch.json: writing them (a batch, a merge) and reading them back (merge).
#include <string>
#include <vector>

#include "quadsmc/batch/batch.hpp"
#include "quadsmc/sim/runner.hpp"

namespace quadsmc::batch {

/// One row of results.csv: the cell, every metric (sim::SummaryMetrics then sim::PathMetrics),
/// the verdict.
struct ResultRow {
  std::size_t cell{0};
  std::string text;  // the whole line, without the newline
};

ResultRow RowOf(const Cell& c, const sim::RunResult& r, bool ran, const std::string& error);
/// The header line of results.csv of grid g.
std::string ResultsHeader(const Grid& g);
/// Writes the header and the rows (in the order given); throws std::runtime_error.
void WriteResults(const std::string& path, const Grid& g, const std::vector<ResultRow>& rows);

struct BatchInfo {
  std::string config;
  std::string config_hash;
  std::vector<std::string> sets;
  Grid grid;
  Shard shard;
  std::size_t first{0}, last{0};  // the cells of this shard: [first, last)
  int jobs{1};
  std::size_t passed{0}, failed{0}, errors{0};
  double load_s{0}, run_s{0}, total_s{0};
  std::vector<double> cell_wall_s;  // per run of this shard
  std::vector<std::string> merged;  // merge: the shard directories joined
};
/// Writes batch.json; throws std::runtime_error.
void WriteBatchJson(const std::string& path, const BatchInfo& info);
/// Reads what merge needs back (config, hash, sets, grid, shard, range, counts, timings);
/// throws BatchError naming the file.
BatchInfo ReadBatchJson(const std::string& path);

/// OUT/cells/000012: the --keep-telemetry directory of cell 12.
std::string CellDir(const std::string& out, std::size_t cell);

}  // namespace quadsmc::batch
