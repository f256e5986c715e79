// quadsmc/memo_math.hpp: a remembered sin, cos or exp is the std:: value, bit for bit, for
// repeated arguments, arguments that share a slot and threads of their own.
#include "quadsmc/memo_math.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <random>
#include <thread>
#include <vector>

namespace quadsmc::memo {
namespace {

bool Same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void CheckMany(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> args = {0.0, -0.0, 1e-300, -3.0, 1e22, 0.5, 0.5};
  for (int i = 0; i < 20000; ++i) {
    const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
    args.push_back(std::ldexp(u - 0.5, static_cast<int>(rng() % 40) - 20));
    if (i % 3 == 0) args.push_back(args[args.size() - 1 - rng() % 8]);  // a recent repeat
    if (i % 5 == 0) args.push_back(std::nextafter(args.back(), 1e300));  // one bit away
  }
  for (const double x : args) {
    const SinCos sc = SinCosOf(x);
    ASSERT_TRUE(Same(sc.sin, std::sin(x))) << x;
    ASSERT_TRUE(Same(sc.cos, std::cos(x))) << x;
    ASSERT_TRUE(Same(Sin(x), std::sin(x))) << x;
    ASSERT_TRUE(Same(Cos(x), std::cos(x))) << x;
    ASSERT_TRUE(Same(Exp(x), std::exp(x))) << x;
  }
}

TEST(MemoMath, RememberedValuesAreTheStdValuesBitForBit) { CheckMany(1); }

TEST(MemoMath, EachThreadHasItsOwnTables) {
  std::thread a([] { CheckMany(2); });
  std::thread b([] { CheckMany(3); });
  a.join();
  b.join();
}

}  // namespace
}  // namespace quadsmc::memo
