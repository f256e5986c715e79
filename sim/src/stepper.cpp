#include "quadsmc/sim/stepper.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/sim/lineup.hpp"

namespace quadsmc::sim {

// ------------------------------------------------------------------------------------ Inbox

Inbox::Inbox(std::vector<std::int32_t> variants, Tick horizon)
    : variants_(std::move(variants)), slots_(static_cast<std::size_t>(std::max<Tick>(horizon, 1))) {
  for (Slot& s : slots_) s.answers.resize(variants_.size());
  last_.assign(variants_.size(), -1);
}

std::map<std::int32_t, Tick> Inbox::last_command_tick() const {
  std::map<std::int32_t, Tick> m;
  for (std::size_t i = 0; i < variants_.size(); ++i) {
    if (last_[i] >= 0) m[variants_[i]] = last_[i];
  }
  return m;
}

void Inbox::Advance(Tick k) { first_ = std::max(first_, k); }

int Inbox::IndexOf(std::int32_t variant) const {
  for (std::size_t i = 0; i < variants_.size(); ++i) {
    if (variants_[i] == variant) return static_cast<int>(i);
  }
  return -1;
}

Inbox::Slot* Inbox::SlotFor(Tick tick) {
  if (tick < first_ || tick >= first_ + horizon()) return nullptr;
  Slot& s = slots_[static_cast<std::size_t>(tick % horizon())];
  if (s.tick != tick) {  // a step that is done: reuse its slot
    s.tick = tick;
    s.has_disturbance = false;
    s.answered.Clear();
    for (Answer& a : s.answers) {
      a.valid = false;
      a.invalid = false;
    }
  }
  return &s;
}

const Inbox::Slot* Inbox::Find(Tick tick) const {
  if (tick < first_ || tick >= first_ + horizon()) return nullptr;
  const Slot& s = slots_[static_cast<std::size_t>(tick % horizon())];
  return s.tick == tick ? &s : nullptr;
}

bool Inbox::AddCommand(std::int32_t variant, const Command& c) {
  const int i = IndexOf(variant);
  Slot* s = i < 0 ? nullptr : SlotFor(c.tick);
  if (s == nullptr) return false;
  Answer& a = s->answers[static_cast<std::size_t>(i)];
  a.valid = true;
  a.command = c;
  s->answered.Insert(variant);
  Tick& last = last_[static_cast<std::size_t>(i)];
  last = std::max(last, c.tick);
  return true;
}

void Inbox::NoteLate(std::int32_t variant, Tick tick) {
  const int i = IndexOf(variant);
  if (i < 0) return;
  Tick& last = last_[static_cast<std::size_t>(i)];
  last = std::max(last, tick);
}

bool Inbox::AddInvalid(std::int32_t variant, Tick tick, const std::string& why) {
  const int i = IndexOf(variant);
  Slot* s = i < 0 ? nullptr : SlotFor(tick);
  if (s == nullptr) return false;
  Answer& a = s->answers[static_cast<std::size_t>(i)];
  a.invalid = true;
  a.why = why;
  s->answered.Insert(variant);
  return true;
}

bool Inbox::AddDisturbance(const DisturbanceSample& d) {
  Slot* s = SlotFor(d.tick);
  if (s == nullptr) return false;
  if (!s->has_disturbance) {
    s->has_disturbance = true;
    s->disturbance = d;
  }
  return true;
}

bool Inbox::HasDisturbance(Tick k) const { return DisturbanceAt(k) != nullptr; }

const DisturbanceSample* Inbox::DisturbanceAt(Tick k) const {
  const Slot* s = Find(k);
  return s != nullptr && s->has_disturbance ? &s->disturbance : nullptr;
}

const plant::AnswerSet& Inbox::Answered(Tick k) const {
  const Slot* s = Find(k);
  return s != nullptr ? s->answered : none_;
}

const Command* Inbox::CommandOf(Tick k, std::int32_t variant) const {
  const Slot* s = Find(k);
  const int i = IndexOf(variant);
  if (s == nullptr || i < 0) return nullptr;
  const Answer& a = s->answers[static_cast<std::size_t>(i)];
  return a.valid ? &a.command : nullptr;
}

const std::string& Inbox::WhyInvalid(Tick k, std::int32_t variant) const {
  const Slot* s = Find(k);
  const int i = IndexOf(variant);
  if (s == nullptr || i < 0 || !s->answers[static_cast<std::size_t>(i)].invalid) return no_reason_;
  return s->answers[static_cast<std::size_t>(i)].why;
}

// ---------------------------------------------------------------------------- the stepper

StepperConfig StepperConfigOf(const config::Scenario& sc, bool realtime) {
  const sim::ControllerLineup lineup = sim::LineupOf(sc);
  StepperConfig c;
  c.protocol.realtime = realtime;
  c.protocol.wall_per_step_s = sc.dt() / sc.scenario.speed_factor;
  // Lockstep replaces the active controller only when its heartbeat is older than this (killed,
  // stopped, hung): liveness::kSilentAfterS, at most half the watchdog, so that a loaded machine
  // does not fail over a merely slow controller.
  c.protocol.heartbeat_stale_s =
      std::max(0.6, std::min(liveness::kSilentAfterS, 0.5 * sc.dds.watchdog_s));
  c.protocol.watchdog_s = sc.dds.watchdog_s;
  c.protocol.invalid_hold_steps = sc.dds.invalid_hold_steps;
  c.arbiter = sim::ArbiterConfigOf(sc);
  c.variants = lineup.known();  // those started later too: a swap to one, a failover
  c.names = lineup.names;
  c.names.insert(c.names.end(), lineup.joinable_names.begin(), lineup.joinable_names.end());
  c.last = sc.last_tick();
  c.dt = sc.dt();
  c.horizon = std::max<Tick>(3, static_cast<Tick>(sc.dds.window) + 2);
  c.time_of = [&sc](Tick k) { return quadsmc::Num(sc.TimeOf(k)); };
  c.actuator = sc.uncertainty.actuator;
  return c;
}

PlantStepper::PlantStepper(const plant::Plant& model, StepperConfig config)
    : model_(model),
      config_(std::move(config)),
      protocol_(config_.protocol, config_.arbiter),
      inbox_(config_.variants, config_.horizon),
      actuator_(config_.actuator, config_.dt) {
  requests_.reserve(16);
}

void PlantStepper::Run(const PlantState& initial, PlantTransport* tr) {
  Start(initial, tr);
  const bool realtime = config_.protocol.realtime;
  while (Begin()) {
    while (!TryIntegrate()) tr->Wait(k_, realtime ? 100e-6 : 10e-3);
  }
}

void PlantStepper::Start(const PlantState& initial, PlantTransport* tr) {
  tr_ = tr;
  state_ = initial;
  applied_ = AppliedCommand();
  held_disturbance_ = DisturbanceSample();
  k_ = 0;
}

void PlantStepper::Fail(const std::string& reason, bool stalled) {
  throw std::runtime_error(reason + tr_->Failing(k_, reason, stalled));
}

bool PlantStepper::Begin() {
  PlantTransport* tr = tr_;
  const Tick k = k_;
  if (config_.protocol.realtime) tr->SleepUntil(static_cast<double>(k) * config_.protocol.wall_per_step_s);
  if (const auto e = protocol_.BeginStep(k)) tr->Announce(*e, true, "swap");
  tr->Publish(k, state_, protocol_.active(), applied_);
  if (k == config_.last) return false;
  requests_.clear();
  tr->TakeSwapRequests(&requests_);
  for (const SwapRequestIn& r : requests_) {
    std::string refusal;
    if (protocol_.Request(r.request_id, r.variant, r.at_step, k, inbox_.last_command_tick(),
                          &refusal) < 0) {
      plant::SwapEvent e;
      e.request_id = r.request_id;
      e.from = protocol_.active();
      e.to = r.variant;
      tr->Announce(e, false, refusal);
    }
  }
  inbox_.Advance(k);
  wait_start_ = tr->Now();
  return true;
}

bool PlantStepper::TryIntegrate() {
  PlantTransport* tr = tr_;
  const Tick k = k_;
  tr->Poll(&inbox_);
  plant::StepTimes times;
  times.run_s = tr->Now();
  times.waited_s = times.run_s - wait_start_;
  if (protocol_.WantsHeartbeatAge(times.waited_s)) {
    times.active_heartbeat_age_s = tr->HeartbeatAge(protocol_.active());
  }
  const bool have_disturbance = inbox_.HasDisturbance(k);
  const plant::StepDecision d = protocol_.Decide(k, {have_disturbance, &inbox_.Answered(k)}, times);
  if (d.action == plant::StepAction::kStall) {
    Fail("lockstep stalled at step " + std::to_string(k) + " (t = " + config_.time_of(k) +
             " s): held up by " + tr->Culprit(k, inbox_) + " for " +
             quadsmc::Num(config_.protocol.watchdog_s) + " s",
         true);
  }
  if (d.action != plant::StepAction::kIntegrate) {
    tr->Waiting(k, !have_disturbance, times.waited_s, protocol_.misses());
    return false;
  }
  if (d.failover) tr->Announce(*d.failover, true, "failover");
  const Command* chosen = d.chosen ? inbox_.CommandOf(k, *d.chosen) : nullptr;
  const DisturbanceSample* dist = inbox_.DisturbanceAt(k);
  const plant::Settlement s = protocol_.Settle(d, chosen != nullptr, dist != nullptr, tr->Now());
  switch (s.command) {
    case plant::CommandUse::kApply:
      applied_ = {*d.chosen, *chosen};
      break;
    case plant::CommandUse::kFail: {
      std::string who = "?";
      for (std::size_t i = 0; i < config_.variants.size() && i < config_.names.size(); ++i) {
        if (config_.variants[i] == *d.chosen) who = config_.names[i];
      }
      Fail("controller " + who + " sent " + std::to_string(protocol_.invalid_in_a_row()) +
               " invalid commands in a row (held the last valid one " +
               std::to_string(config_.protocol.invalid_hold_steps) + " steps); last: " +
               inbox_.WhyInvalid(k, *d.chosen),
           false);
      break;
    }
    case plant::CommandUse::kHoldInvalid:
    case plant::CommandUse::kHoldMissing:
      applied_.variant = -1;  // the last applied command is held
      break;
  }
  if (dist != nullptr) held_disturbance_ = *dist;
  model_.Step({actuator_.Apply(applied_.command), held_disturbance_}, config_.dt, &state_);
  tr->Stepped(k, protocol_.misses());
  if (on_step_) on_step_(k);
  ++k_;
  return true;
}

}  // namespace quadsmc::sim
