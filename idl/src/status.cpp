#include "quadsmc/msg/status.hpp"

#include "quadsmc/msg/codec.hpp"

namespace quadsmc::msg {

Status ViewOf(const quadsmc_msg_Status& in) {
  Status s;
  s.vehicle_id = in.vehicle_id;
  s.role = in.role;
  s.pid = in.pid;
  s.state = in.state;
  s.tick = in.tick;
  s.waiting_tick = in.waiting_tick;
  s.waiting_role = in.waiting_role;
  s.verdict = in.verdict;
  s.misses = in.misses;
  s.rejected = in.rejected;
  s.wall_rate_hz = in.wall_rate_hz;
  s.variant = in.variant;
  s.active = in.active;
  s.uptime_s = in.uptime_s;
  s.t = in.t;
  s.incompatible_qos = in.incompatible_qos;
  s.lost_samples = in.lost_samples;
  s.deadline_misses = in.deadline_misses;
  s.waiting_s = in.waiting_s;
  s.param_changes = in.param_changes;
  s.fleet_vehicles = in.fleet_vehicles;
  s.shard = in.shard;
  s.shards = in.shards;
  s.lineup = in.lineup;
  s.host = GetText(in.host);
  s.version = GetText(in.version);
  s.config_hash = GetText(in.config_hash);
  s.detail = GetText(in.detail);
  return s;
}

}  // namespace quadsmc::msg
