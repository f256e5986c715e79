#pragma once
/// Move-only owner of one Cyclone entity handle. The destructor calls dds_delete and never
/// throws. Deletion in Cyclone is recursive (deleting a participant deletes its topics, readers,
/// writers and conditions), so a child whose parent went first sees BAD_PARAMETER or
/// ALREADY_DELETED from dds_delete: both are expected and ignored.
#include "quadsmc/dds/error.hpp"

namespace quadsmc::dds {

class Entity {
 public:
  Entity() noexcept = default;
  /// Adopts `handle` (deleted on destruction). A handle <= 0 makes an empty Entity.
  explicit Entity(Handle handle) noexcept : handle_(handle > 0 ? handle : 0) {}
  ~Entity() { Reset(); }

  Entity(Entity&& other) noexcept : handle_(other.Release()) {}
  Entity& operator=(Entity&& other) noexcept;
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;

  /// The owned handle, 0 when empty.
  [[nodiscard]] Handle handle() const noexcept { return handle_; }
  [[nodiscard]] bool valid() const noexcept { return handle_ > 0; }
  explicit operator bool() const noexcept { return valid(); }

  /// Deletes the entity now (and, in Cyclone, its children); the Entity becomes empty.
  void Reset() noexcept;
  /// Gives up ownership without deleting; the Entity becomes empty.
  [[nodiscard]] Handle Release() noexcept {
    const Handle h = handle_;
    handle_ = 0;
    return h;
  }

 private:
  Handle handle_{0};
};

}  // namespace quadsmc::dds
