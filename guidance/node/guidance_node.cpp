// quadsmc-guidance: publishes Reference(k).
// A law that is a function of the tick only is published up to dds.window steps ahead of the
// plant, off the lockstep critical path. A law with position feedback (Guidance::
// FeedsBackPosition) answers each PlantState(k) with Reference(k), exactly as the in-process
// runner computes it from the state of the same step, so the lockstep trace stays identical.
#include <thread>

#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/runtime/feeder.hpp"
#include "quadsmc/liveness.hpp"

namespace {
using namespace quadsmc;

int RunPerStep(node::Bus* bus, const guidance::Guidance& law,
               dds::Writer<quadsmc_msg_Reference>* out, std::uint32_t readers) {
  const app::Scenario& sc = bus->sc;
  dds::Reader<quadsmc_msg_PlantState> states(bus->participant, bus->plant_state_topic(),
                                             node::Bus::DataQos());
  bus->Watch(states);
  bus->Watch(*out);
  bus->PublishStatus({node::kStarting, -1, "waiting for discovery"});
  node::WaitUntil([&] {
    return dds::MatchedRoleReaders(*out) >= readers && states.MatchedCount() >= 1;
  }, sc.dds.discovery_timeout_s, "the readers of guidance data and the plant's PlantState");
  bus->PublishStatus({node::kReady, -1});
  dds::WaitSet ws;
  ws.AttachReadCondition(states);
  ws.AttachShutdown();
  std::vector<dds::Handle> fired;
  std::vector<quadsmc_msg_PlantState> buf;
  guidance::GuidanceState gs;
  std::string why;
  Tick done = -1;
  node::Stopwatch heartbeat;
  while (!dds::ShutdownRequested()) {
    ws.Wait(std::chrono::milliseconds(50), &fired);
    while (states.Take(&buf, 256) > 0) {
      for (const quadsmc_msg_PlantState& m : buf) {
        if (m.tick <= done) continue;  // a step already answered
        PlantState p;
        if (!dds::Decode(m, &p, &why)) throw std::runtime_error("invalid PlantState: " + why);
        const double t = sc.TimeOf(p.tick);
        out->Write(dds::Encode(law.Step({p.tick, t}, sc.dt(), &gs, &p), bus->vehicle, t));
        done = p.tick;
      }
    }
    if (heartbeat.seconds() > liveness::kHeartbeatS) {
      heartbeat.Reset();
      bus->PublishStatus({node::kRunning, done});
      const quadsmc_msg_Status* plant = bus->PeerOf(node::kPlant);
      if (plant != nullptr && plant->state >= node::kDone) break;
    }
  }
  bus->PublishStatus({node::kDone, done});
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace quadsmc;
  return node::Main(argc, argv, node::kGuidance, "quadsmc guidance node: the velocity guidance law",
                    [](const app::Scenario& sc, const node::NodeArgs& args) {
    node::Bus bus(sc, args, node::kGuidance);
    const guidance::Guidance law(sc.guidance, sc.plant.drag);
    guidance::GuidanceState state;
    dds::Writer<quadsmc_msg_Reference> out(bus.participant, bus.reference_topic(),
                                           node::Bus::DataQos());
    const auto controllers = static_cast<std::uint32_t>(app::LineupOf(sc).variants.size());
    if (law.FeedsBackPosition()) return RunPerStep(&bus, law, &out, controllers);
    return node::RunFeeder(&bus, node::kGuidance, &out, controllers,
                           [&](Tick k) {
                             const double t = sc.TimeOf(k);
                             return dds::Encode(law.Step({k, t}, sc.dt(), &state), bus.vehicle, t);
                           });
  });
}
