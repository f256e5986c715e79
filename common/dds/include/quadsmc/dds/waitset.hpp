#pragma once
/// WaitSet, guard conditions and the process shutdown guard (SIGINT/SIGTERM).
///
/// WaitSets and guard conditions are owned by the Cyclone library root (DDS_CYCLONEDDS_HANDLE),
/// so entities of any participant and the process-wide shutdown guard can be attached to one
/// WaitSet. Wait() reports the handles of the triggered attachments: the read-condition handle
/// returned by AttachReadCondition, the entity handle for status conditions, the guard handle.
///
/// Node loop:
///   dds::InstallSignalHandlers();
///   dds::WaitSet ws;  const auto data = ws.AttachReadCondition(reader);  ws.AttachShutdown();
///   while (!dds::ShutdownRequested()) { ws.Wait(timeout, &fired); ... reader.Take(...); }
#include <cstddef>
#include <vector>

#include "quadsmc/dds/entity.hpp"
#include "quadsmc/dds/qos.hpp"
#include "quadsmc/dds/topic.hpp"

namespace quadsmc::dds {

/// A manually triggered condition. Trigger() is thread-safe but not async-signal-safe.
class GuardCondition {
 public:
  GuardCondition();
  void Trigger();
  void Reset();
  [[nodiscard]] bool triggered() const;
  [[nodiscard]] Handle handle() const noexcept { return entity_.handle(); }

 private:
  Entity entity_;
};

class WaitSet {
 public:
  /// Throws Error (dds_create_waitset).
  WaitSet();

  /// Attaches a read condition that stays triggered while `reader` holds any sample (valid or
  /// not); returns the condition handle (owned by this WaitSet and by the reader).
  Handle AttachReadCondition(const ReaderBase& reader);
  /// Enables `status_mask` (status::k* bits) on `entity` and attaches its status condition;
  /// returns `entity`. Reading the status (e.g. MatchedCount()) clears the trigger.
  Handle AttachStatusCondition(Handle entity, std::uint32_t status_mask);
  /// Attaches `guard` (which must outlive the attachment or be detached first).
  Handle Attach(const GuardCondition& guard);
  /// Attaches the process shutdown guard (see InstallSignalHandlers); returns its handle.
  Handle AttachShutdown();
  /// Detaches a handle returned by one of the Attach calls.
  void Detach(Handle attached);

  /// Blocks until an attachment triggers or `timeout` passes. Fills *triggered with the
  /// triggered handles (empty on timeout) and returns their number. Allocation-free once
  /// triggered->capacity() >= the number of attachments.
  std::size_t Wait(Duration timeout, std::vector<Handle>* triggered);
  /// Same, returning the triggered handles.
  [[nodiscard]] std::vector<Handle> Wait(Duration timeout);

  [[nodiscard]] Handle handle() const noexcept { return waitset_.handle(); }
  [[nodiscard]] std::size_t attached() const noexcept { return attached_.size(); }

 private:
  Entity waitset_;                       // parent of nothing, but observes everything below
  std::vector<Entity> read_conditions_;  // children of the readers; deleted before waitset_
  std::vector<Handle> attached_;
};

/// Installs SIGINT and SIGTERM handlers (idempotent). The first signal sets ShutdownRequested()
/// and triggers the shutdown guard (via a self-pipe and a watcher thread, because
/// dds_set_guardcondition is not async-signal-safe); a second signal kills the process with
/// the default action. Throws Error / std::system_error.
void InstallSignalHandlers();
/// True once a handled signal arrived or RequestShutdown() was called.
[[nodiscard]] bool ShutdownRequested() noexcept;
/// Requests shutdown from ordinary code (thread-safe): sets the flag, triggers the guard.
void RequestShutdown();
/// Clears the request and the guard (tests; a supervisor that restarts a loop).
void ClearShutdownRequest();
/// The process shutdown guard condition, created on first use.
[[nodiscard]] Handle ShutdownGuard();

}  // namespace quadsmc::dds
