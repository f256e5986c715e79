#include "plant_run.hpp"

#include <limits>
#include <thread>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/dds/validate.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/plant/plant.hpp"
#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/sim/stepper.hpp"

namespace quadsmc::plant_node {
namespace {

quadsmc_msg_SwapResult Result(std::int32_t vehicle, const plant::SwapEvent& e, bool ok,
                              const std::string& reason) {
  quadsmc_msg_SwapResult r{};
  r.vehicle_id = vehicle;
  r.request_id = e.request_id;
  r.ok = ok ? 1 : 0;
  r.from_variant = e.from;
  r.to_variant = e.to;
  r.effective_step = ok ? e.step : -1;
  r.detection_s = e.detection_s;
  dds::SetText(r.reason, reason);
  return r;
}

/// The stepper's transport over DDS: PlantState out; Command, Disturbance and SwapRequest in,
/// each sample validated (finite, vehicle, step window, sender, ranges) and a rejected one
/// counted and never integrated; the Status heartbeat while stepping and while waiting.
class DdsTransport final : public sim::PlantTransport {
 public:
  DdsTransport(node::Bus* bus, const std::vector<std::int32_t>& variants)
      : bus_(*bus),
        variants_(variants),
        out_(bus->participant, bus->plant_state_topic(), node::Bus::DataQos()),
        commands_(bus->participant, bus->command_topic(), node::Bus::DataQos()),
        disturbances_(bus->participant, bus->disturbance_topic(), node::Bus::DataQos()),
        requests_(bus->participant, bus->swap_request_topic(), node::Bus::DataQos()),
        results_(bus->participant, bus->swap_result_topic(), node::Bus::DataQos()) {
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
    req_buf_.reserve(16);
    fired_.reserve(4);
  }

  // Every reader has matched (controllers + monitor on PlantState, no tool), every writer too.
  bool Matched(std::uint32_t controllers) const {
    return dds::MatchedRoleReaders(out_) >= controllers + 1 &&
           commands_.MatchedCount() >= controllers && disturbances_.MatchedCount() >= 1;
  }
  void StartClock() { clock_.Reset(); }
  std::int64_t rejected() const { return rejected_; }

  double Now() override { return clock_.seconds(); }
  void SleepUntil(double t_s) override {
    while (clock_.seconds() < t_s) std::this_thread::sleep_for(std::chrono::microseconds(50));
  }
  void Publish(Tick k, const PlantState& ps, std::int32_t active,
               const AppliedCommand& applied_prev) override {
    quadsmc_msg_PlantState msg = dds::Encode(ps, bus_.vehicle, bus_.sc.TimeOf(k));
    msg.active_variant = active;
    dds::SetApplied(applied_prev, &msg);
    out_.Write(msg);
  }
  void TakeSwapRequests(std::vector<sim::SwapRequestIn>* out) override {
    while (requests_.Take(&req_buf_, 16) > 0) {
      for (const quadsmc_msg_SwapRequest& r : req_buf_) out->push_back({r.request_id, r.variant, r.at_step});
    }
  }
  void Announce(const plant::SwapEvent& e, bool ok, const std::string& what) override {
    if (!ok) {
      results_.Write(Result(bus_.vehicle, e, false, what));
      return;
    }
    const std::string reason = what + " " + std::to_string(e.from) + " -> " +
                               std::to_string(e.to) + " at step " + std::to_string(e.step);
    results_.Write(Result(bus_.vehicle, e, true, reason));
    std::fprintf(stderr, "quadsmc-plant: %s (detection %.1f ms)\n", reason.c_str(),
                 1e3 * e.detection_s);
  }
  void Poll(sim::Inbox* inbox) override {
    const Tick k = inbox->first();
    const dds::Expectation cmd_expect{bus_.vehicle, k, k + 2};  // lockstep: commands answer step k
    while (commands_.Take(&cmd_buf_, 64) > 0) {
      for (const quadsmc_msg_Command& m : cmd_buf_) {
        if (m.tick < k) continue;  // a late answer to a step already integrated
        Command c;
        const std::string why = dds::ValidateCommand(m, cmd_expect, variants_, &c);
        if (!why.empty()) {
          Reject(why);
          // Held in place of a valid one (see the stepper) when it is the active's.
          if (m.vehicle_id == bus_.vehicle && m.tick <= k + 2) inbox->AddInvalid(m.variant, m.tick, why);
          continue;
        }
        inbox->AddCommand(m.variant, c);
      }
    }
    const dds::Expectation dist_expect{bus_.vehicle, k, k + inbox->horizon() - 1};
    while (disturbances_.Take(&dist_buf_, 64) > 0) {
      for (const quadsmc_msg_Disturbance& m : dist_buf_) {
        if (m.tick < k) continue;
        DisturbanceSample d;
        const std::string why = dds::ValidateDisturbance(m, dist_expect, &d);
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
  double HeartbeatAge(std::int32_t variant) override {
    double age = std::numeric_limits<double>::infinity();
    for (const auto& [key, st] : bus_.Peers()) {
      if (key.first == node::kController && st.variant == variant) age = std::min(age, bus_.AgeOf(key));
    }
    return age;
  }
  // Blocked: keep the heartbeat going and say what for, so that the health tools tell a plant
  // that waits from one that hangs.
  void Waiting(Tick k, bool need_disturbance, double waited_s, std::int64_t misses) override {
    if (waited_s <= 0.1 || heartbeat_.seconds() <= liveness::kHeartbeatS) return;
    heartbeat_.Reset();
    node::StatusReport r(node::kRunning, k,
                         std::string("waiting for ") + (need_disturbance ? "Disturbance(" : "Command(") +
                             std::to_string(k) + ")");
    r.waiting_tick = k;
    r.waiting_role = need_disturbance ? node::kDisturbance : node::kController;
    r.waiting_s = waited_s;
    r.misses = misses;
    r.rate_hz = static_cast<double>(k) / clock_.seconds();
    bus_.PublishStatus(r);
  }
  void Stepped(Tick k, std::int64_t misses) override {
    if ((k + 1) % node::kProgressEvery != 0 && heartbeat_.seconds() <= liveness::kHeartbeatS) return;
    heartbeat_.Reset();
    bus_.set_rejected(rejected_);
    node::StatusReport r(node::kRunning, k + 1);
    r.misses = misses;
    r.rate_hz = static_cast<double>(k + 1) / clock_.seconds();
    bus_.PublishStatus(r);
  }
  // Who holds step k: the missing input's producer, or whoever that producer waits for.
  std::string Culprit(Tick k, const sim::Inbox& inbox) override {
    if (!inbox.HasDisturbance(k)) return "disturbance (no Disturbance(" + std::to_string(k) + "))";
    if (inbox.Answered(k).size() == 0) {
      const quadsmc_msg_Status* c = bus_.PeerOf(node::kController);
      if (c != nullptr && c->waiting_role == node::kGuidance && c->waiting_tick == k) {
        return "guidance (the controller waits for Reference(" + std::to_string(k) + "))";
      }
      return "controller (no Command(" + std::to_string(k) + ") from any controller: no controller left)";
    }
    return "controller (no Command(" + std::to_string(k) + ") from the active variant)";
  }
  std::string Failing(Tick k, const std::string& reason, bool stalled) override {
    bus_.PublishStatus({node::kFailed, k, reason});
    return stalled ? "; seen:" + node::DescribePeers(&bus_) : std::string();
  }

 private:
  void Reject(const std::string& reason) {
    ++rejected_;
    if (rejected_ <= 5) std::fprintf(stderr, "quadsmc-plant: rejected %s\n", reason.c_str());
  }

  node::Bus& bus_;
  const std::vector<std::int32_t>& variants_;
  dds::Writer<quadsmc_msg_PlantState> out_;
  dds::Reader<quadsmc_msg_Command> commands_;
  dds::Reader<quadsmc_msg_Disturbance> disturbances_;
  dds::Reader<quadsmc_msg_SwapRequest> requests_;
  dds::Writer<quadsmc_msg_SwapResult> results_;
  dds::WaitSet ws_;
  std::vector<dds::Handle> fired_;
  std::vector<quadsmc_msg_Command> cmd_buf_;
  std::vector<quadsmc_msg_Disturbance> dist_buf_;
  std::vector<quadsmc_msg_SwapRequest> req_buf_;
  node::Stopwatch clock_;
  node::Stopwatch heartbeat_;
  std::int64_t rejected_{0};
};

}  // namespace

int Run(const app::Scenario& sc, const node::NodeArgs& args, const Hooks& hooks) {
  node::Bus bus(sc, args, node::kPlant);
  const plant::Plant model(sc.plant);
  const app::ControllerLineup lineup = app::LineupOf(sc);
  const auto n_controllers = static_cast<std::uint32_t>(lineup.variants.size());
  DdsTransport transport(&bus, lineup.variants);
  sim::PlantStepper stepper(model, sim::StepperConfigOf(sc, sc.scenario.mode == app::RunMode::kRealtime));
  stepper.set_on_step(hooks.on_step);
  auto fail_start = [&](const std::exception& e) {
    bus.PublishStatus({node::kFailed, -1, e.what()});
    return std::runtime_error(std::string(e.what()) + "; seen:" + node::DescribePeers(&bus));
  };
  bus.PublishStatus({node::kStarting, -1, "waiting for every role"});
  auto all_ready = [&] {
    std::uint32_t controllers = 0;
    bool others = true;
    for (node::Role r : {node::kGuidance, node::kDisturbance, node::kMonitor}) {
      const quadsmc_msg_Status* s = bus.PeerOf(r);
      others = others && s != nullptr && s->state >= node::kReady;
    }
    for (const auto& [key, s] : bus.Peers()) {
      if (key.first == node::kController && s.state >= node::kReady) ++controllers;
    }
    return others && controllers >= n_controllers && transport.Matched(n_controllers);
  };
  try {
    node::WaitUntil(all_ready, sc.dds.discovery_timeout_s, "every role to be ready");
  } catch (const std::exception& e) {
    throw fail_start(e);
  }
  // Ready tells the feeders to start: every reader has matched them (see RunFeeder).
  bus.PublishStatus({node::kReady, -1, "waiting for the first inputs"});
  try {
    node::WaitUntil([&] {
      transport.Poll(stepper.inbox());
      return stepper.inbox()->HasDisturbance(0);
    }, sc.dds.discovery_timeout_s, "Disturbance(0) from the disturbance injector");
  } catch (const std::exception& e) {
    throw fail_start(e);
  }
  transport.StartClock();  // real time starts with the first step
  bus.PublishStatus({node::kRunning, 0});
  stepper.Run(sc.InitialPlantState(), &transport);
  const Tick last = sc.last_tick();
  // The stepping rate: steps 0..last over the wall time from the first step to the last one
  // (what follows, waiting for the monitor's outputs, is not stepping).
  const double stepping_s = transport.Now();
  const double rate = static_cast<double>(last + 1) / stepping_s;
  node::StatusReport finishing(node::kRunning, last, "waiting for the monitor");
  finishing.waiting_role = node::kMonitor;
  finishing.misses = stepper.misses();
  finishing.rate_hz = rate;
  bus.PublishStatus(finishing);
  // The run ends when the monitor has logged the last step (it then writes its outputs).
  node::WaitUntil([&] {
    const quadsmc_msg_Status* m = bus.PeerOf(node::kMonitor);
    return m != nullptr && m->state >= node::kDone;
  }, sc.dds.discovery_timeout_s + 60.0, "the monitor to finish");
  node::StatusReport done(node::kDone, last);
  done.misses = stepper.misses();
  done.rate_hz = rate;
  bus.PublishStatus(done);
  std::fprintf(stderr,
               "quadsmc-plant: %lld steps in %.3f s of stepping (stepping rate %.0f steps/s, first "
               "to last step), %lld misses; %.3f s wall until the monitor was done\n",
               static_cast<long long>(last + 1), stepping_s, rate,
               static_cast<long long>(stepper.misses()), transport.Now());
  return 0;
}

}  // namespace quadsmc::plant_node
