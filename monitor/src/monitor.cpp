#include "quadsmc/monitor/monitor.hpp"

#include <algorithm>
#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace quadsmc::monitor {

std::vector<FieldError> MonitorParams::Validate() const {
  std::vector<FieldError> e;
  Require(&e, reach_threshold > 0, "reach_threshold", "> 0", reach_threshold);
  Require(&e, max_reaching_time_s > 0, "max_reaching_time_s", "> 0", max_reaching_time_s);
  Require(&e, s2_bound_after_reach > 0, "s2_bound_after_reach", "> 0", s2_bound_after_reach);
  Require(&e, states_after_s >= 0, "states_after_s", ">= 0", states_after_s);
  Require(&e, x0_bound > 0, "x0_bound", "> 0", x0_bound);
  Require(&e, x1_bound > 0, "x1_bound", "> 0", x1_bound);
  Require(&e, x2_bound > 0, "x2_bound", "> 0", x2_bound);
  Require(&e, rms_after_s >= 0, "rms_after_s", ">= 0", rms_after_s);
  Require(&e, rms_s2_bound > 0, "rms_s2_bound", "> 0", rms_s2_bound);
  Require(&e, u1_transient_s >= 0, "u1_transient_s", ">= 0", u1_transient_s);
  Require(&e, max_du1 > 0, "max_du1", "> 0", max_du1);
  Require(&e, path.after_s >= 0, "path.after_s", ">= 0", path.after_s);
  Require(&e, path.cross_track_rms_bound > 0, "path.cross_track_rms_bound", "> 0 [m]",
          path.cross_track_rms_bound);
  Require(&e, path.cross_track_max_bound > 0, "path.cross_track_max_bound", "> 0 [m]",
          path.cross_track_max_bound);
  Require(&e, path.settle_band > 0, "path.settle_band", "> 0 [m]", path.settle_band);
  Require(&e, path.max_settling_time_s >= 0, "path.max_settling_time_s", ">= 0 [s]",
          path.max_settling_time_s);
  Require(&e, path.heading_error_rms_bound > 0, "path.heading_error_rms_bound", "> 0 [rad]",
          path.heading_error_rms_bound);
  Require(&e, path.effort_u1_bound > 0, "path.effort_u1_bound", "> 0", path.effort_u1_bound);
  Require(&e, capture.radius > 0, "capture.radius", "> 0 [m]", capture.radius);
  Require(&e, capture.max_time_s >= 0, "capture.max_time_s", ">= 0 [s]", capture.max_time_s);
  return e;
}

Monitor::Monitor(MonitorParams params) : params_(params) {
  ThrowIfAny(params_.Validate(), "monitor");
}

void Monitor::Step(const TelemetryRow& row, MonitorState* st) const {
  Metrics& m = st->m;
  const SlidingTelemetry& s = row.surfaces;
  const PlantState& p = row.state;
  const double t = row.t;
  // A row without telemetry: only the plant's values are known; every criterion on the sliding
  // variables skips it, and the next row's |du1| (a difference over the gap) is not taken.
  const bool known = !row.telemetry_missing;
  bool finite = true;
  if (known) {
    const double vals[] = {p.x, p.y, p.z, p.vx, p.vy, p.vz, p.theta, p.psi, s.x0, s.x1,
                           s.x2, s.s2, s.u1, row.command.tau1, row.command.tau3};
    for (double v : vals) finite = finite && std::isfinite(v);
  } else {
    const double vals[] = {p.x, p.y, p.z, p.vx, p.vy, p.vz, p.theta, p.psi};
    for (double v : vals) finite = finite && std::isfinite(v);
  }
  if (!finite && m.all_finite) {
    m.all_finite = false;
    m.first_nonfinite_step = p.tick;
  }
  if (m.steps == 0) {
    m.z_min = p.z;
    m.z_max = p.z;
  }
  const std::int64_t with_telemetry = m.steps - m.rows_without_telemetry;  // rows before this
  if (known && with_telemetry == 0) {
    m.s2_0 = s.s2;
    m.u1_0 = s.u1;
  } else if (known) {
    if (with_telemetry == 1) m.s2dot_1 = s.s2dot;
    if (t >= params_.u1_transient_s && st->u1_prev_known) {
      m.max_du1_after_transient = std::max(m.max_du1_after_transient, std::fabs(s.u1 - st->u1_prev));
    }
  }
  StepSwaps(row, st);
  st->u1_prev = s.u1;
  st->u1_prev_known = known;
  m.z_min = std::min(m.z_min, p.z);
  m.z_max = std::max(m.z_max, p.z);
  if (known) {
    m.max_abs_u1 = std::max(m.max_abs_u1, std::fabs(s.u1));
    m.max_abs_x2 = std::max(m.max_abs_x2, std::fabs(s.x2));
    if (t <= params_.states_after_s) m.x0_at_states_after = s.x0;
    if (t >= params_.states_after_s) {
      m.max_abs_x0_after = std::max(m.max_abs_x0_after, std::fabs(s.x0));
      m.max_abs_x1_after = std::max(m.max_abs_x1_after, std::fabs(s.x1));
      m.max_abs_x2_after = std::max(m.max_abs_x2_after, std::fabs(s.x2));
    }
    if (!st->reached && std::fabs(s.s2) <= params_.reach_threshold) {
      st->reached = true;
      m.reaching_time_s = t;
    }
    if (st->reached) m.max_abs_s2_after_reach = std::max(m.max_abs_s2_after_reach, std::fabs(s.s2));
    if (t > params_.rms_after_s) {
      st->sum_s2_sq += s.s2 * s.s2;
      ++st->n_rms;
      m.rms_s2_after = std::sqrt(st->sum_s2_sq / static_cast<double>(st->n_rms));
    }
    if (s.phase == Phase::kTerminal && m.terminal_time_s < 0) m.terminal_time_s = t;
  } else {
    ++m.rows_without_telemetry;
  }
  if (row.path.valid) StepPath(row, st);
  if (row.flyable.rule != nullptr) {
    if (m.infeasible_steps++ == 0) {
      m.first_infeasible_step = p.tick;
      m.first_infeasible_t = t;
      m.first_infeasible_rule = row.flyable.rule;
      m.first_infeasible_value = row.flyable.value;
      m.first_infeasible_limit = row.flyable.limit;
    }
  }
  m.x_end = p.x;
  m.y_end = p.y;
  m.z_end = p.z;
  m.psi_end = p.psi;
  m.theta_end = p.theta;
  m.t_end = t;
  ++m.steps;
}

void Monitor::StepPath(const TelemetryRow& row, MonitorState* st) const {
  Metrics& m = st->m;
  const PathCriteria& c = params_.path;
  const double t = row.t;
  const double ct = std::fabs(row.path.cross_track);
  const double range = std::hypot(row.path.cross_track, row.path.along_track);
  m.min_range = m.has_path ? std::min(m.min_range, range) : range;
  m.range_end = range;
  if (m.capture_time_s < 0 && range <= params_.capture.radius) m.capture_time_s = t;
  if (!m.has_path) m.settling_time_s = t;  // inside the band from the start, until it leaves
  m.has_path = true;
  if (ct > c.settle_band || !std::isfinite(ct)) {
    st->last_outside_band_t = t;
    m.settling_time_s = -1.0;
  } else if (m.settling_time_s < 0) {
    m.settling_time_s = t;  // the start of the current stretch inside the band
  }
  const bool known = !row.telemetry_missing;
  // Rectangle rule with the step h = t_k - t_{k-1} (u1 is held over each step).
  if (m.steps > 0 && known) {
    const double h = t - m.t_end;
    m.effort_u1_total += h * row.surfaces.u1 * row.surfaces.u1;
  }
  if (t < c.after_s) return;
  ++st->n_path;
  st->sum_ct_sq += ct * ct;
  m.cross_track_rms_after = std::sqrt(st->sum_ct_sq / static_cast<double>(st->n_path));
  m.cross_track_max_after = std::max(m.cross_track_max_after, ct);
  if (row.path.straight) {
    ++st->n_straight;
    st->sum_ct_straight_sq += ct * ct;
    m.cross_track_rms_straight =
        std::sqrt(st->sum_ct_straight_sq / static_cast<double>(st->n_straight));
  }
  if (known) {
    st->sum_x0_sq += row.surfaces.x0 * row.surfaces.x0;
    m.heading_error_rms_after = std::sqrt(st->sum_x0_sq / static_cast<double>(st->n_path));
    if (m.steps > 0 && m.t_end >= c.after_s) {  // steps inside [after_s, t]
      const double h = t - m.t_end;
      m.effort_u1_after += h * row.surfaces.u1 * row.surfaces.u1;
      m.effort_u0_after += h * row.surfaces.u0 * row.surfaces.u0;
    }
  }
}

void Monitor::StepSwaps(const TelemetryRow& row, MonitorState* st) const {
  Metrics& m = st->m;
  const double t = row.t;
  const bool known = !row.telemetry_missing;
  const double abs_s2 = std::fabs(row.surfaces.s2);
  // |du1| is unknown (NaN) on a row without telemetry and on the row after one.
  const bool du1_known = known && (m.steps == 0 || st->u1_prev_known);
  const double du1 = !du1_known ? std::numeric_limits<double>::quiet_NaN()
                     : m.steps > 0 ? std::fabs(row.surfaces.u1 - st->u1_prev) : 0.0;
  if (m.steps > 0 && row.variant != st->variant_prev) {
    SwapTransient w;
    w.step = row.state.tick;
    w.t = t;
    w.from = st->variant_prev;
    w.to = row.variant;
    w.du1_at_swap = du1;
    for (int i = 0; i < st->du1_count; ++i) {
      w.max_du1_before = std::max(w.max_du1_before, st->du1_history[i]);
    }
    if (!du1_known) {
      w.ratio = std::numeric_limits<double>::quiet_NaN();
    } else if (w.max_du1_before > 0.0) {
      w.ratio = du1 / w.max_du1_before;
    } else {
      w.ratio = du1 > 0.0 ? std::numeric_limits<double>::infinity() : 0.0;
    }
    m.swaps.push_back(w);
  }
  st->variant_prev = row.variant;
  if (m.steps > 0 && du1_known) {  // the history holds the known |du1| of the steps before
    st->du1_history[st->du1_head] = du1;
    st->du1_head = (st->du1_head + 1) % kSwapHistorySteps;
    st->du1_count = std::min(st->du1_count + 1, kSwapHistorySteps);
  }
  // Transients still being measured (a later swap does not end an earlier one's window).
  constexpr double kEps = 1e-9;
  bool all_done_so_far = true;
  for (std::size_t i = st->first_open_swap; i < m.swaps.size(); ++i) {
    SwapTransient& w = m.swaps[i];
    const bool in_du1_window = row.state.tick - w.step <= kSwapHistorySteps;
    if (in_du1_window && du1_known) w.max_du1_after = std::max(w.max_du1_after, du1);
    const bool in_peak_window = t <= w.t + kSwapPeakWindowS + kEps;
    if (in_peak_window && known) w.peak_abs_s2_after = std::max(w.peak_abs_s2_after, abs_s2);
    if (w.resettle_time_s < 0 && known) {  // a row without telemetry neither holds nor breaks
      if (abs_s2 <= params_.reach_threshold) {
        if (w.settle_candidate_t < 0) w.settle_candidate_t = t;
        if (t - w.settle_candidate_t >= kSwapSettleHoldS - kEps) {
          w.resettle_time_s = w.settle_candidate_t - w.t;
        }
      } else {
        w.settle_candidate_t = -1;
      }
    }
    const bool done = !in_peak_window && !in_du1_window && w.resettle_time_s >= 0;
    if (done && all_done_so_far) st->first_open_swap = i + 1;
    all_done_so_far = all_done_so_far && done;
  }
}

void Monitor::JudgePath(const Metrics& m, std::vector<std::string>* failures) const {
  const PathCriteria& c = params_.path;
  auto check = [failures](bool ok, const std::string& what) {
    if (!ok) failures->push_back(what);
  };
  if (!m.has_path) {
    failures->push_back("monitor.path.enabled but the guidance law has no reference position");
    return;
  }
  const std::string after = " for t >= " + Num(c.after_s) + " s";
  check(m.cross_track_rms_after <= c.cross_track_rms_bound,
        "cross-track rms" + after + " is " + Num(m.cross_track_rms_after) + " m > " +
            Num(c.cross_track_rms_bound));
  check(m.cross_track_max_after <= c.cross_track_max_bound,
        "max |cross-track|" + after + " is " + Num(m.cross_track_max_after) + " m > " +
            Num(c.cross_track_max_bound));
  check(m.settling_time_s >= 0 && m.settling_time_s <= c.max_settling_time_s,
        "cross-track settling time (band " + Num(c.settle_band) + " m) " +
            (m.settling_time_s < 0 ? std::string("never") : Num(m.settling_time_s) + " s") +
            " (limit " + Num(c.max_settling_time_s) + " s)");
  check(m.heading_error_rms_after <= c.heading_error_rms_bound,
        "heading error rms" + after + " is " + Num(m.heading_error_rms_after) + " rad > " +
            Num(c.heading_error_rms_bound));
  check(m.effort_u1_after <= c.effort_u1_bound,
        "control effort integral u1^2 dt" + after + " is " + Num(m.effort_u1_after) + " > " +
            Num(c.effort_u1_bound));
}

std::string InfeasibleLine(const Metrics& m) {
  if (m.infeasible_steps == 0) return {};
  return "reference not flyable from step " + std::to_string(m.first_infeasible_step) +
         " (t = " + Num(m.first_infeasible_t) + " s): " + m.first_infeasible_rule + " " +
         Num(m.first_infeasible_limit) + " (got " + Num(m.first_infeasible_value) + "); " +
         std::to_string(m.infeasible_steps) + " step(s) flagged";
}

Verdict Monitor::Judge(const MonitorState& st) const {
  const Metrics& m = st.m;
  const MonitorParams& c = params_;
  Verdict v;
  auto check = [&v](bool ok, const std::string& what) {
    if (!ok) v.failures.push_back(what);
  };
  check(m.steps > 0, "no telemetry received");
  if (m.infeasible_steps > 0) v.failures.push_back(InfeasibleLine(m));
  check(m.all_finite, "non-finite value at step " + std::to_string(m.first_nonfinite_step));
  check(m.reaching_time_s >= 0 && m.reaching_time_s <= c.max_reaching_time_s,
        "s2 reaching time " + Num(m.reaching_time_s) + " s (limit " + Num(c.max_reaching_time_s) +
            " s, threshold " + Num(c.reach_threshold) + ")");
  check(m.max_abs_s2_after_reach <= c.s2_bound_after_reach,
        "max |s2| after reaching " + Num(m.max_abs_s2_after_reach) + " > " +
            Num(c.s2_bound_after_reach));
  check(m.max_abs_x0_after <= c.x0_bound,
        "max |x0| for t >= " + Num(c.states_after_s) + " s is " + Num(m.max_abs_x0_after) +
            " > " + Num(c.x0_bound));
  check(m.max_abs_x1_after <= c.x1_bound,
        "max |x1| for t >= " + Num(c.states_after_s) + " s is " + Num(m.max_abs_x1_after) +
            " > " + Num(c.x1_bound));
  check(m.max_abs_x2_after <= c.x2_bound,
        "max |x2| for t >= " + Num(c.states_after_s) + " s is " + Num(m.max_abs_x2_after) +
            " > " + Num(c.x2_bound));
  check(m.rms_s2_after <= c.rms_s2_bound, "rms s2 for t > " + Num(c.rms_after_s) + " s is " +
                                              Num(m.rms_s2_after) + " > " + Num(c.rms_s2_bound));
  check(m.max_du1_after_transient <= c.max_du1,
        "u1 discontinuity: max |du1| per step " + Num(m.max_du1_after_transient) + " > " +
            Num(c.max_du1));
  if (c.path.enabled) JudgePath(m, &v.failures);
  if (c.capture.enabled) {
    if (!m.has_path) {
      v.failures.push_back("monitor.capture.enabled but the guidance law has no target");
    } else {
      check(m.capture_time_s >= 0 && m.capture_time_s <= c.capture.max_time_s,
            "capture (range <= " + Num(c.capture.radius) + " m) " +
                (m.capture_time_s < 0 ? std::string("never, min range ") + Num(m.min_range) + " m"
                                      : "at t = " + Num(m.capture_time_s) + " s") +
                " (limit " + Num(c.capture.max_time_s) + " s)");
    }
  }
  v.pass = v.failures.empty();
  return v;
}

// ---------------------------------------------------------------------------------------------

const char* TelemetryWriter::Header() {
  return "step,t,x,y,z,vx,vy,vz,theta,theta_rate,psi,psi_rate,x0,x1,x2,z1,s1,s2,s2dot,alpha1,"
         "u0,u1,u1_bar,u1_tilde,nu,sigma_max,delta1_hat,delta2_hat,d2,yaw_rate_cmd,tau1,tau3,"
         "tau4,tau_d1,tau_d3,tau_d4,wind_x,wind_y,wind_z,terminal,phase,variant,swap";
}

const char* TelemetryWriter::PathHeader() { return ",x_ref,y_ref,cross_track,along_track"; }

TelemetryWriter::TelemetryWriter(const std::string& path) : path_(path) {
  f_ = std::fopen(path.c_str(), "w");
  if (f_ == nullptr) {
    throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  }
}

void TelemetryWriter::WriteHeader(bool path_columns) {
  header_written_ = true;
  path_columns_ = path_columns;
  if (std::fprintf(f_, "%s%s\n", Header(), path_columns ? PathHeader() : "") < 0) {
    throw std::runtime_error("write failed: " + path_);
  }
}

TelemetryWriter::~TelemetryWriter() {
  if (f_ != nullptr) {
    if (!header_written_) std::fprintf(f_, "%s\n", Header());  // a file without rows
    std::fclose(f_);
  }
}

void TelemetryWriter::Write(const TelemetryRow& r) {
  if (!header_written_) WriteHeader(r.path.valid);
  const PlantState& p = r.state;
  const SlidingTelemetry& s = r.surfaces;
  const Command& c = r.command;
  const Wrench& w = r.disturbance;
  const double v[] = {r.t,        p.x,          p.y,          p.z,        p.vx,        p.vy,
                      p.vz,       p.theta,      p.theta_rate, p.psi,      p.psi_rate,  s.x0,
                      s.x1,       s.x2,         s.z1,         s.s1,       s.s2,        s.s2dot,
                      s.alpha1,   s.u0,         s.u1,         s.u1_bar,   s.u1_tilde,  s.nu,
                      s.sigma_max, s.delta1_hat, s.delta2_hat, s.d2,      c.yaw_rate,  c.tau1,
                      c.tau3,     c.tau4,       w.tau_d1,     w.tau_d3,   w.tau_d4,    w.fx,
                      w.fy,       w.fz};
  // Shortest representation that reads back to the same double (std::to_chars): equal files
  // mean bit-equal values, and it is several times faster than printf("%.17g").
  // 39 numbers of at most 25 characters each; the fixed-width tail fits in the reserve.
  constexpr std::size_t kTailReserve = 64;
  char buf[1400];
  char* const end = buf + sizeof buf - kTailReserve;
  char* q = std::to_chars(buf, end, static_cast<long long>(p.tick)).ptr;
  for (double x : v) {
    *q++ = ',';
    q = std::to_chars(q, end, x).ptr;
  }
  *q++ = ',';
  if (r.telemetry_missing) {  // terminal and phase are the controller's: unknown
    for (const char* n : {"nan,", "nan"}) {
      for (; *n != '\0'; ++n) *q++ = *n;
    }
  } else {
    *q++ = s.phase == Phase::kTerminal ? '1' : '0';
    *q++ = ',';
    q = std::to_chars(q, end, static_cast<int>(s.phase)).ptr;
  }
  *q++ = ',';
  q = std::to_chars(q, end, r.variant).ptr;
  *q++ = ',';
  *q++ = (has_prev_ && r.variant != variant_prev_) ? '1' : '0';
  if (path_columns_) {
    for (double x : {r.path.x_ref, r.path.y_ref, r.path.cross_track, r.path.along_track}) {
      *q++ = ',';
      q = std::to_chars(q, buf + sizeof buf, x).ptr;
    }
  }
  variant_prev_ = r.variant;
  has_prev_ = true;
  *q++ = '\n';
  const auto n = static_cast<std::size_t>(q - buf);
  if (std::fwrite(buf, 1, n, f_) != n) {
    throw std::runtime_error("write failed: " + path_);
  }
  if (flush_every_row_ && std::fflush(f_) != 0) throw std::runtime_error("write failed: " + path_);
}

void TelemetryWriter::Flush() {
  if (!header_written_) WriteHeader(false);
  if (std::fflush(f_) != 0) throw std::runtime_error("flush failed: " + path_);
}

}  // namespace quadsmc::monitor
