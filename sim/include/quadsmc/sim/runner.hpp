#pragma once
/// In-process runner: all component libraries in one process, in a fixed order per tick
///   guidance -> controller -> disturbance -> monitor (logs step k) -> plant (k -> k+1).
/// The controller step runs the active variant and every hot standby on the same input and
/// applies the active one's command; a scheduled swap (variants.schedule) takes effect at step
/// t_s / h: the new variant is aligned to the command applied at the step before (bumpless
/// transfer, when enabled) and its command is the one applied at that step. Each telemetry row
/// carries the active variant's id.
/// The DDS nodes run exactly the same Step calls in the same order, so a lockstep distributed run
/// reproduces this trace bit for bit.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/monitor/monitor.hpp"

namespace quadsmc::app {

struct RunResult {
  monitor::MonitorState monitor;
  monitor::Verdict verdict;
  double wall_s{0};
};

/// Called now and then with (step, last step).
using ProgressFn = std::function<void(Tick, Tick)>;

/// Runs the scenario; writes every row to `writer` when it is not null.
RunResult RunInProcess(const Scenario& sc, monitor::TelemetryWriter* writer,
                       const ProgressFn& progress = {});

/// How a run was executed, for the summary.
struct RunStats {
  std::string kind{"in-process"};  // or "distributed"
  bool realtime{false};
  std::int64_t misses{-1};         // real-time: late inputs held from the last value (-1: n/a)
  double achieved_rate_hz{0};      // plant steps per wall second (0: n/a)
  /// Distributed runs: rows the monitor logged without the applied variant's Telemetry, and
  /// their steps as [first, last] ranges (-1: not recorded, as in-process).
  std::int64_t rows_without_telemetry{-1};
  std::vector<std::pair<Tick, Tick>> steps_without_telemetry;
};

/// Writes DIR/summary.json (metrics, verdict, config hash, version, run stats). Every
/// summary.json of the project is written by this function or by WriteCutShortSummary.
void WriteSummary(const std::string& path, const Scenario& sc, const RunResult& r,
                  const RunStats& stats);

/// Writes DIR/summary.json of a distributed run whose monitor never reached the last step:
/// cut short for `reason` after `rows_logged` complete rows of telemetry.csv; the verdict fails.
void WriteCutShortSummary(const std::string& path, const Scenario& sc, const std::string& reason,
                          long long rows_logged);

/// Prints the verdict, its failures and the output paths on stdout (sim, monitor, demo).
void PrintReport(const Scenario& sc, const RunResult& r, const RunStats& stats,
                 const std::string& out_dir, const std::vector<std::string>& figures);

/// Renders DIR/fig2.png ... DIR/fig5.png from DIR/telemetry.csv (python3-matplotlib).
/// Returns the figure paths; throws std::runtime_error naming the failure.
std::vector<std::string> RenderFigures(const std::string& out_dir);

/// Creates the directory (and parents); throws std::runtime_error.
void MakeDirs(const std::string& dir);

}  // namespace quadsmc::app
