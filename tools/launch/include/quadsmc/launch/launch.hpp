#pragma once
/// `quadsmc launch`: the five roles as separate OS processes on an isolated loopback domain.
#include <string>
#include <vector>

namespace quadsmc::launch {

struct LaunchArgs {
  std::string config;
  std::string out;
  std::vector<std::string> sets;
  std::string tag;            // discovery tag; empty: a fresh one per launch
  bool progress{true};
  std::string host;              // multi-host: this machine's hosts[].name ("" = by address)
  std::string print_dds_config;  // multi-host: print this host's Cyclone XML and exit
  std::string firewall;          // with print_dds_config: "nft" prints the firewall commands
  bool record{false};            // write OUT/run.mcap with `quadsmc record` instead (every topic)
  bool no_mcap{false};           // no OUT/run.mcap (by default the roles record their samples)
  int shards{1};                 // a fleet (docs/fleet.md): controller processes, each a slice
  bool no_telemetry{false};      // a fleet: no per-vehicle telemetry.csv (verdicts, summaries only)
};

/// Starts plant, guidance, disturbance, controller and monitor; returns the monitor's exit code
/// (0 pass, 1 fail), 2 for bad input, 3 when a role dies or stalls (named on stderr),
/// 130 when interrupted (every child is stopped within 2 s, none is left behind).
int Launch(const LaunchArgs& args);

}  // namespace quadsmc::launch
