// The list, status and doctor reports of the health tools (their exit codes: health.hpp).
#include "quadsmc/health/health.hpp"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <nlohmann/json.hpp>

#include "quadsmc/health/health_model.hpp"
#include "quadsmc/config.hpp"
#include "quadsmc/config/scenario.hpp"

namespace quadsmc::health {

double SinceStart() {
  static const auto t0 = std::chrono::steady_clock::now();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

namespace {

using nlohmann::json;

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
  if (a.security.empty() && a.dds_xml.empty()) {
    std::fprintf(stderr,
                 "  (a secured run, with security.dir in its config, is only visible with --security DIR; "
                 "a secured multi-host run with --config FILE)\n");
  }
  if (a.tag.empty() && a.dds_xml.empty() && !tags.empty()) {
    std::fprintf(stderr, "  (without --tag the tool joins the domain of CYCLONEDDS_URI, not a launch's isolated one)\n");
  }
  for (const auto& [config, run] : LocalMultiHostRuns()) {
    std::fprintf(stderr, "  hint: %d quadsmc process(es) of a multi-host run of %s on this host: quadsmc %s --config %s%s\n",
                 run.second, config.c_str(), verb, config.c_str(),
                 run.first.empty() ? "" : (" --host " + run.first).c_str());
  }
  if (!a.dds_xml.empty()) {
    std::fprintf(stderr,
                 "  (a multi-host run: are its agents and `quadsmc launch` running, with the same --tag "
                 "(default quadsmc)? is UDP open between the hosts (`quadsmc launch CONFIG "
                 "--print-dds-config HOST --firewall nft`)?)\n");
  } else if (!a.tag.empty()) {
    std::fprintf(stderr,
                 "  (--tag finds a local launch; a multi-host run (hosts: in its config) is found with "
                 "--config FILE [--host NAME])\n");
  }
}

json ProcessJson(const ProcessReport& r) {
  json j = {{"vehicle", std::get<0>(r.key)}, {"role", r.role},       {"pid", std::get<2>(r.key)},
            {"host", r.host},                {"version", r.version}, {"config_hash", r.config_hash},
            {"state", StateLabel(r.state)},  {"tick", r.tick},       {"t", r.t},
            {"uptime_s", r.uptime_s},        {"age_s", r.age_s},     {"level", LevelName(r.level)},
            {"reasons", r.reasons},          {"variant", r.variant}, {"active", r.active},
            {"variant_name", std::get<1>(r.key) == 3 ? json(config::VariantNameOfId(r.variant)) : json(nullptr)},
            {"gone", r.gone}};
  if (r.fleet_vehicles > 0) {  // a fleet's role (docs/fleet.md)
    j["fleet_vehicles"] = r.fleet_vehicles;
    if (r.shards > 0) j["shard"] = {r.shard, r.shards};
  }
  j["status_interval_s"] = r.interval_s >= 0 ? json(r.interval_s) : json(nullptr);
  j["lag_steps"] = r.lag_steps ? json(*r.lag_steps) : json(nullptr);
  j["proc_state"] = std::string(1, r.proc_state);
  if (!r.detail.empty()) j["detail"] = r.detail;
  // A supervision restart (docs/faults.md): this process is restart `count` of `limit`.
  j["restart"] = r.restart ? json{{"count", r.restart->count},
                                  {"limit", r.restart->limit},
                                  {"at_utc", r.restart->at_utc},
                                  {"cause", r.restart->cause}}
                           : json(nullptr);
  return j;
}

json VehicleJson(const VehicleReport& v) {
  json j = {{"vehicle", v.vehicle}, {"level", LevelName(v.level)}, {"reasons", v.reasons},
            {"mode", v.mode},       {"tick", v.tick},              {"t", v.t}};
  if (v.fleet_vehicles > 0) j["fleet"] = {{"vehicles", v.fleet_vehicles}, {"shards", v.fleet_shards}};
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
  json shadow = json::array();  // per standby: its offer against the applied command
  for (const auto& [variant, t] : v.shadow) {
    shadow.push_back({{"variant", variant}, {"name", config::VariantNameOfId(variant)},
                      {"tick", t.tick}, {"du1", t.du1}, {"dyaw", t.dyaw},
                      {"du1_max", t.du1_max}, {"dyaw_max", t.dyaw_max},
                      {"window_s", kShadowWindowS}, {"samples", t.samples}});
  }
  j["shadow"] = shadow;
  return j;
}


json OthersJson(const Report& r) {
  json a = json::array();
  for (const OtherParticipant& o : r.others) {
    json j = {{"kind", o.kind}, {"process", o.process}, {"pid", o.pid}, {"host", o.host},
              {"guid", o.guid.ToString()}, {"vendor_id", o.vendor_id}, {"vendor", o.vendor},
              {"endpoints", o.endpoints}};
    if (!o.state.empty()) j["state"] = o.state;
    a.push_back(j);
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
  if (v.fleet_vehicles > 0) {
    line += "  fleet of " + std::to_string(v.fleet_vehicles) + " vehicles (ids " + std::to_string(v.vehicle) + ".." +
            std::to_string(v.vehicle + v.fleet_vehicles - 1) + "), " + std::to_string(v.fleet_shards) +
            " controller shard(s)";
  } else if (v.active_pid >= 0) {
    line += "  controller" + (v.active_variant >= 0 ? " " + config::VariantNameOfId(v.active_variant) : std::string()) +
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

std::string RoleText(const ProcessReport& p) {
  const bool controller = std::get<1>(p.key) == 3;  // a controller
  if (p.fleet_vehicles > 0) {
    if (controller && p.shards > 0) {
      return p.role + "[" + config::VariantNameOfId(p.variant) + " " + std::to_string(p.shard) + "/" +
           std::to_string(p.shards) + "]";
    }
    return p.role + "[fleet of " + std::to_string(p.fleet_vehicles) + "]";
  }
  return controller ? p.role + "[" + config::VariantNameOfId(p.variant) + (p.active ? "*" : "") + "]" : p.role;
}

std::string ShadowLine(std::int32_t variant, const ShadowTrack& t) {
  return "shadow " + config::VariantNameOfId(variant) + ": |du1| " + Fmt("%.3g", t.du1) +
         " (max " + Fmt("%.3g", t.du1_max) + ")  |dyaw| " + Fmt("%.3g", t.dyaw) + " (max " +
         Fmt("%.3g", t.dyaw_max) + ") over " + Fmt("%g", kShadowWindowS) + " s, step " +
         std::to_string(t.tick);
}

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
  // The agents of a multi-host run count as found even between runs (idle, no process).
  if (!obs.WaitDiscovery(a.timeout_s, true) && obs.Snap().agents.empty()) {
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
      procs.push_back({{"role", p.role}, {"variant", p.variant},
                       {"variant_name", std::get<1>(p.key) == 3 ? json(config::VariantNameOfId(p.variant)) : json(nullptr)},
                       {"vehicle", std::get<0>(p.key)},
                       {"host", p.host}, {"pid", std::get<2>(p.key)}, {"version", p.version},
                       {"uptime_s", p.uptime_s}, {"state", StateLabel(p.state)}, {"active", p.active}});
    }
    std::cout << json{{"connection", s.connection}, {"processes", procs}, {"others", OthersJson(r)}}.dump(2) << '\n';
    return health_exit::kOk;
  }
  std::printf("%-12s %-13s %-7s %-16s %-8s %-8s %-9s %s\n", "ROLE", "VARIANT", "VEHICLE", "HOST", "PID",
              "VERSION", "UPTIME", "STATE");
  for (const ProcessReport& p : r.processes) {
    if (p.gone) continue;
    const std::string variant =
        std::get<1>(p.key) == 3 ? config::VariantNameOfId(p.variant) + (p.active ? "*" : "") : "-";
    std::printf("%-12s %-13s %-7d %-16s %-8d %-8s %-9s %s\n", p.role.c_str(), variant.c_str(),
                std::get<0>(p.key), p.host.c_str(), std::get<2>(p.key), p.version.c_str(),
                Seconds(p.uptime_s).c_str(), StateLabel(p.state).c_str());
  }
  for (const OtherParticipant& o : r.others) {
    // Agents by their heartbeat: the host they serve and what they do; the rest publish no Status.
    std::string what = o.kind == "agent" ? o.process + ", " + o.state
                                         : o.process + " (no quadsmc Status)";
    if (o.vendor_id != "01.10") {  // not Cyclone: say whose, and what it reads and writes
      what += "; vendor " + o.vendor_id + (o.vendor.empty() ? "" : " " + o.vendor);
      for (const std::string& e : o.endpoints) what += "; " + e;
    }
    std::printf("%-12s %-13s %-7s %-16s %-8d %-8s %-9s %s\n", o.kind.c_str(), "-", "-", o.host.c_str(), o.pid,
                "-", "-", what.c_str());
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
  std::printf("%-6s %-25s %-8s %-10s %-9s %-9s %-7s %-8s %-8s %s\n", "LEVEL", "ROLE", "PID", "HOST", "STATE",
              "STEP", "LAG", "AGE", "UPTIME", "REASON");
  for (const ProcessReport& p : r.processes) {
    const std::string lag = p.lag_steps ? std::to_string(*p.lag_steps) : "-";
    const std::string role = RoleText(p);
    std::printf("%-6s %-25s %-8d %-10s %-9s %-9lld %-7s %-8s %-8s %s\n", LevelName(p.level), role.c_str(),
                std::get<2>(p.key), p.host.c_str(), StateLabel(p.state).c_str(),
                static_cast<long long>(p.tick), lag.c_str(), Seconds(p.age_s).c_str(),
                Seconds(p.uptime_s).c_str(), Join(p.reasons, "; ").c_str());
  }
  for (const VehicleReport& v : r.vehicles) {
    std::printf("%s\n  %s\n", VehicleLine(v).c_str(),
                v.fleet_vehicles > 0 ? "sliding variables: judged per vehicle by the monitor (its verdict so far "
                                       "above; per vehicle in summary.json at the end)"
                                     : ConvergenceLine(v.convergence).c_str());
    for (const auto& [variant, t] : v.shadow) std::printf("  %s\n", ShadowLine(variant, t).c_str());
    for (const std::string& why : v.reasons) std::printf("  %s\n", why.c_str());
  }
  if (!r.others.empty()) {
    std::vector<std::string> names;
    for (const OtherParticipant& x : r.others) {
      names.push_back(x.kind == "agent" ? x.process + " (" + x.host + ", pid " + std::to_string(x.pid) + ", " + x.state + ")"
                                        : x.kind + " " + x.process + " pid " + std::to_string(x.pid));
    }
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
    std::printf("        hint: check %s, the network interface, and how many DDS processes run on "
                "this host\n",
                a.dds_xml.empty() ? "CYCLONEDDS_URI (or --tag)" : (a.join_option + " (the host's address and interface)").c_str());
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

}  // namespace quadsmc::health
