#include "quadsmc/launch/supervisor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <random>

namespace quadsmc::launch {

double BackoffS(const config::SupervisionBlock& s, int restarts) {
  return std::min(s.backoff_max_s, s.backoff_s * std::pow(2.0, std::max(0, restarts)));
}

std::string UtcNow() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02d:%02d:%02d.%03d UTC", tm.tm_hour, tm.tm_min, tm.tm_sec,
                static_cast<int>(ms));
  return buf;
}

std::string RestartNote(int restart, const config::SupervisionBlock& s, const std::string& cause) {
  return "restarted " + std::to_string(restart) + "/" + std::to_string(s.restart_limit) + " at " +
         UtcNow() + ": " + cause;
}

std::vector<ChaosFault> ChaosScript(std::uint64_t seed, int faults, Tick last, int controllers) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<Tick> step(last / 20, (3 * last) / 4);
  std::uniform_int_distribution<int> target(0, std::max(0, controllers - 1));
  std::bernoulli_distribution stop(0.5);
  std::vector<ChaosFault> out;
  for (int i = 0; i < faults; ++i) {
    ChaosFault f;
    f.step = step(rng);
    f.target = target(rng);
    f.stop = stop(rng);
    out.push_back(f);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const ChaosFault& a, const ChaosFault& b) { return a.step < b.step; });
  return out;
}

}  // namespace quadsmc::launch
