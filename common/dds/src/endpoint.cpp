// Type-erased implementation of Topic<T>, Writer<T>, Reader<T> (see topic.hpp for the design).
#include "quadsmc/dds/topic.hpp"

#include <dds/dds.h>
#include <dds/ddsi/ddsi_serdata.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <type_traits>


namespace quadsmc::dds {

static_assert(status::kInconsistentTopic == DDS_INCONSISTENT_TOPIC_STATUS);
static_assert(status::kOfferedDeadlineMissed == DDS_OFFERED_DEADLINE_MISSED_STATUS);
static_assert(status::kRequestedDeadlineMissed == DDS_REQUESTED_DEADLINE_MISSED_STATUS);
static_assert(status::kOfferedIncompatibleQos == DDS_OFFERED_INCOMPATIBLE_QOS_STATUS);
static_assert(status::kRequestedIncompatibleQos == DDS_REQUESTED_INCOMPATIBLE_QOS_STATUS);
static_assert(status::kSampleLost == DDS_SAMPLE_LOST_STATUS);
static_assert(status::kSampleRejected == DDS_SAMPLE_REJECTED_STATUS);
static_assert(status::kDataOnReaders == DDS_DATA_ON_READERS_STATUS);
static_assert(status::kDataAvailable == DDS_DATA_AVAILABLE_STATUS);
static_assert(status::kLivelinessLost == DDS_LIVELINESS_LOST_STATUS);
static_assert(status::kLivelinessChanged == DDS_LIVELINESS_CHANGED_STATUS);
static_assert(status::kPublicationMatched == DDS_PUBLICATION_MATCHED_STATUS);
static_assert(status::kSubscriptionMatched == DDS_SUBSCRIPTION_MATCHED_STATUS);


namespace {

// Samples per dds_take call; the pointer and info arrays live on the stack.
constexpr std::size_t kTakeChunk = 32;

// Polls a matched count until it reaches `count`. Discovery is a setup-time event, so a 1 ms
// poll is simpler than borrowing the entity's status mask for a private waitset (that would
// change what the node's own waitset sees).
template <class GetCount>
bool WaitForCount(std::uint32_t count, Duration timeout, GetCount get_count) {
  // Clamp so that kInfinite (Duration::max()) cannot overflow the time point.
  const Duration bounded = std::min<Duration>(timeout, std::chrono::hours(24 * 365));
  const auto deadline = std::chrono::steady_clock::now() + bounded;
  for (;;) {
    if (get_count() >= count) {
      return true;
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      return false;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

}  // namespace

TopicBase::TopicBase(const Participant& participant, const dds_topic_descriptor* descriptor,
                     std::string name, const Qos& qos)
    : name_(std::move(name)) {
  entity_ = Entity(
      Check(dds_create_topic(participant.handle(), descriptor, name_.c_str(), qos.get(), nullptr),
            "dds_create_topic", "topic " + name_));
}

// ----------------------------------------------------------------------------------- writer

WriterBase::WriterBase(const Participant& participant, const TopicBase& topic, const Qos& qos) {
  entity_ =
      Entity(Check(dds_create_writer(participant.handle(), topic.handle(), qos.get(), nullptr),
                   "dds_create_writer", "topic " + topic.name()));
}

void WriterBase::WriteRaw(const void* sample) {
  for (int attempt = 0;; ++attempt) {
    const dds_return_t rc = dds_write(entity_.handle(), sample);
    if (rc == DDS_RETCODE_OK) {
      return;
    }
    // TIMEOUT: a reliable KEEP_ALL writer found its history full for max_blocking_time (slow or
    // lossy reader). Retrying keeps the stream lossless; past the bound the caller must know.
    if (rc == DDS_RETCODE_TIMEOUT && attempt < timeout_retries_) {
      ++timeouts_;
      continue;
    }
    Check(rc, "dds_write",
          rc == DDS_RETCODE_TIMEOUT ? "gave up after " + std::to_string(attempt + 1) + " attempts"
                                    : std::string());
  }
}

void WriterBase::DisposeRaw(const void* sample) {
  Check(dds_dispose(entity_.handle(), sample), "dds_dispose");
}

MatchedStatus WriterBase::PublicationMatched() const {
  dds_publication_matched_status_t s{};
  Check(dds_get_publication_matched_status(entity_.handle(), &s),
        "dds_get_publication_matched_status");
  return {s.total_count, s.total_count_change, s.current_count, s.current_count_change};
}

std::uint32_t WriterBase::MatchedCount() const { return PublicationMatched().current_count; }

IncompatibleQosStatus WriterBase::OfferedIncompatibleQos() const {
  dds_offered_incompatible_qos_status_t s{};
  Check(dds_get_offered_incompatible_qos_status(entity_.handle(), &s),
        "dds_get_offered_incompatible_qos_status");
  return {s.total_count, s.total_count_change, s.last_policy_id};
}

CountStatus WriterBase::LivelinessLost() const {
  dds_liveliness_lost_status_t s{};
  Check(dds_get_liveliness_lost_status(entity_.handle(), &s), "dds_get_liveliness_lost_status");
  return {s.total_count, s.total_count_change};
}

CountStatus WriterBase::OfferedDeadlineMissed() const {
  dds_offered_deadline_missed_status_t s{};
  Check(dds_get_offered_deadline_missed_status(entity_.handle(), &s),
        "dds_get_offered_deadline_missed_status");
  return {s.total_count, s.total_count_change};
}

bool WriterBase::WaitForReaders(std::uint32_t count, Duration timeout) const {
  return WaitForCount(count, timeout, [this] { return MatchedCount(); });
}

// ----------------------------------------------------------------------------------- reader

ReaderBase::ReaderBase(const Participant& participant, const TopicBase& topic, const Qos& qos) {
  entity_ =
      Entity(Check(dds_create_reader(participant.handle(), topic.handle(), qos.get(), nullptr),
                   "dds_create_reader", "topic " + topic.name()));
}

std::size_t ReaderBase::TakeRaw(void* samples, std::size_t size, std::size_t max) {
  auto* const base = static_cast<unsigned char*>(samples);
  std::array<void*, kTakeChunk> ptrs{};
  std::array<dds_sample_info_t, kTakeChunk> infos{};
  std::size_t valid = 0;
  while (valid < max) {
    const std::size_t want = std::min(kTakeChunk, max - valid);
    for (std::size_t i = 0; i < want; ++i) {
      ptrs[i] = base + (valid + i) * size;  // caller memory: no loan, no copy
    }
    const auto n =
        static_cast<std::size_t>(Check(dds_take(entity_.handle(), ptrs.data(), infos.data(), want,
                                                static_cast<std::uint32_t>(want)),
                                       "dds_take"));
    // Pack the valid samples to the front; invalid ones only carry an instance state change.
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) {
        continue;
      }
      if (kept != i) {
        std::memcpy(base + (valid + kept) * size, base + (valid + i) * size, size);
      }
      ++kept;
    }
    invalid_samples_ += n - kept;
    valid += kept;
    if (n < want) {
      break;  // reader drained
    }
  }
  return valid;
}

std::size_t ReaderBase::TakeSerialized(SerializedBatch* out, std::size_t max) {
  if (out->offsets.empty()) out->offsets.push_back(out->bytes.size());
  std::array<ddsi_serdata*, kTakeChunk> sds{};
  std::array<dds_sample_info_t, kTakeChunk> infos{};
  std::size_t valid = 0;
  while (valid < max) {
    const std::size_t want = std::min(kTakeChunk, max - valid);
    const auto n = static_cast<std::size_t>(
        Check(dds_takecdr(entity_.handle(), sds.data(), static_cast<std::uint32_t>(want),
                          infos.data(), DDS_ANY_STATE),
              "dds_takecdr"));
    for (std::size_t i = 0; i < n; ++i) {
      if (infos[i].valid_data) {
        const std::size_t at = out->bytes.size();
        const std::uint32_t size = ddsi_serdata_size(sds[i]);
        out->bytes.resize(at + size);
        ddsi_serdata_to_ser(sds[i], 0, size, out->bytes.data() + at);
        out->offsets.push_back(out->bytes.size());
        out->source_timestamps.push_back(infos[i].source_timestamp);
        ++valid;
      } else {
        ++invalid_samples_;
      }
      ddsi_serdata_unref(sds[i]);
    }
    if (n < want) break;  // reader drained
  }
  return valid;
}

bool ReaderBase::TakeOneRaw(void* sample) {
  for (;;) {
    void* ptr = sample;
    dds_sample_info_t info{};
    const dds_return_t n = Check(dds_take(entity_.handle(), &ptr, &info, 1, 1), "dds_take");
    if (n == 0) {
      return false;
    }
    if (info.valid_data) {
      return true;
    }
    ++invalid_samples_;
  }
}

bool ReaderBase::TakeLatestRaw(void* sample, std::size_t size) {
  bool found = false;
  for (;;) {
    std::array<void*, kTakeChunk> ptrs{};  // null: Cyclone lends its own buffers
    std::array<dds_sample_info_t, kTakeChunk> infos{};
    const auto n = static_cast<std::size_t>(Check(
        dds_take(entity_.handle(), ptrs.data(), infos.data(), kTakeChunk, kTakeChunk), "dds_take"));
    for (std::size_t i = 0; i < n; ++i) {
      if (infos[i].valid_data) {
        std::memcpy(sample, ptrs[i], size);
        found = true;
      } else {
        ++invalid_samples_;
      }
    }
    if (n > 0) {
      Check(dds_return_loan(entity_.handle(), ptrs.data(), static_cast<int32_t>(n)),
            "dds_return_loan");
    }
    if (n < kTakeChunk) {
      return found;
    }
  }
}

MatchedStatus ReaderBase::SubscriptionMatched() const {
  dds_subscription_matched_status_t s{};
  Check(dds_get_subscription_matched_status(entity_.handle(), &s),
        "dds_get_subscription_matched_status");
  return {s.total_count, s.total_count_change, s.current_count, s.current_count_change};
}

std::uint32_t ReaderBase::MatchedCount() const { return SubscriptionMatched().current_count; }

LivelinessChangedStatus ReaderBase::LivelinessChanged() const {
  dds_liveliness_changed_status_t s{};
  Check(dds_get_liveliness_changed_status(entity_.handle(), &s),
        "dds_get_liveliness_changed_status");
  return {s.alive_count, s.not_alive_count, s.alive_count_change, s.not_alive_count_change};
}

IncompatibleQosStatus ReaderBase::RequestedIncompatibleQos() const {
  dds_requested_incompatible_qos_status_t s{};
  Check(dds_get_requested_incompatible_qos_status(entity_.handle(), &s),
        "dds_get_requested_incompatible_qos_status");
  return {s.total_count, s.total_count_change, s.last_policy_id};
}

CountStatus ReaderBase::SampleLost() const {
  dds_sample_lost_status_t s{};
  Check(dds_get_sample_lost_status(entity_.handle(), &s), "dds_get_sample_lost_status");
  return {s.total_count, s.total_count_change};
}

CountStatus ReaderBase::RequestedDeadlineMissed() const {
  dds_requested_deadline_missed_status_t s{};
  Check(dds_get_requested_deadline_missed_status(entity_.handle(), &s),
        "dds_get_requested_deadline_missed_status");
  return {s.total_count, s.total_count_change};
}

bool ReaderBase::WaitForWriters(std::uint32_t count, Duration timeout) const {
  return WaitForCount(count, timeout, [this] { return MatchedCount(); });
}

}  // namespace quadsmc::dds
