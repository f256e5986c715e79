#pragma once
// Private to record/: the MCAP opcodes and the little-endian encoding helpers of the writer.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace quadsmc::record {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
constexpr std::uint8_t kOpHeader = 0x01, kOpFooter = 0x02, kOpSchema = 0x03, kOpChannel = 0x04,
                       kOpMessage = 0x05, kOpChunk = 0x06, kOpMessageIndex = 0x07,
                       kOpChunkIndex = 0x08, kOpStatistics = 0x0B, kOpSummaryOffset = 0x0E,
                       kOpDataEnd = 0x0F;
constexpr std::size_t kMessageHeader = 1 + 8 + 2 + 4 + 8 + 8;  // opcode, length, fixed fields

template <typename T>
inline void StoreLE(std::uint8_t* p, T v) {
  for (std::size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
template <typename T>
inline T LoadLE(const std::uint8_t* p) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) v = static_cast<T>(v | (static_cast<T>(p[i]) << (8 * i)));
  return v;
}

inline void Append(std::vector<std::uint8_t>* out, const void* data, std::size_t size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  out->insert(out->end(), p, p + size);
}
template <typename T>
inline void PutLE(std::vector<std::uint8_t>* out, T v) {
  std::uint8_t b[sizeof(T)];
  StoreLE(b, v);
  out->insert(out->end(), b, b + sizeof(T));
}
inline void PutU16(std::vector<std::uint8_t>* o, std::uint16_t v) { PutLE(o, v); }
inline void PutU32(std::vector<std::uint8_t>* o, std::uint32_t v) { PutLE(o, v); }
inline void PutU64(std::vector<std::uint8_t>* o, std::uint64_t v) { PutLE(o, v); }
inline void PutString(std::vector<std::uint8_t>* o, const std::string& s) {
  PutU32(o, static_cast<std::uint32_t>(s.size()));
  Append(o, s.data(), s.size());
}

/// Starts a record (opcode + a length placeholder); returns where it starts.
inline std::size_t BeginRecord(std::vector<std::uint8_t>* o, std::uint8_t opcode) {
  const std::size_t at = o->size();
  o->push_back(opcode);
  PutU64(o, 0);
  return at;
}
inline void EndRecord(std::vector<std::uint8_t>* o, std::size_t at) {
  StoreLE(o->data() + at + 1, static_cast<std::uint64_t>(o->size() - at - 9));
}

inline void PutSchema(std::vector<std::uint8_t>* o, std::uint16_t id, const std::string& name,
                      const std::string& encoding, const std::string& data) {
  const std::size_t at = BeginRecord(o, kOpSchema);
  PutU16(o, id);
  PutString(o, name);
  PutString(o, encoding);
  PutString(o, data);  // uint32 length-prefixed bytes
  EndRecord(o, at);
}

inline void PutChannel(std::vector<std::uint8_t>* o, std::uint16_t id, std::uint16_t schema_id,
                       const std::string& topic, const std::string& encoding,
                       const std::map<std::string, std::string>& metadata) {
  const std::size_t at = BeginRecord(o, kOpChannel);
  PutU16(o, id);
  PutU16(o, schema_id);
  PutString(o, topic);
  PutString(o, encoding);
  std::vector<std::uint8_t> map;
  for (const auto& [k, v] : metadata) {
    PutString(&map, k);
    PutString(&map, v);
  }
  PutU32(o, static_cast<std::uint32_t>(map.size()));
  Append(o, map.data(), map.size());
  EndRecord(o, at);
}

}  // namespace quadsmc::record
