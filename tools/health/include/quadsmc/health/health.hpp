#pragma once
/// Command-line health monitoring of a running distributed simulation (any machine of the DDS
/// domain): `quadsmc list | status | top | echo | hz | doctor`. Everything is discovered through
/// DDS (built-in topics and the processes' own Status heartbeats); no access to the launcher.
namespace quadsmc::health {

/// Exit codes of the health verbs (also printed by `quadsmc <verb> --help`).
namespace health_exit {
inline constexpr int kOk = 0;        // everything OK (list: something found; echo/hz/top: ran)
inline constexpr int kWarn = 1;      // status/doctor: at least one WARN, no ERROR/STALE
inline constexpr int kBadArgs = 2;   // bad command line
inline constexpr int kRuntime = 3;   // DDS could not be joined (config, participant index, ...)
inline constexpr int kError = 4;     // status/doctor: at least one ERROR or STALE
inline constexpr int kNothing = 5;   // no quadsmc process (list/status/doctor) or no writer/sample
                                     // (echo/hz) within --timeout
}  // namespace health_exit

}  // namespace quadsmc::health
