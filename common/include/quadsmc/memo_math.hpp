#pragma once
/// sin, cos and exp that remember their recent arguments: one closed-loop step evaluates the same
/// functions on the very same doubles several times (the plant's RK4 and the controller's chained
/// form both take sin/cos of the heading; two disturbance channels at one frequency and phase; a
/// step's end instant is often the next step's start; exp(-dt / tau) every step). A hit returns
/// the value computed before for the same bits of the argument, so every result is exactly what
/// std::sin / std::cos / std::exp return: nothing in the floating-point arithmetic changes.
/// Each thread has its own small direct-mapped tables (no locks, no sharing between the threads
/// of a batch); a collision only costs a recomputation. Deterministic: no clock, no state that
/// changes a result.
#include <cmath>
#include <cstdint>
#include <cstring>

namespace quadsmc::memo {

struct SinCos {
  double sin;
  double cos;
};

namespace detail {
constexpr int kBits = 6;  // 64 entries per table
inline std::uint64_t BitsOf(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
inline std::size_t Slot(std::uint64_t b) {
  return static_cast<std::size_t>((b * 0x9e3779b97f4a7c15ULL) >> (64 - kBits));
}
// An empty entry holds the argument +0.0 with its exact values (sin(+0) = +0, cos(+0) = 1,
// exp(+0) = 1: IEEE 754 / C Annex F), so it is also a valid entry.
struct SinCosEntry {
  std::uint64_t bits{0};
  double sin{0.0};
  double cos{1.0};
};
struct ExpEntry {
  std::uint64_t bits{0};
  double value{1.0};
};
inline SinCosEntry& SinCosSlot(std::uint64_t b) {
  thread_local SinCosEntry table[1 << kBits];
  return table[Slot(b)];
}
inline ExpEntry& ExpSlot(std::uint64_t b) {
  thread_local ExpEntry table[1 << kBits];
  return table[Slot(b)];
}
}  // namespace detail

/// {std::sin(x), std::cos(x)}, bit for bit.
inline SinCos SinCosOf(double x) {
  const std::uint64_t b = detail::BitsOf(x);
  detail::SinCosEntry& e = detail::SinCosSlot(b);
  if (e.bits != b) {
    e.sin = std::sin(x);
    e.cos = std::cos(x);
    e.bits = b;
  }
  return {e.sin, e.cos};
}
/// std::sin(x), bit for bit.
inline double Sin(double x) { return SinCosOf(x).sin; }
/// std::cos(x), bit for bit.
inline double Cos(double x) { return SinCosOf(x).cos; }
/// std::exp(x), bit for bit.
inline double Exp(double x) {
  const std::uint64_t b = detail::BitsOf(x);
  detail::ExpEntry& e = detail::ExpSlot(b);
  if (e.bits != b) {
    e.value = std::exp(x);
    e.bits = b;
  }
  return e.value;
}

}  // namespace quadsmc::memo
