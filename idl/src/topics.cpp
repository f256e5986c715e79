// The descriptors of the wire topics (quadsmc/msg/topics.hpp), from the idlc-generated C.
#include "quadsmc/msg/topics.hpp"

#include <type_traits>

namespace quadsmc::dds {

#define QUADSMC_DDS_DESCRIPTOR(Type)                 \
  static_assert(std::is_trivially_copyable_v<Type>); \
  const dds_topic_descriptor* TopicTraits<Type>::Descriptor() noexcept { return &Type##_desc; }
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_PlantState)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_Reference)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_Disturbance)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_Command)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_Telemetry)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_Status)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_SwapRequest)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_SwapResult)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_ParamRequest)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_ParamChange)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_ParamResult)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_AgentRequest)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_AgentReport)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_ControlRequest)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_ControlResult)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_FleetPlantState)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_FleetReference)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_FleetDisturbance)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_FleetCommand)
QUADSMC_DDS_DESCRIPTOR(quadsmc_msg_FleetTelemetry)
#undef QUADSMC_DDS_DESCRIPTOR

}  // namespace quadsmc::dds
