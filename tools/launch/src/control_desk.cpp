#include "quadsmc/launch/control_desk.hpp"

#include <chrono>

#include "quadsmc/msg/codec.hpp"

namespace quadsmc::launch {

ControlDesk::ControlDesk(runtime::Bus* bus)
    : bus_(*bus),
      request_topic_(bus->participant),
      result_topic_(bus->participant),
      requests_(bus->participant, request_topic_, dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll()),
      // Transient-local: the tool's reader may be discovered only after the answer is written.
      results_(bus->participant, result_topic_,
               dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll().TransientLocal(16)),
      swap_results_(bus->participant, bus->swap_result_topic(), runtime::Bus::DataQos().TransientLocal(1)) {}

const std::vector<quadsmc_msg_ControlRequest>& ControlDesk::TakeRequests() {
  buf_.clear();
  requests_.Take(&buf_, 16);
  return buf_;
}

void ControlDesk::Answer(const quadsmc_msg_ControlRequest& rq, quadsmc_msg_ControlResult res, bool ok,
                         const std::string& reason) {
  res.vehicle_id = rq.vehicle_id;
  res.request_id = rq.request_id;
  res.ok = ok ? 1 : 0;
  msg::SetText(res.reason, reason);
  results_.Write(res);
}

void ControlDesk::TakeSwaps() {
  while (swap_results_.Take(&swap_buf_, 32) > 0) {
    for (const quadsmc_msg_SwapResult& r : swap_buf_) {
      if (r.ok == 1 && r.vehicle_id == bus_.vehicle && r.effective_step > 0) swaps_[r.effective_step] = r.to_variant;
    }
  }
}

std::string ControlDesk::ReplaySwaps() {
  TakeSwaps();
  std::string list;
  for (const auto& [step, to] : swaps_) {
    list += (list.empty() ? "" : ",") + std::to_string(step) + ":" + std::to_string(to);
  }
  return list;
}

}  // namespace quadsmc::launch
