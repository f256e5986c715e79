#include "quadsmc/recorder/play.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "quadsmc/dds/cdr.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/participant.hpp"
#include "quadsmc/dds/topic.hpp"
#include "quadsmc/dds/waitset.hpp"
#include "quadsmc/record/mcap.hpp"
#include "quadsmc/recorder/recorder.hpp"

namespace quadsmc::recorder {

namespace {

struct Sample {
  Topic topic;
  std::uint64_t log_time;
  std::vector<std::uint8_t> cdr;
};

// A writer of one topic that takes serialized samples (deserialized by Cyclone's own stream
// code, then written: the same payload goes out again).
class AnyWriter {
 public:
  virtual ~AnyWriter() = default;
  virtual bool Write(const std::vector<std::uint8_t>& cdr) = 0;
  virtual std::uint32_t Matched() const = 0;
};

template <class Wire>
class TypedWriter final : public AnyWriter {
 public:
  TypedWriter(const dds::Participant& p, const dds::Qos& qos) : topic_(p), writer_(p, topic_, qos) {}
  bool Write(const std::vector<std::uint8_t>& cdr) override {
    Wire w;
    if (!dds::FromCdr(cdr.data(), cdr.size(), &w)) return false;
    writer_.Write(w);
    return true;
  }
  std::uint32_t Matched() const override { return writer_.MatchedCount(); }

 private:
  dds::Topic<Wire> topic_;
  dds::Writer<Wire> writer_;
};

std::unique_ptr<AnyWriter> MakeWriter(Topic t, const dds::Participant& p) {
  const dds::Qos data = dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll();
  const dds::Qos status = dds::Qos().Reliable().TransientLocal(1).KeepLast(1);
  switch (t) {
    case Topic::kPlantState: return std::make_unique<TypedWriter<quadsmc_msg_PlantState>>(p, data);
    case Topic::kReference: return std::make_unique<TypedWriter<quadsmc_msg_Reference>>(p, data);
    case Topic::kDisturbance: return std::make_unique<TypedWriter<quadsmc_msg_Disturbance>>(p, data);
    case Topic::kCommand: return std::make_unique<TypedWriter<quadsmc_msg_Command>>(p, data);
    case Topic::kTelemetry: return std::make_unique<TypedWriter<quadsmc_msg_Telemetry>>(p, data);
    case Topic::kStatus: return std::make_unique<TypedWriter<quadsmc_msg_Status>>(p, status);
    case Topic::kSwapRequest: return std::make_unique<TypedWriter<quadsmc_msg_SwapRequest>>(p, data);
    case Topic::kSwapResult: return std::make_unique<TypedWriter<quadsmc_msg_SwapResult>>(p, data);
    case Topic::kParamRequest: return std::make_unique<TypedWriter<quadsmc_msg_ParamRequest>>(p, data);
    case Topic::kParamChange: return std::make_unique<TypedWriter<quadsmc_msg_ParamChange>>(p, data);
    case Topic::kParamResult: return std::make_unique<TypedWriter<quadsmc_msg_ParamResult>>(p, data);
  }
  return nullptr;
}

std::string FreshTag() {
  std::random_device rd;
  char buf[64];
  std::snprintf(buf, sizeof buf, "quadsmc-play-%d-%08x", static_cast<int>(::getpid()), rd());
  return buf;
}

}  // namespace

int Play(const PlayArgs& a, std::ostream& out, std::ostream& err) {
  if (!(a.rate >= 0) || !(a.start_s >= 0)) {
    err << "quadsmc play: --rate and --start must be >= 0\n";
    return 2;
  }
  std::vector<Topic> wanted;
  for (const std::string& name : a.topics) {
    Topic t{};
    if (!TopicOf(name, &t)) {
      err << "quadsmc play: --topics: unknown topic '" << name << "'\n";
      return 2;
    }
    wanted.push_back(t);
  }
  std::vector<Sample> samples;
  std::map<Topic, std::uint64_t> counts;
  const record::ReadResult r = record::ReadFile(a.file, [&](const record::Channel& ch,
                                                            const record::MessageView& m) {
    Topic t{};
    if (!TopicOf(ch.topic, &t)) return;  // a channel that is not one of ours
    if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), t) == wanted.end()) return;
    samples.push_back({t, m.log_time, std::vector<std::uint8_t>(m.data, m.data + m.size)});
    ++counts[t];
  });
  if (!r.ok) {
    err << "quadsmc play: " << a.file << ": invalid MCAP at byte " << r.error_offset << ": "
        << r.error << '\n';
    return 2;
  }
  for (const Topic t : wanted) {
    if (counts.count(t) == 0) {
      err << "quadsmc play: " << a.file << " has no " << TopicName(t) << " messages\n";
      return 2;
    }
  }
  if (samples.empty()) {
    err << "quadsmc play: " << a.file << " has no messages of the quadsmc topics\n";
    return 2;
  }
  // File order is log-time order per chunk; sort stably for files written otherwise.
  std::stable_sort(samples.begin(), samples.end(),
                   [](const Sample& x, const Sample& y) { return x.log_time < y.log_time; });
  const std::uint64_t t0 = samples.front().log_time + static_cast<std::uint64_t>(a.start_s * 1e9);

  dds::InstallSignalHandlers();
  const std::string tag = a.tag.empty() ? FreshTag() : a.tag;
  std::unique_ptr<dds::Participant> participant;
  std::map<Topic, std::unique_ptr<AnyWriter>> writers;
  try {
    participant = std::make_unique<dds::Participant>(0, dds::LoopbackConfigXml(tag));
    for (const auto& [t, n] : counts) writers[t] = MakeWriter(t, *participant);
  } catch (const std::exception& e) {
    err << "quadsmc play: " << e.what() << '\n';
    return 3;
  }
  err << "play: " << samples.size() << " messages on " << counts.size() << " topic(s) of " << a.file
      << " into tag " << tag << " at rate " << a.rate << "; watch: quadsmc status --tag " << tag
      << '\n';
  if (a.wait_readers_s > 0) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(a.wait_readers_s);
    auto matched = [&] {
      for (const auto& [t, w] : writers) if (w->Matched() > 0) return true;
      return false;
    };
    while (!matched() && !dds::ShutdownRequested() && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  std::uint64_t written = 0, rejected = 0;
  do {
    const auto wall0 = std::chrono::steady_clock::now();
    for (const Sample& s : samples) {
      if (s.log_time < t0) continue;
      if (dds::ShutdownRequested()) break;
      if (a.rate > 0) {
        const double due_s = static_cast<double>(s.log_time - t0) * 1e-9 / a.rate;
        std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                  std::chrono::duration<double>(due_s)));
      }
      if (writers.at(s.topic)->Write(s.cdr)) {
        ++written;
      } else {
        ++rejected;
      }
    }
  } while (a.loop && !dds::ShutdownRequested());
  out << "play: wrote " << written << " samples into tag " << tag;
  if (rejected > 0) out << " (" << rejected << " not valid samples of their type, skipped)";
  out << '\n';
  return dds::ShutdownRequested() ? 130 : 0;
}

}  // namespace quadsmc::recorder
