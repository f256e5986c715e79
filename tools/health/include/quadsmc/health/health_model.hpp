#pragma once
// The health library (tools/health): the DDS observer (built-in topics, the
// Status heartbeats, light data taps), the snapshot it produces, the assessment of a snapshot
// into levels and reasons, and the field tables used by echo.
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "quadsmc/health/health.hpp"
#include "quadsmc/dds/builtin.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/msg/status.hpp"
#include "quadsmc/dds/wrapper.hpp"
#include "quadsmc/liveness.hpp"

namespace quadsmc::health {

// ------------------------------------------------------------------------------ constants

/// Every role publishes Status at least every heartbeat while it runs (the plant also every 128
/// steps).
inline constexpr double kHeartbeatS = liveness::kHeartbeatS;
/// No Status for this long from a running process: STALE (3 heartbeats).
inline constexpr double kStaleS = 3 * kHeartbeatS;
/// A running plant without progress for this long: the lockstep is stalled.
inline constexpr double kStallS = 0.5;
/// A role whose Status shows it this far (wall seconds of plant progress) behind the plant: WARN.
inline constexpr double kLagWarnS = 0.5;
/// Misses above this share of steps (real-time mode): WARN.
inline constexpr double kMissWarn = 0.05;
/// Achieved step rate off the configured one by more than this (real-time mode): WARN.
inline constexpr double kRateTolerance = 0.05;
/// |clock offset| between hosts above this: WARN.
inline constexpr double kSkewWarnS = 0.02;

// ------------------------------------------------------------------------------ topics

enum class TopicId { kPlantState, kReference, kDisturbance, kCommand, kTelemetry, kStatus };
inline constexpr TopicId kAllTopics[] = {TopicId::kPlantState, TopicId::kReference,
                                         TopicId::kDisturbance, TopicId::kCommand,
                                         TopicId::kTelemetry, TopicId::kStatus};
/// "PlantState", "quadsmc_PlantState" or "plantstate" -> kPlantState.
std::optional<TopicId> ParseTopic(const std::string& name);
/// The DDS topic name, e.g. "quadsmc_PlantState".
const char* TopicName(TopicId id);
/// The short name, e.g. "PlantState".
const char* ShortName(TopicId id);

// ------------------------------------------------------------------------------ levels

enum class Level { kOk = 0, kWarn = 1, kError = 2, kStale = 3 };
const char* LevelName(Level l);
/// Error and stale are equally severe for exit codes; stale sorts after error for display.
inline Level Worse(Level a, Level b) { return static_cast<int>(a) >= static_cast<int>(b) ? a : b; }
inline bool IsBad(Level l) { return l == Level::kError || l == Level::kStale; }

// ------------------------------------------------------------------------------ connection

/// Options shared by every verb.
struct CommonArgs {
  std::string tag;             // join this launch's isolated loopback domain
  int domain{0};
  /// --domain N alone (no --tag, --config or CYCLONEDDS_URI): the isolated loopback domain N of a
  /// launch with dds.isolation: domain (no discovery tag).
  bool domain_isolated{false};
  double timeout_s{-1};        // discovery timeout; < 0: the verb's default
  std::string config;          // optional scenario (configured rates, thresholds)
  std::vector<std::string> sets;
  bool json{false};
  bool use_proc{true};         // use /proc for processes on this host (false: judge as remote)
  std::string security;        // DDS Security directory (`quadsmc security init`): identity "tool"
  /// A multi-host run found from its config (`--config FILE [--host H]`): the Cyclone XML of
  /// this machine's host (generated as `launch --print-dds-config HOST` does) and the options
  /// that found it ("--config FILE --host H"), for messages and hints. Empty: --tag or
  /// CYCLONEDDS_URI.
  std::string dds_xml;
  std::string join_option;
  std::string multihost_host;  // the host of the run this machine is
};

/// How the tool joined DDS, for messages ("tag T (loopback), domain 0").
std::string DescribeConnection(const CommonArgs& a);
/// The options that find the kind of run this tool looked for: "--config FILE --host H" for a
/// multi-host run, "--tag T" for a local launch, "" for CYCLONEDDS_URI.
std::string JoinOption(const CommonArgs& a);
/// The Cyclone XML the tool joined with: the generated one, or CYCLONEDDS_URI's files/text.
std::string JoinedXml(const CommonArgs& a);
/// quadsmc processes of multi-host runs on this host (agents and the processes they started
/// with --dds-config): their config file (absolute) -> (host of the agent, if seen; count).
std::map<std::string, std::pair<std::string, int>> LocalMultiHostRuns();

/// The participant of the tool. Throws std::runtime_error with an explanation (and the
/// Cyclone error) when the domain cannot be joined.
std::unique_ptr<dds::Participant> Join(const CommonArgs& a);

// ------------------------------------------------------------------------------ config

/// What the tool knows of the scenario: from --config, or from the plant's own command line
/// when the plant runs on this host (checked against the config hash in its Status).
struct RunConfig {
  bool known{false};
  std::string source;          // "--config FILE" or "plant pid N: FILE"
  std::string hash;
  bool lockstep{true};
  double dt{1e-3};
  double speed_factor{1.0};
  double reach_threshold{1e-3};
  std::int64_t last_tick{-1};
  double watchdog_s{2.0};
};

// ------------------------------------------------------------------------------ local host

/// /proc facts about a pid on this host.
struct ProcInfo {
  bool exists{false};
  char state{'?'};        // R S D T t Z X ...
  std::string comm;       // /proc/PID/comm
  std::vector<std::string> cmdline;
  std::string cwd;
  double age_s{-1};       // since the process started
};
ProcInfo ReadProc(int pid);
std::string LocalHostName();
/// Local processes whose command line carries "--tag T" for a quadsmc executable: tag -> pids.
std::map<std::string, std::vector<int>> LocalTags();

// ------------------------------------------------------------------------------ snapshot

struct StatusPoint {
  std::int64_t src_ns{0};
  std::int64_t recv_ns{0};
  std::int64_t tick{0};
  double t{0};
  std::int64_t misses{0};
  std::int32_t state{0};
};

/// One process as seen through its Status instance (vehicle, role, pid).
struct ProcessTrack {
  msg::Status last;  // the newest Status sample
  std::int64_t last_src_ns{0};
  std::int64_t last_recv_ns{0};
  std::int64_t first_recv_ns{0};
  int samples{0};
  std::deque<StatusPoint> history;  // newest last, bounded
  bool gone{false};                 // the instance became not alive (left / lease expired)
  std::int64_t gone_ns{0};
  std::optional<dds::Guid> participant;
};
using ProcessKey = std::tuple<std::int32_t, std::int32_t, std::int32_t>;  // vehicle, role, pid

struct TelemetryPoint {
  std::int64_t recv_ns{0};
  std::int64_t src_ns{0};
  std::int64_t tick{0};
  double t{0};
  double s1{0};
  double s2{0};
  std::int32_t phase{0};
  std::int32_t variant{0};
};

/// Shadow comparison of one standby (docs/control-room.md): the command it offers at a step
/// (what a swap at that step would apply) against the command of the active variant of the same
/// step, from the Telemetry tap (best effort: the steps the tool received from both).
struct ShadowPoint {
  double t{0};
  double du1{0};
  double dyaw{0};
};
struct ShadowTrack {
  std::int64_t tick{-1};  // the newest step compared
  double t{0};
  double du1{0};          // |u1_offer - u1_applied| at `tick` [m/s^2]
  double dyaw{0};         // |yaw_rate_offer - yaw_rate_applied| [rad/s]
  double du1_max{0};      // the largest over the last kShadowWindowS of simulated time
  double dyaw_max{0};
  std::uint64_t samples{0};
  std::deque<ShadowPoint> window;
};
/// The window of the shadow maxima [s of simulated time] (as shadow.csv's).
inline constexpr double kShadowWindowS = 1.0;

/// Statistics of one topic as received by the tool's own (light) reader.
struct TopicTrack {
  TopicId id{TopicId::kStatus};
  bool subscribed{false};
  std::uint64_t samples{0};
  struct Arrival {
    std::int64_t source_ns;
    std::int64_t received_ns;
    dds::InstanceHandle writer;  // publication handle
  };
  std::deque<Arrival> recent;                     // ~3 s of arrivals
  std::map<std::int32_t, std::int64_t> last_tick; // per vehicle, this tap (gap counting)
  std::map<std::int32_t, std::int64_t> max_tick;  // per vehicle, ever seen
  std::uint64_t gaps{0};        // missing ticks (this reader's view: lost or not yet sent)
  std::uint64_t out_of_order{0};
  std::uint32_t sample_lost{0};  // SAMPLE_LOST status of the tool's reader
  std::uint32_t incompatible{0}; // REQUESTED_INCOMPATIBLE_QOS of the tool's reader
};

/// A `quadsmc agent` as seen through its AgentReport heartbeat (4 Hz).
struct AgentTrack {
  std::string host;             // its hosts[].name
  int pid{0};
  int running{0};               // processes it runs now
  std::int64_t last_recv_ns{0};
};

struct Snapshot {
  std::int64_t now_ns{0};
  std::string local_host;
  dds::Guid self;
  std::map<dds::Guid, dds::ParticipantInfo> participants;
  std::map<dds::Guid, dds::EndpointInfo> writers;
  std::map<dds::Guid, dds::EndpointInfo> readers;
  std::map<ProcessKey, ProcessTrack> processes;
  std::map<std::int32_t, std::deque<TelemetryPoint>> telemetry;  // per vehicle, newest last
  /// per vehicle, per standby variant
  std::map<std::int32_t, std::map<std::int32_t, ShadowTrack>> shadow;
  std::map<TopicId, TopicTrack> topics;
  std::map<int, ProcInfo> local;  // pid -> /proc facts for processes on this host
  std::map<int, AgentTrack> agents;  // pid -> the agents heard (multi-host runs)
  /// quadsmc-ROLE processes on this host started with the tool's --tag (whether or not DDS
  /// sees them: a stopped or dead process does not answer discovery).
  std::map<int, ProcInfo> tagged;
  RunConfig config;
  std::string connection;
  std::string join_option;        // JoinOption of the tool's arguments
  bool multihost{false};          // joined a multi-host run through --config
  std::string joined_xml;         // JoinedXml of the tool's arguments
  double observed_s{0};           // how long the tool has been listening
};

// ------------------------------------------------------------------------------ observer

class Observer {
 public:
  struct Options {
    bool telemetry{false};    // subscribe to Telemetry (best effort, latest only)
    bool all_topics{false};   // top: best-effort taps on every data topic
    int tap_depth{4096};      // KEEP_LAST depth of the data taps
    bool taps_on_start{true}; // false: the taps start off (see SetTaps)
  };
  Observer(const CommonArgs& args, const Options& options);
  ~Observer();
  Observer(const Observer&) = delete;
  Observer& operator=(const Observer&) = delete;

  /// Takes everything that arrived.
  void Poll();
  /// Polls for `seconds` (waking on Status samples); false when interrupted (Ctrl-C).
  bool Spin(double seconds);
  /// Waits until discovery looks complete (participants and their Status seen, nothing new
  /// for a moment) or `timeout_s` passes; false when no quadsmc process was found.
  /// `agents_suffice`: also done (returning false) once only multi-host agents answer (list).
  bool WaitDiscovery(double timeout_s, bool agents_suffice = false);
  /// The current picture (with /proc facts for local processes and the run config).
  Snapshot Snap();
  /// Creates (true) or deletes (false) the data taps. Deleted taps cost the writers nothing;
  /// top samples the data topics in short slices this way.
  void SetTaps(bool on);

  dds::Participant& participant() { return *participant_; }
  dds::Discovery& discovery() { return *discovery_; }
  const CommonArgs& args() const { return args_; }

 private:
  struct Taps;
  void PollStatus(std::int64_t now);
  void PollTaps(std::int64_t now);
  void ApplyTaps();
  void ResolveConfig(const Snapshot& s, RunConfig* out);
  CommonArgs args_;
  Options options_;
  std::int64_t start_ns_{0};
  std::unique_ptr<dds::Participant> participant_;
  std::unique_ptr<dds::Discovery> discovery_;
  std::unique_ptr<dds::Topic<quadsmc_msg_Status>> status_topic_;
  std::unique_ptr<dds::Reader<quadsmc_msg_Status>> status_reader_;
  std::unique_ptr<dds::Topic<quadsmc_msg_AgentReport>> agent_topic_;
  std::unique_ptr<dds::Reader<quadsmc_msg_AgentReport>> agent_reader_;
  std::vector<quadsmc_msg_AgentReport> agent_buf_;
  std::map<int, AgentTrack> agents_;
  std::unique_ptr<dds::WaitSet> waitset_;
  std::unique_ptr<Taps> taps_;
  bool taps_on_{false};
  bool want_taps_{false};
  std::vector<quadsmc_msg_Status> status_buf_;
  std::vector<dds::SampleMeta> meta_buf_;
  std::map<dds::InstanceHandle, ProcessKey> instance_keys_;
  std::map<ProcessKey, ProcessTrack> processes_;
  std::map<std::int32_t, std::deque<TelemetryPoint>> telemetry_;
  struct Offer {
    double t;
    double yaw_rate;
    double forward_accel;
  };
  /// Commands of the Telemetry tap not compared yet: vehicle -> tick -> variant -> command.
  std::map<std::int32_t, std::map<std::int64_t, std::map<std::int32_t, Offer>>> offers_;
  std::map<std::int32_t, std::map<std::int32_t, ShadowTrack>> shadow_;
  void CompareOffers();
  std::map<TopicId, TopicTrack> topics_;
  std::optional<RunConfig> config_cache_;
  std::string config_cache_key_;
};

/// True when a tool may subscribe to the data topics: a plant is running and no process is in
/// its start-up handshake (states starting/ready), in which the nodes count matched readers.
bool TapsAreSafe(const std::map<ProcessKey, ProcessTrack>& processes);
/// Waits (Status only) until TapsAreSafe; false after `timeout_s` or on Ctrl-C.
bool WaitUntilSafeToSubscribe(const dds::Participant& participant, double timeout_s);

// ------------------------------------------------------------------------------ assessment

struct Convergence {
  std::string state{"unknown"};  // reached / converging / diverging / unknown
  double s1{0};
  double s2{0};
  std::int32_t phase{-1};
  std::int64_t tick{-1};
  int samples{0};
};

/// A supervision restart as the restarted process announces it at the start of its Status
/// detail (QUADSMC_RESTART_NOTE, quadsmc/launch/supervisor.hpp RestartNote): "restarted 2/10 at
/// 15:02:01.345 UTC: pid 811 was killed by signal 9 (Killed) at step 4608".
struct RestartInfo {
  int count{0};        // this process is restart number `count` of its role/variant
  int limit{0};        // supervision.restart_limit
  std::string at_utc;  // when it was started, "15:02:01.345 UTC"
  std::string cause;   // what happened to its predecessor
};
/// The restart note at the start of `detail`; nullopt when the detail does not start with one.
std::optional<RestartInfo> ParseRestartNote(const std::string& detail);

struct ProcessReport {
  ProcessKey key;
  std::string role;
  std::string host;
  std::string version;
  std::string config_hash;
  std::string detail;
  std::int32_t state{0};
  std::int32_t variant{-1};
  bool active{false};
  std::int32_t fleet_vehicles{0};  // a fleet's role (docs/fleet.md): the vehicles it serves
  std::int32_t shard{-1};          // a fleet's controller: its shard of `shards`
  std::int32_t shards{0};
  std::int64_t tick{-1};
  double t{0};
  double uptime_s{0};
  double age_s{0};               // since its last Status (local clock, skew corrected)
  double interval_s{-1};         // measured Status period (-1 unknown)
  std::optional<std::int64_t> lag_steps;  // > 0: behind the plant; feeders: < 0 ahead
  char proc_state{'?'};          // local /proc state, '?' remote/unknown, 'X' gone
  bool gone{false};
  std::optional<RestartInfo> restart;  // restarted by supervision (from its detail)
  Level level{Level::kOk};
  std::vector<std::string> reasons;
};

/// The role as the tables show it: "plant", "controller[amsmc-ssosm*]" (* the applied one); a
/// fleet's (docs/fleet.md) "plant[fleet of 100]", "controller[hover 0/2]" (the variant it runs
/// for its slice's first vehicle, its shard of the shards).
std::string RoleText(const ProcessReport& p);

struct VehicleReport {
  std::int32_t vehicle{0};
  std::int32_t fleet_vehicles{0};  // a fleet (docs/fleet.md): its vehicles, from vehicle on
  std::int32_t fleet_shards{0};    // its controller shards
  Level level{Level::kOk};
  std::vector<std::string> reasons;
  std::int32_t active_variant{-1};
  std::int32_t active_pid{-1};
  std::int64_t tick{-1};
  double t{0};
  double rtf{-1};
  double rate_hz{-1};
  std::string mode{"unknown"};
  std::int64_t last_tick{-1};
  Convergence convergence;
  std::string stall;            // who holds the step, when stalled
  std::map<std::int32_t, ShadowTrack> shadow;  // per standby variant (docs/control-room.md)
};

struct Finding {
  Level level{Level::kOk};
  std::string area;    // roles, process, lockstep, qos, topics, discovery, clock, config
  std::string what;    // one line
  std::string why;     // explanation
  std::string hint;    // what to do
};

struct OtherParticipant {
  dds::Guid guid;
  std::string process;
  std::string host;
  int pid{-1};
  std::string kind;    // "agent", "launcher", "tool", "foreign"
  std::string state;   // agents: "idle", "running N process(es)", "silent X s"
  /// The DDS vendor by the GUID prefix's first two bytes (the RTPS vendor id, where DDS-RTPS 2.x
  /// §9.3.1.5 puts it and Cyclone, Fast DDS, OpenDDS do): "01.0f", and its name or "".
  std::string vendor_id;
  std::string vendor;
  std::vector<std::string> endpoints;  // "reader quadsmc_PlantState (quadsmc::msg::PlantState)"
};

/// The vendor id of a participant by its GUID prefix ("01.10") and the vendor's name ("" when
/// not one of the known ones).
std::pair<std::string, std::string> VendorOfGuid(const dds::Guid& guid);

struct Report {
  std::vector<ProcessReport> processes;
  std::vector<VehicleReport> vehicles;
  std::vector<Finding> findings;  // doctor
  std::vector<OtherParticipant> others;
  std::map<std::string, double> clock_offset_s;  // per remote host
  Level worst{Level::kOk};
  bool nothing{true};   // no quadsmc process found
};

/// Levels and reasons for every process and vehicle; with `deep` also the doctor's findings
/// (QoS matrix, endpoints without peers, discovery configuration, clock skew, stall analysis).
Report Assess(const Snapshot& s, bool deep);
/// QoS mismatches (writer/reader pairs, the tool's own endpoints excluded) per topic name.
std::map<std::string, int> QosMismatchesByTopic(const Snapshot& s);
/// 0 OK, 1 WARN, 4 ERROR/STALE, 5 nothing found.
int ExitCodeOf(const Report& r);
/// The role a participant plays (from the processes' Status), or "" when none.
std::string RoleOfParticipant(const Snapshot& s, const dds::Guid& participant);
/// The role id of a quadsmc-ROLE executable path, -1 otherwise.
int RoleOfExecutable(const std::string& path);
/// The report as JSON (status --json, top --json).
std::string ReportJson(const Snapshot& s, const Report& r, double answered_s);
/// "controller pid 123 (vm)" for a participant, or its process name / GUID.
std::string DescribeParticipant(const Snapshot& s, const dds::Guid& participant);

// ------------------------------------------------------------------------------ fields (echo)

enum class FieldKind { kI32, kI64, kF64, kText };
struct Field {
  std::string name;   // "x", "start.tau_d1", "host"
  FieldKind kind;
  std::size_t offset;
  std::size_t size;   // kText: the char array size
};
const std::vector<Field>& FieldsOf(TopicId id);
/// The value of `f` in the sample at `base`, as text (doubles in shortest round-trip form).
std::string FormatField(const void* base, const Field& f);
/// Shortest round-trip text of a double.
std::string Num17(double v);

// ------------------------------------------------------------------------------ verbs

/// Wall seconds since the first call (a verb calls it first thing: "answered in").
double SinceStart();
int ListMain(const CommonArgs& a);
int StatusMain(const CommonArgs& a, double window_s);
int DoctorMain(const CommonArgs& a, double window_s);
/// slice_s: listen to the data topics this long per refresh (0: not at all, >= period: always).
int TopMain(const CommonArgs& a, int iterations, double period_s, double slice_s);
struct EchoArgs {
  std::string topic;
  bool csv{false};
  bool once{false};
  std::vector<std::string> fields;
  std::string qos;
  long count{-1};
  int vehicle{-1};
  double duration_s{-1};
  bool now{false};
};
int EchoMain(const CommonArgs& a, const EchoArgs& e);
struct HzArgs {
  std::string topic;
  int window{1000};
  double duration_s{-1};
  int vehicle{-1};
  bool now{false};
  bool continuous{false};  // listen all the time (default: in slices above 2 kHz)
};
int HzMain(const CommonArgs& a, const HzArgs& h);
/// Parses echo's --qos spec ("reliable,transient-local,deadline=10ms,keep-last=8"); throws
/// std::invalid_argument naming the bad item.
dds::Qos ParseQosSpec(const std::string& spec, const dds::Qos& base);

/// Human formatting helpers.
std::string Seconds(double s);        // "0.31 s", "12 ms"
std::string RoleLabel(std::int32_t role);
std::string StateLabel(std::int32_t state);
/// "shadow hover: |du1| 0.012 (max 0.02)  |dyaw| ... over 1 s, step K" (status, top).
std::string ShadowLine(std::int32_t variant, const ShadowTrack& t);

}  // namespace quadsmc::health
