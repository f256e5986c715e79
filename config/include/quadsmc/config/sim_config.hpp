#pragma once
/// The simulation config: what the closed loop is (timing, the plant, its initial state, the
/// guidance, disturbance, controller and monitor parameters, the controller variants and their
/// schedule). Read from a scenario file block by block (config/yaml_reader.hpp); the deployment
/// blocks (where and how processes run) are config/deployment.hpp. Everything in process (`sim`,
/// the stepper, the components) needs this and nothing else.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "quadsmc/config/uncertainty.hpp"
#include "quadsmc/config/yaml_reader.hpp"
#include "quadsmc/controller/amsmc.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/disturbance/disturbance.hpp"
#include "quadsmc/guidance/guidance.hpp"
#include "quadsmc/monitor/monitor.hpp"
#include "quadsmc/plant/plant.hpp"

namespace quadsmc::config {

enum class RunMode { kLockstep, kRealtime };

struct ScenarioBlock {
  std::string name{"paper"};
  std::uint64_t random_seed{1};
  std::int64_t tick_ns{1000000};  // base period h [ns]
  double duration_s{30.0};        // simulated window [s]
  std::int32_t vehicle_id{1};
  RunMode mode{RunMode::kLockstep};
  double speed_factor{1.0};       // realtime mode: simulated seconds per wall second
  std::int32_t realtime_priority{20};  // realtime mode: SCHED_FIFO priority of the roles (0: off)
  template <class A>
  void Visit(A& a) {
    static constexpr EnumName<RunMode> kModes[] = {{"lockstep", RunMode::kLockstep},
                                                   {"realtime", RunMode::kRealtime}};
    a("name", name);
    a("random_seed", random_seed);
    a("tick_ns", tick_ns);
    a("duration_s", duration_s);
    a("vehicle_id", vehicle_id);
    a.Enum("mode", mode, kModes);
    a("speed_factor", speed_factor);
    a("realtime_priority", realtime_priority);
  }
};

/// Initial condition in the paper's terms (Section V): p(0), theta(0), psi(0) and the chained
/// x1(0), x2(0); the world velocity follows from the reference at t0 (E24).
struct InitialBlock {
  std::array<double, 3> position{{2.5, 0.0, 6.0}};  // [m]
  double theta{0.2617993877991494};                 // [rad]
  double psi{-0.7853981633974483};                  // [rad]
  double x1{0.5};                                   // [m/s]
  double x2{0.5};                                   // [m/s]
  double vz{0.0};                                   // [m/s]
  double theta_rate{0.0};                           // [rad/s]
  double psi_rate{0.0};                             // [rad/s] (Level D)
  template <class A>
  void Visit(A& a) {
    a("position", position);
    a("theta", theta);
    a("psi", psi);
    a("x1", x1);
    a("x2", x2);
    a("vz", vz);
    a("theta_rate", theta_rate);
    a("psi_rate", psi_rate);
  }
};

/// One scheduled swap: the named variant takes over at t_s, i.e. at the definite step t_s / h.
struct ScheduleEntry {
  double t_s{0};        // (0, duration_s], a whole number of tick_ns steps, strictly increasing
  std::string variant;  // a variant name (controller/variants.hpp)
  template <class A>
  void Visit(A& a) {
    a("t_s", t_s);
    a("variant", variant);
  }
};

/// The `variants:` block: the controller variants run hot, the one active at t0, a reproducible
/// swap schedule, and every variant's parameters (controller::VariantsParams, same level).
/// A scheduled variant that is neither `initial` nor a standby is added to the hot set
/// automatically, after the standbys (in order of first appearance), so that it tracks the plant
/// from t0 and takes over aligned; `Scenario::HotVariants()` gives the resulting set.
struct VariantsBlock {
  controller::VariantKind initial{controller::VariantKind::kAmsmcSsosm};
  std::vector<std::string> standbys{"hover"};  // hot standbys; order = failover priority
  std::vector<ScheduleEntry> schedule;
  /// External controller variants (docs/external-controller.md): processes this project does not
  /// start, speaking the wire protocol (any language). Wire id kExternalVariantBase + index.
  /// Names unique, not a builtin's; never in initial / standbys / schedule / an event's swap.
  std::vector<std::string> external;
  controller::VariantsParams params;
  template <class A>
  void Visit(A& a) {
    using controller::VariantKind;
    static constexpr EnumName<VariantKind> kVariants[] = {
        {"amsmc-ssosm", VariantKind::kAmsmcSsosm}, {"amsmc-fosm", VariantKind::kAmsmcFosm},
        {"amsmc-sta", VariantKind::kAmsmcSta},     {"pid", VariantKind::kPid},
        {"hover", VariantKind::kHover}};
    a.Enum("initial", initial, kVariants);
    a("standbys", standbys);
    a("schedule", schedule);
    a("external", external);
    params.Visit(a);  // bumpless, fosm, sta, pid, hover
  }
};

/// The wire id of variants.external[0]; external[i] is kExternalVariantBase + i.
inline constexpr std::int32_t kExternalVariantBase = 200;
/// The highest number of external variants (ids 200..207): with the builtins, within the
/// plant's per-step answer set (plant::AnswerSet::kCapacity = 16).
inline constexpr std::int32_t kMaxExternalVariants = 8;

/// One entry of the `events:` block (docs/control-room.md): at t_s, `action` happens, spelled
/// as the live command that would do it: "swap VARIANT" (as `quadsmc swap VARIANT`),
/// "set KEY=VALUE" (as `quadsmc param set KEY=VALUE`; KEY a live-settable controller.* key),
/// "start VARIANT" / "stop VARIANT" (as `quadsmc start|stop VARIANT`).
struct EventEntry {
  double t_s{0};       // (0, duration_s], a whole number of tick_ns steps, non-decreasing
  std::string action;  // "swap pid", "set controller.gamma=200"
  template <class A>
  void Visit(A& a) {
    a("t_s", t_s);
    a("action", action);
  }
};

/// The block a live-settable key belongs to (its first path element).
enum class ParamBlock { kController, kGuidance, kDisturbance };

/// A validated parameter change of the events (or a live one): from `step` on, every controller
/// variant runs with `controller`, guidance with `guidance` and the disturbance injector with
/// `disturbance` (each block with this and every earlier change applied). `block` says which of
/// them this change changes.
struct ParamAt {
  Tick step{0};
  std::string key;    // "controller.gamma"
  std::string value;  // as written: "200"
  ParamBlock block{ParamBlock::kController};
  controller::AmsmcParams controller;
  guidance::GuidanceParams guidance;
  disturbance::DisturbanceParams disturbance;
};

/// The last of timeline[*next ..] that takes effect at or before step k and changes `block`, or
/// null when none does; *next advances past every change due by k (whatever its block). Each
/// consumer of a block keeps its own *next.
[[nodiscard]] const ParamAt* ParamDueAt(const std::vector<ParamAt>& timeline, Tick k, std::size_t* next,
                                        ParamBlock block);

/// A validated swap of the schedule.
struct SwapAt {
  Tick step{0};
  controller::VariantKind to{controller::VariantKind::kAmsmcSsosm};
};

struct SimConfig {
  ScenarioBlock scenario;
  plant::PlantParams plant;
  InitialBlock initial;
  guidance::GuidanceParams guidance;
  disturbance::DisturbanceParams disturbance;
  controller::AmsmcParams controller;
  monitor::MonitorParams monitor;
  VariantsBlock variants;
  UncertaintyBlock uncertainty;  // realism options, all off in the paper scenario
  std::vector<EventEntry> events;  // the `events:` block
  /// The events' parameter changes in step order, filled by the loaders (each change validated
  /// by reloading the scenario with it, by the same rules as the file).
  std::vector<ParamAt> param_changes;

  [[nodiscard]] double dt() const { return static_cast<double>(scenario.tick_ns) * 1e-9; }
  [[nodiscard]] Tick last_tick() const;  // steps 0..last_tick are logged
  [[nodiscard]] double TimeOf(Tick k) const { return quadsmc::TimeOf(k, scenario.tick_ns); }
  /// The controllers' model of the vehicle: the plant's, times uncertainty.model's factors.
  [[nodiscard]] controller::VehicleConstants vehicle() const;
  /// `leader`: a follower's leader at step 0 (guidance.law follow, in a fleet).
  [[nodiscard]] PlantState InitialPlantState(const guidance::LeaderState* leader = nullptr) const;
  /// A variant by name: a builtin (controller/variants.hpp) or one of variants.plugins (wire id
  /// 100 + its index), or nullopt.
  [[nodiscard]] std::optional<controller::VariantKind> KindOf(const std::string& name) const;
  /// The name of a builtin or of this scenario's plugin ("plugin N" for an unknown plugin id).
  [[nodiscard]] std::string NameOf(controller::VariantKind kind) const;
  /// "amsmc-ssosm, amsmc-fosm, amsmc-sta, pid, hover[, PLUGIN...]" (for error messages).
  [[nodiscard]] std::string VariantNames() const;
  /// initial, the standbys, then the scheduled variants not among them (validated: no repeats):
  /// the controllers a launch starts with. A swap event's target is among them unless an event
  /// starts it.
  [[nodiscard]] std::vector<controller::VariantKind> HotVariants() const;
  /// The variants the events start ("start VARIANT"), in event order: not hot from t0; a launch
  /// starts their process before their step (docs/control-room.md).
  [[nodiscard]] std::vector<controller::VariantKind> StartedVariants() const;
  /// The first step variant k runs (answers PlantState): its start event's, else 0.
  [[nodiscard]] Tick StartStepOf(controller::VariantKind k) const;
  /// The first step variant k no longer runs: its stop event's, else last_tick() + 1.
  [[nodiscard]] Tick StopStepOf(controller::VariantKind k) const;
  /// The schedule and the events' swaps as steps, in order.
  [[nodiscard]] std::vector<SwapAt> SwapSchedule() const;
  /// The controller parameters that take effect at or before step k among param_changes from
  /// *next on (the last of them; *next advances past them), or null when none is due.
  [[nodiscard]] const controller::AmsmcParams* ParamsDueAt(Tick k, std::size_t* next) const;
  /// The step of t_s (a whole number of steps once validated).
  [[nodiscard]] Tick StepOf(double t_s) const;
  /// The wire id of the external variant `name` (variants.external), or -1.
  [[nodiscard]] std::int32_t ExternalVariantId(const std::string& name) const;
  /// The name of external variant `id`, or null when `id` is not one of variants.external.
  [[nodiscard]] const std::string* ExternalVariantName(std::int32_t id) const;
};

/// Opens every plugin of variants.plugins (library resolved against the scenario file
/// `doc->path()`; plugin/loader.hpp), checks its entry point and has it validate its params;
/// problems go to `doc` at the plugin's keys. Part of every loader.
void LoadPlugins(config::Document* doc, SimConfig* s);
/// Decodes the simulation blocks of `doc` into `out` (problems collected in `doc`).
void ReadSimBlocks(config::Document* doc, SimConfig* out);
/// Every range and consistency problem of a decoded simulation config, paths from the root.
[[nodiscard]] std::vector<FieldError> ValidateSim(const SimConfig& s);
/// Derived values filled after validation (the disturbance seed from scenario.random_seed, the
/// disturbance draws of uncertainty.disturbance).
void FinishSim(SimConfig* s);
/// The events' parameter changes of a validated config read from `path` with `overrides`:
/// each "set KEY=VALUE" is checked by reloading the simulation blocks with it (and the earlier
/// changes) as overrides; problems go to `doc` at the event's key. Fills s->param_changes.
/// With `parsed` (the same file, parsed once), the reloads reuse that parse.
void ExpandParamEvents(const std::string& path, const std::vector<std::string>& overrides,
                       config::Document* doc, SimConfig* s,
                       const config::ParsedFile* parsed = nullptr);
/// A live parameter change (`quadsmc param set`, docs/control-room.md) as the plant accepted
/// it: from `step` on, KEY=VALUE.
struct LiveParam {
  Tick step{0};
  std::string key;
  std::string value;
};
/// The parameter timeline of `s` (loaded from `parsed` with `overrides`) with the live changes
/// merged in: the events' and the live changes in step order (at one step the events first, then
/// the live ones in their order), each block the file with that change and every earlier one
/// applied as --set overrides, so a later event keeps an earlier live change's key. Without live
/// changes it is s.param_changes. Returns "" and sets *out, or the reason the timeline does not
/// load (the first change that is refused, worded as the events' validation: "'set K=V' is
/// refused: FILE:LINE:COL: K: ...", or "'set K=V': K ... needs a restart"); *out is then untouched.
/// Parses no YAML (reuses `parsed`) but allocates: not for a step loop.
std::string MergeLiveParams(const config::ParsedFile& parsed, const std::vector<std::string>& overrides,
                            const SimConfig& s, const std::vector<LiveParam>& live,
                            std::vector<ParamAt>* out);
/// How many of `changes` (a timeline in step order) take effect at or before step k: the
/// PlantState.param_epoch of step k.
[[nodiscard]] std::int32_t ParamEpochAt(const std::vector<ParamAt>& changes, Tick k);
/// Why `key` cannot be changed in a running run ("set"), or "" when it can: controller.*,
/// guidance.* and disturbance.* are live-settable except controller.fourier.* (the basis sizes the
/// adaptive state) and guidance.law (the law decides whether guidance publishes ahead of the
/// plant or per step); every other block needs a restart.
[[nodiscard]] std::string WhyNotLive(const std::string& key);
/// The block of a live-settable key (call only when WhyNotLive(key) is "").
[[nodiscard]] ParamBlock BlockOfKey(const std::string& key);
/// "controller", "guidance" or "disturbance": the block of a live-settable key.
[[nodiscard]] const char* BlockName(const std::string& key);
/// Guidance and disturbance publish up to dds.window steps ahead of the plant: a change of
/// theirs can take effect only after what they have published. The first step a change of
/// `key` accepted at step `now` can take effect (controller keys: now + 1).
[[nodiscard]] Tick EarliestStepOf(std::int32_t window, const std::string& key, Tick now);
/// One live-settable block's parameter as `quadsmc param list` shows it.
struct ParamRow {
  std::string key;    // "controller.gamma"
  std::string value;  // as YAML would spell it: "10", "true", "constant"
  std::string why_not_live;  // empty: a running run can change it (an event's "set")
};
/// Every controller.*, guidance.* and disturbance.* key with its value from step `step` on (the
/// changes up to that step applied), in the file's order.
[[nodiscard]] std::vector<ParamRow> ParamTable(const SimConfig& s, Tick step);
/// "set KEY=VALUE" -> key, value; "swap NAME" -> NAME. False if `action` is not of that verb.
bool ParseSetAction(const std::string& action, std::string* key, std::string* value);
bool ParseSwapAction(const std::string& action, std::string* variant);
/// "start NAME" / "stop NAME" -> NAME (events: a standby started or stopped at t_s).
bool ParseStartAction(const std::string& action, std::string* variant);
bool ParseStopAction(const std::string& action, std::string* variant);
/// Only the simulation blocks of a scenario file, strictly (other top-level blocks are not read).
/// Throws ConfigError listing every problem.
SimConfig LoadSimConfig(const std::string& path, const std::vector<std::string>& overrides = {});

/// The name of a controller variant's wire id ("amsmc-ssosm" for 0), "variant N" when unknown
/// (for the tools, which see ids in Status and Telemetry).
[[nodiscard]] std::string VariantNameOfId(std::int32_t id);
/// The same, with the external variants of `s` by name (variants.external).
[[nodiscard]] std::string VariantNameOfId(std::int32_t id, const SimConfig& s);
/// Lets VariantNameOfId(id) name the external variants of `s` too, for tools that learn a
/// run's scenario after they start (the health tools, swap with --config). Thread-safe.
void NoteExternalVariants(const SimConfig& s);
/// The wire id of an external variant noted so, by name, or -1.
[[nodiscard]] std::int32_t NotedExternalVariantId(const std::string& name);

}  // namespace quadsmc::config
