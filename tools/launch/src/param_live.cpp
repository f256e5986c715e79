#include "quadsmc/launch/param_live.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <thread>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/dds/builtin.hpp"
#include "quadsmc/dds/wrapper.hpp"
#include "quadsmc/launch/multihost.hpp"
#include "quadsmc/launch/swap.hpp"
#include "quadsmc/msg/codec.hpp"

namespace quadsmc::launch {
namespace {
constexpr const char* kWho = "quadsmc param";
}  // namespace

int ParamLive(const ParamLiveArgs& a) {
  std::int32_t kind = -1;
  std::string key, value;
  if (a.action == "set") {
    kind = 0;
    if (!config::ParseSetAction("set " + a.arg, &key, &value)) {
      std::fprintf(stderr, "%s set: expected KEY=VALUE, e.g. controller.gamma=200 (got '%s')\n", kWho,
                   a.arg.c_str());
      return 2;
    }
  } else if (a.action == "get") {
    kind = 1;
    key = a.arg;
    if (key.empty() || key.find('=') != std::string::npos) {
      std::fprintf(stderr, "%s get: expected KEY, e.g. controller.gamma (got '%s')\n", kWho, a.arg.c_str());
      return 2;
    }
  } else if (a.action == "list") {
    kind = 2;
  } else {
    std::fprintf(stderr, "%s: unknown action '%s' (set, get or list)\n", kWho, a.action.c_str());
    return 2;
  }
  if (key.size() >= 64 || value.size() >= 64) {
    std::fprintf(stderr, "%s: KEY and VALUE must each be shorter than 64 characters\n", kWho);
    return 2;
  }
  if (a.at_step < -1) {
    std::fprintf(stderr, "%s: --at-step must be a step >= 0 (got %lld)\n", kWho,
                 static_cast<long long>(a.at_step));
    return 2;
  }
  if (!(a.timeout_s > 0)) {
    std::fprintf(stderr, "%s: --timeout must be > 0 seconds (got %g)\n", kWho, a.timeout_s);
    return 2;
  }
  // Finding the run: as `quadsmc swap` (--tag, --domain alone, CYCLONEDDS_URI, --config [--host]).
  const char* uri = std::getenv("CYCLONEDDS_URI");
  const bool domain_isolated = a.domain_given && a.tag.empty() && a.config.empty() &&
                               (uri == nullptr || *uri == '\0');
  std::string error;
  std::string xml = ToolJoinXml(kWho, a.tag, !a.tag.empty() || domain_isolated, a.security, &error);
  if (!error.empty()) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 2;
  }
  std::int32_t domain = a.domain;
  std::string looked = domain_isolated ? "--domain " + std::to_string(a.domain)
                       : a.tag.empty() ? "CYCLONEDDS_URI" : "--tag " + a.tag;
  if (!a.host.empty() && a.config.empty()) {
    std::fprintf(stderr, "%s: --host needs --config FILE (the config of a multi-host run)\n", kWho);
    return 2;
  }
  const bool by_uri = a.host.empty() && a.tag.empty() && uri != nullptr && *uri != '\0';
  if (!a.config.empty()) {
    const config::Scenario sc = config::LoadScenario(a.config, a.sets);  // ConfigError: exit 2
    const auto join = by_uri && !sc.hosts.empty() ? std::nullopt : JoinOfConfig(sc, a.config, a.host, a.tag);
    if (join) {
      xml = join->xml;
      if (!a.domain_given) domain = join->domain;
      looked = join->option + " (host " + join->host + ")";
    } else if (!a.host.empty()) {
      std::fprintf(stderr, "%s: --host %s: %s has hosts: [] (a local run: use --tag T)\n", kWho,
                   a.host.c_str(), a.config.c_str());
      return 2;
    }
  }
  dds::Participant participant(static_cast<std::uint32_t>(domain), xml);
  const dds::Qos qos = dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll();
  dds::Topic<quadsmc_msg_ParamRequest> req_topic(participant);
  dds::Topic<quadsmc_msg_ParamResult> res_topic(participant);
  dds::Writer<quadsmc_msg_ParamRequest> writer(participant, req_topic, qos);
  // Transient-local: the plant may write its answer before its writer has matched this reader.
  dds::Reader<quadsmc_msg_ParamResult> reader(
      participant, res_topic, dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll().TransientLocal(1));
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  // The plant's reader, not a recorder's (`quadsmc record --topics ParamRequest` marks its
  // readers as a tool's): the request is volatile.
  while (dds::MatchedRoleReaders(writer) < 1 || reader.MatchedCount() < 1) {
    if (elapsed() > a.timeout_s) {
      std::fprintf(stderr,
                   "%s: no plant found within %.1f s (%s)\n  hint: pass --tag T (printed by launch), "
                   "--domain N or --config FILE [--host NAME]; `param %s CONFIG` reads a scenario file instead\n",
                   kWho, a.timeout_s, looked.c_str(), a.action.c_str());
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  quadsmc_msg_ParamRequest r{};
  r.vehicle_id = a.vehicle;
  r.request_id = (static_cast<std::int64_t>(::getpid()) << 32) |
                 static_cast<std::int64_t>(std::chrono::steady_clock::now().time_since_epoch().count() & 0xffffffff);
  r.kind = kind;
  r.at_step = a.at_step;
  msg::SetText(r.key, key);
  msg::SetText(r.value, value);
  const double sent = elapsed();
  writer.Write(r);
  // A set is answered once its step has run and the 100 steps after it (the transient): a
  // step far ahead may take long in lockstep.
  const double limit = a.timeout_s + (kind == 0 ? (a.at_step >= 0 ? 3600.0 : 120.0) : 0.0);
  std::map<std::int32_t, quadsmc_msg_ParamResult> rows;
  std::vector<quadsmc_msg_ParamResult> buf;
  while (elapsed() < limit) {
    // The plant's ParamResult writer gone (checked before the last Take, so that an answer
    // that came just before it left is still read): so is the plant.
    const bool plant_gone = reader.MatchedCount() < 1;
    if (reader.Take(&buf, 64) > 0) {
      for (const quadsmc_msg_ParamResult& res : buf) {
        if (res.request_id != r.request_id) continue;
        const double round_trip_ms = 1e3 * (elapsed() - sent);
        if (!res.ok) {
          std::fprintf(stderr, "%s %s: refused: %s\n", kWho, a.action.c_str(), msg::GetText(res.reason).c_str());
          return 1;
        }
        if (kind == 0) {
          std::printf("param: done: %s=%s effective at step %lld (requested at step %lld), latency "
                      "%.1f ms from the request's arrival at the plant to PlantState(%lld) out, %.1f ms "
                      "round trip; |du1| %.6g m/s^2 at the step, max %.6g over the 100 steps before, "
                      "max %.6g over the %d after\n",
                      msg::GetText(res.key).c_str(), msg::GetText(res.value).c_str(),
                      static_cast<long long>(res.effective_step), static_cast<long long>(res.request_step),
                      1e3 * res.latency_s, static_cast<long long>(res.effective_step), round_trip_ms,
                      res.du1_at_change, res.max_du1_before, res.max_du1_after, res.after_steps);
          return 0;
        }
        rows[res.index] = res;
        if (static_cast<std::int32_t>(rows.size()) < res.count) continue;
        if (kind == 1) {
          std::printf("%s\n", msg::GetText(rows.begin()->second.value).c_str());
          return 0;
        }
        std::fprintf(stderr, "param: the running launch's values from step %lld on (now %lld)\n",
                     static_cast<long long>(res.effective_step), static_cast<long long>(res.request_step));
        for (const auto& [i, row] : rows) {
          const std::string why = msg::GetText(row.reason);
          std::printf("%s = %s  %s\n", msg::GetText(row.key).c_str(), msg::GetText(row.value).c_str(),
                      why.empty() ? "live" : ("restart: " + why).c_str());
        }
        return 0;
      }
    }
    if (plant_gone) {
      std::fprintf(stderr, "%s: the plant left the domain before answering (the run ended?)\n", kWho);
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::fprintf(stderr, "%s: no answer from the plant within %.1f s\n", kWho, limit);
  return 3;
}

}  // namespace quadsmc::launch
