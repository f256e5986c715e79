// quadsmc list | status | top | echo | hz | doctor: their arguments (the reports are the health
// library's; exit codes: quadsmc/health/health.hpp).
#include "health_verbs.hpp"

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>

#include "quadsmc/health/health.hpp"
#include "quadsmc/health/health_model.hpp"
#include "quadsmc/config.hpp"
#include "quadsmc/config/scenario.hpp"
#include "quadsmc/launch/multihost.hpp"

namespace quadsmc::cli {

namespace {
constexpr const char* kVerbs[] = {"list", "status", "top", "echo", "hz", "doctor"};
}  // namespace

bool IsHealthVerb(const char* verb) {
  if (verb == nullptr) return false;
  for (const char* v : kVerbs) {
    if (std::strcmp(v, verb) == 0) return true;
  }
  return false;
}

namespace health {
using namespace ::quadsmc::health;  // the health library's arguments, reports and exit codes

// ------------------------------------------------------------------------------ main

namespace {

const char* kExitCodes =
    "Exit codes: 0 OK (list: found; top/echo/hz: ended normally, also on q/Ctrl-C), 1 WARN, "
    "2 bad arguments, 3 DDS could not be joined, 4 ERROR or STALE, 5 nothing found "
    "(no quadsmc process; echo/hz: no writer or no sample) within --timeout.";

void AddCommon(CLI::App* app, CommonArgs* a, bool with_config, std::string* host) {
  app->add_option("--tag", a->tag,
                  "join this launch's isolated loopback domain (the tag `quadsmc launch` prints); "
                  "with a multi-host --config: the run's tag (default quadsmc); default: the domain "
                  "configured by CYCLONEDDS_URI");
  app->add_option("--host", *host,
                  "with a multi-host --config: this machine's hosts[].name (default: the host whose "
                  "address is on this machine)");
  app->add_option("--domain", a->domain,
                  "DDS domain id (default 0); alone (no --tag, --config, CYCLONEDDS_URI): join the "
                  "isolated loopback domain of a launch with dds.isolation: domain (launch prints it)")
      ->check(CLI::Range(0, 232));
  app->add_option("--timeout", a->timeout_s, "discovery timeout [s]")->check(CLI::PositiveNumber);
  app->add_option("--security", a->security,
                  "DDS Security directory of a secured run (`quadsmc security init DIR`; the tool "
                  "authenticates as its `tool` identity); with --tag");
  app->add_flag("!--no-proc", a->use_proc,
                "judge processes on this host only through DDS, as from another machine (by default "
                "/proc tells at once when a local process is stopped or gone)");
  app->add_option("--config", a->config,
                  with_config
                      ? "the scenario YAML the run uses: with hosts: (a multi-host run) the tool joins it "
                        "with this machine's generated DDS config (as launch --print-dds-config HOST); "
                        "also the configured rates and thresholds (default: read from the plant's "
                        "command line when it runs on this host)"
                      : "the scenario YAML of a multi-host run (hosts:): the tool joins it with this "
                        "machine's generated DDS config (as launch --print-dds-config HOST)");
  app->add_option("--set", a->sets, "override a config value as the run does: key.path=value");
}

/// --config FILE of a multi-host run: the generated DDS config of this machine's host instead
/// of --tag / CYCLONEDDS_URI. Returns an error message for bad combinations, "" otherwise.
std::string ResolveMultiHost(CommonArgs* a, const std::string& host, bool domain_given) {
  if (a->config.empty()) {
    return host.empty() ? "" : "--host needs --config FILE (the config of a multi-host run, with hosts:)";
  }
  const config::Scenario sc = config::LoadScenario(a->config, a->sets);
  const char* uri = std::getenv("CYCLONEDDS_URI");
  if (sc.hosts.empty()) {
    return host.empty() ? "" : "--host " + host + ": " + a->config + " has hosts: [] (a local run: use --tag T)";
  }
  // CYCLONEDDS_URI set by hand keeps working (the config then gives the rates only), unless
  // --host asks for the generated config.
  if (host.empty() && uri != nullptr && *uri != '\0' && a->tag.empty()) return "";
  if (!a->security.empty()) {
    return "--security: a multi-host run's DDS Security is security.dir of " + a->config +
           " (the tool uses its tool identity); drop --security";
  }
  const auto join = launch::JoinOfConfig(sc, a->config, host, a->tag);
  a->dds_xml = join->xml;
  a->join_option = join->option;
  a->multihost_host = join->host;
  a->tag.clear();  // in the generated XML
  if (!domain_given) a->domain = join->domain;
  return "";
}

}  // namespace
}  // namespace health

std::string JoinMultiHost(::quadsmc::health::CommonArgs* args, const std::string& host,
                          bool domain_given) {
  return health::ResolveMultiHost(args, host, domain_given);
}

int HealthMain(int argc, char** argv) {
  using namespace health;
  SinceStart();  // "answered in" counts from here
  const std::string verb = argc > 0 ? argv[0] : "";
  CommonArgs a;
  double window = -1;
  int iterations = -1;
  double period = 1.0;
  bool no_data = false;
  bool full = false;
  double slice = 0.1;
  EchoArgs e;
  HzArgs h;
  std::string host;
  CLI::App app;
  app.name("quadsmc " + verb);
  app.footer(kExitCodes);
  if (verb == "list") {
    app.description("Every quadsmc process in the domain (role, variant, vehicle, host, pid, version, uptime), "
                    "discovered through DDS: built-in participant data and the processes' Status.");
    AddCommon(&app, &a, false, &host);
    app.add_flag("--json", a.json, "JSON output");
  } else if (verb == "status") {
    app.description("Health of every process (OK / WARN / ERROR / STALE with the reason) and of every vehicle "
                    "(active controller, step, sim time, real-time factor, sliding-variable convergence).");
    AddCommon(&app, &a, true, &host);
    app.add_flag("--json", a.json, "JSON output");
    app.add_option("--window", window, "listen this long after discovery [s] (default 0.4)")->check(CLI::NonNegativeNumber);
  } else if (verb == "doctor") {
    app.description("Finds and explains problems: missing roles, QoS mismatches (offered vs requested per topic), "
                    "writers without readers, a lockstep stall and the role that holds the step, discovery "
                    "misconfiguration, clock skew between hosts.");
    AddCommon(&app, &a, true, &host);
    app.add_flag("--json", a.json, "JSON output");
    app.add_option("--window", window, "listen this long after discovery [s] (default 1.0)")->check(CLI::NonNegativeNumber);
  } else if (verb == "top") {
    app.description("Live table refreshed about once a second: topics (writers/readers, rate, period jitter, lost "
                    "samples) and processes (level, step lag). q or Ctrl-C quits.");
    AddCommon(&app, &a, true, &host);
    app.add_option("--iterations", iterations, "stop after N refreshes (default: until q/Ctrl-C)");
    app.add_flag("--json", a.json, "one JSON report (as status --json, plus topics) per refresh, one per line");
    app.add_option("--period", period, "refresh period [s]")->check(CLI::Range(0.1, 60.0));
    app.add_flag("--no-data", no_data,
                 "do not subscribe to the data topics (the step rate then comes from the plant's Status)");
    app.add_flag("--full", full, "listen to the data topics all the time (costs the writers one send per sample)");
    app.add_option("--slice", slice,
                   "listen to the data topics at most this long per refresh [s] (default 0.1; shorter "
                   "when the step rate is high: about 250 samples are enough)")
        ->check(CLI::Range(0.01, 60.0));
  } else if (verb == "echo") {
    app.description("Prints the samples of a topic: PlantState, Reference, Disturbance, Command, Telemetry or "
                    "Status (with or without the quadsmc_ prefix).");
    AddCommon(&app, &a, false, &host);
    app.add_option("topic", e.topic, "topic name")->required();
    app.add_flag("--csv", e.csv, "one CSV row per sample (header first)");
    app.add_flag("--once", e.once, "print one sample and exit");
    app.add_option("--field", e.fields, "print only this field (repeatable, or comma-separated; e.g. s2, start.tau_d1)")
        ->delimiter(',');
    app.add_option("--count", e.count, "exit after N samples");
    app.add_option("--vehicle", e.vehicle, "only this vehicle");
    app.add_option("--duration", e.duration_s, "exit after S seconds")->check(CLI::PositiveNumber);
    app.add_flag("--now", e.now,
                 "subscribe at once, even while roles are starting (by default the reader waits until "
                 "every role runs; the nodes' start-up handshakes ignore readers marked as a tool's either way)");
    app.add_option("--qos", e.qos,
                   "reader QoS, comma-separated: reliable|best-effort, volatile|transient-local, keep-last=N|"
                   "keep-all, deadline=DUR, liveliness=automatic|manual-participant|manual-topic[/DUR], "
                   "exclusive|shared, partition=NAME (default: best-effort, keep-last 64; Status: reliable, "
                   "transient-local)");
  } else if (verb == "hz") {
    app.description("Rate of a topic: mean rate and min/max/std of the period, by arrival time, by the writers' "
                    "source timestamps and by the samples' own step stamps.");
    AddCommon(&app, &a, false, &host);
    app.add_option("topic", h.topic, "topic name")->required();
    app.add_option("--window", h.window, "statistics over the last N samples (default 1000)")->check(CLI::Range(2, 10000000));
    app.add_option("--duration", h.duration_s, "exit after S seconds")->check(CLI::PositiveNumber);
    app.add_flag("--now", h.now, "subscribe at once, even while roles are starting (see echo --help)");
    app.add_flag("--continuous", h.continuous,
                 "receive every sample all the time; by default, above 2 kHz (a lockstep run) hz listens "
                 "0.15 s of every second, as a reader of every sample costs the plant one more send per "
                 "step (~5-10 % of a lockstep run); the statistics stay exact (periods within slices)");
    app.add_option("--vehicle", h.vehicle, "only this vehicle");
    app.add_flag("--json", a.json, "one JSON object per report");
  } else {
    std::fprintf(stderr, "quadsmc: unknown health verb '%s'\n", verb.c_str());
    return health_exit::kBadArgs;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& err) {
    const int rc = app.exit(err);
    return rc == 0 ? health_exit::kOk : health_exit::kBadArgs;
  }
  if (!e.topic.empty() && !ParseTopic(e.topic)) {
    std::fprintf(stderr, "quadsmc echo: unknown topic '%s' (PlantState, Reference, Disturbance, Command, Telemetry, Status)\n",
                 e.topic.c_str());
    return health_exit::kBadArgs;
  }
  if (!h.topic.empty() && !ParseTopic(h.topic)) {
    std::fprintf(stderr, "quadsmc hz: unknown topic '%s' (PlantState, Reference, Disturbance, Command, Telemetry, Status)\n",
                 h.topic.c_str());
    return health_exit::kBadArgs;
  }
  if (!a.tag.empty() && a.tag.find_first_of("<>&\"'") != std::string::npos) {
    std::fprintf(stderr, "quadsmc %s: --tag must not contain XML special characters\n", verb.c_str());
    return health_exit::kBadArgs;
  }
  try {
    const std::string bad = ResolveMultiHost(&a, host, app.get_option("--domain")->count() > 0);
    if (!bad.empty()) {
      std::fprintf(stderr, "quadsmc %s: %s\n", verb.c_str(), bad.c_str());
      return health_exit::kBadArgs;
    }
    const char* uri = std::getenv("CYCLONEDDS_URI");
    a.domain_isolated = app.get_option("--domain")->count() > 0 && a.tag.empty() &&
                        a.dds_xml.empty() && (uri == nullptr || *uri == '\0');
    dds::InstallSignalHandlers();
    if (verb == "list") {
      if (a.timeout_s < 0) a.timeout_s = 1.0;
      return ListMain(a);
    }
    if (verb == "status") {
      if (a.timeout_s < 0) a.timeout_s = 1.0;
      return StatusMain(a, window < 0 ? 0.4 : window);
    }
    if (verb == "doctor") {
      if (a.timeout_s < 0) a.timeout_s = 1.5;
      return DoctorMain(a, window < 0 ? 1.0 : window);
    }
    if (verb == "top") {
      if (a.timeout_s < 0) a.timeout_s = 1.0;
      return TopMain(a, iterations, period, no_data ? 0.0 : full ? period : std::min(slice, period));
    }
    if (verb == "echo") {
      if (a.timeout_s < 0) a.timeout_s = 5.0;
      return EchoMain(a, e);
    }
    if (a.timeout_s < 0) a.timeout_s = 5.0;
    return HzMain(a, h);
  } catch (const ConfigError& err) {
    std::cerr << err.what();
    return health_exit::kBadArgs;
  } catch (const std::invalid_argument& err) {
    std::fprintf(stderr, "quadsmc %s: %s\n", verb.c_str(), err.what());
    return health_exit::kBadArgs;
  } catch (const std::exception& err) {
    std::fprintf(stderr, "quadsmc %s: %s\n", verb.c_str(), err.what());
    return health_exit::kRuntime;
  }
}

}  // namespace quadsmc::cli
