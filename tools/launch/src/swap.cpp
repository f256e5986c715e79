#include "quadsmc/launch/swap.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <thread>
#include <optional>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/launch/multihost.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/wrapper.hpp"

namespace quadsmc::launch {

int Swap(const SwapArgs& a) {
  // A builtin by its name; a plugin (variants.plugins) by the scenario's name: --config.
  std::optional<controller::VariantKind> kind = controller::ParseVariant(a.variant);
  std::string known = controller::VariantNameList();
  std::optional<config::Scenario> scenario;
  if (!a.config.empty()) {
    scenario = config::LoadScenario(a.config, a.sets);  // ConfigError: exit 2
    if (!kind) kind = scenario->KindOf(a.variant);
    known = scenario->VariantNames();
  }
  if (!kind) {
    std::fprintf(stderr, "quadsmc swap: unknown variant '%s' (known: %s)%s\n", a.variant.c_str(),
                 known.c_str(),
                 a.config.empty() ? "; a plugin variant (variants.plugins) is named by its scenario: "
                                    "add --config SCENARIO"
                                  : "");
    return 2;
  }
  const std::int32_t target = controller::VariantId(*kind);
  const char* uri = std::getenv("CYCLONEDDS_URI");
  // --domain N alone: the isolated loopback domain of a launch with dds.isolation: domain.
  const bool domain_isolated = a.domain_given && a.tag.empty() && a.config.empty() &&
                               (uri == nullptr || *uri == '\0');
  std::string xml = a.tag.empty() && !domain_isolated ? std::string() : dds::LoopbackConfigXml(a.tag);
  std::int32_t domain = a.domain;
  // How this run was looked for, and what else finds a run (for the hint when nothing answers).
  std::string looked = domain_isolated ? "--domain " + std::to_string(a.domain)
                       : a.tag.empty() ? "CYCLONEDDS_URI" : "--tag " + a.tag;
  std::string hint = a.tag.empty()
                         ? "pass --tag T (or --domain N, dds.isolation: domain) for a local launch, --config FILE [--host NAME] for a multi-host "
                           "run (`quadsmc launch` prints the command)"
                         : "--tag finds a local launch; a multi-host run (hosts: in its config) is found "
                           "with --config FILE [--host NAME]";
  if (!a.host.empty() && a.config.empty()) {
    std::fprintf(stderr, "quadsmc swap: --host needs --config FILE (the config of a multi-host run)\n");
    return 2;
  }
  // As the health tools: a CYCLONEDDS_URI set by hand keeps working unless --host or --tag asks
  // for the generated config.
  const bool by_uri = a.host.empty() && a.tag.empty() && uri != nullptr && *uri != '\0';
  if (!a.config.empty()) {
    const config::Scenario& sc = *scenario;
    const auto join = by_uri && !sc.hosts.empty() ? std::nullopt : JoinOfConfig(sc, a.config, a.host, a.tag);
    if (join) {
      xml = join->xml;
      if (!a.domain_given) domain = join->domain;
      looked = join->option + " (host " + join->host + ")";
      hint = "is the multi-host run going (its agents and `quadsmc launch`, with the same --tag)? "
             "Is UDP open between the hosts (`quadsmc launch " + a.config + " --print-dds-config " +
             join->host + " --firewall nft`)?";
    } else if (!a.host.empty()) {
      std::fprintf(stderr, "quadsmc swap: --host %s: %s has hosts: [] (a local run: use --tag T)\n",
                   a.host.c_str(), a.config.c_str());
      return 2;
    }
  }
  dds::Participant participant(static_cast<std::uint32_t>(domain), xml);
  const dds::Qos qos = dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll();
  dds::Topic<quadsmc_msg_SwapRequest> req_topic(participant);
  dds::Topic<quadsmc_msg_SwapResult> res_topic(participant);
  dds::Writer<quadsmc_msg_SwapRequest> writer(participant, req_topic, qos);
  // Transient-local: matching is per direction, and the plant's writer may discover this reader
  // only after it has written the result; the plant keeps its results for late readers.
  dds::Reader<quadsmc_msg_SwapResult> reader(participant, res_topic,
                                             dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll().TransientLocal(1));
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  // Both directions must be matched before the request goes out (volatile, reliable).
  while (writer.MatchedCount() < 1 || reader.MatchedCount() < 1) {
    if (elapsed() > a.timeout_s) {
      std::fprintf(stderr, "quadsmc swap: no plant found within %.1f s (%s)\n  hint: %s\n", a.timeout_s,
                   looked.c_str(), hint.c_str());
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
          const std::string from_name =
              !from ? "?" : scenario ? scenario->NameOf(*from) : config::VariantNameOfId(res.from_variant);
          std::printf("swap: done: %s -> %s effective at step %lld, wall latency %.1f ms\n",
                      from_name.c_str(), a.variant.c_str(),
                      static_cast<long long>(res.effective_step), latency_ms);
          return 0;
        }
        std::printf("swap: refused: %s (wall latency %.1f ms)\n", msg::GetText(res.reason).c_str(),
                    latency_ms);
        return 1;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::fprintf(stderr, "quadsmc swap: no answer from the plant within %.1f s\n", a.timeout_s);
  return 3;
}

}  // namespace quadsmc::launch
