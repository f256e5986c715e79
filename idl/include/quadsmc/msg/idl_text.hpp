#pragma once
/// The wire contract as text: idl/quadsmc/msg.idl embedded at build time, for recordings whose
/// schemas must travel with the data (MCAP, docs/recording.md), and the IDL name of each type.
#include <string>

#include "quadsmc/msg/topics.hpp"

namespace quadsmc::msg {

/// idl/quadsmc/msg.idl as built: one self-contained OMG IDL text (every struct @final).
const std::string& IdlText();
/// The fully qualified IDL name of a wire type, e.g. "quadsmc::msg::PlantState".
template <class Wire>
std::string IdlTypeName() {
  static_assert(dds::TopicTraits<Wire>::kIsTopic, "not a wire topic type");
  const std::string topic = dds::TopicTraits<Wire>::kName;  // "quadsmc_<Type>"
  return "quadsmc::msg::" + topic.substr(topic.find('_') + 1);
}

}  // namespace quadsmc::msg
