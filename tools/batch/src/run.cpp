// quadsmc batch CONFIG ...: load every cell (the whole grid is checked before anything runs),
// run the cells on a pool of threads, write results.csv in cell order and batch.json.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <set>
#include <thread>

#include "batch_io.hpp"
#include "quadsmc/batch/batch.hpp"
#include "quadsmc/config/scenario.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/sim/runner.hpp"

namespace quadsmc::batch {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Runs body(i) for i in [0, n) on `jobs` threads (each index once, in any order) while the
/// calling thread calls tick(done) about every 100 ms; body must not throw.
template <class Body, class Tick>
void ParallelFor(std::size_t n, int jobs, const Body& body, Tick&& tick) {
  std::atomic<std::size_t> next{0};
  std::atomic<std::size_t> done{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < n; i = next++) {
      body(i);
      ++done;
    }
  };
  std::vector<std::thread> pool;
  const auto threads = static_cast<std::size_t>(std::max(1, jobs));
  for (std::size_t t = 0; t < std::min(threads, std::max<std::size_t>(n, 1)); ++t) {
    pool.emplace_back(worker);
  }
  while (done.load() < n) {
    tick(done.load());
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  for (std::thread& t : pool) t.join();
  tick(n);
}

/// "batch [#######.....] 512/1000  51%  2.1 s, ETA 2.0 s" on stderr: redrawn in place on a
/// terminal, a line every 10 % otherwise.
class Progress {
 public:
  Progress(std::ostream& err, std::string what, std::size_t total)
      : err_(err), what_(std::move(what)), total_(total), tty_(isatty(STDERR_FILENO) == 1),
        t0_(Clock::now()) {}
  void operator()(std::size_t done) {
    const double frac = total_ == 0 ? 1.0 : static_cast<double>(done) / static_cast<double>(total_);
    const int decile = static_cast<int>(frac * 10);
    if (!tty_ && decile == last_decile_) return;
    last_decile_ = decile;
    const double el = Since(t0_);
    const double eta = done == 0 ? 0.0 : el * (1.0 - frac) / frac;
    constexpr int kWidth = 30;
    const int fill = static_cast<int>(frac * kWidth);
    char line[200];
    std::snprintf(line, sizeof line, "%s [%s%s] %zu/%zu %3.0f%%  %.1f s, ETA %.1f s",
                  what_.c_str(), std::string(static_cast<std::size_t>(fill), '#').c_str(),
                  std::string(static_cast<std::size_t>(kWidth - fill), '.').c_str(), done, total_,
                  100.0 * frac, el, eta);
    err_ << (tty_ ? "\r" : "") << line << (tty_ && done < total_ ? "" : "\n") << std::flush;
  }

 private:
  std::ostream& err_;
  std::string what_;
  std::size_t total_;
  bool tty_;
  Clock::time_point t0_;
  int last_decile_{-1};
};

struct CellRun {
  std::optional<config::Scenario> sc;
  std::string error;  // a config problem (load) or a runtime failure (run)
  sim::RunResult result;
  bool ran{false};
};

std::string CellName(const Grid& g, const Cell& c) {
  std::string s = "cell " + std::to_string(c.index) + " (";
  for (std::size_t j = 0; j < g.sweeps.size(); ++j) s += g.sweeps[j].key + "=" + c.values[j] + ", ";
  return s + "seed " + std::to_string(c.seed) + ", " + c.variant + ")";
}

Grid MakeGrid(const BatchArgs& a, const config::Scenario& base) {
  Grid g;
  std::set<std::string> keys;
  for (const std::string& spec : a.sweeps) {
    Sweep s = ParseSweep(spec);
    if (s.key == "scenario.random_seed" || s.key == "variants.initial") {
      throw BatchError("--sweep " + spec + ": " + s.key + " is set by --" +
                       (s.key == "variants.initial" ? "variants" : "seeds"));
    }
    if (!keys.insert(s.key).second) throw BatchError("--sweep " + spec + ": " + s.key + " is swept twice");
    g.sweeps.push_back(std::move(s));
  }
  if (a.seeds < 0) throw BatchError("--seeds " + std::to_string(a.seeds) + ": must be >= 1");
  if (a.seeds == 0) {
    g.seeds.push_back(base.scenario.random_seed);
  } else {
    for (int i = 1; i <= a.seeds; ++i) g.seeds.push_back(static_cast<std::uint64_t>(i));
  }
  if (a.variants.empty()) g.variants.emplace_back(controller::VariantName(base.variants.initial));
  for (const std::string& v : a.variants) {
    if (!controller::ParseVariant(v)) {
      throw BatchError("--variants " + v + ": must be one of " + controller::VariantNameList());
    }
    if (std::find(g.variants.begin(), g.variants.end(), v) != g.variants.end()) {
      throw BatchError("--variants " + v + ": listed twice");
    }
    g.variants.push_back(v);
  }
  return g;
}

}  // namespace

int RunBatch(const BatchArgs& a, std::ostream& err) {
  const auto t_start = Clock::now();
  Grid grid;
  Shard shard;
  std::optional<config::Scenario> base;
  std::optional<config::ParsedScenario> parsed;  // the file, read and parsed once for every cell
  try {
    parsed.emplace(config::ParseScenario(a.config));
    base = config::LoadScenarioReusingParse(*parsed, a.sets);
    grid = MakeGrid(a, *base);
    if (!a.shard.empty()) shard = ParseShard(a.shard);
  } catch (const ConfigError& e) {
    err << e.what();
    return 2;
  } catch (const BatchError& e) {
    err << "quadsmc batch: " << e.what() << '\n';
    return 2;
  }
  if (a.out.empty()) {
    err << "quadsmc batch: --out DIR is required\n";
    return 2;
  }
  const int jobs = a.jobs > 0 ? a.jobs
                              : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::size_t first = 0, last = 0;
  ShardRange(shard, grid.size(), &first, &last);
  const std::size_t n = last - first;
  std::vector<Cell> cells;
  for (std::size_t i = first; i < last; ++i) cells.push_back(CellAt(grid, i));
  std::vector<CellRun> runs(n);

  // 1. Every cell's config, checked before anything runs (the first one alone: a bad key then
  // fails once, not once per cell); the file is not read or parsed again per cell.
  auto load = [&](std::size_t i) {
    try {
      runs[i].sc = config::LoadScenarioReusingParse(*parsed, CellOverrides(grid, cells[i], a.sets));
      runs[i].sc->effective_yaml.clear();  // the hash is kept; the text is not needed
    } catch (const std::exception& e) {
      runs[i].error = e.what();
    }
  };
  const auto t_load = Clock::now();
  if (n > 0) load(0);
  if (n > 0 && runs[0].error.empty()) ParallelFor(n - 1, jobs, [&](std::size_t i) { load(i + 1); },
                                                  [](std::size_t) {});
  std::size_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (runs[i].error.empty()) continue;
    if (bad++ < 3) err << "quadsmc batch: " << CellName(grid, cells[i]) << ":\n" << runs[i].error;
  }
  if (bad > 0) {
    if (bad > 3) err << "quadsmc batch: ... and " << bad - 3 << " more cell(s) refused\n";
    err << "quadsmc batch: nothing run\n";
    return 2;
  }
  const double load_s = Since(t_load);

  // 2. The runs.
  const bool keep = a.keep_telemetry;
  try {
    sim::MakeDirs(a.out);
  } catch (const std::exception& e) {
    err << "quadsmc batch: " << e.what() << '\n';
    return 3;
  }
  std::vector<double> wall(n, 0.0);
  const auto t_run = Clock::now();
  Progress progress(err, "batch", n);
  err << "batch: " << n << " run(s) of " << grid.size() << " (shard " << shard.index << "/"
      << shard.count << "), " << jobs << " job(s)\n";
  ParallelFor(n, jobs, [&](std::size_t i) {
    CellRun& r = runs[i];
    const auto t0 = Clock::now();
    try {
      if (keep) {
        const std::string dir = CellDir(a.out, cells[i].index);
        sim::MakeDirs(dir);
        monitor::TelemetryWriter writer(dir + "/telemetry.csv");
        r.result = sim::RunInProcess(*r.sc, &writer);
        writer.Flush();
        sim::WriteSummary(dir + "/summary.json", *r.sc, r.result, sim::RunStats{});
      } else {
        r.result = sim::RunInProcess(*r.sc, nullptr);
      }
      r.ran = true;
    } catch (const std::exception& e) {
      r.error = e.what();
    }
    wall[i] = Since(t0);
  }, progress);
  const double run_s = Since(t_run);

  std::vector<ResultRow> rows;
  std::size_t passed = 0, errors = 0;
  for (std::size_t i = 0; i < n; ++i) {
    rows.push_back(RowOf(cells[i], runs[i].result, runs[i].ran, runs[i].error));
    if (!runs[i].ran) {
      ++errors;
      err << "quadsmc batch: " << CellName(grid, cells[i]) << ": " << runs[i].error << '\n';
    } else if (runs[i].result.verdict.pass) {
      ++passed;
    }
  }
  BatchInfo info;
  info.config = a.config;
  info.config_hash = base->config_hash;
  info.sets = a.sets;
  info.grid = grid;
  info.shard = shard;
  info.first = first;
  info.last = last;
  info.jobs = jobs;
  info.passed = passed;
  info.failed = n - passed - errors;
  info.errors = errors;
  info.load_s = load_s;
  info.run_s = run_s;
  info.total_s = Since(t_start);
  info.cell_wall_s = wall;
  try {
    WriteResults(a.out + "/results.csv", grid, rows);
    WriteBatchJson(a.out + "/batch.json", info);
  } catch (const std::exception& e) {
    err << "quadsmc batch: " << e.what() << '\n';
    return 3;
  }
  err << "batch: " << n << " run(s) in " << Num(run_s) << " s (" << Num(n / std::max(run_s, 1e-9))
      << " runs/s): " << passed << " pass, " << info.failed << " fail, " << errors << " error(s); "
      << a.out << "/results.csv\n";
  if (a.plot) {
    const int rc = PlotBatch(a.out, a.metric, err);
    if (rc != 0) return rc;
  }
  return errors > 0 ? 3 : 0;
}

}  // namespace quadsmc::batch
