// quadsmc: the one user command. Exit codes:
//   0 the run's verdict passes (or the command succeeded)
//   1 the run finished but its verdict fails
//   2 bad input: command line or configuration (every problem listed, nothing run)
//   3 runtime failure (I/O, figures, a process or DDS error)
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <iostream>

#include "quadsmc/sim/runner.hpp"
#include "quadsmc/config/scenario.hpp"
#ifdef QUADSMC_HAVE_DDS
#include "health_verbs.hpp"
#include "quadsmc/launch/agent.hpp"
#include "quadsmc/launch/launch.hpp"
#include "quadsmc/launch/multihost.hpp"
#include "security_command.hpp"
#include "quadsmc/launch/swap.hpp"
#endif

namespace {
using quadsmc::app::Scenario;

struct SimArgs {
  std::string config;
  std::string out;
  std::vector<std::string> sets;
  bool no_figures{false};
  bool print_config{false};
};

int RunSim(const SimArgs& a) {
  Scenario sc = quadsmc::app::LoadScenario(a.config, a.sets);
  if (a.print_config) {
    std::cout << sc.effective_yaml << '\n';
    return 0;
  }
  quadsmc::app::MakeDirs(a.out);
  std::fprintf(stderr, "sim: %s (config %s, hash %s), %lld steps of %g s\n",
               sc.scenario.name.c_str(), a.config.c_str(), sc.config_hash.c_str(),
               static_cast<long long>(sc.last_tick()), sc.dt());
  const std::string csv = a.out + "/telemetry.csv";
  quadsmc::app::RunResult res;
  {
    quadsmc::monitor::TelemetryWriter writer(csv);
    const auto t0 = std::chrono::steady_clock::now();
    auto last_print = t0;
    res = quadsmc::app::RunInProcess(sc, &writer, [&](quadsmc::Tick k, quadsmc::Tick n) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_print > std::chrono::seconds(1)) {
        last_print = now;
        std::fprintf(stderr, "sim: step %lld/%lld (%.0f%%)\n", static_cast<long long>(k),
                     static_cast<long long>(n), 100.0 * static_cast<double>(k) / static_cast<double>(n));
      }
    });
    writer.Flush();
  }
  const quadsmc::app::RunStats stats;
  quadsmc::app::WriteSummary(a.out + "/summary.json", sc, res, stats);
  std::vector<std::string> figs;
  if (!a.no_figures) figs = quadsmc::app::RenderFigures(a.out);
  quadsmc::app::PrintReport(sc, res, stats, a.out, figs);
  return res.verdict.pass ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
#ifdef QUADSMC_HAVE_DDS
  // list, status, top, echo, hz, doctor: health monitoring (exit codes in health.hpp).
  if (argc > 1 && quadsmc::app::IsHealthVerb(argv[1])) {
    return quadsmc::app::HealthMain(argc - 1, argv + 1);
  }
#endif
  CLI::App app{"quadsmc: adaptive multiple-surface SMC guidance of a quadrotor, simulated"};
  app.require_subcommand(1);
  app.footer("Exit codes: 0 pass/ok, 1 verdict failed, 2 bad input, 3 runtime failure; the health "
             "verbs: 0 OK, 1 WARN, 2 bad arguments, 3 DDS not joined, 4 ERROR/STALE, 5 nothing found.");

  SimArgs sim;
  CLI::App* sim_cmd = app.add_subcommand("sim", "Run a scenario in one process");
  sim_cmd->add_option("config", sim.config, "scenario YAML")->required();
  sim_cmd->add_option("--out", sim.out, "output directory (telemetry.csv, summary.json, figures)");
  sim_cmd->add_option("--set", sim.sets, "override a config value: key.path=value (repeatable)");
  sim_cmd->add_flag("--no-figures", sim.no_figures, "skip rendering fig2..fig5");
  sim_cmd->add_flag("--print-config", sim.print_config, "print the effective config and exit");

#ifdef QUADSMC_HAVE_DDS
  quadsmc::app::LaunchArgs launch;
  CLI::App* launch_cmd =
      app.add_subcommand("launch", "Run a scenario distributed: one OS process per role over DDS");
  launch_cmd->add_option("config", launch.config, "scenario YAML")->required();
  launch_cmd->add_option("--out", launch.out, "output directory (written by the monitor)");
  launch_cmd->add_option("--set", launch.sets, "override a config value: key.path=value (repeatable)");
  launch_cmd->add_option("--tag", launch.tag, "discovery tag (default: a fresh one per launch; "
                         "with hosts: the agents' tag, \"quadsmc\")");
  launch_cmd->add_option("--host", launch.host, "with hosts: this machine's hosts[].name "
                         "(default: the host whose address is local)");
  launch_cmd->add_option("--print-dds-config", launch.print_dds_config,
                         "with hosts: print the Cyclone DDS XML of host NAME and exit");
  launch_cmd->add_option("--firewall", launch.firewall,
                         "with --print-dds-config HOST: print the firewall commands for HOST instead "
                         "(nft: nftables, bare Debian 12 included)");
  quadsmc::app::AgentArgs agent;  // docs/multihost.md
  CLI::App* agent_cmd = app.add_subcommand(
      "agent", "Multi-host runs: start and stop this host's processes for quadsmc launch");
  agent_cmd->add_option("config", agent.config, "scenario YAML with hosts: (same file on every host)")
      ->required();
  agent_cmd->add_option("--host", agent.host, "this machine's hosts[].name")->required();
  agent_cmd->add_option("--tag", agent.tag, "discovery tag (default \"quadsmc\")");
  agent_cmd->footer("Runs until SIGINT/SIGTERM. Exit codes: 0 stopped, 2 bad input (also: the host's "
                    "address or interface is not on this machine, or another agent already serves the "
                    "host on this domain and tag), 3 DDS error.");
  launch_cmd->footer("Exit codes: 0 pass, 1 verdict fails, 2 bad input, 3 a role died or stalled "
                     "(named on stderr), 130 interrupted.");
  quadsmc::app::SwapArgs swap;
  CLI::App* swap_cmd = app.add_subcommand(
      "swap", "Swap the active controller variant of a running launch at one definite step");
  swap_cmd->add_option("variant", swap.variant, "amsmc-ssosm, amsmc-fosm, amsmc-sta, pid or hover")
      ->required();
  swap_cmd->add_option("--at-step", swap.at_step, "effective step (default: as soon as possible)");
  swap_cmd->add_option("--timeout", swap.timeout_s, "seconds to wait for the plant's answer");
  swap_cmd->add_option("--tag", swap.tag, "the launch's discovery tag (printed by launch; with --config, "
                       "the multi-host run's, default quadsmc)");
  swap_cmd->add_option("--config", swap.config,
                       "a multi-host run's config (hosts:): join it with this machine's generated DDS "
                       "config (as launch --print-dds-config HOST); --tag is then the run's tag");
  swap_cmd->add_option("--host", swap.host, "with --config: this machine's hosts[].name (default: by address)");
  swap_cmd->add_option("--set", swap.sets, "with --config: override a config value as the run does");
  CLI::Option* swap_domain = swap_cmd->add_option("--domain", swap.domain, "DDS domain id");
  swap_cmd->add_option("--vehicle", swap.vehicle, "vehicle id");
  swap_cmd->footer("Exit codes: 0 done, 1 refused (reason printed), 2 bad arguments, 3 no answer.");
  quadsmc::app::SecurityCommand security;  // security init DIR (security_command.cpp)
  quadsmc::app::AddSecurityCommand(&app, &security);
  // Listed here for --help only: main() hands these verbs to HealthMain before parsing.
  const char* health_group = "Health monitoring (any host of the domain; `quadsmc VERB --help`)";
  const std::pair<const char*, const char*> health_verbs[] = {
      {"list", "Every quadsmc process in the domain: role, variant, vehicle, host, pid, version, uptime"},
      {"status", "One health level per process and per vehicle, with reasons (exit 0 only when all OK)"},
      {"top", "Live table of topics and processes, refreshed every second (q quits)"},
      {"echo", "Print the samples of a topic (--csv, --once, --field F)"},
      {"hz", "Rate and period statistics of a topic, by arrival and by the samples' own steps"},
      {"doctor", "Find and explain what is wrong: missing roles, QoS mismatches, stalls, discovery, clocks"},
  };
  for (const auto& [verb, what] : health_verbs) app.add_subcommand(verb, what)->group(health_group);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  try {
    if (*sim_cmd) {
      if (sim.out.empty() && !sim.print_config) {
        std::cerr << "quadsmc sim: --out DIR is required\n";
        return 2;
      }
      return RunSim(sim);
    }
#ifdef QUADSMC_HAVE_DDS
    if (*launch_cmd && !launch.firewall.empty() && launch.print_dds_config.empty()) {
      std::cerr << "quadsmc launch: --firewall needs --print-dds-config HOST\n";
      return 2;
    }
    if (*launch_cmd && !launch.print_dds_config.empty()) return quadsmc::app::PrintDdsConfig(launch);
    if (*launch_cmd) {
      if (launch.out.empty()) {
        std::cerr << "quadsmc launch: --out DIR is required\n";
        return 2;
      }
      return quadsmc::app::Launch(launch);
    }
    if (*agent_cmd) return quadsmc::app::RunAgent(agent);
    if (*swap_cmd) {
      swap.domain_given = swap_domain->count() > 0;
      return quadsmc::app::Swap(swap);
    }
    if (*security.command) return quadsmc::app::RunSecurity(security);
#endif
  } catch (const quadsmc::ConfigError& e) {
    std::cerr << e.what();
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "quadsmc: " << e.what() << '\n';
    return 3;
  }
  return 2;
}
