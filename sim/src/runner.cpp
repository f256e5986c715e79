#include "quadsmc/sim/runner.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <vector>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/monitor/shadow.hpp"
#include "quadsmc/plant/plant.hpp"
#include "quadsmc/sim/stepper.hpp"
#include "quadsmc/sim/uncertainty.hpp"

namespace quadsmc::sim {
namespace {

/// The ids of the variants a launch starts with (the shadow comparison's columns).
std::vector<std::int32_t> LineupIds(const config::Scenario& sc) {
  std::vector<std::int32_t> ids;
  for (const controller::VariantKind k : sc.HotVariants()) ids.push_back(controller::VariantId(k));
  return ids;
}

/// The scenario's hot set, plus variant `extra` (an id; -1: none) when it is not in it: a variant
/// started during a run (`quadsmc start`) replays as if it had been a hot standby from step 0.
std::vector<controller::VariantKind> HotWith(const config::Scenario& sc, std::int32_t extra,
                                             const std::vector<std::int32_t>& applied = {}) {
  std::vector<controller::VariantKind> hot = sc.HotVariants();
  // Those the events start: stepped from t0 (their process re-syncs by replay when it joins).
  for (const controller::VariantKind k : sc.StartedVariants()) hot.push_back(k);
  std::vector<std::int32_t> more = applied;
  more.push_back(extra);
  for (const std::int32_t id : more) {
    const auto kind = controller::VariantFromId(id);
    if (kind && std::find(hot.begin(), hot.end(), *kind) == hot.end()) hot.push_back(*kind);
  }
  return hot;
}

/// The other roles of a run, stepped in this process when PlantState(k) is published, in the
/// order of a lockstep tick: guidance -> every hot controller -> disturbance -> monitor (logs
/// step k). Their answers are in the inbox at the next Poll, so the stepper never waits.
class InProcessTransport final : public sim::PlantTransport {
 public:
  InProcessTransport(const config::Scenario& sc, monitor::TelemetryWriter* writer,
                     const ProgressFn& progress, SampleObserver* observer, RunResult* result,
                     monitor::ShadowWriter* shadow, std::int32_t always_step = -1,
                     const std::vector<std::int32_t>& also_applied = {})
      : sc_(sc),
        guid_(sc.guidance, sc.plant.drag),
        bank_(HotWith(sc, always_step, also_applied), sc.controller, sc.variants.params, sc.vehicle()),
        dist_(sc.disturbance),
        mon_(sc.monitor),
        sensor_(sc.uncertainty.sensor, sc.scenario.random_seed),
        writer_(writer),
        progress_(progress),
        observer_(observer),
        result_(result),
        ds_(dist_.MakeInitialState()),
        hot_(bank_.hot().size()),
        ids_(bank_.hot().size()),
        outputs_(bank_.hot().size()),
        stepped_(bank_.hot().size(), true),
        shadow_writer_(shadow),
        shadow_(LineupIds(sc), monitor::ShadowWindowSteps(sc.scenario.tick_ns)) {
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      ids_[i] = controller::VariantId(bank_.hot()[i]);
      from_.push_back(sc.StartStepOf(bank_.hot()[i]));
      until_.push_back(sc.StopStepOf(bank_.hot()[i]));
    }
    // In process every active variant answers at once, so nothing fails over: a standby that is
    // neither initial nor scheduled is never applied. Without an observer (which records what
    // each controller process would publish) or a shadow comparison (which needs every
    // standby's offer) it is not stepped; the run is the same bits.
    if (observer_ == nullptr && shadow_writer_ == nullptr) {
      for (std::size_t i = 0; i < ids_.size(); ++i) {
        const controller::VariantKind kind = bank_.hot()[i];
        bool applied = kind == sc.variants.initial;
        for (const config::SwapAt& s : sc.SwapSchedule()) applied = applied || s.to == kind;
        applied = applied || std::find(also_applied.begin(), also_applied.end(), ids_[i]) != also_applied.end();
        stepped_[i] = applied || ids_[i] == always_step;
      }
    }
  }

  /// After a run: the state of hot variant `id` at the step after the last one published, and
  /// the sensor it measured with (null if `id` is not hot).
  [[nodiscard]] const controller::HotState* HotOf(std::int32_t id) const {
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      if (ids_[i] == id) return &hot_[i];
    }
    return nullptr;
  }
  [[nodiscard]] const Sensor& sensor() const { return sensor_; }
  void set_link(const FleetLink* link) { link_ = link; }

  double Now() override { return 0; }  // no clock: every input is there when it is looked for
  void SleepUntil(double /*t_s*/) override {}

  void Publish(Tick k, const PlantState& ps, std::int32_t active,
               const AppliedCommand& applied_prev) override {
    const double h = sc_.dt();
    const double t = sc_.TimeOf(k);
    // Guidance and disturbance changes of the events take effect at their step, as the guidance
    // and disturbance processes apply them (docs/control-room.md, live parameters).
    if (const config::ParamAt* p = config::ParamDueAt(sc_.param_changes, k, &next_guid_, config::ParamBlock::kGuidance)) {
      guid_ = guidance::Guidance(p->guidance, sc_.plant.drag);
    }
    if (const config::ParamAt* p = config::ParamDueAt(sc_.param_changes, k, &next_dist_, config::ParamBlock::kDisturbance)) {
      dist_ = disturbance::Disturbance(p->disturbance);
      ds_ = dist_.MakeInitialState();
    }
    guidance::LeaderState leader;
    const guidance::LeaderState* leader_now = nullptr;
    if (link_ != nullptr && link_->leader_position != nullptr) {  // a follower (checked at the start)
      const auto i = static_cast<std::size_t>(k);
      const std::vector<double>& v = *link_->leader_velocity;
      leader = {(*link_->leader_position)[3 * i], (*link_->leader_position)[3 * i + 1],
                v[4 * i], v[4 * i + 1], v[4 * i + 2], v[4 * i + 3]};
      leader_now = &leader;
    }
    const Reference ref = guid_.Step({k, t, leader_now}, h, &gs_, &ps);  // ps: position feedback
    // The controllers see the measured state (uncertainty.sensor), the rest the true one.
    const controller::AmsmcInput cin{sensor_.Measure(ps), ref, t};
    if (observer_ != nullptr) {
      observer_->PlantStateOut(k, ps, active, applied_prev);
      observer_->ReferenceOut(k, ref);
    }
    // Every hot variant steps as its controller process does; only the one taking over at this
    // step needs its take-over output (every other is either applied or discarded), unless the
    // observer sees what each controller process would publish: its offer, always. The offer
    // is computed on a copy, so the run is the same either way.
    // Parameter changes of the events take effect at their step, in every variant at once (as
    // each controller process applies them, controller_node.cpp).
    if (const controller::AmsmcParams* p = sc_.ParamsDueAt(k, &next_param_)) bank_.SetAmsmcParams(*p);
    // The shadow comparison needs every standby's offer too.
    const bool offer_all = observer_ != nullptr || shadow_writer_ != nullptr;
    std::size_t applied_index = 0;
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      if (!stepped_[i]) continue;
      const bool taking_over = ids_[i] == active && ids_[i] != applied_prev.variant;
      outputs_[i] = bank_.member(i).StepHot(cin, applied_prev, taking_over || offer_all, h,
                                            &hot_[i]);
      // What its process publishes: only while it runs (the events' start and stop).
      if (observer_ != nullptr && Runs(i, k)) observer_->ControllerOut(k, ids_[i], outputs_[i]);
      if (ids_[i] == active) applied_index = i;
    }
    disturbance_ = dist_.Step({k, t}, h, &ds_);
    if (observer_ != nullptr) observer_->DisturbanceOut(k, disturbance_);
    pending_ = k;
    // Row k: the active variant's command is the one step k applies (it always answers here).
    const controller::AmsmcOutput& out = outputs_[applied_index];
    if (shadow_writer_ != nullptr) {
      shadow_.Begin(k, active, out.command);
      for (std::size_t i = 0; i < ids_.size(); ++i) {
        if (Runs(i, k)) shadow_.Offer(ids_[i], outputs_[i].command);
      }
      shadow_.End();
      shadow_writer_->Write(t, shadow_);
    }
    monitor::TelemetryRow row{t,      ps,    out.surfaces, out.command, disturbance_.start,
                              active, false, {},           {}};
    const guidance::PathPoint pp = guid_.Path(t);  // path laws: the vehicle against p*(t)
    if (pp.valid) {
      const guidance::PathError pe = guidance::ErrorFrom(pp, ps.x, ps.y);
      row.path = {true, pp.x, pp.y, pe.cross, pe.along, pp.straight};
    }
    const guidance::Feasibility fe = guid_.CheckReference(ref);  // at run time (feedback)
    row.flyable = {fe.rule, fe.value, fe.limit};
    mon_.Step(row, &result_->monitor);
    if (fe.rule != nullptr && result_->monitor.m.infeasible_steps == 1) {
      std::fprintf(stderr, "quadsmc: guidance: %s\n",
                   monitor::InfeasibleLine(result_->monitor.m).c_str());
    }
    if (writer_ != nullptr) writer_->Write(row);
    if (link_ != nullptr && link_->position != nullptr) {
      link_->position->push_back(ps.x);
      link_->position->push_back(ps.y);
      link_->position->push_back(ps.z);
    }
    if (link_ != nullptr && link_->velocity != nullptr) {  // a leader: its commanded motion
      link_->velocity->push_back(ref.vx);
      link_->velocity->push_back(ref.vy);
      link_->velocity->push_back(ref.ax);
      link_->velocity->push_back(ref.ay);
    }
    if (progress_ && (k & 1023) == 0) progress_(k, sc_.last_tick());
  }

  void TakeSwapRequests(std::vector<sim::SwapRequestIn>* /*out*/) override {}
  void Announce(const plant::SwapEvent& /*e*/, bool /*ok*/, const std::string& /*what*/) override {}

  void Poll(sim::Inbox* inbox) override {
    if (pending_ < 0) return;
    for (std::size_t i = 0; i < ids_.size(); ++i) {
      if (stepped_[i] && Runs(i, pending_)) inbox->AddCommand(ids_[i], outputs_[i].command);
    }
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
  const config::Scenario& sc_;
  guidance::Guidance guid_;       // replaced at a guidance change of sc_.param_changes
  controller::VariantBank bank_;  // the hot variants, validated as a set
  std::size_t next_param_{0};     // the next of sc_.param_changes (controller changes)
  std::size_t next_guid_{0};      // (guidance changes)
  std::size_t next_dist_{0};      // (disturbance changes)
  disturbance::Disturbance dist_;  // replaced at a disturbance change
  const monitor::Monitor mon_;
  Sensor sensor_;
  monitor::TelemetryWriter* writer_;
  const ProgressFn progress_;  // a copy: callers may pass a temporary
  SampleObserver* observer_;
  RunResult* result_;
  guidance::GuidanceState gs_;
  disturbance::DisturbanceState ds_;
  std::vector<controller::HotState> hot_;
  std::vector<std::int32_t> ids_;
  std::vector<controller::AmsmcOutput> outputs_;
  std::vector<bool> stepped_;  // per hot variant: stepped in this run (see the constructor)
  // Per hot variant: the steps its process answers, [from, until) (the events' start and stop).
  std::vector<Tick> from_;
  std::vector<Tick> until_;
  [[nodiscard]] bool Runs(std::size_t i, Tick k) const { return k >= from_[i] && k < until_[i]; }
  DisturbanceSample disturbance_;
  Tick pending_{-1};
  monitor::ShadowWriter* shadow_writer_;
  monitor::ShadowTracker shadow_;
  const FleetLink* link_{nullptr};  // a fleet's vehicle: its tracks and its leader's
};

}  // namespace

RunResult RunInProcess(const config::Scenario& sc, monitor::TelemetryWriter* writer,
                       const ProgressFn& progress, SampleObserver* observer,
                       monitor::ShadowWriter* shadow, const FleetLink* link) {
  const auto wall0 = std::chrono::steady_clock::now();
  RunResult res;
  const plant::Plant plant(sc.plant);
  InProcessTransport transport(sc, writer, progress, observer, &res, shadow);
  const auto steps = static_cast<std::size_t>(sc.last_tick() + 1);
  if (sc.guidance.law == guidance::GuidanceLaw::kFollow &&
      (link == nullptr || link->leader_position == nullptr || link->leader_velocity == nullptr ||
       link->leader_position->size() < 3 * steps || link->leader_velocity->size() < 4 * steps)) {
    throw std::invalid_argument("guidance.law follow: a follower flies only in its fleet, after its leader "
                                "(guidance.follow.leader; docs/fleet.md)");
  }
  if (link != nullptr) {
    if (link->position != nullptr) link->position->reserve(link->position->size() + 3 * steps);
    if (link->velocity != nullptr) link->velocity->reserve(link->velocity->size() + 4 * steps);
    transport.set_link(link);
  }
  sim::PlantStepper stepper(plant, sim::StepperConfigOf(sc, false));
  guidance::LeaderState leader0;  // a follower starts against its leader's step 0
  const bool follows = link != nullptr && link->leader_position != nullptr;
  if (follows) {
    const std::vector<double>& v = *link->leader_velocity;
    leader0 = {(*link->leader_position)[0], (*link->leader_position)[1], v[0], v[1], v[2], v[3]};
  }
  stepper.Run(sc.InitialPlantState(follows ? &leader0 : nullptr), &transport);
  res.verdict = monitor::Monitor(sc.monitor).Judge(res.monitor);
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

Replayed ReplayStandby(const config::Scenario& sc, controller::VariantKind kind, Tick k,
                       const std::vector<std::pair<Tick, std::int32_t>>& swaps) {
  if (k < 1 || k > sc.last_tick()) {
    throw std::invalid_argument("ReplayStandby: step " + std::to_string(k) + " is outside 1.." +
                                std::to_string(sc.last_tick()));
  }
  const std::int32_t id = controller::VariantId(kind);
  RunResult res;
  const plant::Plant plant(sc.plant);
  // The swaps that took effect before k (the launcher's record of the plant's SwapResults:
  // planned ones, live ones, failovers; a take-over at a step gives the same command either way).
  std::map<Tick, std::int32_t> schedule;
  sim::StepperConfig cfg = sim::StepperConfigOf(sc, false);
  for (const auto& [step, to] : cfg.arbiter.schedule) schedule[step] = to;
  std::vector<std::int32_t> applied;
  for (const auto& [step, to] : swaps) {
    if (step <= 0 || step >= k || !controller::VariantFromId(to)) continue;
    schedule[step] = to;
    applied.push_back(to);
  }
  cfg.arbiter.schedule.assign(schedule.begin(), schedule.end());
  InProcessTransport transport(sc, nullptr, {}, nullptr, &res, nullptr, id, applied);
  cfg.last = k - 1;  // PlantState(k-1) published and answered: every variant has stepped k-1
  sim::PlantStepper stepper(plant, cfg);
  stepper.Run(sc.InitialPlantState(), &transport);
  const controller::HotState* hot = transport.HotOf(id);
  if (hot == nullptr) {
    throw std::invalid_argument("ReplayStandby: variant " + sc.NameOf(kind) +
                                " is not among the scenario's controllers");
  }
  return {*hot, transport.sensor()};
}

}  // namespace quadsmc::sim
