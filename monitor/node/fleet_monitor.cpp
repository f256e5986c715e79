// quadsmc-monitor of a fleet (docs/fleet.md): every vehicle's rows assembled from the chunks of
// PlantState, Telemetry and Disturbance (monitor::RowAssembler per vehicle), judged and written
// as `quadsmc sim` of the fleet writes them: OUT/vehicles/ID/{telemetry.csv,summary.json}, the
// fleet's summary.json, separation.csv, fleet_tracks.csv, the top view and the first vehicle's
// figures. Its exit code is the fleet verdict.
#include "fleet_monitor.hpp"

#include "monitor_run.hpp"

#include <algorithm>
#include <cstdio>
#include <deque>
#include <memory>
#include <thread>

#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/monitor/assembler.hpp"
#include "quadsmc/monitor/monitor.hpp"
#include "quadsmc/runtime/fleet.hpp"
#include "quadsmc/sim/fleet.hpp"
#include "quadsmc/sim/runner.hpp"

namespace quadsmc::monitor_node {
namespace {

struct Vehicle {
  Vehicle(const sim::FleetVehicleRun& v, const std::string& dir, bool telemetry)
      : sc(&v.scenario),
        id(v.plan.id),
        rows(v.scenario.last_tick(), v.scenario.scenario.tick_ns),
        judge(v.scenario.monitor),
        guid(v.scenario.guidance, v.scenario.plant.drag),
        writer(telemetry ? std::make_unique<monitor::TelemetryWriter>(dir + "/telemetry.csv") : nullptr) {
    track.reserve(3 * static_cast<std::size_t>(v.scenario.last_tick() + 1));
  }
  const config::Scenario* sc;
  std::int32_t id;
  monitor::RowAssembler rows;
  const monitor::Monitor judge;
  guidance::Guidance guid;
  guidance::GuidanceState gs;
  std::unique_ptr<monitor::TelemetryWriter> writer;  // null: --no-telemetry
  sim::RunResult res;
  std::vector<double> track;
  Tick retired_at{-1};  // the plant retired it at this step (its rows end before it)
  std::int32_t shard{0};
  std::vector<std::int32_t> lineup;  // its variants by lineup place
};

/// "fleet verdict so far (step K): P pass, F fail; failing: 7, 12, ...": each vehicle's verdict on
/// the rows logged until now, for the health tools (Status.detail, 127 characters). Early in a
/// run the criteria that need time (the reaching times) fail every vehicle: "so far".
std::string VerdictSoFar(const std::deque<Vehicle>& vehicles, Tick logged) {
  int pass = 0;
  std::string failing;
  for (const Vehicle& v : vehicles) {
    if (v.judge.Judge(v.res.monitor).pass) {
      ++pass;
    } else if (failing.size() < 60) {
      failing += (failing.empty() ? "" : ", ") + std::to_string(v.id);
    }
  }
  const auto fail = static_cast<int>(vehicles.size()) - pass;
  std::string s = "fleet verdict so far (step " + std::to_string(logged) + "): " + std::to_string(pass) + " pass, " +
                  std::to_string(fail) + " fail";
  if (fail > 0) s += "; failing: " + failing + (failing.size() >= 60 ? ", ..." : "");
  return s;
}

}  // namespace

int RunFleet(const config::Scenario& base, const runtime::NodeArgs& args) {
  const sim::DistributedFleet fleet = sim::LoadDistributedFleet(base, args.sets, args.shards);
  runtime::Bus bus(base, args, runtime::kMonitor);
  bus.set_fleet(static_cast<std::int32_t>(fleet.vehicles.size()));
  sim::MakeDirs(args.out);
  std::deque<Vehicle> vehicles;
  for (const sim::FleetVehicleRun& v : fleet.vehicles) {
    const std::string dir = args.out + "/vehicles/" + std::to_string(v.plan.id);
    sim::MakeDirs(dir);
    vehicles.emplace_back(v, dir, !args.no_telemetry);
    const std::size_t i = vehicles.size() - 1;
    while (sim::ShardRange(fleet.vehicles.size(), vehicles.back().shard, args.shards).second <= i) ++vehicles.back().shard;
    vehicles.back().lineup = fleet.lineups[i];
  }
  dds::Reader<quadsmc_msg_FleetPlantState> states(bus.participant, bus.fleet_state_topic(), runtime::Bus::DataQos());
  dds::Reader<quadsmc_msg_FleetTelemetry> tel(bus.participant, bus.fleet_telemetry_topic(), runtime::Bus::DataQos());
  dds::Reader<quadsmc_msg_FleetDisturbance> dist(bus.participant, bus.fleet_disturbance_topic(),
                                                 runtime::Bus::DataQos());
  bus.Watch(states);
  bus.Watch(tel);
  bus.Watch(dist);
  // Telemetry from one controller process per shard and place in the lineup.
  const auto shards = static_cast<std::uint32_t>(args.shards * static_cast<std::int32_t>(fleet.lineups.front().size()));
  bus.PublishStatus({runtime::kStarting, -1, "waiting for discovery"});
  runtime::WaitUntil([&] {
    return states.MatchedCount() >= 1 && tel.MatchedCount() >= shards && dist.MatchedCount() >= 1;
  }, base.dds.discovery_timeout_s, "the plant, controller shards and disturbance writers");
  bus.PublishStatus({runtime::kReady, -1});
  std::vector<quadsmc_msg_FleetPlantState> b1;
  std::vector<quadsmc_msg_FleetTelemetry> b2;
  std::vector<quadsmc_msg_FleetDisturbance> b3;
  std::vector<dds::SampleMeta> meta;
  meta.reserve(64);
  std::int64_t rejected = 0;
  std::string why;
  auto vehicle_of = [&](std::int32_t id) -> Vehicle* {
    const std::int64_t i = fleet.IndexOf(id);
    if (i < 0) {
      ++rejected;
      return nullptr;
    }
    return &vehicles[static_cast<std::size_t>(i)];
  };
  auto drain = [&] {
    runtime::TakeItems(&states, &b1, &meta, &rejected, [&](const quadsmc_msg_PlantState& m) {
      Vehicle* v = vehicle_of(m.vehicle_id);
      if (v == nullptr) return;
      if (m.active_variant == msg::kRetiredVariant) {
        v->retired_at = m.tick;
        std::fprintf(stderr, "quadsmc-monitor: vehicle %d retired by the plant at step %lld; its rows end there\n",
                     v->id, static_cast<long long>(m.tick));
        return;
      }
      monitor::StateSample p;
      if (!msg::Decode(m, &p.state, &why)) throw std::runtime_error("invalid PlantState of vehicle " + std::to_string(v->id) + ": " + why);
      p.active_variant = m.active_variant;
      const AppliedCommand applied = msg::AppliedOf(m);
      p.applied_variant = applied.variant;
      p.applied = applied.command;
      v->rows.AddState(p);
    });
    runtime::TakeItems(&tel, &b2, &meta, &rejected, [&](const quadsmc_msg_Telemetry& m) {
      Vehicle* v = vehicle_of(m.vehicle_id);
      if (v == nullptr) return;
      SlidingTelemetry s;
      Command c;
      if (!msg::Decode(m, &s, &c, &why)) throw std::runtime_error("invalid Telemetry of vehicle " + std::to_string(v->id) + ": " + why);
      v->rows.AddTelemetry(m.variant, s, c);
    });
    runtime::TakeItems(&dist, &b3, &meta, &rejected, [&](const quadsmc_msg_Disturbance& m) {
      Vehicle* v = vehicle_of(m.vehicle_id);
      if (v == nullptr) return;
      DisturbanceSample d;
      if (!msg::Decode(m, &d, &why)) throw std::runtime_error("invalid Disturbance of vehicle " + std::to_string(v->id) + ": " + why);
      v->rows.AddDisturbance(d.tick, d.start);
    });
  };
  // Row k of a vehicle, as the in-process runner logs it (sim/runner.cpp) and the one-vehicle
  // monitor does (monitor_run.cpp).
  auto log_row = [](Vehicle* v, monitor::TelemetryRow row) {
    const guidance::PathPoint pp = v->guid.Path(row.t);
    if (pp.valid) {
      const guidance::PathError pe = guidance::ErrorFrom(pp, row.state.x, row.state.y);
      row.path = {true, pp.x, pp.y, pe.cross, pe.along, pp.straight};
    }
    const Reference ref = v->guid.Step({row.state.tick, row.t}, v->sc->dt(), &v->gs, &row.state);
    const guidance::Feasibility fe = v->guid.CheckReference(ref);
    row.flyable = {fe.rule, fe.value, fe.limit};
    v->judge.Step(row, &v->res.monitor);
    if (v->writer) v->writer->Write(row);
    v->track.push_back(row.state.x);
    v->track.push_back(row.state.y);
    v->track.push_back(row.state.z);
  };
  // Why the Telemetry that row next() of `v` waits for can no longer come ("" if it still may):
  // the process that serves that variant for v's shard sent later steps (one writer's samples
  // arrive in order), or it is gone (left the domain, or silent for liveness::kLostAfterS): a
  // controller killed between its Telemetry chunk and its Command chunk, the Telemetry lost with
  // it. As the one-vehicle monitor does, the row is then logged without it.
  auto cannot_come = [&](const Vehicle& v, std::int32_t variant) -> std::string {
    if (v.rows.TelemetryPassed(variant)) return "its controller already sent later steps";
    const auto place = static_cast<std::int32_t>(std::find(v.lineup.begin(), v.lineup.end(), variant) - v.lineup.begin());
    for (const auto& [key, st] : bus.cached_peers()) {
      if (key.first == runtime::kController && st.shard == v.shard && st.lineup == place && !bus.Gone(key) &&
          bus.AgeOf(key) < liveness::kLostAfterS) {
        return "";  // alive: it may still come
      }
    }
    return "the controller process of its shard is gone";
  };
  const Tick last = base.last_tick();
  runtime::Stopwatch wall;
  runtime::Stopwatch heartbeat;
  runtime::Stopwatch stuck;
  Tick logged = -1;  // every vehicle has logged up to here
  while (logged < last) {
    if (dds::ShutdownRequested()) throw std::runtime_error("interrupted at step " + std::to_string(logged + 1));
    std::this_thread::sleep_for(std::chrono::milliseconds(2));  // off the critical path: in batches
    drain();
    Tick all = last;
    for (Vehicle& v : vehicles) {
      monitor::TelemetryRow row;
      while (v.retired_at < 0 || v.rows.next() < v.retired_at) {
        if (v.rows.PopComplete(&row)) {
          log_row(&v, row);
          continue;
        }
        std::int32_t variant = -1;
        if (v.rows.awaiting(&variant) != monitor::Awaiting::kTelemetry || stuck.seconds() < 0.5) break;
        const std::string gone = cannot_come(v, variant);
        const Tick k = v.rows.next();
        if (gone.empty() || !v.rows.PopWithoutTelemetry(&row)) break;
        std::fprintf(stderr, "quadsmc-monitor: vehicle %d: step %lld is logged without Telemetry (%s); sliding "
                     "variables nan, command as applied by the plant\n", v.id, static_cast<long long>(k), gone.c_str());
        log_row(&v, row);
      }
      // A retired vehicle's rows end before its retirement step (its next PlantState never came).
      if (v.retired_at < 0 || v.rows.next() < v.retired_at) all = std::min(all, v.rows.next() - 1);
    }
    if (all != logged) {
      logged = all;
      stuck.Reset();
    }
    if (heartbeat.seconds() > liveness::kHeartbeatS) {
      heartbeat.Reset();
      bus.set_rejected(rejected);
      bus.PublishStatus({runtime::kRunning, logged, VerdictSoFar(vehicles, logged)});
      const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
      if (plant != nullptr && plant->state == runtime::kFailed) {
        throw std::runtime_error("the plant failed at step " + std::to_string(plant->tick) + ": " +
                                 msg::GetText(plant->detail));
      }
      if (plant != nullptr && plant->tick > logged + 1 && stuck.seconds() > base.dds.watchdog_s + 10.0) {
        throw std::runtime_error("step " + std::to_string(logged + 1) + " cannot be logged for every vehicle (the plant is at step " +
                                 std::to_string(plant->tick) + ")");
      }
    }
  }
  sim::FleetResult r;
  std::vector<std::vector<double>> tracks;
  sim::RunStats stats = DistributedStats(&bus, base);
  stats.rows_without_telemetry = 0;
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    Vehicle& v = vehicles[i];
    if (v.writer) v.writer->Flush();
    v.res.verdict = v.judge.Judge(v.res.monitor);
    if (v.retired_at >= 0) {
      v.res.verdict.pass = false;
      v.res.verdict.failures.insert(v.res.verdict.failures.begin(),
                                    "retired by the plant at step " + std::to_string(v.retired_at) +
                                        ": its controller kept sending invalid commands (the plant's log says which)");
    }
    v.res.wall_s = wall.seconds();
    sim::RunStats own = stats;  // with this vehicle's rows logged without Telemetry
    own.rows_without_telemetry = v.rows.rows_without_telemetry();
    for (const monitor::StepRange& s : v.rows.ranges_without_telemetry()) own.steps_without_telemetry.emplace_back(s.first, s.last);
    sim::WriteSummary(args.out + "/vehicles/" + std::to_string(v.id) + "/summary.json", *v.sc, v.res, own);
    r.vehicles.push_back({fleet.vehicles[i].plan, v.res});
    tracks.push_back(std::move(v.track));
  }
  sim::FinishFleet(fleet.vehicles, base.fleet, tracks, args.out, &r);
  r.wall_s = wall.seconds();
  sim::WriteFleetSummary(args.out, base, r, "fleet, distributed");
  std::vector<std::string> figs;
  figs.push_back(sim::RenderFleetTopView(args.out, r));
  if (!args.no_telemetry) {  // the first vehicle's paper figures, from its telemetry.csv
    for (const std::string& f : sim::RenderFigures(args.out + "/vehicles/" + std::to_string(r.vehicles[0].plan.id))) {
      figs.push_back(f);
    }
  }
  sim::PrintFleetReport(base, r, args.out, figs);
  std::fflush(stdout);
  runtime::StatusReport done(runtime::kDone, last, r.pass ? std::string() : "failed: the fleet verdict");
  done.verdict = r.pass ? 1 : 0;
  bus.PublishStatus(done);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // let the status go out
  return r.pass ? 0 : 1;
}

}  // namespace quadsmc::monitor_node
