// quadsmc-controller --variant NAME: one controller variant, run hot on every step.
// PlantState(k) + Reference(k) -> Command(k), Telemetry(k), stamped with the variant id.
// While another variant's command is applied (PlantState.applied_variant), this process is a
// standby: it advances its own state freely (like a member of the in-process VariantBank) and
// publishes the command it would give if it took over now, computed on a copy aligned to the
// applied command (bumpless transfer). If the plant applies it, it continues from that copy —
// exactly what the in-process run does at a swap, so planned swaps stay byte-identical.
#include <deque>
#include <map>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/runtime/node.hpp"

int main(int argc, char** argv) {
  using namespace quadsmc;
  return node::Main(argc, argv, node::kController,
                    "quadsmc controller node: one controller variant (AMSMC with SSOSM by default)",
                    [](const app::Scenario& sc, const node::NodeArgs& args) {
    node::Bus bus(sc, args, node::kController);
    const auto kind = controller::VariantFromId(args.variant);
    const controller::VariantController law(*kind, sc.controller, sc.variants.params, sc.vehicle());
    const bool bumpless = sc.variants.params.bumpless.enabled;
    const std::int32_t me = args.variant;
    dds::Reader<quadsmc_msg_PlantState> states(bus.participant, bus.plant_state_topic(),
                                               node::Bus::DataQos());
    dds::Reader<quadsmc_msg_Reference> refs(bus.participant, bus.reference_topic(),
                                            node::Bus::DataQos());
    dds::Writer<quadsmc_msg_Command> commands(bus.participant, bus.command_topic(),
                                              node::Bus::DataQos());
    dds::Writer<quadsmc_msg_Telemetry> telemetry(bus.participant, bus.telemetry_topic(),
                                                 node::Bus::DataQos());
    bus.Watch(states);
    bus.Watch(refs);
    bus.Watch(commands);
    bus.Watch(telemetry);
    bus.PublishStatus({node::kStarting, -1, "waiting for discovery"});
    node::WaitUntil([&] {
      // Writers count role readers only (not a monitoring tool's, dds/builtin.hpp).
      return dds::MatchedRoleReaders(commands) >= 1 && dds::MatchedRoleReaders(telemetry) >= 1 &&
             states.MatchedCount() >= 1 && refs.MatchedCount() >= 1;
    }, sc.dds.discovery_timeout_s, "the plant, guidance and monitor endpoints");
    bus.PublishStatus({node::kReady, -1});

    dds::WaitSet ws;
    ws.AttachReadCondition(states);
    ws.AttachReadCondition(refs);
    ws.AttachShutdown();
    std::vector<dds::Handle> fired;
    std::vector<quadsmc_msg_PlantState> state_buf;
    std::vector<quadsmc_msg_Reference> ref_buf;
    std::deque<quadsmc_msg_PlantState> pending;
    std::map<Tick, Reference> references;
    controller::VariantState free_state;    // this variant's own trajectory
    controller::VariantState aligned_state; // after the aligned step k (adopted if applied)
    bool initialised = false;
    bool published_aligned = false;         // the last command published came from the copy
    Tick done = -1;
    node::Stopwatch heartbeat;
    node::Stopwatch waiting;
    std::string why;
    while (!dds::ShutdownRequested()) {
      ws.Wait(std::chrono::milliseconds(50), &fired);
      while (refs.Take(&ref_buf, 256) > 0) {
        for (const quadsmc_msg_Reference& m : ref_buf) {
          Reference r;
          if (!dds::Decode(m, &r, &why)) throw std::runtime_error("invalid Reference: " + why);
          if (r.tick > done) references.emplace(r.tick, r);
        }
      }
      while (states.Take(&state_buf, 256) > 0) {
        for (const quadsmc_msg_PlantState& m : state_buf) pending.push_back(m);
      }
      while (!pending.empty()) {
        const quadsmc_msg_PlantState& m = pending.front();
        const auto ref = references.find(m.tick);
        if (ref == references.end()) break;  // guidance is behind: wait for Reference(k)
        PlantState p;
        if (!dds::Decode(m, &p, &why)) throw std::runtime_error("invalid PlantState: " + why);
        const double t = sc.TimeOf(p.tick);
        const controller::AmsmcInput in{p, ref->second, t};
        if (!initialised) {
          free_state = law.MakeInitialState(in);
          initialised = true;
        }
        // The plant applied our aligned command at k-1: that copy is now our trajectory.
        if (published_aligned && m.applied_variant == me) free_state = aligned_state;
        controller::AmsmcOutput out;
        const bool standby = m.applied_variant >= 0 && m.applied_variant != me;
        if (standby && bumpless) {
          Command applied;
          applied.tick = p.tick - 1;
          applied.yaw_rate = m.applied_yaw_rate;
          applied.forward_accel = m.applied_forward_accel;
          applied.tau1 = m.applied_tau1;
          applied.tau3 = m.applied_tau3;
          applied.tau4 = m.applied_tau4;
          aligned_state = free_state;
          out = law.StepTakingOver(in, applied, sc.dt(), &aligned_state);
          (void)law.Step(in, sc.dt(), &free_state);
          published_aligned = true;
        } else {
          out = law.Step(in, sc.dt(), &free_state);
          published_aligned = false;
        }
        // Telemetry first: a command that reaches the plant then always has its telemetry at
        // the monitor, even if this process dies right after (failover keeps the log whole).
        telemetry.Write(dds::Encode(out.surfaces, out.command, bus.vehicle, me, t));
        commands.Write(dds::Encode(out.command, bus.vehicle, me, t));
        bus.set_active(m.active_variant == me);
        done = p.tick;
        references.erase(references.begin(), std::next(ref));
        pending.pop_front();
        waiting.Reset();
      }
      const bool stalled = !pending.empty() && waiting.seconds() > liveness::kStalledHeartbeatS;
      if (heartbeat.seconds() > liveness::kHeartbeatS ||
          (stalled && heartbeat.seconds() > liveness::kStalledHeartbeatS)) {
        heartbeat.Reset();
        if (stalled) {
          node::StatusReport r(node::kRunning, done, "waiting for Reference");
          r.waiting_tick = pending.front().tick;
          r.waiting_role = node::kGuidance;
          bus.PublishStatus(r);
        } else {
          bus.PublishStatus({node::kRunning, done});
        }
        const quadsmc_msg_Status* plant = bus.PeerOf(node::kPlant);
        if (plant != nullptr && plant->state >= node::kDone) break;
      }
    }
    bus.PublishStatus({node::kDone, done});
    return 0;
  });
}
