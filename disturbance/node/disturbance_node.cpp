// quadsmc-disturbance: publishes Disturbance(k) (values at t_k, t_k + h/2, t_k + h) up to
// dds.window steps ahead of the plant; seeded and deterministic like the in-process run. Live
// changes of disturbance.* (quadsmc param set) replace the injector from their step on, as the
// in-process runner does (runtime/param_follower.hpp).
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/runtime/feeder.hpp"

int main(int argc, char** argv) {
  using namespace quadsmc;
  return runtime::Main(argc, argv, runtime::kDisturbance,
                    "quadsmc disturbance node: matched sinusoids and wind",
                    [](const config::Scenario& sc, const runtime::NodeArgs& args) {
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
