// DDS ping-pong round trip over the quadsmc wrapper. Plain main; prints one JSON object.
//
// The ping side (main thread, participant A) writes a PlantState on "bench_ping" and blocks on a
// waitset until the echo with the same tick arrives on "bench_pong"; the pong side (its own
// thread and participant B) echoes every ping. QoS: reliable, KEEP_LAST 1, both directions.
// Two topologies: "same_domain" (B joins A's domain: Cyclone's in-process delivery) and
// "loopback_udp" (two domains merged on the wire by ExternalDomainId: RTPS over UDP on lo, as
// between two processes). Usage: bench_dds_roundtrip [--samples N] [--warmup N]
//                                                    [--topology same|udp|both]
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/wrapper.hpp"

namespace dds = quadsmc::dds;
namespace msg = quadsmc::msg;
using Clock = std::chrono::steady_clock;
using Sample = quadsmc_msg_PlantState;

namespace {

constexpr std::uint32_t kDomain = 40;
constexpr auto kRoundTripTimeout = std::chrono::seconds(1);
constexpr auto kDiscoveryTimeout = std::chrono::seconds(10);

struct Options {
  int samples{20000};
  int warmup{1000};
  bool same_domain{true};
  bool loopback_udp{true};
};

struct Result {
  std::string topology;
  std::vector<double> rtt_us;
  int timeouts{0};
};

dds::Qos BenchQos() { return dds::Qos().Reliable().KeepLast(1); }

// The pong side: its own participant, echoes pings until `stop` triggers.
void RunPong(const dds::Participant& participant, const dds::GuardCondition& stop) {
  const dds::Topic<Sample> ping_topic(participant, "bench_ping", BenchQos());
  const dds::Topic<Sample> pong_topic(participant, "bench_pong", BenchQos());
  dds::Reader<Sample> ping(participant, ping_topic, BenchQos());
  dds::Writer<Sample> pong(participant, pong_topic, BenchQos());
  dds::WaitSet waitset;
  waitset.AttachReadCondition(ping);
  const dds::Handle stop_handle = waitset.Attach(stop);
  std::vector<dds::Handle> fired;
  fired.reserve(4);
  std::vector<Sample> batch;
  batch.reserve(16);
  for (;;) {
    waitset.Wait(std::chrono::milliseconds(200), &fired);
    if (std::find(fired.begin(), fired.end(), stop_handle) != fired.end()) {
      return;
    }
    ping.Take(&batch, 16);
    for (const Sample& s : batch) {
      pong.Write(s);
    }
  }
}

Result RunPing(const std::string& topology, const dds::Participant& a, const dds::Participant& b,
               const Options& options) {
  Result result;
  result.topology = topology;
  const dds::Topic<Sample> ping_topic(a, "bench_ping", BenchQos());
  const dds::Topic<Sample> pong_topic(a, "bench_pong", BenchQos());
  dds::Writer<Sample> ping(a, ping_topic, BenchQos());
  dds::Reader<Sample> pong(a, pong_topic, BenchQos());

  dds::GuardCondition stop;
  std::exception_ptr pong_error;
  std::thread pong_thread([&] {
    try {
      RunPong(b, stop);
    } catch (...) {
      pong_error = std::current_exception();
    }
  });

  dds::WaitSet waitset;
  const dds::Handle data = waitset.AttachReadCondition(pong);
  std::vector<dds::Handle> fired;
  fired.reserve(2);
  std::vector<Sample> batch;
  batch.reserve(16);
  if (!ping.WaitForReaders(1, kDiscoveryTimeout) || !pong.WaitForWriters(1, kDiscoveryTimeout)) {
    stop.Trigger();
    pong_thread.join();
    throw std::runtime_error(topology + ": ping and pong did not discover each other");
  }

  quadsmc::PlantState state;
  result.rtt_us.reserve(static_cast<std::size_t>(options.samples));
  const int total = options.warmup + options.samples;
  for (int i = 0; i < total && !dds::ShutdownRequested(); ++i) {
    state.tick = i;
    state.x = static_cast<double>(i);
    const Sample sample = msg::Encode(state, 1, 0.0);
    const auto start = Clock::now();
    ping.Write(sample);
    bool echoed = false;
    while (!echoed) {
      const auto left = kRoundTripTimeout - (Clock::now() - start);
      if (left <= Clock::duration::zero() || waitset.Wait(left, &fired) == 0) {
        break;
      }
      if (fired[0] != data) {
        continue;
      }
      pong.Take(&batch, 16);
      for (const Sample& s : batch) {
        echoed = echoed || s.tick == i;
      }
    }
    const auto stop_time = Clock::now();
    if (!echoed) {
      ++result.timeouts;
      continue;
    }
    if (i >= options.warmup) {
      result.rtt_us.push_back(std::chrono::duration<double, std::micro>(stop_time - start).count());
    }
  }
  stop.Trigger();
  pong_thread.join();
  if (pong_error) {
    std::rethrow_exception(pong_error);
  }
  return result;
}

double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) {
    return 0.0;
  }
  // Nearest rank: the smallest value with at least q of the samples at or below it.
  const auto n = static_cast<double>(sorted.size());
  std::size_t rank = static_cast<std::size_t>(q * n + 0.999999);
  rank = std::clamp<std::size_t>(rank, 1, sorted.size());
  return sorted[rank - 1];
}

std::string Json(const Result& r) {
  std::vector<double> sorted = r.rtt_us;
  std::sort(sorted.begin(), sorted.end());
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"topology\": \"%s\", \"round_trips\": %zu, \"timeouts\": %d, "
                "\"min_us\": %.2f, \"median_us\": %.2f, \"p90_us\": %.2f, \"p99_us\": %.2f, "
                "\"p999_us\": %.2f, \"max_us\": %.2f}",
                r.topology.c_str(), sorted.size(), r.timeouts, Percentile(sorted, 0.0),
                Percentile(sorted, 0.5), Percentile(sorted, 0.9), Percentile(sorted, 0.99),
                Percentile(sorted, 0.999), sorted.empty() ? 0.0 : sorted.back());
  return buf;
}

Options Parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--samples" && has_value) {
      o.samples = std::max(1, std::atoi(argv[++i]));
    } else if (arg == "--warmup" && has_value) {
      o.warmup = std::max(0, std::atoi(argv[++i]));
    } else if (arg == "--topology" && has_value) {
      const std::string t = argv[++i];
      o.same_domain = t == "same" || t == "both";
      o.loopback_udp = t == "udp" || t == "both";
      if (!o.same_domain && !o.loopback_udp) {
        throw std::invalid_argument("--topology: expected same, udp or both (got " + t + ")");
      }
    } else {
      throw std::invalid_argument("unknown argument " + arg +
                                  " (usage: [--samples N] [--warmup N] "
                                  "[--topology same|udp|both])");
    }
  }
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Options options = Parse(argc, argv);
    dds::InstallSignalHandlers();
    const std::string tag = "quadsmc-bench-" + std::to_string(static_cast<long>(getpid()));
    std::vector<Result> results;
    if (options.same_domain) {
      auto a = std::make_unique<dds::Participant>(kDomain, dds::LoopbackConfigXml(tag + "-same"));
      auto b = std::make_unique<dds::Participant>(kDomain);  // joins a's domain
      results.push_back(RunPing("same_domain", *a, *b, options));
      b.reset();
      a.reset();
    }
    if (options.loopback_udp) {
      dds::LoopbackOptions lo;
      lo.external_domain_id = static_cast<std::int32_t>(kDomain);
      const dds::Participant a(kDomain + 1, dds::LoopbackConfigXml(tag + "-udp", lo));
      const dds::Participant b(kDomain + 2, dds::LoopbackConfigXml(tag + "-udp", lo));
      results.push_back(RunPing("loopback_udp", a, b, options));
    }
    std::cout << "{\"benchmark\": \"dds_roundtrip\", \"qos\": \"reliable keep_last 1\", "
              << "\"wait\": \"waitset\", \"sample_struct_bytes\": " << sizeof(Sample)
              << ", \"warmup\": " << options.warmup << ", \"results\": [";
    for (std::size_t i = 0; i < results.size(); ++i) {
      std::cout << (i == 0 ? "" : ", ") << Json(results[i]);
    }
    std::cout << "]}\n";
    return EXIT_SUCCESS;
  } catch (const std::exception& e) {
    std::cerr << "bench_dds_roundtrip: " << e.what() << '\n';
    return EXIT_FAILURE;
  }
}
