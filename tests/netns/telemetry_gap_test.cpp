// The monitor's rows without Telemetry (monitor/assembler.hpp), without DDS or namespaces: the
// logic behind Netns.LinkDownForGood... (a controller lost with its host leaves steps whose
// Telemetry never comes; the monitor logs them from what the plant published).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "quadsmc/monitor/assembler.hpp"
#include "quadsmc/monitor/monitor.hpp"

namespace quadsmc::monitor {
namespace {

constexpr std::int64_t kTickNs = 1000000;  // 1 ms

StateSample State(Tick k, std::int32_t active, std::int32_t applied) {
  StateSample s;
  s.state.tick = k;
  s.state.x = 0.01 * static_cast<double>(k);
  s.state.z = 6.0;
  s.active_variant = active;
  s.applied_variant = applied;
  s.applied.tick = k - 1;
  s.applied.forward_accel = 100.0 + static_cast<double>(k);  // recognisable per step
  s.applied.tau1 = 9.81;
  return s;
}

SlidingTelemetry Surfaces(Tick k, std::int32_t variant) {
  SlidingTelemetry s;
  s.tick = k;
  s.s2 = 1e-4 * static_cast<double>(variant + 1);
  s.u1 = 0.5;
  return s;
}

Command Cmd(Tick k) {
  Command c;
  c.tick = k;
  c.forward_accel = 0.5;
  c.tau1 = 9.81;
  return c;
}

TEST(TelemetryGap, CompleteRowsLeaveInStepOrderWithTheAppliedVariantsTelemetry) {
  RowAssembler rows(2, kTickNs);
  // Out of order; both controllers (0 active, 4 standby) send Telemetry for every step.
  rows.AddTelemetry(4, Surfaces(0, 4), Cmd(0));
  rows.AddDisturbance(1, Wrench{});
  rows.AddState(State(1, 0, 0));
  TelemetryRow row;
  EXPECT_FALSE(rows.PopComplete(&row));
  EXPECT_EQ(rows.awaiting(), Awaiting::kState);
  rows.AddState(State(0, 0, -1));
  rows.AddDisturbance(0, Wrench{});
  std::int32_t v = -1;
  EXPECT_EQ(rows.awaiting(&v), Awaiting::kTelemetry);
  EXPECT_EQ(v, 0);
  rows.AddTelemetry(0, Surfaces(0, 0), Cmd(0));
  EXPECT_EQ(rows.awaiting(), Awaiting::kNothing);
  ASSERT_TRUE(rows.PopComplete(&row));
  EXPECT_EQ(row.state.tick, 0);
  EXPECT_EQ(row.variant, 0);
  EXPECT_DOUBLE_EQ(row.surfaces.s2, 1e-4);  // variant 0's, not the standby's
  EXPECT_FALSE(row.telemetry_missing);
  // Step 1: PlantState(2) says variant 4's Command(1) was applied (a failover at step 1).
  rows.AddTelemetry(0, Surfaces(1, 0), Cmd(1));
  EXPECT_EQ(rows.awaiting(), Awaiting::kNextState);
  rows.AddState(State(2, 4, 4));
  EXPECT_EQ(rows.awaiting(&v), Awaiting::kTelemetry);
  EXPECT_EQ(v, 4);
  rows.AddTelemetry(4, Surfaces(1, 4), Cmd(1));
  ASSERT_TRUE(rows.PopComplete(&row));
  EXPECT_EQ(row.variant, 4);
  EXPECT_DOUBLE_EQ(row.surfaces.s2, 5e-4);
  // The last step logs the active variant's Telemetry (nothing is applied after it).
  rows.AddDisturbance(2, Wrench{});
  rows.AddTelemetry(4, Surfaces(2, 4), Cmd(2));
  ASSERT_TRUE(rows.PopComplete(&row));
  EXPECT_DOUBLE_EQ(row.t, 2e-3);
  EXPECT_EQ(rows.awaiting(), Awaiting::kDone);
  EXPECT_FALSE(rows.PopComplete(&row));
  EXPECT_EQ(rows.rows_without_telemetry(), 0);
}

TEST(TelemetryGap, ARowIsGivenUpOnlyOnceThePlantIsPastItAndUsesTheAppliedCommand) {
  RowAssembler rows(10, kTickNs);
  rows.AddState(State(0, 0, -1));
  rows.AddDisturbance(0, Wrench{1.5, 0, 0, 0, 0, 0, 0});
  TelemetryRow row;
  EXPECT_FALSE(rows.PopWithoutTelemetry(&row)) << "PlantState(1) (the applied command) is missing";
  // A real-time miss: Command(0) was held (-1); the row logs the active variant (0).
  rows.AddState(State(1, 0, -1));
  EXPECT_FALSE(rows.TelemetryPassed(0));
  ASSERT_TRUE(rows.PopWithoutTelemetry(&row));
  EXPECT_TRUE(row.telemetry_missing);
  EXPECT_EQ(row.state.tick, 0);
  EXPECT_EQ(row.variant, 0);
  EXPECT_EQ(row.command.tick, 0);
  EXPECT_DOUBLE_EQ(row.command.forward_accel, 101.0);  // PlantState(1).applied_forward_accel
  EXPECT_DOUBLE_EQ(row.disturbance.tau_d1, 1.5);
  EXPECT_TRUE(std::isnan(row.surfaces.s2));
  EXPECT_TRUE(std::isnan(row.surfaces.x0));
  EXPECT_TRUE(std::isnan(row.surfaces.sigma_max));
  // A later Telemetry of the same writer: the one of step 1 can never come.
  rows.AddState(State(2, 0, 0));
  rows.AddDisturbance(1, Wrench{});
  rows.AddTelemetry(0, Surfaces(2, 0), Cmd(2));
  EXPECT_TRUE(rows.TelemetryPassed(0));
  EXPECT_FALSE(rows.TelemetryPassed(4));
  ASSERT_TRUE(rows.PopWithoutTelemetry(&row));
  EXPECT_EQ(row.state.tick, 1);
  ASSERT_EQ(rows.ranges_without_telemetry().size(), 1u);
  EXPECT_EQ(rows.ranges_without_telemetry()[0].first, 0);
  EXPECT_EQ(rows.ranges_without_telemetry()[0].last, 1);
  // Step 2 is complete: it leaves normally, never "without".
  rows.AddState(State(3, 0, 0));
  rows.AddDisturbance(2, Wrench{});
  EXPECT_FALSE(rows.PopWithoutTelemetry(&row));
  ASSERT_TRUE(rows.PopComplete(&row));
  EXPECT_FALSE(row.telemetry_missing);
  EXPECT_EQ(rows.rows_without_telemetry(), 2);
}

TEST(TelemetryGap, TheLastStepWithoutTelemetryHasNoAppliedCommand) {
  RowAssembler rows(0, kTickNs);
  rows.AddState(State(0, 0, -1));
  rows.AddDisturbance(0, Wrench{});
  TelemetryRow row;
  ASSERT_TRUE(rows.PopWithoutTelemetry(&row));
  EXPECT_TRUE(std::isnan(row.command.forward_accel));
  EXPECT_EQ(rows.awaiting(), Awaiting::kDone);
}

/// A synthetic converging run through the judge, steps [gap_from, gap_from + gap) without
/// telemetry, a swap 0 -> 4 right after the gap when `swap`.
MonitorState Fly(Tick gap_from, Tick gap, bool swap) {
  MonitorParams c;
  c.max_reaching_time_s = 1.0;
  const Monitor judge(c);
  MonitorState st;
  for (Tick k = 0; k <= 3000; ++k) {
    const double t = static_cast<double>(k) * 1e-3;
    PlantState p;
    p.tick = k;
    p.z = 6.0 - t * 1e-3;
    Command cmd;
    cmd.tick = k;
    const std::int32_t variant = swap && k >= gap_from + gap ? 4 : 0;
    if (k >= gap_from && k < gap_from + gap) {
      judge.Step(RowWithoutTelemetry(t, p, cmd, Wrench{}, variant), &st);
      continue;
    }
    TelemetryRow r;
    r.t = t;
    r.state = p;
    r.surfaces.tick = k;
    r.surfaces.s2 = 0.1 * std::exp(-50 * t);
    r.surfaces.x0 = -0.7 * std::exp(-5 * t);
    r.surfaces.x1 = 1e-3 * std::exp(-30 * t);
    r.surfaces.x2 = 1e-3 * std::exp(-30 * t);
    r.surfaces.u1 = 0.3 * std::exp(-t) + (k >= gap_from + gap ? 0.2 : 0.0);  // a step at the gap
    r.command = cmd;
    r.variant = variant;
    judge.Step(r, &st);
  }
  return st;
}

TEST(TelemetryGap, TheJudgeSkipsRowsWithoutTelemetry) {
  const MonitorState full = Fly(0, 0, false);
  const MonitorState gap = Fly(2000, 50, false);
  EXPECT_EQ(gap.m.steps, 3001);
  EXPECT_EQ(gap.m.rows_without_telemetry, 50);
  EXPECT_EQ(full.m.rows_without_telemetry, 0);
  EXPECT_TRUE(gap.m.all_finite) << "NaN of unknown values is not a non-finite value";
  EXPECT_TRUE(std::isfinite(gap.m.rms_s2_after));
  EXPECT_TRUE(std::isfinite(gap.m.max_abs_s2_after_reach));
  EXPECT_DOUBLE_EQ(gap.m.reaching_time_s, full.m.reaching_time_s);
  EXPECT_DOUBLE_EQ(gap.m.z_end, full.m.z_end);
  // The +0.2 jump in u1 sits across the gap: |du1| over a gap is not a per-step difference.
  EXPECT_LT(gap.m.max_du1_after_transient, 0.01);
  MonitorParams c;
  c.max_reaching_time_s = 1.0;
  const Verdict v = Monitor(c).Judge(gap);
  EXPECT_TRUE(v.pass) << (v.failures.empty() ? "" : v.failures[0]);
  // Without the gap the same jump is seen (the check is real).
  const MonitorState jump = Fly(2050, 0, false);
  EXPECT_NEAR(jump.m.max_du1_after_transient, 0.2, 1e-3);
}

TEST(TelemetryGap, ASwapRightAfterAGapHasAnUnknownJump) {
  const MonitorState st = Fly(2000, 50, true);
  ASSERT_EQ(st.m.swaps.size(), 1u);
  EXPECT_EQ(st.m.swaps[0].step, 2050);
  EXPECT_TRUE(std::isnan(st.m.swaps[0].du1_at_swap));
  EXPECT_TRUE(std::isnan(st.m.swaps[0].ratio));
  EXPECT_GE(st.m.swaps[0].resettle_time_s, 0.0);
}

TEST(TelemetryGap, ANonFinitePlantStateInARowWithoutTelemetryIsStillAFailure) {
  const Monitor judge{MonitorParams{}};
  MonitorState st;
  PlantState p;
  p.tick = 7;
  p.vx = std::nan("");
  judge.Step(RowWithoutTelemetry(0.007, p, Command{}, Wrench{}, 0), &st);
  EXPECT_FALSE(st.m.all_finite);
  EXPECT_EQ(st.m.first_nonfinite_step, 7);
}

TEST(TelemetryGap, CompleteRowsKeepTheirFormatAndMissingValuesAreNan) {
  const std::string dir = ::testing::TempDir();
  auto write = [&](const std::string& name, bool with_gap) {
    TelemetryWriter w(dir + "/" + name);
    for (Tick k = 0; k < 3; ++k) {
      PlantState p;
      p.tick = k;
      p.x = 0.1 * static_cast<double>(k);
      if (with_gap && k == 1) {
        Command c;
        c.tau1 = 9.5;
        w.Write(RowWithoutTelemetry(1e-3, p, c, Wrench{}, 0));
        continue;
      }
      TelemetryRow r;
      r.t = 1e-3 * static_cast<double>(k);
      r.state = p;
      r.surfaces.s2 = 0.25;
      r.surfaces.phase = Phase::kTerminal;
      w.Write(r);
    }
    w.Flush();
    std::ifstream in(dir + "/" + name);
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    return lines;
  };
  const std::vector<std::string> a = write("complete.csv", false);
  const std::vector<std::string> b = write("gap.csv", true);
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  EXPECT_EQ(a[0], b[0]);  // header
  EXPECT_EQ(a[1], b[1]);
  EXPECT_EQ(a[3], b[3]);  // the row after the gap is written as before
  EXPECT_EQ(a[1], "0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0.25,0,0,0,0,0,0,0,0,0,0,1,0,0,0,0,0,0,0,0,0,0,1,2,0,0");
  // step,t,x..psi_rate (10 plant values), 17 telemetry values nan, yaw_rate_cmd,tau1..tau4,
  // the disturbance, terminal + phase nan, variant, swap.
  EXPECT_EQ(b[2], "1,0.001,0.1,0,0,0,0,0,0,0,0,0,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,nan,"
                  "nan,nan,nan,nan,nan,0,9.5,0,0,0,0,0,0,0,0,nan,nan,0,0");
  std::istringstream cols(b[2]);
  int n = 0;
  for (std::string f; std::getline(cols, f, ',');) ++n;
  std::istringstream head(b[0]);
  int h = 0;
  for (std::string f; std::getline(head, f, ',');) ++h;
  EXPECT_EQ(n, h);
}

}  // namespace
}  // namespace quadsmc::monitor
