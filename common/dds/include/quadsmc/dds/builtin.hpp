#pragma once
/// Introspection for monitoring tools (quadsmc list/status/top/echo/hz/doctor): the built-in
/// discovery topics (DCPSParticipant, DCPSPublication, DCPSSubscription) as plain values, the
/// offered/requested QoS of every endpoint and the DDS request/offered compatibility rules, and
/// takes that keep the sample info (source timestamp, instance state, publication handle).
/// No Cyclone header is included here; builtin.cpp is the only place that sees dds/dds.h.
#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "quadsmc/dds/participant.hpp"
#include "quadsmc/dds/qos.hpp"
#include "quadsmc/dds/topic.hpp"

namespace quadsmc::dds {

/// dds_instance_handle_t: a process-local id of an instance (also of a discovered endpoint).
using InstanceHandle = std::uint64_t;

/// A DDS GUID: 12 bytes of participant prefix + 4 bytes of entity id.
struct Guid {
  std::array<std::uint8_t, 16> v{};
  /// The participant's GUID (same prefix, entity id 0x000001c1).
  [[nodiscard]] Guid Participant() const;
  /// "0110f3a2:9c4d1e02:7b6a0011:000001c1".
  [[nodiscard]] std::string ToString() const;
  friend bool operator<(const Guid& a, const Guid& b) { return a.v < b.v; }
  friend bool operator==(const Guid& a, const Guid& b) { return a.v == b.v; }
  friend bool operator!=(const Guid& a, const Guid& b) { return a.v != b.v; }
};

/// The policies an endpoint offers (writer) or requests (reader), as discovered. Durations in
/// wall-clock ns; kInfinite (Duration::max()) means infinite.
struct QosView {
  enum class Reliability { kBestEffort = 0, kReliable = 1 };
  enum class Durability { kVolatile = 0, kTransientLocal = 1, kTransient = 2, kPersistent = 3 };
  enum class History { kKeepLast = 0, kKeepAll = 1 };
  enum class Ownership { kShared = 0, kExclusive = 1 };
  enum class Liveliness { kAutomatic = 0, kManualByParticipant = 1, kManualByTopic = 2 };
  enum class DestinationOrder { kByReception = 0, kBySource = 1 };
  enum class AccessScope { kInstance = 0, kTopic = 1, kGroup = 2 };

  Reliability reliability{Reliability::kBestEffort};
  Duration max_blocking_time{0};
  Durability durability{Durability::kVolatile};
  History history{History::kKeepLast};
  std::int32_t depth{1};
  Duration deadline{kInfinite};
  Duration latency_budget{0};
  Ownership ownership{Ownership::kShared};
  std::int32_t ownership_strength{0};
  Liveliness liveliness{Liveliness::kAutomatic};
  Duration lease{kInfinite};
  DestinationOrder destination_order{DestinationOrder::kByReception};
  AccessScope access_scope{AccessScope::kInstance};
  bool coherent_access{false};
  bool ordered_access{false};
  std::vector<std::string> partitions;           // empty: the default partition ""
  std::vector<std::int16_t> data_representation;  // 0 XCDR1, 1 XML, 2 XCDR2; empty: XCDR1
  std::string user_data;                          // USER_DATA bytes ("" when none)

  /// The DDS defaults of a writer (reliable, 100 ms blocking) or of a reader (best effort).
  static QosView Defaults(bool writer);
  /// The effective policies of `qos` for a writer or a reader (unset policies: the defaults).
  static QosView Of(const Qos& qos, bool writer);
  /// "reliable keep-all volatile deadline=inf liveliness=automatic/inf shared".
  [[nodiscard]] std::string Describe() const;
};

/// One reason why a writer offering `offered` does not match a reader requesting `requested`.
struct QosConflict {
  std::string policy;     // "RELIABILITY", "DURABILITY", "DEADLINE", ...
  std::uint32_t policy_id{0};  // DDS QosPolicyId (11 RELIABILITY, 2 DURABILITY, 4 DEADLINE, ...)
  std::string offered;    // e.g. "BEST_EFFORT"
  std::string requested;  // e.g. "RELIABLE"
  std::string rule;       // e.g. "offered kind must be >= requested"
};

/// Every request/offered incompatibility (DDS 1.4 2.2.3 "RxO") between a writer and a reader,
/// plus partitions that do not intersect and data representations the reader does not accept.
/// Empty: they match (when topic and type names agree).
[[nodiscard]] std::vector<QosConflict> Incompatibilities(const QosView& offered,
                                                         const QosView& requested);
/// The name of a DDS QosPolicyId (e.g. 2 -> "DURABILITY"), "policy N" when unknown.
[[nodiscard]] std::string QosPolicyName(std::uint32_t policy_id);
/// "10 ms", "1.5 s", "inf".
[[nodiscard]] std::string FormatDuration(Duration d);

/// A participant of the domain (DCPSParticipant), with Cyclone's standard properties.
struct ParticipantInfo {
  Guid guid;
  InstanceHandle handle{0};
  std::map<std::string, std::string> properties;  // __Hostname, __ProcessName, __Pid, ...
  std::string host;      // __Hostname ("" when absent)
  std::string process;   // __ProcessName
  std::int32_t pid{-1};  // __Pid (-1 when absent)
  std::string addresses; // __NetworkAddresses (locators), e.g. "udp/127.0.0.1:7410@1"
  std::int64_t first_seen_ns{0};  // local wall clock
};

/// A writer (DCPSPublication) or reader (DCPSSubscription) of the domain.
struct EndpointInfo {
  Guid guid;
  Guid participant;
  InstanceHandle handle{0};
  InstanceHandle participant_handle{0};
  std::string topic;
  std::string type;
  QosView qos;
  bool writer{false};
  std::int64_t first_seen_ns{0};
};

/// Readers of the three built-in discovery topics on `participant`, and the cache they fill.
/// Poll() takes what arrived; disposed/unregistered instances (a participant left, its lease
/// expired, an endpoint was deleted) are removed. Includes this participant's own entities
/// (compare with self()).
class Discovery {
 public:
  explicit Discovery(const Participant& participant);
  /// Takes new samples; true when the cache changed.
  bool Poll();
  [[nodiscard]] const std::map<Guid, ParticipantInfo>& participants() const noexcept {
    return participants_;
  }
  [[nodiscard]] const std::map<Guid, EndpointInfo>& writers() const noexcept { return writers_; }
  [[nodiscard]] const std::map<Guid, EndpointInfo>& readers() const noexcept { return readers_; }
  /// This process's participant GUID.
  [[nodiscard]] const Guid& self() const noexcept { return self_; }
  /// Wall clock (ns) of the last change of the cache.
  [[nodiscard]] std::int64_t last_change_ns() const noexcept { return last_change_ns_; }
  /// Handles of the three readers (for a WaitSet), participant/publication/subscription.
  [[nodiscard]] std::array<Handle, 3> reader_handles() const noexcept;

 private:
  bool PollParticipants();
  bool PollEndpoints(Handle reader, bool writer, std::map<Guid, EndpointInfo>* into);
  Guid self_;
  Entity participant_reader_;
  Entity publication_reader_;
  Entity subscription_reader_;
  std::map<Guid, ParticipantInfo> participants_;
  std::map<Guid, EndpointInfo> writers_;
  std::map<Guid, EndpointInfo> readers_;
  std::map<InstanceHandle, Guid> handle_to_guid_;
  std::int64_t last_change_ns_{0};
};

/// The GUID of an entity (participant, reader, writer).
[[nodiscard]] Guid GuidOf(Handle entity);

/// The local wall clock as DDS stamps it (dds_time(): ns since the Unix epoch).
[[nodiscard]] std::int64_t WallClockNs();

/// What dds_take reports besides the data.
struct SampleMeta {
  enum class State { kAlive = 0, kDisposed = 1, kNoWriters = 2 };
  bool valid{false};              // false: only an instance state change (no data)
  State state{State::kAlive};
  std::int64_t source_ns{0};      // the writer's wall clock at write time
  std::int64_t received_ns{0};    // local wall clock when taken
  InstanceHandle instance{0};
  InstanceHandle publication{0};  // the writer (see MatchedWriter)
};

/// Takes up to `max` samples (valid or not) with their info. For invalid samples only the key
/// fields of the sample are meaningful. Typed form below.
std::size_t TakeWithMetaRaw(const ReaderBase& reader, void* samples, std::size_t size,
                            std::size_t max, SampleMeta* meta);

template <class T>
std::size_t TakeWithMeta(const Reader<T>& reader, std::vector<T>* samples,
                         std::vector<SampleMeta>* meta, std::size_t max) {
  static_assert(std::is_trivially_copyable_v<T>, "wire types are fixed-size C structs");
  samples->resize(max);
  meta->resize(max);
  const std::size_t n = TakeWithMetaRaw(reader, samples->data(), sizeof(T), max, meta->data());
  samples->resize(n);
  meta->resize(n);
  return n;
}

/// USER_DATA of the monitoring tools' readers (quadsmc list/status/top/echo/hz/doctor): a
/// process's start-up handshake does not count them as the readers it waits for, so a tool
/// that subscribes early cannot stand in for a missing role.
inline constexpr const char* kToolUserData = "quadsmc-tool";

/// USER_DATA of the readers of the recorder a launch starts (`launch --record`): the roles are
/// told how many to wait for (--recorders N), so the recording holds the run from step 0.
inline constexpr const char* kRecorderUserData = "quadsmc-recorder";

/// Readers matched with `writer` now, except the tools' and the launch recorder's.
[[nodiscard]] std::uint32_t MatchedRoleReaders(const WriterBase& writer);
/// Readers matched with `writer` now whose USER_DATA is exactly `user_data`.
[[nodiscard]] std::uint32_t MatchedReadersWith(const WriterBase& writer, const char* user_data);

/// The participants of the readers matched with `writer` now (tools' readers included).
[[nodiscard]] std::vector<Guid> MatchedReaderParticipants(const WriterBase& writer);

/// The discovered data of a writer matched with `reader` (by a SampleMeta::publication handle),
/// or nullopt when it is no longer matched.
[[nodiscard]] std::optional<EndpointInfo> MatchedWriter(const ReaderBase& reader,
                                                        InstanceHandle publication);

}  // namespace quadsmc::dds
