#pragma once
/// Communication statuses (DDS spec 2.2.4.1) as plain values, and the status-mask bits used to
/// build status conditions. Bits equal Cyclone's DDS_*_STATUS (checked in endpoint.cpp).
/// Reading a status through a Writer/Reader accessor resets its *_change fields, as in DDS.
#include <cstdint>

namespace quadsmc::dds {

namespace status {
inline constexpr std::uint32_t kInconsistentTopic = 1u << 0;
inline constexpr std::uint32_t kOfferedDeadlineMissed = 1u << 1;
inline constexpr std::uint32_t kRequestedDeadlineMissed = 1u << 2;
inline constexpr std::uint32_t kOfferedIncompatibleQos = 1u << 3;
inline constexpr std::uint32_t kRequestedIncompatibleQos = 1u << 4;
inline constexpr std::uint32_t kSampleLost = 1u << 5;
inline constexpr std::uint32_t kSampleRejected = 1u << 6;
inline constexpr std::uint32_t kDataOnReaders = 1u << 7;
inline constexpr std::uint32_t kDataAvailable = 1u << 8;
inline constexpr std::uint32_t kLivelinessLost = 1u << 9;
inline constexpr std::uint32_t kLivelinessChanged = 1u << 10;
inline constexpr std::uint32_t kPublicationMatched = 1u << 11;
inline constexpr std::uint32_t kSubscriptionMatched = 1u << 12;
}  // namespace status

/// publication_matched (writer) / subscription_matched (reader).
struct MatchedStatus {
  std::uint32_t total_count{0};
  std::int32_t total_count_change{0};
  std::uint32_t current_count{0};  // peers matched now
  std::int32_t current_count_change{0};
};

/// liveliness_changed (reader): writers alive / not alive.
struct LivelinessChangedStatus {
  std::uint32_t alive_count{0};
  std::uint32_t not_alive_count{0};
  std::int32_t alive_count_change{0};
  std::int32_t not_alive_count_change{0};
};

/// offered_/requested_incompatible_qos. last_policy_id is DDS's QosPolicyId (e.g. 2 DURABILITY,
/// 11 RELIABILITY, 25 DATA_REPRESENTATION).
struct IncompatibleQosStatus {
  std::uint32_t total_count{0};
  std::int32_t total_count_change{0};
  std::uint32_t last_policy_id{0};
};

/// sample_lost, liveliness_lost, offered_/requested_deadline_missed: a counter and its change.
struct CountStatus {
  std::uint32_t total_count{0};
  std::int32_t total_count_change{0};
};

}  // namespace quadsmc::dds
