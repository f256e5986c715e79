#include "quadsmc/launch/swap.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/dds/codec.hpp"
#include "quadsmc/dds/wrapper.hpp"

namespace quadsmc::app {

int Swap(const SwapArgs& a) {
  const auto kind = controller::ParseVariant(a.variant);
  if (!kind) {
    std::fprintf(stderr, "quadsmc swap: unknown variant '%s' (known: %s)\n", a.variant.c_str(),
                 controller::VariantNameList().c_str());
    return 2;
  }
  const std::int32_t target = controller::VariantId(*kind);
  dds::Participant participant(static_cast<std::uint32_t>(a.domain),
                               a.tag.empty() ? std::string() : dds::LoopbackConfigXml(a.tag));
  const dds::Qos qos = dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll();
  dds::Topic<quadsmc_msg_SwapRequest> req_topic(participant);
  dds::Topic<quadsmc_msg_SwapResult> res_topic(participant);
  dds::Writer<quadsmc_msg_SwapRequest> writer(participant, req_topic, qos);
  dds::Reader<quadsmc_msg_SwapResult> reader(participant, res_topic, qos);
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  // Both directions must be matched before the request goes out (volatile, reliable).
  while (writer.MatchedCount() < 1 || reader.MatchedCount() < 1) {
    if (elapsed() > a.timeout_s) {
      std::fprintf(stderr, "quadsmc swap: no plant found within %.1f s (tag %s)\n", a.timeout_s,
                   a.tag.empty() ? "(CYCLONEDDS_URI)" : a.tag.c_str());
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  quadsmc_msg_SwapRequest r{};
  r.vehicle_id = a.vehicle;
  r.request_id = (static_cast<std::int64_t>(::getpid()) << 32) |
                 static_cast<std::int64_t>(std::chrono::steady_clock::now().time_since_epoch().count() & 0xffffffff);
  r.variant = target;
  r.at_step = a.at_step;
  const double sent = elapsed();
  writer.Write(r);
  std::vector<quadsmc_msg_SwapResult> buf;
  while (elapsed() < a.timeout_s + (a.at_step >= 0 ? 600.0 : 0.0)) {
    if (reader.Take(&buf, 16) > 0) {
      for (const quadsmc_msg_SwapResult& res : buf) {
        if (res.request_id != r.request_id) continue;
        const double latency_ms = 1e3 * (elapsed() - sent);
        if (res.ok) {
          const auto from = controller::VariantFromId(res.from_variant);
          std::printf("swap: done: %s -> %s effective at step %lld, wall latency %.1f ms\n",
                      from ? controller::VariantName(*from) : "?", a.variant.c_str(),
                      static_cast<long long>(res.effective_step), latency_ms);
          return 0;
        }
        std::printf("swap: refused: %s (wall latency %.1f ms)\n", dds::GetText(res.reason).c_str(),
                    latency_ms);
        return 1;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::fprintf(stderr, "quadsmc swap: no answer from the plant within %.1f s\n", a.timeout_s);
  return 3;
}

}  // namespace quadsmc::app
