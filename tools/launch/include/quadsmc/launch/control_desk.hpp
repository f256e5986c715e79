#pragma once
/// The launchers' side of on-demand variants (docs/control-room.md): the tools' start / stop
/// requests (ControlRequest in, ControlResult out) and the record of every swap that took effect
/// (the plant's SwapResults), which a controller started during the run replays
/// (--replay-swaps). Used by the local launcher and the multi-host one.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "quadsmc/runtime/node.hpp"

namespace quadsmc::launch {

class ControlDesk {
 public:
  explicit ControlDesk(runtime::Bus* bus);
  /// The requests that arrived since the last call.
  const std::vector<quadsmc_msg_ControlRequest>& TakeRequests();
  /// Writes the answer to `rq`: `res` with ok and reason set (vehicle and request id from rq).
  void Answer(const quadsmc_msg_ControlRequest& rq, quadsmc_msg_ControlResult res, bool ok,
              const std::string& reason);
  /// Takes the SwapResults that arrived into the record.
  void TakeSwaps();
  /// "STEP:ID,STEP:ID" of every swap that took effect so far ("" when none).
  [[nodiscard]] std::string ReplaySwaps();

 private:
  runtime::Bus& bus_;
  dds::Topic<quadsmc_msg_ControlRequest> request_topic_;
  dds::Topic<quadsmc_msg_ControlResult> result_topic_;
  dds::Reader<quadsmc_msg_ControlRequest> requests_;
  dds::Writer<quadsmc_msg_ControlResult> results_;
  dds::Reader<quadsmc_msg_SwapResult> swap_results_;
  std::vector<quadsmc_msg_ControlRequest> buf_;
  std::vector<quadsmc_msg_SwapResult> swap_buf_;
  std::map<Tick, std::int32_t> swaps_;  // effective step -> variant id
};

}  // namespace quadsmc::launch
