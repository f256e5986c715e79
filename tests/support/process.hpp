#pragma once
// Test helpers for tests that run the project's executables as real processes: a file's text,
// a process started with its stdout + stderr in a log, its exit code with a hang guard.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace quadsmc::testing {

inline std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Starts argv[0] with `args`, stdout and stderr into `log`.
inline pid_t StartLogged(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Its exit code (128 + signal when killed), or -1 after `timeout_s` (a hang guard: the process
/// is then killed). Sets *pid to -1 once reaped.
inline int WaitExit(pid_t* pid, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  int st = 0;
  while (::waitpid(*pid, &st, WNOHANG) != *pid) {
    if (std::chrono::steady_clock::now() - t0 > std::chrono::duration<double>(timeout_s)) {
      ::kill(*pid, SIGKILL);
      ::waitpid(*pid, &st, 0);
      *pid = -1;
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  *pid = -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

/// A shell command's exit code (-1: not run or killed) and its stdout + stderr.
struct ShellResult {
  int code{-1};
  std::string out;
};
inline ShellResult Shell(const std::string& cmd) {
  ShellResult r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p) != nullptr) r.out += buf;
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

/// Whether `needle` appears in the file `log` within `timeout_s` (a hang guard, polled).
inline bool WaitForText(const std::string& log, const std::string& needle, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::duration<double>(timeout_s)) {
    if (Slurp(log).find(needle) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

/// Kills a process still running when a test leaves early (-1: nothing to do).
struct KillOnExit {
  pid_t pid;
  ~KillOnExit() {
    if (pid > 0 && ::kill(pid, SIGKILL) == 0) ::waitpid(pid, nullptr, 0);
  }
};

}  // namespace quadsmc::testing
