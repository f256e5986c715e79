// Field tables of the wire structs (idl/quadsmc/msg.idl) for echo --field/--csv. When the IDL
// grows a member, add it here: health_tests checks that the tables cover every byte.
#include <charconv>
#include <cstddef>
#include <cstring>

#include "quadsmc/health/health_model.hpp"

namespace quadsmc::health {

std::string Num17(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

namespace {

template <class S, class M>
Field Make(const char* name, std::size_t offset, M S::*) {
  if constexpr (std::is_same_v<M, std::int32_t>) return {name, FieldKind::kI32, offset, 4};
  else if constexpr (std::is_same_v<M, std::int64_t>) return {name, FieldKind::kI64, offset, 8};
  else if constexpr (std::is_same_v<M, double>) return {name, FieldKind::kF64, offset, 8};
  else return {name, FieldKind::kText, offset, sizeof(M)};
}
#define F(S, m) Make<S>(#m, offsetof(S, m), &S::m)

void AddWrench(std::vector<Field>* out, const char* prefix, std::size_t base) {
  using W = quadsmc_msg_Wrench;
  for (Field f : {F(W, tau_d1), F(W, tau_d2), F(W, tau_d3), F(W, tau_d4), F(W, fx), F(W, fy), F(W, fz)}) {
    f.name = std::string(prefix) + "." + f.name;
    f.offset += base;
    out->push_back(f);
  }
}

std::vector<Field> Build(TopicId id) {
  switch (id) {
    case TopicId::kPlantState: {
      using S = quadsmc_msg_PlantState;
      return {F(S, vehicle_id), F(S, tick), F(S, t), F(S, x), F(S, y), F(S, z), F(S, vx),
              F(S, vy), F(S, vz), F(S, theta), F(S, theta_rate), F(S, psi), F(S, psi_rate),
              F(S, active_variant), F(S, applied_variant), F(S, applied_yaw_rate),
              F(S, applied_forward_accel), F(S, applied_tau1), F(S, applied_tau3),
              F(S, applied_tau4), F(S, param_epoch)};
    }
    case TopicId::kReference: {
      using S = quadsmc_msg_Reference;
      return {F(S, vehicle_id), F(S, tick), F(S, t), F(S, vx), F(S, vy), F(S, ax), F(S, ay),
              F(S, psi), F(S, psi_rate), F(S, psi_accel), F(S, theta), F(S, theta_rate),
              F(S, theta_accel)};
    }
    case TopicId::kDisturbance: {
      using S = quadsmc_msg_Disturbance;
      std::vector<Field> out = {F(S, vehicle_id), F(S, tick), F(S, t)};
      AddWrench(&out, "start", offsetof(S, start));
      AddWrench(&out, "mid", offsetof(S, mid));
      AddWrench(&out, "end", offsetof(S, end));
      return out;
    }
    case TopicId::kCommand: {
      using S = quadsmc_msg_Command;
      return {F(S, vehicle_id), F(S, tick), F(S, t), F(S, variant), F(S, yaw_rate),
              F(S, forward_accel), F(S, tau1), F(S, tau3), F(S, tau4)};
    }
    case TopicId::kTelemetry: {
      using S = quadsmc_msg_Telemetry;
      return {F(S, vehicle_id), F(S, tick), F(S, t), F(S, variant), F(S, phase), F(S, x0),
              F(S, x1), F(S, x2), F(S, z1), F(S, s1), F(S, s2), F(S, s2dot), F(S, alpha1),
              F(S, u0), F(S, u1), F(S, u1_bar), F(S, u1_tilde), F(S, nu), F(S, sigma_max),
              F(S, delta1_hat), F(S, delta2_hat), F(S, d2), F(S, yaw_rate),
              F(S, forward_accel), F(S, tau1), F(S, tau3), F(S, tau4)};
    }
    case TopicId::kStatus: {
      using S = quadsmc_msg_Status;
      return {F(S, vehicle_id), F(S, role), F(S, pid), F(S, state), F(S, tick),
              F(S, waiting_tick), F(S, waiting_role), F(S, verdict), F(S, misses),
              F(S, rejected), F(S, wall_rate_hz), F(S, variant), F(S, active), F(S, uptime_s),
              F(S, t), F(S, incompatible_qos), F(S, lost_samples), F(S, deadline_misses), F(S, waiting_s),
              F(S, param_changes), F(S, fleet_vehicles), F(S, shard), F(S, shards), F(S, lineup),
              F(S, host), F(S, version), F(S, config_hash), F(S, detail)};
    }
  }
  return {};
}
#undef F

}  // namespace

const std::vector<Field>& FieldsOf(TopicId id) {
  static const std::map<TopicId, std::vector<Field>> tables = [] {
    std::map<TopicId, std::vector<Field>> m;
    for (TopicId t : kAllTopics) m[t] = Build(t);
    return m;
  }();
  return tables.at(id);
}

std::string FormatField(const void* base, const Field& f) {
  const auto* p = static_cast<const unsigned char*>(base) + f.offset;
  switch (f.kind) {
    case FieldKind::kI32: {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      return std::to_string(v);
    }
    case FieldKind::kI64: {
      std::int64_t v;
      std::memcpy(&v, p, 8);
      return std::to_string(v);
    }
    case FieldKind::kF64: {
      double v;
      std::memcpy(&v, p, 8);
      return Num17(v);
    }
    case FieldKind::kText: {
      std::size_t n = 0;
      while (n < f.size && p[n] != 0) ++n;
      return std::string(reinterpret_cast<const char*>(p), n);
    }
  }
  return "";
}

}  // namespace quadsmc::health
