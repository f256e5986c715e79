// The shadow comparison (monitor/shadow.hpp): per standby, |du1| and |dyaw| of its offer against
// the applied command, now and the largest over the window.
#include "quadsmc/monitor/shadow.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

namespace quadsmc::monitor {
namespace {

Command Cmd(double yaw, double u1) {
  Command c;
  c.yaw_rate = yaw;
  c.forward_accel = u1;
  return c;
}

TEST(Shadow, DeltasAgainstTheAppliedCommandAndTheirWindowMaximum) {
  ShadowTracker tr({0, 4}, 3);  // a window of 3 steps
  const double du1[] = {0.5, 0.1, 0.2, 0.05, 0.01, 0.3};
  const double expect_max[] = {0.5, 0.5, 0.5, 0.2, 0.2, 0.3};
  for (int k = 0; k < 6; ++k) {
    tr.Begin(k, 0, Cmd(1.0, 2.0));
    tr.Offer(4, Cmd(1.0 - 0.1 * k, 2.0 + du1[k]));
    tr.End();
    const ShadowEntry& applied = tr.entries()[0];
    const ShadowEntry& standby = tr.entries()[1];
    EXPECT_TRUE(applied.applied);
    EXPECT_EQ(applied.du1, 0.0);
    EXPECT_FALSE(standby.applied);
    EXPECT_NEAR(standby.du1, du1[k], 1e-12) << "step " << k;
    EXPECT_NEAR(standby.dyaw, 0.1 * k, 1e-12) << "step " << k;
    EXPECT_NEAR(standby.du1_max, expect_max[k], 1e-12) << "step " << k;
  }
}

TEST(Shadow, AMissingOfferIsNanAndLeavesTheMaximumToTheSeenSteps) {
  ShadowTracker tr({0, 4}, 10);
  tr.Begin(0, 0, Cmd(0, 0));
  tr.Offer(4, Cmd(0, 0.25));
  tr.End();
  tr.Begin(1, 0, Cmd(0, 0));  // no offer of variant 4 at step 1
  tr.End();
  EXPECT_FALSE(tr.entries()[1].seen);
  EXPECT_TRUE(std::isnan(tr.entries()[1].du1));
  EXPECT_DOUBLE_EQ(tr.entries()[1].du1_max, 0.25);
  // After a swap the other one is the standby, and an offer of the applied variant is ignored.
  tr.Begin(2, 4, Cmd(0, 1.0));
  tr.Offer(4, Cmd(0, 5.0));
  tr.Offer(0, Cmd(0, 1.5));
  tr.End();
  EXPECT_TRUE(tr.entries()[1].applied);
  EXPECT_EQ(tr.entries()[1].du1, 0.0);
  EXPECT_DOUBLE_EQ(tr.entries()[0].du1, 0.5);
}

TEST(Shadow, WriterNamesTheColumnsByVariantAndWritesNanForMissing) {
  const std::string path = ::testing::TempDir() + "/shadow_writer_test.csv";
  {
    ShadowWriter w(path, {"amsmc-ssosm", "hover"});
    ShadowTracker tr({0, 4}, 5);
    tr.Begin(7, 0, Cmd(0, 1.0));
    tr.Offer(4, Cmd(0.5, 1.25));
    tr.End();
    w.Write(0.007, tr);
    tr.Begin(8, 0, Cmd(0, 1.0));
    tr.End();
    w.Write(0.008, tr);
  }
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(ss.str(),
            "step,t,amsmc-ssosm_du1,amsmc-ssosm_dyaw,amsmc-ssosm_du1_max,amsmc-ssosm_dyaw_max,"
            "amsmc-ssosm_applied,hover_du1,hover_dyaw,hover_du1_max,hover_dyaw_max,hover_applied\n"
            "7,0.007,0,0,0,0,1,0.25,0.5,0.25,0.5,0\n"
            "8,0.008,0,0,0,0,1,nan,nan,0.25,0.5,0\n");
}

}  // namespace
}  // namespace quadsmc::monitor
