#pragma once
/// Child processes of the launchers (`quadsmc launch`, `quadsmc agent`): started with fork +
/// execv and PR_SET_PDEATHSIG(SIGKILL), so that a child never outlives its parent, even one
/// killed with SIGKILL.
#include <sys/types.h>

#include <string>
#include <vector>

namespace quadsmc::launch {

class Subprocess {
 public:
  /// Starts `exe` with `argv` (argv[0] included). When exec fails the child prints
  /// "<who>cannot exec EXE: REASON" on stderr and exits with code 127. Throws std::runtime_error
  /// when fork fails.
  static Subprocess Start(const std::string& exe, const std::vector<std::string>& argv,
                          const std::string& who = "");

  [[nodiscard]] pid_t pid() const { return pid_; }
  /// False once Poll or Wait has reaped it.
  [[nodiscard]] bool alive() const { return alive_; }
  /// The wait status (sys/wait.h) once reaped.
  [[nodiscard]] int status() const { return status_; }
  /// Reaps it if it has ended (never blocks); returns alive(). Also notes whether it is stopped
  /// (SIGSTOP) or was continued since.
  bool Poll();
  /// Whether it is stopped now (as of the last Poll), and since when (steady clock seconds).
  [[nodiscard]] bool stopped() const { return stopped_; }
  [[nodiscard]] double stopped_since_s() const { return stopped_since_s_; }
  /// Blocks until it has ended and reaps it.
  void Wait();
  /// Sends `sig` while it is alive.
  void Signal(int sig) const;
  /// "exited with code N" / "was killed by signal N (Name)" once reaped.
  [[nodiscard]] std::string Describe() const;

 private:
  explicit Subprocess(pid_t pid) : pid_(pid), alive_(true) {}
  pid_t pid_{-1};
  bool alive_{false};
  int status_{0};
  bool stopped_{false};
  double stopped_since_s_{0};
};

/// SIGTERM to every live one, SIGKILL to whatever still runs after `grace_s`; reaps them all.
void StopAll(const std::vector<Subprocess*>& children, double grace_s);

/// Waits up to `wait_s` for `child` to exit by itself (a recorder drains until the writers are
/// gone), then stops it as StopAll does (SIGTERM first: a recorder then closes its file).
void FinishThenStop(Subprocess* child, double wait_s);

/// "exited with code N" / "was killed by signal N (Name)" / "stopped" for a wait status.
[[nodiscard]] std::string DescribeWaitStatus(int status);
/// The directory of /proc/self/exe (where the quadsmc-<role> executables are).
[[nodiscard]] std::string ExecutableDir();

}  // namespace quadsmc::launch
