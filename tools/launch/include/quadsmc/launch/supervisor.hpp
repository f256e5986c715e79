#pragma once
/// Supervision of the role processes (docs/faults.md): the restart policy of the `supervision:`
/// block, used by `quadsmc launch` and by each `quadsmc agent`, and the chaos script of the
/// launcher (QUADSMC_CHAOS_SEED): seeded faults, kill -9 or SIGSTOP of a random controller at
/// random steps, reproducible from the seed.
#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/config/scenario.hpp"

namespace quadsmc::launch {

/// Wall seconds to wait before restart number `restarts` + 1 (backoff_s doubled per restart,
/// at most backoff_max_s).
[[nodiscard]] double BackoffS(const config::SupervisionBlock& s, int restarts);

/// What a restarted process announces in its Status detail (QUADSMC_RESTART_NOTE): "restarted
/// 2/10 at 15:02:01 UTC: pid 123 was killed by signal 9 at step 4096".
[[nodiscard]] std::string RestartNote(int restart, const config::SupervisionBlock& s,
                                      const std::string& cause);

/// "15:02:01.234 UTC" (the wall clock, for logs).
[[nodiscard]] std::string UtcNow();

/// One fault of a chaos script.
struct ChaosFault {
  Tick step{0};        // fired once the plant is at this step or later (and the target is up)
  int target{0};       // index of the controller (in the lineup order)
  bool stop{false};    // SIGSTOP (its supervisor kills it after stop_grace_s); else kill -9
};

/// `faults` faults, drawn from `seed` (std::mt19937_64): steps uniform in [last/20, 3*last/4],
/// sorted; target uniform over the `controllers`; kill or stop with equal odds. Same seed, same
/// script.
[[nodiscard]] std::vector<ChaosFault> ChaosScript(std::uint64_t seed, int faults, Tick last,
                                                  int controllers);

}  // namespace quadsmc::launch
