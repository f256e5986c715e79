// The MCAP writer (record/) on small messages: 100-byte payloads on 5 channels, chunked and
// indexed as run.mcap is (1 MiB chunks), zstd level 1 or uncompressed, to a file in /tmp.
// The figure is the payload rate (bytes_per_second); bench/mcap.sh compares the zstd one with
// the 50 MB/s target. The data is a slowly varying series, as telemetry is (compressible).
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "quadsmc/record/mcap.hpp"

namespace {

namespace rec = quadsmc::record;

void Run(benchmark::State& state, rec::Compression c) {
  const std::size_t kSize = static_cast<std::size_t>(state.range(0));
  constexpr int kMessages = 200000;
  const std::string path = "/tmp/quadsmc_bench_mcap_" + std::to_string(::getpid()) + ".mcap";
  std::vector<std::uint8_t> payload(kSize);
  std::uint64_t bytes = 0;
  for (auto _ : state) {
    rec::Writer w;
    rec::WriterOptions o;
    o.compression = c;
    w.Open(path, o);
    std::uint16_t ch[5];
    for (int i = 0; i < 5; ++i) {
      const auto s = w.AddSchema("bench::T" + std::to_string(i), "omgidl", "module bench {};");
      ch[i] = w.AddChannel(s, "topic" + std::to_string(i), "cdr");
    }
    for (int k = 0; k < kMessages; ++k) {
      const double v = 1.0 + 1e-6 * k;  // a slowly varying value in every 8 bytes
      for (std::size_t b = 0; b + 8 <= kSize; b += 8) std::memcpy(payload.data() + b, &v, 8);
      w.Write(ch[k % 5], static_cast<std::uint32_t>(k / 5 + 1), 1000000ull * static_cast<std::uint64_t>(k / 5),
              1000000ull * static_cast<std::uint64_t>(k / 5), payload.data(), payload.size());
    }
    w.Close();
    bytes += static_cast<std::uint64_t>(kMessages) * kSize;
    state.counters["file_MB"] = static_cast<double>(w.BytesWritten()) / 1e6;
  }
  std::remove(path.c_str());
  state.SetBytesProcessed(static_cast<std::int64_t>(bytes));
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()) * kMessages);
}

void BM_McapWriterZstd(benchmark::State& state) { Run(state, rec::Compression::kZstd); }
void BM_McapWriterUncompressed(benchmark::State& state) { Run(state, rec::Compression::kNone); }

BENCHMARK(BM_McapWriterZstd)->Arg(100)->Unit(benchmark::kMillisecond)->MinTime(1.0)->UseRealTime();
BENCHMARK(BM_McapWriterUncompressed)->Arg(100)->Unit(benchmark::kMillisecond)->MinTime(1.0)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
