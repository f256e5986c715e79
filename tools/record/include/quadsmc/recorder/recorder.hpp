#pragma once
/// Recordings of the DDS topics of a run as MCAP (docs/recording.md): one channel per DDS topic
/// (the topic name), its schema the project's IDL (`omgidl`, idl/quadsmc/msg.idl as built, the
/// schema name the fully qualified type), the messages the samples' XCDR1 payloads exactly as a
/// Cyclone writer sends them (`cdr`), log and publish time in ns, a sequence number per channel.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/record/mcap.hpp"
#include "quadsmc/sim/runner.hpp"

namespace quadsmc::recorder {

/// The wire types a recording knows, by their DDS topic names ("quadsmc_PlantState", ...).
enum class Topic { kPlantState, kReference, kDisturbance, kCommand, kTelemetry, kStatus,
                   kSwapRequest, kSwapResult, kParamRequest, kParamChange, kParamResult };
/// Every topic in the order above, and the data topics of a run (PlantState .. Telemetry).
const std::vector<Topic>& AllTopics();
const std::vector<Topic>& DataTopics();
const char* TopicName(Topic t);        // "quadsmc_PlantState"
std::string TypeName(Topic t);         // "quadsmc::msg::PlantState"
/// By topic name, with or without the "quadsmc_" prefix; false if unknown.
bool TopicOf(const std::string& name, Topic* out);

/// An MCAP file with one channel per topic; messages are payloads (already CDR).
class TopicFile {
 public:
  TopicFile(const std::string& path, const record::WriterOptions& options,
            const std::vector<Topic>& topics,
            const std::map<std::string, std::string>& channel_metadata = {});
  /// One serialized sample (encapsulation header included); sequence is per channel, from 1.
  void Write(Topic t, std::uint64_t log_time_ns, std::uint64_t publish_time_ns,
             const std::uint8_t* cdr, std::size_t size);
  void Close();
  /// A split recording's next part: its sequence numbers continue those of `previous`, so a gap
  /// stays visible across parts, and Count() counts from the first part.
  void ContinueSequencesOf(const TopicFile& previous);
  [[nodiscard]] std::uint64_t Count(Topic t) const;
  [[nodiscard]] std::uint64_t Bytes() const { return writer_.BytesWritten(); }
  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  struct Ch {
    bool present = false;
    std::uint16_t id = 0;
    std::uint32_t sequence = 0;
  };
  std::string path_;
  record::Writer writer_;
  std::map<Topic, Ch> channels_;
};

/// `quadsmc sim`'s run.mcap: every sample the lockstep distributed run of `sc` carries on its
/// data topics, encoded and serialized as its nodes do; log time = publish time = the step's
/// simulated time (k * tick_ns).
class RunRecorder final : public sim::SampleObserver {
 public:
  RunRecorder(const std::string& path, const config::Scenario& sc,
              const record::WriterOptions& options = {});
  void PlantStateOut(Tick k, const PlantState& ps, std::int32_t active,
                     const AppliedCommand& applied_prev) override;
  void ReferenceOut(Tick k, const Reference& ref) override;
  void ControllerOut(Tick k, std::int32_t variant, const controller::AmsmcOutput& out) override;
  void DisturbanceOut(Tick k, const DisturbanceSample& d) override;
  void Close() { file_.Close(); }
  [[nodiscard]] const TopicFile& file() const { return file_; }

 private:
  template <class Wire>
  void Put(Topic topic, Tick k, const Wire& sample);

  const config::Scenario& sc_;
  TopicFile file_;
  std::vector<std::uint8_t> buf_;
};

/// What MergeRunParts did.
struct MergeReport {
  std::uint64_t messages = 0;
  std::vector<std::string> problems;  // a part that could not be read, or was cut by its writer's death
};

/// A launch's run.mcap from its roles' parts (record/parts.hpp): every message of every part,
/// ordered by log time and, within a step, as `quadsmc sim` orders them (the parts' ranks), in
/// the channels and with the writer options of RunRecorder. A lockstep launch's parts therefore
/// give the bytes of sim's run.mcap of the same scenario. Throws record::Error on an I/O error;
/// an unreadable or torn part is merged as far as it goes and named in the report.
MergeReport MergeRunParts(const config::Scenario& sc, const std::vector<std::string>& parts,
                          const std::string& path, const record::WriterOptions& options = {});

}  // namespace quadsmc::recorder
