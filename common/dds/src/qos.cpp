#include "quadsmc/dds/qos.hpp"

#include <dds/dds.h>

#include <new>

#include "quadsmc/dds/error.hpp"

namespace quadsmc::dds {

namespace {

dds_duration_t ToDds(Duration d) {
  return d == kInfinite ? DDS_INFINITY : static_cast<dds_duration_t>(d.count());
}

dds_qos_t* CreateQos() {
  dds_qos_t* q = dds_create_qos();
  if (q == nullptr) {
    throw std::bad_alloc();
  }
  return q;
}

}  // namespace

void Qos::Deleter::operator()(dds_qos* qos) const noexcept { dds_delete_qos(qos); }

Qos::Qos() : qos_(CreateQos()) {}

Qos::Qos(const Qos& other) : qos_(CreateQos()) {
  Check(dds_copy_qos(qos_.get(), other.qos_.get()), "dds_copy_qos");
}

Qos& Qos::operator=(const Qos& other) {
  if (this != &other) {
    Qos copy(other);
    qos_ = std::move(copy.qos_);
  }
  return *this;
}

Qos& Qos::Reliable(Duration max_blocking_time) {
  dds_qset_reliability(qos_.get(), DDS_RELIABILITY_RELIABLE, ToDds(max_blocking_time));
  return *this;
}

Qos& Qos::BestEffort() {
  dds_qset_reliability(qos_.get(), DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}

Qos& Qos::KeepLast(std::int32_t depth) {
  dds_qset_history(qos_.get(), DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}

Qos& Qos::KeepAll() {
  dds_qset_history(qos_.get(), DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return *this;
}

Qos& Qos::Volatile() {
  dds_qset_durability(qos_.get(), DDS_DURABILITY_VOLATILE);
  return *this;
}

Qos& Qos::TransientLocal(std::int32_t depth) {
  dds_qset_durability(qos_.get(), DDS_DURABILITY_TRANSIENT_LOCAL);
  dds_qset_durability_service(qos_.get(), 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED,
                              DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED);
  return *this;
}

Qos& Qos::Liveliness(LivelinessKind kind, Duration lease) {
  dds_liveliness_kind_t k = DDS_LIVELINESS_AUTOMATIC;
  switch (kind) {
    case LivelinessKind::kAutomatic:
      k = DDS_LIVELINESS_AUTOMATIC;
      break;
    case LivelinessKind::kManualByParticipant:
      k = DDS_LIVELINESS_MANUAL_BY_PARTICIPANT;
      break;
    case LivelinessKind::kManualByTopic:
      k = DDS_LIVELINESS_MANUAL_BY_TOPIC;
      break;
  }
  dds_qset_liveliness(qos_.get(), k, ToDds(lease));
  return *this;
}

Qos& Qos::Deadline(Duration period) {
  dds_qset_deadline(qos_.get(), ToDds(period));
  return *this;
}

Qos& Qos::ExclusiveOwnership(std::int32_t strength) {
  dds_qset_ownership(qos_.get(), DDS_OWNERSHIP_EXCLUSIVE);
  dds_qset_ownership_strength(qos_.get(), strength);
  return *this;
}

Qos& Qos::SharedOwnership() {
  dds_qset_ownership(qos_.get(), DDS_OWNERSHIP_SHARED);
  return *this;
}

Qos& Qos::ResourceLimits(std::int32_t max_samples, std::int32_t max_instances,
                         std::int32_t max_samples_per_instance) {
  dds_qset_resource_limits(qos_.get(), max_samples, max_instances, max_samples_per_instance);
  return *this;
}

Qos& Qos::AutodisposeUnregistered(bool autodispose) {
  dds_qset_writer_data_lifecycle(qos_.get(), autodispose);
  return *this;
}

Qos& Qos::Partition(const std::string& name) {
  dds_qset_partition1(qos_.get(), name.c_str());
  return *this;
}

Qos& Qos::UserData(const std::string& bytes) {
  dds_qset_userdata(qos_.get(), bytes.data(), bytes.size());
  return *this;
}

}  // namespace quadsmc::dds
