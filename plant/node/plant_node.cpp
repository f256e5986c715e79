// quadsmc-plant: owns the clock and arbitrates the controllers.
// Lockstep: publish PlantState(k), integrate to k+1 only once Disturbance(k) and the active
// controller's Command(k) arrived; a silent active controller is replaced by the first standby
// (priority order) that delivered Command(k), so no step is lost; a wall-clock watchdog names
// the role that holds the step. Real-time: steps paced to the wall clock; a late input is held
// from its last value and counted as a miss.
#include <limits>
#include <map>
#include <thread>

#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/dds/validate.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/runtime/node.hpp"
#include "quadsmc/plant/arbiter.hpp"
#include "quadsmc/plant/plant.hpp"

namespace {
using namespace quadsmc;

// Lockstep replaces the active controller only when its heartbeat is older than this (killed,
// stopped, hung): liveness::kSilentAfterS, at most half the watchdog, so that a loaded machine
// does not fail over a merely slow controller.
double LockstepHeartbeatStale(const app::Scenario& sc) {
  return std::max(0.6, std::min(liveness::kSilentAfterS, 0.5 * sc.dds.watchdog_s));
}

struct Inputs {
  Inputs(dds::Reader<quadsmc_msg_Command>* commands_in,
         dds::Reader<quadsmc_msg_Disturbance>* disturbances_in, std::int32_t vehicle_in,
         std::vector<std::int32_t> variants_in, Tick window_in)
      : commands(commands_in), disturbances(disturbances_in), vehicle(vehicle_in),
        variants(std::move(variants_in)), window(window_in) {}
  dds::Reader<quadsmc_msg_Command>* commands;
  dds::Reader<quadsmc_msg_Disturbance>* disturbances;
  std::int32_t vehicle;
  std::vector<std::int32_t> variants;  // the running controllers' ids
  Tick window;                          // lookahead of the disturbance injector
  std::vector<quadsmc_msg_Command> cmd_buf;
  std::vector<quadsmc_msg_Disturbance> dist_buf;
  std::map<Tick, std::map<std::int32_t, Command>> cmd;  // step -> variant -> command
  std::map<Tick, std::map<std::int32_t, std::string>> invalid;  // step -> variant -> reason
  std::map<Tick, DisturbanceSample> dist;
  std::map<std::int32_t, Tick> last_command_tick;       // variant -> last valid step delivered
  std::int64_t rejected{0};
  std::string last_rejection;

  void Reject(const std::string& reason) {
    ++rejected;
    if (rejected <= 5) std::fprintf(stderr, "quadsmc-plant: rejected %s\n", reason.c_str());
    last_rejection = reason;
  }

  // Takes what arrived. Every sample is validated (finite, vehicle, step window, sender,
  // ranges); a rejected one is counted and never integrated. Inputs for past steps are dropped.
  void Poll(Tick k) {
    const dds::Expectation cmd_expect{vehicle, k, k + 2};  // lockstep: commands answer step k
    while (commands->Take(&cmd_buf, 64) > 0) {
      for (const quadsmc_msg_Command& m : cmd_buf) {
        if (m.tick < k) continue;  // a late answer to a step already integrated
        Command c;
        const std::string why = dds::ValidateCommand(m, cmd_expect, variants, &c);
        if (!why.empty()) {
          Reject(why);
          // Held in place of a valid one (see the main loop) when it is the active's.
          if (m.vehicle_id == vehicle && m.tick <= k + 2) invalid[m.tick][m.variant] = why;
          continue;
        }
        Tick& last = last_command_tick[m.variant];
        last = std::max(last, c.tick);
        cmd[c.tick][m.variant] = c;
      }
    }
    const dds::Expectation dist_expect{vehicle, k, k + window + 1};
    while (disturbances->Take(&dist_buf, 64) > 0) {
      for (const quadsmc_msg_Disturbance& m : dist_buf) {
        if (m.tick < k) continue;
        DisturbanceSample d;
        const std::string why = dds::ValidateDisturbance(m, dist_expect, &d);
        if (!why.empty()) {
          Reject(why);
          continue;
        }
        dist.emplace(d.tick, d);
      }
    }
  }
  // Variants that answered step k, with a valid or an invalid command.
  std::map<std::int32_t, bool> Have(Tick k) const {
    std::map<std::int32_t, bool> have;
    const auto it = cmd.find(k);
    if (it != cmd.end()) {
      for (const auto& [variant, c] : it->second) have[variant] = true;
    }
    const auto bad = invalid.find(k);
    if (bad != invalid.end()) {
      for (const auto& [variant, why] : bad->second) have[variant] = true;
    }
    return have;
  }
};

// Who holds step k: the missing input's producer, or whoever that producer waits for.
std::string Culprit(node::Bus* bus, const Inputs& in, Tick k) {
  if (in.dist.count(k) == 0) return "disturbance (no Disturbance(" + std::to_string(k) + "))";
  if (in.cmd.count(k) == 0) {
    const quadsmc_msg_Status* c = bus->PeerOf(node::kController);
    if (c != nullptr && c->waiting_role == node::kGuidance && c->waiting_tick == k) {
      return "guidance (the controller waits for Reference(" + std::to_string(k) + "))";
    }
    return "controller (no Command(" + std::to_string(k) + ") from any controller: no controller left)";
  }
  return "controller (no Command(" + std::to_string(k) + ") from the active variant)";
}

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
}  // namespace

int main(int argc, char** argv) {
  return node::Main(argc, argv, node::kPlant, "quadsmc plant node: the quadrotor model (3), RK4",
                    [](const app::Scenario& sc, const node::NodeArgs& args) {
    node::Bus bus(sc, args, node::kPlant);
    const plant::Plant model(sc.plant);
    const app::ControllerLineup lineup = app::LineupOf(sc);
    plant::Arbiter arbiter(app::ArbiterConfigOf(sc));
    const std::uint32_t n_controllers = static_cast<std::uint32_t>(lineup.variants.size());
    dds::Writer<quadsmc_msg_PlantState> out(bus.participant, bus.plant_state_topic(),
                                            node::Bus::DataQos());
    dds::Reader<quadsmc_msg_Command> commands(bus.participant, bus.command_topic(),
                                              node::Bus::DataQos());
    dds::Reader<quadsmc_msg_Disturbance> disturbances(bus.participant, bus.disturbance_topic(),
                                                      node::Bus::DataQos());
    dds::Reader<quadsmc_msg_SwapRequest> requests(bus.participant, bus.swap_request_topic(),
                                                  node::Bus::DataQos());
    dds::Writer<quadsmc_msg_SwapResult> results(bus.participant, bus.swap_result_topic(),
                                                node::Bus::DataQos());
    bus.Watch(commands);
    bus.Watch(disturbances);
    bus.Watch(requests);
    bus.Watch(out);
    bus.Watch(results);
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
      return others && controllers >= n_controllers &&
             dds::MatchedRoleReaders(out) >= n_controllers + 1 &&  // controllers + monitor, no tool
             commands.MatchedCount() >= n_controllers && disturbances.MatchedCount() >= 1;
    };
    try {
      node::WaitUntil(all_ready, sc.dds.discovery_timeout_s, "every role to be ready");
    } catch (const std::exception& e) {
      bus.PublishStatus({node::kFailed, -1, e.what()});
      throw std::runtime_error(std::string(e.what()) + "; seen:" + node::DescribePeers(&bus));
    }

    // Ready tells the feeders to start: every reader has matched them (see RunFeeder).
    bus.PublishStatus({node::kReady, -1, "waiting for the first inputs"});
    Inputs in(&commands, &disturbances, bus.vehicle, lineup.variants, sc.dds.window);
    std::int32_t invalid_in_a_row = 0;
    dds::WaitSet ws;
    ws.AttachReadCondition(commands);
    ws.AttachReadCondition(disturbances);
    ws.AttachShutdown();
    std::vector<dds::Handle> fired;
    std::vector<quadsmc_msg_SwapRequest> req_buf;
    const bool realtime = sc.scenario.mode == app::RunMode::kRealtime;
    const double stale_s = LockstepHeartbeatStale(sc);
    const double wall_per_step = sc.dt() / sc.scenario.speed_factor;
    const Tick last = sc.last_tick();
    PlantState ps = sc.InitialPlantState();
    Command applied;
    std::int32_t applied_variant = -1;
    DisturbanceSample held_dist;
    std::int64_t misses = 0;
    node::Stopwatch run_clock;
    node::Stopwatch heartbeat;
    double active_last_seen = 0;  // real time: wall time the active last delivered in time
    auto announce = [&](const plant::SwapEvent& e, const char* what) {
      const std::string reason = std::string(what) + " " + std::to_string(e.from) + " -> " +
                                 std::to_string(e.to) + " at step " + std::to_string(e.step);
      results.Write(Result(bus.vehicle, e, true, reason));
      std::fprintf(stderr, "quadsmc-plant: %s (detection %.1f ms)\n", reason.c_str(),
                   1e3 * e.detection_s);
    };
    try {
      node::WaitUntil([&] {
        in.Poll(0);
        return in.dist.count(0) != 0;
      }, sc.dds.discovery_timeout_s, "Disturbance(0) from the disturbance injector");
    } catch (const std::exception& e) {
      bus.PublishStatus({node::kFailed, -1, e.what()});
      throw std::runtime_error(std::string(e.what()) + "; seen:" + node::DescribePeers(&bus));
    }
    run_clock.Reset();  // real time starts with the first step
    bus.PublishStatus({node::kRunning, 0});
    for (Tick k = 0; k <= last; ++k) {
      if (realtime) {  // publish step k at its wall time
        const double due = static_cast<double>(k) * wall_per_step;
        while (run_clock.seconds() < due) {
          std::this_thread::sleep_for(std::chrono::microseconds(50));
        }
      }
      if (const auto e = arbiter.BeginStep(k)) announce(*e, "swap");
      quadsmc_msg_PlantState msg = dds::Encode(ps, bus.vehicle, sc.TimeOf(k));
      msg.active_variant = arbiter.active();
      msg.applied_variant = applied_variant;
      msg.applied_yaw_rate = applied.yaw_rate;
      msg.applied_forward_accel = applied.forward_accel;
      msg.applied_tau1 = applied.tau1;
      msg.applied_tau3 = applied.tau3;
      msg.applied_tau4 = applied.tau4;
      out.Write(msg);
      if (k == last) break;
      while (requests.Take(&req_buf, 16) > 0) {
        for (const quadsmc_msg_SwapRequest& r : req_buf) {
          std::string refusal;
          const Tick eff = arbiter.Request(r.request_id, r.variant, r.at_step, k,
                                           in.last_command_tick, &refusal);
          if (eff < 0) {
            plant::SwapEvent e;
            e.request_id = r.request_id;
            e.from = arbiter.active();
            e.to = r.variant;
            results.Write(Result(bus.vehicle, e, false, refusal));
          }
        }
      }
      node::Stopwatch waited;
      std::optional<std::int32_t> chosen;
      std::optional<plant::SwapEvent> failover;
      in.Poll(k);
      while (true) {
        const bool have_dist = in.dist.count(k) != 0;
        // Real time: lateness is the failure, so the active is replaced once it has missed its
        // deadlines for failover_timeout_s. Lockstep: waiting costs nothing but wall time, so
        // only a controller whose heartbeat also stopped (killed, hung) is replaced; a slow one
        // keeps the run deterministic.
        double silent = 0;
        if (realtime) {
          silent = run_clock.seconds() - active_last_seen;
        } else if (waited.seconds() >= sc.dds.failover_timeout_s) {
          double age = std::numeric_limits<double>::infinity();
          for (const auto& [key, st] : bus.Peers()) {
            if (key.first == node::kController && st.variant == arbiter.active()) {
              age = std::min(age, bus.AgeOf(key));
            }
          }
          if (age > stale_s) silent = waited.seconds();
        }
        chosen = arbiter.Choose(k, in.Have(k), silent, &failover);
        if (chosen && have_dist) break;
        if (dds::ShutdownRequested()) throw std::runtime_error("interrupted at step " + std::to_string(k));
        if (realtime) {
          if (run_clock.seconds() >= static_cast<double>(k + 1) * wall_per_step) break;
          ws.Wait(std::chrono::microseconds(100), &fired);
        } else {
          if (waited.seconds() > sc.dds.watchdog_s) {
            const std::string who = Culprit(&bus, in, k);
            const std::string msg_text = "lockstep stalled at step " + std::to_string(k) +
                                         " (t = " + quadsmc::Num(sc.TimeOf(k)) +
                                         " s): held up by " + who + " for " +
                                         quadsmc::Num(sc.dds.watchdog_s) + " s";
            bus.PublishStatus({node::kFailed, k, msg_text});
            throw std::runtime_error(msg_text + "; seen:" + node::DescribePeers(&bus));
          }
          // Blocked: keep the heartbeat going and say what for, so the health tools tell a plant
          // that waits from one that hangs.
          if (waited.seconds() > 0.1 && heartbeat.seconds() > liveness::kHeartbeatS) {
            heartbeat.Reset();
            const bool need_dist = !have_dist;
            node::StatusReport r(node::kRunning, k,
                                 std::string("waiting for ") +
                                     (need_dist ? "Disturbance(" : "Command(") +
                                     std::to_string(k) + ")");
            r.waiting_tick = k;
            r.waiting_role = need_dist ? node::kDisturbance : node::kController;
            r.waiting_s = waited.seconds();
            r.misses = misses;
            r.rate_hz = static_cast<double>(k) / run_clock.seconds();
            bus.PublishStatus(r);
          }
          ws.Wait(std::chrono::milliseconds(10), &fired);
        }
        in.Poll(k);
      }
      if (failover) announce(*failover, "failover");
      const auto cmd_k = in.cmd.find(k);
      if (chosen && (cmd_k == in.cmd.end() || cmd_k->second.count(*chosen) == 0)) {
        // The chosen variant's Command(k) was invalid: hold the last valid command, at most
        // invalid_hold_steps in a row, then stop naming the sender.
        const std::string why = in.invalid[k][*chosen];
        if (++invalid_in_a_row > sc.dds.invalid_hold_steps) {
          const auto kind = controller::VariantFromId(*chosen);
          const std::string msg_text =
              "controller " + std::string(kind ? controller::VariantName(*kind) : "?") + " sent " +
              std::to_string(invalid_in_a_row) + " invalid commands in a row (held the last valid "
              "one " + std::to_string(sc.dds.invalid_hold_steps) + " steps); last: " + why;
          bus.PublishStatus({node::kFailed, k, msg_text});
          throw std::runtime_error(msg_text);
        }
        applied_variant = -1;
      } else if (chosen) {
        invalid_in_a_row = 0;
        applied = cmd_k->second[*chosen];
        applied_variant = *chosen;
        if (*chosen == arbiter.active()) active_last_seen = run_clock.seconds();
      } else {
        ++misses;  // real time: hold the last applied command; no variant's Command(k) applied
        applied_variant = -1;
      }
      const auto d = in.dist.find(k);
      if (d != in.dist.end()) held_dist = d->second; else ++misses;
      in.cmd.erase(in.cmd.begin(), in.cmd.upper_bound(k));
      in.invalid.erase(in.invalid.begin(), in.invalid.upper_bound(k));
      in.dist.erase(in.dist.begin(), in.dist.upper_bound(k));
      model.Step({applied, held_dist}, sc.dt(), &ps);
      if ((k + 1) % node::kProgressEvery == 0 || heartbeat.seconds() > liveness::kHeartbeatS) {
        heartbeat.Reset();
        bus.set_rejected(in.rejected);
        node::StatusReport r(node::kRunning, k + 1);
        r.misses = misses;
        r.rate_hz = static_cast<double>(k + 1) / run_clock.seconds();
        bus.PublishStatus(r);
      }
    }
    // The stepping rate: steps 0..last over the wall time from the first step to the last one
    // (what follows, waiting for the monitor's outputs, is not stepping).
    const double stepping_s = run_clock.seconds();
    const double rate = static_cast<double>(last + 1) / stepping_s;
    node::StatusReport finishing(node::kRunning, last, "waiting for the monitor");
    finishing.waiting_role = node::kMonitor;
    finishing.misses = misses;
    finishing.rate_hz = rate;
    bus.PublishStatus(finishing);
    // The run ends when the monitor has logged the last step (it then writes its outputs).
    node::WaitUntil([&] {
      const quadsmc_msg_Status* m = bus.PeerOf(node::kMonitor);
      return m != nullptr && m->state >= node::kDone;
    }, sc.dds.discovery_timeout_s + 60.0, "the monitor to finish");
    node::StatusReport done(node::kDone, last);
    done.misses = misses;
    done.rate_hz = rate;
    bus.PublishStatus(done);
    std::fprintf(stderr,
                 "quadsmc-plant: %lld steps in %.3f s of stepping (stepping rate %.0f steps/s, first "
                 "to last step), %lld misses; %.3f s wall until the monitor was done\n",
                 static_cast<long long>(last + 1), stepping_s, rate, static_cast<long long>(misses),
                 run_clock.seconds());
    return 0;
  });
}
