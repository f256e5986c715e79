// quadsmc list | status | top | echo | hz | doctor: argument parsing and the list, status and
// doctor reports. See health.hpp for the exit codes.
#include "quadsmc/app/health.hpp"

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>

#include "health_model.hpp"
#include "quadsmc/config.hpp"

namespace quadsmc::app {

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
namespace {

using nlohmann::json;

double SinceStart() {
  static const auto t0 = std::chrono::steady_clock::now();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string Fmt(const char* fmt, double v) {
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

std::string Join(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (const std::string& s : v) out += (out.empty() ? "" : sep) + s;
  return out;
}

void NothingFound(const CommonArgs& a, const Observer* obs, const char* verb) {
  std::fprintf(stderr, "quadsmc %s: no quadsmc process found on %s within %s\n", verb,
               DescribeConnection(a).c_str(), Seconds(a.timeout_s).c_str());
  if (obs != nullptr) {
    std::size_t n = 0;
    for (const auto& [g, p] : const_cast<Observer*>(obs)->discovery().participants()) {
      n += g == const_cast<Observer*>(obs)->discovery().self() ? 0 : 1;
    }
    if (n > 0) std::fprintf(stderr, "  (%zu other participants, none publishing quadsmc_Status)\n", n);
  }
  const auto tags = LocalTags();
  for (const auto& [tag, pids] : tags) {
    if (tag != a.tag) {
      std::fprintf(stderr, "  hint: %zu quadsmc processes on this host use --tag %s\n", pids.size(), tag.c_str());
    }
  }
  if (a.security.empty()) {
    std::fprintf(stderr, "  (a secured run, with security.dir in its config, is only visible with --security DIR)\n");
  }
  if (a.tag.empty() && !tags.empty()) {
    std::fprintf(stderr, "  (without --tag the tool joins the domain of CYCLONEDDS_URI, not a launch's isolated one)\n");
  }
}

json ProcessJson(const ProcessReport& r) {
  json j = {{"vehicle", std::get<0>(r.key)}, {"role", r.role},       {"pid", std::get<2>(r.key)},
            {"host", r.host},                {"version", r.version}, {"config_hash", r.config_hash},
            {"state", StateLabel(r.state)},  {"tick", r.tick},       {"t", r.t},
            {"uptime_s", r.uptime_s},        {"age_s", r.age_s},     {"level", LevelName(r.level)},
            {"reasons", r.reasons},          {"variant", r.variant}, {"active", r.active},
            {"gone", r.gone}};
  j["status_interval_s"] = r.interval_s >= 0 ? json(r.interval_s) : json(nullptr);
  j["lag_steps"] = r.lag_steps ? json(*r.lag_steps) : json(nullptr);
  j["proc_state"] = std::string(1, r.proc_state);
  if (!r.detail.empty()) j["detail"] = r.detail;
  return j;
}

json VehicleJson(const VehicleReport& v) {
  json j = {{"vehicle", v.vehicle}, {"level", LevelName(v.level)}, {"reasons", v.reasons},
            {"mode", v.mode},       {"tick", v.tick},              {"t", v.t}};
  j["rtf"] = v.rtf >= 0 ? json(v.rtf) : json(nullptr);
  j["rate_hz"] = v.rate_hz >= 0 ? json(v.rate_hz) : json(nullptr);
  j["last_tick"] = v.last_tick >= 0 ? json(v.last_tick) : json(nullptr);
  j["active_controller"] = v.active_pid >= 0 ? json{{"variant", v.active_variant}, {"pid", v.active_pid}} : json(nullptr);
  j["convergence"] = {{"state", v.convergence.state},
                      {"s1_abs", v.convergence.s1},
                      {"s2_abs", v.convergence.s2},
                      {"phase", v.convergence.phase},
                      {"tick", v.convergence.tick},
                      {"samples", v.convergence.samples}};
  if (!v.stall.empty()) j["stall"] = v.stall;
  return j;
}

json OthersJson(const Report& r) {
  json a = json::array();
  for (const OtherParticipant& o : r.others) {
    a.push_back({{"kind", o.kind}, {"process", o.process}, {"pid", o.pid}, {"host", o.host},
                 {"guid", o.guid.ToString()}});
  }
  return a;
}

std::string VehicleLine(const VehicleReport& v) {
  std::string line = "vehicle " + std::to_string(v.vehicle) + ": " + LevelName(v.level) + "  " + v.mode;
  if (v.tick >= 0) {
    line += "  step " + std::to_string(v.tick) + (v.last_tick >= 0 ? "/" + std::to_string(v.last_tick) : "") +
            "  t " + Fmt("%.3f", v.t) + " s";
  }
  if (v.rtf >= 0) line += "  RTF " + Fmt("%.3g", v.rtf) + " (" + Fmt("%.0f", v.rate_hz) + " steps/s)";
  if (v.active_pid >= 0) {
    line += "  controller" + (v.active_variant >= 0 ? " variant " + std::to_string(v.active_variant) : std::string()) +
            " (pid " + std::to_string(v.active_pid) + ")";
  } else {
    line += "  no active controller";
  }
  return line;
}

std::string ConvergenceLine(const Convergence& c) {
  if (c.samples == 0) return "sliding variables: unknown (no Telemetry received)";
  return "sliding variables: " + c.state + "  |s1| " + Fmt("%.3g", c.s1) + "  |s2| " + Fmt("%.3g", c.s2) +
         "  (phase " + std::to_string(c.phase) + ", step " + std::to_string(c.tick) + ")";
}

}  // namespace

std::string ReportJson(const Snapshot& s, const Report& r, double answered_s) {
  json procs = json::array();
  for (const ProcessReport& p : r.processes) procs.push_back(ProcessJson(p));
  json vs = json::array();
  for (const VehicleReport& v : r.vehicles) vs.push_back(VehicleJson(v));
  json j = {{"connection", s.connection}, {"time_s", static_cast<double>(s.now_ns) * 1e-9},
            {"answered_s", answered_s}, {"level", r.nothing ? "NONE" : LevelName(r.worst)},
            {"exit_code", ExitCodeOf(r)}, {"config", s.config.known ? json(s.config.source) : json(nullptr)},
            {"processes", procs}, {"vehicles", vs}, {"others", OthersJson(r)}};
  return j.dump(2);
}

// ------------------------------------------------------------------------------ list

int ListMain(const CommonArgs& a) {
  Observer obs(a, {});
  if (!obs.WaitDiscovery(a.timeout_s)) {
    if (a.json) std::cout << json{{"processes", json::array()}, {"others", json::array()}}.dump(2) << '\n';
    NothingFound(a, &obs, "list");
    return health_exit::kNothing;
  }
  const Snapshot s = obs.Snap();
  const Report r = Assess(s, false);
  if (a.json) {
    json procs = json::array();
    for (const ProcessReport& p : r.processes) {
      if (p.gone) continue;
      procs.push_back({{"role", p.role}, {"variant", p.variant}, {"vehicle", std::get<0>(p.key)},
                       {"host", p.host}, {"pid", std::get<2>(p.key)}, {"version", p.version},
                       {"uptime_s", p.uptime_s}, {"state", StateLabel(p.state)}, {"active", p.active}});
    }
    std::cout << json{{"connection", s.connection}, {"processes", procs}, {"others", OthersJson(r)}}.dump(2) << '\n';
    return health_exit::kOk;
  }
  std::printf("%-12s %-7s %-7s %-16s %-8s %-8s %-9s %s\n", "ROLE", "VARIANT", "VEHICLE", "HOST", "PID",
              "VERSION", "UPTIME", "STATE");
  for (const ProcessReport& p : r.processes) {
    if (p.gone) continue;
    const std::string variant = std::get<1>(p.key) == 3 ? std::to_string(p.variant) + (p.active ? "*" : "") : "-";
    std::printf("%-12s %-7s %-7d %-16s %-8d %-8s %-9s %s\n", p.role.c_str(), variant.c_str(),
                std::get<0>(p.key), p.host.c_str(), std::get<2>(p.key), p.version.c_str(),
                Seconds(p.uptime_s).c_str(), StateLabel(p.state).c_str());
  }
  for (const OtherParticipant& o : r.others) {
    std::printf("%-12s %-7s %-7s %-16s %-8d %-8s %-9s %s\n", o.kind.c_str(), "-", "-", o.host.c_str(), o.pid,
                "-", "-", (o.process + " (no quadsmc Status)").c_str());
  }
  return health_exit::kOk;
}

// ------------------------------------------------------------------------------ status

int StatusMain(const CommonArgs& a, double window_s) {
  Observer::Options o;
  o.telemetry = true;
  o.taps_on_start = false;
  Observer obs(a, o);
  if (!obs.WaitDiscovery(a.timeout_s)) {
    if (a.json) {
      std::cout << json{{"connection", DescribeConnection(a)}, {"level", "NONE"},
                        {"exit_code", health_exit::kNothing}, {"processes", json::array()},
                        {"vehicles", json::array()}}.dump(2) << '\n';
    }
    NothingFound(a, &obs, "status");
    return health_exit::kNothing;
  }
  // Telemetry (the sliding variables) only for the last 0.1 s: a reader costs every controller
  // one send per step while it exists.
  const double tap = std::min(window_s, 0.1);
  if (!obs.Spin(window_s - tap)) return 130;
  obs.SetTaps(true);
  if (!obs.Spin(tap)) return 130;
  obs.SetTaps(false);
  const Snapshot s = obs.Snap();
  const Report r = Assess(s, false);
  const int code = ExitCodeOf(r);
  const double answered = SinceStart();
  if (a.json) {
    std::cout << ReportJson(s, r, answered) << '\n';
    return code;
  }
  std::printf("quadsmc status: %s: %zu processes, answered in %.2f s\n", s.connection.c_str(),
              r.processes.size(), answered);
  std::printf("%-6s %-12s %-8s %-10s %-9s %-9s %-7s %-8s %-8s %s\n", "LEVEL", "ROLE", "PID", "HOST", "STATE",
              "STEP", "LAG", "AGE", "UPTIME", "REASON");
  for (const ProcessReport& p : r.processes) {
    const std::string lag = p.lag_steps ? std::to_string(*p.lag_steps) : "-";
    std::printf("%-6s %-12s %-8d %-10s %-9s %-9lld %-7s %-8s %-8s %s\n", LevelName(p.level), p.role.c_str(),
                std::get<2>(p.key), p.host.c_str(), StateLabel(p.state).c_str(),
                static_cast<long long>(p.tick), lag.c_str(), Seconds(p.age_s).c_str(),
                Seconds(p.uptime_s).c_str(), Join(p.reasons, "; ").c_str());
  }
  for (const VehicleReport& v : r.vehicles) {
    std::printf("%s\n  %s\n", VehicleLine(v).c_str(), ConvergenceLine(v.convergence).c_str());
    for (const std::string& why : v.reasons) std::printf("  %s\n", why.c_str());
  }
  if (!r.others.empty()) {
    std::vector<std::string> names;
    for (const OtherParticipant& x : r.others) names.push_back(x.kind + " " + x.process + " pid " + std::to_string(x.pid));
    std::printf("other participants: %s\n", Join(names, ", ").c_str());
  }
  if (!s.config.known) std::printf("(configured rates unknown: pass --config FILE for rate checks)\n");
  std::printf("exit %d: %s\n", code,
              code == 0 ? "everything OK" : code == 1 ? "warnings" : "errors or stale processes");
  return code;
}

// ------------------------------------------------------------------------------ doctor

int DoctorMain(const CommonArgs& a, double window_s) {
  std::unique_ptr<Observer> obs;
  try {
    Observer::Options o;
    o.telemetry = true;
    o.taps_on_start = false;
    obs = std::make_unique<Observer>(a, o);
  } catch (const ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    std::printf("[ERROR] discovery: %s\n", e.what());
    std::printf("        hint: check CYCLONEDDS_URI (or --tag), the network interface, and how many DDS "
                "processes run on this host\n");
    return health_exit::kRuntime;
  }
  const bool found = obs->WaitDiscovery(a.timeout_s);
  const double tap = std::min(window_s, 0.1);
  if (found && !obs->Spin(window_s - tap)) return 130;
  obs->SetTaps(true);
  if (found && !obs->Spin(tap)) return 130;
  obs->SetTaps(false);
  const Snapshot s = obs->Snap();
  Report r = Assess(s, true);
  const int code = ExitCodeOf(r);
  int n[4] = {0, 0, 0, 0};
  for (const Finding& f : r.findings) ++n[static_cast<int>(f.level)];
  if (a.json) {
    json fs = json::array();
    for (const Finding& f : r.findings) {
      fs.push_back({{"level", LevelName(f.level)}, {"area", f.area}, {"what", f.what}, {"why", f.why}, {"hint", f.hint}});
    }
    json procs = json::array();
    for (const ProcessReport& p : r.processes) procs.push_back(ProcessJson(p));
    std::cout << json{{"connection", s.connection}, {"listened_s", s.observed_s}, {"level", LevelName(r.worst)},
                      {"exit_code", code}, {"findings", fs}, {"processes", procs}}.dump(2) << '\n';
    return code;
  }
  std::printf("quadsmc doctor: %s, listened %.2f s\n", s.connection.c_str(), s.observed_s);
  // Problems first, then what is fine.
  for (int pass = 0; pass < 2; ++pass) {
    for (const Finding& f : r.findings) {
      if ((pass == 0) == (f.level == Level::kOk)) continue;
      std::printf("%-8s %s: %s\n", (std::string("[") + LevelName(f.level) + "]").c_str(), f.area.c_str(), f.what.c_str());
      if (!f.why.empty()) std::printf("         why: %s\n", f.why.c_str());
      if (!f.hint.empty()) std::printf("         hint: %s\n", f.hint.c_str());
    }
  }
  std::printf("summary: %d ERROR, %d STALE, %d WARN, %d OK -> exit %d\n", n[2], n[3], n[1], n[0], code);
  if (r.nothing && code == health_exit::kNothing) NothingFound(a, obs.get(), "doctor");
  return code;
}

// ------------------------------------------------------------------------------ main

namespace {

const char* kExitCodes =
    "Exit codes: 0 OK (list: found; top/echo/hz: ended normally, also on q/Ctrl-C), 1 WARN, "
    "2 bad arguments, 3 DDS could not be joined, 4 ERROR or STALE, 5 nothing found "
    "(no quadsmc process; echo/hz: no writer or no sample) within --timeout.";

void AddCommon(CLI::App* app, CommonArgs* a, bool with_config) {
  app->add_option("--tag", a->tag,
                  "join this launch's isolated loopback domain (the tag `quadsmc launch` prints); "
                  "default: the domain configured by CYCLONEDDS_URI");
  app->add_option("--domain", a->domain, "DDS domain id (default 0)")->check(CLI::Range(0, 232));
  app->add_option("--timeout", a->timeout_s, "discovery timeout [s]")->check(CLI::PositiveNumber);
  app->add_option("--security", a->security,
                  "DDS Security directory of a secured run (`quadsmc security init DIR`; the tool "
                  "authenticates as its `tool` identity); with --tag");
  app->add_flag("!--no-proc", a->use_proc,
                "judge processes on this host only through DDS, as from another machine (by default "
                "/proc tells at once when a local process is stopped or gone)");
  if (with_config) {
    app->add_option("--config", a->config,
                    "the scenario YAML the run uses (configured rates and thresholds); default: read "
                    "from the plant's command line when it runs on this host");
    app->add_option("--set", a->sets, "override a config value as the run does: key.path=value");
  }
}

}  // namespace
}  // namespace health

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
  CLI::App app;
  app.name("quadsmc " + verb);
  app.footer(kExitCodes);
  if (verb == "list") {
    app.description("Every quadsmc process in the domain (role, variant, vehicle, host, pid, version, uptime), "
                    "discovered through DDS: built-in participant data and the processes' Status.");
    AddCommon(&app, &a, false);
    app.add_flag("--json", a.json, "JSON output");
  } else if (verb == "status") {
    app.description("Health of every process (OK / WARN / ERROR / STALE with the reason) and of every vehicle "
                    "(active controller, step, sim time, real-time factor, sliding-variable convergence).");
    AddCommon(&app, &a, true);
    app.add_flag("--json", a.json, "JSON output");
    app.add_option("--window", window, "listen this long after discovery [s] (default 0.4)")->check(CLI::NonNegativeNumber);
  } else if (verb == "doctor") {
    app.description("Finds and explains problems: missing roles, QoS mismatches (offered vs requested per topic), "
                    "writers without readers, a lockstep stall and the role that holds the step, discovery "
                    "misconfiguration, clock skew between hosts.");
    AddCommon(&app, &a, true);
    app.add_flag("--json", a.json, "JSON output");
    app.add_option("--window", window, "listen this long after discovery [s] (default 1.0)")->check(CLI::NonNegativeNumber);
  } else if (verb == "top") {
    app.description("Live table refreshed about once a second: topics (writers/readers, rate, period jitter, lost "
                    "samples) and processes (level, step lag). q or Ctrl-C quits.");
    AddCommon(&app, &a, true);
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
    AddCommon(&app, &a, false);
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
    AddCommon(&app, &a, false);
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

}  // namespace quadsmc::app
