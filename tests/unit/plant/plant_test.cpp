// The plant model (3) in Level K and Level D, and the RK4 integrator.
#include "quadsmc/plant/plant.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace quadsmc::plant {
namespace {

PlantParams Nominal(PlantModel m = PlantModel::kLevelK) {
  PlantParams p;
  p.model = m;
  return p;
}

TEST(Plant, HoverHasZeroDerivative) {
  const Plant p(Nominal());
  PlantState s;
  s.z = 6.0;
  Command u;
  u.tau1 = 0.5 * 9.81;  // m g, level attitude
  const PlantDerivative d = p.Derivative(s, u, Wrench{});
  EXPECT_EQ(d.vx, 0.0);
  EXPECT_EQ(d.vy, 0.0);
  EXPECT_EQ(d.vz, 0.0);
  EXPECT_EQ(d.theta_rate, 0.0);
  EXPECT_EQ(d.psi, 0.0);
}

TEST(Plant, ForwardAccelerationActsAlongTheHeading) {
  const Plant p(Nominal());
  PlantState s;
  s.psi = M_PI / 2;
  Command u;
  u.forward_accel = 2.0;
  u.tau1 = 0.5 * 9.81;
  const PlantDerivative d = p.Derivative(s, u, Wrench{});
  EXPECT_NEAR(d.vx, 0.0, 1e-15);
  EXPECT_NEAR(d.vy, 2.0, 1e-15);
}

TEST(Plant, ThrustDisturbanceMapsThroughPitchAndHeading) {
  const Plant p(Nominal());
  PlantState s;
  s.theta = 0.3;
  s.psi = 0.4;
  Wrench w;
  w.tau_d1 = 0.5;
  const PlantDerivative d = p.Derivative(s, Command{}, w);
  // (3): d_x = tau_d1 c_psi s_theta / m, d_y = tau_d1 s_psi s_theta / m, d_z = tau_d1 c_theta / m
  EXPECT_NEAR(d.vx, 0.5 * std::cos(0.4) * std::sin(0.3) / 0.5, 1e-15);
  EXPECT_NEAR(d.vy, 0.5 * std::sin(0.4) * std::sin(0.3) / 0.5, 1e-15);
  EXPECT_NEAR(d.vz, 0.5 * std::cos(0.3) / 0.5 - 9.81, 1e-14);
}

TEST(Plant, Rk4IsExactForConstantPitchMoment) {
  const Plant p(Nominal());
  PlantState s;
  s.theta = 0.1;
  Command u;
  u.tau3 = 3e-4;
  const double h = 1e-3;
  for (int k = 0; k < 1000; ++k) p.Step({u, {}}, h, &s);
  const double alpha = 3e-4 / 1.5e-3;
  EXPECT_NEAR(s.theta, 0.1 + 0.5 * alpha * 1.0, 1e-12);
  EXPECT_NEAR(s.theta_rate, alpha, 1e-12);
  EXPECT_EQ(s.tick, 1000);
}

TEST(Plant, Rk4UsesTheMidAndEndDisturbanceSamples) {
  const Plant p(Nominal());
  PlantState s;
  DisturbanceSample d;
  d.start.tau_d3 = 0.0;
  d.mid.tau_d3 = 1.5e-3;  // theta_ddot = 1 at mid
  d.end.tau_d3 = 3.0e-3;  // theta_ddot = 2 at end: a linear ramp of slope 2
  p.Step({Command{}, d}, 1.0, &s);
  EXPECT_NEAR(s.theta_rate, 1.0, 1e-12);  // integral of 2t over [0, 1]
  EXPECT_NEAR(s.theta, 1.0 / 3.0, 1e-12);  // integral of t^2
}

TEST(Plant, LevelKYawFollowsTheRateCommandExactly) {
  const Plant p(Nominal());
  PlantState s;
  Command u;
  u.yaw_rate = -2.0;
  p.Step({u, {}}, 1e-3, &s);
  EXPECT_NEAR(s.psi, -2e-3, 1e-18);
  EXPECT_EQ(s.psi_rate, -2.0);
}

TEST(Plant, LevelDYawIntegratesTheYawMoment) {
  const Plant p(Nominal(PlantModel::kLevelD));
  PlantState s;
  Command u;
  u.tau4 = 2.8e-3;  // psi_ddot = 1
  u.yaw_rate = 100.0;  // ignored in Level D
  for (int k = 0; k < 100; ++k) p.Step({u, {}}, 1e-2, &s);
  EXPECT_NEAR(s.psi_rate, 1.0, 1e-12);
  EXPECT_NEAR(s.psi, 0.5, 1e-12);
}

TEST(Plant, RejectsNonPositiveMassAndInertia) {
  PlantParams p = Nominal();
  p.mass = 0;
  p.iy = -1;
  const std::vector<FieldError> e = p.Validate();
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].path, "mass");
  EXPECT_EQ(e[1].path, "iy");
  EXPECT_THROW(Plant{p}, ConfigError);
}

}  // namespace
}  // namespace quadsmc::plant
