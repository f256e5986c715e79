// quadsmc-monitor: logs every step it receives (PlantState, Telemetry, Disturbance of step k),
// checks the sliding variables against the criteria, writes telemetry.csv, summary.json and the
// figures exactly as `quadsmc sim` does. Exit code = the verdict. The body: monitor_run.cpp.
#include "fleet_monitor.hpp"
#include "monitor_run.hpp"

int main(int argc, char** argv) {
  using namespace quadsmc;
  return runtime::Main(argc, argv, runtime::kMonitor,
                    "quadsmc monitor node: sliding-variable log and convergence verdict",
                    [](const config::Scenario& sc, const runtime::NodeArgs& args) {
                      if (sc.fleet.count > 1) return monitor_node::RunFleet(sc, args);
                      return monitor_node::Run(sc, args);
                    });
}
