#include "quadsmc/plant/step_protocol.hpp"

#include <utility>

namespace quadsmc::plant {

StepProtocol::StepProtocol(StepProtocolConfig config, ArbiterConfig arbiter)
    : config_(config), arbiter_(std::move(arbiter)) {}

std::optional<SwapEvent> StepProtocol::BeginStep(Tick k) {
  failover_.reset();
  return arbiter_.BeginStep(k);
}

Tick StepProtocol::Request(std::int64_t request_id, std::int32_t variant, Tick at_step,
                           Tick current, const std::map<std::int32_t, Tick>& last_command_tick,
                           std::string* refusal) {
  return arbiter_.Request(request_id, variant, at_step, current, last_command_tick, refusal);
}

bool StepProtocol::WantsHeartbeatAge(double waited_s) const {
  return !config_.realtime && waited_s >= arbiter_.config().failover_timeout_s;
}

StepDecision StepProtocol::Decide(Tick k, const StepArrivals& arrived, const StepTimes& times) {
  static const AnswerSet kNone;
  const AnswerSet& answered = arrived.answered != nullptr ? *arrived.answered : kNone;
  // How long the active has been silent in the sense that allows a failover (0: not at all).
  double silent = 0;
  if (config_.realtime) {
    silent = times.run_s - active_last_seen_s_;
  } else if (WantsHeartbeatAge(times.waited_s) &&
             times.active_heartbeat_age_s > config_.heartbeat_stale_s) {
    silent = times.waited_s;
  }
  StepDecision d;
  d.chosen = arbiter_.Choose(k, answered, silent, &failover_);
  const bool late = config_.realtime &&
                    times.run_s >= static_cast<double>(k + 1) * config_.wall_per_step_s;
  if ((d.chosen && arrived.disturbance) || late) {
    d.action = StepAction::kIntegrate;
    d.failover = failover_;
    failover_.reset();
  } else if (!config_.realtime && times.waited_s > config_.watchdog_s) {
    d.action = StepAction::kStall;
  }
  return d;
}

Settlement StepProtocol::Settle(const StepDecision& decision, bool chosen_command_valid,
                                bool have_disturbance, double run_s) {
  Settlement s;
  if (decision.chosen && !chosen_command_valid) {
    s.command = ++invalid_in_a_row_ > config_.invalid_hold_steps ? CommandUse::kFail
                                                                 : CommandUse::kHoldInvalid;
  } else if (decision.chosen) {
    invalid_in_a_row_ = 0;
    s.command = CommandUse::kApply;
    if (*decision.chosen == arbiter_.active()) active_last_seen_s_ = run_s;
  } else {
    ++misses_;
    s.command = CommandUse::kHoldMissing;
  }
  if (!have_disturbance) {
    ++misses_;
    s.hold_disturbance = true;
  }
  return s;
}

}  // namespace quadsmc::plant
