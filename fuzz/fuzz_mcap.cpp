// Fuzz target: untrusted MCAP files through the validating reader (record/, what `quadsmc
// inspect` and the tests read recordings with). The input is the whole file.
//
// Oracles: no sanitizer report (no read outside the buffer, no unbounded allocation: a chunk may
// claim at most kMaxChunkUncompressed bytes); a rejected file has a reason and an offset inside
// the file; an accepted one delivered exactly `messages` messages, each on a channel it defines,
// with per-channel counts that add up, and reads again to the same result.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "quadsmc/record/mcap.hpp"

namespace {

[[noreturn]] void Finding(const char* what) {
  std::fprintf(stderr, "fuzz_mcap: FINDING: %s\n", what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace rec = quadsmc::record;
  std::uint64_t delivered = 0;
  bool unknown_channel = false;
  const rec::ReadResult r = rec::ReadBuffer(data, size, [&](const rec::Channel& ch,
                                                            const rec::MessageView& m) {
    ++delivered;
    if (ch.id != m.channel_id) unknown_channel = true;
    if (m.size > size * 4 + rec::kMaxChunkUncompressed) unknown_channel = true;
  });
  if (!r.ok) {
    if (r.error.empty()) Finding("rejected without a reason");
    if (r.error_offset > size) Finding("error offset past the end of the input");
    return 0;
  }
  if (!r.error.empty()) Finding("accepted with an error text");
  if (delivered != r.messages) Finding("delivered count differs from the result's");
  if (unknown_channel) Finding("a message was delivered with a channel other than its own");
  std::uint64_t sum = 0;
  for (const auto& [id, n] : r.counts) {
    if (r.channels.count(id) == 0) Finding("count for an undefined channel");
    sum += n;
  }
  if (sum != r.messages) Finding("per-channel counts do not add up");
  const rec::ReadResult again = rec::ReadBuffer(data, size);
  if (!again.ok || again.messages != r.messages || again.chunks != r.chunks) {
    Finding("a second read differs");
  }
  return 0;
}
