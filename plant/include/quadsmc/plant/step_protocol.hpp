#pragma once
/// The decision part of the plant's step protocol: for step k, from what has arrived and the
/// caller-measured times, whether to integrate (and with whose command), keep waiting, or stop
/// because the lockstep is stalled; then what the step applies and what it counts. It owns the
/// Arbiter (planned swaps, requests, failover). Pure logic: no clock, no I/O, no allocation per
/// step. The plant stepper (sim/stepper.hpp) measures time and moves the samples around it.
///
/// The failover timeout is the Arbiter's (ArbiterConfig::failover_timeout_s).
/// Lockstep: step k integrates once Disturbance(k) and the active variant's Command(k) are in.
/// Waiting costs only wall time, so the active is replaced only when it is gone: waited for
/// failover_timeout_s and its heartbeat is older than heartbeat_stale_s (killed, stopped, hung);
/// then the first standby in priority order that answered step k takes over at step k, so no
/// step is lost. A step waited for longer than watchdog_s stalls the run.
/// Real time: step k is due at k * wall_per_step_s; lateness is the failure, so the active is
/// replaced once it has been silent for failover_timeout_s; at the next step's due time the step
/// integrates with what it has, holding a missing input from its last value (a miss).
#include <cstdint>
#include <limits>
#include <optional>

#include "quadsmc/plant/arbiter.hpp"

namespace quadsmc::plant {

struct StepProtocolConfig {
  bool realtime{false};
  double wall_per_step_s{0.001};    // real time: wall seconds per step (dt / speed factor)
  double heartbeat_stale_s{0.6};    // lockstep: an active with an older heartbeat is gone
  double watchdog_s{10.0};          // lockstep: a step waited for this long stalls the run
  std::int32_t invalid_hold_steps{10};  // invalid commands of the chosen variant held in a row
};

/// Caller-measured times at one moment of step k [s].
struct StepTimes {
  double run_s{0};     // since step 0 was published (real time)
  double waited_s{0};  // since the plant began waiting for step k's inputs (lockstep)
  /// Lockstep: age of the active variant's freshest heartbeat; only read once
  /// WantsHeartbeatAge(waited_s) (the caller may leave it at infinity before).
  double active_heartbeat_age_s{std::numeric_limits<double>::infinity()};
};

/// What has arrived for step k.
struct StepArrivals {
  bool disturbance{false};
  const AnswerSet* answered{nullptr};  // the variants that answered step k (valid or invalid)
};

enum class StepAction {
  kWait,       // not yet: poll again
  kIntegrate,  // integrate step k now (Settle says with what)
  kStall,      // lockstep: waited longer than the watchdog; the run stops
};

struct StepDecision {
  StepAction action{StepAction::kWait};
  std::optional<std::int32_t> chosen;   // whose Command(k) is applied (none: hold, a miss)
  std::optional<SwapEvent> failover;    // a takeover at step k (set with kIntegrate)
};

/// What step k applies (Settle).
enum class CommandUse {
  kApply,        // the chosen variant's Command(k)
  kHoldInvalid,  // its Command(k) was invalid: hold the last applied command
  kHoldMissing,  // real time: no Command(k) in time: hold the last applied command (a miss)
  kFail,         // more than invalid_hold_steps invalid commands in a row: the run stops
};

struct Settlement {
  CommandUse command{CommandUse::kApply};
  bool hold_disturbance{false};  // no Disturbance(k): hold the last one (a miss)
};

class StepProtocol {
 public:
  StepProtocol(StepProtocolConfig config, ArbiterConfig arbiter);

  /// Start of step k: a planned swap due at k takes effect (returned).
  std::optional<SwapEvent> BeginStep(Tick k);
  /// A swap request while step `current` runs (Arbiter::Request).
  Tick Request(std::int64_t request_id, std::int32_t variant, Tick at_step, Tick current,
               const std::map<std::int32_t, Tick>& last_command_tick, std::string* refusal);
  /// Lockstep: whether Decide will read the active's heartbeat age after `waited_s`.
  [[nodiscard]] bool WantsHeartbeatAge(double waited_s) const;
  /// Step k given what arrived and when; call again after kWait.
  StepDecision Decide(Tick k, const StepArrivals& arrived, const StepTimes& times);
  /// After kIntegrate: whether the chosen variant's Command(k) was valid; updates the counters.
  Settlement Settle(const StepDecision& decision, bool chosen_command_valid,
                    bool have_disturbance, double run_s);

  [[nodiscard]] std::int32_t active() const { return arbiter_.active(); }
  [[nodiscard]] std::int64_t misses() const { return misses_; }
  [[nodiscard]] std::int32_t invalid_in_a_row() const { return invalid_in_a_row_; }
  [[nodiscard]] const StepProtocolConfig& config() const { return config_; }

 private:
  StepProtocolConfig config_;
  Arbiter arbiter_;
  std::optional<SwapEvent> failover_;  // decided during this step's waits
  double active_last_seen_s_{0};       // real time: when the active last delivered in time
  std::int64_t misses_{0};
  std::int32_t invalid_in_a_row_{0};
};

}  // namespace quadsmc::plant
