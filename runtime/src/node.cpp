#include "quadsmc/runtime/node.hpp"

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/dds/security.hpp"
#include "quadsmc/record/parts.hpp"
#include "quadsmc/runtime/realtime.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <algorithm>
#include <cstdlib>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <limits>
#include <thread>

#ifndef QUADSMC_VERSION
#define QUADSMC_VERSION "0.0.0"
#endif

namespace quadsmc::runtime {

const char* RoleName(std::int32_t role) {
  switch (role) {
    case kPlant: return "plant";
    case kGuidance: return "guidance";
    case kDisturbance: return "disturbance";
    case kController: return "controller";
    case kMonitor: return "monitor";
    default: return "tool";
  }
}

const char* StateName(std::int32_t state) {
  switch (state) {
    case kStarting: return "starting";
    case kReady: return "ready";
    case kRunning: return "running";
    case kDone: return "done";
    default: return "failed";
  }
}

namespace {
std::string ParticipantXml(const config::Scenario& sc, const NodeArgs& a, Role role) {
  if (a.tag.empty() && a.domain < 0) return {};
  dds::LoopbackOptions options;
  if (!sc.security.dir.empty()) {
    options.security_xml = dds::SecurityConfigXml(sc.security.dir, RoleName(role));
  }
  return dds::LoopbackConfigXml(a.tag, options);  // domain isolation: tag "", no <Tag>
}
std::string HostName() {
  char buf[64] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "?";
  return buf;
}
}  // namespace

dds::Qos Bus::DataQos() {
  return dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll();
}

dds::Qos Bus::ReferenceQos(std::int32_t window) {
  return DataQos().TransientLocal(window + 1024);
}

dds::Qos Bus::StatusQos() {
  return dds::Qos().Reliable().TransientLocal(1).KeepLast(1);
}

Bus::Bus(const config::Scenario& scenario, const NodeArgs& args, Role role)
    : sc(scenario),
      vehicle(scenario.scenario.vehicle_id),
      participant(static_cast<std::uint32_t>(args.domain >= 0 ? args.domain : scenario.dds.domain),
                  ParticipantXml(scenario, args, role)),
      status_topic_(participant),
      role_(role),
      variant_(role == kController ? args.variant : -1),
      status_writer_(participant, status_topic_, StatusQos()),
      status_reader_(participant, status_topic_, StatusQos()) {
  buf_.reserve(64);
  meta_.reserve(64);
  if (const char* note = std::getenv("QUADSMC_RESTART_NOTE")) restart_note_ = note;
  recorders_ = args.recorders;
  if (!args.record_part.empty()) {
    part_ = std::make_unique<record::PartWriter>();
    part_->Open(args.record_part, RecordRank(scenario, role, variant_));
  }
  // Cyclone's receive and event threads exist now, with normal scheduling (they do not inherit
  // the main thread's): a step's samples pass through them, so they get the role's priority.
  if (scenario.scenario.mode == config::RunMode::kRealtime) {
    PromoteAllThreads(RolePriority(role, scenario.scenario.realtime_priority));
  }
}

Bus::~Bus() {
  if (part_ != nullptr) {
    try {
      part_->Close();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "quadsmc-%s: %s\n", RoleName(role_), e.what());
    }
  }
}

void Bus::RecordBytes(Tick k, const char* topic) {
  const auto t_ns = static_cast<std::uint64_t>(k) * static_cast<std::uint64_t>(sc.scenario.tick_ns);
  part_->Append(topic, t_ns, record_buf_.data(), record_buf_.size());
}

bool Bus::ReadersMatched(const dds::WriterBase& writer, std::uint32_t role_readers) const {
  return dds::MatchedRoleReaders(writer) >= role_readers &&
         (recorders_ == 0 || dds::MatchedReadersWith(writer, dds::kRecorderUserData) >= recorders_);
}

void Bus::CloseRecording() {
  if (part_ == nullptr) return;
  std::unique_ptr<record::PartWriter> part = std::move(part_);  // Record() is a no-op from here
  part->Close();
}

std::int32_t RecordRank(const config::Scenario& sc, Role role, std::int32_t variant) {
  switch (role) {
    case kPlant: return 0;
    case kGuidance: return 1;
    case kController: {
      std::vector<controller::VariantKind> hot = sc.HotVariants();
      for (const controller::VariantKind k : sc.StartedVariants()) hot.push_back(k);  // as sim's bank
      for (std::size_t i = 0; i < hot.size(); ++i) {
        if (controller::VariantId(hot[i]) == variant) return 2 + static_cast<std::int32_t>(i);
      }
      return 1000;  // not in the lineup: after every hot variant, before the disturbance
    }
    case kDisturbance: return 2000;
    default: return 3000;
  }
}

void Bus::CheckClaim() {
  // A role (a controller: its variant) is held by one process per vehicle. The holder is the
  // process that started first among the live ones; a later one is refused before it takes part.
  // Gone ones (exited, lease expired, or a pid of this host that no longer exists: a killed
  // predecessor that its supervisor restarts) and finished ones hold nothing.
  claim_checked_ = true;
  if (role_ == kTool) return;
  // The others' Status (transient-local) may still be on its way when this process's data
  // endpoints have matched: wait until the Status writers matched and the cache stop growing
  // (100 ms without change, at most 1 s).
  {
    const Stopwatch total;
    Stopwatch quiet;
    std::uint32_t writers = status_reader_.MatchedCount();
    std::size_t known = Peers().size();
    while (quiet.seconds() < 0.1 && total.seconds() < 1.0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      const std::uint32_t w = status_reader_.MatchedCount();
      const std::size_t k = Peers().size();
      if (w != writers || k != known) {
        writers = w;
        known = k;
        quiet.Reset();
      }
    }
  }
  static const std::string self_host = HostName();
  const auto self_pid = static_cast<std::int32_t>(::getpid());
  const double my_age = uptime_.seconds();
  for (const auto& [key, s] : Peers()) {
    if (key.first != role_ || key.second == self_pid || Gone(key) || s.state >= kDone) continue;
    if (role_ == kController && s.variant != variant_) continue;
    if (s.shard != shard_ || s.lineup != lineup_) continue;  // a fleet's shards: each its own slice
    const std::string host = msg::GetText(s.host);
    if (host == self_host && ::kill(key.second, 0) != 0 && errno == ESRCH) continue;
    const double their_age = s.uptime_s + AgeOf(key);
    if (their_age < my_age || (their_age == my_age && key.second > self_pid)) continue;  // younger
    const std::string what =
        role_ == kController ? "controller " + config::VariantNameOfId(s.variant)
                             : std::string(RoleName(role_));
    throw std::runtime_error("refused: " + what + " of vehicle " + std::to_string(vehicle) +
                             " is already held by pid " + std::to_string(key.second) + " on host " +
                             host + " (" + StateName(s.state) + " at step " + std::to_string(s.tick) +
                             ", up " + std::to_string(static_cast<int>(their_age)) +
                             " s); stop that process, or run on another tag / domain");
  }
}

void Bus::PublishStatus(const StatusReport& report) {
  if (report.state == kReady && !claim_checked_) CheckClaim();
  quadsmc_msg_Status s{};
  s.vehicle_id = vehicle;
  s.role = role_;
  s.pid = static_cast<std::int32_t>(::getpid());
  s.state = report.state;
  s.tick = report.tick;
  s.waiting_tick = report.waiting_tick;
  s.waiting_role = report.waiting_role;
  s.waiting_s = report.waiting_s;
  s.verdict = report.verdict;
  s.misses = report.misses;
  s.wall_rate_hz = report.rate_hz;
  s.variant = variant_;
  s.rejected = rejected_;
  s.param_changes = param_changes_;
  s.fleet_vehicles = fleet_vehicles_;
  s.shard = shard_;
  s.shards = shards_;
  s.lineup = lineup_;
  s.active = active_ ? 1 : 0;
  s.uptime_s = uptime_.seconds();
  s.t = report.tick >= 0 ? sc.TimeOf(report.tick) : 0.0;
  // Cumulative DDS communication statuses of the watched endpoints and of the Status endpoints.
  auto read_side = [&s](const dds::ReaderBase& r) {
    s.incompatible_qos += r.RequestedIncompatibleQos().total_count;
    s.lost_samples += r.SampleLost().total_count;
    s.deadline_misses += r.RequestedDeadlineMissed().total_count;
  };
  auto write_side = [&s](const dds::WriterBase& w) {
    s.incompatible_qos += w.OfferedIncompatibleQos().total_count;
    s.deadline_misses += w.OfferedDeadlineMissed().total_count;
  };
  read_side(status_reader_);
  write_side(status_writer_);
  for (const dds::ReaderBase* r : watched_readers_) read_side(*r);
  for (const dds::WriterBase* w : watched_writers_) write_side(*w);
  msg::SetText(s.config_hash, sc.config_hash);
  static const std::string host = HostName();
  msg::SetText(s.host, host);
  msg::SetText(s.version, QUADSMC_VERSION);
  if (!report.detail.empty()) {
    msg::SetText(s.detail, report.detail);
  } else if (!restart_note_.empty() || !note_.empty()) {
    msg::SetText(s.detail, restart_note_.empty() ? note_
                           : note_.empty()       ? restart_note_
                                                 : restart_note_ + "; " + note_);
  }
  status_writer_.Write(s);
}

const std::map<std::pair<std::int32_t, std::int32_t>, quadsmc_msg_Status>& Bus::Peers() {
  while (dds::TakeWithMeta(status_reader_, &buf_, &meta_, 64) > 0) {
    for (std::size_t i = 0; i < buf_.size(); ++i) {
      const quadsmc_msg_Status& s = buf_[i];
      if (s.vehicle_id != vehicle) continue;
      const std::pair<std::int32_t, std::int32_t> key{s.role, s.pid};
      if (!meta_[i].valid) {  // its writer is gone: exited, or the participant lease expired
        if (meta_[i].state != dds::SampleMeta::State::kAlive) gone_.insert(key);
        continue;
      }
      peers_[key] = s;
      seen_[key] = std::chrono::steady_clock::now();
      gone_.erase(key);
      // Which participant announced it (new writers only: the lookup allocates).
      auto w = status_writers_.find(meta_[i].publication);
      if (w == status_writers_.end()) {
        const std::optional<dds::EndpointInfo> e = dds::MatchedWriter(status_reader_, meta_[i].publication);
        if (!e) continue;
        w = status_writers_.emplace(meta_[i].publication, e->participant).first;
      }
      if (participant_of_.find(key) == participant_of_.end()) {
        participant_of_.emplace(key, w->second);
        key_of_[w->second] = key;
      }
    }
  }
  return peers_;
}

const dds::Guid* Bus::ParticipantOf(const std::pair<std::int32_t, std::int32_t>& key) const {
  const auto it = participant_of_.find(key);
  return it == participant_of_.end() ? nullptr : &it->second;
}

const quadsmc_msg_Status* Bus::StatusOfParticipant(const dds::Guid& guid) const {
  const auto k = key_of_.find(guid);
  if (k == key_of_.end()) return nullptr;
  const auto s = peers_.find(k->second);
  return s == peers_.end() ? nullptr : &s->second;
}

double Bus::AgeOf(const std::pair<std::int32_t, std::int32_t>& key) const {
  const auto it = seen_.find(key);
  if (it == seen_.end()) return std::numeric_limits<double>::infinity();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - it->second).count();
}

const quadsmc_msg_Status* Bus::PeerOf(Role role) {
  const quadsmc_msg_Status* best = nullptr;
  for (const auto& [key, s] : Peers()) {
    if (key.first == role) best = &s;
  }
  return best;
}

bool RolesReady(Bus* bus, std::uint32_t controllers) {
  for (const Role r : {kGuidance, kDisturbance, kMonitor}) {
    const quadsmc_msg_Status* s = bus->PeerOf(r);
    if (s == nullptr || s->state < kReady) return false;
  }
  std::uint32_t ready = 0;
  for (const auto& [key, s] : bus->Peers()) {
    if (key.first == kController && s.state >= kReady) ++ready;
  }
  return ready >= controllers;
}

std::string DescribePeers(Bus* bus) {
  std::string out;
  for (const auto& [key, s] : bus->Peers()) {
    out += std::string(" ") + RoleName(key.first) + "(pid " + std::to_string(key.second) + ": " +
           StateName(s.state) + " at step " + std::to_string(s.tick) + ")";
  }
  return out.empty() ? " (no peer status seen)" : out;
}

void WaitUntil(const std::function<bool()>& ready, double timeout_s, const std::string& what) {
  const Stopwatch sw;
  while (!ready()) {
    if (dds::ShutdownRequested()) throw std::runtime_error("interrupted while waiting for " + what);
    if (sw.seconds() > timeout_s) {
      throw std::runtime_error("timed out after " + std::to_string(timeout_s) + " s waiting for " +
                               what);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

int Main(int argc, char** argv, Role role, const char* description,
         const std::function<int(const config::Scenario&, const NodeArgs&)>& body) {
  const std::string name = std::string("quadsmc-") + RoleName(role);
  CLI::App app{description, name};
  NodeArgs a;
  app.add_option("config", a.config, "scenario YAML (the same file for every role)")->required();
  app.add_option("--set", a.sets, "override a config value: key.path=value (repeatable)");
  CLI::Option* tag_opt = app.add_option("--tag", a.tag,
                 "discovery tag: an isolated loopback-only domain (as quadsmc launch does); "
                 "without it CYCLONEDDS_URI configures DDS");
  CLI::Option* domain_opt =
      app.add_option("--domain", a.domain,
                     "an isolated loopback-only domain of this DDS domain id, without a discovery "
                     "tag (as quadsmc launch does with dds.isolation: domain); replaces dds.domain")
          ->check(CLI::Range(0, 230))
          ->excludes(tag_opt);
  // Multi-host runs (docs/multihost.md): the Cyclone XML `quadsmc launch --print-dds-config
  // HOST` prints; quadsmc agent passes it. Same as CYCLONEDDS_URI=file://FILE.
  app.add_option("--dds-config", "Cyclone DDS XML file for this host (excludes --tag)")
      ->check(CLI::ExistingFile)
      ->excludes(tag_opt)
      ->excludes(domain_opt)
      ->each([](const std::string& file) {
        char* abs = ::realpath(file.c_str(), nullptr);  // CLI::ExistingFile checked it exists
        ::setenv("CYCLONEDDS_URI", ("file://" + std::string(abs ? abs : file.c_str())).c_str(), 1);
        std::free(abs);
      });
  if (role == kMonitor) app.add_option("--out", a.out, "output directory")->required();
  if (role != kMonitor) {
    app.add_option("--record-part", a.record_part,
                   "append this role's data-topic samples to this part file (launch merges the "
                   "parts into run.mcap; docs/recording.md)");
    app.add_option("--recorders", a.recorders,
                   "wait for this many readers of launch's recorder (launch --record) on each data "
                   "writer before the first sample");
  }
  std::string shard_text;
  if (role == kController) {
    app.add_option("--shard", shard_text,
                   "a fleet (docs/fleet.md): I/N, this controller serves the I-th of N slices of the "
                   "fleet's vehicles (default 0/1: all of them)");
    app.add_option("--lineup", a.lineup,
                   "a fleet (docs/fleet.md): which variant of each vehicle's lineup this controller "
                   "runs: 0 its initial variant (default), 1.. its standbys in order")
        ->check(CLI::Range(0, 16));
  } else if (role == kPlant || role == kMonitor || role == kGuidance) {
    app.add_option("--shards", a.shards, "a fleet (docs/fleet.md): the number of controller shards")
        ->check(CLI::Range(1, 64));
  }
  if (role == kMonitor) {
    app.add_flag("--no-telemetry", a.no_telemetry,
                 "a fleet (docs/fleet.md): judge every vehicle's rows but write no telemetry.csv");
  }
  std::string variant_name = "amsmc-ssosm";
  std::string replay_swaps;
  if (role == kController) {
    app.add_option("--variant", variant_name,
                   "controller variant: amsmc-ssosm (default), amsmc-fosm, amsmc-sta, pid, hover, or "
                   "the name of one of the scenario's variants.plugins");
    app.add_option("--replay-swaps", replay_swaps,
                   "STEP:VARIANT_ID,...: the swaps that took effect before this process joined "
                   "(launch passes them; the re-sync by replay applies them)");
  }
  app.footer("Exit codes: 0 ok (monitor: verdict passes), 1 verdict fails (monitor), 2 bad input, "
             "3 runtime failure (DDS, stall, peer lost).");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (!shard_text.empty()) {
    const std::size_t slash = shard_text.find('/');
    char* e1 = nullptr;
    char* e2 = nullptr;
    const long i = slash == std::string::npos ? -1 : std::strtol(shard_text.c_str(), &e1, 10);
    const long n = slash == std::string::npos ? -1 : std::strtol(shard_text.c_str() + slash + 1, &e2, 10);
    if (slash == std::string::npos || e1 != shard_text.c_str() + slash || *e2 != '\0' || n < 1 || n > 64 ||
        i < 0 || i >= n) {
      std::cerr << name << ": --shard: '" << shard_text << "' is not I/N with 0 <= I < N <= 64\n";
      return 2;
    }
    a.shard = static_cast<std::int32_t>(i);
    a.shards = static_cast<std::int32_t>(n);
  }
  // A builtin is checked before the scenario loads; a plugin's name is the scenario's.
  const bool builtin = controller::ParseVariant(variant_name).has_value();
  if (role == kController && builtin) {
    a.variant = controller::VariantId(*controller::ParseVariant(variant_name));
  if (role == kController) {
    std::size_t pos = 0;
    while (pos < replay_swaps.size()) {
      const std::size_t end = std::min(replay_swaps.find(',', pos), replay_swaps.size());
      const std::string item = replay_swaps.substr(pos, end - pos);
      const std::size_t colon = item.find(':');
      char* e1 = nullptr;
      char* e2 = nullptr;
      const long long step = colon == std::string::npos ? -1 : std::strtoll(item.c_str(), &e1, 10);
      const long id = colon == std::string::npos ? -1 : std::strtol(item.c_str() + colon + 1, &e2, 10);
      if (colon == std::string::npos || e1 != item.c_str() + colon || *e2 != '\0' || step < 0 ||
          !controller::VariantFromId(static_cast<std::int32_t>(id)).has_value()) {
        std::cerr << name << ": --replay-swaps: '" << item << "' is not STEP:VARIANT_ID\n";
        return 2;
      }
      a.replay_swaps.push_back({step, static_cast<std::int32_t>(id)});
      pos = end + 1;
    }
  }
  }
  try {
    const config::Scenario sc = config::LoadScenario(a.config, a.sets);
    if (sc.fleet.count <= 1 && sc.guidance.law == guidance::GuidanceLaw::kFollow) {  // docs/fleet.md
      std::cerr << name << ": " << a.config
                << ": guidance.law follow: a follower flies only in its fleet (quadsmc sim runs it)\n";
      return 2;
    }
    if (sc.fleet.count <= 1 && (a.shards != 1 || a.shard != 0 || a.no_telemetry || a.lineup != 0)) {
      std::cerr << name << ": --shard/--shards/--lineup/--no-telemetry: " << a.config << " is not a fleet (fleet.count = 1)\n";
      return 2;
    }
    if (role == kController && !builtin) {
      const auto kind = sc.KindOf(variant_name);
      if (!kind) {
        std::cerr << name << ": --variant: unknown variant '" << variant_name << "' (known: "
                  << sc.VariantNames() << ")\n";
        return 2;
      }
      a.variant = controller::VariantId(*kind);
    }
    std::fprintf(stderr, "%s: role=%s pid=%d domain=%d tag=%s config=%s hash=%s mode=%s\n",
                 name.c_str(), RoleName(role), static_cast<int>(::getpid()),
                 a.domain >= 0 ? a.domain : sc.dds.domain,
                 a.domain >= 0 ? "(none: domain isolation)"
                 : a.tag.empty() ? "(CYCLONEDDS_URI)" : a.tag.c_str(), a.config.c_str(),
                 sc.config_hash.c_str(),
                 sc.scenario.mode == config::RunMode::kLockstep ? "lockstep" : "realtime");
    if (sc.scenario.mode == config::RunMode::kRealtime) {
      // Before the participant: Cyclone's threads inherit the policy.
      const SchedulingResult rt = EnterRealtime(RolePriority(role, sc.scenario.realtime_priority));
      std::fprintf(stderr, "%s: %s\n", name.c_str(), rt.message.c_str());
    }
    dds::InstallSignalHandlers();
    return body(sc, a);
  } catch (const ConfigError& e) {
    std::cerr << e.what();
    return 2;
  } catch (const controller::PluginError& e) {  // its command withheld: the plant fails over
    std::cerr << name << ": " << e.what() << "; this step's command is withheld\n";
    return kExitPluginRefused;
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << '\n';
    return 3;
  }
}

}  // namespace quadsmc::runtime
