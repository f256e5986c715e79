#include "quadsmc/dds/entity.hpp"

#include <dds/dds.h>

#include <cstdio>

namespace quadsmc::dds {

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    Reset();
    handle_ = other.Release();
  }
  return *this;
}

void Entity::Reset() noexcept {
  if (handle_ <= 0) {
    return;
  }
  const dds_return_t rc = dds_delete(handle_);
  // A parent deleted first took this entity with it: BAD_PARAMETER (handle gone) or
  // ALREADY_DELETED (deletion in progress) are the normal outcome, not errors.
  if (rc < 0 && rc != DDS_RETCODE_BAD_PARAMETER && rc != DDS_RETCODE_ALREADY_DELETED) {
    std::fprintf(stderr, "quadsmc::dds: dds_delete(%d): %s\n", static_cast<int>(handle_),
                 dds_strretcode(-rc));
  }
  handle_ = 0;
}

}  // namespace quadsmc::dds
