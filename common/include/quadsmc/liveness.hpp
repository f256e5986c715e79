#pragma once
/// The liveness protocol of a quadsmc run, in one place: how often every process says it is alive
/// and after how much silence the others stop believing it. The nodes, the launcher, the agents
/// and the health tools all read these; the DDS wrapper's participant leases are part of the same
/// protocol. Wall-clock seconds (never simulation time).
#include <chrono>

namespace quadsmc::liveness {

/// Every role publishes its Status at least this often while it runs (the plant also every
/// kProgressEvery steps); agents and the multi-host launcher beat at the same period.
inline constexpr double kHeartbeatS = 0.25;
/// A peer (a process, an agent, a host) silent for this long is lost: eight missed heartbeats,
/// beyond the multi-host participant lease, so a live process on a loaded machine is not.
inline constexpr double kLostAfterS = 2.0;
/// A process silent for this long (four missed heartbeats) is probably not running: enough for
/// decisions a false alarm does not make wrong (lockstep failover, a monitor giving up on a row).
inline constexpr double kSilentAfterS = 1.0;
/// Within this long of its start a process may not have published a Status yet: only later is a
/// silent or still-starting one worth a report.
inline constexpr double kStartGraceS = 2.0;
/// A controller still stepping but held back (its input late) re-announces itself this often,
/// so that `waiting for ...` in its Status stays current.
inline constexpr double kStalledHeartbeatS = 0.05;

/// DDS participant lease of a single-host (loopback) run: a killed process is dropped after this.
inline constexpr std::chrono::milliseconds kLoopbackLease{2000};
/// DDS participant lease of a multi-host run: shorter than kLostAfterS, so DDS has dropped a lost
/// host's participants by the time the heartbeats declare it lost.
inline constexpr std::chrono::milliseconds kMultiHostLease{1500};

}  // namespace quadsmc::liveness
