#pragma once
/// The run-time side of the `uncertainty:` block (config/uncertainty.hpp), used where both ways
/// of running step: the plant stepper applies the Actuator (so `quadsmc sim` and the plant node
/// do), and every controller measures through a Sensor (the in-process transport for the hot
/// variants, `quadsmc-controller` for its one). With the block's defaults both are the identity
/// and nothing of a run changes.
#include <cstdint>
#include <vector>

#include "quadsmc/config/uncertainty.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::sim {

/// What a controller sees of the true PlantState(k): the state of step k - delay (the first one
/// received before that; tick k kept, so the command answers step k), plus white noise that
/// depends only on (seed, k, state), whoever computes it.
class Sensor {
 public:
  Sensor(const config::SensorBlock& params, std::uint64_t seed);
  [[nodiscard]] bool ideal() const { return ideal_; }
  /// The measurement of `truth` (truth.tick = k); valid until the next call. Steps may be skipped
  /// (a real-time controller that missed one): the newest stored state at or before k - delay is
  /// used.
  const PlantState& Measure(const PlantState& truth);

 private:
  config::SensorBlock p_;
  std::uint64_t seed_;
  bool ideal_;
  std::vector<PlantState> ring_;  // delay + 1 states by tick modulo its size
  PlantState out_;
};

/// The plant's actuators: |u1| and |yaw rate| limited, then first-order lags (exact
/// discretisation at the step dt), starting at the first command.
class Actuator {
 public:
  Actuator(const config::ActuatorBlock& params, double dt);
  [[nodiscard]] bool ideal() const { return ideal_; }
  /// The command the plant integrates when `c` is applied this step.
  const Command& Apply(const Command& c);

 private:
  config::ActuatorBlock p_;
  bool ideal_;
  double a_u1_{1}, a_yaw_{1};  // lag gains 1 - exp(-dt / tau) (1: no lag)
  bool started_{false};
  Command out_;
};

}  // namespace quadsmc::sim
