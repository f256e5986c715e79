#include "quadsmc/monitor/assembler.hpp"

#include <iterator>
#include <limits>

namespace quadsmc::monitor {

TelemetryRow RowWithoutTelemetry(double t, const PlantState& state, const Command& applied,
                                 const Wrench& disturbance, std::int32_t variant) {
  constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
  SlidingTelemetry s;
  s.tick = state.tick;
  for (double* v : {&s.x0, &s.x1, &s.x2, &s.z1, &s.s1, &s.s2, &s.s2dot, &s.alpha1, &s.u0, &s.u1,
                    &s.u1_bar, &s.u1_tilde, &s.nu, &s.sigma_max, &s.delta1_hat, &s.delta2_hat,
                    &s.d2}) {
    *v = kNan;
  }
  TelemetryRow row{t, state, s, applied, disturbance, variant, false, {}, {}};
  row.command.tick = state.tick;
  row.telemetry_missing = true;
  return row;
}

RowAssembler::RowAssembler(Tick last, std::int64_t tick_ns) : last_(last), tick_ns_(tick_ns) {}

void RowAssembler::AddState(const StateSample& s) {
  if (s.state.tick >= next_) states_.emplace(s.state.tick, s);
}

void RowAssembler::AddTelemetry(std::int32_t variant, const SlidingTelemetry& s, const Command& c) {
  const auto it = latest_telemetry_.find(variant);
  if (it == latest_telemetry_.end() || it->second < s.tick) latest_telemetry_[variant] = s.tick;
  if (s.tick >= next_) telemetry_.emplace(std::make_pair(s.tick, variant), std::make_pair(s, c));
}

void RowAssembler::AddDisturbance(Tick tick, const Wrench& start) {
  if (tick >= next_) disturbance_.emplace(tick, start);
}

std::int32_t RowAssembler::RowVariant() const {
  const StateSample& now = states_.at(next_);
  std::int32_t variant = now.active_variant;  // the last step applies nothing
  if (next_ < last_) {
    const auto after = states_.find(next_ + 1);
    // -1: a real-time miss (the last command was held): log what the active computed.
    if (after != states_.end() && after->second.applied_variant >= 0) {
      variant = after->second.applied_variant;
    }
  }
  return variant;
}

Awaiting RowAssembler::awaiting(std::int32_t* variant) const {
  if (next_ > last_) return Awaiting::kDone;
  if (states_.count(next_) == 0) return Awaiting::kState;
  if (variant != nullptr) *variant = RowVariant();
  if (disturbance_.count(next_) == 0) return Awaiting::kDisturbance;
  if (next_ < last_ && states_.count(next_ + 1) == 0) return Awaiting::kNextState;
  if (telemetry_.count({next_, RowVariant()}) == 0) return Awaiting::kTelemetry;
  return Awaiting::kNothing;
}

bool RowAssembler::TelemetryPassed(std::int32_t variant) const {
  const auto it = latest_telemetry_.find(variant);
  return it != latest_telemetry_.end() && it->second > next_;
}

void RowAssembler::Advance() {
  states_.erase(next_);
  disturbance_.erase(next_);
  // Telemetry up to this step (every variant's, the standbys' included) is no longer needed.
  telemetry_.erase(telemetry_.begin(),
                   telemetry_.lower_bound({next_ + 1, std::numeric_limits<std::int32_t>::min()}));
  ++next_;
}

bool RowAssembler::PopComplete(TelemetryRow* row) {
  if (next_ > last_) return false;
  const auto p = states_.find(next_);
  const auto d = disturbance_.find(next_);
  if (p == states_.end() || d == disturbance_.end()) return false;
  if (next_ < last_ && states_.count(next_ + 1) == 0) return false;
  const std::int32_t variant = RowVariant();
  const auto s = telemetry_.find({next_, variant});
  if (s == telemetry_.end()) return false;
  *row = TelemetryRow{TimeOf(next_, tick_ns_), p->second.state, s->second.first, s->second.second,
                      d->second, variant, false, {}, {}};
  Advance();
  return true;
}

bool RowAssembler::PopWithoutTelemetry(TelemetryRow* row) {
  if (awaiting() != Awaiting::kTelemetry) return false;
  const StateSample& now = states_.at(next_);
  Command applied;
  if (next_ < last_) {
    applied = states_.at(next_ + 1).applied;
  } else {
    constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
    applied.yaw_rate = applied.forward_accel = applied.tau1 = applied.tau3 = applied.tau4 = kNan;
  }
  *row = RowWithoutTelemetry(TimeOf(next_, tick_ns_), now.state, applied,
                             disturbance_.at(next_), RowVariant());
  ++without_;
  if (!ranges_.empty() && ranges_.back().last + 1 == next_) {
    ranges_.back().last = next_;
  } else {
    ranges_.push_back({next_, next_});
  }
  Advance();
  return true;
}

}  // namespace quadsmc::monitor
