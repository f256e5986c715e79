#include "quadsmc/launch/subprocess.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace quadsmc::launch {

Subprocess Subprocess::Start(const std::string& exe, const std::vector<std::string>& argv,
                             const std::string& who) {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the parent died before prctl took effect
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    ::execv(exe.c_str(), args.data());
    std::fprintf(stderr, "%scannot exec %s: %s\n", who.c_str(), exe.c_str(), std::strerror(errno));
    ::_exit(127);
  }
  return Subprocess(pid);
}

bool Subprocess::Poll() {
  while (alive_) {
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG | WUNTRACED | WCONTINUED) != pid_) break;
    if (WIFSTOPPED(st)) {
      if (!stopped_) {
        stopped_since_s_ = std::chrono::duration<double>(
            std::chrono::steady_clock::now().time_since_epoch()).count();
      }
      stopped_ = true;
    } else if (WIFCONTINUED(st)) {
      stopped_ = false;
    } else {
      status_ = st;
      alive_ = false;
      stopped_ = false;
    }
  }
  return alive_;
}

void Subprocess::Wait() {
  if (alive_ && ::waitpid(pid_, &status_, 0) == pid_) {
    alive_ = false;
    stopped_ = false;
  }
}

void Subprocess::Signal(int sig) const {
  if (alive_) ::kill(pid_, sig);
}

std::string Subprocess::Describe() const { return DescribeWaitStatus(status_); }

void FinishThenStop(Subprocess* child, double wait_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_s);
  while (child->Poll() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  StopAll({child}, 2.0);
}

void StopAll(const std::vector<Subprocess*>& children, double grace_s) {
  for (const Subprocess* c : children) c->Signal(SIGTERM);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(grace_s);
  auto any_alive = [&] {
    bool alive = false;
    for (Subprocess* c : children) alive = c->Poll() || alive;
    return alive;
  };
  while (any_alive() && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  for (const Subprocess* c : children) c->Signal(SIGKILL);
  for (Subprocess* c : children) c->Wait();
}

std::string DescribeWaitStatus(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    return std::string("was killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  }
  return "stopped";
}

std::string ExecutableDir() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) throw std::runtime_error("cannot resolve /proc/self/exe");
  std::string p(buf, static_cast<std::size_t>(n));
  return p.substr(0, p.rfind('/'));
}

}  // namespace quadsmc::launch
