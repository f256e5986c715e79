#pragma once
/// The scenario: one YAML file describes the whole system. Strict: unknown keys, missing keys,
/// wrong types and out-of-range values are all reported together, each as
///   FILE:LINE:COL: key.path: message
/// (or "--set key=value: key.path: message" for a command-line override).
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/controller/amsmc.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/monitor/monitor.hpp"
#include "quadsmc/plant/plant.hpp"

namespace quadsmc::app {

enum class RunMode { kLockstep, kRealtime };

struct ScenarioBlock {
  std::string name{"paper"};
  std::uint64_t random_seed{1};
  std::int64_t tick_ns{1000000};  // base period h [ns]
  double duration_s{30.0};        // simulated window [s]
  std::int32_t vehicle_id{1};
  RunMode mode{RunMode::kLockstep};
  double speed_factor{1.0};       // realtime mode: simulated seconds per wall second
  template <class A>
  void Visit(A& a) {
    static constexpr EnumName<RunMode> kModes[] = {{"lockstep", RunMode::kLockstep},
                                                   {"realtime", RunMode::kRealtime}};
    a("name", name);
    a("random_seed", random_seed);
    a("tick_ns", tick_ns);
    a("duration_s", duration_s);
    a("vehicle_id", vehicle_id);
    a.Enum("mode", mode, kModes);
    a("speed_factor", speed_factor);
  }
};

/// Initial condition in the paper's terms (Section V): p(0), theta(0), psi(0) and the chained
/// x1(0), x2(0); the world velocity follows from the reference at t0 (E24).
struct InitialBlock {
  std::array<double, 3> position{{2.5, 0.0, 6.0}};  // [m]
  double theta{0.2617993877991494};                 // [rad]
  double psi{-0.7853981633974483};                  // [rad]
  double x1{0.5};                                   // [m/s]
  double x2{0.5};                                   // [m/s]
  double vz{0.0};                                   // [m/s]
  double theta_rate{0.0};                           // [rad/s]
  double psi_rate{0.0};                             // [rad/s] (Level D)
  template <class A>
  void Visit(A& a) {
    a("position", position);
    a("theta", theta);
    a("psi", psi);
    a("x1", x1);
    a("x2", x2);
    a("vz", vz);
    a("theta_rate", theta_rate);
    a("psi_rate", psi_rate);
  }
};

/// Distributed-run settings (ignored by the in-process runner).
struct DdsBlock {
  std::int32_t domain{0};          // DDS domain id; launches are isolated by a discovery tag
  std::int32_t window{64};         // guidance/disturbance publish up to this many steps ahead
  double watchdog_s{2.0};          // lockstep: wall seconds without progress before a named error
  double discovery_timeout_s{15.0};  // wall seconds to wait for every role to match
  double failover_timeout_s{0.1};    // wait for the active controller before a standby takes over
  std::int32_t invalid_hold_steps{10};  // plant: hold the last valid command this many steps
  std::string discovery{"unicast"};  // multi-host: "unicast" (peer list) or "multicast" (SPDP)
  template <class A>
  void Visit(A& a) {
    a("domain", domain);
    a("window", window);
    a("watchdog_s", watchdog_s);
    a("discovery_timeout_s", discovery_timeout_s);
    a("failover_timeout_s", failover_timeout_s);
    a("invalid_hold_steps", invalid_hold_steps);
    a("discovery", discovery);
  }
};

/// One scheduled swap: the named variant takes over at t_s, i.e. at the definite step t_s / h.
struct ScheduleEntry {
  double t_s{0};        // (0, duration_s], a whole number of tick_ns steps, strictly increasing
  std::string variant;  // a variant name (controller/variants.hpp)
  template <class A>
  void Visit(A& a) {
    a("t_s", t_s);
    a("variant", variant);
  }
};

/// The `variants:` block: the controller variants run hot, the one active at t0, a reproducible
/// swap schedule, and every variant's parameters (controller::VariantsParams, same level).
/// A scheduled variant that is neither `initial` nor a standby is added to the hot set
/// automatically, after the standbys (in order of first appearance), so that it tracks the plant
/// from t0 and takes over aligned; `Scenario::HotVariants()` gives the resulting set.
struct VariantsBlock {
  controller::VariantKind initial{controller::VariantKind::kAmsmcSsosm};
  std::vector<std::string> standbys{"hover"};  // hot standbys; order = failover priority
  std::vector<ScheduleEntry> schedule;
  controller::VariantsParams params;
  template <class A>
  void Visit(A& a) {
    using controller::VariantKind;
    static constexpr EnumName<VariantKind> kVariants[] = {
        {"amsmc-ssosm", VariantKind::kAmsmcSsosm}, {"amsmc-fosm", VariantKind::kAmsmcFosm},
        {"amsmc-sta", VariantKind::kAmsmcSta},     {"pid", VariantKind::kPid},
        {"hover", VariantKind::kHover}};
    a.Enum("initial", initial, kVariants);
    a("standbys", standbys);
    a("schedule", schedule);
    params.Visit(a);  // bumpless, fosm, sta, pid, hover
  }
};

/// A validated swap of the schedule.
struct SwapAt {
  Tick step{0};
  controller::VariantKind to{controller::VariantKind::kAmsmcSsosm};
};

/// DDS Security: `dir` written by `quadsmc security init DIR`; empty: security off.
struct SecurityBlock {
  std::string dir;
  template <class A>
  void Visit(A& a) {
    a("dir", dir);
  }
};

/// One machine of a multi-host run (docs/multihost.md).
struct HostEntry {
  std::string name;       // used by `placement` and `quadsmc agent --host NAME`
  std::string address;    // IPv4 address the other hosts reach it at (unicast discovery peer)
  std::string interface;  // network interface DDS uses on that host; "" = the one with `address`
  template <class A>
  void Visit(A& a) {
    a("name", name);
    a("address", address);
    a("interface", interface);
  }
};

/// Where a hot controller variant runs.
struct ControllerPlacement {
  std::string variant;  // one of Scenario::HotVariants()
  std::string host;     // a hosts[].name
  template <class A>
  void Visit(A& a) {
    a("variant", variant);
    a("host", host);
  }
};

/// Which host runs which process. With `hosts: []` every field must be empty ("" / []): the
/// local launcher runs everything on this machine.
struct PlacementBlock {
  std::string plant;
  std::string guidance;
  std::string disturbance;
  std::string monitor;
  std::vector<ControllerPlacement> controllers;  // every hot variant exactly once
  template <class A>
  void Visit(A& a) {
    a("plant", plant);
    a("guidance", guidance);
    a("disturbance", disturbance);
    a("monitor", monitor);
    a("controllers", controllers);
  }
};

struct Scenario {
  std::string source;        // file path
  std::string config_hash;   // FNV-1a 64 of the effective YAML (after --set), hex
  std::string effective_yaml;
  ScenarioBlock scenario;
  plant::PlantParams plant;
  InitialBlock initial;
  guidance::GuidanceParams guidance;
  disturbance::DisturbanceParams disturbance;
  controller::AmsmcParams controller;
  monitor::MonitorParams monitor;
  VariantsBlock variants;
  DdsBlock dds;
  SecurityBlock security;
  std::vector<HostEntry> hosts;  // empty: single machine (the local launcher)
  PlacementBlock placement;

  [[nodiscard]] double dt() const { return static_cast<double>(scenario.tick_ns) * 1e-9; }
  [[nodiscard]] Tick last_tick() const;  // steps 0..last_tick are logged
  [[nodiscard]] double TimeOf(Tick k) const { return quadsmc::TimeOf(k, scenario.tick_ns); }
  [[nodiscard]] controller::VehicleConstants vehicle() const;
  [[nodiscard]] PlantState InitialPlantState() const;
  /// initial, the standbys, then the scheduled variants not among them (validated: no repeats).
  [[nodiscard]] std::vector<controller::VariantKind> HotVariants() const;
  /// The host entry named `name`, nullptr if none.
  [[nodiscard]] const HostEntry* HostNamed(const std::string& name) const;
  /// The schedule as steps, in order.
  [[nodiscard]] std::vector<SwapAt> SwapSchedule() const;
};

/// The name of a controller variant's wire id ("amsmc-ssosm" for 0), "variant N" when unknown
/// (for the tools, which see ids in Status and Telemetry).
[[nodiscard]] std::string VariantNameOfId(std::int32_t id);

/// Loads, applies "key.path=value" overrides, decodes strictly and validates.
/// Throws ConfigError whose what() holds every problem, one per line.
Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides = {});

}  // namespace quadsmc::app
