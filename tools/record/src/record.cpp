#include "quadsmc/recorder/record.hpp"

#include <time.h>

#include <chrono>
#include <cinttypes>
#include <cstdio>
#include <map>
#include <optional>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "quadsmc/dds/builtin.hpp"
#include "quadsmc/dds/cdr.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/topic.hpp"
#include "quadsmc/dds/waitset.hpp"
#include "quadsmc/recorder/recorder.hpp"

namespace quadsmc::recorder {

namespace {

std::uint64_t WallNs() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1000000000ull + static_cast<std::uint64_t>(ts.tv_nsec);
}

// One recorded topic: its reader (type-erased through ReaderBase) and the stream bookkeeping.
struct Stream {
  Topic topic{};
  std::unique_ptr<dds::TopicBase> dds_topic;
  std::unique_ptr<dds::ReaderBase> reader;
  std::map<std::int32_t, std::int64_t> next_tick;  // per variant (data topics): expected tick
  std::uint64_t gaps = 0, first_missing = 0;       // steps missing, in all of its streams
  bool first_missing_set = false;
  std::uint64_t bytes = 0;
};

template <class Wire>
void Open(const dds::Participant& p, const dds::Qos& qos, Stream* s) {
  auto topic = std::make_unique<dds::Topic<Wire>>(p);
  s->reader = std::make_unique<dds::Reader<Wire>>(p, *topic, qos);
  s->dds_topic = std::move(topic);
}

void OpenStream(const dds::Participant& p, bool launch_recorder, Stream* s) {
  // As the nodes' endpoints (runtime Bus::DataQos / StatusQos), marked as a tool's reader (or
  // as launch's recorder, which the roles wait for).
  const char* mark = launch_recorder ? dds::kRecorderUserData : dds::kToolUserData;
  const dds::Qos data = dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll().UserData(mark);
  const dds::Qos status = dds::Qos().Reliable().TransientLocal(1).KeepAll().UserData(mark);
  switch (s->topic) {
    case Topic::kPlantState: Open<quadsmc_msg_PlantState>(p, data, s); break;
    case Topic::kReference: Open<quadsmc_msg_Reference>(p, data, s); break;
    case Topic::kDisturbance: Open<quadsmc_msg_Disturbance>(p, data, s); break;
    case Topic::kCommand: Open<quadsmc_msg_Command>(p, data, s); break;
    case Topic::kTelemetry: Open<quadsmc_msg_Telemetry>(p, data, s); break;
    case Topic::kStatus: Open<quadsmc_msg_Status>(p, status, s); break;
    case Topic::kSwapRequest: Open<quadsmc_msg_SwapRequest>(p, data, s); break;
    case Topic::kSwapResult: Open<quadsmc_msg_SwapResult>(p, data, s); break;
    case Topic::kParamRequest: Open<quadsmc_msg_ParamRequest>(p, data, s); break;
    case Topic::kParamChange: Open<quadsmc_msg_ParamChange>(p, data, s); break;
    case Topic::kParamResult: Open<quadsmc_msg_ParamResult>(p, data, s); break;
  }
}

template <class Wire>
bool StepOfWire(const std::uint8_t* cdr, std::size_t size, std::int32_t* variant, std::int64_t* tick) {
  Wire m;
  if (!dds::FromCdr(cdr, size, &m)) return false;
  *tick = m.tick;
  if constexpr (std::is_same_v<Wire, quadsmc_msg_Command> || std::is_same_v<Wire, quadsmc_msg_Telemetry>) {
    *variant = m.variant;
  }
  return true;
}

// The (variant, tick) of a data sample, for the gap count (variant -1 but for Command and
// Telemetry); false for other topics.
bool StepOf(Topic t, const std::uint8_t* cdr, std::size_t size, std::int32_t* variant, std::int64_t* tick) {
  *variant = -1;
  switch (t) {
    case Topic::kPlantState: return StepOfWire<quadsmc_msg_PlantState>(cdr, size, variant, tick);
    case Topic::kReference: return StepOfWire<quadsmc_msg_Reference>(cdr, size, variant, tick);
    case Topic::kDisturbance: return StepOfWire<quadsmc_msg_Disturbance>(cdr, size, variant, tick);
    case Topic::kCommand: return StepOfWire<quadsmc_msg_Command>(cdr, size, variant, tick);
    case Topic::kTelemetry: return StepOfWire<quadsmc_msg_Telemetry>(cdr, size, variant, tick);
    default: return false;
  }
}

}  // namespace

int Record(const RecordArgs& a, std::ostream& out, std::ostream& err) {
  std::vector<Topic> topics;
  if (a.topics.empty()) {
    topics = DataTopics();
    topics.push_back(Topic::kStatus);
  }
  for (const std::string& name : a.topics) {
    Topic t{};
    if (!TopicOf(name, &t)) {
      err << "quadsmc record: --topics: unknown topic '" << name << "' (PlantState, Reference, "
          << "Disturbance, Command, Telemetry, Status, SwapRequest, SwapResult, ParamRequest, "
          << "ParamChange, ParamResult)\n";
      return 2;
    }
    topics.push_back(t);
  }
  if (a.out.empty()) {
    err << "quadsmc record: --out FILE.mcap is required\n";
    return 2;
  }
  if (!(a.split_mb >= 0) || !(a.split_s >= 0)) {
    err << "quadsmc record: --split-size and --split-duration must be >= 0 (0: no split)\n";
    return 2;
  }
  const bool split = a.split_mb > 0 || a.split_s > 0;
  // FILE.mcap, or FILE_000.mcap, FILE_001.mcap, ... when split.
  auto part_path = [&](int part) {
    if (!split) return a.out;
    std::string stem = a.out;
    if (stem.size() > 5 && stem.compare(stem.size() - 5, 5, ".mcap") == 0) stem.resize(stem.size() - 5);
    char suffix[32];
    std::snprintf(suffix, sizeof suffix, "_%03d.mcap", part);
    return stem + suffix;
  };
  record::WriterOptions options;
  if (!record::ParseCompression(a.compression, &options.compression)) {
    err << "quadsmc record: --compression: '" << a.compression << "' is not zstd or none\n";
    return 2;
  }
  dds::InstallSignalHandlers();
  std::unique_ptr<dds::Participant> participant;
  try {
    participant = quadsmc::health::Join(a.common);
  } catch (const std::exception& e) {
    err << "quadsmc record: " << e.what() << '\n';
    return 3;
  }
  std::vector<Stream> streams(topics.size());
  dds::WaitSet ws;
  ws.AttachShutdown();
  for (std::size_t i = 0; i < topics.size(); ++i) {
    streams[i].topic = topics[i];
    OpenStream(*participant, a.launch_recorder, &streams[i]);
    ws.AttachReadCondition(*streams[i].reader);
  }
  std::map<std::string, std::string> meta = {{"quadsmc.recorded_by", "quadsmc record"}};
  if (!a.common.tag.empty()) meta["quadsmc.tag"] = a.common.tag;
  int part = 0;
  auto file = std::make_unique<TopicFile>(part_path(part), options, topics, meta);
  std::uint64_t closed_bytes = 0, part_first_ns = 0;
  std::vector<std::string> parts{file->path()};
  // Before a sample at `now`: a new part when the current one is full (size or duration).
  auto maybe_split = [&](std::uint64_t now) {
    if (!split) return;
    if (part_first_ns == 0) part_first_ns = now;
    const bool full = (a.split_mb > 0 && static_cast<double>(file->Bytes()) >= a.split_mb * 1e6) ||
                      (a.split_s > 0 && part_first_ns > 0 &&
                       static_cast<double>(now - part_first_ns) >= a.split_s * 1e9);
    if (!full) return;
    file->Close();
    closed_bytes += file->Bytes();
    auto next = std::make_unique<TopicFile>(part_path(++part), options, topics, meta);
    next->ContinueSequencesOf(*file);
    file = std::move(next);
    parts.push_back(file->path());
    part_first_ns = now;
    err << "record: part " << part << ": " << file->path() << '\n';
  };
  err << "record: joined " << quadsmc::health::DescribeConnection(a.common) << ", recording "
      << topics.size() << " topic(s) into " << a.out << " (Ctrl-C stops)\n";

  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  auto last_data = t0;
  std::optional<Clock::time_point> run_over;
  bool any_writer = false;
  std::uint64_t first_ns = 0, last_ns = 0, total = 0;
  dds::SerializedBatch batch;
  std::vector<dds::Handle> fired;
  const double timeout_s = a.common.timeout_s;
  for (;;) {
    ws.Wait(std::chrono::milliseconds(100), &fired);
    bool took = false;
    for (Stream& s : streams) {
      if (s.reader->MatchedCount() > 0) any_writer = true;
      batch.clear();
      if (s.reader->TakeSerialized(&batch, 4096) == 0) continue;
      took = true;
      for (std::size_t i = 0; i < batch.size(); ++i) {
        const std::uint8_t* p = batch.bytes.data() + batch.offsets[i];
        const std::size_t n = batch.offsets[i + 1] - batch.offsets[i];
        const std::uint64_t now = WallNs();
        const auto src = batch.source_timestamps[i];
        maybe_split(now);
        file->Write(s.topic, now, src > 0 ? static_cast<std::uint64_t>(src) : now, p, n);
        if (total++ == 0) first_ns = now;
        last_ns = now;
        s.bytes += n;
        std::int32_t variant = -1;
        std::int64_t tick = 0;
        if (StepOf(s.topic, p, n, &variant, &tick)) {
          auto it = s.next_tick.find(variant);
          const std::int64_t expected = it == s.next_tick.end() ? 0 : it->second;
          if (tick > expected) {
            if (!s.first_missing_set) {
              s.first_missing = static_cast<std::uint64_t>(expected);
              s.first_missing_set = true;
            }
            s.gaps += static_cast<std::uint64_t>(tick - expected);
          }
          if (tick + 1 > expected) s.next_tick[variant] = tick + 1;
        } else if (s.topic == Topic::kStatus) {
          quadsmc_msg_Status st;
          if (dds::FromCdr(p, n, &st) && st.role == 0 && st.state >= 3 && !run_over) {
            run_over = Clock::now();
            err << "record: the plant reports " << (st.state == 3 ? "done" : "failed")
                << " at step " << st.tick << "; draining\n";
          }
        }
      }
    }
    const auto now = Clock::now();
    if (took) last_data = now;
    if (dds::ShutdownRequested()) break;
    if (run_over) {
      bool writers_left = false;
      for (const Stream& s : streams) {
        if (s.topic != Topic::kStatus && s.reader->MatchedCount() > 0) writers_left = true;
      }
      const double since = std::chrono::duration<double>(now - *run_over).count();
      const double quiet = std::chrono::duration<double>(now - last_data).count();
      if ((!writers_left && quiet > 0.2) || (quiet > 1.0 && since > 1.0) || since > 10.0) break;
    }
    if (!any_writer && timeout_s >= 0 &&
        std::chrono::duration<double>(now - t0).count() > timeout_s) {
      file->Close();
      err << "quadsmc record: no writer of the recorded topics within " << timeout_s << " s on "
          << quadsmc::health::DescribeConnection(a.common) << '\n';
      return 5;
    }
  }
  file->Close();
  std::uint64_t gaps = 0, lost = 0;
  char line[256];
  out << "record: " << total << " messages, " << closed_bytes + file->Bytes() << " bytes in "
      << (split ? std::to_string(parts.size()) + " parts, " + parts.front() + " .. " + parts.back()
                : a.out)
      << ", " << (total > 1 ? static_cast<double>(last_ns - first_ns) * 1e-9 : 0.0) << " s\n";
  std::snprintf(line, sizeof line, "%-22s %10s %12s %10s %10s\n", "topic", "messages", "bytes",
                "gaps", "lost");
  out << line;
  for (const Stream& s : streams) {
    const auto l = s.reader->SampleLost().total_count;
    std::snprintf(line, sizeof line, "%-22s %10" PRIu64 " %12" PRIu64 " %10" PRIu64 " %10" PRIu64 "\n",
                  TopicName(s.topic), file->Count(s.topic), s.bytes, s.gaps,
                  static_cast<std::uint64_t>(l));
    out << line;
    if (s.gaps > 0) {
      out << "  " << TopicName(s.topic) << ": " << s.gaps << " step(s) missing, the first at step "
          << s.first_missing << (s.first_missing == 0 ? " (the recorder joined after the start)" : "")
          << '\n';
    }
    gaps += s.gaps;
    lost += static_cast<std::uint64_t>(l);
  }
  return gaps + lost == 0 ? 0 : 1;
}

}  // namespace quadsmc::recorder
