// quadsmc-plant: owns the clock and arbitrates the controllers.
// Lockstep: publish PlantState(k), integrate to k+1 only once Disturbance(k) and the active
// controller's Command(k) arrived; a silent active controller is replaced by the first standby
// (priority order) that delivered Command(k), so no step is lost; a wall-clock watchdog names
// the role that holds the step. Real-time: steps paced to the wall clock; a late input is held
// from its last value and counted as a miss. The loop is sim::PlantStepper, the one that
// `quadsmc sim` runs in process (sim/stepper.hpp); plant_run.cpp is its DDS transport.
#include "fleet_plant.hpp"
#include "plant_run.hpp"

int main(int argc, char** argv) {
  using namespace quadsmc;
  return runtime::Main(argc, argv, runtime::kPlant, "quadsmc plant node: the quadrotor model (3), RK4",
                    [](const config::Scenario& sc, const runtime::NodeArgs& args) {
                      if (sc.fleet.count > 1) return plant_node::RunFleet(sc, args);
                      return plant_node::Run(sc, args);
                    });
}
