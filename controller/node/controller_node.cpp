// quadsmc-controller --variant NAME: one controller variant, run hot on every step.
// PlantState(k) + Reference(k) -> Command(k), Telemetry(k), stamped with the variant id.
// While another variant's command is applied (PlantState.applied_variant), this process is a
// standby: VariantController::StepHot advances its own state freely and offers the command it
// would give if it took over now (bumpless transfer); if the plant applies it, it continues
// from that copy. VariantBank steps its members with the same call, so planned swaps stay
// byte-identical to the in-process run.
#include <pthread.h>
#include <sched.h>

#include <cstdio>
#include <cstdlib>
#include <future>
#include <memory>
#include <vector>

#include "fleet_controller.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/liveness.hpp"
#include "quadsmc/runtime/node.hpp"
#include "quadsmc/runtime/pins.hpp"
#include "quadsmc/runtime/tick_window.hpp"
#include "quadsmc/sim/runner.hpp"
#include "quadsmc/sim/uncertainty.hpp"

namespace {
/// The Status detail of a restarted controller that withholds its commands (the plant's
/// failover does not wait for it; quadsmc/runtime/node.hpp kRejoiningDetail).
const char* const kRejoining = quadsmc::runtime::kRejoiningDetail;
}  // namespace

int main(int argc, char** argv) {
  using namespace quadsmc;
  return runtime::Main(argc, argv, runtime::kController,
                    "quadsmc controller node: one controller variant (AMSMC with SSOSM by default)",
                    [](const config::Scenario& sc, const runtime::NodeArgs& args) {
    if (sc.fleet.count > 1) return controller_node::RunFleet(sc, args);
    runtime::Bus bus(sc, args, runtime::kController);
    const auto kind = controller::VariantFromId(args.variant);
    controller::VariantController law(*kind, sc.controller, sc.variants.params, sc.vehicle());
    // The parameter timeline: the events' "set" changes and the live ones (`quadsmc param set`,
    // ParamChange from the plant) in step order, each with its whole block (docs/control-room.md).
    std::vector<config::ParamAt> timeline = sc.param_changes;
    std::vector<config::LiveParam> live;
    std::size_t next_param = 0;  // the next of timeline
    auto params_due = [&](Tick k) -> const controller::AmsmcParams* {  // controller changes only
      const config::ParamAt* due = config::ParamDueAt(timeline, k, &next_param, config::ParamBlock::kController);
      return due != nullptr ? &due->controller : nullptr;
    };
    // The file, parsed once at the start as the plant does (a live change reloads it from this
    // parse, so an edit of the file during the run changes nothing).
    auto parsed = std::make_unique<config::ParsedFile>(config::ParsedFile::Parse(sc.source));
    std::vector<config::LiveParam> received;     // every ParamChange taken; `live`: those merged
    std::future<std::pair<std::string, std::vector<config::ParamAt>>> merging;
    const bool realtime = sc.scenario.mode == config::RunMode::kRealtime;
    const std::int32_t me = args.variant;
    // The steps this variant answers: [from, until) (the events' "start"/"stop" of it; else the
    // whole run). Before `from` it steps withholding its commands (a launch starts its process
    // ahead of its start step); at `until` it ends (docs/control-room.md).
    const Tick from = sc.StartStepOf(*kind);
    const Tick until = sc.StopStepOf(*kind);
    sim::Sensor sensor(sc.uncertainty.sensor, sc.scenario.random_seed);  // what this law measures
    dds::Reader<quadsmc_msg_PlantState> states(bus.participant, bus.plant_state_topic(),
                                               runtime::Bus::DataQos());
    // Transient-local: a controller restarted by its supervisor gets the References guidance
    // already published ahead of the plant (docs/faults.md, supervision).
    dds::Reader<quadsmc_msg_Reference> refs(bus.participant, bus.reference_topic(),
                                            runtime::Bus::ReferenceQos(sc.dds.window));
    dds::Writer<quadsmc_msg_Command> commands(bus.participant, bus.command_topic(),
                                              runtime::Bus::DataQos());
    dds::Writer<quadsmc_msg_Telemetry> telemetry(bus.participant, bus.telemetry_topic(),
                                                 runtime::Bus::DataQos());
    // Reliable, transient-local, every change kept: a restarted controller gets them all.
    dds::Reader<quadsmc_msg_ParamChange> param_changes(bus.participant, bus.param_change_topic(),
                                                       runtime::Bus::ParamChangeQos());
    bus.Watch(param_changes);
    bus.Watch(states);
    bus.Watch(refs);
    bus.Watch(commands);
    bus.Watch(telemetry);
    bus.PublishStatus({runtime::kStarting, -1, "waiting for discovery"});
    runtime::WaitUntil([&] {
      // Writers count role readers only (not a monitoring tool's, dds/builtin.hpp).
      return bus.ReadersMatched(commands, 1) && bus.ReadersMatched(telemetry, 1) &&
             states.MatchedCount() >= 1 && refs.MatchedCount() >= 1;
    }, sc.dds.discovery_timeout_s, "the plant, guidance and monitor endpoints");
    bus.PublishStatus({runtime::kReady, -1});

    dds::WaitSet ws;
    ws.AttachReadCondition(states);
    ws.AttachReadCondition(refs);
    ws.AttachReadCondition(param_changes);
    ws.AttachShutdown();
    std::vector<dds::Handle> fired;
    std::vector<quadsmc_msg_PlantState> state_buf;
    std::vector<quadsmc_msg_Reference> ref_buf;
    std::vector<quadsmc_msg_ParamChange> change_buf;
    std::vector<dds::SampleMeta> meta;
    meta.reserve(256);
    runtime::SourcePins pins(&bus, "quadsmc-controller");
    // PlantStates waiting for their Reference, in arrival order (a FIFO that keeps its capacity:
    // no allocation per step), and References that came ahead of their PlantState.
    std::vector<quadsmc_msg_PlantState> pending;
    std::size_t head = 0;
    pending.reserve(64);
    runtime::TickWindow<Reference> references(sc.dds.window + 64);
    controller::HotState hot;
    bool rejoining = false;  // restarted while its variant was the active one (see below)
    bool was_active = false;
    bool waiting_change = false;  // PlantState(k) says a ParamChange due by k is missing
    Tick done = -1;
    runtime::Stopwatch heartbeat;
    runtime::Stopwatch waiting;
    std::string why;
    while (!dds::ShutdownRequested()) {
      ws.Wait(std::chrono::milliseconds(50), &fired);
      while (dds::TakeWithMeta(refs, &ref_buf, &meta, 256) > 0) {
        for (std::size_t i = 0; i < ref_buf.size(); ++i) {
          const quadsmc_msg_Reference& m = ref_buf[i];
          // Pinned sources: only guidance's writer, only the plant's (docs/faults.md).
          if (!meta[i].valid || !pins.Accept(refs, meta[i].publication, runtime::kGuidance, -1, "Reference")) continue;
          Reference r;
          if (!msg::Decode(m, &r, &why)) throw std::runtime_error("invalid Reference: " + why);
          if (r.tick > done && references.Find(r.tick) == nullptr) references.Put(r.tick, r);
        }
      }
      // Live parameter changes: the new timeline is computed now, before their step (the step
      // loop neither parses nor allocates for them).
      while (dds::TakeWithMeta(param_changes, &change_buf, &meta, 16) > 0) {
        for (std::size_t i = 0; i < change_buf.size(); ++i) {
          const quadsmc_msg_ParamChange& c = change_buf[i];
          if (!meta[i].valid || c.vehicle_id != bus.vehicle ||
              !pins.Accept(param_changes, meta[i].publication, runtime::kPlant, -1, "ParamChange") ||
              c.epoch != static_cast<std::int32_t>(received.size()) + 1) {
            continue;
          }
          if (c.step <= done) {
            throw std::runtime_error("ParamChange " + std::to_string(c.epoch) + " for step " +
                                     std::to_string(c.step) + " came after that step was answered");
          }
          received.push_back({c.step, msg::GetText(c.key), msg::GetText(c.value)});
        }
      }
      // The new timeline: in lockstep here; in real time beside this loop (the reloads take a
      // few ms), taken up when done. Until then a PlantState due for it waits (param_epoch).
      while (received.size() > live.size()) {
        if (!merging.valid()) {
          std::vector<config::LiveParam> next(received.begin(), received.begin() + static_cast<std::ptrdiff_t>(live.size()) + 1);
          merging = std::async(realtime ? std::launch::async : std::launch::deferred,
                               [&parsed, &args, &sc, realtime](std::vector<config::LiveParam> l) {
                                 if (realtime) {  // beside the loop, normally scheduled
                                   const sched_param normal{};
                                   pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
                                 }
                                 std::vector<config::ParamAt> t;
                                 std::string bad = config::MergeLiveParams(*parsed, args.sets, sc, l, &t);
                                 return std::make_pair(bad, t);
                               },
                               std::move(next));
        }
        if (realtime && merging.wait_for(std::chrono::seconds(0)) != std::future_status::ready) break;
        auto [bad, merged] = merging.get();
        if (!bad.empty()) throw std::runtime_error("ParamChange the plant accepted does not load: " + bad);
        live.push_back(received[live.size()]);
        timeline = std::move(merged);
        next_param = 0;
        while (next_param < timeline.size() && timeline[next_param].step <= done) ++next_param;
        std::fprintf(stderr, "quadsmc-controller: param set %s=%s from step %lld\n",
                     live.back().key.c_str(), live.back().value.c_str(), static_cast<long long>(live.back().step));
      }
      if (head > 0) {  // drop what was taken (shifts, keeps the capacity)
        pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(head));
        head = 0;
      }
      while (dds::TakeWithMeta(states, &state_buf, &meta, 256) > 0) {
        for (std::size_t i = 0; i < state_buf.size(); ++i) {
          if (meta[i].valid && pins.Accept(states, meta[i].publication, runtime::kPlant, -1, "PlantState")) {
            pending.push_back(state_buf[i]);
          }
        }
      }
      while (head < pending.size()) {
        const quadsmc_msg_PlantState& m = pending[head];
        const Reference* ref = references.Find(m.tick);
        waiting_change = false;
        if (ref == nullptr) break;  // guidance is behind: wait for Reference(k)
        // A live parameter change due at or before k that has not arrived yet: wait for it.
        waiting_change = m.param_epoch > config::ParamEpochAt(timeline, m.tick);
        if (waiting_change) break;
        PlantState p;
        if (!msg::Decode(m, &p, &why)) throw std::runtime_error("invalid PlantState: " + why);
        const double t = sc.TimeOf(p.tick);
        controller::AmsmcOutput out;
        if (hot.initialised && p.tick <= done) {  // a step already answered (never expected)
          std::fprintf(stderr, "quadsmc-controller: PlantState(%lld) again after step %lld: ignored\n",
                       static_cast<long long>(p.tick), static_cast<long long>(done));
          if (++head == pending.size()) {
            pending.clear();
            head = 0;
          }
          continue;
        }
        // A standby whose state missed steps (their PlantStates never reached it) is no longer
        // the state of a process that saw every step: in lockstep it re-syncs by replay, as a
        // rejoining process does (in real time the replay is not the run: it steps on).
        const bool missed = hot.initialised && p.tick > done + 1;
        if (missed) {
          std::fprintf(stderr, "quadsmc-controller: missed PlantState %lld..%lld%s\n",
                       static_cast<long long>(done + 1), static_cast<long long>(p.tick - 1),
                       sc.scenario.mode == config::RunMode::kLockstep ? "; re-syncs by replay" : "");
        }
        if ((!hot.initialised && p.tick > 0) || (missed && sc.scenario.mode == config::RunMode::kLockstep)) {
          // Rejoining a running run (restarted by its supervisor): re-sync by replay. Steps
          // 0 .. k-1 of the scenario are replayed in process with this variant stepped as this
          // process steps it, so its state (Fourier estimates, filters, phase) and its sensor are
          // those of a process that never died (bit for bit when nothing failed over before k;
          // docs/faults.md). Then it steps on the live inputs as any hot member.
          const runtime::Stopwatch replay_wall;
          // With live changes, the replay runs the run's timeline (transient-local: all of them),
          // and the swaps that took effect so far (the launcher's --replay-swaps).
          std::unique_ptr<config::Scenario> with_live;
          if (!live.empty()) {
            with_live = std::make_unique<config::Scenario>(sc);
            with_live->param_changes = timeline;
          }
          sim::Replayed r = sim::ReplayStandby(with_live ? *with_live : sc, *kind, p.tick, args.replay_swaps);
          hot = r.hot;
          sensor = std::move(r.sensor);
          // The last of the events' parameter changes before k, as the replay applied them.
          if (const controller::AmsmcParams* c = params_due(p.tick - 1)) {
            law.SetAmsmcParams(*c);
          }
          // Its own variant still the active one (it died as the active): it withholds its
          // commands, so the plant fails over to a standby whose state ran all along, and it says
          // so (the plant does not wait for a rejoining process, runtime/pins.hpp).
          rejoining = m.active_variant == me;
          // Restarted by its supervisor (its note is set), or started during the run (`quadsmc
          // start`, a swap to a variant that was not running: docs/control-room.md).
          const bool restarted = std::getenv("QUADSMC_RESTART_NOTE") != nullptr;
          std::fprintf(stderr, "quadsmc-controller: %s at step %lld as a standby, re-synced by "
                       "replaying steps 0..%lld in %.3f s%s\n",
                       restarted ? "rejoined" : "joined the running run", static_cast<long long>(p.tick),
                       static_cast<long long>(p.tick - 1), replay_wall.seconds(),
                       rejoining ? "; withholds its commands until another variant is applied" : "");
          if (rejoining) bus.PublishStatus({runtime::kRunning, p.tick, kRejoining});
        }
        // The events' parameter changes take effect at their step, as in the in-process run.
        if (const controller::AmsmcParams* c = params_due(p.tick)) {
          law.SetAmsmcParams(*c);
        }
        const PlantState& measured = sensor.Measure(p);  // uncertainty.sensor, as in `sim`
        // A standby offers the command it would give if it took over now (bumpless transfer);
        // VariantBank steps its members the same way.
        out = law.StepHot({measured, *ref, t}, msg::AppliedOf(m), true, sc.dt(), &hot);
        if (rejoining && m.active_variant != me) rejoining = false;  // a standby now
        // Telemetry first: a command that reaches the plant then always has its telemetry at
        // the monitor, even if this process dies right after (failover keeps the log whole).
        if (!rejoining && p.tick >= from && p.tick < until) {
          const quadsmc_msg_Telemetry tel = msg::Encode(out.surfaces, out.command, bus.vehicle, me, t);
          telemetry.Write(tel);
          const quadsmc_msg_Command cmd = msg::Encode(out.command, bus.vehicle, me, t);
          commands.Write(cmd);
          bus.Record(p.tick, tel);
          bus.Record(p.tick, cmd);
        }
        if (p.tick == sc.last_tick() || p.tick + 1 == until) bus.CloseRecording();
        // Whether its commands are the applied ones: announced at once when it changes (the
        // launcher refuses to stop the active variant by its Status, docs/control-room.md).
        const bool active_now = m.active_variant == me;
        if (active_now != was_active) {
          was_active = active_now;
          bus.set_active(active_now);
          bus.PublishStatus({runtime::kRunning, p.tick, rejoining ? kRejoining : ""});
        }
        done = p.tick;
        references.DropBefore(done + 1);
        if (++head == pending.size()) {  // all taken: start over, keeping the capacity
          pending.clear();
          head = 0;
        }
        waiting.Reset();
        if (done + 1 >= until && until <= sc.last_tick()) break;  // stopped by an event
      }
      if (done + 1 >= until && until <= sc.last_tick()) {
        std::fprintf(stderr, "quadsmc-controller: stopped at step %lld (a stop event)\n",
                     static_cast<long long>(until));
        break;
      }
      const bool stalled = head < pending.size() && waiting.seconds() > liveness::kStalledHeartbeatS;
      if (heartbeat.seconds() > liveness::kHeartbeatS ||
          (stalled && heartbeat.seconds() > liveness::kStalledHeartbeatS)) {
        heartbeat.Reset();
        bus.set_rejected(pins.rejected());
        if (stalled) {
          runtime::StatusReport r(runtime::kRunning, done,
                                  waiting_change ? "waiting for ParamChange" : "waiting for Reference");
          r.waiting_tick = pending[head].tick;
          r.waiting_role = waiting_change ? runtime::kPlant : runtime::kGuidance;
          bus.PublishStatus(r);
        } else {
          bus.PublishStatus({runtime::kRunning, done, rejoining ? kRejoining : ""});
        }
        const quadsmc_msg_Status* plant = bus.PeerOf(runtime::kPlant);
        if (plant != nullptr && plant->state >= runtime::kDone) break;
      }
    }
    bus.PublishStatus({runtime::kDone, done});
    return 0;
  });
}
