// quadsmc-disturbance: publishes Disturbance(k) (values at t_k, t_k + h/2, t_k + h) up to
// dds.window steps ahead of the plant; seeded and deterministic like the in-process run. Live
// changes of disturbance.* (quadsmc param set) replace the injector from their step on, as the
// in-process runner does (runtime/param_follower.hpp).
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/runtime/feeder.hpp"
#include "quadsmc/runtime/fleet.hpp"
#include "quadsmc/sim/fleet.hpp"

namespace {
using namespace quadsmc;

/// A fleet (docs/fleet.md): every vehicle's injector, its Disturbances of step k in chunks, ahead
/// of the plant as for one vehicle; read by the plant and the monitor.
int RunFleet(const config::Scenario& base, const runtime::NodeArgs& args) {
  const sim::DistributedFleet fleet = sim::LoadDistributedFleet(base, args.sets, args.shards);
  runtime::Bus bus(base, args, runtime::kDisturbance);
  bus.set_fleet(static_cast<std::int32_t>(fleet.vehicles.size()));
  std::vector<disturbance::Disturbance> injectors;
  std::vector<disturbance::DisturbanceState> states;
  for (const sim::FleetVehicleRun& v : fleet.vehicles) {
    injectors.emplace_back(v.scenario.disturbance);
    states.push_back(injectors.back().MakeInitialState());
  }
  dds::Writer<quadsmc_msg_FleetDisturbance> out(bus.participant, bus.fleet_disturbance_topic(),
                                                runtime::Bus::DataQos());
  runtime::ChunkWriter<quadsmc_msg_FleetDisturbance, quadsmc_msg_Disturbance> chunks(&out, 0);
  return runtime::RunFeederLoop(&bus, runtime::kDisturbance, &out, /*readers=*/2,  // plant, monitor
                                [&](Tick k) {
                                  chunks.Begin(k);
                                  for (std::size_t i = 0; i < injectors.size(); ++i) {
                                    const config::Scenario& sc = fleet.vehicles[i].scenario;
                                    const double t = sc.TimeOf(k);
                                    chunks.Add(msg::Encode(injectors[i].Step({k, t}, sc.dt(), &states[i]),
                                                           fleet.vehicles[i].plan.id, t));
                                  }
                                  chunks.End();
                                });
}
}  // namespace

int main(int argc, char** argv) {
  using namespace quadsmc;
  return runtime::Main(argc, argv, runtime::kDisturbance,
                    "quadsmc disturbance node: matched sinusoids and wind",
                    [](const config::Scenario& sc, const runtime::NodeArgs& args) {
    if (sc.fleet.count > 1) return RunFleet(sc, args);
    runtime::Bus bus(sc, args, runtime::kDisturbance);
    disturbance::Disturbance injector(sc.disturbance);
    disturbance::DisturbanceState state = injector.MakeInitialState();
    runtime::SourcePins pins(&bus, "quadsmc-disturbance");
    runtime::ParamFollower params(&bus, &pins, args.sets);
    dds::Writer<quadsmc_msg_Disturbance> out(bus.participant, bus.disturbance_topic(),
                                             runtime::Bus::DataQos());
    return runtime::RunFeeder(&bus, runtime::kDisturbance, &out, /*readers=*/2,  // plant, monitor
                           [&](Tick k) {
                             if (const config::ParamAt* c = params.Due(k, config::ParamBlock::kDisturbance)) {
                               injector = disturbance::Disturbance(c->disturbance);
                               state = injector.MakeInitialState();
                             }
                             const double t = sc.TimeOf(k);
                             return msg::Encode(injector.Step({k, t}, sc.dt(), &state), bus.vehicle,
                                                t);
                           }, &params);
  });
}
