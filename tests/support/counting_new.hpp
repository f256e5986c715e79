#pragma once
// Replaces the global operator new/delete of the test executable that includes this header (in
// exactly one of its files) to count allocations while g_counting is set. Cyclone DDS and the C
// library allocate with malloc, which is not counted.
#include <atomic>
#include <cstdlib>
#include <new>

namespace quadsmc::testing {
inline std::atomic<long> g_allocations{0};
inline std::atomic<bool> g_counting{false};

inline void* CountedAllocate(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace quadsmc::testing

void* operator new(std::size_t n) { return quadsmc::testing::CountedAllocate(n); }
void* operator new[](std::size_t n) { return quadsmc::testing::CountedAllocate(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  try {
    return quadsmc::testing::CountedAllocate(n);
  } catch (...) {
    return nullptr;
  }
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
