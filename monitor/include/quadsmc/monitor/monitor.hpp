#pragma once
/// Monitor: consumes one telemetry row per controller step (in step order), keeps streaming
/// metrics of the sliding variables and the states, and computes the verdict from the criteria in
/// the config. Also the CSV trace writer (one row per step, SI units).
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "quadsmc/config.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::monitor {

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
  }
  [[nodiscard]] std::vector<FieldError> Validate() const;
};

/// Everything logged for one step k: plant state at t_k and what was computed from it.
struct TelemetryRow {
  double t{0};
  PlantState state;
  SlidingTelemetry surfaces;
  Command command;
  Wrench disturbance;  // at t_k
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
};

struct MonitorState {
  Metrics m;
  double sum_s2_sq{0};
  std::int64_t n_rms{0};
  double u1_prev{0};
  bool reached{false};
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
  MonitorParams params_;
};

/// CSV trace: header + one row per step; doubles in their shortest round-trip form, so equal files
/// mean equal doubles.
class TelemetryWriter {
 public:
  explicit TelemetryWriter(const std::string& path);  // throws std::runtime_error
  ~TelemetryWriter();
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;
  void Write(const TelemetryRow& row);
  void Flush();
  static const char* Header();

 private:
  std::FILE* f_{nullptr};
  std::string path_;
};

}  // namespace quadsmc::monitor
