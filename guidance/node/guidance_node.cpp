// quadsmc-guidance: publishes Reference(k) up to dds.window steps ahead of the plant.
// The reference is a pure function of the tick, so it never sits on the lockstep critical path.
#include <thread>

#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/runtime/feeder.hpp"

int main(int argc, char** argv) {
  using namespace quadsmc;
  return node::Main(argc, argv, node::kGuidance, "quadsmc guidance node: the velocity guidance law",
                    [](const app::Scenario& sc, const node::NodeArgs& args) {
    node::Bus bus(sc, args, node::kGuidance);
    const guidance::Guidance law(sc.guidance);
    guidance::GuidanceState state;
    dds::Writer<quadsmc_msg_Reference> out(bus.participant, bus.reference_topic(),
                                           node::Bus::DataQos());
    const auto controllers = static_cast<std::uint32_t>(app::LineupOf(sc).variants.size());
    return node::RunFeeder(&bus, node::kGuidance, &out, controllers,
                           [&](Tick k) {
                             const double t = sc.TimeOf(k);
                             return dds::Encode(law.Step({k, t}, sc.dt(), &state), bus.vehicle, t);
                           });
  });
}
