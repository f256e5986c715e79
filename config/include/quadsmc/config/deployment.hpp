#pragma once
/// The deployment config: how and where the processes of a distributed run meet (DDS settings,
/// DDS Security, the hosts of a multi-host run and which host runs which process). The in-process
/// simulation never reads it. No component header here.
#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/config/yaml_reader.hpp"

namespace quadsmc::config {

/// Distributed-run settings (ignored by the in-process runner).
struct DdsBlock {
  std::int32_t domain{0};          // DDS domain id (isolation "domain", local launch: 0 = pick a free one)
  std::int32_t window{64};         // guidance/disturbance publish up to this many steps ahead
  double watchdog_s{2.0};          // lockstep: wall seconds without progress before a named error
  double discovery_timeout_s{15.0};  // wall seconds to wait for every role to match
  double failover_timeout_s{0.1};    // wait for the active controller before a standby takes over
  std::int32_t invalid_hold_steps{10};  // plant: hold the last valid command this many steps
  std::string discovery{"unicast"};  // multi-host: "unicast" (peer list) or "multicast" (SPDP)
  /// How a run keeps to itself (docs/interop.md): "tag" = Cyclone's Discovery Tag (only Cyclone
  /// sees the run); "domain" = no tag, the run has a DDS domain id of its own (any RTPS
  /// implementation on that domain joins).
  std::string isolation{"tag"};
  template <class A>
  void Visit(A& a) {
    a("domain", domain);
    a("window", window);
    a("watchdog_s", watchdog_s);
    a("discovery_timeout_s", discovery_timeout_s);
    a("failover_timeout_s", failover_timeout_s);
    a("invalid_hold_steps", invalid_hold_steps);
    a("discovery", discovery);
    a("isolation", isolation);
  }
};

/// DDS Security: `dir` written by `quadsmc security init DIR`; empty: security off.
struct SecurityBlock {
  std::string dir;
  template <class A>
  void Visit(A& a) {
    a("dir", dir);
  }
};

/// Supervision of the role processes by the launcher and by each agent (docs/faults.md): what
/// happens when a process dies (or stays stopped, SIGSTOP) before the run is done. A restart
/// policy is `never` or `on-failure`; only a controller can rejoin a running run (a restarted
/// one comes back as a standby and re-syncs from the applied command and the plant state), so
/// the plant, guidance, disturbance and monitor must be `never`.
struct SupervisionBlock {
  std::string plant{"never"};
  std::string guidance{"never"};
  std::string disturbance{"never"};
  std::string monitor{"never"};
  std::string controller{"on-failure"};
  std::int32_t restart_limit{10};   // restarts per controller variant in one run, then as never
  double backoff_s{0.2};            // wait before a restart, doubled per quick death in a row ...
  double backoff_max_s{2.0};        // ... up to this
  double stop_grace_s{0.5};         // a child stopped (SIGSTOP) this long is killed (then a death)
  template <class A>
  void Visit(A& a) {
    a("plant", plant);
    a("guidance", guidance);
    a("disturbance", disturbance);
    a("monitor", monitor);
    a("controller", controller);
    a("restart_limit", restart_limit);
    a("backoff_s", backoff_s);
    a("backoff_max_s", backoff_max_s);
    a("stop_grace_s", stop_grace_s);
  }
  /// Whether a controller that dies is restarted.
  [[nodiscard]] bool RestartsControllers() const { return controller == "on-failure"; }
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

struct Deployment {
  DdsBlock dds;
  SecurityBlock security;
  SupervisionBlock supervision;
  std::vector<HostEntry> hosts;  // empty: single machine (the local launcher)
  PlacementBlock placement;

  /// The host entry named `name`, nullptr if none.
  [[nodiscard]] const HostEntry* HostNamed(const std::string& name) const;
};

/// Decodes the deployment blocks of `doc` into `out` (problems collected in `doc`).
void ReadDeploymentBlocks(config::Document* doc, Deployment* out);
/// The deployment's own checks: DDS ranges, host names and addresses, and an empty placement
/// when hosts: []. `watchdog_s` bounds; placement against the hot variants is checked by the
/// scenario (it needs the simulation config).
[[nodiscard]] std::vector<FieldError> ValidateDeployment(const Deployment& d);
/// Only the deployment blocks of a scenario file, strictly. Throws ConfigError.
Deployment LoadDeployment(const std::string& path, const std::vector<std::string>& overrides = {});

}  // namespace quadsmc::config
