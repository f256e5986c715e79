#pragma once
/// The scheduling of a role process in real-time mode (docs/distributed.md, "Real-time
/// scheduling"). A 2-core machine shared with anything CPU-bound (a compiler, another run) delays
/// a normally scheduled plant or controller by whole scheduler slices (several ms) and the step
/// misses its 1 ms deadline; a SCHED_FIFO thread preempts every normal one at once.
#include <string>

namespace quadsmc::runtime {

/// What EnterRealtime did, as the one line the node prints.
struct SchedulingResult {
  bool realtime{false};  // SCHED_FIFO is in effect
  std::string message;
};

/// Makes the calling thread SCHED_FIFO at `priority` (1..99; 0: normal scheduling) with
/// SCHED_RESET_ON_FORK, and its timer slack 1 us (a normal thread's default 50 us is added to
/// every sleep). Threads created afterwards inherit the policy: call it before the DDS
/// participant, so Cyclone's receive and event threads run at the same priority. Without the
/// permission (no CAP_SYS_NICE, RLIMIT_RTPRIO too low, a container without real-time runtime)
/// nothing changes but the timer slack and the message says so; it never fails the caller.
SchedulingResult EnterRealtime(int priority);

/// The same for every thread of this process that exists now (0 = normal scheduling: nothing
/// changes). Cyclone creates its threads with explicit (normal) scheduling instead of inheriting,
/// so the Bus calls this once its participant exists; returns how many threads were changed.
int PromoteAllThreads(int priority);

/// The priority of `role` for a configured base: the critical path (plant, controllers) gets
/// `base`, the rest (feeders that run a window ahead, the monitor that polls in batches) one less,
/// so they never delay a step but are not starved by normal processes either. 0 stays 0.
int RolePriority(int role, int base);

}  // namespace quadsmc::runtime
