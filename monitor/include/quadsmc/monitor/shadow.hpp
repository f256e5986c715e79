#pragma once
/// Shadow comparison (docs/control-room.md): every hot standby computes, on every step, the
/// command it would give if the plant swapped to it at that step (its take-over offer, aligned to
/// the applied command when bumpless transfer is on). Per standby and step k this tracks how far
/// that offer is from the command applied at k, |du1| = |u1_offer - u1_applied| [m/s^2] and
/// |dyaw| = |yaw_rate_offer - yaw_rate_applied| [rad/s]: the jump a swap at step k would cause,
/// now and the largest over the last `window` steps. `ShadowWriter` writes it as shadow.csv (a
/// file of its own: telemetry.csv is unchanged). Pure: std + quadsmc::types; no allocation per
/// step after construction.
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "quadsmc/types.hpp"

namespace quadsmc::monitor {

/// The window of the maxima, in seconds of simulated time.
inline constexpr double kShadowWindowS = 1.0;
/// kShadowWindowS in steps of `tick_ns`.
[[nodiscard]] inline Tick ShadowWindowSteps(std::int64_t tick_ns) {
  return static_cast<Tick>(kShadowWindowS * 1e9 / static_cast<double>(tick_ns) + 0.5);
}

struct ShadowEntry {
  std::int32_t variant{-1};
  bool applied{false};   // this variant's command is the applied one at this step (deltas 0)
  bool seen{false};      // an offer of this step arrived (distributed: best effort)
  double du1{0};         // |du1| now [m/s^2] (nan when not seen)
  double dyaw{0};        // |dyaw rate| now [rad/s]
  double du1_max{0};     // largest |du1| over the window (seen steps only)
  double dyaw_max{0};
};

class ShadowTracker {
 public:
  /// `variants`: the hot set (ids); `window` steps >= 1.
  ShadowTracker(std::vector<std::int32_t> variants, Tick window);
  /// Step k: `applied` (the command of `applied_variant` that step k applies). Then Offer for
  /// each other variant whose command of step k is known, then End.
  void Begin(Tick k, std::int32_t applied_variant, const Command& applied);
  void Offer(std::int32_t variant, const Command& offered);
  void End();
  [[nodiscard]] Tick tick() const { return tick_; }
  [[nodiscard]] const std::vector<ShadowEntry>& entries() const { return entries_; }
  [[nodiscard]] Tick window() const { return window_; }

 private:
  struct Ring {
    std::vector<double> du1;   // per slot (k % window); nan: not seen
    std::vector<double> dyaw;
  };
  std::vector<ShadowEntry> entries_;
  std::vector<Ring> rings_;
  Tick window_;
  Tick tick_{-1};
  Command applied_;
};

/// shadow.csv: `step,t`, then per hot variant NAME (in hot-set order) the columns NAME_du1,
/// NAME_dyaw, NAME_du1_max, NAME_dyaw_max and NAME_applied (1 on the steps whose command is that
/// variant's). Numbers as in telemetry.csv (shortest exact form); nan where an offer is missing.
class ShadowWriter {
 public:
  ShadowWriter(const std::string& path, const std::vector<std::string>& names);  // throws
  ~ShadowWriter();
  ShadowWriter(const ShadowWriter&) = delete;
  ShadowWriter& operator=(const ShadowWriter&) = delete;
  void Write(double t, const ShadowTracker& tracker);
  void Flush();

 private:
  std::FILE* f_{nullptr};
  std::string path_;
};

}  // namespace quadsmc::monitor
