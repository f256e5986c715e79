#pragma once
/// The loop shared by guidance and disturbance: their outputs depend on the tick only, so they
/// publish ahead of the plant by up to dds.window steps, refilling when the plant has used half.
#include <algorithm>
#include <functional>
#include <thread>

#include "quadsmc/runtime/node.hpp"
#include "quadsmc/runtime/param_follower.hpp"
#include "quadsmc/liveness.hpp"

namespace quadsmc::runtime {

/// `make(k)` returns the wire sample of step k; called once per step, in step order. With
/// `params`, the live parameter changes: no sample goes out while the plant's Status says it
/// has sent changes that `params` has not merged yet (make(k) takes the due ones from it).
/// The loop itself: `emit(k)` writes step k's samples on `out` (a fleet's: its chunks).
template <class Emit>
int RunFeederLoop(Bus* bus, Role role, dds::WriterBase* out, std::uint32_t readers, Emit emit,
                  ParamFollower* params = nullptr) {
  const config::Scenario& sc = bus->sc;
  // Progress comes from the plant's Status (published every kProgressEvery steps), not from
  // PlantState: a subscription here would add two readers to the plant's per-step fan-out.
  bus->Watch(*out);
  bus->PublishStatus({kStarting, -1, "waiting for readers"});
  WaitUntil([&] { return bus->ReadersMatched(*out, readers); }, sc.dds.discovery_timeout_s,
            std::string("the readers of ") + RoleName(role) + " data");
  bus->PublishStatus({kReady, -1, "waiting for the plant"});
  // The first sample goes out only once the plant says every role is ready: each reader has then
  // matched this writer from its own side too. (A volatile reader that matches a writer after
  // the writer matched it drops what was written in between: the monitor would never log step 0.)
  WaitUntil([&] {
    const quadsmc_msg_Status* p = bus->PeerOf(kPlant);
    return p != nullptr && p->state >= kReady;
  }, 2.0 * sc.dds.discovery_timeout_s, "the plant to report every role ready");
  const Tick last = sc.last_tick();
  const Tick window = sc.dds.window;
  Tick next = 0;
  Tick plant_tick = -1;
  Stopwatch heartbeat;
  std::int32_t plant_changes = 0;  // the plant's Status.param_changes
  while (!dds::ShutdownRequested()) {
    // The horizon and the changes sent come from the same Status sample: every change for a
    // step within plant_tick + window was sent before it (the plant refuses sooner steps).
    if (params != nullptr) params->Poll();
    const bool held = params != nullptr && params->merged() < plant_changes;
    while (!held && next <= last && next <= plant_tick + window) {
      emit(next++);
      if (next > last) bus->CloseRecording();
    }
    if (const quadsmc_msg_Status* p = bus->PeerOf(kPlant)) {
      plant_tick = std::max(plant_tick, p->tick);
      plant_changes = std::max(plant_changes, p->param_changes);
      if (p->state >= kDone) break;
    }
    if (heartbeat.seconds() > liveness::kHeartbeatS) {
      heartbeat.Reset();
      bus->PublishStatus({next > last ? kDone : kRunning, next - 1});
    }
    // Sleep rather than wake per plant step: 2 cores are shared with the plant and the
    // controller, whose round trip is the critical path. The window covers many sleeps.
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  bus->PublishStatus({kDone, next - 1});
  return 0;
}

template <class Msg, class Make>
int RunFeeder(Bus* bus, Role role, dds::Writer<Msg>* out, std::uint32_t readers, Make make,
              ParamFollower* params = nullptr) {
  return RunFeederLoop(bus, role, out, readers, [&](Tick k) {
    const Msg m = make(k);
    out->Write(m);
    bus->Record(k, m);
  }, params);
}

}  // namespace quadsmc::runtime
