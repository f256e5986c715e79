// quadsmc-disturbance: publishes Disturbance(k) (values at t_k, t_k + h/2, t_k + h) up to
// dds.window steps ahead of the plant; seeded and deterministic like the in-process run.
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/runtime/feeder.hpp"

int main(int argc, char** argv) {
  using namespace quadsmc;
  return runtime::Main(argc, argv, runtime::kDisturbance,
                    "quadsmc disturbance node: matched sinusoids and wind",
                    [](const config::Scenario& sc, const runtime::NodeArgs& args) {
    runtime::Bus bus(sc, args, runtime::kDisturbance);
    const disturbance::Disturbance injector(sc.disturbance);
    disturbance::DisturbanceState state = injector.MakeInitialState();
    dds::Writer<quadsmc_msg_Disturbance> out(bus.participant, bus.disturbance_topic(),
                                             runtime::Bus::DataQos());
    return runtime::RunFeeder(&bus, runtime::kDisturbance, &out, /*readers=*/2,  // plant, monitor
                           [&](Tick k) {
                             const double t = sc.TimeOf(k);
                             return msg::Encode(injector.Step({k, t}, sc.dt(), &state), bus.vehicle,
                                                t);
                           });
  });
}
