// quadsmc-monitor: logs every step it receives (PlantState, Telemetry, Disturbance of step k),
// checks the sliding variables against the criteria, writes telemetry.csv, summary.json and the
// figures exactly as `quadsmc sim` does. Exit code = the verdict.
#include <map>
#include <thread>

#include "quadsmc/app/runner.hpp"
#include "quadsmc/monitor/monitor.hpp"
#include "quadsmc/node/node.hpp"

int main(int argc, char** argv) {
  using namespace quadsmc;
  return node::Main(argc, argv, node::kMonitor,
                    "quadsmc monitor node: sliding-variable log and convergence verdict",
                    [](const app::Scenario& sc, const node::NodeArgs& args) {
    node::Bus bus(sc, args, node::kMonitor);
    const monitor::Monitor judge(sc.monitor);
    app::MakeDirs(args.out);
    dds::Reader<quadsmc_msg_PlantState> states(bus.participant, bus.plant_state_topic(),
                                               node::Bus::DataQos());
    dds::Reader<quadsmc_msg_Telemetry> tel(bus.participant, bus.telemetry_topic(),
                                           node::Bus::DataQos());
    dds::Reader<quadsmc_msg_Disturbance> dist(bus.participant, bus.disturbance_topic(),
                                              node::Bus::DataQos());
    bus.Watch(states);
    bus.Watch(tel);
    bus.Watch(dist);
    bus.PublishStatus(node::kStarting, -1, "waiting for discovery");
    node::WaitUntil([&] {
      return states.MatchedCount() >= 1 && tel.MatchedCount() >= 1 && dist.MatchedCount() >= 1;
    }, sc.dds.discovery_timeout_s, "the plant, controller and disturbance writers");
    bus.PublishStatus(node::kReady, -1);

    monitor::TelemetryWriter writer(args.out + "/telemetry.csv");
    writer.set_flush_every_row(true);  // a kill -9 of the monitor loses no logged row
    app::RunResult res;
    // PlantState(k+1).applied_variant says whose Command(k) was applied: row k logs that
    // variant's Telemetry(k) (the standbys' are dropped).
    struct Arrived {
      PlantState state;
      std::int32_t active_variant;
      std::int32_t applied_variant;
    };
    std::map<Tick, Arrived> ps;
    std::map<std::pair<Tick, std::int32_t>, std::pair<SlidingTelemetry, Command>> sl;
    std::map<Tick, Wrench> dw;
    std::vector<quadsmc_msg_PlantState> b1;
    std::vector<quadsmc_msg_Telemetry> b2;
    std::vector<quadsmc_msg_Disturbance> b3;
    std::string why;
    const Tick last = sc.last_tick();
    Tick next = 0;
    node::Stopwatch wall;
    node::Stopwatch heartbeat;
    node::Stopwatch stuck;  // since the last logged row
    Tick logged = 0;
    while (next <= last) {
      if (dds::ShutdownRequested()) throw std::runtime_error("interrupted at step " + std::to_string(next));
      // Off the critical path: poll in batches instead of waking on every sample.
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
      while (states.Take(&b1, 512) > 0) {
        for (const auto& m : b1) {
          PlantState p;
          if (!dds::Decode(m, &p, &why)) throw std::runtime_error("invalid PlantState: " + why);
          ps.emplace(p.tick, Arrived{p, m.active_variant, m.applied_variant});
        }
      }
      while (tel.Take(&b2, 512) > 0) {
        for (const auto& m : b2) {
          SlidingTelemetry s;
          Command c;
          if (!dds::Decode(m, &s, &c, &why)) throw std::runtime_error("invalid Telemetry: " + why);
          sl.emplace(std::make_pair(s.tick, m.variant), std::make_pair(s, c));
        }
      }
      while (dist.Take(&b3, 512) > 0) {
        for (const auto& m : b3) {
          DisturbanceSample d;
          if (!dds::Decode(m, &d, &why)) throw std::runtime_error("invalid Disturbance: " + why);
          dw.emplace(d.tick, d.start);
        }
      }
      while (next <= last) {
        const auto p = ps.find(next);
        const auto d = dw.find(next);
        if (p == ps.end() || d == dw.end()) break;
        std::int32_t variant = p->second.active_variant;  // the last step applies nothing
        if (next < last) {
          const auto after = ps.find(next + 1);
          if (after == ps.end()) break;
          // -1: a real-time miss (the last command was held): log what the active computed.
          if (after->second.applied_variant >= 0) variant = after->second.applied_variant;
        }
        const auto s = sl.find({next, variant});
        if (s == sl.end()) break;
        const monitor::TelemetryRow row{sc.TimeOf(next), p->second.state, s->second.first,
                                        s->second.second, d->second, variant};
        judge.Step(row, &res.monitor);
        writer.Write(row);
        ps.erase(p);
        sl.erase(sl.begin(), std::next(s));
        dw.erase(d);
        ++next;
      }
      if (next != logged) {
        logged = next;
        stuck.Reset();
      }
      if (heartbeat.seconds() > 0.25) {
        heartbeat.Reset();
        bus.PublishStatus(node::kRunning, next - 1);
        const quadsmc_msg_Status* plant = bus.PeerOf(node::kPlant);
        // Give up on a row only when its data can no longer come: the producer is past it or
        // gone (in real-time mode a controller may lag the plant legitimately).
        bool producer_gone_or_past = true;
        for (const auto& [key, st] : bus.Peers()) {
          if (key.first == node::kController && st.state < node::kDone && st.tick <= next &&
              bus.AgeOf(key) < 1.0) {
            producer_gone_or_past = false;
          }
        }
        if (plant != nullptr && plant->tick > next + 1 && producer_gone_or_past &&
            stuck.seconds() > sc.dds.watchdog_s + 1.0) {
          writer.Flush();
          const std::string what = ps.count(next) == 0 ? "PlantState" :
                                   dw.count(next) == 0 ? "Disturbance" : "the applied variant's Telemetry";
          throw std::runtime_error("step " + std::to_string(next) + " cannot be logged: " + what +
                                   " never arrived (the plant is at step " +
                                   std::to_string(plant->tick) + ")");
        }
        if (plant != nullptr && plant->state == node::kFailed) {
          writer.Flush();
          throw std::runtime_error("the plant failed at step " + std::to_string(plant->tick) +
                                   ": " + dds::GetText(plant->detail));
        }
      }
    }
    writer.Flush();
    res.verdict = judge.Judge(res.monitor);
    res.wall_s = wall.seconds();
    app::RunStats stats;
    stats.kind = "distributed";
    stats.realtime = sc.scenario.mode == app::RunMode::kRealtime;
    // The plant reports its misses and achieved rate once it has published the last step.
    try {
      node::WaitUntil([&] {
        const quadsmc_msg_Status* p = bus.PeerOf(node::kPlant);
        return p != nullptr && p->tick >= last;
      }, 2.0, "the plant's final status");
      const quadsmc_msg_Status* p = bus.PeerOf(node::kPlant);
      stats.misses = p->misses;
      stats.achieved_rate_hz = p->wall_rate_hz;
    } catch (const std::exception&) {
      stats.misses = -1;
    }
    app::WriteSummary(args.out + "/summary.json", sc, res, stats);
    const std::vector<std::string> figs = app::RenderFigures(args.out);
    app::PrintReport(sc, res, stats, args.out, figs);
    bus.PublishStatus(node::kDone, last, "", -1, -1, res.verdict.pass ? 1 : 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // let the status go out
    return res.verdict.pass ? 0 : 1;
  });
}
