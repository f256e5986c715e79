#include "security_command.hpp"

#include <iostream>

namespace quadsmc::cli {
namespace {
constexpr int kBadInput = 2;
constexpr int kRuntime = 3;
}  // namespace

void AddSecurityCommand(CLI::App* app, SecurityCommand* cmd) {
  cmd->command = app->add_subcommand("security", "DDS Security: keys, certificates and permissions");
  cmd->command->require_subcommand(1);
  cmd->init = cmd->command->add_subcommand(
      "init",
      "Create an Identity CA, a Permissions CA, one identity per role (plant, guidance, "
      "disturbance, controller, monitor, tool), a strict governance and least-privilege "
      "permissions, all signed, in DIR (uses openssl)");
  cmd->init->add_option("dir", cmd->options.dir, "directory to create (absent or empty)")
      ->required();
  cmd->init->add_flag("--force", cmd->options.force,
                      "replace DIR if it already holds a quadsmc security directory");
  cmd->init->add_option("--years", cmd->options.years,
                        "validity of certificates and grants from now, in years")
      ->capture_default_str();
  cmd->init->add_option("--openssl", cmd->options.openssl, "the openssl program")
      ->capture_default_str();
  cmd->init->footer(
      "Layout: DIR/{identity_ca.pem,permissions_ca.pem,governance.p7s}, "
      "DIR/<identity>/{cert.pem,key.pem,permissions.p7s}, DIR/ca/ (CA keys). "
      "Exit codes: 0 created, 2 bad input (DIR not empty, bad option), "
      "3 runtime failure (openssl missing or failing, DIR not writable).");
}

int RunSecurity(const SecurityCommand& cmd) {
  if (cmd.init == nullptr || !*cmd.init) return kBadInput;
  try {
    security::InitSecurity(cmd.options, &std::cerr);
    return 0;
  } catch (const security::SecurityError& e) {
    std::cerr << "quadsmc security init: error: " << e.what() << '\n';
    return e.exit_code();
  } catch (const std::exception& e) {
    std::cerr << "quadsmc security init: error: " << e.what() << '\n';
    return kRuntime;
  }
}

}  // namespace quadsmc::cli
