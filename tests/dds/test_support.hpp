#pragma once
// Helpers shared by the DDS tests: isolated loopback domains and bounded waits.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <string>

#include "quadsmc/dds/participant.hpp"

namespace quadsmc::dds::test {

/// Domain id for single-domain tests (ports 7400 + 250 * id; away from the default 0).
inline constexpr std::uint32_t kTestDomain = 37;
/// Every wait in these tests is bounded by this.
inline constexpr std::chrono::seconds kTimeout{30};  // a hang guard: tests wait for events

/// A Discovery Tag unique to this process and call: "quadsmc-test-<pid>-<n>-<what>".
inline std::string UniqueTag(const std::string& what) {
  static std::atomic<unsigned> counter{0};
  return "quadsmc-test-" + std::to_string(static_cast<long>(getpid())) + "-" +
         std::to_string(counter.fetch_add(1)) + "-" + what;
}

/// Loopback-only config with its own tag; `external_domain_id` >= 0 makes several domains of
/// this process talk over UDP as if they were separate processes.
inline std::string TestXml(const std::string& tag, std::int32_t external_domain_id = -1) {
  LoopbackOptions options;
  options.external_domain_id = external_domain_id;
  return LoopbackConfigXml(tag, options);
}

/// The bit pattern of a double (for bit-exact comparisons: -0.0 != 0.0, NaN payloads).
inline std::uint64_t Bits(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

}  // namespace quadsmc::dds::test
