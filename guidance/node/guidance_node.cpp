// quadsmc-guidance: publishes Reference(k) up to dds.window steps ahead of the plant.
// The reference is a pure function of the tick, so it never sits on the lockstep critical path.
#include <thread>

#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/node/feeder.hpp"

int main(int argc, char** argv) {
  using namespace quadsmc;
  return node::Main(argc, argv, node::kGuidance, "quadsmc guidance node: the velocity guidance law",
                    [](const app::Scenario& sc, const node::NodeArgs& args) {
    node::Bus bus(sc, args, node::kGuidance);
    const guidance::Guidance law(sc.guidance);
    guidance::GuidanceState state;
    dds::Writer<quadsmc_msg_Reference> out(bus.participant, bus.reference_topic,
                                           node::Bus::DataQos());
    return node::RunFeeder(&bus, node::kGuidance, &out, /*readers=*/1,
                           [&](Tick k) {
                             const double t = sc.TimeOf(k);
                             return dds::Encode(law.Step({k, t}, sc.dt(), &state), bus.vehicle, t);
                           });
  });
}
