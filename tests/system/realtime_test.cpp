// Real-time scheduling of the role processes (runtime/realtime.hpp): the priorities by role, that
// every thread gets SCHED_FIFO (also one created with explicit normal scheduling, as Cyclone
// creates its receive threads), and the clear message and normal scheduling when not permitted.
// Each case runs in a forked child, so the test process keeps its own scheduling.
#include "quadsmc/runtime/realtime.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <functional>

#include "quadsmc/runtime/node.hpp"

namespace quadsmc::runtime {
namespace {

/// Runs `body` in a child; its return value is the child's exit code (0 = the checks held).
int InChild(const std::function<int()>& body) {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(body());
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100;
}

TEST(RealtimeScheduling, CriticalPathGetsTheBaseTheOthersOneLess) {
  EXPECT_EQ(RolePriority(kPlant, 20), 20);
  EXPECT_EQ(RolePriority(kController, 20), 20);
  EXPECT_EQ(RolePriority(kGuidance, 20), 19);
  EXPECT_EQ(RolePriority(kDisturbance, 20), 19);
  EXPECT_EQ(RolePriority(kMonitor, 20), 19);
  EXPECT_EQ(RolePriority(kMonitor, 1), 1);
  EXPECT_EQ(RolePriority(kPlant, 0), 0);
  EXPECT_EQ(RolePriority(kMonitor, 0), 0);
}

TEST(RealtimeScheduling, PriorityZeroLeavesNormalScheduling) {
  EXPECT_EQ(InChild([] {
    const SchedulingResult r = EnterRealtime(0);
    if (r.realtime || r.message.rfind("normal scheduling", 0) != 0) return 1;  // and nothing refused
    return ::sched_getscheduler(0) == SCHED_OTHER ? 0 : 2;
  }), 0);
}

struct Parked {
  std::atomic<bool> stop{false};
  std::atomic<pid_t> tid{0};
};
void* Park(void* arg) {
  auto* p = static_cast<Parked*>(arg);
  p->tid = ::gettid();
  while (!p->stop.load()) ::usleep(1000);
  return nullptr;
}

TEST(RealtimeScheduling, EveryThreadIsPromotedWhenPermitted) {
  if (::geteuid() != 0) GTEST_SKIP() << "needs CAP_SYS_NICE (run as root)";
  EXPECT_EQ(InChild([] {
    const SchedulingResult r = EnterRealtime(7);
    if (!r.realtime || ::sched_getscheduler(0) != (SCHED_FIFO | SCHED_RESET_ON_FORK)) return 1;
    // A thread created with explicit normal scheduling does not inherit the policy...
    pthread_attr_t attr;
    ::pthread_attr_init(&attr);
    ::pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
    ::pthread_attr_setschedpolicy(&attr, SCHED_OTHER);
    sched_param none{};
    ::pthread_attr_setschedparam(&attr, &none);
    Parked parked;
    pthread_t t;
    if (::pthread_create(&t, &attr, Park, &parked) != 0) return 2;
    while (parked.tid.load() == 0) ::usleep(1000);
    // (the kernel's view: glibc's pthread_getschedparam returns what pthread_create was given)
    if (::sched_getscheduler(parked.tid) != SCHED_OTHER) return 3;
    // ...until PromoteAllThreads: both threads of the process.
    const int changed = PromoteAllThreads(7);
    const int policy = ::sched_getscheduler(parked.tid);
    sched_param sp{};
    ::sched_getparam(parked.tid, &sp);
    parked.stop = true;
    ::pthread_join(t, nullptr);
    if (changed != 2) return 4;
    return (policy & ~SCHED_RESET_ON_FORK) == SCHED_FIFO && sp.sched_priority == 7 ? 0 : 5;
  }), 0);
}

TEST(RealtimeScheduling, NotPermittedSaysSoAndContinuesWithNormalScheduling) {
  EXPECT_EQ(InChild([] {
    // Without CAP_SYS_NICE and with RLIMIT_RTPRIO 0 (an ordinary user's default).
    const rlimit none{0, 0};
    if (::setrlimit(RLIMIT_RTPRIO, &none) != 0) return 1;
    if (::geteuid() == 0 && ::setuid(65534) != 0) return 2;
    const SchedulingResult r = EnterRealtime(20);
    if (r.realtime) return 3;
    if (r.message.find("real-time scheduling not permitted") == std::string::npos) return 4;
    if (r.message.find("continuing with normal scheduling") == std::string::npos) return 5;
    if (PromoteAllThreads(20) != 0) return 6;
    return ::sched_getscheduler(0) == SCHED_OTHER ? 0 : 7;
  }), 0);
}

}  // namespace
}  // namespace quadsmc::runtime
