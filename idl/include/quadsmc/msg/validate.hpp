#pragma once
/// Validation of received samples, beyond the codecs' finiteness checks: vehicle, step window,
/// sender (variant) and physical ranges. A rejected sample is counted and never integrated.
/// Pure functions (no DDS calls); each returns an empty string when the sample is valid, or the
/// reason naming the field, e.g. "Command(12).forward_accel: |-3e+09| exceeds 1e+06".
#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/msg/codec.hpp"

namespace quadsmc::msg {

/// What a receiver expects of a sample.
struct Expectation {
  std::int32_t vehicle_id{1};
  Tick min_tick{0};   // older steps are stale
  Tick max_tick{0};   // newer steps are impossible (beyond the lookahead window)
};

/// Bounds of a Command (generous: the paper's u1(0) is -2696 m/s^2).
inline constexpr double kMaxForwardAccel = 1e6;  // [m/s^2]
inline constexpr double kMaxYawRate = 1e3;       // [rad/s]
inline constexpr double kMaxThrust = 1e4;        // [N]
inline constexpr double kMaxMoment = 1e3;        // [N m]

/// A Command: finite, for this vehicle, in the step window, from one of `variants`, in range.
/// On success *out holds the decoded command.
[[nodiscard]] std::string ValidateCommand(const quadsmc_msg_Command& m, const Expectation& e,
                                          const std::vector<std::int32_t>& variants, Command* out);

/// A Disturbance: finite, for this vehicle, in the step window.
[[nodiscard]] std::string ValidateDisturbance(const quadsmc_msg_Disturbance& m,
                                              const Expectation& e, DisturbanceSample* out);

/// A PlantState: finite, for this vehicle, in the step window.
[[nodiscard]] std::string ValidatePlantState(const quadsmc_msg_PlantState& m, const Expectation& e,
                                             PlantState* out);

/// A Reference: finite, for this vehicle, in the step window.
[[nodiscard]] std::string ValidateReference(const quadsmc_msg_Reference& m, const Expectation& e,
                                            Reference* out);

/// Telemetry: finite, for this vehicle, in the step window, from one of `variants`.
[[nodiscard]] std::string ValidateTelemetry(const quadsmc_msg_Telemetry& m, const Expectation& e,
                                            const std::vector<std::int32_t>& variants,
                                            SlidingTelemetry* surfaces, Command* command);

}  // namespace quadsmc::msg
