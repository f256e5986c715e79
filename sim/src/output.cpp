#include <algorithm>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cerrno>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "quadsmc/sim/runner.hpp"
#include "quadsmc/controller/variants.hpp"

#ifndef QUADSMC_VERSION
#define QUADSMC_VERSION "0.0.0"
#endif
#ifndef QUADSMC_FIGURES_SCRIPT
#define QUADSMC_FIGURES_SCRIPT "monitor/scripts/figures.py"
#endif

namespace quadsmc::sim {

void MakeDirs(const std::string& dir) {
  std::string cur;
  for (std::size_t i = 0; i <= dir.size(); ++i) {
    if (i == dir.size() || dir[i] == '/') {
      if (!cur.empty() && ::mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) {
        throw std::runtime_error("cannot create directory " + cur + ": " + std::strerror(errno));
      }
    }
    if (i < dir.size()) cur += dir[i];
  }
}

namespace {

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  out << text;
  if (!out) throw std::runtime_error("write failed: " + path);
}

/// A JSON value on one line with a space after every ':' and ','.
std::string OneLine(const nlohmann::ordered_json& v) {
  constexpr auto kReplace = nlohmann::ordered_json::error_handler_t::replace;
  std::string s;
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end(); ++it) {
      s += (s.empty() ? "{" : ", ") + nlohmann::ordered_json(it.key()).dump(-1, ' ', false, kReplace) +
           ": " + OneLine(it.value());
    }
    return s.empty() ? "{}" : s + "}";
  }
  if (v.is_array()) {
    for (const nlohmann::ordered_json& e : v) s += (s.empty() ? "[" : ", ") + OneLine(e);
    return s.empty() ? "[]" : s + "]";
  }
  return v.dump(-1, ' ', false, kReplace);
}

}  // namespace

std::vector<std::pair<std::string, double>> SummaryMetrics(const monitor::Metrics& m) {
  return {{"t_end_s", m.t_end},
          {"s2_0", m.s2_0},
          {"u1_0", m.u1_0},
          {"s2dot_1", m.s2dot_1},
          {"x0_at_states_after", m.x0_at_states_after},
          {"max_abs_x0_after", m.max_abs_x0_after},
          {"max_abs_x1_after", m.max_abs_x1_after},
          {"max_abs_x2_after", m.max_abs_x2_after},
          {"max_abs_x2", m.max_abs_x2},
          {"reaching_time_s", m.reaching_time_s},
          {"max_abs_s2_after_reach", m.max_abs_s2_after_reach},
          {"rms_s2_after", m.rms_s2_after},
          {"max_du1_after_transient", m.max_du1_after_transient},
          {"max_abs_u1", m.max_abs_u1},
          {"terminal_time_s", m.terminal_time_s},
          {"x_end", m.x_end},
          {"y_end", m.y_end},
          {"z_end", m.z_end},
          {"z_min", m.z_min},
          {"z_max", m.z_max},
          {"psi_end", m.psi_end},
          {"theta_end", m.theta_end}};
}

std::vector<std::pair<std::string, double>> PathMetrics(const monitor::Metrics& m) {
  return {{"cross_track_rms_after", m.cross_track_rms_after},
          {"cross_track_max_after", m.cross_track_max_after},
          {"settling_time_s", m.settling_time_s},
          {"heading_error_rms_after", m.heading_error_rms_after},
          {"effort_u1_after", m.effort_u1_after},
          {"effort_u0_after", m.effort_u0_after},
          {"effort_u1_total", m.effort_u1_total},
          {"capture_time_s", m.capture_time_s},
          {"min_range", m.min_range},
          {"range_end", m.range_end},
          {"cross_track_rms_straight", m.cross_track_rms_straight},
          {"infeasible_steps", static_cast<double>(m.infeasible_steps)}};
}

void WriteSummary(const std::string& path, const config::Scenario& sc, const RunResult& r,
                  const RunStats& stats) {
  const monitor::Metrics& m = r.monitor.m;
  nlohmann::ordered_json j;
  j["version"] = QUADSMC_VERSION;
  j["scenario"] = sc.scenario.name;
  j["config"] = sc.source;
  j["config_hash"] = sc.config_hash;
  j["run"] = stats.kind;
  j["mode"] = stats.realtime ? "realtime" : "lockstep";
  j["dt_s"] = sc.dt();
  j["steps"] = m.steps;
  j["wall_time_s"] = r.wall_s;
  if (stats.kind != "in-process") {
    j["run_stats"] = {{"misses", stats.misses},
                      {"achieved_rate_hz", stats.achieved_rate_hz},
                      {"configured_rate_hz", sc.scenario.speed_factor / sc.dt()}};
    if (stats.rows_without_telemetry >= 0) {
      j["run_stats"]["rows_without_telemetry"] = stats.rows_without_telemetry;
    }
    if (stats.rows_without_telemetry > 0) {
      nlohmann::ordered_json steps = nlohmann::ordered_json::array();
      for (const auto& [first, last] : stats.steps_without_telemetry) steps.push_back({first, last});
      j["run_stats"]["steps_without_telemetry"] = steps;
    }
  }
  j["verdict"] = {{"pass", r.verdict.pass}, {"failures", r.verdict.failures}};
  j["metrics"] = nlohmann::ordered_json::object();
  for (const auto& [name, v] : SummaryMetrics(m)) j["metrics"][name] = v;
  j["metrics"]["all_finite"] = m.all_finite;
  if (m.has_path) {  // path laws only (monitor.path): the paper's summary is unchanged
    for (const auto& [name, v] : PathMetrics(m)) {
      // cross_track_rms_straight: waypoints only (over the straight legs)
      if (name != "cross_track_rms_straight" || m.cross_track_rms_straight > 0) {
        j["metrics"][name] = v;
      }
    }
    j["metrics"]["infeasible_steps"] = m.infeasible_steps;
    j["metrics"]["first_infeasible_step"] = m.first_infeasible_step;
  }
  // Controller variants: the hot set and the transient measured at every swap (monitor).
  auto name_of = [&sc](std::int32_t id) -> std::string {
    const std::optional<controller::VariantKind> k = controller::VariantFromId(id);
    if (const std::string* external = sc.ExternalVariantName(id)) return *external;
    return k ? sc.NameOf(*k) : "unknown(" + std::to_string(id) + ")";
  };
  nlohmann::ordered_json hot = nlohmann::ordered_json::array();
  for (controller::VariantKind k : sc.HotVariants()) hot.push_back(sc.NameOf(k));
  nlohmann::ordered_json schedule = nlohmann::ordered_json::array();
  for (const config::ScheduleEntry& e : sc.variants.schedule) {
    schedule.push_back({{"t_s", e.t_s}, {"variant", e.variant}});
  }
  j["variants"] = {{"initial", controller::VariantName(sc.variants.initial)},
                   {"hot", hot},
                   {"bumpless", sc.variants.params.bumpless.enabled},
                   {"schedule", schedule}};
  nlohmann::ordered_json swaps = nlohmann::ordered_json::array();
  for (const monitor::SwapTransient& w : m.swaps) {
    // A ratio over a zero history is +inf; JSON has no inf, so it is written as null.
    nlohmann::ordered_json ratio = nullptr;
    if (std::isfinite(w.ratio)) ratio = w.ratio;
    swaps.push_back({{"step", w.step},
                     {"t_s", w.t},
                     {"from", name_of(w.from)},
                     {"to", name_of(w.to)},
                     {"from_id", w.from},
                     {"to_id", w.to},
                     {"du1_at_swap", w.du1_at_swap},
                     {"max_du1_100_before", w.max_du1_before},
                     {"du1_ratio", ratio},
                     {"max_du1_100_after", w.max_du1_after},
                     {"peak_abs_s2_1s_after", w.peak_abs_s2_after},
                     {"resettle_time_s", w.resettle_time_s}});
  }
  j["swaps"] = swaps;
  if (!sc.events.empty() || !stats.live_events.empty()) {
    // The scenario's events (docs/control-room.md) and the live changes, as run, in step order
    // (at one step the scenario's first); a live one is marked "live": true.
    struct Row {
      Tick step;
      double t_s;
      std::string action;
      bool live;
    };
    std::vector<Row> all;
    for (const config::EventEntry& e : sc.events) all.push_back({sc.StepOf(e.t_s), e.t_s, e.action, false});
    for (const auto& [step, action] : stats.live_events) all.push_back({step, sc.TimeOf(step), action, true});
    std::stable_sort(all.begin(), all.end(), [](const Row& a, const Row& b) { return a.step < b.step; });
    nlohmann::ordered_json events = nlohmann::ordered_json::array();
    for (const Row& e : all) {
      nlohmann::ordered_json row = {{"step", e.step}, {"t_s", e.t_s}, {"action", e.action}};
      if (e.live) row["live"] = true;
      events.push_back(row);
    }
    j["events"] = events;
  }
  // The events as run (docs/control-room.md): the scenario's, the swaps that were neither
  // scheduled nor events (live `quadsmc swap`, failovers: a take-over at a step is the same
  // command as a planned swap there) and what the monitor saw start and stop live; `quadsmc sim
  // CONFIG --events-from summary.json` runs them again.
  {
    std::vector<std::pair<Tick, std::string>> as_run;
    std::vector<Tick> planned;
    for (const config::SwapAt& sw : sc.SwapSchedule()) planned.push_back(sw.step);
    for (const config::EventEntry& e : sc.events) as_run.push_back({sc.StepOf(e.t_s), e.action});
    bool live = !stats.live_events.empty();
    for (const monitor::SwapTransient& w : m.swaps) {
      if (std::find(planned.begin(), planned.end(), w.step) != planned.end()) continue;
      as_run.push_back({w.step, "swap " + name_of(w.to)});
      live = true;
    }
    for (const auto& le : stats.live_events) as_run.push_back(le);
    std::stable_sort(as_run.begin(), as_run.end(),
                     [](const auto& x, const auto& y) { return x.first < y.first; });
    if (live) {
      nlohmann::ordered_json events = nlohmann::ordered_json::array();
      for (const auto& [step, action] : as_run) {
        events.push_back({{"step", step}, {"t_s", sc.TimeOf(step)}, {"action", action}});
      }
      j["events_as_run"] = events;
    }
  }
  if (sc.guidance.law == guidance::GuidanceLaw::kWaypoints) {  // for the top view (figures.py)
    nlohmann::ordered_json points = nlohmann::ordered_json::array();
    for (const guidance::Waypoint& w : sc.guidance.waypoints.points) points.push_back({w.x, w.y});
    j["waypoints"] = {{"points", points}, {"closed", sc.guidance.waypoints.closed}};
  }
  WriteText(path, j.dump(2) + '\n');
}

void WriteCutShortSummary(const std::string& path, const config::Scenario& sc, const std::string& reason,
                          long long rows_logged) {
  std::string why;  // one line
  for (char ch : reason) {
    if (static_cast<unsigned char>(ch) >= 0x20) why += ch;
  }
  nlohmann::ordered_json j;
  j["scenario"] = sc.scenario.name;
  j["config_hash"] = sc.config_hash;
  j["run"] = "distributed";
  j["cut_short"] = true;
  j["reason"] = why;
  j["rows_logged"] = rows_logged < 0 ? 0 : rows_logged;
  j["last_logged_step"] = rows_logged <= 0 ? -1 : rows_logged - 1;
  j["verdict"] = {{"pass", false}, {"failures", {"run cut short: " + why}}};
  // Top-level members one per line, nested values on the member's line.
  std::string text = "{\n";
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it != j.begin()) text += ",\n";
    text += "  " + nlohmann::ordered_json(it.key()).dump() + ": " + OneLine(it.value());
  }
  WriteText(path, text + "\n}\n");
}

void PrintReport(const config::Scenario& sc, const RunResult& r, const RunStats& stats,
                 const std::string& out_dir, const std::vector<std::string>& figures) {
  std::printf("verdict: %s (%s run of %s, %lld steps, %.3f s wall)\n",
              r.verdict.pass ? "PASS" : "FAIL", stats.kind.c_str(), sc.scenario.name.c_str(),
              static_cast<long long>(r.monitor.m.steps), r.wall_s);
  for (const std::string& f : r.verdict.failures) std::printf("  failed: %s\n", f.c_str());
  for (const monitor::SwapTransient& w : r.monitor.m.swaps) {
    const std::string from = config::VariantNameOfId(w.from, sc);
    const std::string to = config::VariantNameOfId(w.to, sc);
    std::printf("swap at t = %g s (step %lld): %s -> %s, |du1| %.3g (max of the %d steps before "
                "%.3g, ratio %.3g; max after %.3g), peak |s2| %.3g in 1 s, re-settled after %g s\n",
                w.t, static_cast<long long>(w.step), from.c_str(), to.c_str(), w.du1_at_swap, monitor::kSwapHistorySteps,
                w.max_du1_before, w.ratio, w.max_du1_after, w.peak_abs_s2_after,
                w.resettle_time_s);
  }
  if (stats.realtime) {
    std::printf("real time: %lld misses, %.1f steps/s achieved (configured %.1f)\n",
                static_cast<long long>(stats.misses), stats.achieved_rate_hz,
                sc.scenario.speed_factor / sc.dt());
  }
  std::printf("telemetry: %s/telemetry.csv\nsummary: %s/summary.json\n", out_dir.c_str(),
              out_dir.c_str());
  for (const std::string& f : figures) std::printf("figure: %s\n", f.c_str());
  std::fflush(stdout);
}

std::vector<std::string> RenderFigures(const std::string& out_dir) {
  const std::string cmd = "/usr/bin/python3 '" + std::string(QUADSMC_FIGURES_SCRIPT) + "' '" +
                          out_dir + "/telemetry.csv' '" + out_dir + "' >/dev/null";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) {
    throw std::runtime_error("figure rendering failed (exit " +
                             std::to_string(WIFEXITED(rc) ? WEXITSTATUS(rc) : rc) + "): " + cmd);
  }
  std::vector<std::string> figs;
  for (int i = 2; i <= 5; ++i) figs.push_back(out_dir + "/fig" + std::to_string(i) + ".png");
  for (const char* f : {"/path.png", "/cross_track.png"}) {  // path laws only (figures.py)
    if (std::ifstream(out_dir + f).good()) figs.push_back(out_dir + f);
  }
  return figs;
}

/// `--events-from SUMMARY`: the run's events as run (summary.json "events_as_run", else
/// "events") as one `events=[...]` override. Throws ConfigError naming the file.
std::string EventsOverrideOf(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("--events-from " + path + ": cannot be read\n");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw ConfigError("--events-from " + path + ": not JSON: " + e.what() + "\n");
  }
  const char* key = j.contains("events_as_run") ? "events_as_run" : "events";
  std::string out = "events=[";
  if (j.contains(key)) {
    if (!j[key].is_array()) throw ConfigError("--events-from " + path + ": " + key + " is not a list\n");
    for (std::size_t i = 0; i < j[key].size(); ++i) {
      const nlohmann::json& e = j[key][i];
      if (!e.contains("t_s") || !e["t_s"].is_number() || !e.contains("action") || !e["action"].is_string()) {
        throw ConfigError("--events-from " + path + ": " + key + "." + std::to_string(i) +
                                   ": needs a number t_s and a text action\n");
      }
      const std::string action = e["action"].get<std::string>();
      if (action.find('\'') != std::string::npos) {
        throw ConfigError("--events-from " + path + ": " + key + "." + std::to_string(i) +
                                   ".action: a quote in '" + action + "'\n");
      }
      out += std::string(i > 0 ? ", " : "") + "{t_s: " + Num(e["t_s"].get<double>()) +
             ", action: '" + action + "'}";
    }
  }
  return out + "]";
}


}  // namespace quadsmc::sim
