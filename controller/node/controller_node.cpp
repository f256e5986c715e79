// quadsmc-controller: the AMSMC law on PlantState(k) + Reference(k) -> Command(k), Telemetry(k).
#include <deque>
#include <map>

#include "quadsmc/controller/amsmc.hpp"
#include "quadsmc/node/node.hpp"

int main(int argc, char** argv) {
  using namespace quadsmc;
  return node::Main(argc, argv, node::kController,
                    "quadsmc controller node: adaptive multiple-surface SMC with SSOSM",
                    [](const app::Scenario& sc, const node::NodeArgs& args) {
    node::Bus bus(sc, args, node::kController);
    const controller::AmsmcController law(sc.controller, sc.vehicle());
    dds::Reader<quadsmc_msg_PlantState> states(bus.participant, bus.plant_state_topic,
                                               node::Bus::DataQos());
    dds::Reader<quadsmc_msg_Reference> refs(bus.participant, bus.reference_topic,
                                            node::Bus::DataQos());
    dds::Writer<quadsmc_msg_Command> commands(bus.participant, bus.command_topic,
                                              node::Bus::DataQos());
    dds::Writer<quadsmc_msg_Telemetry> telemetry(bus.participant, bus.telemetry_topic,
                                                 node::Bus::DataQos());
    bus.PublishStatus(node::kStarting, -1, "waiting for discovery");
    node::WaitUntil([&] {
      return commands.MatchedCount() >= 1 && telemetry.MatchedCount() >= 1 &&
             states.MatchedCount() >= 1 && refs.MatchedCount() >= 1;
    }, sc.dds.discovery_timeout_s, "the plant, guidance and monitor endpoints");
    bus.PublishStatus(node::kReady, -1);

    dds::WaitSet ws;
    ws.AttachReadCondition(states);
    ws.AttachReadCondition(refs);
    ws.AttachShutdown();
    std::vector<dds::Handle> fired;
    std::vector<quadsmc_msg_PlantState> state_buf;
    std::vector<quadsmc_msg_Reference> ref_buf;
    std::deque<PlantState> pending;
    std::map<Tick, Reference> references;
    controller::AmsmcState st;
    bool initialised = false;
    Tick done = -1;
    node::Stopwatch heartbeat;
    node::Stopwatch waiting;
    std::string why;
    while (!dds::ShutdownRequested()) {
      ws.Wait(std::chrono::milliseconds(50), &fired);
      while (refs.Take(&ref_buf, 256) > 0) {
        for (const quadsmc_msg_Reference& m : ref_buf) {
          Reference r;
          if (!dds::Decode(m, &r, &why)) throw std::runtime_error("invalid Reference: " + why);
          if (r.tick > done) references.emplace(r.tick, r);
        }
      }
      while (states.Take(&state_buf, 256) > 0) {
        for (const quadsmc_msg_PlantState& m : state_buf) {
          PlantState p;
          if (!dds::Decode(m, &p, &why)) throw std::runtime_error("invalid PlantState: " + why);
          pending.push_back(p);
        }
      }
      while (!pending.empty()) {
        const PlantState& p = pending.front();
        const auto ref = references.find(p.tick);
        if (ref == references.end()) break;  // guidance is behind: wait for Reference(k)
        const double t = sc.TimeOf(p.tick);
        const controller::AmsmcInput in{p, ref->second, t};
        if (!initialised) {
          st = law.MakeInitialState(in);
          initialised = true;
        }
        const controller::AmsmcOutput out = law.Step(in, sc.dt(), &st);
        commands.Write(dds::Encode(out.command, bus.vehicle, args.variant, t));
        telemetry.Write(dds::Encode(out.surfaces, out.command, bus.vehicle, args.variant, t));
        done = p.tick;
        references.erase(references.begin(), std::next(ref));
        pending.pop_front();
        waiting.Reset();
      }
      const bool stalled = !pending.empty() && waiting.seconds() > 0.05;
      if (heartbeat.seconds() > 0.25 || (stalled && heartbeat.seconds() > 0.05)) {
        heartbeat.Reset();
        if (stalled) {
          bus.PublishStatus(node::kRunning, done, "waiting for Reference", pending.front().tick,
                            node::kGuidance);
        } else {
          bus.PublishStatus(node::kRunning, done);
        }
        const quadsmc_msg_Status* plant = bus.PeerOf(node::kPlant);
        if (plant != nullptr && plant->state >= node::kDone) break;
      }
    }
    bus.PublishStatus(node::kDone, done);
    return 0;
  });
}
