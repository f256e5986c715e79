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


// Plant::Step reuses sin/cos of a stage angle whose bits equal an earlier stage's (and of the
// start state through the thread's memo): the result must be the plain RK4 over Derivative,
// bit for bit, for both models, with the heading constant, turning and at the same angles.
TEST(Plant, StepIsBitForBitTheRk4OfDerivative) {
  for (const PlantModel model : {PlantModel::kLevelK, PlantModel::kLevelD}) {
    PlantParams params;
    params.model = model;
    params.drag = model == PlantModel::kLevelK ? 0.0 : 0.3;
    const Plant p(params);
    for (const double yaw_rate : {0.0, 0.37}) {
      PlantState s{};
      s.theta = 0.2;
      s.psi = 1.1;
      s.psi_rate = model == PlantModel::kLevelD ? 0.4 : 0.0;
      s.vx = 2.0;
      PlantState ref = s;
      Command u{};
      u.yaw_rate = yaw_rate;
      u.forward_accel = 0.5;
      u.tau1 = 5.0;
      u.tau3 = 1e-3;
      u.tau4 = 2e-3;
      const double dt = 1e-3;
      for (int k = 0; k < 200; ++k) {
        DisturbanceSample d{};
        d.start.tau_d1 = 0.1 * k;
        d.mid.tau_d1 = 0.1 * k + 0.05;
        d.end.tau_d1 = 0.1 * k + 0.1;
        d.mid.fy = 0.01;
        p.Step({u, d}, dt, &s);
        // The RK4 written out over the public Derivative (std::sin/std::cos arithmetic).
        auto add = [](const PlantState& y, double h, const PlantDerivative& q) {
          PlantState o = y;
          o.x = y.x + h * q.x;
          o.y = y.y + h * q.y;
          o.z = y.z + h * q.z;
          o.vx = y.vx + h * q.vx;
          o.vy = y.vy + h * q.vy;
          o.vz = y.vz + h * q.vz;
          o.theta = y.theta + h * q.theta;
          o.theta_rate = y.theta_rate + h * q.theta_rate;
          o.psi = y.psi + h * q.psi;
          o.psi_rate = y.psi_rate + h * q.psi_rate;
          return o;
        };
        const PlantDerivative k1 = p.Derivative(ref, u, d.start);
        const PlantDerivative k2 = p.Derivative(add(ref, 0.5 * dt, k1), u, d.mid);
        const PlantDerivative k3 = p.Derivative(add(ref, 0.5 * dt, k2), u, d.mid);
        const PlantDerivative k4 = p.Derivative(add(ref, dt, k3), u, d.end);
        auto comb = [&](double y, double a, double b, double c, double e) {
          return y + (dt / 6.0) * (a + 2.0 * b + 2.0 * c + e);
        };
        PlantState next = ref;
        next.tick = ref.tick + 1;
        next.x = comb(ref.x, k1.x, k2.x, k3.x, k4.x);
        next.y = comb(ref.y, k1.y, k2.y, k3.y, k4.y);
        next.z = comb(ref.z, k1.z, k2.z, k3.z, k4.z);
        next.vx = comb(ref.vx, k1.vx, k2.vx, k3.vx, k4.vx);
        next.vy = comb(ref.vy, k1.vy, k2.vy, k3.vy, k4.vy);
        next.vz = comb(ref.vz, k1.vz, k2.vz, k3.vz, k4.vz);
        next.theta = comb(ref.theta, k1.theta, k2.theta, k3.theta, k4.theta);
        next.theta_rate = comb(ref.theta_rate, k1.theta_rate, k2.theta_rate, k3.theta_rate,
                               k4.theta_rate);
        next.psi = comb(ref.psi, k1.psi, k2.psi, k3.psi, k4.psi);
        next.psi_rate = comb(ref.psi_rate, k1.psi_rate, k2.psi_rate, k3.psi_rate, k4.psi_rate);
        if (model == PlantModel::kLevelK) next.psi_rate = u.yaw_rate;
        ref = next;
        ASSERT_EQ(s.x, ref.x) << k;
        ASSERT_EQ(s.y, ref.y) << k;
        ASSERT_EQ(s.vx, ref.vx) << k;
        ASSERT_EQ(s.vy, ref.vy) << k;
        ASSERT_EQ(s.vz, ref.vz) << k;
        ASSERT_EQ(s.theta, ref.theta) << k;
        ASSERT_EQ(s.psi, ref.psi) << k;
        ASSERT_EQ(s.psi_rate, ref.psi_rate) << k;
      }
    }
  }
}

}  // namespace
}  // namespace quadsmc::plant
