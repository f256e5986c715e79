#pragma once
/// Monitor: consumes one telemetry row per controller step (in step order), keeps streaming
/// metrics of the sliding variables and the states, and computes the verdict from the criteria in
/// the config. Also the CSV trace writer (one row per step, SI units).
///
/// Controller swaps: each row carries the id of the controller variant that computed it
/// (controller/variants.hpp: 0 amsmc-ssosm ... 4 hover). A row whose variant differs from the
/// previous row's is the effective step of a swap; for each one the monitor measures the transfer
/// transient (`SwapTransient`) and the writer sets the `swap` column to 1.
#include <array>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "quadsmc/config.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::monitor {

/// Path criteria (laws with a reference position p*(t): orbit, lemniscate, waypoints, pursuit's
/// target). The cross-track error
/// is the signed lateral distance from p*(t), left of the path tangent (guidance::ErrorFrom).
/// Settling time: the first t after which |cross-track| stays <= settle_band for good.
/// The rms/max, the heading error x0 = psi - psi* and the control effort integrals are taken over
/// t >= after_s.
struct PathCriteria {
  bool enabled{false};                 // judge them (needs a law with a reference position)
  double after_s{5.0};                 // [s]
  double cross_track_rms_bound{0.1};   // [m]
  double cross_track_max_bound{0.3};   // [m]
  double settle_band{0.1};             // [m]
  double max_settling_time_s{5.0};     // [s]
  double heading_error_rms_bound{0.05};  // rms x0 [rad]
  double effort_u1_bound{1e3};         // integral of u1^2 dt over t >= after_s [m^2/s^3]
  template <class A>
  void Visit(A& a) {
    a("enabled", enabled);
    a("after_s", after_s);
    a("cross_track_rms_bound", cross_track_rms_bound);
    a("cross_track_max_bound", cross_track_max_bound);
    a("settle_band", settle_band);
    a("max_settling_time_s", max_settling_time_s);
    a("heading_error_rms_bound", heading_error_rms_bound);
    a("effort_u1_bound", effort_u1_bound);
  }
};

/// Capture criterion (pursuit: the reference point is the target): the range |p - p_T| must reach
/// `radius` by `max_time_s`. Capture time = the first t with range <= radius.
struct CaptureCriteria {
  bool enabled{false};
  double radius{0.5};       // [m], > 0
  double max_time_s{20.0};  // [s], >= 0
  template <class A>
  void Visit(A& a) {
    a("enabled", enabled);
    a("radius", radius);
    a("max_time_s", max_time_s);
  }
};

/// Convergence criteria of the verdict.
struct MonitorParams {
  double reach_threshold{1e-3};      // |s2| at or below this counts as reached [m/s]
  double max_reaching_time_s{0.5};   // s2 must reach by then [s]
  double s2_bound_after_reach{1e-2}; // max |s2| after reaching [m/s]
  double states_after_s{0.5};        // the state bounds hold for t >= this [s]
  double x0_bound{0.1};              // [rad]
  double x1_bound{1e-3};             // [m/s]
  double x2_bound{1e-2};             // [m/s]
  double rms_after_s{5.0};           // rms of s2 over t > this [s]
  double rms_s2_bound{1e-3};         // [m/s]
  double u1_transient_s{0.5};        // continuity of u1 is checked for t >= this [s]
  double max_du1{0.5};               // max |u1_k - u1_{k-1}| [m/s^2]
  PathCriteria path;
  CaptureCriteria capture;
  template <class A>
  void Visit(A& a) {
    a("reach_threshold", reach_threshold);
    a("max_reaching_time_s", max_reaching_time_s);
    a("s2_bound_after_reach", s2_bound_after_reach);
    a("states_after_s", states_after_s);
    a("x0_bound", x0_bound);
    a("x1_bound", x1_bound);
    a("x2_bound", x2_bound);
    a("rms_after_s", rms_after_s);
    a("rms_s2_bound", rms_s2_bound);
    a("u1_transient_s", u1_transient_s);
    a("max_du1", max_du1);
    a("path", path);
    a("capture", capture);
  }
  [[nodiscard]] std::vector<FieldError> Validate() const;
};

/// The vehicle against the reference path at one step (filled by the drivers from the guidance;
/// valid only for laws with a reference position).
struct PathSample {
  bool valid{false};
  double x_ref{0}, y_ref{0};  // p*(t) [m]
  double cross_track{0};      // signed, left of the tangent [m]
  double along_track{0};      // ahead of p*(t) [m]
  bool straight{false};       // on a straight leg of a waypoint path
};

/// The run-time feasibility of the step's reference (guidance::Guidance::CheckReference, filled
/// by the drivers, which compute the same reference as the guidance): rule nullptr = flyable.
struct ReferenceFlag {
  const char* rule{nullptr};  // a static string naming the rule and the key
  double value{0}, limit{0};
};

/// Everything logged for one step k: plant state at t_k and what was computed from it.
struct TelemetryRow {
  double t{0};
  PlantState state;
  SlidingTelemetry surfaces;
  Command command;
  Wrench disturbance;  // at t_k
  std::int32_t variant{0};  // id of the controller variant that computed `command` (0: the paper's)
  /// The controller's Telemetry of this step never arrived (distributed runs: its host was lost;
  /// monitor/assembler.hpp): `surfaces` is NaN and unknown, `command` is the one the plant
  /// applied. The judge skips the unknown values; the writer writes them as nan.
  bool telemetry_missing{false};
  PathSample path;  // not from the controller; the writer adds its columns when valid
  ReferenceFlag flyable;  // not written to telemetry.csv (summary and verdict only)
};

/// Steps before a swap over which the ordinary step-to-step |du1| is taken.
constexpr int kSwapHistorySteps = 100;
constexpr double kSwapPeakWindowS = 1.0;  // peak |s2| is taken over [t_swap, t_swap + this]
constexpr double kSwapSettleHoldS = 0.1;  // re-settled: |s2| <= reach_threshold for this long

/// The transient of one controller swap (effective at row `step`).
struct SwapTransient {
  std::int64_t step{0};
  double t{0};                    // [s]
  std::int32_t from{0}, to{0};    // variant ids
  double du1_at_swap{0};          // |u1_k - u1_{k-1}| at the swap step [m/s^2] (NaN: a
                                  // neighbouring row had no telemetry, unknown)
  double max_du1_before{0};       // largest |u1_j - u1_{j-1}| over the kSwapHistorySteps before
  double ratio{0};                // du1_at_swap / max_du1_before (+inf if only the latter is 0)
  double max_du1_after{0};        // largest |du1| over the swap step and the kSwapHistorySteps after
  double peak_abs_s2_after{0};    // max |s2| over [t, t + kSwapPeakWindowS] [m/s]
  double resettle_time_s{-1};     // from t until |s2| <= reach_threshold holds for
                                  // kSwapSettleHoldS (0: it never left), -1: not (yet) re-settled
  double settle_candidate_t{-1};  // tracking: start of the current run of |s2| <= threshold
};

/// Streaming metrics (the summary's "metrics").
struct Metrics {
  std::int64_t steps{0};
  double t_end{0};
  double s2_0{0}, u1_0{0}, s2dot_1{0};
  double x0_at_states_after{0};
  double max_abs_x0_after{0}, max_abs_x1_after{0}, max_abs_x2_after{0};
  double reaching_time_s{-1};      // first t with |s2| <= threshold (-1: never)
  double max_abs_s2_after_reach{0};
  double rms_s2_after{0};
  double max_du1_after_transient{0};
  double max_abs_u1{0};
  double terminal_time_s{-1};       // first t in the terminal phase (-1: never)
  double x_end{0}, y_end{0}, z_end{0}, psi_end{0}, theta_end{0};
  double z_min{0}, z_max{0};
  double max_abs_x2{0};
  bool all_finite{true};
  std::int64_t first_nonfinite_step{-1};
  std::int64_t rows_without_telemetry{0};  // rows with telemetry_missing (skipped by the judge)
  std::vector<SwapTransient> swaps;  // in step order (grows only at a swap)
  // Path metrics (PathCriteria; only when rows carry a valid PathSample).
  bool has_path{false};
  double cross_track_rms_after{0};  // [m]
  double cross_track_max_after{0};  // [m]
  double settling_time_s{-1};       // -1: never settled (or no path)
  double heading_error_rms_after{0};  // rms x0 [rad]
  double effort_u1_after{0};        // integral u1^2 dt over t >= after_s
  double effort_u0_after{0};        // integral u0^2 dt over t >= after_s [rad^2/s]
  double effort_u1_total{0};        // over the whole run
  double capture_time_s{-1};        // first t with range <= capture.radius (-1: never)
  double min_range{0};              // min |p - p*| over the run [m]
  double range_end{0};              // |p - p*| at the end [m]
  double cross_track_rms_straight{0};  // over the straight legs (waypoints), t >= after_s [m]
  // Run-time feasibility of the reference (ReferenceFlag): the steps flagged and the first.
  std::int64_t infeasible_steps{0};
  std::int64_t first_infeasible_step{-1};
  double first_infeasible_t{0};
  std::string first_infeasible_rule;
  double first_infeasible_value{0}, first_infeasible_limit{0};
};

/// "reference not flyable from step K (t = T s): RULE L (got V); N step(s) flagged" (empty when
/// no step was flagged): the verdict's failure and the drivers' one stderr line.
[[nodiscard]] std::string InfeasibleLine(const Metrics& m);

struct MonitorState {
  Metrics m;
  double sum_s2_sq{0};
  std::int64_t n_rms{0};
  double u1_prev{0};
  bool u1_prev_known{false};  // false before the first row and after a row without telemetry
  bool reached{false};
  std::int32_t variant_prev{0};
  std::array<double, kSwapHistorySteps> du1_history{};  // ring of the last |du1| values
  int du1_count{0};
  int du1_head{0};
  std::size_t first_open_swap{0};  // swaps before this one are fully measured
  double sum_ct_sq{0};
  double sum_x0_sq{0};
  std::int64_t n_path{0};
  double sum_ct_straight_sq{0};
  std::int64_t n_straight{0};
  double last_outside_band_t{-1};  // last t with |cross-track| > settle_band
};

struct Verdict {
  bool pass{false};
  std::vector<std::string> failures;  // one human-readable line per failed criterion
};

class Monitor {
 public:
  explicit Monitor(MonitorParams params);  // throws ConfigError
  void Step(const TelemetryRow& row, MonitorState* state) const;
  [[nodiscard]] Verdict Judge(const MonitorState& state) const;

 private:
  void StepSwaps(const TelemetryRow& row, MonitorState* state) const;
  void StepPath(const TelemetryRow& row, MonitorState* state) const;
  void JudgePath(const Metrics& m, std::vector<std::string>* failures) const;
  MonitorParams params_;
};

/// CSV trace: header + one row per step; doubles in their shortest round-trip form, so equal files
/// mean equal doubles.
class TelemetryWriter {
 public:
  /// The header is written with the first row: a row with a valid PathSample adds the columns
  /// x_ref, y_ref, cross_track, along_track (path laws only; the paper's file is unchanged).
  explicit TelemetryWriter(const std::string& path);  // throws std::runtime_error
  ~TelemetryWriter();
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;
  /// Appends one row; the `swap` column is 1 when row.variant differs from the previous row's.
  /// A row without telemetry (row.telemetry_missing) has nan in every Telemetry column, the
  /// terminal and phase columns included; complete rows never change format.
  void Write(const TelemetryRow& row);
  void Flush();
  /// Hands every row to the kernel as it is written (one write(2) per whole row), so a process
  /// killed with SIGKILL leaves a file of complete rows (the monitor node does this).
  void set_flush_every_row(bool on) { flush_every_row_ = on; }
  static const char* Header();
  static const char* PathHeader();  // the extra columns, with their leading comma

 private:
  std::FILE* f_{nullptr};
  std::string path_;
  bool flush_every_row_{false};
  std::int32_t variant_prev_{0};
  bool has_prev_{false};
  bool header_written_{false};
  bool path_columns_{false};
  void WriteHeader(bool path_columns);
};

}  // namespace quadsmc::monitor
