// Fuzz target: raw CDR payloads of every quadsmc topic through Cyclone's own receive-side
// validation and deserialisation (symbols the Debian libddsc exports, though not in its public
// headers): dds_stream_normalize_data (what the receive path applies to untrusted data), then
// dds_istream_init + dds_stream_read into a sample, then our Decode oracle (wire_check.hpp).
//
// Input layout: byte 0 selects the topic (mod 6, msg.idl order) and the validators' receiver
// context ((byte 0 / 6) mod 4, wire_check.hpp); then the serialized payload as
// it travels in an RTPS DATA submessage: a 4-byte encapsulation header (identifier big-endian:
// 0x0000 CDR_BE, 0x0001 CDR_LE, 0x0006 CDR2_BE, 0x0007 CDR2_LE; 2 option bytes) and the body.
// Other identifiers are rejected as Cyclone's serdata would. The body is copied to an 8-byte
// aligned buffer (Cyclone's serdata buffers are aligned; its readers load doubles in place).
//
// Oracles: no sanitizer report inside libddsc or our code; an accepted payload deserialises,
// re-serialises (dds_stream_write, same XCDR version) to bytes that normalise again to the same
// length and read back to a bit-identical sample. Limitation: libddsc itself is not instrumented,
// so coverage guidance only comes from the harness and the codec.
#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>

#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "wire_check.hpp"

namespace {

constexpr const char* kTarget = "fuzz_cdr";
constexpr std::size_t kMaxBody = 1u << 16;
unsigned long g_upstream_xcdr2_overrun = 0;  // inputs hitting the libddsc 0.10.2 bug (Normalize)

void Report() {
  if (g_upstream_xcdr2_overrun > 0) {
    std::fprintf(stderr, "fuzz_cdr: %lu inputs hit the known libddsc 0.10.2 XCDR2 8-byte bounds "
                 "check bug (rejected here, as Cyclone >= 11 does)\n", g_upstream_xcdr2_overrun);
  }
}

const dds_topic_descriptor_t* Descriptor(int type) {
  switch (type) {
    case 0: return &quadsmc_msg_PlantState_desc;
    case 1: return &quadsmc_msg_Reference_desc;
    case 2: return &quadsmc_msg_Disturbance_desc;
    case 3: return &quadsmc_msg_Command_desc;
    case 4: return &quadsmc_msg_Telemetry_desc;
    default: return &quadsmc_msg_Status_desc;
  }
}

// An 8-byte aligned, zero-filled byte buffer with one spare word (see Normalize).
class Aligned {
 public:
  explicit Aligned(std::size_t bytes) : words_((bytes + 7) / 8 + 1, 0) {}
  char* data() { return reinterpret_cast<char*>(words_.data()); }

 private:
  std::vector<std::uint64_t> words_;
};

// dds_stream_normalize_data on a private copy; returns the normalised size or -1 if rejected.
long Normalize(char* buf, std::uint32_t size, bool bswap, std::uint32_t xcdrv,
               const dds_topic_descriptor_t* desc) {
  std::uint32_t off = 0;
  if (dds_stream_normalize_data(buf, &off, size, bswap, xcdrv, desc->m_ops) == nullptr) return -1;
  if (off > size) {
    // Known bug of libddsc 0.10.2 (found by this target, fuzz/regressions/cdr/xcdr2-*): in XCDR2
    // an 8-byte value is 4-aligned and normalize_uint64 bounds-checks only 4 bytes, so a payload
    // whose last double is cut to 4 bytes is accepted with off = size + 4 (and, byte-swapped,
    // 4 bytes past the end are rewritten). Fixed upstream in Cyclone 11.0.0 (commit 9dd9e75,
    // "Fix in cdrstream check_align for XCDR2"); Debian 12 ships 0.10.2. Treated as the fixed
    // library would: rejected. The buffers here have 8 bytes of slack for that write.
    ++g_upstream_xcdr2_overrun;
    return -1;
  }
  return static_cast<long>(off);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  std::atexit(Report);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 5) return 0;
  const int type = data[0] % quadsmc::fuzz::kWireTypes;
  const dds_topic_descriptor_t* desc = Descriptor(type);
  const unsigned identifier = (static_cast<unsigned>(data[1]) << 8) | data[2];
  std::uint32_t xcdrv = 0;
  bool big_endian = false;
  switch (identifier) {
    case 0x0000: xcdrv = DDS_DATA_REPRESENTATION_XCDR1; big_endian = true; break;
    case 0x0001: xcdrv = DDS_DATA_REPRESENTATION_XCDR1; break;
    case 0x0006: xcdrv = DDS_DATA_REPRESENTATION_XCDR2; big_endian = true; break;
    case 0x0007: xcdrv = DDS_DATA_REPRESENTATION_XCDR2; break;
    default: return 0;  // not a representation our @final types accept
  }
  const std::size_t body_size = size - 5 < kMaxBody ? size - 5 : kMaxBody;
  const bool bswap = big_endian != (DDSRT_ENDIAN == DDSRT_BIG_ENDIAN);

  Aligned body(body_size);
  std::memcpy(body.data(), data + 5, body_size);
  const long used = Normalize(body.data(), static_cast<std::uint32_t>(body_size), bswap, xcdrv, desc);
  if (used < 0) return 0;

  Aligned sample(desc->m_size);
  dds_istream_t is;
  dds_istream_init(&is, static_cast<std::uint32_t>(used), body.data(), xcdrv);
  dds_stream_read(&is, sample.data(), desc->m_ops);
  dds_istream_fini(&is);

  quadsmc::fuzz::CheckSample(kTarget, type, sample.data());
  quadsmc::fuzz::CheckValidators(kTarget, type, sample.data(), data[0] / quadsmc::fuzz::kWireTypes);

  // Round trip through Cyclone's writer side (native byte order).
  dds_ostream_t os;
  dds_ostream_init(&os, 0, xcdrv);
  dds_stream_write(&os, sample.data(), desc->m_ops);
  Aligned again_buf(os.m_index);
  if (os.m_index > 0) std::memcpy(again_buf.data(), os.m_buffer, os.m_index);
  const std::uint32_t written = os.m_index;
  dds_ostream_fini(&os);
  const long again_used = Normalize(again_buf.data(), written, false, xcdrv, desc);
  if (again_used != static_cast<long>(written) || again_used != used) {
    quadsmc::fuzz::Finding(kTarget, "re-serialised sample does not normalise to the same size (" +
                                        std::to_string(used) + " -> " + std::to_string(written) +
                                        " -> " + std::to_string(again_used) + ")");
  }
  Aligned again(desc->m_size);
  dds_istream_init(&is, written, again_buf.data(), xcdrv);
  dds_stream_read(&is, again.data(), desc->m_ops);
  dds_istream_fini(&is);
  if (std::memcmp(sample.data(), again.data(), desc->m_size) != 0) {
    quadsmc::fuzz::Finding(kTarget, "sample changed in a write/read round trip");
  }
  dds_stream_free_sample(sample.data(), desc->m_ops);
  dds_stream_free_sample(again.data(), desc->m_ops);
  return 0;
}
