#include "quadsmc/recorder/recorder.hpp"

#include <algorithm>
#include <stdexcept>

#include "quadsmc/record/parts.hpp"

#include "quadsmc/dds/cdr.hpp"
#include "quadsmc/msg/idl_text.hpp"
#include "quadsmc/msg/codec.hpp"

namespace quadsmc::recorder {

namespace {

struct TopicInfo {
  Topic topic;
  const char* name;
  std::string type;
};

template <class Wire>
TopicInfo Info(Topic t) {
  return {t, dds::TopicTraits<Wire>::kName, msg::IdlTypeName<Wire>()};
}

const std::vector<TopicInfo>& Infos() {
  static const std::vector<TopicInfo> infos = {
      Info<quadsmc_msg_PlantState>(Topic::kPlantState),
      Info<quadsmc_msg_Reference>(Topic::kReference),
      Info<quadsmc_msg_Disturbance>(Topic::kDisturbance),
      Info<quadsmc_msg_Command>(Topic::kCommand),
      Info<quadsmc_msg_Telemetry>(Topic::kTelemetry),
      Info<quadsmc_msg_Status>(Topic::kStatus),
      Info<quadsmc_msg_SwapRequest>(Topic::kSwapRequest),
      Info<quadsmc_msg_SwapResult>(Topic::kSwapResult),
      Info<quadsmc_msg_ParamRequest>(Topic::kParamRequest),
      Info<quadsmc_msg_ParamChange>(Topic::kParamChange),
      Info<quadsmc_msg_ParamResult>(Topic::kParamResult),
  };
  return infos;
}

const TopicInfo& InfoOf(Topic t) { return Infos().at(static_cast<std::size_t>(t)); }

}  // namespace

const std::vector<Topic>& AllTopics() {
  static const std::vector<Topic> all = {Topic::kPlantState, Topic::kReference, Topic::kDisturbance,
                                         Topic::kCommand, Topic::kTelemetry, Topic::kStatus,
                                         Topic::kSwapRequest, Topic::kSwapResult,
                                         Topic::kParamRequest, Topic::kParamChange,
                                         Topic::kParamResult};
  return all;
}
const std::vector<Topic>& DataTopics() {
  static const std::vector<Topic> data = {Topic::kPlantState, Topic::kReference,
                                          Topic::kDisturbance, Topic::kCommand, Topic::kTelemetry};
  return data;
}
const char* TopicName(Topic t) { return InfoOf(t).name; }
std::string TypeName(Topic t) { return InfoOf(t).type; }

bool TopicOf(const std::string& name, Topic* out) {
  for (const TopicInfo& i : Infos()) {
    const std::string full = i.name;
    if (name == full || "quadsmc_" + name == full) {
      *out = i.topic;
      return true;
    }
  }
  return false;
}

TopicFile::TopicFile(const std::string& path, const record::WriterOptions& options,
                     const std::vector<Topic>& topics,
                     const std::map<std::string, std::string>& channel_metadata)
    : path_(path) {
  writer_.Open(path, options);
  for (const Topic t : topics) {
    Ch& ch = channels_[t];
    if (ch.present) continue;
    const std::uint16_t schema = writer_.AddSchema(TypeName(t), "omgidl", msg::IdlText());
    std::map<std::string, std::string> meta = channel_metadata;
    meta["dds.type_name"] = TypeName(t);
    meta["dds.data_representation"] = "XCDR1";
    ch.id = writer_.AddChannel(schema, TopicName(t), "cdr", meta);
    ch.present = true;
  }
}

void TopicFile::Write(Topic t, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
                      const std::uint8_t* cdr, std::size_t size) {
  const auto it = channels_.find(t);
  if (it == channels_.end()) {
    throw std::logic_error(std::string("recording has no channel for ") + TopicName(t));
  }
  writer_.Write(it->second.id, ++it->second.sequence, log_time_ns, publish_time_ns, cdr, size);
}

void TopicFile::Close() { writer_.Close(); }

void TopicFile::ContinueSequencesOf(const TopicFile& previous) {
  for (auto& [t, ch] : channels_) ch.sequence = static_cast<std::uint32_t>(previous.Count(t));
}

std::uint64_t TopicFile::Count(Topic t) const {
  const auto it = channels_.find(t);
  return it == channels_.end() ? 0 : it->second.sequence;
}

RunRecorder::RunRecorder(const std::string& path, const config::Scenario& sc,
                         const record::WriterOptions& options)
    : sc_(sc),
      file_(path, options, DataTopics(),
            {{"quadsmc.scenario", sc.scenario.name}, {"quadsmc.config_hash", sc.config_hash}}) {}

template <class Wire>
void RunRecorder::Put(Topic topic, Tick k, const Wire& sample) {
  dds::ToCdr(sample, &buf_);
  const auto t_ns = static_cast<std::uint64_t>(k) * static_cast<std::uint64_t>(sc_.scenario.tick_ns);
  file_.Write(topic, t_ns, t_ns, buf_.data(), buf_.size());
}

void RunRecorder::PlantStateOut(Tick k, const PlantState& ps, std::int32_t active,
                                const AppliedCommand& applied_prev) {
  quadsmc_msg_PlantState msg = msg::Encode(ps, sc_.scenario.vehicle_id, sc_.TimeOf(k));
  msg.active_variant = active;
  msg::SetApplied(applied_prev, &msg);
  // The events' parameter changes due by k, as the plant counts them (with its live ones).
  msg.param_epoch = config::ParamEpochAt(sc_.param_changes, k);
  Put(Topic::kPlantState, k, msg);
}

void RunRecorder::ReferenceOut(Tick k, const Reference& ref) {
  Put(Topic::kReference, k, msg::Encode(ref, sc_.scenario.vehicle_id, sc_.TimeOf(k)));
}

void RunRecorder::ControllerOut(Tick k, std::int32_t variant, const controller::AmsmcOutput& out) {
  // As the controller node: Telemetry first, then Command.
  const double t = sc_.TimeOf(k);
  Put(Topic::kTelemetry, k, msg::Encode(out.surfaces, out.command, sc_.scenario.vehicle_id, variant, t));
  Put(Topic::kCommand, k, msg::Encode(out.command, sc_.scenario.vehicle_id, variant, t));
}

MergeReport MergeRunParts(const config::Scenario& sc, const std::vector<std::string>& paths,
                          const std::string& path, const record::WriterOptions& options) {
  MergeReport report;
  std::vector<record::Part> parts(paths.size());
  struct Ref {
    std::uint64_t log_time;
    std::int32_t rank;
    std::uint32_t part, index;
  };
  std::vector<Ref> order;
  std::vector<std::vector<int>> topic_of(paths.size());  // stream id -> Topic (-1: not a data topic)
  for (std::size_t p = 0; p < paths.size(); ++p) {
    std::string error;
    if (!record::ReadPart(paths[p], &parts[p], &error)) {
      report.problems.push_back(error);
      parts[p] = record::Part{};
      continue;
    }
    if (parts[p].torn) {
      report.problems.push_back(paths[p] + ": ends inside a message (its process died); " +
                                std::to_string(parts[p].messages.size()) + " whole messages kept");
    } else if (!parts[p].complete) {
      report.problems.push_back(paths[p] + ": has no end mark (its process stopped before its last "
                                "step); " + std::to_string(parts[p].messages.size()) + " messages kept");
    }
    for (const std::string& name : parts[p].streams) {
      Topic t{};
      const bool data = TopicOf(name, &t) &&
                        std::find(DataTopics().begin(), DataTopics().end(), t) != DataTopics().end();
      topic_of[p].push_back(data ? static_cast<int>(t) : -1);
    }
    for (std::size_t i = 0; i < parts[p].messages.size(); ++i) {
      order.push_back({parts[p].messages[i].log_time, parts[p].rank, static_cast<std::uint32_t>(p),
                       static_cast<std::uint32_t>(i)});
    }
  }
  // Within a part the append order stands (a controller's Telemetry before its Command).
  std::sort(order.begin(), order.end(), [](const Ref& a, const Ref& b) {
    if (a.log_time != b.log_time) return a.log_time < b.log_time;
    if (a.rank != b.rank) return a.rank < b.rank;
    if (a.part != b.part) return a.part < b.part;
    return a.index < b.index;
  });
  TopicFile file(path, options, DataTopics(),
                 {{"quadsmc.scenario", sc.scenario.name}, {"quadsmc.config_hash", sc.config_hash}});
  for (const Ref& r : order) {
    const record::Part& part = parts[r.part];
    const record::Part::Message& m = part.messages[r.index];
    const int topic = topic_of[r.part][m.stream];
    if (topic < 0) continue;
    file.Write(static_cast<Topic>(topic), m.log_time, m.log_time, part.bytes.data() + m.offset, m.size);
    ++report.messages;
  }
  file.Close();
  return report;
}

void RunRecorder::DisturbanceOut(Tick k, const DisturbanceSample& d) {
  Put(Topic::kDisturbance, k, msg::Encode(d, sc_.scenario.vehicle_id, sc_.TimeOf(k)));
}

}  // namespace quadsmc::recorder
