// quadsmc-plant of a fleet (docs/fleet.md): one process steps every vehicle, each with the
// stepper `quadsmc sim` runs for it (sim::PlantStepper, one phase at a time), so each vehicle's
// decisions are those of its one-vehicle run. A step: every vehicle's PlantState(k) out in
// chunks; then the chunks of Command(k) (from every controller shard) and Disturbance are taken,
// each item validated and handed to its vehicle's inbox, until every vehicle has integrated k.
#include "fleet_plant.hpp"

#include "plant_run.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <thread>

#include "quadsmc/liveness.hpp"
#include "quadsmc/msg/validate.hpp"
#include "quadsmc/plant/plant.hpp"
#include "quadsmc/runtime/fleet.hpp"
#include "quadsmc/sim/fleet.hpp"
#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/sim/stepper.hpp"

namespace quadsmc::plant_node {
namespace {

/// What the vehicles share: the bus, the clock, the chunk writer of PlantState.
struct Shared {
  runtime::Bus* bus;
  dds::Writer<quadsmc_msg_SwapResult>* swap_results;
  runtime::Stopwatch clock;
  runtime::Stopwatch heartbeat;
  runtime::ChunkWriter<quadsmc_msg_FleetPlantState, quadsmc_msg_PlantState>* out;
  std::int64_t rejected{0};
  void Reject(std::int32_t vehicle, const std::string& why) {
    if (++rejected <= 5) std::fprintf(stderr, "quadsmc-plant: vehicle %d: rejected %s\n", vehicle, why.c_str());
  }
};

/// One vehicle's transport: PlantState into the step's chunks; its validated inputs, handed over
/// by the fleet loop, into its inbox.
class VehicleLink final : public sim::PlantTransport {
 public:
  VehicleLink(Shared* shared, const config::Scenario& sc, std::int32_t id, std::int32_t shard,
              std::vector<std::int32_t> lineup)
      : shared_(*shared), sc_(sc), id_(id), shard_(shard), lineup_(std::move(lineup)),
        variants_(sim::LineupOf(sc).known()) {}
  double Now() override { return shared_.clock.seconds(); }
  void SleepUntil(double t_s) override { std::this_thread::sleep_until(shared_.clock.At(t_s)); }
  void Publish(Tick k, const PlantState& ps, std::int32_t active, const AppliedCommand& applied_prev) override {
    quadsmc_msg_PlantState m = msg::Encode(ps, id_, sc_.TimeOf(k));
    m.active_variant = active;
    msg::SetApplied(applied_prev, &m);
    m.param_epoch = 0;
    shared_.out->Add(m);
  }
  /// A `quadsmc swap VARIANT --vehicle ID` for this vehicle, handed over by the fleet loop.
  void Request(const quadsmc_msg_SwapRequest& r) { requests_.push_back({r.request_id, r.variant, r.at_step}); }
  void TakeSwapRequests(std::vector<sim::SwapRequestIn>* out) override {
    out->insert(out->end(), requests_.begin(), requests_.end());
    requests_.clear();
  }
  void Announce(const plant::SwapEvent& e, bool ok, const std::string& what) override {
    if (!ok) {  // `what` is the refusal
      shared_.swap_results->Write(SwapResultOf(id_, e, false, what));
      std::fprintf(stderr, "quadsmc-plant: vehicle %d (shard %d): swap refused: %s\n", id_, shard_, what.c_str());
      return;
    }
    const std::string change = config::VariantNameOfId(e.from, sc_) + " -> " + config::VariantNameOfId(e.to, sc_) +
                               " at step " + std::to_string(e.step);
    shared_.swap_results->Write(SwapResultOf(id_, e, true, what + " " + change));
    std::fprintf(stderr, "quadsmc-plant: vehicle %d (shard %d): %s done %s (detection %.1f ms)\n", id_, shard_,
                 what.c_str(), change.c_str(), 1e3 * e.detection_s);
  }
  /// An item of a Command chunk for this vehicle.
  void Command(Tick k, const quadsmc_msg_Command& m, sim::Inbox* inbox) {
    if (m.tick < k) {
      if (std::isfinite(m.forward_accel)) inbox->NoteLate(m.variant, m.tick);
      return;
    }
    quadsmc::Command c;
    const std::string why = msg::ValidateCommand(m, {id_, k, k + 2}, variants_, &c);
    if (!why.empty()) {
      shared_.Reject(id_, why);
      if (m.tick <= k + 2) inbox->AddInvalid(m.variant, m.tick, why);
      return;
    }
    inbox->AddCommand(m.variant, c);
  }
  void Disturbance(Tick k, const quadsmc_msg_Disturbance& m, sim::Inbox* inbox) {
    if (m.tick < k) return;
    DisturbanceSample d;
    const std::string why = msg::ValidateDisturbance(m, {id_, k, k + inbox->horizon() - 1}, &d);
    if (!why.empty()) {
      shared_.Reject(id_, why);
      return;
    }
    inbox->AddDisturbance(d);
  }
  void Poll(sim::Inbox* /*inbox*/) override {}  // the fleet loop hands the inputs over
  void Wait(Tick /*k*/, double /*max_s*/) override {}
  /// The age of the Status of the process that serves `variant` for this vehicle: the controller
  /// of this vehicle's shard at the variant's place in its lineup (the fleet loop refreshes the
  /// Status cache while a step waits).
  double HeartbeatAge(std::int32_t variant) override {
    const auto place = std::find(lineup_.begin(), lineup_.end(), variant);
    const auto lineup = static_cast<std::int32_t>(place - lineup_.begin());
    double age = std::numeric_limits<double>::infinity();
    for (const auto& [key, st] : shared_.bus->cached_peers()) {
      if (key.first == runtime::kController && st.shard == shard_ && st.lineup == lineup &&
          !shared_.bus->Gone(key)) {
        age = std::min(age, shared_.bus->AgeOf(key));
      }
    }
    return age;
  }
  void Waiting(Tick k, bool need_disturbance, double waited_s, std::int64_t misses) override {
    if (waited_s <= 0.1 || shared_.heartbeat.seconds() <= liveness::kHeartbeatS) return;
    shared_.heartbeat.Reset();
    runtime::StatusReport r(runtime::kRunning, k,
                            "waiting for vehicle " + std::to_string(id_) + "'s " +
                                (need_disturbance ? "Disturbance(" : "Command(") + std::to_string(k) + ")");
    r.waiting_tick = k;
    r.waiting_role = need_disturbance ? runtime::kDisturbance : runtime::kController;
    r.waiting_s = waited_s;
    r.misses = misses;
    shared_.bus->PublishStatus(r);
  }
  void Stepped(Tick /*k*/, std::int64_t /*misses*/) override {}
  std::string Culprit(Tick k, const sim::Inbox& inbox) override {
    const std::string v = "vehicle " + std::to_string(id_) + ": ";
    if (!inbox.HasDisturbance(k)) return v + "disturbance (no Disturbance(" + std::to_string(k) + "))";
    return v + "controller (no Command(" + std::to_string(k) + ") of its shard)";
  }
  /// A stall stops the run (the whole fleet waits); a vehicle whose controller keeps sending
  /// invalid commands is retired instead (retiring() says why), and the others fly on.
  std::string Failing(Tick k, const std::string& reason, bool stalled) override {
    if (!stalled) {
      retiring_ = reason;
      return "";
    }
    shared_.bus->PublishStatus({runtime::kFailed, k, reason});
    return "; seen:" + runtime::DescribePeers(shared_.bus);
  }
  [[nodiscard]] const std::string& retiring() const { return retiring_; }
  [[nodiscard]] std::int32_t id() const { return id_; }

 private:
  Shared& shared_;
  const config::Scenario& sc_;
  std::int32_t id_;
  std::int32_t shard_;
  std::vector<std::int32_t> lineup_;
  std::vector<std::int32_t> variants_;
  std::vector<sim::SwapRequestIn> requests_;
  std::string retiring_;
};

struct Vehicle {
  Vehicle(Shared* shared, const config::Scenario& sc, std::int32_t id, std::int32_t shard,
          std::vector<std::int32_t> lineup)
      : model(sc.plant), stepper(model, sim::StepperConfigOf(sc, sc.scenario.mode == config::RunMode::kRealtime)),
        link(shared, sc, id, shard, std::move(lineup)) {}
  plant::Plant model;
  sim::PlantStepper stepper;
  VehicleLink link;
  bool retired{false};
};

}  // namespace

int RunFleet(const config::Scenario& base, const runtime::NodeArgs& args) {
  const sim::DistributedFleet fleet = sim::LoadDistributedFleet(base, args.sets, args.shards);
  runtime::Bus bus(base, args, runtime::kPlant);
  bus.set_fleet(static_cast<std::int32_t>(fleet.vehicles.size()));
  dds::Writer<quadsmc_msg_FleetPlantState> writer(bus.participant, bus.fleet_state_topic(), runtime::Bus::DataQos());
  dds::Reader<quadsmc_msg_FleetCommand> commands(bus.participant, bus.fleet_command_topic(), runtime::Bus::DataQos());
  dds::Reader<quadsmc_msg_FleetDisturbance> disturbances(bus.participant, bus.fleet_disturbance_topic(),
                                                         runtime::Bus::DataQos());
  // Swaps per vehicle (`quadsmc swap VARIANT --vehicle ID`); results transient-local, as the
  // one-vehicle plant's.
  dds::Reader<quadsmc_msg_SwapRequest> swap_requests(bus.participant, bus.swap_request_topic(), runtime::Bus::DataQos());
  dds::Writer<quadsmc_msg_SwapResult> swap_results(bus.participant, bus.swap_result_topic(),
                                                   runtime::Bus::DataQos().TransientLocal(1));
  bus.Watch(writer);
  bus.Watch(commands);
  bus.Watch(disturbances);
  bus.Watch(swap_requests);
  runtime::ChunkWriter<quadsmc_msg_FleetPlantState, quadsmc_msg_PlantState> out(&writer, 0);
  Shared shared{&bus, &swap_results, {}, {}, &out};
  std::vector<quadsmc_msg_SwapRequest> swap_buf;
  std::deque<Vehicle> vehicles;  // stable addresses (the links point at the shared state)
  for (std::size_t i = 0; i < fleet.vehicles.size(); ++i) {
    std::int32_t shard = 0;
    while (sim::ShardRange(fleet.vehicles.size(), shard, args.shards).second <= i) ++shard;
    vehicles.emplace_back(&shared, fleet.vehicles[i].scenario, fleet.vehicles[i].plan.id, shard, fleet.lineups[i]);
  }
  // One controller process per shard and place in the lineup (the initial variants, each standby).
  const auto shards = static_cast<std::uint32_t>(args.shards * static_cast<std::int32_t>(fleet.lineups.front().size()));
  const bool realtime = base.scenario.mode == config::RunMode::kRealtime;
  dds::WaitSet ws;
  ws.AttachReadCondition(commands);
  ws.AttachReadCondition(disturbances);
  ws.AttachShutdown();
  std::vector<dds::Handle> fired;
  std::vector<quadsmc_msg_FleetCommand> cmd_buf;
  std::vector<quadsmc_msg_FleetDisturbance> dist_buf;
  std::vector<dds::SampleMeta> meta;
  meta.reserve(64);
  Tick k = 0;
  // Hands every item that arrived to its vehicle.
  auto drain = [&] {
    runtime::TakeItems(&commands, &cmd_buf, &meta, &shared.rejected, [&](const quadsmc_msg_Command& m) {
      const std::int64_t i = fleet.IndexOf(m.vehicle_id);
      if (i < 0) return shared.Reject(m.vehicle_id, "Command for a vehicle outside the fleet");
      Vehicle& v = vehicles[static_cast<std::size_t>(i)];
      v.link.Command(k, m, v.stepper.inbox());
    });
    runtime::TakeItems(&disturbances, &dist_buf, &meta, &shared.rejected, [&](const quadsmc_msg_Disturbance& m) {
      const std::int64_t i = fleet.IndexOf(m.vehicle_id);
      if (i < 0) return shared.Reject(m.vehicle_id, "Disturbance for a vehicle outside the fleet");
      Vehicle& v = vehicles[static_cast<std::size_t>(i)];
      v.link.Disturbance(k, m, v.stepper.inbox());
    });
  };
  bus.PublishStatus({runtime::kStarting, -1, "waiting for every role"});
  auto all_ready = [&] {
    return runtime::RolesReady(&bus, shards) && bus.ReadersMatched(writer, shards + 1) &&
           commands.MatchedCount() >= shards && disturbances.MatchedCount() >= 1;
  };
  runtime::WaitUntil(all_ready, base.dds.discovery_timeout_s, "every role of the fleet to be ready");
  bus.PublishStatus({runtime::kReady, -1, "waiting for the first inputs"});
  const Tick first_window = realtime ? std::min<Tick>(base.last_tick(), static_cast<Tick>(base.dds.window) - 1) : 0;
  runtime::WaitUntil([&] {
    drain();
    for (Vehicle& v : vehicles) {
      if (!v.stepper.inbox()->HasDisturbance(first_window)) return false;
    }
    return true;
  }, base.dds.discovery_timeout_s, "the first Disturbances of every vehicle");
  shared.clock.Reset();
  bus.PublishStatus({runtime::kRunning, 0});
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    vehicles[i].stepper.Start(fleet.vehicles[i].scenario.InitialPlantState(), &vehicles[i].link);
  }
  const Tick last = base.last_tick();
  std::vector<Vehicle*> waiting;
  waiting.reserve(vehicles.size());
  std::vector<std::pair<std::int32_t, Tick>> retired;  // (vehicle id, step): announced in the next chunks
  std::size_t announced = 0;
  for (k = 0;; ++k) {
    // Swap requests go to their vehicle's stepper (it takes them after PlantState(k) is out).
    while (swap_requests.Take(&swap_buf, 16) > 0) {
      for (const quadsmc_msg_SwapRequest& r : swap_buf) {
        const std::int64_t i = fleet.IndexOf(r.vehicle_id);
        if (i >= 0) {
          vehicles[static_cast<std::size_t>(i)].link.Request(r);
          continue;
        }
        plant::SwapEvent e;
        e.request_id = r.request_id;
        e.to = r.variant;
        swap_results.Write(SwapResultOf(r.vehicle_id, e, false,
                                        "vehicle " + std::to_string(r.vehicle_id) + " is not in the fleet (ids " +
                                            std::to_string(fleet.vehicles.front().plan.id) + ".." +
                                            std::to_string(fleet.vehicles.back().plan.id) + ")"));
      }
    }
    out.Begin(k);
    // A vehicle retired at step r is announced once, in PlantState chunks of the next step: an
    // item of that vehicle for step r with active_variant kRetiredVariant (the controllers and
    // the monitor stop waiting for it).
    for (; announced < retired.size(); ++announced) {
      quadsmc_msg_PlantState m{};
      m.vehicle_id = retired[announced].first;
      m.tick = retired[announced].second;
      m.active_variant = msg::kRetiredVariant;
      m.applied_variant = -1;
      out.Add(m);
    }
    bool more = true;
    for (Vehicle& v : vehicles) {
      if (!v.retired) more = v.stepper.Begin() && more;
    }
    out.End();
    if (!more) break;
    waiting.clear();
    for (Vehicle& v : vehicles) {
      if (!v.retired) waiting.push_back(&v);
    }
    if (waiting.empty()) {  // every vehicle retired (announced in the chunks just written)
      std::fprintf(stderr, "quadsmc-plant: every vehicle of the fleet was retired; the run ends at step %lld\n",
                   static_cast<long long>(k));
      break;
    }
    runtime::Stopwatch waited;
    while (!waiting.empty()) {
      drain();
      // A step that waits: the Status cache is refreshed, so that a silent controller's age
      // (HeartbeatAge, failover) is that of its last Status and the live ones' are fresh.
      if (waited.seconds() > 0.05) bus.Peers();
      std::size_t kept = 0;
      for (Vehicle* v : waiting) {
        try {
          if (!v->stepper.TryIntegrate()) waiting[kept++] = v;
        } catch (const std::runtime_error& e) {
          if (v->link.retiring().empty()) throw;  // a stall or an interrupt: the run stops
          v->retired = true;
          retired.push_back({v->link.id(), k});
          std::fprintf(stderr, "quadsmc-plant: vehicle %d retired at step %lld (the others fly on): %s\n",
                       v->link.id(), static_cast<long long>(k), e.what());
        }
      }
      waiting.resize(kept);
      if (waiting.empty()) break;
      if (dds::ShutdownRequested()) throw std::runtime_error("interrupted at step " + std::to_string(k));
      ws.Wait(std::chrono::microseconds(realtime ? 100 : 10000), &fired);
    }
    if ((k + 1) % runtime::kProgressEvery == 0 || shared.heartbeat.seconds() > liveness::kHeartbeatS) {
      shared.heartbeat.Reset();
      std::int64_t misses = 0;
      for (const Vehicle& v : vehicles) misses += v.stepper.misses();
      bus.set_rejected(shared.rejected);
      runtime::StatusReport r(runtime::kRunning, k + 1);
      r.misses = misses;
      r.rate_hz = static_cast<double>(k + 1) / shared.clock.seconds();
      bus.PublishStatus(r);
    }
  }
  const double stepping_s = shared.clock.seconds();
  const double rate = static_cast<double>(last + 1) / stepping_s;
  std::int64_t misses = 0;
  for (const Vehicle& v : vehicles) misses += v.stepper.misses();
  runtime::StatusReport finishing(runtime::kRunning, last, "waiting for the monitor");
  finishing.waiting_role = runtime::kMonitor;
  finishing.misses = misses;
  finishing.rate_hz = rate;
  bus.PublishStatus(finishing);
  runtime::WaitUntil([&] {
    const quadsmc_msg_Status* m = bus.PeerOf(runtime::kMonitor);
    return m != nullptr && m->state >= runtime::kDone;
  }, base.dds.discovery_timeout_s + 60.0, "the monitor to finish");
  runtime::StatusReport done(runtime::kDone, last);
  done.misses = misses;
  done.rate_hz = rate;
  bus.set_rejected(shared.rejected);
  bus.PublishStatus(done);
  const double vehicle_steps = static_cast<double>(last + 1) * static_cast<double>(vehicles.size());
  std::fprintf(stderr,
               "quadsmc-plant: fleet of %zu vehicles, %d controller shards: %lld steps in %.3f s of stepping "
               "(%.0f steps/s, %.2f us per step, %.3f us per vehicle-step), %lld misses, %lld rejected, %zu retired\n",
               vehicles.size(), args.shards, static_cast<long long>(last + 1), stepping_s, rate,
               1e6 * stepping_s / static_cast<double>(last + 1), 1e6 * stepping_s / vehicle_steps,
               static_cast<long long>(misses), static_cast<long long>(shared.rejected), retired.size());
  return 0;
}

}  // namespace quadsmc::plant_node
