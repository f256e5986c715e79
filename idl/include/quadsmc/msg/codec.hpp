#pragma once
/// Codecs between quadsmc value types (quadsmc/types.hpp) and the wire structs generated from
/// idl/quadsmc/msg.idl. Pure functions: no DDS calls, no allocation on success, doubles copied
/// bit-exactly. Encode stamps the key (vehicle_id) and the simulated time `t` [s] of the step;
/// the tick is the value's own tick. Decode returns false and leaves *out untouched when a
/// double is non-finite or an enum is out of range; `reason` (optional) then names the field,
/// e.g. "PlantState.vx: not finite (nan)".
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "quadsmc/msg/topics.hpp"  // the generated structs and their topics
#include "quadsmc/types.hpp"

namespace quadsmc::msg {

/// A fleet's PlantState item whose active_variant is this announces that the plant retired the
/// vehicle at the item's tick (its controller kept sending invalid commands; docs/fleet.md):
/// nothing more comes for it.
inline constexpr std::int32_t kRetiredVariant = -2;

[[nodiscard]] quadsmc_msg_PlantState Encode(const PlantState& in, std::int32_t vehicle_id,
                                            double t);
[[nodiscard]] bool Decode(const quadsmc_msg_PlantState& in, PlantState* out,
                          std::string* reason = nullptr);

/// PlantState(k)'s applied_* fields: the command applied at step k-1 (tick k-1) and its variant.
/// The one translation of those fields, used by the plant, the controllers and the monitor.
[[nodiscard]] AppliedCommand AppliedOf(const quadsmc_msg_PlantState& in);
void SetApplied(const AppliedCommand& applied, quadsmc_msg_PlantState* out);

[[nodiscard]] quadsmc_msg_Reference Encode(const Reference& in, std::int32_t vehicle_id, double t);
[[nodiscard]] bool Decode(const quadsmc_msg_Reference& in, Reference* out,
                          std::string* reason = nullptr);

[[nodiscard]] quadsmc_msg_Disturbance Encode(const DisturbanceSample& in, std::int32_t vehicle_id,
                                             double t);
[[nodiscard]] bool Decode(const quadsmc_msg_Disturbance& in, DisturbanceSample* out,
                          std::string* reason = nullptr);

/// `variant`: id of the controller variant that computed the command.
[[nodiscard]] quadsmc_msg_Command Encode(const Command& in, std::int32_t vehicle_id,
                                         std::int32_t variant, double t);
[[nodiscard]] bool Decode(const quadsmc_msg_Command& in, Command* out,
                          std::string* reason = nullptr);

/// Telemetry = the sliding-mode internals plus the command of the same step. The wire tick is
/// `surfaces.tick`; Decode sets both surfaces->tick and command->tick to it.
[[nodiscard]] quadsmc_msg_Telemetry Encode(const SlidingTelemetry& surfaces, const Command& command,
                                           std::int32_t vehicle_id, std::int32_t variant, double t);
[[nodiscard]] bool Decode(const quadsmc_msg_Telemetry& in, SlidingTelemetry* surfaces,
                          Command* command, std::string* reason = nullptr);

/// Copies `text` into a fixed char field (Status.host/version/detail), truncating so that the
/// field stays NUL-terminated; the rest of the field is zeroed.
template <std::size_t N>
void SetText(char (&field)[N], std::string_view text) noexcept {
  static_assert(N > 0);
  const std::size_t n = text.size() < N - 1 ? text.size() : N - 1;
  std::memset(field, 0, N);
  if (n > 0) {  // text.data() may be null when n == 0
    std::memcpy(field, text.data(), n);
  }
}

/// Reads a fixed char field, stopping at the first NUL or at N characters.
template <std::size_t N>
[[nodiscard]] std::string GetText(const char (&field)[N]) {
  std::size_t n = 0;
  while (n < N && field[n] != '\0') {
    ++n;
  }
  return std::string(field, n);
}

}  // namespace quadsmc::msg
