// XCDR1 payloads of the wire samples through Cyclone's own CDR stream code (the code its writers
// and readers run), and the embedded IDL text (quadsmc/dds/cdr.hpp).
#include "quadsmc/dds/cdr.hpp"

#include <dds/dds.h>
#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata_default.h>

#include <cstring>
#include <map>

namespace quadsmc::dds {

namespace {

constexpr std::uint8_t kCdrLe[2] = {0x00, 0x01};  // encapsulation identifier CDR_LE (big endian)
constexpr std::uint8_t kCdrBe[2] = {0x00, 0x00};

// What Cyclone's writer does with a sample of this type in XCDR1 (dds_stream_write_sample): when
// the type's memory layout is its CDR layout (as for most of our @final fixed-size structs), it
// copies the sample's bytes as they are, alignment padding included; otherwise it writes field
// by field (zero padding). 0: field by field; else the number of bytes copied.
std::size_t CopySize(const dds_topic_descriptor* desc) {
  ddsi_sertype_default_desc d{};
  d.size = desc->m_size;
  d.align = desc->m_align;
  d.flagset = desc->m_flagset;
  d.ops.nops = dds_stream_countops(desc->m_ops, desc->m_nkeys, desc->m_keys);
  d.ops.ops = const_cast<std::uint32_t*>(desc->m_ops);
  return dds_stream_check_optimize(&d, DDS_DATA_REPRESENTATION_XCDR1);
}

}  // namespace

void SerializeCdr(const void* sample, const dds_topic_descriptor* desc, std::vector<std::uint8_t>* out) {
  thread_local std::map<const dds_topic_descriptor*, std::size_t> copy_sizes;
  auto it = copy_sizes.find(desc);
  if (it == copy_sizes.end()) it = copy_sizes.emplace(desc, CopySize(desc)).first;
  dds_ostream_t os;
  dds_ostream_init(&os, 0, DDS_DATA_REPRESENTATION_XCDR1);
  if (it->second == 0) dds_stream_write(&os, static_cast<const char*>(sample), desc->m_ops);
  const char* body = it->second == 0 ? reinterpret_cast<const char*>(os.m_buffer)
                                     : static_cast<const char*>(sample);
  const std::uint32_t body_size = it->second == 0 ? os.m_index : static_cast<std::uint32_t>(it->second);
  // As Cyclone's serdata: the body padded to a multiple of 4, the padding count in the options.
  const std::uint32_t pad = (4u - (body_size % 4u)) % 4u;
  out->resize(4 + body_size + pad);
  (*out)[0] = DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN ? kCdrLe[0] : kCdrBe[0];
  (*out)[1] = DDSRT_ENDIAN == DDSRT_LITTLE_ENDIAN ? kCdrLe[1] : kCdrBe[1];
  (*out)[2] = 0;
  (*out)[3] = static_cast<std::uint8_t>(pad);
  if (body_size > 0) std::memcpy(out->data() + 4, body, body_size);
  std::memset(out->data() + 4 + body_size, 0, pad);
  dds_ostream_fini(&os);
}

bool DeserializeCdr(const std::uint8_t* data, std::size_t size, const dds_topic_descriptor* desc,
                    void* sample) {
  if (size < 4 || size > (1u << 20)) return false;
  bool big_endian;
  if (data[0] == kCdrLe[0] && data[1] == kCdrLe[1]) {
    big_endian = false;
  } else if (data[0] == kCdrBe[0] && data[1] == kCdrBe[1]) {
    big_endian = true;
  } else {
    return false;  // XCDR2 or anything else: not what a @final XCDR1 writer sends
  }
  const std::uint32_t pad = data[3] & 3u;
  if (size - 4 < pad) return false;
  const auto body = static_cast<std::uint32_t>(size - 4 - pad);
  // An 8-byte aligned private copy (the stream code loads doubles in place, and normalises by
  // swapping in place), with a spare word.
  std::vector<std::uint64_t> words(body / 8 + 2, 0);
  char* buf = reinterpret_cast<char*>(words.data());
  std::memcpy(buf, data + 4, body);
  std::uint32_t off = 0;
  const bool bswap = big_endian != (DDSRT_ENDIAN == DDSRT_BIG_ENDIAN);
  if (dds_stream_normalize_data(buf, &off, body, bswap, DDS_DATA_REPRESENTATION_XCDR1,
                                desc->m_ops) == nullptr || off > body) {
    return false;
  }
  dds_istream_t is;
  dds_istream_init(&is, off, buf, DDS_DATA_REPRESENTATION_XCDR1);
  std::memset(sample, 0, desc->m_size);
  dds_stream_read(&is, static_cast<char*>(sample), desc->m_ops);
  dds_istream_fini(&is);
  return true;
}

}  // namespace quadsmc::dds
