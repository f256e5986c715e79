#pragma once
/// The health verbs on the command line: `quadsmc list | status | top | echo | hz | doctor`
/// (the reports themselves are the health library's, quadsmc/health/).
#include <string>

namespace quadsmc::health {
struct CommonArgs;
}

namespace quadsmc::cli {

/// True when `verb` is one of list, status, top, echo, hz, doctor.
bool IsHealthVerb(const char* verb);

/// Parses a health verb's arguments and runs it; argv[0] is the verb ("status", ...). Returns
/// one of the health_exit codes (quadsmc/health/health.hpp).
int HealthMain(int argc, char** argv);

/// --config FILE [--set ...] [--host NAME] of a multi-host run, as the health verbs take it (also
/// `quadsmc record`): fills the DDS join of *args with this host's generated config. Returns an
/// error message for a bad combination, "" otherwise; throws ConfigError for a bad FILE.
std::string JoinMultiHost(::quadsmc::health::CommonArgs* args, const std::string& host,
                          bool domain_given);

}  // namespace quadsmc::cli
