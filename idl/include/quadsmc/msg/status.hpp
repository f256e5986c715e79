#pragma once
/// A C++ view of one Status sample (idl/quadsmc/msg.idl, struct Status): plain values and
/// std::string texts, so that the tools above the message library never touch the generated C
/// struct or its fixed char fields. Nodes publish Status through runtime::Bus; tools read it.
#include <cstdint>
#include <string>

struct quadsmc_msg_Status;

namespace quadsmc::msg {

struct Status {
  std::int32_t vehicle_id{0};
  std::int32_t role{0};    // 0 plant, 1 guidance, 2 disturbance, 3 controller, 4 monitor, 5 tool
  std::int32_t pid{0};
  std::int32_t state{0};   // 0 starting, 1 ready, 2 running, 3 done, 4 failed
  std::int64_t tick{0};
  std::int64_t waiting_tick{-1};
  std::int32_t waiting_role{-1};
  std::int32_t verdict{-1};  // monitor: -1 unknown, 0 fail, 1 pass
  std::int64_t misses{0};
  std::int64_t rejected{0};
  double wall_rate_hz{0};
  std::int32_t variant{-1};
  std::int32_t active{0};
  double uptime_s{0};
  double t{0};
  std::int64_t incompatible_qos{0};
  std::int64_t lost_samples{0};
  std::int64_t deadline_misses{0};
  double waiting_s{0};
  std::int32_t param_changes{0};  // plant: live parameter changes sent
  std::int32_t fleet_vehicles{0};  // a fleet's role: the vehicles it serves (0: not a fleet)
  std::int32_t shard{-1};          // a fleet's controller: its shard
  std::int32_t shards{0};
  std::int32_t lineup{-1};         // a fleet's controller: 0 initial variants, 1.. standbys
  std::string host;
  std::string version;
  std::string config_hash;
  std::string detail;
};

/// The view of a received sample (texts stop at the first NUL or at the field's size).
[[nodiscard]] Status ViewOf(const quadsmc_msg_Status& in);

}  // namespace quadsmc::msg
