// quadsmc: the one user command. Exit codes:
//   0 the run's verdict passes (or the command succeeded)
//   1 the run finished but its verdict fails
//   2 bad input: command line or configuration (every problem listed, nothing run)
//   3 runtime failure (I/O, figures, a process or DDS error)
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "batch_verbs.hpp"
#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/sim/fleet.hpp"
#include "quadsmc/sim/runner.hpp"
#include "quadsmc/config/scenario.hpp"
#ifdef QUADSMC_HAVE_DDS
#include "health_verbs.hpp"
#include "quadsmc/launch/agent.hpp"
#include "quadsmc/launch/launch.hpp"
#include "quadsmc/launch/multihost.hpp"
#include "security_command.hpp"
#include "quadsmc/launch/swap.hpp"
#include "quadsmc/launch/param_live.hpp"
#include "quadsmc/recorder/inspect.hpp"
#include "quadsmc/recorder/play.hpp"
#include "quadsmc/recorder/record.hpp"
#include "quadsmc/recorder/recorder.hpp"
#include "quadsmc/recorder/replay.hpp"
#endif

namespace {
using quadsmc::config::Scenario;
namespace config = quadsmc::config;

struct SimArgs {
  std::string config;
  std::string out;
  std::vector<std::string> sets;
  bool no_figures{false};
  bool print_config{false};
  bool no_mcap{false};
  std::string mcap_compression{"zstd"};
  std::string events_from;  // a run's summary.json: its events_as_run replace the events
  std::int32_t vehicle{-1};  // a fleet: run only the vehicle with this id (a one-vehicle run)
  int jobs{0};               // a fleet: threads (0: the cores)
};

/// `quadsmc sim` of a fleet (fleet.count > 1, docs/fleet.md): every vehicle in process, per
/// vehicle telemetry and summary, the fleet summary, separation and top view.
int RunFleetSim(const SimArgs& a, const config::Scenario& base) {
  const config::ParsedScenario parsed = config::ParseScenario(a.config);
  std::fprintf(stderr, "sim: fleet of %d vehicles of %s (config %s, hash %s): loading each\n", base.fleet.count,
               base.scenario.name.c_str(), a.config.c_str(), base.config_hash.c_str());
  const std::vector<quadsmc::sim::FleetVehicleRun> vehicles = quadsmc::sim::LoadFleet(parsed, a.sets, base);
  quadsmc::sim::MakeDirs(a.out);
  quadsmc::sim::FleetOptions o;
  o.out = a.out;
  o.jobs = a.jobs;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_print = t0;
  o.progress = [&](std::size_t done, std::size_t n) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_print > std::chrono::seconds(1) || done == n) {
      last_print = now;
      const double el = std::chrono::duration<double>(now - t0).count();
      std::fprintf(stderr, "sim: fleet: %zu/%zu vehicles done (%.0f%%), %.1f s, ETA %.0f s\n", done, n,
                   100.0 * static_cast<double>(done) / static_cast<double>(n), el,
                   el / static_cast<double>(done) * static_cast<double>(n - done));
    }
  };
  const quadsmc::sim::FleetResult r = quadsmc::sim::RunFleet(vehicles, base.fleet, o);
  quadsmc::sim::WriteFleetSummary(a.out, base, r);
  std::vector<std::string> figs;
  if (!a.no_figures) {
    figs.push_back(quadsmc::sim::RenderFleetTopView(a.out, r));
    for (const std::string& f : quadsmc::sim::RenderFigures(a.out + "/vehicles/" + std::to_string(r.vehicles[0].plan.id))) {
      figs.push_back(f);
    }
  }
  quadsmc::sim::PrintFleetReport(base, r, a.out, figs);
  return r.pass ? 0 : 1;
}

int RunSim(const SimArgs& a_in) {
  SimArgs a = a_in;
  if (!a.events_from.empty()) a.sets.push_back(quadsmc::sim::EventsOverrideOf(a.events_from));
  config::Scenario sc = quadsmc::config::LoadScenario(a.config, a.sets);
  if (a.vehicle >= 0) {  // one vehicle of the fleet, as a one-vehicle run (docs/fleet.md)
    const std::vector<config::VehiclePlan> plan =
        config::PlanFleet(sc.fleet, sc.scenario.vehicle_id, sc.initial.position);
    const auto it = std::find_if(plan.begin(), plan.end(), [&](const config::VehiclePlan& p) { return p.id == a.vehicle; });
    if (it == plan.end()) {
      std::cerr << "quadsmc sim: --vehicle " << a.vehicle << ": the fleet of " << a.config << " has ids "
                << plan.front().id << ".." << plan.back().id << "\n";
      return 2;
    }
    std::vector<std::string> sets = a.sets;
    sets.insert(sets.end(), it->overrides.begin(), it->overrides.end());
    sc = quadsmc::config::LoadScenario(a.config, sets);
  } else if (sc.fleet.count > 1 && !a.print_config) {
    if (!a.events_from.empty()) {
      std::cerr << "quadsmc sim: --events-from runs one vehicle's events: add --vehicle ID\n";
      return 2;
    }
    return RunFleetSim(a, sc);
  }
  if (sc.guidance.law == quadsmc::guidance::GuidanceLaw::kFollow && !a.print_config) {
    throw quadsmc::ConfigError(
        a.config + ": guidance.law follow: a follower flies only in its fleet, after its leader (give the law "
        "to a vehicle of fleet.vehicles and run the fleet" +
        std::string(a.vehicle >= 0 ? "; --vehicle " + std::to_string(a.vehicle) + " is a follower" : "") +
        "; docs/fleet.md)\n");
  }
  if (a.print_config) {
    std::cout << sc.effective_yaml << '\n';
    return 0;
  }
  quadsmc::sim::MakeDirs(a.out);
  std::fprintf(stderr, "sim: %s (config %s, hash %s), %lld steps of %g s\n",
               sc.scenario.name.c_str(), a.config.c_str(), sc.config_hash.c_str(),
               static_cast<long long>(sc.last_tick()), sc.dt());
  const std::string csv = a.out + "/telemetry.csv";
  quadsmc::sim::RunResult res;
  quadsmc::sim::SampleObserver* observer = nullptr;
#ifdef QUADSMC_HAVE_DDS
  std::unique_ptr<quadsmc::recorder::RunRecorder> recorder;
  if (!a.no_mcap) {  // run.mcap: every sample of the distributed run's data topics
    quadsmc::record::WriterOptions options;
    if (!quadsmc::record::ParseCompression(a.mcap_compression, &options.compression)) {
      std::cerr << "quadsmc sim: --mcap-compression: '" << a.mcap_compression
                << "' is not zstd or none\n";
      return 2;
    }
    recorder = std::make_unique<quadsmc::recorder::RunRecorder>(a.out + "/run.mcap", sc, options);
    observer = recorder.get();
  }
#endif
  {
    quadsmc::monitor::TelemetryWriter writer(csv);
    // shadow.csv: each standby's offer against the applied command (docs/control-room.md).
    std::unique_ptr<quadsmc::monitor::ShadowWriter> shadow;
    const quadsmc::sim::ControllerLineup lineup = quadsmc::sim::LineupOf(sc);
    if (lineup.variants.size() > 1) {
      shadow = std::make_unique<quadsmc::monitor::ShadowWriter>(a.out + "/shadow.csv", lineup.names);
    }
    const auto t0 = std::chrono::steady_clock::now();
    auto last_print = t0;
    res = quadsmc::sim::RunInProcess(sc, &writer, [&](quadsmc::Tick k, quadsmc::Tick n) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last_print > std::chrono::seconds(1)) {
        last_print = now;
        std::fprintf(stderr, "sim: step %lld/%lld (%.0f%%)\n", static_cast<long long>(k),
                     static_cast<long long>(n), 100.0 * static_cast<double>(k) / static_cast<double>(n));
      }
    }, observer, shadow.get());
    writer.Flush();
    if (shadow) shadow->Flush();
  }
#ifdef QUADSMC_HAVE_DDS
  if (recorder) recorder->Close();
#endif
  const quadsmc::sim::RunStats stats;
  quadsmc::sim::WriteSummary(a.out + "/summary.json", sc, res, stats);
  std::vector<std::string> figs;
  if (!a.no_figures) figs = quadsmc::sim::RenderFigures(a.out);
  quadsmc::sim::PrintReport(sc, res, stats, a.out, figs);
  return res.verdict.pass ? 0 : 1;
}

struct ParamArgs {
  std::string action;  // list or get
  std::string key;     // get
  std::string config;
  std::vector<std::string> sets;
  long long at_step{0};
};

/// `quadsmc param list|get`: the controller.* parameters a scenario gives from a step on (its
/// events' changes applied) and which a running controller can change (docs/control-room.md).
int RunParam(const ParamArgs& a) {
  const config::Scenario sc = config::LoadScenario(a.config, a.sets);
  if (a.at_step < 0 || a.at_step > sc.last_tick()) {
    std::cerr << "quadsmc param: --at-step " << a.at_step << ": must be a step of the run (0.."
              << sc.last_tick() << ")\n";
    return 2;
  }
  const std::vector<config::ParamRow> rows = config::ParamTable(sc, a.at_step);
  if (a.action == "get") {
    for (const config::ParamRow& r : rows) {
      if (r.key == a.key) {
        std::cout << r.value << '\n';
        return 0;
      }
    }
    std::cerr << "quadsmc param get: unknown key '" << a.key << "' (quadsmc param list "
              << a.config << " lists them)\n";
    return 2;
  }
  for (const config::ParamRow& r : rows) {
    std::cout << r.key << " = " << r.value << "  "
              << (r.why_not_live.empty() ? std::string("live") : "restart: " + r.why_not_live) << '\n';
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // batch, batch merge, batch plot: grids of in-process runs (batch_verbs.cpp, docs/batch.md).
  if (argc > 1 && std::string(argv[1]) == "batch") return quadsmc::cli::BatchMain(argc - 1, argv + 1);
#ifdef QUADSMC_HAVE_DDS
  // list, status, top, echo, hz, doctor: health monitoring (exit codes in health.hpp).
  if (argc > 1 && quadsmc::cli::IsHealthVerb(argv[1])) {
    return quadsmc::cli::HealthMain(argc - 1, argv + 1);
  }
#endif
  CLI::App app{"quadsmc: adaptive multiple-surface SMC guidance of a quadrotor, simulated"};
  app.require_subcommand(1);
  app.footer("Exit codes: 0 pass/ok, 1 verdict failed, 2 bad input, 3 runtime failure; the health "
             "verbs: 0 OK, 1 WARN, 2 bad arguments, 3 DDS not joined, 4 ERROR/STALE, 5 nothing found.");

  SimArgs sim;
  CLI::App* sim_cmd = app.add_subcommand("sim", "Run a scenario in one process");
  sim_cmd->add_option("config", sim.config, "scenario YAML")->required();
  sim_cmd->add_option("--out", sim.out, "output directory (telemetry.csv, summary.json, run.mcap, figures)");
  sim_cmd->add_option("--set", sim.sets, "override a config value: key.path=value (repeatable)");
  sim_cmd->add_flag("--no-figures", sim.no_figures, "skip rendering fig2..fig5");
  sim_cmd->add_option("--events-from", sim.events_from,
                      "a run's summary.json: run its events as run (the scenario's and the live ones: "
                      "swaps, starts, stops) in place of the file's events (docs/control-room.md)");
  sim_cmd->add_flag("--print-config", sim.print_config, "print the effective config and exit");
  sim_cmd->add_option("--vehicle", sim.vehicle,
                      "a fleet (fleet.count > 1): run only the vehicle with this id, as a one-vehicle run "
                      "with its overrides (docs/fleet.md)");
  sim_cmd->add_option("--jobs", sim.jobs, "a fleet: threads running its vehicles (default: the cores)")
      ->check(CLI::NonNegativeNumber);
  ParamArgs param;
  CLI::App* param_cmd = app.add_subcommand(
      "param", "The controller parameters of a scenario file or of a running launch, and which can "
               "change live; set one on a running launch at one definite step");
  param_cmd->add_option("action", param.action,
                        "list (every controller.* key), get KEY, set KEY=VALUE (a running launch)")
      ->required()->check(CLI::IsMember({"list", "get", "set"}));
  param_cmd->add_option("key_or_config", param.key,
                        "get: the key (controller.gamma); set: KEY=VALUE; list: the scenario file");
  param_cmd->add_option("CONFIG", param.config,
                        "a scenario YAML: read the file (after the key for get); without it (or "
                        "with --live) ask the running launch");
  param_cmd->add_option("--set", param.sets, "override a config value: key.path=value (repeatable; "
                        "live: with --config, as the run does)");
  CLI::Option* param_at = param_cmd->add_option(
      "--at-step", param.at_step,
      "file: the values from this step on (default 0); live get/list: the same for the running "
      "launch (default: its current step); set: the effective step (default: as soon as possible)");
#ifdef QUADSMC_HAVE_DDS
  quadsmc::launch::ParamLiveArgs param_live;
  bool param_live_flag = false;
  param_cmd->add_flag("--live", param_live_flag, "ask the running launch (the default without CONFIG)");
  CLI::Option* param_tag = param_cmd->add_option("--tag", param_live.tag, "live: the launch's discovery tag (printed by launch)");
  CLI::Option* param_domain = param_cmd->add_option(
      "--domain", param_live.domain, "live: DDS domain id; alone: the isolated loopback domain of a "
                                     "launch with dds.isolation: domain");
  CLI::Option* param_vehicle = param_cmd->add_option("--vehicle", param_live.vehicle, "live: vehicle id");
  CLI::Option* param_timeout = param_cmd->add_option(
      "--timeout", param_live.timeout_s, "live: seconds to find the plant and for its answer");
  CLI::Option* param_config = param_cmd->add_option(
      "--config", param_live.config, "live: a multi-host run's config (hosts:), as quadsmc swap --config");
  CLI::Option* param_host = param_cmd->add_option("--host", param_live.host,
                                                  "live, with --config: this machine's hosts[].name");
  CLI::Option* param_security = param_cmd->add_option(
      "--security", param_live.security,
      "live: a secured run's security directory (security.dir): join as its tool identity (with --tag or --domain)");
#endif
  param_cmd->footer("Prints `KEY = VALUE  live` or `restart: why` per key (list), the value (get). "
                    "A scenario file: `param list CONFIG`, `param get KEY CONFIG`. A running launch: "
                    "`param list|get KEY|set KEY=VALUE --tag T [--at-step S]`; set validates the "
                    "change by the file's rules, applies it at one step and prints the step, the "
                    "latency and the |du1| transient (docs/control-room.md). In a scenario: an event "
                    "{t_s, action: \"set KEY=VALUE\"}. Exit codes: 0 ok, 1 refused by the running "
                    "launch (reason printed), 2 bad input (arguments, config, key, step), 3 no "
                    "launch found or no answer.");
#ifdef QUADSMC_HAVE_DDS
  sim_cmd->add_flag("--no-mcap", sim.no_mcap, "do not write run.mcap (docs/recording.md)");
  sim_cmd->add_option("--mcap-compression", sim.mcap_compression,
                      "run.mcap chunk compression: zstd (default) or none");
#endif

  // Listed for --help only: main() hands `batch` to BatchMain before parsing.
  app.add_subcommand("batch", "Run a scenario over a grid of sweeps x seeds x variants in process, "
                     "in parallel; batch merge / batch plot (`quadsmc batch --help`)");

#ifdef QUADSMC_HAVE_DDS
  quadsmc::launch::LaunchArgs launch;
  CLI::App* launch_cmd =
      app.add_subcommand("launch", "Run a scenario distributed: one OS process per role over DDS");
  launch_cmd->add_option("config", launch.config, "scenario YAML")->required();
  launch_cmd->add_option("--out", launch.out, "output directory (written by the monitor)");
  launch_cmd->add_option("--set", launch.sets, "override a config value: key.path=value (repeatable)");
  launch_cmd->add_option("--tag", launch.tag, "discovery tag (default: a fresh one per launch; "
                         "with hosts: the agents' tag, \"quadsmc\")");
  launch_cmd->add_option("--shards", launch.shards,
                         "a fleet (docs/fleet.md): controller shards, each a slice of the vehicles with one "
                         "controller process per variant of their lineup (initial, standbys)")
      ->check(CLI::Range(1, 64));
  launch_cmd->add_flag("--no-telemetry", launch.no_telemetry,
                       "a fleet: judge every vehicle but write no per-vehicle telemetry.csv (a 100-vehicle, "
                       "30 s run writes about 1.2 GB of it)");
  launch_cmd->add_flag("--record", launch.record,
                       "record every topic, Status and swaps included, into OUT/run.mcap with "
                       "quadsmc record (one more reliable reader per topic: costs the lockstep run "
                       "more than the default run.mcap; docs/recording.md)");
  launch_cmd->add_flag("--no-mcap", launch.no_mcap,
                       "do not write OUT/run.mcap (by default each role appends its data-topic "
                       "samples to a part and launch merges them: the bytes of sim's run.mcap)");
  launch_cmd->add_option("--host", launch.host, "with hosts: this machine's hosts[].name "
                         "(default: the host whose address is local)");
  launch_cmd->add_option("--print-dds-config", launch.print_dds_config,
                         "with hosts: print the Cyclone DDS XML of host NAME and exit");
  launch_cmd->add_option("--firewall", launch.firewall,
                         "with --print-dds-config HOST: print the firewall commands for HOST instead "
                         "(nft: nftables, bare Debian 12 included)");
  quadsmc::launch::AgentArgs agent;  // docs/multihost.md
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
  // swap, start, stop: the same options to find the run (docs/control-room.md).
  quadsmc::launch::SwapArgs swap;
  quadsmc::launch::SwapArgs start;
  quadsmc::launch::SwapArgs stop;
  auto run_options = [](CLI::App* cmd, quadsmc::launch::SwapArgs* x) {
    cmd->add_option("--timeout", x->timeout_s, "seconds to wait for each answer (the plant's, the launcher's, "
                    "the new standby's sync)");
    cmd->add_option("--tag", x->tag, "the launch's discovery tag (printed by launch; with --config, "
                    "the multi-host run's, default quadsmc)");
    cmd->add_option("--config", x->config,
                    "a multi-host run's config (hosts:): join it with this machine's generated DDS "
                    "config (as launch --print-dds-config HOST); --tag is then the run's tag. "
                    "A local run's config (hosts: []) names its plugin variants, with --tag");
    cmd->add_option("--host", x->host, "with --config: this machine's hosts[].name (default: by address)");
    cmd->add_option("--set", x->sets, "with --config: override a config value as the run does");
    CLI::Option* d = cmd->add_option("--domain", x->domain,
                                     "DDS domain id; alone (no --tag, --config, "
                                     "CYCLONEDDS_URI): the isolated loopback domain of a "
                                     "launch with dds.isolation: domain");
    cmd->add_option("--vehicle", x->vehicle, "vehicle id");
    cmd->add_option("--security", x->security, "a secured run's security directory (security.dir): join as its "
                    "tool identity (with --tag or --domain)");
    return d;
  };
  CLI::App* swap_cmd = app.add_subcommand(
      "swap", "Swap the active controller variant of a running launch at one definite step (a variant "
              "that is not running is started first, as `quadsmc start`)");
  swap_cmd->add_option("variant", swap.variant,
                       "amsmc-ssosm, amsmc-fosm, amsmc-sta, pid, hover, a plugin of the scenario "
                       "(variants.plugins) or a name of its variants.external (docs/external-controller.md)")
      ->required();
  swap_cmd->add_option("--at-step", swap.at_step, "effective step (default: as soon as possible)");
  swap_cmd->add_option("--on", swap.place, "multi-host run, a variant that is not running: the host whose agent "
                       "starts it (default: the host of the lineup's first controller)");
  swap_cmd->add_flag("--force", swap.force, "a variant started for the swap: swap without waiting for its "
                     "offer to be within the bumpless bound");
  CLI::Option* swap_domain = run_options(swap_cmd, &swap);
  swap_cmd->footer("Exit codes: 0 done, 1 refused (reason printed), 2 bad arguments (an unknown variant), "
                   "3 no answer.");
  CLI::App* start_cmd = app.add_subcommand(
      "start", "Start a controller variant of a running launch as a hot standby (it re-syncs by "
               "replay) and wait until its offer is in sync with the applied command");
  start_cmd->add_option("variant", start.variant, "amsmc-ssosm, amsmc-fosm, amsmc-sta, pid, hover or a plugin of the scenario")
      ->required();
  start_cmd->add_option("--on", start.place, "multi-host run: the host whose agent starts it (default: the "
                        "host of the lineup's first controller)");
  start_cmd->add_flag("--force", start.force, "only wait for its first commands, not for the bumpless bound");
  CLI::Option* start_domain = run_options(start_cmd, &start);
  start_cmd->footer("Exit codes: 0 started and in sync, 1 refused or not in sync (reason printed), 2 bad "
                    "arguments (an unknown variant), 3 no launcher or no answer.");
  CLI::App* stop_cmd = app.add_subcommand(
      "stop", "Stop a standby controller variant of a running launch (never the active one, never the "
              "last controller)");
  stop_cmd->add_option("variant", stop.variant, "the variant's name")->required();
  CLI::Option* stop_domain = run_options(stop_cmd, &stop);
  stop_cmd->footer("Exit codes: 0 stopping, 1 refused (reason printed), 2 bad arguments, 3 no launcher or "
                   "no answer.");
  quadsmc::recorder::InspectArgs inspect;  // docs/recording.md
  CLI::App* inspect_cmd = app.add_subcommand(
      "inspect", "What an MCAP recording holds (topics, counts, time range, rates), after checking "
                 "its structure and every CRC; or one topic as CSV");
  inspect_cmd->add_option("file", inspect.file, "the .mcap file (run.mcap of sim, or of record)")
      ->required();
  inspect_cmd->add_option("--csv", inspect.csv_topic,
                          "print the messages of TOPIC (PlantState, Reference, Disturbance, "
                          "Command, Telemetry, Status) as CSV, decoded with idl/quadsmc/msg.idl");
  inspect_cmd->footer("Exit codes: 0 ok, 2 bad input (unreadable, corrupt or truncated file: the "
                      "byte offset is named; unknown topic).");
  quadsmc::recorder::RecordArgs record;  // docs/recording.md
  record.common.timeout_s = -1;
  CLI::App* record_cmd = app.add_subcommand(
      "record", "Record the DDS topics of a running launch into an MCAP file, as sent on the wire");
  record_cmd->add_option("--tag", record.common.tag, "the launch's discovery tag (printed by launch)");
  record_cmd->add_option("--domain", record.common.domain, "DDS domain id");
  record_cmd->add_option("--security", record.common.security,
                         "a secured run's PKI directory (security init): join as the tool identity");
  std::string record_host;
  record_cmd->add_option("--config", record.common.config,
                         "a multi-host run's config (hosts:): join with this machine's generated "
                         "DDS config, as the health tools do");
  record_cmd->add_option("--set", record.common.sets, "override a config value as the run does");
  record_cmd->add_flag("--launch-recorder", record.launch_recorder,
                       "internal (launch --record): mark the readers so that the roles, started "
                       "with --recorders 1, wait for them")
      ->group("");
  record_cmd->add_option("--host", record_host,
                         "with --config: the host this machine is (default: found by address)");
  record_cmd->add_option("--topics", record.topics,
                         "topics to record (default: PlantState Reference Disturbance Command "
                         "Telemetry Status; also SwapRequest, SwapResult, ParamRequest, ParamChange, "
                         "ParamResult)")->delimiter(',');
  record_cmd->add_option("--out", record.out, "the .mcap file to write")->required();
  record_cmd->add_option("--compression", record.compression, "chunk compression: zstd (default) or none");
  record_cmd->add_option("--split-size", record.split_mb,
                         "split into FILE_000.mcap, FILE_001.mcap, ...: a new part once one holds MB "
                         "megabytes (0: no split)");
  record_cmd->add_option("--split-duration", record.split_s,
                         "split: a new part after S seconds of log time (0: no split)");
  record_cmd->add_option("--timeout", record.common.timeout_s,
                         "give up (exit 5) when no writer of the topics appears within S seconds "
                         "(default: wait)");
  record_cmd->footer("Stops on Ctrl-C or when the plant reports the run done. Exit codes: 0 recorded "
                     "without a gap, 1 recorded with gaps or lost samples (counted in the summary), "
                     "2 bad arguments, 3 DDS or I/O error, 5 no writer within --timeout.");
  quadsmc::recorder::ReplayArgs replay;  // docs/recording.md
  CLI::App* replay_cmd = app.add_subcommand(
      "replay", "Drive a controller variant open-loop with a recording's PlantState and Reference, "
                "step by step, and compare its Commands with the recorded ones");
  replay_cmd->add_option("file", replay.file, "the .mcap recording (run.mcap of sim, or of record)")
      ->required();
  replay_cmd->add_option("config", replay.config, "the scenario YAML the recording was made with")
      ->required();
  replay_cmd->add_option("--variant", replay.variant, "amsmc-ssosm, amsmc-fosm, amsmc-sta, pid or hover")
      ->required();
  replay_cmd->add_option("--set", replay.sets, "override a config value as the run did (repeatable)");
  replay_cmd->add_option("--csv", replay.csv, "write recorded and replayed commands per step here");
  replay_cmd->add_option("--plot", replay.plot, "with --csv: draw them into this PNG (python3-matplotlib)");
  replay_cmd->footer("Exit codes: 0 replayed (the table says whether anything differs), 2 bad input "
                     "(arguments, config, an invalid recording), 3 the plot failed.");
  quadsmc::recorder::PlayArgs play;  // docs/recording.md
  CLI::App* play_cmd = app.add_subcommand(
      "play", "Publish a recording's samples back into a fresh DDS domain, paced by the recorded times");
  play_cmd->add_option("file", play.file, "the .mcap recording")->required();
  play_cmd->add_option("--rate", play.rate, "speed factor (2: twice as fast; 0: as fast as possible)");
  play_cmd->add_option("--topics", play.topics, "only these topics (default: every recorded one)")
      ->delimiter(',');
  play_cmd->add_option("--start", play.start_s, "skip the first S seconds of the recording");
  play_cmd->add_flag("--loop", play.loop, "start over at the end, until Ctrl-C");
  play_cmd->add_option("--tag", play.tag, "discovery tag of the domain (default: a fresh one, printed)");
  play_cmd->add_option("--wait-readers", play.wait_readers_s,
                       "wait up to S seconds for a reader before the first sample");
  play_cmd->footer("Exit codes: 0 done, 2 bad input (arguments, an invalid recording), 3 DDS error, "
                   "130 interrupted.");
  quadsmc::cli::SecurityCommand security;  // security init DIR (security_command.cpp)
  quadsmc::cli::AddSecurityCommand(&app, &security);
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
    if (*param_cmd) {
#ifdef QUADSMC_HAVE_DDS
      // Live (a running launch): set always; list without CONFIG; get KEY without CONFIG; --live.
      const bool live = param.action == "set" || param_live_flag ||
                        (param.action == "list" && param.key.empty()) ||
                        (param.action == "get" && param.config.empty());
      const CLI::Option* live_only[] = {param_tag, param_domain, param_vehicle, param_timeout,
                                        param_config, param_host, param_security};
      if (live) {
        const bool file_given = param.action == "list" ? !param.key.empty() : !param.config.empty();
        if (file_given) {
          std::cerr << "quadsmc param " << param.action << ": a running launch takes no scenario file"
                    << (param.action == "set"
                            ? " (to change a parameter in a scenario write an event {t_s, action: "
                              "\"set KEY=VALUE\"} or pass --set to sim/launch)\n"
                            : "; without --live, `param list CONFIG` / `param get KEY CONFIG` read the file\n");
          return 2;
        }
        if (param.action != "list" && param.key.empty()) {
          std::cerr << "quadsmc param " << param.action << ": usage: param "
                    << (param.action == "set" ? "set KEY=VALUE" : "get KEY") << " --tag T\n";
          return 2;
        }
        if (!param.sets.empty() && param_live.config.empty()) {
          std::cerr << "quadsmc param: --set with a running launch needs --config FILE (a multi-host run)\n";
          return 2;
        }
        param_live.action = param.action;
        param_live.arg = param.key;
        param_live.at_step = param_at->count() > 0 ? param.at_step : -1;
        param_live.sets = param.sets;
        param_live.domain_given = param_domain->count() > 0;
        return quadsmc::launch::ParamLive(param_live);
      }
      for (const CLI::Option* o : live_only) {
        if (o->count() > 0) {
          std::cerr << "quadsmc param: " << o->get_name() << " is for a running launch (param list, "
                    << "param get KEY, param set KEY=VALUE without CONFIG)\n";
          return 2;
        }
      }
#else
      if (param.action == "set") {
        std::cerr << "quadsmc param set: this build has no DDS (a running launch is needed)\n";
        return 2;
      }
#endif
      if (param.action == "list" && param.config.empty()) std::swap(param.key, param.config);
      if (param.config.empty() || (param.action == "list" && !param.key.empty())) {
        std::cerr << "quadsmc param: usage: param list CONFIG | param get KEY CONFIG\n";
        return 2;
      }
      return RunParam(param);
    }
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
    if (*launch_cmd && !launch.print_dds_config.empty()) return quadsmc::launch::PrintDdsConfig(launch);
    if (*launch_cmd) {
      if (launch.out.empty()) {
        std::cerr << "quadsmc launch: --out DIR is required\n";
        return 2;
      }
      return quadsmc::launch::Launch(launch);
    }
    if (*agent_cmd) return quadsmc::launch::RunAgent(agent);
    if (*swap_cmd) {
      swap.domain_given = swap_domain->count() > 0;
      return quadsmc::launch::Swap(swap);
    }
    if (*start_cmd) {
      start.domain_given = start_domain->count() > 0;
      return quadsmc::launch::Start(start);
    }
    if (*stop_cmd) {
      stop.domain_given = stop_domain->count() > 0;
      return quadsmc::launch::Stop(stop);
    }
    if (*security.command) return quadsmc::cli::RunSecurity(security);
    if (*inspect_cmd) return quadsmc::recorder::Inspect(inspect, std::cout, std::cerr);
    if (*record_cmd) {
      const std::string bad = quadsmc::cli::JoinMultiHost(
          &record.common, record_host, record_cmd->get_option("--domain")->count() > 0);
      if (!bad.empty()) {
        std::cerr << "quadsmc record: " << bad << '\n';
        return 2;
      }
      return quadsmc::recorder::Record(record, std::cout, std::cerr);
    }
    if (*replay_cmd) return quadsmc::recorder::Replay(replay, std::cout, std::cerr);
    if (*play_cmd) return quadsmc::recorder::Play(play, std::cout, std::cerr);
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
