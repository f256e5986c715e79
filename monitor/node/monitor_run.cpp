// The monitor role of a distributed run (the body of quadsmc-monitor): logs every step it
// receives (PlantState, Telemetry, Disturbance of step k), checks the sliding variables against
// the criteria, writes telemetry.csv, summary.json and the figures exactly as `quadsmc sim` does.
// A step whose Telemetry can no longer come (its controller was lost; docs/multihost.md) is
// logged without it and counted.
#include "monitor_run.hpp"

#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <limits>
#include <memory>
#include <thread>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/monitor/assembler.hpp"
#include "quadsmc/monitor/monitor.hpp"
#include "quadsmc/monitor/shadow.hpp"
#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/runtime/param_follower.hpp"
#include "quadsmc/runtime/pins.hpp"
#include "quadsmc/sim/runner.hpp"

namespace quadsmc::monitor_node {
namespace {

std::string RangesText(const std::vector<monitor::StepRange>& ranges) {
  std::string s;
  for (const monitor::StepRange& r : ranges) {
    if (!s.empty()) s += ", ";
    s += std::to_string(r.first);
    if (r.last != r.first) s += "-" + std::to_string(r.last);
  }
  return s;
}

/// The monitor's readers and their take buffers.
struct Inputs {
  Inputs(runtime::Bus* bus, const std::vector<std::string>& sets)
      : states(bus->participant, bus->plant_state_topic(), runtime::Bus::DataQos()),
        tel(bus->participant, bus->telemetry_topic(), runtime::Bus::DataQos()),
        dist(bus->participant, bus->disturbance_topic(), runtime::Bus::DataQos()),
        pins(bus, "quadsmc-monitor"),
        params(bus, &pins, sets) {
    meta.reserve(512);
    bus->Watch(states);
    bus->Watch(tel);
    bus->Watch(dist);
  }
  dds::Reader<quadsmc_msg_PlantState> states;
  dds::Reader<quadsmc_msg_Telemetry> tel;
  dds::Reader<quadsmc_msg_Disturbance> dist;
  std::vector<quadsmc_msg_PlantState> b1;
  std::vector<quadsmc_msg_Telemetry> b2;
  std::vector<quadsmc_msg_Disturbance> b3;
  std::vector<dds::SampleMeta> meta;
  // Each input only from the process that announced its role (the controller: its variant).
  runtime::SourcePins pins;
  // The live parameter changes: guidance.* ones change the path and feasibility of the rows
  // from their step on (as in process); all of them go to summary.json.
  runtime::ParamFollower params;
  // PlantState.param_epoch where it changes: (first step, epoch). Row k is logged once the
  // changes due by k are known.
  std::map<Tick, std::int32_t> epoch_from;
};

/// Every variant's command of the steps whose shadow row is not written yet (the standbys'
/// offers), and the newest step each variant sent.
struct Offers {
  std::map<std::pair<Tick, std::int32_t>, Command> command;
  std::map<std::int32_t, Tick> latest;
  std::map<std::int32_t, Tick> first;  // the first step each variant sent
};

/// Takes every sample that arrived into the row assembler (and the offers).
void Drain(Inputs* in, monitor::RowAssembler* rows_out, Offers* offers) {
  std::vector<quadsmc_msg_PlantState>& b1 = in->b1;
  std::vector<quadsmc_msg_Telemetry>& b2 = in->b2;
  std::vector<quadsmc_msg_Disturbance>& b3 = in->b3;
  std::string why;
  monitor::RowAssembler& rows = *rows_out;
  std::vector<dds::SampleMeta>& meta = in->meta;
  runtime::SourcePins& pins = in->pins;
  while (dds::TakeWithMeta(in->states, &b1, &meta, 512) > 0) {
    for (std::size_t i = 0; i < b1.size(); ++i) {
      const auto& m = b1[i];
      if (!meta[i].valid || !pins.Accept(in->states, meta[i].publication, runtime::kPlant, -1, "PlantState")) continue;
      monitor::StateSample p;
      if (!msg::Decode(m, &p.state, &why)) throw std::runtime_error("invalid PlantState: " + why);
      p.active_variant = m.active_variant;
      if (m.param_epoch > 0) {
        auto it = in->epoch_from.upper_bound(m.tick);
        const std::int32_t before = it == in->epoch_from.begin() ? 0 : std::prev(it)->second;
        if (m.param_epoch != before) in->epoch_from[m.tick] = m.param_epoch;
      }
      const AppliedCommand applied = msg::AppliedOf(m);
      p.applied_variant = applied.variant;
      p.applied = applied.command;
      rows.AddState(p);
    }
  }
  while (dds::TakeWithMeta(in->tel, &b2, &meta, 512) > 0) {
    for (std::size_t i = 0; i < b2.size(); ++i) {
      const auto& m = b2[i];
      if (!meta[i].valid ||
          !pins.Accept(in->tel, meta[i].publication, runtime::kController, m.variant, "Telemetry")) {
        continue;
      }
      SlidingTelemetry s;
      Command c;
      if (!msg::Decode(m, &s, &c, &why)) throw std::runtime_error("invalid Telemetry: " + why);
      rows.AddTelemetry(m.variant, s, c);
      offers->command[{m.tick, m.variant}] = c;
      Tick& latest = offers->latest[m.variant];
      latest = std::max(latest, static_cast<Tick>(m.tick));
      if (offers->first.count(m.variant) == 0) offers->first[m.variant] = m.tick;
    }
  }
  while (dds::TakeWithMeta(in->dist, &b3, &meta, 512) > 0) {
    for (std::size_t i = 0; i < b3.size(); ++i) {
      const auto& m = b3[i];
      if (!meta[i].valid || !pins.Accept(in->dist, meta[i].publication, runtime::kDisturbance, -1, "Disturbance")) continue;
      DisturbanceSample d;
      if (!msg::Decode(m, &d, &why)) throw std::runtime_error("invalid Disturbance: " + why);
      rows.AddDisturbance(d.tick, d.start);
    }
  }
}

/// The end of the run: summary.json, the figures and the report, as `quadsmc sim` writes them.
void WriteOutputs(runtime::Bus* bus_in, Inputs* in, const config::Scenario& sc,
                  const runtime::NodeArgs& args, const sim::RunResult& res,
                  const monitor::RowAssembler& rows,
                  std::vector<std::pair<Tick, std::string>> live_events) {
  sim::RunStats stats = DistributedStats(bus_in, sc);
  // What started and stopped live (see Run), then the live parameter changes (transient-local,
  // reliable: every one the plant accepted).
  stats.live_events = std::move(live_events);
  in->params.Poll();
  for (auto& change : in->params.LiveEvents()) stats.live_events.push_back(std::move(change));
  stats.rows_without_telemetry = rows.rows_without_telemetry();
  for (const monitor::StepRange& r : rows.ranges_without_telemetry()) {
    stats.steps_without_telemetry.emplace_back(r.first, r.last);
  }
  sim::WriteSummary(args.out + "/summary.json", sc, res, stats);
  const std::vector<std::string> figs = sim::RenderFigures(args.out);
  sim::PrintReport(sc, res, stats, args.out, figs);
  if (rows.rows_without_telemetry() > 0) {
    std::printf("rows without telemetry: %lld (steps %s): logged from PlantState, Disturbance "
                "and the applied command; sliding variables unknown (nan), skipped by the verdict\n",
                static_cast<long long>(rows.rows_without_telemetry()),
                RangesText(rows.ranges_without_telemetry()).c_str());
    std::fflush(stdout);
  }
}

}  // namespace

sim::RunStats DistributedStats(runtime::Bus* bus, const config::Scenario& sc) {
  const Tick last = sc.last_tick();
  sim::RunStats stats;
  stats.kind = "distributed";
  stats.realtime = sc.scenario.mode == config::RunMode::kRealtime;
  // The plant reports its misses and achieved rate once it has published the last step.
  try {
    runtime::WaitUntil([&] {
      const quadsmc_msg_Status* p = bus->PeerOf(runtime::kPlant);
      return p != nullptr && p->tick >= last;
    }, liveness::kLostAfterS, "the plant's final status");
    const quadsmc_msg_Status* p = bus->PeerOf(runtime::kPlant);
    stats.misses = p->misses;
    stats.achieved_rate_hz = p->wall_rate_hz;
  } catch (const std::exception&) {
    stats.misses = -1;
  }
  return stats;
}

int Run(const config::Scenario& sc, const runtime::NodeArgs& args) {
  runtime::Bus bus(sc, args, runtime::kMonitor);
  const monitor::Monitor judge(sc.monitor);
  sim::MakeDirs(args.out);
  Inputs in(&bus, args.sets);
  bus.PublishStatus({runtime::kStarting, -1, "waiting for discovery"});
  runtime::WaitUntil([&] {
    return in.states.MatchedCount() >= 1 && in.tel.MatchedCount() >= 1 && in.dist.MatchedCount() >= 1;
  }, sc.dds.discovery_timeout_s, "the plant, controller and disturbance writers");
  bus.PublishStatus({runtime::kReady, -1});

  monitor::TelemetryWriter writer(args.out + "/telemetry.csv");
  writer.set_flush_every_row(true);  // a kill -9 of the monitor loses no logged row
  sim::RunResult res;
  // PlantState(k+1).applied_variant says whose Command(k) was applied: row k logs that
  // variant's Telemetry(k) (the standbys' are dropped). monitor/assembler.hpp.
  const Tick last = sc.last_tick();
  monitor::RowAssembler rows(last, sc.scenario.tick_ns);
  runtime::Stopwatch wall;
  runtime::Stopwatch heartbeat;
  runtime::Stopwatch stuck;           // since the last logged row
  runtime::Stopwatch since_complete;  // since the last row logged with its Telemetry
  Tick logged = 0;
  auto variant_name = [&sc](std::int32_t id) -> std::string { return config::VariantNameOfId(id, sc); };
  // Why the applied variant's Telemetry of step rows.next() can no longer come ("" if it still
  // may): its writer is past the step, or no live controller of that variant is left (silent
  // for liveness::kLostAfterS: lost with its host or link, or exited; a live one on a loaded
  // machine must not be taken for lost), or it is alive and past the step by its Status while
  // the row has been stuck for longer than the watchdog (its sample was lost for good).
  constexpr double kStatusSilentS = liveness::kLostAfterS;
  auto cannot_come = [&](std::int32_t variant) -> std::string {
    if (rows.TelemetryPassed(variant)) return "its controller already sent later steps";
    bool alive = false;
    bool past = false;
    double age = std::numeric_limits<double>::infinity();
    for (const auto& [key, st] : bus.Peers()) {
      if (key.first != runtime::kController || st.variant != variant) continue;
      age = std::min(age, bus.AgeOf(key));
      if (bus.AgeOf(key) < kStatusSilentS && st.state != runtime::kFailed) {
        alive = true;
        past = past || st.tick > rows.next();
      }
    }
    if (!alive && since_complete.seconds() > kStatusSilentS) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "its controller is gone (Status %.1f s old)", age);
      return std::isfinite(age) ? buf : "no controller of that variant is running";
    }
    if (alive && past && stuck.seconds() > sc.dds.watchdog_s + 1.0) {
      return "its controller is past the step and the sample never came";
    }
    return "";
  };
  // Path laws: the vehicle against p*(t), a pure function of t (the same as the in-process run).
  // The reference of the step, as the guidance computed it from the same PlantState (the same
  // doubles), for its run-time feasibility.
  guidance::Guidance guid(sc.guidance, sc.plant.drag);  // replaced at a guidance.* change
  guidance::GuidanceState gs;
  const double change_timeout_s = std::max(10.0, 5.0 * sc.dds.watchdog_s);
  // shadow.csv: each standby's offer of a logged row's step against the applied command. A
  // row's shadow waits until every other hot variant's Telemetry of that step is in, or that
  // variant sent a later step (one writer's samples arrive in order: it will not come), or
  // kShadowBacklog rows wait (a variant that is gone): then its columns are nan
  // (docs/control-room.md).
  const sim::ControllerLineup lineup = sim::LineupOf(sc);
  std::unique_ptr<monitor::ShadowWriter> shadow_writer;
  if (lineup.variants.size() > 1) {
    shadow_writer = std::make_unique<monitor::ShadowWriter>(args.out + "/shadow.csv", lineup.names);
  }
  monitor::ShadowTracker shadow(lineup.variants, monitor::ShadowWindowSteps(sc.scenario.tick_ns));
  std::vector<Tick> stop_of;  // per lineup variant: its stop event's step (else past the end)
  for (const std::int32_t v : lineup.variants) {
    const auto kind = controller::VariantFromId(v);
    stop_of.push_back(kind ? sc.StopStepOf(*kind) : last + 1);
  }
  Offers offers;
  struct Logged {
    Tick k;
    double t;
    std::int32_t variant;
    Command applied;
  };
  std::deque<Logged> unshadowed;
  constexpr std::size_t kShadowBacklog = 32768;
  auto write_shadow = [&](bool all) {
    while (!unshadowed.empty()) {
      const Logged& r = unshadowed.front();
      bool ready = all || unshadowed.size() > kShadowBacklog;
      if (!ready) {
        ready = true;
        for (std::size_t i = 0; i < lineup.variants.size(); ++i) {
          const std::int32_t v = lineup.variants[i];
          const auto latest = offers.latest.find(v);
          ready = ready && (v == r.variant || offers.command.count({r.k, v}) != 0 ||
                            (latest != offers.latest.end() && latest->second > r.k) ||
                            r.k >= stop_of[i]);  // stopped by an event: it will not come
        }
      }
      if (!ready) break;
      shadow.Begin(r.k, r.variant, r.applied);
      for (auto it = offers.command.lower_bound({r.k, std::numeric_limits<std::int32_t>::min()});
           it != offers.command.end() && it->first.first == r.k; ++it) {
        shadow.Offer(it->first.second, it->second);
      }
      shadow.End();
      shadow_writer->Write(r.t, shadow);
      offers.command.erase(offers.command.begin(),
                           offers.command.lower_bound({r.k + 1, std::numeric_limits<std::int32_t>::min()}));
      unshadowed.pop_front();
    }
  };
  auto log_row = [&](monitor::TelemetryRow row) {
    if (shadow_writer) {
      unshadowed.push_back({row.state.tick, row.t, row.variant, row.command});
      write_shadow(false);
    }
    const Tick k = row.state.tick;
    const auto after = in.epoch_from.upper_bound(k);
    in.params.WaitForEpoch(k, after == in.epoch_from.begin() ? 0 : std::prev(after)->second, change_timeout_s);
    if (const config::ParamAt* c = in.params.Due(k, config::ParamBlock::kGuidance)) {
      guid = guidance::Guidance(c->guidance, sc.plant.drag);
    }
    const guidance::PathPoint pp = guid.Path(row.t);
    if (pp.valid) {
      const guidance::PathError pe = guidance::ErrorFrom(pp, row.state.x, row.state.y);
      row.path = {true, pp.x, pp.y, pe.cross, pe.along, pp.straight};
    }
    const Reference ref = guid.Step({row.state.tick, row.t}, sc.dt(), &gs, &row.state);
    const guidance::Feasibility fe = guid.CheckReference(ref);
    row.flyable = {fe.rule, fe.value, fe.limit};
    judge.Step(row, &res.monitor);
    if (fe.rule != nullptr && res.monitor.m.infeasible_steps == 1) {
      std::fprintf(stderr, "quadsmc-monitor: guidance: %s\n",
                   monitor::InfeasibleLine(res.monitor.m).c_str());
    }
    writer.Write(row);
  };
  while (rows.next() <= last) {
    const Tick next = rows.next();
    if (dds::ShutdownRequested()) throw std::runtime_error("interrupted at step " + std::to_string(next));
    // Off the critical path: poll in batches instead of waking on every sample.
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
    Drain(&in, &rows, &offers);
    monitor::TelemetryRow row;
    while (true) {
      if (rows.PopComplete(&row)) {
        log_row(row);
        since_complete.Reset();
        continue;
      }
      std::int32_t variant = -1;
      if (rows.awaiting(&variant) != monitor::Awaiting::kTelemetry) break;
      const std::string reason = cannot_come(variant);
      if (reason.empty()) break;
      const Tick k = rows.next();
      if (!rows.PopWithoutTelemetry(&row)) break;
      const auto& r = rows.ranges_without_telemetry();
      if (r.back().first == k) {
        std::fprintf(stderr,
                     "quadsmc-monitor: step %lld is logged without Telemetry: that of %s can no "
                     "longer come (%s); sliding variables nan, command as applied by the plant\n",
                     static_cast<long long>(k), variant_name(variant).c_str(), reason.c_str());
      }
      log_row(row);
    }
    if (rows.next() != logged) {
      logged = rows.next();
      stuck.Reset();
    }
    if (heartbeat.seconds() > liveness::kHeartbeatS) {
      heartbeat.Reset();
      bus.set_rejected(in.pins.rejected());
      bus.PublishStatus({runtime::kRunning, rows.next() - 1});
      const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
      // Give up on a row only when its data can no longer come: the producer is past it or
      // gone (in real-time mode a controller may lag the plant legitimately).
      bool producer_gone_or_past = true;
      for (const auto& [key, st] : bus.Peers()) {
        if (key.first == runtime::kController && st.state < runtime::kDone && st.tick <= rows.next() &&
            bus.AgeOf(key) < liveness::kSilentAfterS) {
          producer_gone_or_past = false;
        }
      }
      if (plant != nullptr && plant->tick > rows.next() + 1 && producer_gone_or_past &&
          stuck.seconds() > sc.dds.watchdog_s + 1.0) {
        writer.Flush();
        const monitor::Awaiting a = rows.awaiting();
        const std::string what =
            a == monitor::Awaiting::kState ? "PlantState" :
            a == monitor::Awaiting::kNextState ? "PlantState of the next step" :
            a == monitor::Awaiting::kDisturbance ? "Disturbance" : "the applied variant's Telemetry";
        throw std::runtime_error("step " + std::to_string(rows.next()) + " cannot be logged: " +
                                 what + " never arrived (the plant is at step " +
                                 std::to_string(plant->tick) + ")");
      }
      if (plant != nullptr && plant->state == runtime::kFailed) {
        writer.Flush();
        throw std::runtime_error("the plant failed at step " + std::to_string(plant->tick) +
                                 ": " + msg::GetText(plant->detail));
      }
    }
  }
  writer.Flush();
  if (shadow_writer) {
    // The standbys' Telemetry of the last steps may still be on its way (up to 1 s).
    const runtime::Stopwatch tail;
    while (!unshadowed.empty() && tail.seconds() < 1.0 && !dds::ShutdownRequested()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      Drain(&in, &rows, &offers);
      write_shadow(false);
    }
    write_shadow(true);
    shadow_writer->Flush();
  }
  res.verdict = judge.Judge(res.monitor);
  res.wall_s = wall.seconds();
  // What started and stopped live (docs/control-room.md): a variant outside the lineup and the
  // events' starts from the first step it answered; a variant whose processes all ended done
  // (a `quadsmc stop`, not a crash) before the last step, from the step after its last answer.
  std::vector<std::pair<Tick, std::string>> live;
  const std::vector<controller::VariantKind> started = sc.StartedVariants();
  for (const auto& [v, first] : offers.first) {
    const auto kind = controller::VariantFromId(v);
    if (!kind || std::find(lineup.variants.begin(), lineup.variants.end(), v) != lineup.variants.end() ||
        std::find(started.begin(), started.end(), *kind) != started.end()) {
      continue;
    }
    live.push_back({first, std::string("start ") + sc.NameOf(*kind)});
  }
  for (const auto& [v, latest] : offers.latest) {
    const auto kind = controller::VariantFromId(v);
    if (!kind || latest >= last || sc.StopStepOf(*kind) <= last) continue;
    bool stopped = false, running = false;
    for (const auto& [key, st] : bus.Peers()) {
      if (key.first != runtime::kController || st.variant != v) continue;
      stopped = stopped || st.state == runtime::kDone;
      running = running || (st.state < runtime::kDone && !bus.Gone(key));
    }
    if (stopped && !running) live.push_back({latest + 1, std::string("stop ") + sc.NameOf(*kind)});
  }
  WriteOutputs(&bus, &in, sc, args, res, rows, std::move(live));
  // The verdict, and its first failure for a launcher on another host (Status.detail).
  runtime::StatusReport done(runtime::kDone, last,
                          res.verdict.failures.empty() ? std::string()
                                                       : "failed: " + res.verdict.failures.front());
  done.verdict = res.verdict.pass ? 1 : 0;
  bus.PublishStatus(done);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // let the status go out
  return res.verdict.pass ? 0 : 1;
}

}  // namespace quadsmc::monitor_node
