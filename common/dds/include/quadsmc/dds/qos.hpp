#pragma once
/// Composable QoS value over Cyclone's dds_qos_t, e.g.
///   Qos().Reliable().KeepAll()                      (lossless stream)
///   Qos().Reliable().KeepLast(1)                    (lockstep state/commands, B5)
///   Qos().Reliable().TransientLocal(1).KeepLast(1)  (latest value for late joiners)
/// Each setter overwrites the policy it names and returns *this. A default Qos sets no policy,
/// so Cyclone's defaults apply. Durations are wall-clock; kInfinite means "no limit".
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

struct dds_qos;  // Cyclone's dds_qos_t (dds/ddsc/dds_public_qosdefs.h), opaque here

namespace quadsmc::dds {

/// A wall-clock duration for QoS and waits [ns].
using Duration = std::chrono::nanoseconds;
/// DDS_INFINITY.
inline constexpr Duration kInfinite = Duration::max();
/// DDS_LENGTH_UNLIMITED, for resource limits.
inline constexpr std::int32_t kUnlimited = -1;

enum class LivelinessKind { kAutomatic, kManualByParticipant, kManualByTopic };

class Qos {
 public:
  Qos();
  Qos(const Qos& other);
  Qos& operator=(const Qos& other);
  Qos(Qos&&) noexcept = default;
  Qos& operator=(Qos&&) noexcept = default;
  ~Qos() = default;

  /// RELIABLE; a writer blocks at most `max_blocking_time` on a full history (then dds_write
  /// returns TIMEOUT, which Writer::Write retries a bounded number of times).
  Qos& Reliable(Duration max_blocking_time = std::chrono::milliseconds(100));
  Qos& BestEffort();
  /// KEEP_LAST `depth` (> 0) per instance.
  Qos& KeepLast(std::int32_t depth);
  Qos& KeepAll();
  Qos& Volatile();
  /// TRANSIENT_LOCAL durability; a late-joining reliable reader gets the last `depth` samples
  /// per instance (Cyclone takes that depth from durability_service, not from the history).
  Qos& TransientLocal(std::int32_t depth = 1);
  /// Liveliness kind and lease (writer offers, reader requests: reader lease >= writer lease).
  Qos& Liveliness(LivelinessKind kind, Duration lease);
  /// Deadline period between samples of an instance (writer offers <= reader requests).
  Qos& Deadline(Duration period);
  /// EXCLUSIVE ownership; `strength` matters on writers only (the strongest live writer owns).
  Qos& ExclusiveOwnership(std::int32_t strength = 0);
  Qos& SharedOwnership();
  /// Resource limits; kUnlimited for no limit.
  Qos& ResourceLimits(std::int32_t max_samples, std::int32_t max_instances,
                      std::int32_t max_samples_per_instance);
  /// Writer data lifecycle: when false, a vanished writer leaves instances NOT_ALIVE_NO_WRITERS
  /// instead of NOT_ALIVE_DISPOSED, so "died" can be told from "disposed".
  Qos& AutodisposeUnregistered(bool autodispose);
  /// A single partition name.
  Qos& Partition(const std::string& name);
  /// USER_DATA: bytes the endpoint carries in discovery (the monitoring tools mark their readers
  /// with kToolUserData, builtin.hpp).
  Qos& UserData(const std::string& bytes);

  /// The underlying dds_qos_t; null only in a moved-from Qos (then Cyclone's defaults apply).
  [[nodiscard]] const dds_qos* get() const noexcept { return qos_.get(); }

 private:
  struct Deleter {
    void operator()(dds_qos* qos) const noexcept;
  };
  std::unique_ptr<dds_qos, Deleter> qos_;
};

}  // namespace quadsmc::dds
