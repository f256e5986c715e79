#pragma once
/// In-process runner: all component libraries in one process, in a fixed order per tick
///   guidance -> controller -> disturbance -> monitor (logs step k) -> plant (k -> k+1).
/// The DDS nodes run exactly the same Step calls in the same order, so a lockstep distributed run
/// reproduces this trace bit for bit.
#include <functional>
#include <string>

#include "quadsmc/app/scenario.hpp"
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

/// Writes DIR/summary.json (metrics, verdict, config hash, version).
void WriteSummary(const std::string& path, const Scenario& sc, const RunResult& r,
                  const std::string& run_kind);

/// Renders DIR/fig2.png ... DIR/fig5.png from DIR/telemetry.csv (python3-matplotlib).
/// Returns the figure paths; throws std::runtime_error naming the failure.
std::vector<std::string> RenderFigures(const std::string& out_dir);

/// Creates the directory (and parents); throws std::runtime_error.
void MakeDirs(const std::string& dir);

}  // namespace quadsmc::app
