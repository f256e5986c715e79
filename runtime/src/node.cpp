#include "quadsmc/runtime/node.hpp"

#include "quadsmc/controller/variants.hpp"
#include "quadsmc/dds/security.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <limits>
#include <thread>

#ifndef QUADSMC_VERSION
#define QUADSMC_VERSION "0.0.0"
#endif

namespace quadsmc::node {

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
std::string ParticipantXml(const app::Scenario& sc, const NodeArgs& a, Role role) {
  if (a.tag.empty()) return {};
  dds::LoopbackOptions options;
  if (!sc.security.dir.empty()) {
    options.security_xml = dds::SecurityConfigXml(sc.security.dir, RoleName(role));
  }
  return dds::LoopbackConfigXml(a.tag, options);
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

dds::Qos Bus::StatusQos() {
  return dds::Qos().Reliable().TransientLocal(1).KeepLast(1);
}

Bus::Bus(const app::Scenario& scenario, const NodeArgs& args, Role role)
    : sc(scenario),
      vehicle(scenario.scenario.vehicle_id),
      participant(static_cast<std::uint32_t>(scenario.dds.domain),
                  ParticipantXml(scenario, args, role)),
      status_topic_(participant),
      role_(role),
      variant_(role == kController ? args.variant : -1),
      status_writer_(participant, status_topic_, StatusQos()),
      status_reader_(participant, status_topic_, StatusQos()) {
  buf_.reserve(64);
}

void Bus::PublishStatus(const StatusReport& report) {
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
  dds::SetText(s.config_hash, sc.config_hash);
  static const std::string host = HostName();
  dds::SetText(s.host, host);
  dds::SetText(s.version, QUADSMC_VERSION);
  dds::SetText(s.detail, report.detail);
  status_writer_.Write(s);
}

const std::map<std::pair<std::int32_t, std::int32_t>, quadsmc_msg_Status>& Bus::Peers() {
  while (status_reader_.Take(&buf_, 64) > 0) {
    for (const quadsmc_msg_Status& s : buf_) {
      if (s.vehicle_id == vehicle) {
        peers_[{s.role, s.pid}] = s;
        seen_[{s.role, s.pid}] = std::chrono::steady_clock::now();
      }
    }
  }
  return peers_;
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
         const std::function<int(const app::Scenario&, const NodeArgs&)>& body) {
  const std::string name = std::string("quadsmc-") + RoleName(role);
  CLI::App app{description, name};
  NodeArgs a;
  app.add_option("config", a.config, "scenario YAML (the same file for every role)")->required();
  app.add_option("--set", a.sets, "override a config value: key.path=value (repeatable)");
  CLI::Option* tag_opt = app.add_option("--tag", a.tag,
                 "discovery tag: an isolated loopback-only domain (as quadsmc launch does); "
                 "without it CYCLONEDDS_URI configures DDS");
  // Multi-host runs (docs/multihost.md): the Cyclone XML `quadsmc launch --print-dds-config
  // HOST` prints; quadsmc agent passes it. Same as CYCLONEDDS_URI=file://FILE.
  app.add_option("--dds-config", "Cyclone DDS XML file for this host (excludes --tag)")
      ->check(CLI::ExistingFile)
      ->excludes(tag_opt)
      ->each([](const std::string& file) {
        char* abs = ::realpath(file.c_str(), nullptr);  // CLI::ExistingFile checked it exists
        ::setenv("CYCLONEDDS_URI", ("file://" + std::string(abs ? abs : file.c_str())).c_str(), 1);
        std::free(abs);
      });
  if (role == kMonitor) app.add_option("--out", a.out, "output directory")->required();
  std::string variant_name = "amsmc-ssosm";
  if (role == kController) {
    app.add_option("--variant", variant_name,
                   "controller variant: amsmc-ssosm (default), amsmc-fosm, amsmc-sta, pid, hover");
  }
  app.footer("Exit codes: 0 ok (monitor: verdict passes), 1 verdict fails (monitor), 2 bad input, "
             "3 runtime failure (DDS, stall, peer lost).");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (role == kController) {
    const auto kind = controller::ParseVariant(variant_name);
    if (!kind) {
      std::cerr << name << ": --variant: unknown variant '" << variant_name << "' (known: "
                << controller::VariantNameList() << ")\n";
      return 2;
    }
    a.variant = controller::VariantId(*kind);
  }
  try {
    const app::Scenario sc = app::LoadScenario(a.config, a.sets);
    std::fprintf(stderr, "%s: role=%s pid=%d domain=%d tag=%s config=%s hash=%s mode=%s\n",
                 name.c_str(), RoleName(role), static_cast<int>(::getpid()), sc.dds.domain,
                 a.tag.empty() ? "(CYCLONEDDS_URI)" : a.tag.c_str(), a.config.c_str(),
                 sc.config_hash.c_str(),
                 sc.scenario.mode == app::RunMode::kLockstep ? "lockstep" : "realtime");
    dds::InstallSignalHandlers();
    return body(sc, a);
  } catch (const ConfigError& e) {
    std::cerr << e.what();
    return 2;
  } catch (const std::exception& e) {
    std::cerr << name << ": " << e.what() << '\n';
    return 3;
  }
}

}  // namespace quadsmc::node
