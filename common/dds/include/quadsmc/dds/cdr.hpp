#pragma once
/// The serialized form of the wire samples, as a Cyclone DDS writer puts it in an RTPS DATA
/// submessage (XCDR1, little endian: the 4-byte encapsulation header CDR_LE, then the body), for
/// any type with a TopicTraits descriptor (the wire types: quadsmc/msg/topics.hpp).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "quadsmc/dds/topic.hpp"

namespace quadsmc::dds {

/// Type-erased: serializes `sample` of the type described by `desc` into *out (replaced).
void SerializeCdr(const void* sample, const dds_topic_descriptor* desc, std::vector<std::uint8_t>* out);
/// Deserializes an XCDR1 payload (with its encapsulation header) into `sample` after Cyclone's
/// own validation (dds_stream_normalize); false on anything it rejects.
bool DeserializeCdr(const std::uint8_t* data, std::size_t size, const dds_topic_descriptor* desc,
                    void* sample);

template <class Wire>
void ToCdr(const Wire& sample, std::vector<std::uint8_t>* out) {
  static_assert(TopicTraits<Wire>::kIsTopic, "not a wire topic type");
  SerializeCdr(&sample, TopicTraits<Wire>::Descriptor(), out);
}
template <class Wire>
bool FromCdr(const std::uint8_t* data, std::size_t size, Wire* sample) {
  static_assert(TopicTraits<Wire>::kIsTopic, "not a wire topic type");
  return DeserializeCdr(data, size, TopicTraits<Wire>::Descriptor(), sample);
}

}  // namespace quadsmc::dds
