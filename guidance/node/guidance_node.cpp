// quadsmc-guidance: publishes Reference(k).
// A law that is a function of the tick only is published up to dds.window steps ahead of the
// plant, off the lockstep critical path. A law with position feedback (Guidance::
// FeedsBackPosition) answers each PlantState(k) with Reference(k), exactly as the in-process
// runner computes it from the state of the same step, so the lockstep trace stays identical.
// Live parameter changes of guidance.* (quadsmc param set, runtime/param_follower.hpp) replace
// the law from their step on, as the in-process runner does.
#include <thread>

#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/runtime/feeder.hpp"
#include "quadsmc/runtime/fleet.hpp"
#include "quadsmc/sim/fleet.hpp"
#include "quadsmc/liveness.hpp"

namespace {
using namespace quadsmc;

int RunPerStep(runtime::Bus* bus, guidance::Guidance* law_in, runtime::ParamFollower* params,
               dds::Writer<quadsmc_msg_Reference>* out, std::uint32_t readers) {
  guidance::Guidance& law = *law_in;
  const config::Scenario& sc = bus->sc;
  dds::Reader<quadsmc_msg_PlantState> states(bus->participant, bus->plant_state_topic(),
                                             runtime::Bus::DataQos());
  bus->Watch(states);
  bus->Watch(*out);
  bus->PublishStatus({runtime::kStarting, -1, "waiting for discovery"});
  runtime::WaitUntil([&] {
    return bus->ReadersMatched(*out, readers) && states.MatchedCount() >= 1;
  }, sc.dds.discovery_timeout_s, "the readers of guidance data and the plant's PlantState");
  bus->PublishStatus({runtime::kReady, -1});
  dds::WaitSet ws;
  ws.AttachReadCondition(states);
  ws.AttachShutdown();
  std::vector<dds::Handle> fired;
  std::vector<quadsmc_msg_PlantState> buf;
  guidance::GuidanceState gs;
  std::string why;
  Tick done = -1;
  runtime::Stopwatch heartbeat;
  while (!dds::ShutdownRequested()) {
    ws.Wait(std::chrono::milliseconds(50), &fired);
    while (states.Take(&buf, 256) > 0) {
      for (const quadsmc_msg_PlantState& m : buf) {
        if (m.tick <= done) continue;  // a step already answered
        PlantState p;
        if (!msg::Decode(m, &p, &why)) throw std::runtime_error("invalid PlantState: " + why);
        // A live change due by this step that has not arrived yet: wait for it.
        params->WaitForEpoch(p.tick, m.param_epoch, std::max(10.0, 5.0 * sc.dds.watchdog_s));
        if (const config::ParamAt* c = params->Due(p.tick, config::ParamBlock::kGuidance)) {
          law = guidance::Guidance(c->guidance, sc.plant.drag);
        }
        const double t = sc.TimeOf(p.tick);
        const quadsmc_msg_Reference r = msg::Encode(law.Step({p.tick, t}, sc.dt(), &gs, &p), bus->vehicle, t);
        out->Write(r);
        bus->Record(p.tick, r);
        if (p.tick == sc.last_tick()) bus->CloseRecording();
        done = p.tick;
      }
    }
    if (heartbeat.seconds() > liveness::kHeartbeatS) {
      heartbeat.Reset();
      bus->PublishStatus({runtime::kRunning, done});
      const quadsmc_msg_Status* plant = bus->PeerOf(runtime::kPlant);
      if (plant != nullptr && plant->state >= runtime::kDone) break;
    }
  }
  bus->PublishStatus({runtime::kDone, done});
  return 0;
}
/// A fleet (docs/fleet.md): every vehicle's law, its References of step k in chunks, ahead of
/// the plant as for one vehicle; read by the controller shards.
int RunFleet(const config::Scenario& base, const runtime::NodeArgs& args) {
  const sim::DistributedFleet fleet = sim::LoadDistributedFleet(base, args.sets, args.shards);
  runtime::Bus bus(base, args, runtime::kGuidance);
  bus.set_fleet(static_cast<std::int32_t>(fleet.vehicles.size()));
  std::vector<guidance::Guidance> laws;
  std::vector<guidance::GuidanceState> states(fleet.vehicles.size());
  for (const sim::FleetVehicleRun& v : fleet.vehicles) laws.emplace_back(v.scenario.guidance, v.scenario.plant.drag);
  dds::Writer<quadsmc_msg_FleetReference> out(bus.participant, bus.fleet_reference_topic(),
                                              runtime::Bus::ReferenceQos(base.dds.window));
  runtime::ChunkWriter<quadsmc_msg_FleetReference, quadsmc_msg_Reference> chunks(&out, 0);
  // Read by one controller process per shard and place in the lineup.
  const auto readers = static_cast<std::uint32_t>(args.shards * static_cast<std::int32_t>(fleet.lineups.front().size()));
  return runtime::RunFeederLoop(&bus, runtime::kGuidance, &out, readers,
                                [&](Tick k) {
                                  chunks.Begin(k);
                                  for (std::size_t i = 0; i < laws.size(); ++i) {
                                    const config::Scenario& sc = fleet.vehicles[i].scenario;
                                    const double t = sc.TimeOf(k);
                                    chunks.Add(msg::Encode(laws[i].Step({k, t}, sc.dt(), &states[i]),
                                                           fleet.vehicles[i].plan.id, t));
                                  }
                                  chunks.End();
                                });
}
}  // namespace

int main(int argc, char** argv) {
  using namespace quadsmc;
  return runtime::Main(argc, argv, runtime::kGuidance, "quadsmc guidance node: the velocity guidance law",
                    [](const config::Scenario& sc, const runtime::NodeArgs& args) {
    if (sc.fleet.count > 1) return RunFleet(sc, args);
    runtime::Bus bus(sc, args, runtime::kGuidance);
    guidance::Guidance law(sc.guidance, sc.plant.drag);
    runtime::SourcePins pins(&bus, "quadsmc-guidance");
    runtime::ParamFollower params(&bus, &pins, args.sets);
    guidance::GuidanceState state;
    dds::Writer<quadsmc_msg_Reference> out(bus.participant, bus.reference_topic(),
                                           runtime::Bus::ReferenceQos(sc.dds.window));
    const auto controllers = static_cast<std::uint32_t>(sim::LineupOf(sc).variants.size());
    if (law.FeedsBackPosition()) return RunPerStep(&bus, &law, &params, &out, controllers);
    return runtime::RunFeeder(&bus, runtime::kGuidance, &out, controllers,
                           [&](Tick k) {
                             if (const config::ParamAt* c = params.Due(k, config::ParamBlock::kGuidance)) {
                               law = guidance::Guidance(c->guidance, sc.plant.drag);
                             }
                             const double t = sc.TimeOf(k);
                             return msg::Encode(law.Step({k, t}, sc.dt(), &state), bus.vehicle, t);
                           }, &params);
  });
}
