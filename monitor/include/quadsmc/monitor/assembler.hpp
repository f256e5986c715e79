#pragma once
/// Row assembly of the distributed monitor (quadsmc-monitor): the samples of step k arrive on
/// three topics in any order; row k is complete once PlantState(k), Disturbance(k),
/// PlantState(k+1) (whose applied_variant says whose Command(k) the plant applied) and that
/// variant's Telemetry(k) are there. Rows leave in step order.
///
/// A row whose Telemetry can no longer come (its controller was lost with its host, or it is
/// already past that step) is logged without it (`PopWithoutTelemetry`): the plant state, the
/// disturbance and the command the plant applied (PlantState(k+1).applied_*) are known; the
/// sliding-variable columns are NaN and the row is flagged `telemetry_missing`, which the judge
/// skips. Which rows may be given up is the caller's decision (it knows who is alive); this class
/// only answers what the next row waits for and whether a writer is past it. Pure: no DDS.
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "quadsmc/monitor/monitor.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::monitor {

/// PlantState(k) as the plant publishes it (idl/quadsmc/msg.idl).
struct StateSample {
  PlantState state;
  std::int32_t active_variant{-1};   // variant whose Command(k) the plant will apply
  std::int32_t applied_variant{-1};  // variant whose Command(k-1) was applied (-1: none / held)
  Command applied;                   // Command(k-1) as applied (tick k-1)
};

/// What the next row still lacks.
enum class Awaiting {
  kNothing,      // row k is complete: PopComplete takes it
  kState,        // PlantState(k)
  kDisturbance,  // Disturbance(k)
  kNextState,    // PlantState(k+1): whose command was applied is not known yet
  kTelemetry,    // Telemetry(k) of the applied variant
  kDone,         // every step up to `last` has left
};

/// A run of consecutive steps logged without Telemetry.
struct StepRange {
  Tick first{0};
  Tick last{0};
};

class RowAssembler {
 public:
  /// Steps 0..last; row times are TimeOf(k, tick_ns).
  RowAssembler(Tick last, std::int64_t tick_ns);

  void AddState(const StateSample& s);  // a repeated step keeps the first sample
  void AddTelemetry(std::int32_t variant, const SlidingTelemetry& s, const Command& c);
  void AddDisturbance(Tick tick, const Wrench& start);

  /// The row of step next() when everything has arrived; next() then advances.
  bool PopComplete(TelemetryRow* row);
  /// What step next() lacks first (in the order of the enum); *variant gets the variant whose
  /// Telemetry row next() logs once PlantState(k+1) is there (else the active one).
  [[nodiscard]] Awaiting awaiting(std::int32_t* variant = nullptr) const;
  /// True when `variant`'s Telemetry of a later step than next() has arrived: one writer's
  /// reliable samples arrive in order, so next()'s will never come from it.
  [[nodiscard]] bool TelemetryPassed(std::int32_t variant) const;
  /// Logs step next() without its Telemetry. Only when awaiting() is kTelemetry (the plant is
  /// past the step): false otherwise. The command is the one the plant applied; at the last
  /// step (nothing applied) it is NaN too.
  bool PopWithoutTelemetry(TelemetryRow* row);

  [[nodiscard]] Tick next() const { return next_; }
  [[nodiscard]] std::int64_t rows_without_telemetry() const { return without_; }
  [[nodiscard]] const std::vector<StepRange>& ranges_without_telemetry() const { return ranges_; }

 private:
  [[nodiscard]] std::int32_t RowVariant() const;  // needs PlantState(next) (and k+1 if any)
  void Advance();

  Tick last_;
  std::int64_t tick_ns_;
  Tick next_{0};
  std::map<Tick, StateSample> states_;
  std::map<std::pair<Tick, std::int32_t>, std::pair<SlidingTelemetry, Command>> telemetry_;
  std::map<Tick, Wrench> disturbance_;
  std::map<std::int32_t, Tick> latest_telemetry_;  // per variant, the highest step seen
  std::int64_t without_{0};
  std::vector<StepRange> ranges_;
};

/// The row of a step whose Telemetry is missing: every SlidingTelemetry value NaN (phase and
/// terminal are written as nan), `telemetry_missing` set.
[[nodiscard]] TelemetryRow RowWithoutTelemetry(double t, const PlantState& state,
                                               const Command& applied, const Wrench& disturbance,
                                               std::int32_t variant);

}  // namespace quadsmc::monitor
