#include "quadsmc/sim/runner.hpp"

#include <chrono>
#include <vector>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/plant/plant.hpp"
#include "quadsmc/sim/stepper.hpp"

namespace quadsmc::app {
namespace {

/// The other roles of a run, stepped in this process when PlantState(k) is published, in the
/// order of a lockstep tick: guidance -> every hot controller -> disturbance -> monitor (logs
/// step k). Their answers are in the inbox at the next Poll, so the stepper never waits.
class InProcessTransport final : public sim::PlantTransport {
 public:
  InProcessTransport(const Scenario& sc, monitor::TelemetryWriter* writer,
                     const ProgressFn& progress, RunResult* result)
      : sc_(sc),
        guid_(sc.guidance, sc.plant.drag),
        bank_(sc.HotVariants(), sc.controller, sc.variants.params, sc.vehicle()),
        dist_(sc.disturbance),
        mon_(sc.monitor),
        writer_(writer),
        progress_(progress),
        result_(result),
        ds_(dist_.MakeInitialState()),
        hot_(bank_.hot().size()),
        ids_(bank_.hot().size()),
        outputs_(bank_.hot().size()) {
    for (std::size_t i = 0; i < ids_.size(); ++i) ids_[i] = controller::VariantId(bank_.hot()[i]);
  }

  double Now() override { return 0; }  // no clock: every input is there when it is looked for
  void SleepUntil(double /*t_s*/) override {}

  void Publish(Tick k, const PlantState& ps, std::int32_t active,
               const AppliedCommand& applied_prev) override {
    const double h = sc_.dt();
    const double t = sc_.TimeOf(k);
    const Reference ref = guid_.Step({k, t}, h, &gs_, &ps);  // ps: position feedback
    const controller::AmsmcInput cin{ps, ref, t};
    // Every hot variant steps as its controller process does; only the one taking over at this
    // step needs its take-over output (every other is either applied or discarded).
    std::size_t applied_index = 0;
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      const bool taking_over = ids_[i] == active && ids_[i] != applied_prev.variant;
      outputs_[i] = bank_.member(i).StepHot(cin, applied_prev, taking_over, h, &hot_[i]);
      if (ids_[i] == active) applied_index = i;
    }
    disturbance_ = dist_.Step({k, t}, h, &ds_);
    pending_ = k;
    // Row k: the active variant's command is the one step k applies (it always answers here).
    const controller::AmsmcOutput& out = outputs_[applied_index];
    monitor::TelemetryRow row{t, ps, out.surfaces, out.command, disturbance_.start, active, false, {}};
    const guidance::PathPoint pp = guid_.Path(t);  // path laws: the vehicle against p*(t)
    if (pp.valid) {
      const guidance::PathError pe = guidance::ErrorFrom(pp, ps.x, ps.y);
      row.path = {true, pp.x, pp.y, pe.cross, pe.along};
    }
    mon_.Step(row, &result_->monitor);
    if (writer_ != nullptr) writer_->Write(row);
    if (progress_ && (k & 1023) == 0) progress_(k, sc_.last_tick());
  }

  void TakeSwapRequests(std::vector<sim::SwapRequestIn>* /*out*/) override {}
  void Announce(const plant::SwapEvent& /*e*/, bool /*ok*/, const std::string& /*what*/) override {}

  void Poll(sim::Inbox* inbox) override {
    if (pending_ < 0) return;
    for (std::size_t i = 0; i < ids_.size(); ++i) inbox->AddCommand(ids_[i], outputs_[i].command);
    inbox->AddDisturbance(disturbance_);
    pending_ = -1;
  }
  void Wait(Tick k, double /*max_s*/) override {
    throw std::logic_error("in-process run: step " + std::to_string(k) + " lacks an input");
  }
  double HeartbeatAge(std::int32_t /*variant*/) override { return 0; }
  void Waiting(Tick, bool, double, std::int64_t) override {}
  void Stepped(Tick, std::int64_t) override {}
  std::string Culprit(Tick /*k*/, const sim::Inbox& /*inbox*/) override { return "nobody"; }
  std::string Failing(Tick /*k*/, const std::string& /*reason*/, bool /*stalled*/) override {
    return {};
  }

 private:
  const Scenario& sc_;
  const guidance::Guidance guid_;
  const controller::VariantBank bank_;  // the hot variants, validated as a set
  const disturbance::Disturbance dist_;
  const monitor::Monitor mon_;
  monitor::TelemetryWriter* writer_;
  const ProgressFn& progress_;
  RunResult* result_;
  guidance::GuidanceState gs_;
  disturbance::DisturbanceState ds_;
  std::vector<controller::HotState> hot_;
  std::vector<std::int32_t> ids_;
  std::vector<controller::AmsmcOutput> outputs_;
  DisturbanceSample disturbance_;
  Tick pending_{-1};
};

}  // namespace

RunResult RunInProcess(const Scenario& sc, monitor::TelemetryWriter* writer,
                       const ProgressFn& progress) {
  const auto wall0 = std::chrono::steady_clock::now();
  RunResult res;
  const plant::Plant plant(sc.plant);
  InProcessTransport transport(sc, writer, progress, &res);
  sim::PlantStepper stepper(plant, sim::StepperConfigOf(sc, false));
  stepper.Run(sc.InitialPlantState(), &transport);
  res.verdict = monitor::Monitor(sc.monitor).Judge(res.monitor);
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace quadsmc::app
