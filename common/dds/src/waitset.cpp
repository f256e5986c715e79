#include "quadsmc/dds/waitset.hpp"

#include <dds/dds.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <mutex>
#include <system_error>
#include <thread>

namespace quadsmc::dds {

namespace {

dds_duration_t ToDds(Duration d) {
  return d == kInfinite ? DDS_INFINITY : static_cast<dds_duration_t>(d.count());
}

}  // namespace

// ----------------------------------------------------------------------------- guard condition

GuardCondition::GuardCondition()
    : entity_(
          Check(dds_create_guardcondition(DDS_CYCLONEDDS_HANDLE), "dds_create_guardcondition")) {}

void GuardCondition::Trigger() {
  Check(dds_set_guardcondition(entity_.handle(), true), "dds_set_guardcondition");
}

void GuardCondition::Reset() {
  Check(dds_set_guardcondition(entity_.handle(), false), "dds_set_guardcondition");
}

bool GuardCondition::triggered() const {
  bool value = false;
  Check(dds_read_guardcondition(entity_.handle(), &value), "dds_read_guardcondition");
  return value;
}

// ----------------------------------------------------------------------------------- waitset

WaitSet::WaitSet()
    : waitset_(Check(dds_create_waitset(DDS_CYCLONEDDS_HANDLE), "dds_create_waitset")) {}

Handle WaitSet::AttachReadCondition(const ReaderBase& reader) {
  Entity condition(
      Check(dds_create_readcondition(reader.handle(), DDS_ANY_STATE), "dds_create_readcondition"));
  const Handle h = condition.handle();
  Check(dds_waitset_attach(waitset_.handle(), h, static_cast<dds_attach_t>(h)),
        "dds_waitset_attach", "read condition");
  read_conditions_.push_back(std::move(condition));
  attached_.push_back(h);
  return h;
}

Handle WaitSet::AttachStatusCondition(Handle entity, std::uint32_t status_mask) {
  Check(dds_set_status_mask(entity, status_mask), "dds_set_status_mask");
  Check(dds_waitset_attach(waitset_.handle(), entity, static_cast<dds_attach_t>(entity)),
        "dds_waitset_attach", "status condition");
  attached_.push_back(entity);
  return entity;
}

Handle WaitSet::Attach(const GuardCondition& guard) {
  Check(dds_waitset_attach(waitset_.handle(), guard.handle(),
                           static_cast<dds_attach_t>(guard.handle())),
        "dds_waitset_attach", "guard condition");
  attached_.push_back(guard.handle());
  return guard.handle();
}

Handle WaitSet::AttachShutdown() {
  const Handle guard = ShutdownGuard();
  Check(dds_waitset_attach(waitset_.handle(), guard, static_cast<dds_attach_t>(guard)),
        "dds_waitset_attach", "shutdown guard");
  attached_.push_back(guard);
  return guard;
}

void WaitSet::Detach(Handle attached) {
  Check(dds_waitset_detach(waitset_.handle(), attached), "dds_waitset_detach");
  attached_.erase(std::remove(attached_.begin(), attached_.end(), attached), attached_.end());
  read_conditions_.erase(
      std::remove_if(read_conditions_.begin(), read_conditions_.end(),
                     [attached](const Entity& e) { return e.handle() == attached; }),
      read_conditions_.end());
}

std::size_t WaitSet::Wait(Duration timeout, std::vector<Handle>* triggered) {
  // Capacity for every attachment (at least one slot), so no trigger is dropped.
  const std::size_t capacity = std::max<std::size_t>(attached_.size(), 1);
  std::array<dds_attach_t, 16> small{};
  std::vector<dds_attach_t> large;
  dds_attach_t* xs = small.data();
  if (capacity > small.size()) {
    large.resize(capacity);
    xs = large.data();
  }
  const dds_return_t rc =
      Check(dds_waitset_wait(waitset_.handle(), xs, capacity, ToDds(timeout)), "dds_waitset_wait");
  const std::size_t n = std::min(static_cast<std::size_t>(rc), capacity);
  triggered->resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    (*triggered)[i] = static_cast<Handle>(xs[i]);
  }
  return n;
}

std::vector<Handle> WaitSet::Wait(Duration timeout) {
  std::vector<Handle> triggered;
  Wait(timeout, &triggered);
  return triggered;
}

// ------------------------------------------------------------------------- shutdown signals

namespace {

std::atomic<bool> g_shutdown_requested{false};
// Written by the signal handler (async-signal-safe: write(2) on a non-blocking pipe).
std::atomic<int> g_signal_pipe_write{-1};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free);

std::once_flag g_guard_once;
dds_entity_t g_guard = 0;
std::once_flag g_install_once;

dds_entity_t Guard() {
  std::call_once(g_guard_once, [] {
    // Library-owned and never deleted: it lives as long as the process.
    g_guard = Check(dds_create_guardcondition(DDS_CYCLONEDDS_HANDLE), "dds_create_guardcondition",
                    "shutdown guard");
  });
  return g_guard;
}

extern "C" void OnShutdownSignal(int signo) {
  const int saved_errno = errno;
  if (g_shutdown_requested.exchange(true)) {
    // Second signal: the clean path is stuck; take the default action (terminate).
    std::signal(signo, SIG_DFL);
    std::raise(signo);
  } else {
    const int fd = g_signal_pipe_write.load();
    if (fd >= 0) {
      const char byte = 1;
      const ssize_t ignored = write(fd, &byte, 1);
      static_cast<void>(ignored);
    }
  }
  errno = saved_errno;
}

// dds_set_guardcondition takes mutexes, so it must not run in the handler: this thread turns
// the handler's pipe byte into the guard trigger.
void WatchSignalPipe(int read_fd, dds_entity_t guard) {
  for (;;) {
    char byte = 0;
    const ssize_t n = read(read_fd, &byte, 1);
    if (n == 1) {
      static_cast<void>(dds_set_guardcondition(guard, true));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      return;
    }
  }
}

}  // namespace

Handle ShutdownGuard() { return Guard(); }

void InstallSignalHandlers() {
  std::call_once(g_install_once, [] {
    const dds_entity_t guard = Guard();
    int fds[2] = {-1, -1};
    if (pipe2(fds, O_CLOEXEC) != 0) {
      throw std::system_error(errno, std::generic_category(), "pipe2 for the signal handler");
    }
    if (fcntl(fds[1], F_SETFL, O_NONBLOCK) != 0) {
      throw std::system_error(errno, std::generic_category(), "fcntl O_NONBLOCK");
    }
    g_signal_pipe_write.store(fds[1]);
    std::thread(WatchSignalPipe, fds[0], guard).detach();

    struct sigaction action {};
    action.sa_handler = OnShutdownSignal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESTART;
    for (const int signo : {SIGINT, SIGTERM}) {
      if (sigaction(signo, &action, nullptr) != 0) {
        throw std::system_error(errno, std::generic_category(), "sigaction");
      }
    }
  });
}

bool ShutdownRequested() noexcept { return g_shutdown_requested.load(); }

void RequestShutdown() {
  g_shutdown_requested.store(true);
  Check(dds_set_guardcondition(Guard(), true), "dds_set_guardcondition", "shutdown guard");
}

void ClearShutdownRequest() {
  g_shutdown_requested.store(false);
  Check(dds_set_guardcondition(Guard(), false), "dds_set_guardcondition", "shutdown guard");
}

}  // namespace quadsmc::dds
