// batch merge (shards -> one results.csv) and batch plot (the maps, python3-matplotlib).
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <ostream>

#include "batch_io.hpp"

namespace quadsmc::batch {
namespace {

bool SameGrid(const Grid& a, const Grid& b) {
  if (a.seeds != b.seeds || a.variants != b.variants || a.sweeps.size() != b.sweeps.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.sweeps.size(); ++i) {
    if (a.sweeps[i].key != b.sweeps[i].key || a.sweeps[i].values != b.sweeps[i].values) return false;
  }
  return true;
}

void MergeInto(const std::string& out, const std::vector<std::string>& dirs) {
  if (dirs.empty()) throw BatchError("batch merge: no shard directory given");
  std::vector<BatchInfo> infos;
  for (const std::string& d : dirs) infos.push_back(ReadBatchJson(d + "/batch.json"));
  const BatchInfo& ref = infos.front();
  const std::size_t total = ref.grid.size();
  std::vector<std::string> rows(total);
  std::vector<bool> have(total, false);
  for (std::size_t s = 0; s < infos.size(); ++s) {
    const BatchInfo& b = infos[s];
    const std::string json = dirs[s] + "/batch.json";
    if (b.config_hash != ref.config_hash) {
      throw BatchError(json + ": config_hash " + b.config_hash + " is not " + ref.config_hash +
                       " (" + dirs[0] + "): another config or other --set values");
    }
    if (!SameGrid(b.grid, ref.grid)) throw BatchError(json + ": another grid than " + dirs[0]);
    const std::string csv = dirs[s] + "/results.csv";
    std::ifstream f(csv, std::ios::binary);
    if (!f) throw BatchError(csv + ": cannot read");
    std::string line;
    std::getline(f, line);
    if (line != ResultsHeader(ref.grid)) throw BatchError(csv + ":1: not the header of this grid");
    for (int n = 2; std::getline(f, line); ++n) {
      const std::size_t comma = line.find(',');
      char* end = nullptr;
      const unsigned long long cell = std::strtoull(line.c_str(), &end, 10);
      if (comma == std::string::npos || end != line.c_str() + comma || cell >= total) {
        throw BatchError(csv + ":" + std::to_string(n) + ": not a row of this grid");
      }
      if (have[cell]) {
        throw BatchError(csv + ":" + std::to_string(n) + ": cell " + std::to_string(cell) +
                         " is in two shards");
      }
      have[cell] = true;
      rows[cell] = line;
    }
  }
  for (std::size_t i = 0; i < total; ++i) {
    if (!have[i]) {
      throw BatchError("batch merge: cell " + std::to_string(i) + " of " + std::to_string(total) +
                       " is in no shard (a shard missing or cut short?)");
    }
  }
  std::vector<ResultRow> out_rows;
  for (std::size_t i = 0; i < total; ++i) out_rows.push_back({i, rows[i]});
  BatchInfo m = ref;
  m.shard = {1, 1};
  m.first = 0;
  m.last = total;
  m.passed = m.failed = m.errors = 0;
  m.load_s = m.run_s = m.total_s = 0;
  for (const BatchInfo& b : infos) {
    m.passed += b.passed;
    m.failed += b.failed;
    m.errors += b.errors;
    m.load_s += b.load_s;
    m.run_s += b.run_s;  // the sum over the shards: CPU-side, not the wall time of the whole
    m.total_s += b.total_s;
  }
  m.merged = dirs;
  sim::MakeDirs(out);
  WriteResults(out + "/results.csv", ref.grid, out_rows);
  WriteBatchJson(out + "/batch.json", m);
}

}  // namespace

int MergeBatch(const std::string& out, const std::vector<std::string>& dirs, std::ostream& err) {
  try {
    MergeInto(out, dirs);
  } catch (const BatchError& e) {
    err << "quadsmc " << e.what() << '\n';
    return 2;
  } catch (const std::exception& e) {
    err << "quadsmc batch merge: " << e.what() << '\n';
    return 3;
  }
  err << "batch merge: " << dirs.size() << " shard(s) -> " << out << "/results.csv\n";
  return 0;
}

int PlotBatch(const std::string& dir, const std::string& metric, std::ostream& err) {
  if (!std::ifstream(dir + "/results.csv").good()) {
    err << "quadsmc batch plot: " << dir << "/results.csv: cannot read\n";
    return 2;
  }
  const std::string cmd = "/usr/bin/python3 '" + std::string(QUADSMC_BATCH_PLOT_SCRIPT) + "' '" +
                          dir + "' --metric '" + metric + "'";
  const int rc = std::system(cmd.c_str());
  const int code = WIFEXITED(rc) ? WEXITSTATUS(rc) : 3;
  if (code == 2) return 2;  // the script named the problem (an unknown metric)
  if (code != 0) {
    err << "quadsmc batch plot: the plot failed (exit " << code << "): " << cmd << '\n';
    return 3;
  }
  return 0;
}

}  // namespace quadsmc::batch
