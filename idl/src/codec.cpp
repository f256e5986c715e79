#include "quadsmc/msg/codec.hpp"

#include <cmath>

namespace quadsmc::msg {

namespace {

// Collects the first non-finite field of a message; fields are checked in declaration order.
class FiniteCheck {
 public:
  FiniteCheck(const char* message, std::string* reason) : message_(message), reason_(reason) {}

  FiniteCheck& operator()(const char* field, double value) {
    Field(nullptr, field, value);
    return *this;
  }

  FiniteCheck& Wrench(const char* group, const quadsmc_msg_Wrench& w) {
    Field(group, "tau_d1", w.tau_d1);
    Field(group, "tau_d2", w.tau_d2);
    Field(group, "tau_d3", w.tau_d3);
    Field(group, "tau_d4", w.tau_d4);
    Field(group, "fx", w.fx);
    Field(group, "fy", w.fy);
    Field(group, "fz", w.fz);
    return *this;
  }

  void Fail(const std::string& text) {
    if (ok_) {
      ok_ = false;
      if (reason_ != nullptr) {
        *reason_ = std::string(message_) + "." + text;
      }
    }
  }

  [[nodiscard]] bool ok() const { return ok_; }

 private:
  // Builds the reason string only on failure, so a valid message costs no allocation.
  void Field(const char* group, const char* field, double value) {
    if (!ok_ || std::isfinite(value)) {
      return;
    }
    ok_ = false;
    if (reason_ == nullptr) {
      return;
    }
    std::string name = group != nullptr ? std::string(group) + "." + field : std::string(field);
    const char* kind = "nan";
    if (!std::isnan(value)) {
      kind = value > 0 ? "+inf" : "-inf";
    }
    *reason_ = std::string(message_) + "." + name + ": not finite (" + kind + ")";
  }

  const char* message_;
  std::string* reason_;
  bool ok_{true};
};

quadsmc_msg_Wrench EncodeWrench(const Wrench& w) {
  quadsmc_msg_Wrench m{};
  m.tau_d1 = w.tau_d1;
  m.tau_d2 = w.tau_d2;
  m.tau_d3 = w.tau_d3;
  m.tau_d4 = w.tau_d4;
  m.fx = w.fx;
  m.fy = w.fy;
  m.fz = w.fz;
  return m;
}

Wrench DecodeWrench(const quadsmc_msg_Wrench& m) {
  Wrench w;
  w.tau_d1 = m.tau_d1;
  w.tau_d2 = m.tau_d2;
  w.tau_d3 = m.tau_d3;
  w.tau_d4 = m.tau_d4;
  w.fx = m.fx;
  w.fy = m.fy;
  w.fz = m.fz;
  return w;
}

}  // namespace

// --------------------------------------------------------------------------------- PlantState

quadsmc_msg_PlantState Encode(const PlantState& in, std::int32_t vehicle_id, double t) {
  quadsmc_msg_PlantState m{};
  m.vehicle_id = vehicle_id;
  m.tick = in.tick;
  m.t = t;
  m.x = in.x;
  m.y = in.y;
  m.z = in.z;
  m.vx = in.vx;
  m.vy = in.vy;
  m.vz = in.vz;
  m.theta = in.theta;
  m.theta_rate = in.theta_rate;
  m.psi = in.psi;
  m.psi_rate = in.psi_rate;
  return m;
}

AppliedCommand AppliedOf(const quadsmc_msg_PlantState& in) {
  AppliedCommand a;
  a.variant = in.applied_variant;
  a.command.tick = in.tick - 1;
  a.command.yaw_rate = in.applied_yaw_rate;
  a.command.forward_accel = in.applied_forward_accel;
  a.command.tau1 = in.applied_tau1;
  a.command.tau3 = in.applied_tau3;
  a.command.tau4 = in.applied_tau4;
  return a;
}

void SetApplied(const AppliedCommand& applied, quadsmc_msg_PlantState* out) {
  out->applied_variant = applied.variant;
  out->applied_yaw_rate = applied.command.yaw_rate;
  out->applied_forward_accel = applied.command.forward_accel;
  out->applied_tau1 = applied.command.tau1;
  out->applied_tau3 = applied.command.tau3;
  out->applied_tau4 = applied.command.tau4;
}

bool Decode(const quadsmc_msg_PlantState& in, PlantState* out, std::string* reason) {
  FiniteCheck check("PlantState", reason);
  check("t", in.t)("x", in.x)("y", in.y)("z", in.z)("vx", in.vx)("vy", in.vy)("vz", in.vz)(
      "theta", in.theta)("theta_rate", in.theta_rate)("psi", in.psi)("psi_rate", in.psi_rate);
  if (!check.ok()) {
    return false;
  }
  out->tick = in.tick;
  out->x = in.x;
  out->y = in.y;
  out->z = in.z;
  out->vx = in.vx;
  out->vy = in.vy;
  out->vz = in.vz;
  out->theta = in.theta;
  out->theta_rate = in.theta_rate;
  out->psi = in.psi;
  out->psi_rate = in.psi_rate;
  return true;
}

// ---------------------------------------------------------------------------------- Reference

quadsmc_msg_Reference Encode(const Reference& in, std::int32_t vehicle_id, double t) {
  quadsmc_msg_Reference m{};
  m.vehicle_id = vehicle_id;
  m.tick = in.tick;
  m.t = t;
  m.vx = in.vx;
  m.vy = in.vy;
  m.ax = in.ax;
  m.ay = in.ay;
  m.psi = in.psi;
  m.psi_rate = in.psi_rate;
  m.psi_accel = in.psi_accel;
  m.theta = in.theta;
  m.theta_rate = in.theta_rate;
  m.theta_accel = in.theta_accel;
  return m;
}

bool Decode(const quadsmc_msg_Reference& in, Reference* out, std::string* reason) {
  FiniteCheck check("Reference", reason);
  check("t", in.t)("vx", in.vx)("vy", in.vy)("ax", in.ax)("ay", in.ay)("psi", in.psi)(
      "psi_rate", in.psi_rate)("psi_accel", in.psi_accel)("theta", in.theta)(
      "theta_rate", in.theta_rate)("theta_accel", in.theta_accel);
  if (!check.ok()) {
    return false;
  }
  out->tick = in.tick;
  out->vx = in.vx;
  out->vy = in.vy;
  out->ax = in.ax;
  out->ay = in.ay;
  out->psi = in.psi;
  out->psi_rate = in.psi_rate;
  out->psi_accel = in.psi_accel;
  out->theta = in.theta;
  out->theta_rate = in.theta_rate;
  out->theta_accel = in.theta_accel;
  return true;
}

// -------------------------------------------------------------------------------- Disturbance

quadsmc_msg_Disturbance Encode(const DisturbanceSample& in, std::int32_t vehicle_id, double t) {
  quadsmc_msg_Disturbance m{};
  m.vehicle_id = vehicle_id;
  m.tick = in.tick;
  m.t = t;
  m.start = EncodeWrench(in.start);
  m.mid = EncodeWrench(in.mid);
  m.end = EncodeWrench(in.end);
  return m;
}

bool Decode(const quadsmc_msg_Disturbance& in, DisturbanceSample* out, std::string* reason) {
  FiniteCheck check("Disturbance", reason);
  check("t", in.t).Wrench("start", in.start).Wrench("mid", in.mid).Wrench("end", in.end);
  if (!check.ok()) {
    return false;
  }
  out->tick = in.tick;
  out->start = DecodeWrench(in.start);
  out->mid = DecodeWrench(in.mid);
  out->end = DecodeWrench(in.end);
  return true;
}

// ------------------------------------------------------------------------------------ Command

quadsmc_msg_Command Encode(const Command& in, std::int32_t vehicle_id, std::int32_t variant,
                           double t) {
  quadsmc_msg_Command m{};
  m.vehicle_id = vehicle_id;
  m.tick = in.tick;
  m.t = t;
  m.variant = variant;
  m.yaw_rate = in.yaw_rate;
  m.forward_accel = in.forward_accel;
  m.tau1 = in.tau1;
  m.tau3 = in.tau3;
  m.tau4 = in.tau4;
  return m;
}

bool Decode(const quadsmc_msg_Command& in, Command* out, std::string* reason) {
  FiniteCheck check("Command", reason);
  check("t", in.t)("yaw_rate", in.yaw_rate)("forward_accel", in.forward_accel)("tau1", in.tau1)(
      "tau3", in.tau3)("tau4", in.tau4);
  if (!check.ok()) {
    return false;
  }
  out->tick = in.tick;
  out->yaw_rate = in.yaw_rate;
  out->forward_accel = in.forward_accel;
  out->tau1 = in.tau1;
  out->tau3 = in.tau3;
  out->tau4 = in.tau4;
  return true;
}

// ---------------------------------------------------------------------------------- Telemetry

quadsmc_msg_Telemetry Encode(const SlidingTelemetry& surfaces, const Command& command,
                             std::int32_t vehicle_id, std::int32_t variant, double t) {
  quadsmc_msg_Telemetry m{};
  m.vehicle_id = vehicle_id;
  m.tick = surfaces.tick;
  m.t = t;
  m.variant = variant;
  m.phase = static_cast<std::int32_t>(surfaces.phase);
  m.x0 = surfaces.x0;
  m.x1 = surfaces.x1;
  m.x2 = surfaces.x2;
  m.z1 = surfaces.z1;
  m.s1 = surfaces.s1;
  m.s2 = surfaces.s2;
  m.s2dot = surfaces.s2dot;
  m.alpha1 = surfaces.alpha1;
  m.u0 = surfaces.u0;
  m.u1 = surfaces.u1;
  m.u1_bar = surfaces.u1_bar;
  m.u1_tilde = surfaces.u1_tilde;
  m.nu = surfaces.nu;
  m.sigma_max = surfaces.sigma_max;
  m.delta1_hat = surfaces.delta1_hat;
  m.delta2_hat = surfaces.delta2_hat;
  m.d2 = surfaces.d2;
  m.yaw_rate = command.yaw_rate;
  m.forward_accel = command.forward_accel;
  m.tau1 = command.tau1;
  m.tau3 = command.tau3;
  m.tau4 = command.tau4;
  return m;
}

bool Decode(const quadsmc_msg_Telemetry& in, SlidingTelemetry* surfaces, Command* command,
            std::string* reason) {
  FiniteCheck check("Telemetry", reason);
  check("t", in.t)("x0", in.x0)("x1", in.x1)("x2", in.x2)("z1", in.z1)("s1", in.s1)("s2", in.s2)(
      "s2dot", in.s2dot)("alpha1", in.alpha1)("u0", in.u0)("u1", in.u1)("u1_bar", in.u1_bar)(
      "u1_tilde", in.u1_tilde)("nu", in.nu)("sigma_max", in.sigma_max)("delta1_hat", in.delta1_hat)(
      "delta2_hat", in.delta2_hat)("d2", in.d2)("yaw_rate", in.yaw_rate)(
      "forward_accel", in.forward_accel)("tau1", in.tau1)("tau3", in.tau3)("tau4", in.tau4);
  if (check.ok() && (in.phase < static_cast<std::int32_t>(Phase::kPreliminary) ||
                     in.phase > static_cast<std::int32_t>(Phase::kTerminal))) {
    check.Fail("phase: out of range 0..2 (got " + std::to_string(in.phase) + ")");
  }
  if (!check.ok()) {
    return false;
  }
  surfaces->tick = in.tick;
  surfaces->x0 = in.x0;
  surfaces->x1 = in.x1;
  surfaces->x2 = in.x2;
  surfaces->z1 = in.z1;
  surfaces->s1 = in.s1;
  surfaces->s2 = in.s2;
  surfaces->s2dot = in.s2dot;
  surfaces->alpha1 = in.alpha1;
  surfaces->u0 = in.u0;
  surfaces->u1 = in.u1;
  surfaces->u1_bar = in.u1_bar;
  surfaces->u1_tilde = in.u1_tilde;
  surfaces->nu = in.nu;
  surfaces->sigma_max = in.sigma_max;
  surfaces->delta1_hat = in.delta1_hat;
  surfaces->delta2_hat = in.delta2_hat;
  surfaces->d2 = in.d2;
  surfaces->phase = static_cast<Phase>(in.phase);
  command->tick = in.tick;
  command->yaw_rate = in.yaw_rate;
  command->forward_accel = in.forward_accel;
  command->tau1 = in.tau1;
  command->tau3 = in.tau3;
  command->tau4 = in.tau4;
  return true;
}

}  // namespace quadsmc::msg
