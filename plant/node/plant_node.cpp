// quadsmc-plant: owns the clock. Lockstep: publish PlantState(k), integrate to k+1 only once
// Command(k) and Disturbance(k) arrived (a wall-clock watchdog names the role that holds the
// step). Real-time: steps paced to the wall clock; a late input is held and counted as a miss.
#include <map>
#include <thread>

#include "quadsmc/node/node.hpp"
#include "quadsmc/plant/plant.hpp"

namespace {
using namespace quadsmc;

struct Inputs {
  dds::Reader<quadsmc_msg_Command>* commands;
  dds::Reader<quadsmc_msg_Disturbance>* disturbances;
  std::vector<quadsmc_msg_Command> cmd_buf;
  std::vector<quadsmc_msg_Disturbance> dist_buf;
  std::map<Tick, Command> cmd;
  std::map<Tick, DisturbanceSample> dist;
  std::string why;

  // Takes what arrived; inputs for steps already integrated are dropped.
  void Poll(Tick k) {
    while (commands->Take(&cmd_buf, 64) > 0) {
      for (const quadsmc_msg_Command& m : cmd_buf) {
        Command c;
        if (!dds::Decode(m, &c, &why)) throw std::runtime_error("invalid Command: " + why);
        if (c.tick >= k) cmd.emplace(c.tick, c);
      }
    }
    while (disturbances->Take(&dist_buf, 64) > 0) {
      for (const quadsmc_msg_Disturbance& m : dist_buf) {
        DisturbanceSample d;
        if (!dds::Decode(m, &d, &why)) throw std::runtime_error("invalid Disturbance: " + why);
        if (d.tick >= k) dist.emplace(d.tick, d);
      }
    }
  }
  bool Has(Tick k) const { return cmd.count(k) != 0 && dist.count(k) != 0; }
};

// Who holds step k: the missing input's producer, or whoever that producer waits for.
std::string Culprit(node::Bus* bus, const Inputs& in, Tick k) {
  if (in.cmd.count(k) == 0) {
    const quadsmc_msg_Status* c = bus->PeerOf(node::kController);
    if (c != nullptr && c->waiting_role == node::kGuidance && c->waiting_tick == k) {
      return "guidance (the controller waits for Reference(" + std::to_string(k) + "))";
    }
    return "controller (no Command(" + std::to_string(k) + "))";
  }
  return "disturbance (no Disturbance(" + std::to_string(k) + "))";
}
}  // namespace

int main(int argc, char** argv) {
  return node::Main(argc, argv, node::kPlant, "quadsmc plant node: the quadrotor model (3), RK4",
                    [](const app::Scenario& sc, const node::NodeArgs& args) {
    node::Bus bus(sc, args, node::kPlant);
    const plant::Plant model(sc.plant);
    dds::Writer<quadsmc_msg_PlantState> out(bus.participant, bus.plant_state_topic,
                                            node::Bus::DataQos());
    dds::Reader<quadsmc_msg_Command> commands(bus.participant, bus.command_topic,
                                              node::Bus::DataQos());
    dds::Reader<quadsmc_msg_Disturbance> disturbances(bus.participant, bus.disturbance_topic,
                                                      node::Bus::DataQos());
    bus.PublishStatus(node::kStarting, -1, "waiting for every role");
    const node::Role peers[] = {node::kGuidance, node::kDisturbance, node::kController,
                                node::kMonitor};
    auto all_ready = [&] {
      for (node::Role r : peers) {
        const quadsmc_msg_Status* s = bus.PeerOf(r);
        if (s == nullptr || s->state < node::kReady) return false;
      }
      return out.MatchedCount() >= 2 &&  // controller, monitor commands.MatchedCount() >= 1 &&
             disturbances.MatchedCount() >= 1;
    };
    try {
      node::WaitUntil(all_ready, sc.dds.discovery_timeout_s, "every role to be ready");
    } catch (const std::exception& e) {
      bus.PublishStatus(node::kFailed, -1, e.what());
      throw std::runtime_error(std::string(e.what()) + "; seen:" + node::DescribePeers(&bus));
    }

    Inputs in{&commands, &disturbances, {}, {}, {}, {}, {}};
    dds::WaitSet ws;
    ws.AttachReadCondition(commands);
    ws.AttachReadCondition(disturbances);
    ws.AttachShutdown();
    std::vector<dds::Handle> fired;
    const bool realtime = sc.scenario.mode == app::RunMode::kRealtime;
    const double wall_per_step = sc.dt() / sc.scenario.speed_factor;
    const Tick last = sc.last_tick();
    PlantState ps = sc.InitialPlantState();
    Command held_cmd;
    DisturbanceSample held_dist;
    std::int64_t misses = 0;
    node::Stopwatch run_clock;
    node::Stopwatch heartbeat;
    bus.PublishStatus(node::kRunning, 0);
    for (Tick k = 0; k <= last; ++k) {
      if (realtime) {  // publish step k at its wall time
        const double due = static_cast<double>(k) * wall_per_step;
        while (run_clock.seconds() < due) {
          std::this_thread::sleep_for(std::chrono::microseconds(50));
        }
      }
      out.Write(dds::Encode(ps, bus.vehicle, sc.TimeOf(k)));
      if (k == last) break;
      node::Stopwatch waited;
      in.Poll(k);
      while (!in.Has(k)) {
        if (dds::ShutdownRequested()) throw std::runtime_error("interrupted at step " + std::to_string(k));
        if (realtime) {
          const double deadline = static_cast<double>(k + 1) * wall_per_step;
          if (run_clock.seconds() >= deadline) break;
          ws.Wait(std::chrono::microseconds(100), &fired);
        } else {
          if (waited.seconds() > sc.dds.watchdog_s) {
            const std::string who = Culprit(&bus, in, k);
            const std::string msg = "lockstep stalled at step " + std::to_string(k) + " (t = " +
                                    quadsmc::Num(sc.TimeOf(k)) + " s): held up by " + who +
                                    " for " + quadsmc::Num(sc.dds.watchdog_s) + " s";
            bus.PublishStatus(node::kFailed, k, msg);
            throw std::runtime_error(msg + "; seen:" + node::DescribePeers(&bus));
          }
          ws.Wait(std::chrono::milliseconds(100), &fired);
        }
        in.Poll(k);
      }
      const auto c = in.cmd.find(k);
      const auto d = in.dist.find(k);
      if (c != in.cmd.end()) held_cmd = c->second; else ++misses;
      if (d != in.dist.end()) held_dist = d->second; else ++misses;
      in.cmd.erase(in.cmd.begin(), in.cmd.upper_bound(k));
      in.dist.erase(in.dist.begin(), in.dist.upper_bound(k));
      model.Step({held_cmd, held_dist}, sc.dt(), &ps);
      if ((k + 1) % node::kProgressEvery == 0 || heartbeat.seconds() > 0.25) {
        heartbeat.Reset();
        bus.PublishStatus(node::kRunning, k + 1, "", -1, -1, -1, misses,
                          static_cast<double>(k + 1) / run_clock.seconds());
      }
    }
    const double rate = static_cast<double>(last + 1) / run_clock.seconds();
    bus.PublishStatus(node::kRunning, last, "waiting for the monitor", -1, node::kMonitor, -1,
                      misses, rate);
    // The run ends when the monitor has logged the last step (it then writes its outputs).
    node::WaitUntil([&] {
      const quadsmc_msg_Status* m = bus.PeerOf(node::kMonitor);
      return m != nullptr && m->state >= node::kDone;
    }, sc.dds.discovery_timeout_s + 60.0, "the monitor to finish");
    bus.PublishStatus(node::kDone, last, "", -1, -1, -1, misses, rate);
    std::fprintf(stderr, "quadsmc-plant: %lld steps in %.3f s wall (%.0f steps/s), %lld misses\n",
                 static_cast<long long>(last + 1), run_clock.seconds(), rate,
                 static_cast<long long>(misses));
    return 0;
  });
}
