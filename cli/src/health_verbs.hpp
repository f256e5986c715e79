#pragma once
/// The health verbs on the command line: `quadsmc list | status | top | echo | hz | doctor`
/// (the reports themselves are the health library's, quadsmc/health/).
namespace quadsmc::app {

/// True when `verb` is one of list, status, top, echo, hz, doctor.
bool IsHealthVerb(const char* verb);

/// Parses a health verb's arguments and runs it; argv[0] is the verb ("status", ...). Returns
/// one of the health_exit codes (quadsmc/health/health.hpp).
int HealthMain(int argc, char** argv);

}  // namespace quadsmc::app
