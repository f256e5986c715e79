#pragma once
/// Samples keyed by step for the steps [first, first + capacity): a node loop's samples that
/// arrived ahead of the step they are for (a controller's References), without heap allocation
/// in the steady state. A sample beyond the window grows it (an allocation, only when a role
/// runs further ahead than the window was sized for).
#include <algorithm>
#include <cstddef>
#include <vector>

#include "quadsmc/types.hpp"

namespace quadsmc::runtime {

template <class T>
class TickWindow {
 public:
  explicit TickWindow(Tick capacity)
      : slots_(static_cast<std::size_t>(capacity > 0 ? capacity : 1)) {}
  [[nodiscard]] Tick first() const { return first_; }
  [[nodiscard]] Tick capacity() const { return static_cast<Tick>(slots_.size()); }
  /// Stores the sample of step `tick` (replacing one stored before); false, storing nothing,
  /// for a step before the window (done already).
  bool Put(Tick tick, const T& value) {
    if (tick < first_) return false;
    if (tick >= first_ + capacity()) Grow(tick - first_ + 1);
    Slot& s = slots_[Index(tick)];
    s.tick = tick;
    s.value = value;
    return true;
  }
  /// The sample of step `tick`, or null.
  [[nodiscard]] const T* Find(Tick tick) const {
    if (tick < first_ || tick >= first_ + capacity()) return nullptr;
    const Slot& s = slots_[Index(tick)];
    return s.tick == tick ? &s.value : nullptr;
  }
  /// Steps before `tick` are done: their samples are dropped.
  void DropBefore(Tick tick) {
    if (tick > first_) first_ = tick;
  }

 private:
  void Grow(Tick needed) {
    std::vector<Slot> bigger(static_cast<std::size_t>(std::max(needed, 2 * capacity())));
    for (const Slot& s : slots_) {
      if (s.tick >= first_) bigger[static_cast<std::size_t>(s.tick % static_cast<Tick>(bigger.size()))] = s;
    }
    slots_.swap(bigger);
  }
  struct Slot {
    Tick tick{-1};
    T value{};
  };
  [[nodiscard]] std::size_t Index(Tick tick) const {
    return static_cast<std::size_t>(tick % capacity());
  }
  std::vector<Slot> slots_;
  Tick first_{0};
};

}  // namespace quadsmc::runtime
