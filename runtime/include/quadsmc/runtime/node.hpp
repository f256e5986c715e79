#pragma once
/// What every quadsmc-<role> executable shares: argument parsing, the scenario, the DDS bus
/// (participant, topics, QoS), the Status heartbeat and the peers' statuses. Nodes are adapters:
/// parse args -> LoadScenario -> library object -> waitset loop -> decode -> Step -> encode -> write.
#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/dds/builtin.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/dds/wrapper.hpp"
#include "quadsmc/dds/cdr.hpp"

namespace quadsmc::record {
class PartWriter;
}

namespace quadsmc::runtime {

enum Role : std::int32_t {
  kPlant = 0,
  kGuidance = 1,
  kDisturbance = 2,
  kController = 3,
  kMonitor = 4,
  kTool = 5,
};
const char* RoleName(std::int32_t role);

/// The Status detail of a restarted controller whose variant is still the active one: it
/// withholds its commands until the plant applies another variant (docs/faults.md), so a
/// lockstep plant does not count its heartbeat as the active's.
inline constexpr const char* kRejoiningDetail = "rejoining: withholds its commands until another variant is applied";

/// Exit code of a controller whose plugin refused a step (controller::PluginError: an error
/// code, an exception, a non-finite command). It withheld that step's command; the plant fails
/// over. Supervision does not restart it: the replay of a restart would meet the same refusal.
inline constexpr int kExitPluginRefused = 4;

/// The plant publishes its Status at least every this many steps (feeders' flow control).
inline constexpr Tick kProgressEvery = 128;

enum RunState : std::int32_t { kStarting = 0, kReady = 1, kRunning = 2, kDone = 3, kFailed = 4 };
const char* StateName(std::int32_t state);

struct NodeArgs {
  std::string config;
  std::vector<std::string> sets;
  std::string tag;   // discovery tag; empty: use CYCLONEDDS_URI / Cyclone defaults
  /// >= 0: an isolated loopback-only domain of this id without a discovery tag (a launch with
  /// dds.isolation: domain); it replaces dds.domain. -1: dds.domain, and `tag` decides.
  std::int32_t domain{-1};
  std::string out;   // monitor: output directory
  std::int32_t variant{0};
  /// Non-empty: append what this role writes on the data topics to this part file, which the
  /// launcher merges into run.mcap (record/parts.hpp).
  std::string record_part;
  /// Readers of a launch's recorder (USER_DATA kRecorderUserData) each data writer waits for
  /// besides the roles' before its first sample (`launch --record`: the recording starts at 0).
  std::uint32_t recorders{0};
  /// Controllers started during a run (restarted, `quadsmc start`): the swaps that took effect
  /// so far, (effective step, variant id), for the re-sync by replay (--replay-swaps S:V,...).
  std::vector<std::pair<Tick, std::int32_t>> replay_swaps;
  /// Fleets (docs/fleet.md): the controller shards of the run (--shards N; a controller's
  /// --shard I/N), and this controller's shard.
  std::int32_t shard{0};
  std::int32_t shards{1};
  std::int32_t lineup{0};    // a fleet's controller: 0 the vehicles' initial variants, 1.. standbys
  bool no_telemetry{false};  // a fleet's monitor: judge every row, write no telemetry.csv
};

/// Wall-clock helper for timeouts in node loops (never used inside component libraries).
class Stopwatch {
 public:
  Stopwatch() : t0_(std::chrono::steady_clock::now()) {}
  [[nodiscard]] double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }
  void Reset() { t0_ = std::chrono::steady_clock::now(); }
  /// The steady-clock time `s` seconds after the start (absolute sleeps: no drift).
  [[nodiscard]] std::chrono::steady_clock::time_point At(double s) const {
    return t0_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                     std::chrono::duration<double>(s));
  }

 private:
  std::chrono::steady_clock::time_point t0_;
};

/// One Status sample's content beyond what the Bus knows itself (role, pid, variant, uptime, DDS
/// statuses, config hash, host, version). State, step and reason go in the constructor; the rest
/// are named fields, set where they matter.
struct StatusReport {
  StatusReport(RunState state_in, Tick tick_in, std::string detail_in = {})
      : state(state_in), tick(tick_in), detail(std::move(detail_in)) {}
  RunState state;
  Tick tick;                       // last step done (-1: none yet)
  std::string detail;              // why it waits, why it failed; "" when nothing to say
  Tick waiting_tick{-1};           // the step it waits for (-1: not waiting)
  std::int32_t waiting_role{-1};   // the role it waits for (-1: none)
  double waiting_s{0};             // how long it has waited [s]
  std::int32_t verdict{-1};        // monitor: 1 pass, 0 fail, -1 not judged
  std::int64_t misses{0};          // plant: steps without a fresh input
  double rate_hz{0};               // plant: achieved steps per wall second
};

/// The DDS side of a node: participant on an isolated loopback domain (when a tag is given),
/// one Topic per wire type, the Status writer/reader.
class Bus {
 public:
  Bus(const config::Scenario& sc, const NodeArgs& args, Role role);
  ~Bus();
  Bus(const Bus&) = delete;
  Bus& operator=(const Bus&) = delete;
  /// Reliable, KEEP_ALL: the lockstep streams lose nothing (flow control instead).
  static dds::Qos DataQos();
  /// Reference: DataQos, transient-local, keeping the latest `window` + 1024 samples, so that a
  /// controller that (re)joins a running run receives the References guidance already published
  /// ahead of the plant (up to dds.window steps, refilled every kProgressEvery steps).
  static dds::Qos ReferenceQos(std::int32_t window);
  /// Reliable, transient-local, latest per process: the heartbeat.
  static dds::Qos StatusQos();

  /// Publishes this process's status (state, step, what it waits for, a reason).
  void PublishStatus(const StatusReport& report);
  /// Takes new Status samples into the cache; returns the cache keyed by (role, pid).
  const std::map<std::pair<std::int32_t, std::int32_t>, quadsmc_msg_Status>& Peers();
  /// The cache as the last Peers() left it (takes nothing: no DDS call).
  [[nodiscard]] const std::map<std::pair<std::int32_t, std::int32_t>, quadsmc_msg_Status>& cached_peers() const {
    return peers_;
  }
  /// Controllers: whether this process's commands are the applied ones (shown in Status).
  void set_active(bool active) { active_ = active; }
  /// Invalid samples this process rejected so far (shown in Status).
  void set_rejected(std::int64_t n) { rejected_ = n; }
  /// Plant: the live parameter changes it has sent (Status.param_changes: the feeders hold
  /// their samples until they have them all, runtime/param_follower.hpp).
  void set_param_changes(std::int32_t n) { param_changes_ = n; }
  /// A fleet's role (docs/fleet.md): the vehicles it serves, and a controller's shard of
  /// `shards` (Status.fleet_vehicles, shard, shards). Before the first PublishStatus.
  void set_fleet(std::int32_t vehicles, std::int32_t shard = -1, std::int32_t shards = 0, std::int32_t lineup = -1) {
    fleet_vehicles_ = vehicles;
    shard_ = shard;
    shards_ = shards;
    lineup_ = lineup;
  }
  [[nodiscard]] Role role() const { return role_; }
  /// Endpoints whose DDS statuses (incompatible QoS, lost samples, missed deadlines) are summed
  /// into every Status this process publishes. They must outlive the Bus's last PublishStatus.
  void Watch(const dds::ReaderBase& reader) { watched_readers_.push_back(&reader); }
  void Watch(const dds::WriterBase& writer) { watched_writers_.push_back(&writer); }
  /// With --record-part: appends the serialized sample of step k, as it was just written, to this
  /// role's part of run.mcap (log time k * tick_ns, as sim's run.mcap); else nothing.
  template <class Wire>
  void Record(Tick k, const Wire& sample) {
    if (part_ == nullptr) return;
    dds::ToCdr(sample, &record_buf_);
    RecordBytes(k, dds::TopicTraits<Wire>::kName);
  }
  /// Whether `writer` has matched `role_readers` readers of the roles and the recorders this
  /// process was told to wait for (NodeArgs::recorders).
  [[nodiscard]] bool ReadersMatched(const dds::WriterBase& writer, std::uint32_t role_readers) const;
  /// Ends the part (its end mark tells the launcher it may merge) once the role has written its
  /// last step's samples; later Record calls do nothing. Throws on an I/O error.
  void CloseRecording();
  /// Wall seconds since the last Status sample of (role, pid) arrived (infinity if never).
  double AgeOf(const std::pair<std::int32_t, std::int32_t>& key) const;
  /// The latest status of a role (any pid) for this vehicle, or null.
  const quadsmc_msg_Status* PeerOf(Role role);
  /// Whether the process (role, pid) has left the domain (its Status instance has no writer:
  /// exited, or its participant lease expired).
  [[nodiscard]] bool Gone(const std::pair<std::int32_t, std::int32_t>& key) const {
    return gone_.count(key) != 0;
  }
  /// The DDS participant that published the Status of (role, pid), if known.
  [[nodiscard]] const dds::Guid* ParticipantOf(const std::pair<std::int32_t, std::int32_t>& key) const;
  /// The latest Status this vehicle's process on DDS participant `participant` announced, or
  /// null (it announced none, or not yet: call Peers() to take what arrived).
  [[nodiscard]] const quadsmc_msg_Status* StatusOfParticipant(const dds::Guid& guid) const;
  /// A note in every Status whose report has no detail of its own (e.g. the writers whose
  /// samples were rejected, runtime/pins.hpp). The launcher's restart note
  /// (QUADSMC_RESTART_NOTE, supervision) comes first.
  void set_note(std::string note) { note_ = std::move(note); }

  const config::Scenario& sc;
  const std::int32_t vehicle;
  dds::Participant participant;
  // Topics are created on first use: with DDS Security a role may only create the topics its
  // permissions grant (least privilege), so nobody creates all of them.
  const dds::Topic<quadsmc_msg_PlantState>& plant_state_topic() { return Get(&plant_state_); }
  const dds::Topic<quadsmc_msg_Reference>& reference_topic() { return Get(&reference_); }
  const dds::Topic<quadsmc_msg_Disturbance>& disturbance_topic() { return Get(&disturbance_); }
  const dds::Topic<quadsmc_msg_Command>& command_topic() { return Get(&command_); }
  const dds::Topic<quadsmc_msg_Telemetry>& telemetry_topic() { return Get(&telemetry_); }
  const dds::Topic<quadsmc_msg_SwapRequest>& swap_request_topic() { return Get(&swap_request_); }
  const dds::Topic<quadsmc_msg_SwapResult>& swap_result_topic() { return Get(&swap_result_); }
  // Live parameters (docs/control-room.md): tool -> plant, plant -> controllers and monitor,
  // plant -> tools.
  const dds::Topic<quadsmc_msg_ParamRequest>& param_request_topic() { return Get(&param_request_); }
  const dds::Topic<quadsmc_msg_ParamChange>& param_change_topic() { return Get(&param_change_); }
  const dds::Topic<quadsmc_msg_ParamResult>& param_result_topic() { return Get(&param_result_); }
  // Fleets (docs/fleet.md): the per-step chunks of many vehicles' samples.
  const dds::Topic<quadsmc_msg_FleetPlantState>& fleet_state_topic() { return Get(&fleet_state_); }
  const dds::Topic<quadsmc_msg_FleetReference>& fleet_reference_topic() { return Get(&fleet_reference_); }
  const dds::Topic<quadsmc_msg_FleetDisturbance>& fleet_disturbance_topic() { return Get(&fleet_disturbance_); }
  const dds::Topic<quadsmc_msg_FleetCommand>& fleet_command_topic() { return Get(&fleet_command_); }
  const dds::Topic<quadsmc_msg_FleetTelemetry>& fleet_telemetry_topic() { return Get(&fleet_telemetry_); }
  /// ParamChange: DataQos, transient-local, every change kept (a restarted controller gets them).
  static dds::Qos ParamChangeQos() { return DataQos().TransientLocal(4096); }

 private:
  template <class T>
  const dds::Topic<T>& Get(std::unique_ptr<dds::Topic<T>>* t) {
    if (!*t) *t = std::make_unique<dds::Topic<T>>(participant);
    return **t;
  }
  std::unique_ptr<dds::Topic<quadsmc_msg_PlantState>> plant_state_;
  std::unique_ptr<dds::Topic<quadsmc_msg_Reference>> reference_;
  std::unique_ptr<dds::Topic<quadsmc_msg_Disturbance>> disturbance_;
  std::unique_ptr<dds::Topic<quadsmc_msg_Command>> command_;
  std::unique_ptr<dds::Topic<quadsmc_msg_Telemetry>> telemetry_;
  std::unique_ptr<dds::Topic<quadsmc_msg_SwapRequest>> swap_request_;
  std::unique_ptr<dds::Topic<quadsmc_msg_SwapResult>> swap_result_;
  std::unique_ptr<dds::Topic<quadsmc_msg_ParamRequest>> param_request_;
  std::unique_ptr<dds::Topic<quadsmc_msg_ParamChange>> param_change_;
  std::unique_ptr<dds::Topic<quadsmc_msg_ParamResult>> param_result_;
  std::unique_ptr<dds::Topic<quadsmc_msg_FleetPlantState>> fleet_state_;
  std::unique_ptr<dds::Topic<quadsmc_msg_FleetReference>> fleet_reference_;
  std::unique_ptr<dds::Topic<quadsmc_msg_FleetDisturbance>> fleet_disturbance_;
  std::unique_ptr<dds::Topic<quadsmc_msg_FleetCommand>> fleet_command_;
  std::unique_ptr<dds::Topic<quadsmc_msg_FleetTelemetry>> fleet_telemetry_;
  dds::Topic<quadsmc_msg_Status> status_topic_;
  Role role_;
  std::int32_t variant_;
  bool active_{false};
  std::int64_t rejected_{0};
  std::int32_t param_changes_{0};
  std::int32_t fleet_vehicles_{0};
  std::int32_t shard_{-1};
  std::int32_t shards_{0};
  std::int32_t lineup_{-1};
  Stopwatch uptime_;
  dds::Writer<quadsmc_msg_Status> status_writer_;
  dds::Reader<quadsmc_msg_Status> status_reader_;
  std::map<std::pair<std::int32_t, std::int32_t>, quadsmc_msg_Status> peers_;
  std::map<std::pair<std::int32_t, std::int32_t>, std::chrono::steady_clock::time_point> seen_;
  std::vector<quadsmc_msg_Status> buf_;
  std::vector<dds::SampleMeta> meta_;
  std::map<dds::InstanceHandle, dds::Guid> status_writers_;  // Status writer -> its participant
  std::map<std::pair<std::int32_t, std::int32_t>, dds::Guid> participant_of_;
  std::map<dds::Guid, std::pair<std::int32_t, std::int32_t>> key_of_;
  std::set<std::pair<std::int32_t, std::int32_t>> gone_;
  std::string restart_note_;
  std::string note_;
  bool claim_checked_{false};
  void CheckClaim();
  std::vector<const dds::ReaderBase*> watched_readers_;
  std::vector<const dds::WriterBase*> watched_writers_;
  void RecordBytes(Tick k, const char* topic);
  std::unique_ptr<record::PartWriter> part_;
  std::uint32_t recorders_{0};
  std::vector<std::uint8_t> record_buf_;
};

/// A role's place among the messages of one step in run.mcap, as `quadsmc sim` writes them:
/// PlantState, Reference, each hot controller's Telemetry and Command (in the lineup's order),
/// Disturbance.
std::int32_t RecordRank(const config::Scenario& sc, Role role, std::int32_t variant);

/// Waits until `ready()` holds, polling the shutdown flag; throws std::runtime_error(what) when
/// `timeout_s` passes first.
void WaitUntil(const std::function<bool()>& ready, double timeout_s, const std::string& what);

/// Runs a node's main: parses "CONFIG [--set k=v]... [--tag T] [--out DIR]", loads the scenario,
/// logs one start line, calls body and maps exceptions to exit codes (2 bad input, 3 runtime).
int Main(int argc, char** argv, Role role, const char* description,
         const std::function<int(const config::Scenario&, const NodeArgs&)>& body);

/// The plant's start: guidance, disturbance and monitor say ready, and `controllers` controller
/// processes do.
bool RolesReady(Bus* bus, std::uint32_t controllers);

/// The current Status snapshot as "role state tick" lines, for error messages.
std::string DescribePeers(Bus* bus);

}  // namespace quadsmc::runtime
