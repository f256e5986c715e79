// quadsmc-controller of a fleet (docs/fleet.md): one process serves a shard of the fleet's
// vehicles (--shard I/N, runtime::ShardRange), each with its own initial variant, stepped as the
// one-vehicle controller steps it (VariantController::StepHot on the measured state and the
// Reference of the step). Per step it waits until every vehicle of its shard has PlantState(k)
// and Reference(k), then writes their Telemetry(k) and Command(k) in chunks (telemetry first, as
// the one-vehicle controller does).
#include "fleet_controller.hpp"

#include <cstdio>
#include <deque>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/runtime/fleet.hpp"
#include "quadsmc/sim/fleet.hpp"
#include "quadsmc/runtime/tick_window.hpp"
#include "quadsmc/sim/uncertainty.hpp"

namespace quadsmc::controller_node {
namespace {

/// One vehicle of the shard: its law, state, sensor, and the inputs that wait for their step.
struct Vehicle {
  Vehicle(const config::Scenario& s, std::int32_t vehicle_id)
      : sc(&s),
        id(vehicle_id),
        variant(controller::VariantId(s.variants.initial)),
        law(s.variants.initial, s.controller, s.variants.params, s.vehicle()),
        sensor(s.uncertainty.sensor, s.scenario.random_seed),
        references(s.dds.window + 64) {}
  const config::Scenario* sc;
  std::int32_t id;
  std::int32_t variant;
  controller::VariantController law;
  controller::HotState hot;
  sim::Sensor sensor;
  runtime::TickWindow<Reference> references;
  std::deque<quadsmc_msg_PlantState> pending;
};

}  // namespace

int RunFleet(const config::Scenario& base, const runtime::NodeArgs& args) {
  const sim::DistributedFleet fleet = sim::LoadDistributedFleet(base, args.sets, args.shards);
  const auto [first, end] = sim::ShardRange(fleet.vehicles.size(), args.shard, args.shards);
  runtime::Bus bus(base, args, runtime::kController);
  bus.set_fleet(static_cast<std::int32_t>(end - first), args.shard, args.shards);
  std::deque<Vehicle> mine;  // stable addresses: a VariantController is not movable
  for (std::size_t i = first; i < end; ++i) mine.emplace_back(fleet.vehicles[i].scenario, fleet.vehicles[i].plan.id);
  std::fprintf(stderr, "quadsmc-controller: fleet shard %d/%d: vehicles %zu..%zu of %zu (ids %d..%d)\n",
               args.shard, args.shards, first, end - 1, fleet.vehicles.size(), mine.front().id, mine.back().id);
  dds::Reader<quadsmc_msg_FleetPlantState> states(bus.participant, bus.fleet_state_topic(), runtime::Bus::DataQos());
  dds::Reader<quadsmc_msg_FleetReference> refs(bus.participant, bus.fleet_reference_topic(),
                                               runtime::Bus::ReferenceQos(base.dds.window));
  dds::Writer<quadsmc_msg_FleetCommand> commands(bus.participant, bus.fleet_command_topic(), runtime::Bus::DataQos());
  dds::Writer<quadsmc_msg_FleetTelemetry> telemetry(bus.participant, bus.fleet_telemetry_topic(),
                                                    runtime::Bus::DataQos());
  bus.Watch(states);
  bus.Watch(refs);
  bus.Watch(commands);
  bus.Watch(telemetry);
  bus.PublishStatus({runtime::kStarting, -1, "waiting for discovery"});
  runtime::WaitUntil([&] {
    return bus.ReadersMatched(commands, 1) && bus.ReadersMatched(telemetry, 1) && states.MatchedCount() >= 1 &&
           refs.MatchedCount() >= 1;
  }, base.dds.discovery_timeout_s, "the plant, guidance and monitor endpoints");
  bus.PublishStatus({runtime::kReady, -1});
  dds::WaitSet ws;
  ws.AttachReadCondition(states);
  ws.AttachReadCondition(refs);
  ws.AttachShutdown();
  std::vector<dds::Handle> fired;
  std::vector<quadsmc_msg_FleetPlantState> state_buf;
  std::vector<quadsmc_msg_FleetReference> ref_buf;
  std::vector<dds::SampleMeta> meta;
  meta.reserve(64);
  runtime::ChunkWriter<quadsmc_msg_FleetTelemetry, quadsmc_msg_Telemetry> tel_out(&telemetry, args.shard);
  runtime::ChunkWriter<quadsmc_msg_FleetCommand, quadsmc_msg_Command> cmd_out(&commands, args.shard);
  std::vector<quadsmc_msg_Command> cmds(mine.size());
  std::int64_t rejected = 0;
  std::string why;
  auto mine_of = [&](std::int32_t id) -> Vehicle* {
    const std::int64_t i = fleet.IndexOf(id);
    if (i < static_cast<std::int64_t>(first) || i >= static_cast<std::int64_t>(end)) return nullptr;
    return &mine[static_cast<std::size_t>(i) - first];
  };
  const Tick last = base.last_tick();
  Tick done = -1;
  runtime::Stopwatch heartbeat;
  runtime::Stopwatch after_last;
  while (!dds::ShutdownRequested()) {
    ws.Wait(std::chrono::milliseconds(50), &fired);
    runtime::TakeItems(&refs, &ref_buf, &meta, &rejected, [&](const quadsmc_msg_Reference& m) {
      Vehicle* v = mine_of(m.vehicle_id);
      if (v == nullptr) return;  // another shard's
      Reference r;
      if (!msg::Decode(m, &r, &why)) throw std::runtime_error("invalid Reference of vehicle " + std::to_string(m.vehicle_id) + ": " + why);
      if (r.tick > done && v->references.Find(r.tick) == nullptr) v->references.Put(r.tick, r);
    });
    runtime::TakeItems(&states, &state_buf, &meta, &rejected, [&](const quadsmc_msg_PlantState& m) {
      Vehicle* v = mine_of(m.vehicle_id);
      if (v != nullptr && m.tick > done) v->pending.push_back(m);
    });
    // Step k once every vehicle of the shard has PlantState(k) and Reference(k).
    while (done < last) {
      const Tick k = done + 1;
      bool ready = true;
      for (Vehicle& v : mine) {
        while (!v.pending.empty() && v.pending.front().tick < k) v.pending.pop_front();
        ready = ready && !v.pending.empty() && v.pending.front().tick == k && v.references.Find(k) != nullptr;
      }
      if (!ready) break;
      tel_out.Begin(k);
      for (std::size_t i = 0; i < mine.size(); ++i) {
        Vehicle& v = mine[i];
        const quadsmc_msg_PlantState& m = v.pending.front();
        PlantState p;
        if (!msg::Decode(m, &p, &why)) throw std::runtime_error("invalid PlantState of vehicle " + std::to_string(v.id) + ": " + why);
        const config::Scenario& sc = *v.sc;
        const double t = sc.TimeOf(k);
        const PlantState& measured = v.sensor.Measure(p);  // uncertainty.sensor, as in `sim`
        const controller::AmsmcOutput out =
            v.law.StepHot({measured, *v.references.Find(k), t}, msg::AppliedOf(m), true, sc.dt(), &v.hot);
        tel_out.Add(msg::Encode(out.surfaces, out.command, v.id, v.variant, t));
        cmds[i] = msg::Encode(out.command, v.id, v.variant, t);
        v.pending.pop_front();
        v.references.DropBefore(k + 1);
      }
      tel_out.End();  // telemetry first: a command that reaches the plant has its telemetry out
      cmd_out.Begin(k);
      for (const quadsmc_msg_Command& c : cmds) cmd_out.Add(c);
      cmd_out.End();
      done = k;
      if (done == last) after_last.Reset();
    }
    if (heartbeat.seconds() > liveness::kHeartbeatS) {
      heartbeat.Reset();
      bus.set_rejected(rejected);
      bus.PublishStatus({done >= last ? runtime::kDone : runtime::kRunning, done});
      const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
      if (plant != nullptr && plant->state >= runtime::kDone) break;
      if (done >= last && after_last.seconds() > base.dds.discovery_timeout_s + 60.0) break;
    }
  }
  bus.PublishStatus({runtime::kDone, done});
  return 0;
}

}  // namespace quadsmc::controller_node
