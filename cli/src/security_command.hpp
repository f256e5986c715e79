#pragma once
/// `quadsmc security init DIR [--force] [--years N] [--openssl P]` on the command line (the
/// work is the security library's InitSecurity, quadsmc/security/security.hpp).
#include <CLI/CLI.hpp>

#include "quadsmc/security/security.hpp"

namespace quadsmc::cli {

/// The `security` verb for main.cpp: `security init DIR [--force] [--years N] [--openssl P]`.
struct SecurityCommand {
  CLI::App* command{nullptr};
  CLI::App* init{nullptr};
  security::SecurityInitOptions options;
};
/// Registers `security` (and `security init`) on `app`; `cmd` must outlive parsing.
void AddSecurityCommand(CLI::App* app, SecurityCommand* cmd);
/// Runs the parsed verb; returns the exit code (0 ok, 2 bad input, 3 runtime failure) and prints
/// errors as "quadsmc security init: error: ..." on stderr.
int RunSecurity(const SecurityCommand& cmd);

}  // namespace quadsmc::cli
