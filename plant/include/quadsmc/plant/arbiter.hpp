#pragma once
/// Controller arbitration: with several controllers running hot, exactly one command is applied
/// per step. Planned swaps (the scenario's schedule, or a request) take effect at one definite
/// step; when the active controller's command for step k does not arrive within the failover
/// timeout, the first standby in priority order that delivered one takes over at step k (so no
/// step is lost). Pure logic on ticks and a caller-measured wait: no clock, no I/O.
#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "quadsmc/types.hpp"

namespace quadsmc::plant {

/// The controller variants that answered a step (with a valid or an invalid command): a small
/// set with inline storage, so that deciding a step allocates nothing.
class AnswerSet {
 public:
  static constexpr std::size_t kCapacity = 16;  // more hot variants than any lineup has
  void Clear() { n_ = 0; }
  /// Adds a variant (once); false if the set is full.
  bool Insert(std::int32_t variant);
  [[nodiscard]] bool Contains(std::int32_t variant) const;
  [[nodiscard]] std::size_t size() const { return n_; }

 private:
  std::array<std::int32_t, kCapacity> ids_{};
  std::size_t n_{0};
};

struct ArbiterConfig {
  std::vector<std::int32_t> priority;               // variant ids; priority[0] is active at t0
  /// Variants that may join the run later (`quadsmc start`, a start event, an external
  /// controller): swap targets once they deliver commands, failover candidates after priority.
  std::vector<std::int32_t> joinable;
  std::vector<std::pair<Tick, std::int32_t>> schedule;  // (effective step, variant), increasing
  double failover_timeout_s{0.1};                   // wait for the active's command before failover
};

struct SwapEvent {
  std::int64_t request_id{-1};  // -1: schedule or failover
  std::int32_t from{-1};
  std::int32_t to{-1};
  Tick step{-1};
  bool failover{false};
  double detection_s{0};  // failover: how long the active's command was waited for
};

class Arbiter {
 public:
  explicit Arbiter(ArbiterConfig config);
  [[nodiscard]] std::int32_t active() const { return active_; }

  /// Start of step k: applies a swap due at k. Returns it if one took effect.
  std::optional<SwapEvent> BeginStep(Tick k);

  /// A swap request received while step `current` runs. `last_command_tick` maps each variant to
  /// the last step it delivered a (valid) command for. Returns the effective step, or sets
  /// *refusal and returns -1.
  Tick Request(std::int64_t request_id, std::int32_t variant, Tick at_step, Tick current,
               const std::map<std::int32_t, Tick>& last_command_tick, std::string* refusal);

  /// Which variant's Command(k) to apply, given the variants that delivered one and how long
  /// the active's has been waited for; nullopt: keep waiting. Sets *failover on a takeover.
  std::optional<std::int32_t> Choose(Tick k, const AnswerSet& have, double waited_s,
                                     std::optional<SwapEvent>* failover);
  [[nodiscard]] const ArbiterConfig& config() const { return config_; }

 private:
  ArbiterConfig config_;
  std::int32_t active_;
  std::map<Tick, std::pair<std::int32_t, std::int64_t>> pending_;  // step -> (variant, request)
};

}  // namespace quadsmc::plant
