#include "quadsmc/sim/fleet.hpp"

#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

namespace quadsmc::sim {
namespace {

std::string VehicleName(const config::VehiclePlan& p) {
  std::string s = "fleet vehicle " + std::to_string(p.index) + " (id " + std::to_string(p.id);
  if (!p.origin.empty()) s += ", " + p.origin;
  return s + ")";
}

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

/// The smallest pairwise distance among `n` points (xyz interleaved) and its pair: a sweep over
/// x (points sorted by x; a pair further apart in x than the best so far is not looked at).
void MinPair(const std::vector<double>& p, std::vector<std::size_t>* order, double* best, std::size_t* a,
             std::size_t* b) {
  const std::size_t n = p.size() / 3;
  order->resize(n);
  std::iota(order->begin(), order->end(), 0);
  std::sort(order->begin(), order->end(), [&](std::size_t i, std::size_t j) {
    return p[3 * i] < p[3 * j] || (p[3 * i] == p[3 * j] && i < j);
  });
  double d2best = std::numeric_limits<double>::infinity();
  for (std::size_t u = 0; u < n; ++u) {
    const std::size_t i = (*order)[u];
    for (std::size_t v = u + 1; v < n; ++v) {
      const std::size_t j = (*order)[v];
      const double dx = p[3 * j] - p[3 * i];
      if (dx * dx >= d2best) break;
      const double dy = p[3 * j + 1] - p[3 * i + 1];
      const double dz = p[3 * j + 2] - p[3 * i + 2];
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (d2 < d2best) {
        d2best = d2;
        *a = std::min(i, j);
        *b = std::max(i, j);
      }
    }
  }
  *best = std::sqrt(d2best);
}

}  // namespace

std::vector<FleetVehicleRun> LoadFleet(const config::ParsedScenario& parsed, const std::vector<std::string>& sets,
                                       const config::Scenario& base) {
  std::vector<FleetVehicleRun> out;
  std::string errors;
  const std::vector<config::VehiclePlan> plan =
      config::PlanFleet(base.fleet, base.scenario.vehicle_id, base.initial.position);
  out.reserve(plan.size());
  for (const config::VehiclePlan& p : plan) {
    std::vector<std::string> o = sets;
    o.insert(o.end(), p.overrides.begin(), p.overrides.end());
    try {
      out.push_back({p, config::LoadScenarioReusingParse(parsed, o)});
    } catch (const ConfigError& e) {
      std::string what = e.what();
      std::size_t start = 0;
      while (start < what.size()) {  // one problem per line, each naming the vehicle
        std::size_t end = what.find('\n', start);
        if (end == std::string::npos) end = what.size();
        if (end > start) errors += VehicleName(p) + ": " + what.substr(start, end - start) + "\n";
        start = end + 1;
      }
    }
  }
  if (!errors.empty()) throw ConfigError(errors);
  // Followers (guidance.law follow): a leader of the fleet, not itself, no cycle.
  const auto n = static_cast<std::int32_t>(out.size());
  auto leader_of = [&](std::int32_t i) {
    const config::Scenario& s = out[static_cast<std::size_t>(i)].scenario;
    return s.guidance.law == guidance::GuidanceLaw::kFollow ? s.guidance.follow.leader : -1;
  };
  for (std::int32_t i = 0; i < n; ++i) {
    const std::int32_t l = leader_of(i);
    if (l < 0) continue;
    const std::string who = VehicleName(out[static_cast<std::size_t>(i)].plan) + ": guidance.follow.leader: ";
    if (l >= n) {
      errors += who + "must be a vehicle of the fleet, in [0, " + std::to_string(n - 1) + "] (got " +
                std::to_string(l) + ")\n";
    } else if (l == i) {
      errors += who + "a vehicle cannot follow itself\n";
    } else {
      std::int32_t j = l;
      for (std::int32_t hops = 0; j >= 0 && j < n && hops <= n; ++hops) {
        if (j == i) {
          errors += who + "the leaders form a cycle back to vehicle " + std::to_string(i) + "\n";
          break;
        }
        j = leader_of(j);
      }
    }
  }
  if (!errors.empty()) throw ConfigError(errors);
  return out;
}

FleetResult RunFleet(const std::vector<FleetVehicleRun>& vehicles, const config::FleetBlock& fleet,
                     const FleetOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  FleetResult r;
  const std::size_t n = vehicles.size();
  r.vehicles.resize(n);
  std::vector<std::vector<double>> tracks(n);
  std::vector<std::vector<double>> velocities(n);  // of the leaders only
  std::vector<std::int32_t> leader(n, -1);
  std::vector<bool> is_leader(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    const config::Scenario& s = vehicles[i].scenario;
    if (s.guidance.law == guidance::GuidanceLaw::kFollow) {
      leader[i] = s.guidance.follow.leader;
      is_leader[static_cast<std::size_t>(leader[i])] = true;
    }
  }
  // Waves: the vehicles that follow nobody, then their followers, ...: a wave runs in parallel
  // once every leader of it has flown (LoadFleet refused cycles).
  std::vector<int> wave(n, -1);
  int waves = 0;
  for (std::size_t i = 0; i < n; ++i) {
    int depth = 0;
    for (std::int32_t j = leader[i]; j >= 0; j = leader[static_cast<std::size_t>(j)]) ++depth;
    wave[i] = depth;
    waves = std::max(waves, depth + 1);
  }
  std::vector<std::size_t> queue;  // the vehicles of the wave being run
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex mu;
  std::vector<std::string> failures;
  std::vector<double> cpu(n, 0.0);
  auto work = [&] {
    for (std::size_t q = next++; q < queue.size(); q = next++) {
      const std::size_t i = queue[q];
      const FleetVehicleRun& v = vehicles[i];
      const double c0 = ThreadCpuSeconds();
      FleetLink link;
      link.position = &tracks[i];
      if (is_leader[i]) link.velocity = &velocities[i];
      if (leader[i] >= 0) {
        link.leader_position = &tracks[static_cast<std::size_t>(leader[i])];
        link.leader_velocity = &velocities[static_cast<std::size_t>(leader[i])];
      }
      try {
        RunResult res;
        if (!options.out.empty()) {
          const std::string dir = options.out + "/vehicles/" + std::to_string(v.plan.id);
          MakeDirs(dir);
          {
            monitor::TelemetryWriter writer(dir + "/telemetry.csv");
            res = RunInProcess(v.scenario, &writer, {}, nullptr, nullptr, &link);
            writer.Flush();
          }
          WriteSummary(dir + "/summary.json", v.scenario, res, RunStats{});
        } else {
          res = RunInProcess(v.scenario, nullptr, {}, nullptr, nullptr, &link);
        }
        r.vehicles[i] = {v.plan, std::move(res)};
      } catch (const std::exception& e) {
        const std::lock_guard<std::mutex> lock(mu);
        failures.push_back(VehicleName(v.plan) + ": " + e.what());
      }
      cpu[i] = ThreadCpuSeconds() - c0;
      const std::lock_guard<std::mutex> lock(mu);
      ++done;
      if (options.progress) options.progress(done, n);
    }
  };
  const unsigned cores = options.jobs > 0 ? static_cast<unsigned>(options.jobs) : std::thread::hardware_concurrency();
  for (int w = 0; w < waves && failures.empty(); ++w) {
    queue.clear();
    for (std::size_t i = 0; i < n; ++i) {
      if (wave[i] == w) queue.push_back(i);
    }
    next = 0;
    const unsigned jobs = std::max(1u, std::min<unsigned>(cores, static_cast<unsigned>(queue.size())));
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < jobs; ++t) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
  }
  if (!failures.empty()) {
    std::sort(failures.begin(), failures.end());
    std::string all;
    for (const std::string& f : failures) all += f + "\n";
    throw std::runtime_error(all);
  }
  for (const double c : cpu) r.cpu_s += c;
  FinishFleet(vehicles, fleet, tracks, options.out, &r);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return r;
}

void FinishFleet(const std::vector<FleetVehicleRun>& vehicles, const config::FleetBlock& fleet,
                 const std::vector<std::vector<double>>& tracks, const std::string& out, FleetResult* result) {
  FleetResult& r = *result;
  const std::size_t n = vehicles.size();
  r.passed = 0;
  for (const FleetVehicleResult& v : r.vehicles) r.passed += v.result.verdict.pass ? 1 : 0;
  // The separation, step by step (every vehicle has the same steps: the pattern changes only
  // positions and ids; a vehicle's own set may change its duration, then the common steps).
  // At step k the vehicles whose track reaches k count (a vehicle with a shorter run, or one a
  // distributed fleet retired, has left): the steps where at least two vehicles fly.
  std::vector<std::size_t> lengths;
  for (const std::vector<double>& t : tracks) lengths.push_back(t.size() / 3);
  std::sort(lengths.begin(), lengths.end(), std::greater<>());
  const std::size_t steps = lengths.size() >= 2 ? lengths[1] : 0;
  r.min_separation_m = std::numeric_limits<double>::infinity();
  if (n >= 2) {
    r.separation.resize(steps);
    std::vector<double> p;
    std::vector<std::size_t> who;  // p's vehicles
    p.reserve(3 * n);
    who.reserve(n);
    std::vector<std::size_t> order;
    for (std::size_t k = 0; k < steps; ++k) {
      p.clear();
      who.clear();
      for (std::size_t i = 0; i < n; ++i) {
        if (tracks[i].size() / 3 <= k) continue;
        for (std::size_t c = 0; c < 3; ++c) p.push_back(tracks[i][3 * k + c]);
        who.push_back(i);
      }
      double d = 0;
      std::size_t a = 0, b = 0;
      MinPair(p, &order, &d, &a, &b);
      r.separation[k] = d;
      if (d < r.min_separation_m) {
        r.min_separation_m = d;
        r.min_separation_step = static_cast<Tick>(k);
        r.min_pair_a = vehicles[who[a]].plan.id;
        r.min_pair_b = vehicles[who[b]].plan.id;
      }
    }
  }
  r.separation_ok = !(fleet.min_separation_m > 0) || r.min_separation_m >= fleet.min_separation_m;
  r.pass = r.separation_ok && r.passed == static_cast<std::int32_t>(n);
  if (!out.empty() && n >= 1) {
    // The tracks for the top view, every 100th step and the last (fleet_tracks.csv).
    std::ofstream csv(out + "/fleet_tracks.csv");
    csv << "t,id,x,y,z\n";
    const double dt = vehicles[0].scenario.dt();
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t m = tracks[i].size() / 3;
      for (std::size_t k = 0; k < m; k += (k + 100 < m || k + 1 == m) ? 100 : (m - 1 - k)) {
        csv << static_cast<double>(k) * dt << ',' << vehicles[i].plan.id << ',' << tracks[i][3 * k] << ','
            << tracks[i][3 * k + 1] << ',' << tracks[i][3 * k + 2] << '\n';
        if (k + 1 == m) break;
      }
    }
    if (!csv) throw std::runtime_error("cannot write " + out + "/fleet_tracks.csv");
  }
}

void WriteFleetSummary(const std::string& out, const config::Scenario& base, const FleetResult& r,
                       const std::string& kind) {
  nlohmann::json j;
  j["scenario"] = base.scenario.name;
  j["config"] = base.source;
  j["config_hash"] = base.config_hash;
  j["kind"] = kind;
  j["vehicles_count"] = r.vehicles.size();
  j["passed"] = r.passed;
  j["fleet_verdict"] = r.pass ? "PASS" : "FAIL";
  nlohmann::json sep;
  if (r.vehicles.size() >= 2) {
    sep["min_m"] = r.min_separation_m;
    sep["step"] = r.min_separation_step;
    sep["t_s"] = static_cast<double>(r.min_separation_step) * base.dt();
    sep["pair"] = {r.min_pair_a, r.min_pair_b};
  }
  sep["bound_m"] = base.fleet.min_separation_m;
  sep["ok"] = r.separation_ok;
  j["separation"] = sep;
  j["wall_s"] = r.wall_s;
  j["cpu_s"] = r.cpu_s;
  nlohmann::json list = nlohmann::json::array();
  for (const FleetVehicleResult& v : r.vehicles) {
    nlohmann::json e;
    e["index"] = v.plan.index;
    e["id"] = v.plan.id;
    e["offset_m"] = {v.plan.dx, v.plan.dy};
    e["overrides"] = v.plan.overrides;
    e["verdict"] = v.result.verdict.pass ? "PASS" : "FAIL";
    e["failures"] = v.result.verdict.failures;
    nlohmann::json metrics;
    for (const auto& [name, value] : SummaryMetrics(v.result.monitor.m)) {
      if (std::isfinite(value)) metrics[name] = value;
    }
    e["metrics"] = metrics;
    list.push_back(e);
  }
  j["vehicles"] = list;
  std::ofstream f(out + "/summary.json");
  f << j.dump(2) << '\n';
  if (!f) throw std::runtime_error("cannot write " + out + "/summary.json");
  std::ofstream csv(out + "/separation.csv");
  csv << "t,min_separation_m\n";
  csv.precision(17);
  for (std::size_t k = 0; k < r.separation.size(); ++k) {
    csv << static_cast<double>(k) * base.dt() << ',' << r.separation[k] << '\n';
  }
  if (!csv) throw std::runtime_error("cannot write " + out + "/separation.csv");
}

void PrintFleetReport(const config::Scenario& base, const FleetResult& r, const std::string& out,
                      const std::vector<std::string>& figs) {
  const double steps = static_cast<double>(base.last_tick() + 1) * static_cast<double>(r.vehicles.size());
  std::printf("fleet verdict: %s (%d of %zu vehicles pass the verdict", r.pass ? "PASS" : "FAIL", r.passed,
              r.vehicles.size());
  if (base.fleet.min_separation_m > 0) {
    std::printf("; separation bound %g m %s", base.fleet.min_separation_m, r.separation_ok ? "held" : "BROKEN");
  }
  std::printf(")\n");
  std::printf("minimum separation: %.6g m at t = %.3f s (vehicles %d and %d)\n", r.min_separation_m,
              static_cast<double>(r.min_separation_step) * base.dt(), r.min_pair_a, r.min_pair_b);
  int shown = 0;
  for (const FleetVehicleResult& v : r.vehicles) {
    if (v.result.verdict.pass || shown >= 10) continue;
    ++shown;
    std::printf("  vehicle %d FAIL: %s\n", v.plan.id,
                v.result.verdict.failures.empty() ? "" : v.result.verdict.failures[0].c_str());
  }
  if (r.vehicles.size() - static_cast<std::size_t>(r.passed) > 10) {
    std::printf("  ... (%zu failing vehicles in all: summary.json)\n", r.vehicles.size() - static_cast<std::size_t>(r.passed));
  }
  if (r.cpu_s > 0) {
    std::printf("cost: %.3f s wall, %.3f s CPU for %.0f vehicle-steps (%.3f us CPU per vehicle-step)\n", r.wall_s,
                r.cpu_s, steps, 1e6 * r.cpu_s / steps);
  } else {
    std::printf("cost: %.3f s wall for %.0f vehicle-steps (%.3f us wall per vehicle-step)\n", r.wall_s, steps,
                1e6 * r.wall_s / steps);
  }
  std::printf("summary: %s/summary.json\nper vehicle: %s/vehicles/ID/{telemetry.csv,summary.json}\n", out.c_str(),
              out.c_str());
  for (const std::string& f : figs) std::printf("figure: %s\n", f.c_str());
}

std::string RenderFleetTopView(const std::string& out, const FleetResult& /*r*/) {
  const std::string cmd = "/usr/bin/python3 '" + std::string(QUADSMC_FLEET_SCRIPT) + "' '" + out +
                          "/fleet_tracks.csv' '" + out + "/separation.csv' '" + out + "' >/dev/null";
  const int rc = std::system(cmd.c_str());
  if (rc != 0) throw std::runtime_error("fleet figure rendering failed (exit " + std::to_string(rc) + "): " + cmd);
  return out + "/fleet_top.png";
}

}  // namespace quadsmc::sim
