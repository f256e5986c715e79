// The scenario's events in process (docs/control-room.md): a swap event is the same swap as in
// variants.schedule; a parameter change takes effect at exactly its step, in every variant, and
// leaves the rows before it untouched; the shadow file does not change the run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../support/paper.hpp"

namespace quadsmc {
namespace {

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The telemetry of the paper scenario with `sets`, as text (and the shadow file when asked).
std::string Telemetry(const std::string& name, const std::vector<std::string>& sets,
                      bool shadow = false) {
  const config::Scenario sc = quadsmc::testing::Paper(sets);
  const std::string path = ::testing::TempDir() + "/events_" + name + ".csv";
  {
    monitor::TelemetryWriter w(path);
    std::unique_ptr<monitor::ShadowWriter> sw;
    if (shadow) {
      sw = std::make_unique<monitor::ShadowWriter>(path + ".shadow", std::vector<std::string>{"a", "b"});
    }
    sim::RunInProcess(sc, &w, {}, nullptr, sw.get());
  }
  return Slurp(path);
}

std::vector<std::string> Rows(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(Events, ASwapEventIsTheSameSwapAsInTheSchedule) {
  const std::string a = Telemetry("swap_event", {"scenario.duration_s=3", "events=[{t_s: 1.5, action: 'swap pid'}]"});
  const std::string b = Telemetry("swap_sched", {"scenario.duration_s=3",
                                                 "variants.schedule=[{t_s: 1.5, variant: pid}]"});
  EXPECT_GT(a.size(), 10000u);
  EXPECT_TRUE(a == b);
  EXPECT_EQ(Rows(a)[1 + 1500].substr(Rows(a)[1 + 1500].size() - 4), ",3,1");  // pid, swap row
}

TEST(Events, AParameterChangeTakesEffectAtItsStepAndNotBefore) {
  const std::vector<std::string> base = {"scenario.duration_s=3"};
  const std::vector<std::string> rows = Rows(Telemetry("base", base));
  std::vector<std::string> sets = base;
  sets.push_back("events=[{t_s: 1.0, action: 'set controller.gamma=200'}]");
  const std::vector<std::string> changed = Rows(Telemetry("gamma", sets));
  ASSERT_EQ(rows.size(), changed.size());
  // Row k logs step k's command: rows 0..999 are the old law's; the change shows from 1000 on.
  for (std::size_t i = 0; i <= 1000; ++i) ASSERT_EQ(rows[i], changed[i]) << "row " << i - 1;
  std::size_t first_diff = 0;
  for (std::size_t i = 1; i < rows.size() && first_diff == 0; ++i) {
    if (rows[i] != changed[i]) first_diff = i - 1;  // the step (row 0 is the header)
  }
  EXPECT_EQ(first_diff, 1000u) << "gamma = 200 must change the command of its step, 1000";
  // The same change written as the initial value differs from row 0 on: the event is not
  // applied from the start.
  EXPECT_NE(Rows(Telemetry("gamma0", {"scenario.duration_s=3", "controller.gamma=200"}))[2], changed[2]);
}

/// The first row (a step) where two telemetry texts differ, or -1.
long FirstDifferentStep(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  for (std::size_t i = 1; i < std::min(a.size(), b.size()); ++i) {
    if (a[i] != b[i]) return static_cast<long>(i) - 1;
  }
  return -1;
}

std::vector<std::string> Fields(const std::string& row) {
  std::vector<std::string> f;
  std::istringstream in(row);
  for (std::string x; std::getline(in, x, ',');) f.push_back(x);
  return f;
}

// Live guidance and disturbance keys as events: the injector and the law are replaced at their
// step, not before, and the logged disturbance is the new one from that step on.
TEST(Events, GuidanceAndDisturbanceChangesTakeEffectAtTheirStep) {
  const std::vector<std::string> base = {"scenario.duration_s=3"};
  const std::vector<std::string> rows = Rows(Telemetry("gd_base", base));
  std::vector<std::string> sets = base;
  sets.push_back("events=[{t_s: 1.0, action: 'set disturbance.tau_d1.0.amplitude=1.0'}]");
  const std::vector<std::string> dist = Rows(Telemetry("gd_dist", sets));
  ASSERT_EQ(rows.size(), dist.size());
  EXPECT_EQ(FirstDifferentStep(rows, dist), 1000);
  const std::vector<std::string> header = Fields(rows[0]);
  const auto col = static_cast<std::size_t>(std::find(header.begin(), header.end(), "tau_d1") - header.begin());
  ASSERT_LT(col, header.size());
  for (const std::size_t row : {1u + 1000u, 1u + 2500u}) {  // twice the amplitude: twice the value
    const double before = std::stod(Fields(rows[row])[col]);
    const double after = std::stod(Fields(dist[row])[col]);
    EXPECT_NEAR(after, 2.0 * before, 1e-12 * std::fabs(before)) << "row " << row;
  }
  sets = base;
  sets.push_back("events=[{t_s: 1.5, action: 'set guidance.constant.vx=2.0'}]");
  const std::vector<std::string> guid = Rows(Telemetry("gd_guid", sets));
  ASSERT_EQ(rows.size(), guid.size());
  EXPECT_EQ(FirstDifferentStep(rows, guid), 1500);
}

TEST(Events, TheShadowFileDoesNotChangeTheRun) {
  const std::vector<std::string> sets = {"scenario.duration_s=2",
                                         "events=[{t_s: 1.0, action: 'swap hover'}]"};
  EXPECT_TRUE(Telemetry("noshadow", sets) == Telemetry("shadow", sets, true));
}

}  // namespace
}  // namespace quadsmc
