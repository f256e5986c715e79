// quadsmc-controller --variant NAME: one controller variant, run hot on every step.
// PlantState(k) + Reference(k) -> Command(k), Telemetry(k), stamped with the variant id.
// While another variant's command is applied (PlantState.applied_variant), this process is a
// standby: VariantController::StepHot advances its own state freely and offers the command it
// would give if it took over now (bumpless transfer); if the plant applies it, it continues
// from that copy. VariantBank steps its members with the same call, so planned swaps stay
// byte-identical to the in-process run.
#include <vector>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/runtime/node.hpp"
#include "quadsmc/runtime/tick_window.hpp"

int main(int argc, char** argv) {
  using namespace quadsmc;
  return node::Main(argc, argv, node::kController,
                    "quadsmc controller node: one controller variant (AMSMC with SSOSM by default)",
                    [](const app::Scenario& sc, const node::NodeArgs& args) {
    node::Bus bus(sc, args, node::kController);
    const auto kind = controller::VariantFromId(args.variant);
    const controller::VariantController law(*kind, sc.controller, sc.variants.params, sc.vehicle());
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
    // PlantStates waiting for their Reference, in arrival order (a FIFO that keeps its capacity:
    // no allocation per step), and References that came ahead of their PlantState.
    std::vector<quadsmc_msg_PlantState> pending;
    std::size_t head = 0;
    pending.reserve(64);
    node::TickWindow<Reference> references(sc.dds.window + 64);
    controller::HotState hot;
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
          if (r.tick > done && references.Find(r.tick) == nullptr) references.Put(r.tick, r);
        }
      }
      if (head > 0) {  // drop what was taken (shifts, keeps the capacity)
        pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(head));
        head = 0;
      }
      while (states.Take(&state_buf, 256) > 0) {
        for (const quadsmc_msg_PlantState& m : state_buf) pending.push_back(m);
      }
      while (head < pending.size()) {
        const quadsmc_msg_PlantState& m = pending[head];
        const Reference* ref = references.Find(m.tick);
        if (ref == nullptr) break;  // guidance is behind: wait for Reference(k)
        PlantState p;
        if (!dds::Decode(m, &p, &why)) throw std::runtime_error("invalid PlantState: " + why);
        const double t = sc.TimeOf(p.tick);
        // A standby offers the command it would give if it took over now (bumpless transfer);
        // VariantBank steps its members the same way.
        const controller::AmsmcOutput out =
            law.StepHot({p, *ref, t}, dds::AppliedOf(m), true, sc.dt(), &hot);
        // Telemetry first: a command that reaches the plant then always has its telemetry at
        // the monitor, even if this process dies right after (failover keeps the log whole).
        telemetry.Write(dds::Encode(out.surfaces, out.command, bus.vehicle, me, t));
        commands.Write(dds::Encode(out.command, bus.vehicle, me, t));
        bus.set_active(m.active_variant == me);
        done = p.tick;
        references.DropBefore(done + 1);
        if (++head == pending.size()) {  // all taken: start over, keeping the capacity
          pending.clear();
          head = 0;
        }
        waiting.Reset();
      }
      const bool stalled = head < pending.size() && waiting.seconds() > liveness::kStalledHeartbeatS;
      if (heartbeat.seconds() > liveness::kHeartbeatS ||
          (stalled && heartbeat.seconds() > liveness::kStalledHeartbeatS)) {
        heartbeat.Reset();
        if (stalled) {
          node::StatusReport r(node::kRunning, done, "waiting for Reference");
          r.waiting_tick = pending[head].tick;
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
