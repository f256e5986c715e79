#pragma once
/// In-process runner: all component libraries in one process, in a fixed order per tick
///   guidance -> controller -> disturbance -> monitor (logs step k) -> plant (k -> k+1).
/// The controller step runs the active variant and every hot standby on the same input and
/// applies the active one's command (without an observer, a standby that is neither initial nor
/// scheduled is skipped: nothing fails over in process, so it is never applied); a scheduled swap (variants.schedule) takes effect at step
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
#include "quadsmc/controller/amsmc.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/monitor/monitor.hpp"
#include "quadsmc/monitor/shadow.hpp"
#include "quadsmc/sim/uncertainty.hpp"

namespace quadsmc::sim {

struct RunResult {
  monitor::MonitorState monitor;
  monitor::Verdict verdict;
  double wall_s{0};
};

/// Called now and then with (step, last step).
using ProgressFn = std::function<void(Tick, Tick)>;

/// Sees, step by step, every sample a lockstep distributed run of the scenario puts on its data
/// topics, with the values the nodes would encode (what `quadsmc sim` records into run.mcap).
/// Per step k: PlantState(k) (with the active variant and the command applied at k-1),
/// Reference(k), the output of every hot variant (its Telemetry(k) and Command(k); a standby's
/// is its take-over offer, as its controller process publishes it), Disturbance(k).
class SampleObserver {
 public:
  virtual ~SampleObserver() = default;
  virtual void PlantStateOut(Tick k, const PlantState& ps, std::int32_t active,
                             const AppliedCommand& applied_prev) = 0;
  virtual void ReferenceOut(Tick k, const Reference& ref) = 0;
  virtual void ControllerOut(Tick k, std::int32_t variant, const controller::AmsmcOutput& out) = 0;
  virtual void DisturbanceOut(Tick k, const DisturbanceSample& d) = 0;
};

/// A vehicle of a fleet (sim/fleet.hpp): what its run records for the fleet, and its leader's
/// flight when it follows one (guidance.law follow).
struct FleetLink {
  std::vector<double>* position{nullptr};  // out: x, y, z of every step (the separation)
  // out (when it is a leader): its commanded motion, the reference's vx, vy, ax, ay of every step
  std::vector<double>* velocity{nullptr};
  const std::vector<double>* leader_position{nullptr};  // in: the leader's x, y, z of every step
  const std::vector<double>* leader_velocity{nullptr};  // in: its reference's vx, vy, ax, ay
};

/// Runs the scenario; writes every row to `writer` when it is not null, shows every sample
/// to `observer` and writes the shadow comparison of every step to `shadow` when they are not
/// null, and records and reads a fleet's tracks with `link`; the run itself is the same either
/// way (but a follower, guidance.law follow, runs only with its leader's tracks).
RunResult RunInProcess(const config::Scenario& sc, monitor::TelemetryWriter* writer,
                       const ProgressFn& progress = {}, SampleObserver* observer = nullptr,
                       monitor::ShadowWriter* shadow = nullptr, const FleetLink* link = nullptr);

/// What a controller restarted mid-run needs to continue as if it had never died
/// (docs/faults.md, re-sync by replay): its variant's state at the start of step k and the
/// sensor it measures with.
struct Replayed {
  controller::HotState hot;
  Sensor sensor;
};

/// Replays steps 0 .. k-1 of a lockstep run of `sc` in process, with `kind` stepped hot as its
/// controller process steps it, and returns its state at the start of step k. When the live run
/// had no failover before k, this is bit for bit the state of a process that ran since step 0
/// (a lockstep run is the in-process run); after a failover it is the state of the run without
/// it. A variant that is not in the scenario's lineup (started during the run, `quadsmc start`)
/// replays as a hot standby from step 0. Throws std::invalid_argument for k outside 1 .. last.
/// `swaps`: (effective step, variant id) of the swaps that took effect in the live run (planned,
/// requested, failovers; those at or after k are ignored): the replay applies them, so after a
/// live swap or a failover the state is still that of the run as it happened.
Replayed ReplayStandby(const config::Scenario& sc, controller::VariantKind kind, Tick k,
                       const std::vector<std::pair<Tick, std::int32_t>>& swaps = {});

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
  /// Distributed runs: what the monitor saw happen live besides the scenario's events, as event
  /// actions at their steps: "start pid" at the first step a variant outside the lineup
  /// answered, "stop hover" at the step after the last one a stopped variant answered, the live
  /// parameter changes (`quadsmc param set`) "set KEY=VALUE" in the order the plant accepted
  /// them; summary.json lists them among the events (and in events_as_run).
  std::vector<std::pair<Tick, std::string>> live_events;
};

/// The numeric metrics of summary.json's "metrics" object (all_finite aside), by name, in a fixed
/// order; and the path metrics it adds for path laws (all of them here, also for other laws).
std::vector<std::pair<std::string, double>> SummaryMetrics(const monitor::Metrics& m);
std::vector<std::pair<std::string, double>> PathMetrics(const monitor::Metrics& m);

/// Writes DIR/summary.json (metrics, verdict, config hash, version, run stats). Every
/// summary.json of the project is written by this function or by WriteCutShortSummary.
void WriteSummary(const std::string& path, const config::Scenario& sc, const RunResult& r,
                  const RunStats& stats);

/// Writes DIR/summary.json of a distributed run whose monitor never reached the last step:
/// cut short for `reason` after `rows_logged` complete rows of telemetry.csv; the verdict fails.
void WriteCutShortSummary(const std::string& path, const config::Scenario& sc, const std::string& reason,
                          long long rows_logged);

/// Prints the verdict, its failures and the output paths on stdout (sim, monitor, demo).
void PrintReport(const config::Scenario& sc, const RunResult& r, const RunStats& stats,
                 const std::string& out_dir, const std::vector<std::string>& figures);

/// Renders DIR/fig2.png ... DIR/fig5.png from DIR/telemetry.csv (python3-matplotlib).
/// Returns the figure paths; throws std::runtime_error naming the failure.
std::vector<std::string> RenderFigures(const std::string& out_dir);

/// `quadsmc sim --events-from SUMMARY`: a run's events as run (summary.json "events_as_run", else
/// "events") as one `events=[...]` override (docs/control-room.md). Throws ConfigError naming
/// the file and the entry.
std::string EventsOverrideOf(const std::string& summary_json);

/// Creates the directory (and parents); throws std::runtime_error.
void MakeDirs(const std::string& dir);

}  // namespace quadsmc::sim
