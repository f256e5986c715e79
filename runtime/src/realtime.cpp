#include "quadsmc/runtime/realtime.hpp"

#include <sched.h>
#include <sys/prctl.h>

#include <dirent.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

#include "quadsmc/runtime/node.hpp"

namespace quadsmc::runtime {

int RolePriority(int role, int base) {
  if (base <= 0) return 0;
  if (role == kPlant || role == kController) return base;
  return base > 1 ? base - 1 : 1;
}

int PromoteAllThreads(int priority) {
  if (priority <= 0) return 0;
  DIR* d = ::opendir("/proc/self/task");
  if (d == nullptr) return 0;
  sched_param sp{};
  sp.sched_priority = priority;
  int changed = 0;
  while (const dirent* e = ::readdir(d)) {
    const int tid = std::atoi(e->d_name);
    if (tid > 0 && ::sched_setscheduler(tid, SCHED_FIFO | SCHED_RESET_ON_FORK, &sp) == 0) ++changed;
  }
  ::closedir(d);
  return changed;
}

SchedulingResult EnterRealtime(int priority) {
  SchedulingResult r;
  ::prctl(PR_SET_TIMERSLACK, 1000UL, 0UL, 0UL, 0UL);  // 1 us, inherited by new threads
  if (priority <= 0) {
    r.message = "normal scheduling (scenario.realtime_priority: 0)";
    return r;
  }
  sched_param sp{};
  sp.sched_priority = priority;
  if (::sched_setscheduler(0, SCHED_FIFO | SCHED_RESET_ON_FORK, &sp) == 0) {
    r.realtime = true;
    r.message = "SCHED_FIFO priority " + std::to_string(priority);
    return r;
  }
  const int err = errno;
  r.message = "real-time scheduling not permitted (SCHED_FIFO priority " + std::to_string(priority) +
              ": " + std::strerror(err) +
              "); continuing with normal scheduling, so steps may miss their deadline on a busy "
              "machine (grant CAP_SYS_NICE or RLIMIT_RTPRIO, or set scenario.realtime_priority: 0)";
  return r;
}

}  // namespace quadsmc::runtime
