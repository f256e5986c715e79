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
  Vehicle(const config::Scenario& s, std::int32_t vehicle_id, std::int32_t variant_id)
      : sc(&s),
        id(vehicle_id),
        variant(variant_id),
        law(*controller::VariantFromId(variant_id), s.controller, s.variants.params, s.vehicle()),
        sensor(s.uncertainty.sensor, s.scenario.random_seed),
        references(s.dds.window + 64) {}
  const config::Scenario* sc;
  std::int32_t id;
  std::int32_t variant;
  controller::VariantController law;
  controller::HotState hot;
  sim::Sensor sensor;
  runtime::TickWindow<Reference> references;
  std::deque<quadsmc_msg_PlantState> pending;  // PlantStates that wait for their Reference
  Tick done{-1};                                // the last step answered
  bool retired{false};                          // the plant retired it (msg::kRetiredVariant)
};

}  // namespace

int RunFleet(const config::Scenario& base, const runtime::NodeArgs& args) {
  const sim::DistributedFleet fleet = sim::LoadDistributedFleet(base, args.sets, args.shards);
  const auto [first, end] = sim::ShardRange(fleet.vehicles.size(), args.shard, args.shards);
  const auto place = static_cast<std::size_t>(args.lineup);
  if (place >= fleet.lineups.front().size()) {
    throw ConfigError("--lineup " + std::to_string(args.lineup) + ": the vehicles' lineup has " +
                      std::to_string(fleet.lineups.front().size()) + " variant(s) (0 .. " +
                      std::to_string(fleet.lineups.front().size() - 1) + ")\n");
  }
  // Status.variant: the variant this process runs for the slice's first vehicle.
  runtime::NodeArgs named = args;
  named.variant = fleet.lineups[first][place];
  runtime::Bus bus(base, named, runtime::kController);
  bus.set_fleet(static_cast<std::int32_t>(end - first), args.shard, args.shards, args.lineup);
  std::deque<Vehicle> mine;  // stable addresses: a VariantController is not movable
  for (std::size_t i = first; i < end; ++i) {
    mine.emplace_back(fleet.vehicles[i].scenario, fleet.vehicles[i].plan.id, fleet.lineups[i][place]);
  }
  std::fprintf(stderr, "quadsmc-controller: fleet shard %d/%d, lineup %d (%s): vehicles %zu..%zu of %zu (ids %d..%d)\n",
               args.shard, args.shards, args.lineup, config::VariantNameOfId(named.variant, base).c_str(), first,
               end - 1, fleet.vehicles.size(), mine.front().id, mine.back().id);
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
  // Each process's chunks are instances of their own: source = lineup place x 64 + shard.
  const std::int32_t source = args.lineup * 64 + args.shard;
  runtime::ChunkWriter<quadsmc_msg_FleetTelemetry, quadsmc_msg_Telemetry> tel_out(&telemetry, source);
  runtime::ChunkWriter<quadsmc_msg_FleetCommand, quadsmc_msg_Command> cmd_out(&commands, source);
  std::int64_t rejected = 0;
  std::string why;
  auto mine_of = [&](std::int32_t id) -> Vehicle* {
    const std::int64_t i = fleet.IndexOf(id);
    if (i < static_cast<std::int64_t>(first) || i >= static_cast<std::int64_t>(end)) return nullptr;
    return &mine[static_cast<std::size_t>(i) - first];
  };
  const Tick last = base.last_tick();
  // Answers vehicle v's pending steps that have their Reference, into the open chunks.
  std::vector<quadsmc_msg_Command> cmds;
  cmds.reserve(mine.size());
  auto answer = [&](Vehicle* v) {
    while (!v->pending.empty()) {
      const quadsmc_msg_PlantState& m = v->pending.front();
      const Tick k = m.tick;
      const Reference* ref = v->references.Find(k);
      if (ref == nullptr) return;  // guidance is behind: wait for Reference(k)
      PlantState p;
      if (!msg::Decode(m, &p, &why)) throw std::runtime_error("invalid PlantState of vehicle " + std::to_string(v->id) + ": " + why);
      const config::Scenario& sc = *v->sc;
      const double t = sc.TimeOf(k);
      const PlantState& measured = v->sensor.Measure(p);  // uncertainty.sensor, as in `sim`
      const controller::AmsmcOutput out =
          v->law.StepHot({measured, *ref, t}, msg::AppliedOf(m), true, sc.dt(), &v->hot);
      tel_out.Add(msg::Encode(out.surfaces, out.command, v->id, v->variant, t));
      cmds.push_back(msg::Encode(out.command, v->id, v->variant, t));
      v->done = k;
      v->pending.pop_front();
      v->references.DropBefore(k + 1);
    }
  };
  // Telemetry first: a command that reaches the plant has its telemetry out already.
  auto flush = [&](Tick k, std::int32_t part) {
    tel_out.End();
    cmd_out.Begin(k, part);
    for (const quadsmc_msg_Command& c : cmds) cmd_out.Add(c);
    cmd_out.End();
    cmds.clear();
  };
  std::vector<Vehicle*> touched;
  touched.reserve(static_cast<std::size_t>(runtime::kFleetChunk));
  Tick done = -1;  // every vehicle of the shard has answered up to here
  runtime::Stopwatch heartbeat;
  runtime::Stopwatch after_last;
  while (!dds::ShutdownRequested()) {
    ws.Wait(std::chrono::milliseconds(50), &fired);
    const std::size_t ref_chunks = runtime::TakeItems(&refs, &ref_buf, &meta, &rejected, [&](const quadsmc_msg_Reference& m) {
      Vehicle* v = mine_of(m.vehicle_id);
      if (v == nullptr) return;  // another shard's
      Reference r;
      if (!msg::Decode(m, &r, &why)) throw std::runtime_error("invalid Reference of vehicle " + std::to_string(m.vehicle_id) + ": " + why);
      if (r.tick > v->done && v->references.Find(r.tick) == nullptr) v->references.Put(r.tick, r);
    });
    if (ref_chunks > 0) {  // a PlantState that waited for its Reference may go now
      tel_out.Begin(done + 1, runtime::kFleetChunk);  // parts past those of the plant's chunks
      for (Vehicle& v : mine) {
        if (!v.pending.empty()) answer(&v);
      }
      flush(done + 1, runtime::kFleetChunk);
    }
    // Each chunk of PlantState(k) is answered as it comes: the plant integrates a vehicle as
    // soon as its Command is in, so the two processes overlap.
    runtime::TakeChunks(&states, &state_buf, &meta, &rejected, [&](const quadsmc_msg_FleetPlantState& c) {
      touched.clear();
      for (std::int32_t j = 0; j < c.count; ++j) {
        const quadsmc_msg_PlantState& m = c.items[j];
        Vehicle* v = mine_of(m.vehicle_id);
        if (v == nullptr) continue;  // another shard's
        if (m.active_variant == msg::kRetiredVariant) {  // the plant retired it: nothing more comes
          v->retired = true;
          v->pending.clear();
          continue;
        }
        if (v->retired || m.tick <= v->done) continue;  // a step answered
        v->pending.push_back(m);
        touched.push_back(v);
      }
      if (touched.empty()) return;
      tel_out.Begin(c.tick, c.part);
      for (Vehicle* v : touched) answer(v);
      flush(c.tick, c.part);
    });
    if (done < last) {
      Tick all = last;
      for (const Vehicle& v : mine) {
        if (!v.retired) all = std::min(all, v.done);
      }
      if (all != done && all == last) after_last.Reset();
      done = all;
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
