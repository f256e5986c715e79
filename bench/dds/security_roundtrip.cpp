// The lockstep hop secured versus plain, over the quadsmc wrapper. Plain main; prints one JSON
// object and compares the secured median with its target.
//
// "plant" writes PlantState(k), "controller" (its own thread and participant) answers Command(k);
// waitsets on both sides, reliable KEEP_LAST 1. Each participant lives in a loopback-only domain
// of its own, made one on the wire by ExternalDomainId (RTPS over UDP on lo, as between two
// processes). Secured: the `plant` and `controller` identities of PKI_DIR (from
// `quadsmc security init PKI_DIR`), authentication + access control + encryption.
// Usage: bench_security_roundtrip PKI_DIR [--samples N] [--warmup N]
// Exit: 0 target met, 1 target missed, 2 bad arguments, 3 a round trip never came back.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/participant.hpp"
#include "quadsmc/dds/security.hpp"
#include "quadsmc/dds/wrapper.hpp"

namespace dds = quadsmc::dds;
namespace msg = quadsmc::msg;
using Clock = std::chrono::steady_clock;

namespace {

constexpr std::int32_t kExternalDomain = 47;
constexpr auto kDiscoveryTimeout = std::chrono::seconds(30);
constexpr auto kRoundTripTimeout = std::chrono::seconds(5);
constexpr double kTargetSecureP50Us = 2000.0;  // security costs, but stays sub-millisecond-ish

struct RoundTrips {
  double match_ms{0};
  std::vector<double> rtt_us;
  int timeouts{0};
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(rank, v.size() - 1)];
}

std::unique_ptr<dds::Participant> MakeParticipant(std::uint32_t domain, const std::string& tag,
                                                  const std::string& pki,
                                                  const std::string& identity) {
  dds::LoopbackOptions o;
  o.external_domain_id = kExternalDomain;
  o.verbosity = "severe";
  if (!pki.empty()) o.security_xml = dds::SecurityConfigXml(pki, identity);
  return std::make_unique<dds::Participant>(domain, dds::LoopbackConfigXml(tag, o));
}

RoundTrips PingPong(std::uint32_t first_domain, const std::string& pki, int warmup, int samples) {
  const std::string tag = std::string("bench-rtt-") + (pki.empty() ? "plain-" : "secure-") +
                          std::to_string(::getpid());
  const dds::Qos qos = dds::Qos().Reliable().KeepLast(1);
  RoundTrips result;
  const auto t0 = Clock::now();
  const auto plant = MakeParticipant(first_domain, tag, pki, "plant");
  const auto controller = MakeParticipant(first_domain + 1, tag, pki, "controller");
  const dds::Topic<quadsmc_msg_PlantState> p_state(*plant, qos);
  const dds::Topic<quadsmc_msg_Command> p_cmd(*plant, qos);
  dds::Writer<quadsmc_msg_PlantState> state_out(*plant, p_state, qos);
  dds::Reader<quadsmc_msg_Command> cmd_in(*plant, p_cmd, qos);
  const dds::Topic<quadsmc_msg_PlantState> c_state(*controller, qos);
  const dds::Topic<quadsmc_msg_Command> c_cmd(*controller, qos);
  dds::Reader<quadsmc_msg_PlantState> state_in(*controller, c_state, qos);
  dds::Writer<quadsmc_msg_Command> cmd_out(*controller, c_cmd, qos);
  if (!state_out.WaitForReaders(1, kDiscoveryTimeout) || !cmd_out.WaitForReaders(1, kDiscoveryTimeout) ||
      !state_in.WaitForWriters(1, kDiscoveryTimeout) || !cmd_in.WaitForWriters(1, kDiscoveryTimeout)) {
    result.timeouts = -1;
    return result;
  }
  result.match_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();

  dds::GuardCondition stop;
  std::thread echo([&] {
    dds::WaitSet ws;
    ws.AttachReadCondition(state_in);
    const dds::Handle stop_handle = ws.Attach(stop);
    std::vector<dds::Handle> fired;
    std::vector<quadsmc_msg_PlantState> batch;
    for (;;) {
      ws.Wait(std::chrono::milliseconds(200), &fired);
      if (std::find(fired.begin(), fired.end(), stop_handle) != fired.end()) return;
      state_in.Take(&batch, 16);
      for (const auto& s : batch) {
        quadsmc::Command c;
        c.tick = s.tick;
        c.tau1 = 4.905;
        cmd_out.Write(msg::Encode(c, 1, 1, 1e-3 * static_cast<double>(s.tick)));
      }
    }
  });
  dds::WaitSet ws;
  const dds::Handle data = ws.AttachReadCondition(cmd_in);
  std::vector<dds::Handle> fired;
  std::vector<quadsmc_msg_Command> batch;
  quadsmc::PlantState ps;
  for (int i = 0; i < warmup + samples; ++i) {
    ps.tick = i;
    const auto start = Clock::now();
    state_out.Write(msg::Encode(ps, 1, 1e-3 * i));
    bool echoed = false;
    while (!echoed) {
      const auto left = kRoundTripTimeout - (Clock::now() - start);
      if (left <= Clock::duration::zero() || ws.Wait(left, &fired) == 0) break;
      if (std::find(fired.begin(), fired.end(), data) == fired.end()) continue;
      cmd_in.Take(&batch, 16);
      for (const auto& c : batch) echoed = echoed || c.tick == i;
    }
    if (!echoed) {
      ++result.timeouts;
      continue;
    }
    if (i >= warmup) {
      result.rtt_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
    }
  }
  stop.Trigger();
  echo.join();
  return result;
}

void PrintSide(const char* name, const RoundTrips& r, bool last) {
  std::printf("  \"%s\": {\"match_ms\": %.1f, \"timeouts\": %d, \"rtt_us\": {\"p50\": %.1f, \"p90\": %.1f, "
              "\"p99\": %.1f}}%s\n",
              name, r.match_ms, r.timeouts, Percentile(r.rtt_us, 0.5), Percentile(r.rtt_us, 0.9),
              Percentile(r.rtt_us, 0.99), last ? "" : ",");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string pki;
    int samples = 5000;
    int warmup = 500;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if ((a == "--samples" || a == "--warmup") && i + 1 < argc) {
        const int v = std::atoi(argv[++i]);
        if (v <= 0) {
          std::fprintf(stderr, "bench_security_roundtrip: %s: must be a positive integer\n", a.c_str());
          return 2;
        }
        (a == "--samples" ? samples : warmup) = v;
      } else if (a == "-h" || a == "--help") {
        std::printf("usage: bench_security_roundtrip PKI_DIR [--samples N] [--warmup N]\n"
                    "PKI_DIR from `quadsmc security init PKI_DIR`. Exit: 0 target met, 1 missed,\n"
                    "2 bad arguments, 3 a round trip never came back.\n");
        return 0;
      } else if (pki.empty() && a.rfind("--", 0) != 0) {
        pki = a;
      } else {
        std::fprintf(stderr, "bench_security_roundtrip: unexpected argument '%s' (see --help)\n", a.c_str());
        return 2;
      }
    }
    if (pki.empty()) {
      std::fprintf(stderr, "bench_security_roundtrip: PKI_DIR missing (see --help)\n");
      return 2;
    }
    std::fprintf(stderr, "bench: security round trip, plain (%d samples)...\n", samples);
    const RoundTrips plain = PingPong(70, "", warmup, samples);
    std::fprintf(stderr, "bench: security round trip, secured (%d samples)...\n", samples);
    const RoundTrips secure = PingPong(72, pki, warmup, samples);
    const double p50_plain = Percentile(plain.rtt_us, 0.5);
    const double p50_secure = Percentile(secure.rtt_us, 0.5);
    const bool met = p50_secure < kTargetSecureP50Us;
    std::printf("{\n");
    PrintSide("plain", plain, false);
    PrintSide("secure", secure, false);
    std::printf("  \"secure_over_plain_p50\": %.2f,\n", p50_plain > 0 ? p50_secure / p50_plain : 0.0);
    std::printf("  \"target\": \"secure p50 < %.0f us\", \"met\": %s\n}\n", kTargetSecureP50Us,
                met ? "true" : "false");
    if (plain.timeouts != 0 || secure.timeouts != 0) return 3;
    return met ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_security_roundtrip: %s\n", e.what());
    return 3;
  }
}
