#include "quadsmc/plant/arbiter.hpp"

#include <algorithm>

namespace quadsmc::plant {

bool AnswerSet::Insert(std::int32_t variant) {
  if (Contains(variant)) return true;
  if (n_ == ids_.size()) return false;
  ids_[n_++] = variant;
  return true;
}

bool AnswerSet::Contains(std::int32_t variant) const {
  return std::find(ids_.begin(), ids_.begin() + static_cast<std::ptrdiff_t>(n_), variant) !=
         ids_.begin() + static_cast<std::ptrdiff_t>(n_);
}

Arbiter::Arbiter(ArbiterConfig config)
    : config_(std::move(config)), active_(config_.priority.empty() ? 0 : config_.priority[0]) {
  for (const auto& [step, variant] : config_.schedule) pending_[step] = {variant, -1};
}

std::optional<SwapEvent> Arbiter::BeginStep(Tick k) {
  const auto it = pending_.find(k);
  if (it == pending_.end()) return std::nullopt;
  SwapEvent e;
  e.request_id = it->second.second;
  e.from = active_;
  e.to = it->second.first;
  e.step = k;
  pending_.erase(pending_.begin(), std::next(it));
  active_ = e.to;
  return e;
}

Tick Arbiter::Request(std::int64_t request_id, std::int32_t variant, Tick at_step, Tick current,
                      const std::map<std::int32_t, Tick>& last_command_tick, std::string* refusal) {
  const auto in = [variant](const std::vector<std::int32_t>& v) {
    return std::find(v.begin(), v.end(), variant) != v.end();
  };
  if (!in(config_.priority) && !in(config_.joinable)) {
    *refusal = "variant " + std::to_string(variant) + " is not a variant of this run";
    return -1;
  }
  const auto seen = last_command_tick.find(variant);
  // In lockstep the plant waits for the active controller only, so a healthy standby may lag a
  // few steps behind on a loaded machine: "alive" = delivered a valid command recently.
  constexpr Tick kStandbyLagSteps = 256;
  if (seen == last_command_tick.end() || seen->second < current - kStandbyLagSteps) {
    *refusal = "variant " + std::to_string(variant) + " is not producing commands (last at step " +
               (seen == last_command_tick.end() ? std::string("none") : std::to_string(seen->second)) +
               ", now " + std::to_string(current) + ")";
    return -1;
  }
  if (variant == active_ && pending_.empty()) {
    *refusal = "variant " + std::to_string(variant) + " is already active";
    return -1;
  }
  const Tick effective = at_step >= 0 ? at_step : current + 2;
  if (effective <= current) {
    *refusal = "step " + std::to_string(at_step) + " has passed (now " + std::to_string(current) + ")";
    return -1;
  }
  pending_[effective] = {variant, request_id};
  return effective;
}

std::optional<std::int32_t> Arbiter::Choose(Tick k, const AnswerSet& have, double waited_s,
                                            std::optional<SwapEvent>* failover) {
  if (have.Contains(active_)) return active_;
  if (waited_s < config_.failover_timeout_s) return std::nullopt;
  for (std::size_t i = 0; i < config_.priority.size() + config_.joinable.size(); ++i) {
    const std::int32_t v = i < config_.priority.size() ? config_.priority[i]
                                                       : config_.joinable[i - config_.priority.size()];
    if (v == active_) continue;
    if (have.Contains(v)) {
      SwapEvent e;
      e.from = active_;
      e.to = v;
      e.step = k;
      e.failover = true;
      e.detection_s = waited_s;
      *failover = e;
      active_ = v;
      return v;
    }
  }
  return std::nullopt;
}

}  // namespace quadsmc::plant
