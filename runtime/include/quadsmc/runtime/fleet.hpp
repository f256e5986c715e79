#pragma once
/// Fleets over DDS (docs/fleet.md): what the role processes of a distributed fleet share. One
/// process per role serves every vehicle (a controller: its shard's), so the number of DDS
/// participants does not grow with the fleet. Per step each role writes its vehicles' samples
/// in chunks of kFleetChunk (idl/quadsmc/msg.idl, Fleet*): a step costs a few writes and takes
/// whatever the fleet's size, where one sample per vehicle would cost one write and one take
/// per vehicle and sample. Which vehicles a fleet has, and which shard serves which, is
/// sim/fleet.hpp (DistributedFleet).
#include <cstdint>
#include <vector>

#include "quadsmc/runtime/node.hpp"

namespace quadsmc::runtime {

/// Items per chunk sample (the Fleet* structs' arrays).
constexpr std::int32_t kFleetChunk = 32;

/// Writes the items of one step in chunks: Begin(k), Add per vehicle, End. A chunk goes out as
/// soon as it is full, the last one at End.
template <class Chunk, class Item>
class ChunkWriter {
 public:
  ChunkWriter(dds::Writer<Chunk>* writer, std::int32_t source) : writer_(writer) { chunk_.source = source; }
  void Begin(Tick k, std::int32_t first_part = 0) {
    chunk_.tick = k;
    chunk_.part = first_part;
    chunk_.count = 0;
  }
  void Add(const Item& item) {
    chunk_.items[chunk_.count++] = item;
    if (chunk_.count == kFleetChunk) Flush();
  }
  void End() {
    if (chunk_.count > 0) Flush();
  }
  [[nodiscard]] std::int32_t parts() const { return chunk_.part; }

 private:
  void Flush() {
    writer_->Write(chunk_);
    ++chunk_.part;
    chunk_.count = 0;
  }
  dds::Writer<Chunk>* writer_;
  Chunk chunk_{};
};

/// Takes every chunk that arrived and calls f(chunk) for each valid one; a chunk whose count is
/// outside [0, kFleetChunk] is rejected (counted, never read past its array). Returns the chunks
/// taken. `buf` and `meta` keep their size (16) between calls: a chunk is a few KiB, and
/// resizing the buffer per take would clear it each time.
template <class Chunk, class F>
std::size_t TakeChunks(dds::Reader<Chunk>* reader, std::vector<Chunk>* buf, std::vector<dds::SampleMeta>* meta,
                       std::int64_t* rejected, F f) {
  constexpr std::size_t kTake = 16;
  if (buf->size() != kTake) buf->resize(kTake);
  if (meta->size() != kTake) meta->resize(kTake);
  std::size_t chunks = 0;
  while (true) {
    const std::size_t n = dds::TakeWithMetaRaw(*reader, buf->data(), sizeof(Chunk), kTake, meta->data());
    for (std::size_t i = 0; i < n; ++i) {
      if (!(*meta)[i].valid) continue;
      const Chunk& c = (*buf)[i];
      ++chunks;
      if (c.count < 0 || c.count > kFleetChunk) {
        ++*rejected;
        continue;
      }
      f(c);
    }
    if (n < kTake) return chunks;
  }
}

/// TakeChunks, calling f(item) for each item of each valid chunk.
template <class Chunk, class F>
std::size_t TakeItems(dds::Reader<Chunk>* reader, std::vector<Chunk>* buf, std::vector<dds::SampleMeta>* meta,
                      std::int64_t* rejected, F f) {
  return TakeChunks(reader, buf, meta, rejected, [&](const Chunk& c) {
    for (std::int32_t j = 0; j < c.count; ++j) f(c.items[j]);
  });
}

}  // namespace quadsmc::runtime
