#include "quadsmc/sim/runner.hpp"

#include <chrono>
#include <optional>
#include <vector>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/plant/plant.hpp"

namespace quadsmc::app {

RunResult RunInProcess(const Scenario& sc, monitor::TelemetryWriter* writer,
                       const ProgressFn& progress) {
  const auto wall0 = std::chrono::steady_clock::now();
  const guidance::Guidance guid(sc.guidance, sc.plant.drag);
  // The active controller variant plus its hot standbys (variants.initial, variants.standbys and
  // the scheduled ones); with no swap the paper's AmsmcController is the one applied, unchanged.
  const controller::VariantBank bank(sc.HotVariants(), sc.controller, sc.variants.params,
                                     sc.vehicle());
  const std::vector<SwapAt> swaps = sc.SwapSchedule();
  const disturbance::Disturbance dist(sc.disturbance);
  const plant::Plant plant(sc.plant);
  const monitor::Monitor mon(sc.monitor);

  const double h = sc.dt();
  const Tick last = sc.last_tick();
  PlantState ps = sc.InitialPlantState();
  guidance::GuidanceState gs;
  disturbance::DisturbanceState ds = dist.MakeInitialState();
  RunResult res;

  controller::BankState cs;
  std::size_t next_swap = 0;
  for (Tick k = 0; k <= last; ++k) {
    const double t = sc.TimeOf(k);
    const Reference ref = guid.Step({k, t}, h, &gs, &ps);  // ps is used by position feedback
    const controller::AmsmcInput cin{ps, ref, t};
    if (k == 0) cs = bank.MakeInitialState(cin);
    std::optional<controller::VariantKind> take_over;
    if (next_swap < swaps.size() && swaps[next_swap].step == k) take_over = swaps[next_swap++].to;
    const controller::AmsmcOutput cout = bank.Step(cin, h, take_over, &cs);
    const DisturbanceSample dsm = dist.Step({k, t}, h, &ds);
    monitor::TelemetryRow row{t,           ps,        cout.surfaces,
                              cout.command, dsm.start, controller::VariantId(bank.Active(cs)),
                              false,       {}};
    const guidance::PathPoint pp = guid.Path(t);  // path laws: the vehicle against p*(t)
    if (pp.valid) {
      const guidance::PathError pe = guidance::ErrorFrom(pp, ps.x, ps.y);
      row.path = {true, pp.x, pp.y, pe.cross, pe.along};
    }
    mon.Step(row, &res.monitor);
    if (writer != nullptr) writer->Write(row);
    if (k < last) plant.Step({cout.command, dsm}, h, &ps);
    if (progress && (k & 1023) == 0) progress(k, last);
  }
  res.verdict = mon.Judge(res.monitor);
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace quadsmc::app
