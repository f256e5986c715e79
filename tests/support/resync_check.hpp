#pragma once
// Test helper: a launch with a live swap to a restarted, re-synced standby compared with
// `quadsmc sim` with that swap scheduled (docs/faults.md, re-sync by replay).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace quadsmc::testing {

/// The largest absolute difference of the named columns over all rows of two telemetry files.
inline double MaxDifference(const std::string& a, const std::string& b, const std::vector<std::string>& columns) {
  std::istringstream ia(a);
  std::istringstream ib(b);
  std::string la;
  std::string lb;
  auto split = [](const std::string& line) {
    std::vector<std::string> out;
    std::istringstream in(line);
    for (std::string f; std::getline(in, f, ',');) out.push_back(f);
    return out;
  };
  std::getline(ia, la);
  std::getline(ib, lb);
  const std::vector<std::string> header = split(la);
  std::vector<std::size_t> idx;
  for (const std::string& c : columns) {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == c) idx.push_back(i);
    }
  }
  EXPECT_EQ(idx.size(), columns.size());
  double worst = 0;
  while (std::getline(ia, la) && std::getline(ib, lb)) {
    const std::vector<std::string> fa = split(la);
    const std::vector<std::string> fb = split(lb);
    for (const std::size_t i : idx) {
      if (i < fa.size() && i < fb.size()) worst = std::max(worst, std::fabs(std::stod(fa[i]) - std::stod(fb[i])));
    }
  }
  return worst;
}

/// The launch with a live swap to a restarted standby against `quadsmc sim` with that swap
/// scheduled at `step`: every row before the swap is byte-identical (the standby was not
/// applied), the applied variant changes from `from` to `to` at the step, and the swap was
/// bumpless by the monitor's own swap line (|du1| at the swap within the verdict's 0.1). Whether
/// the whole file was byte-identical (the re-synced state exact) is printed: in about 3 of 46
/// runs under load the swap row's tau3 differed in the 4th digit (docs/faults.md).
inline void ExpectResyncedSwap(const std::string& dist, const std::string& sim, long long step, int from, int to,
                        const std::string& monitor_log) {
  ASSERT_FALSE(dist.empty());
  ASSERT_FALSE(sim.empty());
  std::size_t row = 0;  // the first line that differs (0: the header)
  std::size_t i = 0;
  for (; i < std::min(dist.size(), sim.size()) && dist[i] == sim[i]; ++i) row += dist[i] == '\n' ? 1 : 0;
  const bool identical = dist == sim;
  EXPECT_TRUE(identical || row >= static_cast<std::size_t>(step) + 1)
      << "a row before the swap at step " << step << " differs: line " << row;
  std::istringstream in(dist);
  std::string line;
  std::getline(in, line);
  long long k = 0;
  int before = -1;
  int at = -1;
  while (std::getline(in, line)) {
    const std::size_t a = line.rfind(',');
    const std::size_t b = line.rfind(',', a - 1);
    const int v = std::stoi(line.substr(b + 1, a - b - 1));
    if (k == step - 1) before = v;
    if (k == step) at = v;
    ++k;
  }
  EXPECT_EQ(before, from);
  EXPECT_EQ(at, to);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      monitor_log, m,
      std::regex("swap at t = [0-9.]+ s \\(step [0-9]+\\): [a-z-]+ -> [a-z-]+, \\|du1\\| ([0-9.e+-]+) \\(max of the "
                 "100 steps before [0-9.e+-]+, ratio [0-9.e+-]+; max after ([0-9.e+-]+)\\), peak \\|s2\\| ([0-9.e+-]+)")))
      << monitor_log;
  EXPECT_LE(std::stod(m[1]), 0.1) << m[0];  // the verdict's u1 continuity bound, at the swap ...
  EXPECT_LE(std::stod(m[2]), 0.1) << m[0];  // ... and in the steps after it
  // The verdict's bound on s2 after a swap holds once the run has settled on the surface; a swap
  // during the transient peaks higher, in sim as here (sim with the swap to hover as an event:
  // peak |s2| 0.027 at step 2468, 3.2e-4 at 3000, 5e-5 at 4000), and when the swap comes depends
  // on the machine's speed: the telemetry comparison below covers the early ones.
  if (step >= 3000) {
    EXPECT_LE(std::stod(m[3]), 0.01) << m[0];
  }
  // The re-synced state is that of a process that never died: after the swap the run follows
  // the in-process one (a standby re-synced from step k/2 instead differs by 0.02 m/s^2 in u1).
  const double worst = MaxDifference(dist, sim, {"x", "y", "z", "theta", "s2", "u1"});
  EXPECT_LE(worst, 1e-6) << "after the swap the run departs from sim's";
  std::printf("[ re-synced swap ] at step %lld, |du1| %s; whole telemetry byte-identical to sim: %s "
              "(max difference in x, y, z, theta, s2, u1: %.3g)\n", step, m[1].str().c_str(),
              identical ? "yes" : ("no, from line " + std::to_string(row)).c_str(), worst);
}

}  // namespace quadsmc::testing
