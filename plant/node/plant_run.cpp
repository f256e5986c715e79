#include "plant_run.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <deque>
#include <future>
#include <limits>
#include <map>
#include <optional>
#include <thread>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/msg/validate.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/plant/plant.hpp"
#include "quadsmc/runtime/pins.hpp"
#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/sim/stepper.hpp"

namespace quadsmc::plant_node {

quadsmc_msg_SwapResult SwapResultOf(std::int32_t vehicle, const plant::SwapEvent& e, bool ok,
                                    const std::string& reason) {
  quadsmc_msg_SwapResult r{};
  r.vehicle_id = vehicle;
  r.request_id = e.request_id;
  r.ok = ok ? 1 : 0;
  r.from_variant = e.from;
  r.to_variant = e.to;
  r.effective_step = ok ? e.step : -1;
  r.detection_s = e.detection_s;
  msg::SetText(r.reason, reason);
  return r;
}

namespace {

/// The stepper's transport over DDS: PlantState out; Command, Disturbance and SwapRequest in,
/// each sample validated (finite, vehicle, step window, sender, ranges) and a rejected one
/// counted and never integrated; the Status heartbeat while stepping and while waiting.
class DdsTransport final : public sim::PlantTransport {
 public:
  DdsTransport(runtime::Bus* bus, const std::vector<std::int32_t>& variants,
               const runtime::NodeArgs& args)
      : bus_(*bus),
        variants_(variants),
        out_(bus->participant, bus->plant_state_topic(), runtime::Bus::DataQos()),
        commands_(bus->participant, bus->command_topic(), runtime::Bus::DataQos()),
        disturbances_(bus->participant, bus->disturbance_topic(), runtime::Bus::DataQos()),
        requests_(bus->participant, bus->swap_request_topic(), runtime::Bus::DataQos()),
        // Transient-local: a `quadsmc swap` whose reader the plant's writer has not discovered
        // yet when the result is written (discovery is per direction) still receives it.
        results_(bus->participant, bus->swap_result_topic(), runtime::Bus::DataQos().TransientLocal(1)),
        overrides_(args.sets),
        parsed_(config::ParsedFile::Parse(bus->sc.source)),
        timeline_(bus->sc.param_changes),
        param_requests_(bus->participant, bus->param_request_topic(), runtime::Bus::DataQos()),
        param_changes_(bus->participant, bus->param_change_topic(), runtime::Bus::ParamChangeQos()),
        param_results_(bus->participant, bus->param_result_topic(),
                       runtime::Bus::DataQos().TransientLocal(1)),
        pins_(bus, "quadsmc-plant") {
    bus_.Watch(param_requests_);
    bus_.Watch(param_changes_);
    bus_.Watch(param_results_);
    bus_.Watch(commands_);
    bus_.Watch(disturbances_);
    bus_.Watch(requests_);
    bus_.Watch(out_);
    bus_.Watch(results_);
    ws_.AttachReadCondition(commands_);
    ws_.AttachReadCondition(disturbances_);
    ws_.AttachShutdown();
    cmd_buf_.reserve(64);
    dist_buf_.reserve(64);
    meta_.reserve(64);
    req_buf_.reserve(16);
    param_buf_.reserve(16);
    pending_sets_.reserve(16);
    fired_.reserve(4);
    const double wall_per_step = bus_.sc.dt() / bus_.sc.scenario.speed_factor;
    // As soon as possible: 2 steps ahead in lockstep (a controller that has not got the change
    // yet waits for it); in real time about 50 ms of wall time, so that every controller has
    // the change and its new parameter block before the step is due.
    param_margin_ = bus_.sc.scenario.mode == config::RunMode::kRealtime
                        ? std::max<Tick>(2, static_cast<Tick>(std::ceil(0.05 / wall_per_step)))
                        : 2;
  }

  // Every reader has matched (controllers + monitor on PlantState, no tool), every writer too.
  bool Matched(std::uint32_t controllers) const {
    return bus_.ReadersMatched(out_, controllers + 1) &&
           commands_.MatchedCount() >= controllers && disturbances_.MatchedCount() >= 1;
  }
  void StartClock() { clock_.Reset(); }
  std::int64_t rejected() const { return rejected_ + pins_.rejected(); }
  const runtime::SourcePins& pins() const { return pins_; }
  /// "p50 X us, p99 Y us, p99.9 Z us; N of the misses in the first 1000 steps".
  std::string StepTimes() const {
    std::int64_t n = 0;
    for (const std::int64_t c : step_us_) n += c;
    auto pct = [&](double q) {
      std::int64_t seen = 0;
      for (std::size_t i = 0; i < kBins; ++i) {
        seen += step_us_[i];
        if (static_cast<double>(seen) >= q * static_cast<double>(n)) return 10 * static_cast<int>(i + 1);
      }
      return 10 * static_cast<int>(kBins);
    };
    char buf[160];
    std::snprintf(buf, sizeof buf, "publish to integrate p50 %d us, p99 %d us, p99.9 %d us; %lld of the misses in the first 1000 steps",
                  pct(0.5), pct(0.99), pct(0.999), static_cast<long long>(early_misses_));
    return buf;
  }

  double Now() override { return clock_.seconds(); }
  // One absolute sleep to the step's due time (the node set a 1 us timer slack, and SCHED_FIFO
  // where permitted): polling with 50 us sleeps woke up to ~100 us late and cost a wake-up each.
  void SleepUntil(double t_s) override { std::this_thread::sleep_until(clock_.At(t_s)); }
  /// The events' "start VARIANT" (lockstep): PlantState(step) goes out only once a process of
  /// that variant has joined, so that it answers every step from its start step on, as in `sim`.
  void set_starts(std::vector<std::pair<Tick, std::int32_t>> starts, double timeout_s) {
    starts_ = std::move(starts);
    start_timeout_s_ = timeout_s;
  }
  void Publish(Tick k, const PlantState& ps, std::int32_t active,
               const AppliedCommand& applied_prev) override {
    Join(k);
    for (const auto& [step, variant] : starts_) {
      if (step == k) HoldFor(k, variant);
    }
    quadsmc_msg_PlantState msg = msg::Encode(ps, bus_.vehicle, bus_.sc.TimeOf(k));
    msg.active_variant = active;
    msg::SetApplied(applied_prev, &msg);
    while (epoch_ < timeline_.size() && timeline_[epoch_].step <= k) ++epoch_;
    msg.param_epoch = static_cast<std::int32_t>(epoch_);
    out_.Write(msg);
    published_s_ = clock_.seconds();
    bus_.Record(k, msg);
    if (!pending_sets_.empty()) Settle(k, applied_prev);
  }
  void TakeSwapRequests(std::vector<sim::SwapRequestIn>* out) override {
    while (requests_.Take(&req_buf_, 16) > 0) {
      for (const quadsmc_msg_SwapRequest& r : req_buf_) out->push_back({r.request_id, r.variant, r.at_step});
    }
    // Live parameters (docs/control-room.md): one Take per step while nothing is asked.
    while (dds::TakeWithMeta(param_requests_, &param_buf_, &meta_, 16) > 0) {
      for (std::size_t i = 0; i < param_buf_.size(); ++i) {
        if (meta_[i].valid && param_buf_[i].vehicle_id == bus_.vehicle) Answer(param_buf_[i]);
      }
    }
    if (validating_) PollValidation();
  }
  void Announce(const plant::SwapEvent& e, bool ok, const std::string& what) override {
    if (!ok) {
      results_.Write(SwapResultOf(bus_.vehicle, e, false, what));
      return;
    }
    const std::string reason = what + " " + std::to_string(e.from) + " -> " +
                               std::to_string(e.to) + " at step " + std::to_string(e.step);
    results_.Write(SwapResultOf(bus_.vehicle, e, true, reason));
    std::fprintf(stderr, "quadsmc-plant: %s (detection %.1f ms)\n", reason.c_str(),
                 1e3 * e.detection_s);
  }
  void Poll(sim::Inbox* inbox) override {
    const Tick k = inbox->first();
    const msg::Expectation cmd_expect{bus_.vehicle, k, k + 2};  // lockstep: commands answer step k
    while (dds::TakeWithMeta(commands_, &cmd_buf_, &meta_, 64) > 0) {
      for (std::size_t i = 0; i < cmd_buf_.size(); ++i) {
        const quadsmc_msg_Command& m = cmd_buf_[i];
        if (!meta_[i].valid) continue;
        // Only the writer of the process that announced this variant (pinned sources).
        if (!pins_.Accept(commands_, meta_[i].publication, runtime::kController, m.variant, "Command")) continue;
        if (m.tick < k) {  // a late answer to a step already integrated: proof of life only
          if (m.vehicle_id == bus_.vehicle && std::isfinite(m.forward_accel)) inbox->NoteLate(m.variant, m.tick);
          continue;
        }
        Command c;
        const std::string why = msg::ValidateCommand(m, cmd_expect, variants_, &c);
        if (!why.empty()) {
          Reject(why);
          // Held in place of a valid one (see the stepper) when it is the active's.
          if (m.vehicle_id == bus_.vehicle && m.tick <= k + 2) inbox->AddInvalid(m.variant, m.tick, why);
          continue;
        }
        inbox->AddCommand(m.variant, c);
      }
    }
    const msg::Expectation dist_expect{bus_.vehicle, k, k + inbox->horizon() - 1};
    while (dds::TakeWithMeta(disturbances_, &dist_buf_, &meta_, 64) > 0) {
      for (std::size_t i = 0; i < dist_buf_.size(); ++i) {
        const quadsmc_msg_Disturbance& m = dist_buf_[i];
        if (!meta_[i].valid || m.tick < k) continue;
        if (!pins_.Accept(disturbances_, meta_[i].publication, runtime::kDisturbance, -1, "Disturbance")) continue;
        DisturbanceSample d;
        const std::string why = msg::ValidateDisturbance(m, dist_expect, &d);
        if (!why.empty()) {
          Reject(why);
          continue;
        }
        inbox->AddDisturbance(d);
      }
    }
  }
  void Wait(Tick k, double max_s) override {
    if (dds::ShutdownRequested()) throw std::runtime_error("interrupted at step " + std::to_string(k));
    ws_.Wait(std::chrono::microseconds(static_cast<std::int64_t>(max_s * 1e6)), &fired_);
  }
  // Only the processes that can answer the step count: those whose PlantState reader was
  // matched when PlantState(k) went out. A restarted controller that joined after that cannot
  // answer step k, so its fresh heartbeat must not hide its dead predecessor (no failover, a
  // stall); from the next step on it counts.
  double HeartbeatAge(std::int32_t variant) override {
    double age = std::numeric_limits<double>::infinity();
    for (const auto& [key, st] : bus_.Peers()) {
      if (key.first != runtime::kController || st.variant != variant) continue;
      if (std::strncmp(st.detail, runtime::kRejoiningDetail, sizeof st.detail) == 0) continue;
      const auto j = joined_.find(key);
      const bool can_answer = j != joined_.end() ? j->second <= published_
                                                 : bus_.ParticipantOf(key) == nullptr;  // unknown: as before
      if (can_answer) age = std::min(age, bus_.AgeOf(key));
    }
    return age;
  }
  // Blocked: keep the heartbeat going and say what for, so that the health tools tell a plant
  // that waits from one that hangs.
  void Waiting(Tick k, bool need_disturbance, double waited_s, std::int64_t misses) override {
    if (waited_s <= 0.1 || heartbeat_.seconds() <= liveness::kHeartbeatS) return;
    heartbeat_.Reset();
    runtime::StatusReport r(runtime::kRunning, k,
                         std::string("waiting for ") + (need_disturbance ? "Disturbance(" : "Command(") +
                             std::to_string(k) + ")");
    r.waiting_tick = k;
    r.waiting_role = need_disturbance ? runtime::kDisturbance : runtime::kController;
    r.waiting_s = waited_s;
    r.misses = misses;
    r.rate_hz = static_cast<double>(k) / clock_.seconds();
    bus_.PublishStatus(r);
  }
  void Stepped(Tick k, std::int64_t misses) override {
    // Wall time from PlantState(k) out to step k integrated: the round trip when its inputs came
    // in time, the deadline when they did not (real time: a miss).
    const double took_us = (clock_.seconds() - published_s_) * 1e6;
    ++step_us_[static_cast<std::size_t>(std::min(took_us / 10.0, static_cast<double>(kBins - 1)))];
    if (misses > last_misses_ && k < 1000) ++early_misses_;
    last_misses_ = misses;
    if ((k + 1) % runtime::kProgressEvery != 0 && heartbeat_.seconds() <= liveness::kHeartbeatS) return;
    heartbeat_.Reset();
    bus_.set_rejected(rejected());
    runtime::StatusReport r(runtime::kRunning, k + 1);
    r.misses = misses;
    r.rate_hz = static_cast<double>(k + 1) / clock_.seconds();
    bus_.PublishStatus(r);
  }
  // Who holds step k: the missing input's producer, or whoever that producer waits for.
  std::string Culprit(Tick k, const sim::Inbox& inbox) override {
    if (!inbox.HasDisturbance(k)) return "disturbance (no Disturbance(" + std::to_string(k) + "))";
    if (inbox.Answered(k).size() == 0) {
      const quadsmc_msg_Status* c = bus_.PeerOf(runtime::kController);
      if (c != nullptr && c->waiting_role == runtime::kGuidance && c->waiting_tick == k) {
        return "guidance (the controller waits for Reference(" + std::to_string(k) + "))";
      }
      return "controller (no Command(" + std::to_string(k) + ") from any controller: no controller left)";
    }
    return "controller (no Command(" + std::to_string(k) + ") from the active variant)";
  }
  std::string Failing(Tick k, const std::string& reason, bool stalled) override {
    bus_.PublishStatus({runtime::kFailed, k, reason});
    return stalled ? "; seen:" + runtime::DescribePeers(&bus_) : std::string();
  }

 private:
  struct Merged {
    std::string why;
    std::vector<config::ParamAt> timeline;
  };
  /// A set being validated (real time: beside the step loop).
  struct Validation {
    quadsmc_msg_ParamRequest q{};
    Tick request_step{0};
    Tick step{0};
    double received_s{0};
    std::vector<config::LiveParam> live;
    std::future<Merged> merged;
    int attempt{0};  // as soon as possible: validations restarted because S had passed
  };
  /// An accepted `param set` whose result is not out yet (it goes out once the transient is in).
  struct PendingSet {
    std::int64_t request_id{0};
    Tick request_step{0};
    Tick step{0};
    double received_s{0};
    double latency_s{-1};
    std::string key;
    std::string value;
  };

  /// Writes an answer. The results are transient-local (a tool that matches late still gets its
  /// own), one instance per (request, row): the instances of all but the last kKeptAnswers
  /// requests are disposed, so that a long run with many requests does not keep them all.
  void WriteResult(const quadsmc_msg_ParamResult& r) {
    param_results_.Write(r);
    if (answered_.empty() || answered_.back().first != r.request_id) answered_.push_back({r.request_id, 0});
    answered_.back().second = std::max(answered_.back().second, r.index + 1);
    while (answered_.size() > kKeptAnswers) {
      quadsmc_msg_ParamResult old{};
      old.vehicle_id = bus_.vehicle;
      old.request_id = answered_.front().first;
      for (std::int32_t i = 0; i < answered_.front().second; ++i) {
        old.index = i;
        param_results_.Dispose(old);
      }
      answered_.pop_front();
    }
  }

  quadsmc_msg_ParamResult ResultOf(std::int64_t request_id, bool ok, const std::string& reason) const {
    quadsmc_msg_ParamResult r{};
    r.vehicle_id = bus_.vehicle;
    r.request_id = request_id;
    r.count = 1;
    r.ok = ok ? 1 : 0;
    r.effective_step = -1;
    r.request_step = published_;
    r.latency_s = -1;
    msg::SetText(r.reason, reason);
    return r;
  }

  void Refuse(const quadsmc_msg_ParamRequest& q, const std::string& reason) {
    quadsmc_msg_ParamResult r = ResultOf(q.request_id, false, reason);
    std::memcpy(r.key, q.key, sizeof r.key);
    std::memcpy(r.value, q.value, sizeof r.value);
    WriteResult(r);
    std::fprintf(stderr, "quadsmc-plant: param request refused: %s\n", reason.c_str());
  }

  /// A ParamRequest: set (validated as the events' changes: the scenario reloaded with it and
  /// every other change as overrides), get or list (the values from a step on).
  void Answer(const quadsmc_msg_ParamRequest& q, int attempt = 0, double received_s = -1) {
    const Tick now = published_;
    const Tick last = bus_.sc.last_tick();
    const std::string key = msg::GetText(q.key);
    const std::string value = msg::GetText(q.value);
    if (q.kind == 1 || q.kind == 2) {
      const Tick step = q.at_step >= 0 ? q.at_step : now;
      if (step > last) {
        Refuse(q, "step " + std::to_string(step) + " is after the run's last step " + std::to_string(last));
        return;
      }
      config::SimConfig s = bus_.sc;
      s.param_changes = timeline_;
      const std::vector<config::ParamRow> rows = config::ParamTable(s, step);
      std::vector<const config::ParamRow*> chosen;
      for (const config::ParamRow& row : rows) {
        if (q.kind == 2 || row.key == key) chosen.push_back(&row);
      }
      if (chosen.empty()) {
        Refuse(q, "unknown key '" + key + "' (quadsmc param list shows the keys)");
        return;
      }
      for (std::size_t i = 0; i < chosen.size(); ++i) {
        quadsmc_msg_ParamResult r = ResultOf(q.request_id, true, chosen[i]->why_not_live);
        r.index = static_cast<std::int32_t>(i);
        r.count = static_cast<std::int32_t>(chosen.size());
        r.effective_step = step;
        msg::SetText(r.key, chosen[i]->key);
        msg::SetText(r.value, chosen[i]->value);
        WriteResult(r);
      }
      return;
    }
    if (q.kind != 0) {
      Refuse(q, "unknown request kind " + std::to_string(q.kind));
      return;
    }
    if (validating_) {  // one set at a time: it may depend on the one being validated
      held_.push_back(q);
      return;
    }
    if (key.empty() || value.empty()) {
      Refuse(q, "a set needs KEY=VALUE (got '" + key + "=" + value + "')");
      return;
    }
    const std::string why_not = config::WhyNotLive(key);
    if (!why_not.empty()) {
      Refuse(q, "'set " + key + "=" + value + "': " + why_not);
      return;
    }
    // Guidance and disturbance have published up to dds.window steps ahead: their changes take
    // effect after that (config::EarliestStepOf).
    const Tick earliest = config::EarliestStepOf(bus_.sc.dds.window, key, now);
    const Tick step = q.at_step >= 0 ? q.at_step : std::max(now + param_margin_, earliest);
    if (step <= now) {
      Refuse(q, "step " + std::to_string(step) + " has passed (now " + std::to_string(now) + ")");
      return;
    }
    if (step < earliest) {
      Refuse(q, "step " + std::to_string(step) + " is too soon for " + key + ": " +
                    config::BlockName(key) + " has published up to dds.window = " +
                    std::to_string(bus_.sc.dds.window) + " steps ahead of the plant (now " + std::to_string(now) +
                    "); the earliest step is " + std::to_string(earliest));
      return;
    }
    if (step > last) {
      Refuse(q, "step " + std::to_string(step) + " is after the run's last step " + std::to_string(last));
      return;
    }
    Validation v;
    v.q = q;
    v.request_step = now;
    v.step = step;
    v.received_s = received_s >= 0 ? received_s : clock_.seconds();
    v.attempt = attempt;
    v.live = live_;
    v.live.push_back({step, key, value});
    auto merge = [this](std::vector<config::LiveParam> live) {
      // Real time: this runs beside the step loop, normally scheduled (a SCHED_FIFO thread of
      // the loop's priority would hold the loop's core for the whole validation).
      if (bus_.sc.scenario.mode == config::RunMode::kRealtime) {
        const sched_param normal{};
        pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
      }
      Merged m;
      m.why = config::MergeLiveParams(parsed_, overrides_, bus_.sc, live, &m.timeline);
      return m;
    };
    if (bus_.sc.scenario.mode != config::RunMode::kRealtime) {
      // Lockstep: here (the run waits, its results do not depend on how long this takes).
      Merged m = merge(v.live);
      Finish(&v, &m);
      return;
    }
    // Real time: the reloads run beside the step loop (a few ms of YAML and validation would
    // make the plant miss steps); the loop takes the outcome up at a later step (PollValidation).
    v.merged = std::async(std::launch::async, merge, v.live);
    validating_ = std::move(v);
  }

  /// Real time: the validation in flight is done: finish it, then start the next request held.
  void PollValidation() {
    if (!validating_ ||
        validating_->merged.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
      return;
    }
    Validation v = std::move(*validating_);
    validating_.reset();
    Merged m = v.merged.get();
    Finish(&v, &m);
    while (!validating_ && !held_.empty()) {
      const quadsmc_msg_ParamRequest q = held_.front();
      held_.erase(held_.begin());
      Answer(q);
    }
  }

  /// A validated set: accepted (ParamChange out) or refused.
  void Finish(Validation* v, Merged* m) {
    const quadsmc_msg_ParamRequest& q = v->q;
    const Tick now = published_;
    const Tick step = v->step;
    const std::string key = msg::GetText(q.key);
    const std::string value = msg::GetText(q.value);
    std::fprintf(stderr, "quadsmc-plant: param set %s=%s validated in %.1f ms%s\n", key.c_str(), value.c_str(),
                 1e3 * (clock_.seconds() - v->received_s),
                 v->attempt > 0 ? (" (validation " + std::to_string(v->attempt + 1) + ")").c_str() : "");
    if (!m->why.empty()) {
      Refuse(q, m->why);
      return;
    }
    const bool too_late = step < config::EarliestStepOf(bus_.sc.dds.window, key, now);
    if (too_late && q.at_step < 0 && v->attempt < 3) {
      // As soon as possible, and the validation outlasted the margin: again from now.
      Answer(q, v->attempt + 1, v->received_s);
      return;
    }
    if (too_late) {  // real time: validated after its step (or too close to it)
      Refuse(q, "step " + std::to_string(step) + " was too soon when the change was validated (now " +
                    std::to_string(now) + ", the earliest step then " +
                    std::to_string(config::EarliestStepOf(bus_.sc.dds.window, key, now)) +
                    "): ask for a later --at-step");
      return;
    }
    live_ = std::move(v->live);
    timeline_ = std::move(m->timeline);
    epoch_ = 0;
    while (epoch_ < timeline_.size() && timeline_[epoch_].step <= now) ++epoch_;
    quadsmc_msg_ParamChange c{};
    c.vehicle_id = bus_.vehicle;
    c.epoch = static_cast<std::int32_t>(live_.size());
    c.step = step;
    c.request_id = q.request_id;
    msg::SetText(c.key, key);
    msg::SetText(c.value, value);
    param_changes_.Write(c);
    // After the write: a feeder that sees this count in a later Status waits for the change.
    bus_.set_param_changes(c.epoch);
    pending_sets_.push_back({q.request_id, v->request_step, step, v->received_s, -1, key, value});
    std::fprintf(stderr, "quadsmc-plant: param set %s=%s accepted at step %lld, effective at step %lld\n",
                 key.c_str(), value.c_str(), static_cast<long long>(now), static_cast<long long>(step));
  }

  /// PlantState(k) is out with the command applied at step k-1: the latency of a change due at
  /// k, and the results whose transient window (kAfterSteps after the step) is complete.
  void Settle(Tick k, const AppliedCommand& applied_prev) {
    if (k >= 1) u1_[static_cast<std::size_t>((k - 1) % kRing)] = applied_prev.command.forward_accel;
    const Tick known = k - 1;  // u1 of steps <= known are in the ring
    const bool end = k == bus_.sc.last_tick();
    for (std::size_t i = 0; i < pending_sets_.size();) {
      PendingSet& p = pending_sets_[i];
      if (p.step == k) p.latency_s = clock_.seconds() - p.received_s;
      if (known < p.step + kAfterSteps && !end) {
        ++i;
        continue;
      }
      auto u1 = [&](Tick j) { return u1_[static_cast<std::size_t>(j % kRing)]; };
      auto du1 = [&](Tick j) { return std::fabs(u1(j) - u1(j - 1)); };
      quadsmc_msg_ParamResult r = ResultOf(p.request_id, true, "");
      r.effective_step = p.step;
      r.request_step = p.request_step;
      r.latency_s = p.latency_s;
      r.du1_at_change = p.step >= 1 && p.step <= known ? du1(p.step) : std::nan("");
      for (Tick j = std::max<Tick>(1, p.step - kAfterSteps); j < p.step && j <= known; ++j) {
        r.max_du1_before = std::max(r.max_du1_before, du1(j));
      }
      for (Tick j = p.step + 1; j <= std::min(known, p.step + kAfterSteps); ++j) {
        r.max_du1_after = std::max(r.max_du1_after, du1(j));
        ++r.after_steps;
      }
      msg::SetText(r.key, p.key);
      msg::SetText(r.value, p.value);
      WriteResult(r);
      std::fprintf(stderr,
                   "quadsmc-plant: param set %s=%s effective at step %lld (latency %.1f ms): |du1| "
                   "%.6g at the step, max %.6g over the %lld before, %.6g over the %d after\n",
                   p.key.c_str(), p.value.c_str(), static_cast<long long>(p.step), 1e3 * p.latency_s,
                   r.du1_at_change, r.max_du1_before, static_cast<long long>(kAfterSteps),
                   r.max_du1_after, r.after_steps);
      pending_sets_.erase(pending_sets_.begin() + static_cast<std::ptrdiff_t>(i));
    }
  }

  // Records, for each controller process not seen yet, the first step whose PlantState it
  // receives: the first one written while the writer has matched a reader of its participant.
  // Steady state (every process joined) costs one map walk and no DDS call.
  void Join(Tick k) {
    published_ = k;
    bool pending = false;
    // New Status samples are taken on waits, on a sample of an unknown writer, and here every
    // kProgressEvery steps; the rest of the time the cache is enough.
    const auto& peers = k % runtime::kProgressEvery == 0 ? bus_.Peers() : bus_.cached_peers();
    for (const auto& [key, st] : peers) {
      if (key.first == runtime::kController && st.state < runtime::kDone && !bus_.Gone(key) &&
          joined_.find(key) == joined_.end()) {
        pending = true;
      }
    }
    if (!pending) return;
    const std::vector<dds::Guid> readers = dds::MatchedReaderParticipants(out_);
    for (const auto& [key, st] : peers) {
      if (key.first != runtime::kController || joined_.find(key) != joined_.end()) continue;
      const dds::Guid* p = bus_.ParticipantOf(key);
      if (p != nullptr && std::find(readers.begin(), readers.end(), *p) != readers.end()) {
        joined_.emplace(key, k);
        if (k > 0) {
          std::fprintf(stderr, "quadsmc-plant: controller pid %d (variant %d) joined at step %lld\n",
                       static_cast<int>(key.second), static_cast<int>(st.variant),
                       static_cast<long long>(k));
        }
      }
    }
  }

  // Waits until a controller of `variant` that can answer step k (its PlantState reader matched)
  // is ready; throws after the start timeout, naming it.
  void HoldFor(Tick k, std::int32_t variant) {
    const runtime::Stopwatch held;
    runtime::Stopwatch beat;
    while (true) {
      bus_.Peers();
      Join(k);
      for (const auto& [key, st] : bus_.cached_peers()) {
        if (key.first == runtime::kController && st.variant == variant && st.state >= runtime::kReady &&
            st.state < runtime::kDone && !bus_.Gone(key) && joined_.count(key) != 0) {
          if (held.seconds() > 0.01) {
            std::fprintf(stderr, "quadsmc-plant: step %lld held %.3f s for the start of variant %d (pid %d)\n",
                         static_cast<long long>(k), held.seconds(), static_cast<int>(variant),
                         static_cast<int>(key.second));
          }
          return;
        }
      }
      if (dds::ShutdownRequested()) throw std::runtime_error("interrupted at step " + std::to_string(k));
      if (held.seconds() > start_timeout_s_) {
        throw std::runtime_error("step " + std::to_string(k) + ": no controller of variant " +
                                 std::to_string(variant) + " joined within " +
                                 quadsmc::Num(start_timeout_s_) + " s of its start event");
      }
      if (beat.seconds() > liveness::kHeartbeatS) {
        beat.Reset();
        runtime::StatusReport r(runtime::kRunning, k,
                                "waiting for variant " + std::to_string(variant) + " to join (a start event)");
        r.waiting_tick = k;
        r.waiting_role = runtime::kController;
        r.waiting_s = held.seconds();
        bus_.PublishStatus(r);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }

  void Reject(const std::string& reason) {
    ++rejected_;
    if (rejected_ <= 5) std::fprintf(stderr, "quadsmc-plant: rejected %s\n", reason.c_str());
  }

  runtime::Bus& bus_;
  const std::vector<std::int32_t>& variants_;
  dds::Writer<quadsmc_msg_PlantState> out_;
  dds::Reader<quadsmc_msg_Command> commands_;
  dds::Reader<quadsmc_msg_Disturbance> disturbances_;
  dds::Reader<quadsmc_msg_SwapRequest> requests_;
  dds::Writer<quadsmc_msg_SwapResult> results_;
  // Live parameters: the run's --set overrides and the file parsed once (each change reloads the
  // scenario from it), the accepted changes and the whole timeline (events + live, step order).
  std::vector<std::string> overrides_;
  config::ParsedFile parsed_;
  std::vector<config::LiveParam> live_;
  std::vector<config::ParamAt> timeline_;
  std::size_t epoch_{0};  // changes of timeline_ effective at or before the last published step
  Tick param_margin_{2};
  dds::Reader<quadsmc_msg_ParamRequest> param_requests_;
  dds::Writer<quadsmc_msg_ParamChange> param_changes_;
  dds::Writer<quadsmc_msg_ParamResult> param_results_;
  std::vector<quadsmc_msg_ParamRequest> param_buf_;
  std::vector<PendingSet> pending_sets_;
  static constexpr std::size_t kKeptAnswers = 32;
  std::deque<std::pair<std::int64_t, std::int32_t>> answered_;  // request id, rows written
  std::optional<Validation> validating_;
  std::vector<quadsmc_msg_ParamRequest> held_;  // sets that wait for the one being validated
  static constexpr Tick kAfterSteps = 100;  // the transient window, as the monitor's for swaps
  static constexpr Tick kRing = 256;
  std::array<double, kRing> u1_{};
  dds::WaitSet ws_;
  std::vector<dds::Handle> fired_;
  std::vector<quadsmc_msg_Command> cmd_buf_;
  std::vector<quadsmc_msg_Disturbance> dist_buf_;
  std::vector<quadsmc_msg_SwapRequest> req_buf_;
  std::vector<dds::SampleMeta> meta_;
  runtime::SourcePins pins_;
  std::map<std::pair<std::int32_t, std::int32_t>, Tick> joined_;  // controller -> first step it gets
  Tick published_{-1};
  std::vector<std::pair<Tick, std::int32_t>> starts_;  // (step, variant) of the start events
  double start_timeout_s_{10};
  runtime::Stopwatch clock_;
  runtime::Stopwatch heartbeat_;
  std::int64_t rejected_{0};
  static constexpr std::size_t kBins = 1000;  // 10 us each, the last one open
  std::array<std::int64_t, kBins> step_us_{};
  double published_s_{0};
  std::int64_t last_misses_{0};
  std::int64_t early_misses_{0};
};

}  // namespace

int Run(const config::Scenario& sc, const runtime::NodeArgs& args, const Hooks& hooks) {
  runtime::Bus bus(sc, args, runtime::kPlant);
  const plant::Plant model(sc.plant);
  const sim::ControllerLineup lineup = sim::LineupOf(sc);
  const auto n_controllers = static_cast<std::uint32_t>(lineup.variants.size());
  // Commands of every variant the scenario knows are accepted (from the process that announced
  // it): those started later (`quadsmc start`, docs/control-room.md) too.
  const std::vector<std::int32_t> known = lineup.known();
  DdsTransport transport(&bus, known, args);
  if (sc.scenario.mode == config::RunMode::kLockstep) {
    std::vector<std::pair<Tick, std::int32_t>> starts;
    for (const controller::VariantKind k : sc.StartedVariants()) {
      starts.push_back({sc.StartStepOf(k), controller::VariantId(k)});
    }
    transport.set_starts(std::move(starts), sc.dds.discovery_timeout_s);
  }
  sim::PlantStepper stepper(model, sim::StepperConfigOf(sc, sc.scenario.mode == config::RunMode::kRealtime));
  stepper.set_on_step(hooks.on_step);
  auto fail_start = [&](const std::exception& e) {
    bus.PublishStatus({runtime::kFailed, -1, e.what()});
    return std::runtime_error(std::string(e.what()) + "; seen:" + runtime::DescribePeers(&bus));
  };
  bus.PublishStatus({runtime::kStarting, -1, "waiting for every role"});
  auto all_ready = [&] { return runtime::RolesReady(&bus, n_controllers) && transport.Matched(n_controllers); };
  try {
    runtime::WaitUntil(all_ready, sc.dds.discovery_timeout_s, "every role to be ready");
  } catch (const std::exception& e) {
    throw fail_start(e);
  }
  // Ready tells the feeders to start: every reader has matched them (see RunFeeder).
  bus.PublishStatus({runtime::kReady, -1, "waiting for the first inputs"});
  try {
    runtime::WaitUntil([&] {
      transport.Poll(stepper.inbox());
      return stepper.inbox()->HasDisturbance(0);
    }, sc.dds.discovery_timeout_s, "Disturbance(0) from the disturbance injector");
  } catch (const std::exception& e) {
    throw fail_start(e);
  }
  if (sc.scenario.mode == config::RunMode::kRealtime) {
    // Real time: the feeders' first window (dds.window samples each, written at once) is in
    // before the clock starts; sent while stepping, it held up the first steps on 2 cores.
    const Tick full = std::min<Tick>(sc.last_tick(), static_cast<Tick>(sc.dds.window) - 1);
    try {
      runtime::WaitUntil([&] {
        transport.Poll(stepper.inbox());
        const quadsmc_msg_Status* g = bus.PeerOf(runtime::kGuidance);
        return stepper.inbox()->HasDisturbance(full) && g != nullptr && g->tick >= full;
      }, sc.dds.discovery_timeout_s, "the first window of Disturbance and Reference");
    } catch (const std::exception& e) {
      throw fail_start(e);
    }
  }
  transport.StartClock();  // real time starts with the first step
  bus.PublishStatus({runtime::kRunning, 0});
  stepper.Run(sc.InitialPlantState(), &transport);
  bus.CloseRecording();  // PlantState(last) is out: run.mcap can be merged while the monitor ends
  const Tick last = sc.last_tick();
  // The stepping rate: steps 0..last over the wall time from the first step to the last one
  // (what follows, waiting for the monitor's outputs, is not stepping).
  const double stepping_s = transport.Now();
  const double rate = static_cast<double>(last + 1) / stepping_s;
  runtime::StatusReport finishing(runtime::kRunning, last, "waiting for the monitor");
  finishing.waiting_role = runtime::kMonitor;
  finishing.misses = stepper.misses();
  finishing.rate_hz = rate;
  bus.PublishStatus(finishing);
  // The run ends when the monitor has logged the last step (it then writes its outputs).
  runtime::WaitUntil([&] {
    const quadsmc_msg_Status* m = bus.PeerOf(runtime::kMonitor);
    return m != nullptr && m->state >= runtime::kDone;
  }, sc.dds.discovery_timeout_s + 60.0, "the monitor to finish");
  bus.set_rejected(transport.rejected());
  if (transport.pins().rejected() > 0) {
    std::fprintf(stderr, "quadsmc-plant: %lld samples rejected from unpinned writers:",
                 static_cast<long long>(transport.pins().rejected()));
    for (const auto& [guid, f] : transport.pins().foreign()) {
      std::fprintf(stderr, " %lld %s from %s;", static_cast<long long>(f.count), f.topic.c_str(), f.name.c_str());
    }
    std::fprintf(stderr, "\n");
  }
  runtime::StatusReport done(runtime::kDone, last);
  done.misses = stepper.misses();
  done.rate_hz = rate;
  bus.PublishStatus(done);
  std::fprintf(stderr,
               "quadsmc-plant: %lld steps in %.3f s of stepping (stepping rate %.0f steps/s, first "
               "to last step), %lld misses; %.3f s wall until the monitor was done\n",
               static_cast<long long>(last + 1), stepping_s, rate,
               static_cast<long long>(stepper.misses()), transport.Now());
  std::fprintf(stderr, "quadsmc-plant: %s\n", transport.StepTimes().c_str());
  return 0;
}

}  // namespace quadsmc::plant_node
