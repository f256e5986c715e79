#pragma once
/// The loop shared by guidance and disturbance: their outputs depend on the tick only, so they
/// publish ahead of the plant by up to dds.window steps, refilling when the plant has used half.
#include <algorithm>
#include <functional>
#include <thread>

#include "quadsmc/node/node.hpp"

namespace quadsmc::node {

/// `make(k)` returns the wire sample of step k; called once per step, in step order.
template <class Msg, class Make>
int RunFeeder(Bus* bus, Role role, dds::Writer<Msg>* out, std::uint32_t readers, Make make) {
  const app::Scenario& sc = bus->sc;
  dds::Reader<quadsmc_msg_PlantState> plant(bus->participant, bus->plant_state_topic,
                                            dds::Qos().Reliable().KeepLast(1));
  bus->PublishStatus(kStarting, -1, "waiting for readers");
  WaitUntil([&] { return out->MatchedCount() >= readers && plant.MatchedCount() >= 1; },
            sc.dds.discovery_timeout_s, std::string("the readers of ") + RoleName(role) + " data");
  bus->PublishStatus(kReady, -1);
  const Tick last = sc.last_tick();
  const Tick window = sc.dds.window;
  Tick next = 0;
  Tick plant_tick = -1;
  Stopwatch heartbeat;
  dds::WaitSet ws;
  ws.AttachReadCondition(plant);
  ws.AttachShutdown();
  std::vector<dds::Handle> fired;
  while (!dds::ShutdownRequested()) {
    while (next <= last && next <= plant_tick + window) out->Write(make(next++));
    if (const auto s = plant.TakeLatest()) plant_tick = std::max(plant_tick, s->tick);
    if (heartbeat.seconds() > 0.25) {
      heartbeat.Reset();
      bus->PublishStatus(next > last ? kDone : kRunning, next - 1);
      const quadsmc_msg_Status* p = bus->PeerOf(kPlant);
      if (p != nullptr && p->state >= kDone) break;
    }
    if (next > last || next - plant_tick > window / 2) {
      // Plenty buffered: sleep instead of waking on every plant step (2 cores are shared with
      // the plant and the controller, whose round trip is the critical path).
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    } else {
      ws.Wait(std::chrono::milliseconds(20), &fired);
    }
  }
  bus->PublishStatus(kDone, next - 1);
  return 0;
}

}  // namespace quadsmc::node
