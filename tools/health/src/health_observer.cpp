// The health verbs' view of the domain: built-in topics, the Status heartbeats and (for top,
// status) light best-effort taps on the data topics. Nothing here writes to the domain.
#include <dirent.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "quadsmc/health/health_model.hpp"
#include "quadsmc/config/scenario.hpp"
#include "quadsmc/config.hpp"
#include "quadsmc/dds/security.hpp"

namespace quadsmc::health {

// ------------------------------------------------------------------------------ names

namespace {
struct TopicNames {
  TopicId id;
  const char* dds;
  const char* brief;
};
constexpr TopicNames kTopicNames[] = {
    {TopicId::kPlantState, "quadsmc_PlantState", "PlantState"},
    {TopicId::kReference, "quadsmc_Reference", "Reference"},
    {TopicId::kDisturbance, "quadsmc_Disturbance", "Disturbance"},
    {TopicId::kCommand, "quadsmc_Command", "Command"},
    {TopicId::kTelemetry, "quadsmc_Telemetry", "Telemetry"},
    {TopicId::kStatus, "quadsmc_Status", "Status"},
};
std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}
}  // namespace

std::optional<TopicId> ParseTopic(const std::string& name) {
  std::string n = Lower(name);
  if (n.rfind("quadsmc_", 0) == 0) n = n.substr(8);
  for (const TopicNames& t : kTopicNames) {
    if (Lower(t.brief) == n) return t.id;
  }
  return std::nullopt;
}

const char* TopicName(TopicId id) {
  for (const TopicNames& t : kTopicNames) {
    if (t.id == id) return t.dds;
  }
  return "?";
}

const char* ShortName(TopicId id) {
  for (const TopicNames& t : kTopicNames) {
    if (t.id == id) return t.brief;
  }
  return "?";
}

const char* LevelName(Level l) {
  switch (l) {
    case Level::kOk: return "OK";
    case Level::kWarn: return "WARN";
    case Level::kError: return "ERROR";
    default: return "STALE";
  }
}

std::string RoleLabel(std::int32_t role) {
  switch (role) {
    case 0: return "plant";
    case 1: return "guidance";
    case 2: return "disturbance";
    case 3: return "controller";
    case 4: return "monitor";
    case 5: return "tool";
    default: return "role" + std::to_string(role);
  }
}

std::string StateLabel(std::int32_t state) {
  switch (state) {
    case 0: return "starting";
    case 1: return "ready";
    case 2: return "running";
    case 3: return "done";
    case 4: return "failed";
    case -1: return "unseen";
    default: return "state" + std::to_string(state);
  }
}

std::string Seconds(double s) {
  char buf[32];
  if (s < 0) return "-";
  if (s < 1e-3) std::snprintf(buf, sizeof buf, "%.0f us", s * 1e6);
  else if (s < 1.0) std::snprintf(buf, sizeof buf, "%.0f ms", s * 1e3);
  else if (s < 100.0) std::snprintf(buf, sizeof buf, "%.2f s", s);
  else std::snprintf(buf, sizeof buf, "%.0f s", s);
  return buf;
}

// ------------------------------------------------------------------------------ connection

std::string DescribeConnection(const CommonArgs& a) {
  if (!a.dds_xml.empty()) {
    return "multi-host run (" + a.join_option + ": host " + a.multihost_host + "), domain " +
           std::to_string(a.domain);
  }
  if (!a.tag.empty()) {
    return "tag " + a.tag + " (isolated loopback domain), domain " + std::to_string(a.domain);
  }
  if (a.domain_isolated) {
    return "domain " + std::to_string(a.domain) + " (isolated loopback domain, no discovery tag)";
  }
  const char* uri = std::getenv("CYCLONEDDS_URI");
  return std::string("domain ") + std::to_string(a.domain) + ", " +
         (uri != nullptr && *uri != '\0' ? std::string("CYCLONEDDS_URI=") + uri
                                         : std::string("Cyclone defaults (CYCLONEDDS_URI unset)"));
}

std::string JoinOption(const CommonArgs& a) {
  if (!a.dds_xml.empty()) return a.join_option;
  if (!a.tag.empty()) return "--tag " + a.tag;
  if (a.domain_isolated) return "--domain " + std::to_string(a.domain);
  return "";
}

std::string JoinedXml(const CommonArgs& a) {
  if (!a.dds_xml.empty()) return a.dds_xml;
  const char* uri = std::getenv("CYCLONEDDS_URI");
  std::string xml;
  if (uri == nullptr) return xml;
  std::stringstream list{std::string(uri)};
  for (std::string item; std::getline(list, item, ',');) {
    while (!item.empty() && item.front() == ' ') item.erase(item.begin());
    if (item.rfind("file://", 0) == 0) {
      std::ifstream in(item.substr(7));
      std::stringstream ss;
      ss << in.rdbuf();
      xml += ss.str();
    } else {
      xml += item;
    }
  }
  return xml;
}

std::unique_ptr<dds::Participant> Join(const CommonArgs& a) {
  try {
    if (!a.dds_xml.empty()) {
      return std::make_unique<dds::Participant>(static_cast<std::uint32_t>(a.domain), a.dds_xml);
    }
    if (!a.tag.empty() || a.domain_isolated) {  // domain isolation: tag "", no <Tag>
      dds::LoopbackOptions o;
      o.verbosity = "severe";  // the tool must not spray Cyclone warnings over its output
      // A secured run (security.dir in its config): authenticate as the `tool` identity, whose
      // grant may read every topic.
      if (!a.security.empty()) o.security_xml = dds::SecurityConfigXml(a.security, "tool");
      return std::make_unique<dds::Participant>(static_cast<std::uint32_t>(a.domain),
                                                dds::LoopbackConfigXml(a.tag, o));
    }
    if (!a.security.empty()) {
      throw std::invalid_argument("--security needs --tag or --domain (without either, put the <Security> element "
                                  "in the CYCLONEDDS_URI configuration; a secured multi-host run: "
                                  "--config FILE, without --security)");
    }
    return std::make_unique<dds::Participant>(static_cast<std::uint32_t>(a.domain));
  } catch (const dds::Error& e) {
    std::string why = std::string("cannot join ") + DescribeConnection(a) + ": " + e.what();
    if (e.call() == "dds_create_participant") {
      why +=
          "\n  likely causes: no free participant index on this host (unicast discovery "
          "probes indices 0..MaxAutoParticipantIndex; too many DDS processes), or an invalid "
          "network interface in the Cyclone config";
    } else if (e.call() == "dds_create_domain") {
      why += "\n  the Cyclone XML configuration was rejected";
    }
    throw std::runtime_error(why);
  }
}

// ------------------------------------------------------------------------------ local host

std::string LocalHostName() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "?";
  // Status.host holds 63 characters.
  return std::string(buf).substr(0, 63);
}

namespace {
std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

ProcInfo ReadProc(int pid) {
  ProcInfo p;
  if (pid <= 0) return p;
  const std::string dir = "/proc/" + std::to_string(pid);
  const std::string stat = ReadAll(dir + "/stat");
  if (stat.empty()) return p;
  p.exists = true;
  const std::size_t close = stat.rfind(')');
  if (close != std::string::npos && close + 2 < stat.size()) p.state = stat[close + 2];
  p.comm = ReadAll(dir + "/comm");
  while (!p.comm.empty() && (p.comm.back() == '\n' || p.comm.back() == '\0')) p.comm.pop_back();
  const std::string cmd = ReadAll(dir + "/cmdline");
  std::string cur;
  for (char c : cmd) {
    if (c == '\0') {
      p.cmdline.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty()) p.cmdline.push_back(cur);
  char buf[4096];
  const ssize_t n = ::readlink((dir + "/cwd").c_str(), buf, sizeof buf - 1);
  if (n > 0) p.cwd.assign(buf, static_cast<std::size_t>(n));
  // Field 22 of stat (after the ")" of comm: field 3 is the state) is the start time in ticks.
  if (close != std::string::npos) {
    std::istringstream fields(stat.substr(close + 2));
    std::string f;
    unsigned long long start = 0;
    for (int i = 3; i <= 22 && fields >> f; ++i) {
      if (i == 22) start = std::strtoull(f.c_str(), nullptr, 10);
    }
    double up = 0;
    std::ifstream("/proc/uptime") >> up;
    const long hz = ::sysconf(_SC_CLK_TCK);
    if (start > 0 && hz > 0) p.age_s = up - static_cast<double>(start) / static_cast<double>(hz);
  }
  return p;
}

int RoleOfExecutable(const std::string& path) {
  const std::string base = path.substr(path.rfind('/') == std::string::npos ? 0 : path.rfind('/') + 1);
  for (int r = 0; r <= 4; ++r) {
    if (base == "quadsmc-" + RoleLabel(r)) return r;
  }
  return -1;
}

std::map<std::string, std::vector<int>> LocalTags() {
  std::map<std::string, std::vector<int>> out;
  DIR* d = ::opendir("/proc");
  if (d == nullptr) return out;
  while (dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    const int pid = std::atoi(name.c_str());
    if (pid == ::getpid()) continue;
    const ProcInfo p = ReadProc(pid);
    if (p.cmdline.empty() || p.cmdline[0].find("quadsmc") == std::string::npos) continue;
    // An agent's --tag is that of a multi-host run, which no --tag alone joins.
    if (p.cmdline.size() > 1 && p.cmdline[1] == "agent") continue;
    for (std::size_t i = 0; i + 1 < p.cmdline.size(); ++i) {
      if (p.cmdline[i] == "--tag") out[p.cmdline[i + 1]].push_back(pid);
    }
  }
  ::closedir(d);
  return out;
}

std::map<std::string, std::pair<std::string, int>> LocalMultiHostRuns() {
  std::map<std::string, std::pair<std::string, int>> out;
  DIR* d = ::opendir("/proc");
  if (d == nullptr) return out;
  auto absolute = [](const std::string& path, const std::string& cwd) {
    return path.empty() || path.front() == '/' || cwd.empty() ? path : cwd + "/" + path;
  };
  while (dirent* e = ::readdir(d)) {
    const std::string name = e->d_name;
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) continue;
    const int pid = std::atoi(name.c_str());
    if (pid == ::getpid()) continue;
    const ProcInfo p = ReadProc(pid);
    if (p.cmdline.size() < 2 || p.cmdline[0].find("quadsmc") == std::string::npos) continue;
    if (p.cmdline[1] == "agent") {  // quadsmc agent --host H CONFIG [--tag T]
      std::string host;
      std::string config;
      for (std::size_t i = 2; i < p.cmdline.size(); ++i) {
        const std::string& v = p.cmdline[i];
        if ((v == "--host" || v == "--tag") && i + 1 < p.cmdline.size()) {
          if (v == "--host") host = p.cmdline[i + 1];
          ++i;
        } else if (v.rfind("--host=", 0) == 0) {
          host = v.substr(7);
        } else if (!v.empty() && v.front() != '-' && config.empty()) {
          config = v;
        }
      }
      if (config.empty()) continue;
      auto& entry = out[absolute(config, p.cwd)];
      if (!host.empty()) entry.first = host;
      ++entry.second;
      continue;
    }
    // quadsmc-ROLE CONFIG --dds-config FILE: a process an agent started.
    if (RoleOfExecutable(p.cmdline[0]) >= 0 &&
        std::find(p.cmdline.begin(), p.cmdline.end(), "--dds-config") != p.cmdline.end()) {
      ++out[absolute(p.cmdline[1], p.cwd)].second;
    }
  }
  ::closedir(d);
  return out;
}

// ------------------------------------------------------------------------------ taps

namespace {

// Marked as a tool's (dds/builtin.hpp): the roles' start-up handshakes do not count it.
dds::Qos TapQos(int depth) { return dds::Qos().BestEffort().KeepLast(depth).UserData(dds::kToolUserData); }

template <class T>
struct Tap {
  TopicId id;
  dds::Topic<T> topic;
  dds::Reader<T> reader;
  std::vector<T> buf;
  std::vector<dds::SampleMeta> meta;
  Tap(const dds::Participant& p, TopicId topic_id, const dds::Qos& qos)
      : id(topic_id), topic(p), reader(p, topic, qos) {}

  template <class Each>
  void Poll(TopicTrack* track, std::int64_t now, Each each) {
    track->subscribed = true;
    while (dds::TakeWithMeta(reader, &buf, &meta, 256) > 0) {
      for (std::size_t i = 0; i < buf.size(); ++i) {
        if (!meta[i].valid) continue;
        const T& s = buf[i];
        ++track->samples;
        track->recent.push_back({meta[i].source_ns, meta[i].received_ns, meta[i].publication});
        auto& mx = track->max_tick[s.vehicle_id];
        mx = std::max(mx, s.tick);
        auto it = track->last_tick.find(s.vehicle_id);
        if (it != track->last_tick.end()) {
          const std::int64_t d = s.tick - it->second;
          if (d > 1) track->gaps += static_cast<std::uint64_t>(d - 1);
          if (d <= 0) ++track->out_of_order;
          it->second = std::max(it->second, s.tick);
        } else {
          track->last_tick[s.vehicle_id] = s.tick;
        }
        each(s, meta[i]);
      }
      if (buf.size() < 256) break;
    }
    while (!track->recent.empty() && track->recent.front().received_ns < now - 3'000'000'000LL) {
      track->recent.pop_front();
    }
    track->sample_lost = reader.SampleLost().total_count;
    track->incompatible = reader.RequestedIncompatibleQos().total_count;
  }
};

}  // namespace

struct Observer::Taps {
  std::unique_ptr<Tap<quadsmc_msg_PlantState>> plant;
  std::unique_ptr<Tap<quadsmc_msg_Reference>> reference;
  std::unique_ptr<Tap<quadsmc_msg_Disturbance>> disturbance;
  std::unique_ptr<Tap<quadsmc_msg_Command>> command;
  std::unique_ptr<Tap<quadsmc_msg_Telemetry>> telemetry;
};

namespace {

/// What the assessment needs of a run's scenario; `source` says where the scenario came from.
RunConfig RunConfigOf(const config::Scenario& sc, const std::string& source) {
  config::NoteExternalVariants(sc);  // top / status / doctor name its external variants
  RunConfig rc;
  rc.known = true;
  rc.source = source;
  rc.hash = sc.config_hash;
  rc.lockstep = sc.scenario.mode == config::RunMode::kLockstep;
  rc.dt = sc.dt();
  rc.speed_factor = sc.scenario.speed_factor;
  rc.reach_threshold = sc.monitor.reach_threshold;
  rc.last_tick = sc.last_tick();
  rc.watchdog_s = sc.dds.watchdog_s;
  return rc;
}

}  // namespace

// ------------------------------------------------------------------------------ observer

Observer::Observer(const CommonArgs& args, const Options& options)
    : args_(args), options_(options), start_ns_(dds::WallClockNs()) {
  if (!args_.config.empty()) {
    // Validated here so that a bad --config is reported before anything else.
    const config::Scenario sc = config::LoadScenario(args_.config, args_.sets);
    const RunConfig rc = RunConfigOf(sc, "--config " + args_.config);
    config_cache_ = rc;
    config_cache_key_ = "--config";
    if (args_.security.empty()) args_.security = sc.security.dir;
  }
  participant_ = Join(args_);
  discovery_ = std::make_unique<dds::Discovery>(*participant_);
  status_topic_ = std::make_unique<dds::Topic<quadsmc_msg_Status>>(*participant_);
  // Matches the nodes' Status writers (reliable, transient-local): the latest Status of every
  // process arrives at once. Low rate, so reliable costs nothing on the critical path.
  status_reader_ = std::make_unique<dds::Reader<quadsmc_msg_Status>>(
      *participant_, *status_topic_, dds::Qos().Reliable().TransientLocal(1).KeepLast(8));
  // The agents' heartbeats (multi-host runs): best effort, the latest few; a reader costs
  // their reliable writers nothing.
  // A secured domain whose permissions predate the agents' topics denies it: then no agents.
  try {
    agent_topic_ = std::make_unique<dds::Topic<quadsmc_msg_AgentReport>>(*participant_);
    agent_reader_ = std::make_unique<dds::Reader<quadsmc_msg_AgentReport>>(
        *participant_, *agent_topic_, dds::Qos().BestEffort().KeepLast(64).UserData(dds::kToolUserData));
  } catch (const dds::Error&) {
    agent_reader_.reset();
    agent_topic_.reset();
  }
  waitset_ = std::make_unique<dds::WaitSet>();
  waitset_->AttachReadCondition(*status_reader_);
  waitset_->AttachShutdown();
  taps_ = std::make_unique<Taps>();
  SetTaps(options_.taps_on_start);
  for (TopicId id : kAllTopics) topics_[id].id = id;
  status_buf_.reserve(64);
}

Observer::~Observer() = default;

bool TapsAreSafe(const std::map<ProcessKey, ProcessTrack>& processes) {
  bool plant_running = false;
  for (const auto& [k, p] : processes) {
    if (p.gone) continue;
    if (p.last.state < 2) return false;  // someone is in its start-up handshake
    if (std::get<1>(k) == 0 && p.last.state == 2) plant_running = true;
  }
  return plant_running;
}

bool WaitUntilSafeToSubscribe(const dds::Participant& participant, double timeout_s) {
  dds::Topic<quadsmc_msg_Status> topic(participant);
  dds::Reader<quadsmc_msg_Status> reader(participant, topic, dds::Qos().Reliable().TransientLocal(1).KeepLast(8));
  std::map<ProcessKey, ProcessTrack> procs;
  std::map<dds::InstanceHandle, ProcessKey> keys;
  std::vector<quadsmc_msg_Status> buf;
  std::vector<dds::SampleMeta> meta;
  const std::int64_t t0 = dds::WallClockNs();
  std::int64_t since_safe = -1;
  while (!dds::ShutdownRequested()) {
    while (dds::TakeWithMeta(reader, &buf, &meta, 64) > 0) {
      for (std::size_t i = 0; i < buf.size(); ++i) {
        if (meta[i].valid) {
          const ProcessKey k{buf[i].vehicle_id, buf[i].role, buf[i].pid};
          keys[meta[i].instance] = k;
          procs[k].last = msg::ViewOf(buf[i]);
          procs[k].gone = false;
        } else if (keys.count(meta[i].instance) != 0) {
          procs[keys[meta[i].instance]].gone = true;
        }
      }
      if (buf.size() < 64) break;
    }
    const std::int64_t now = dds::WallClockNs();
    if (TapsAreSafe(procs)) {
      if (since_safe < 0) since_safe = now;
      if (now - since_safe > 50'000'000) return true;  // every Status had time to arrive
    } else {
      since_safe = -1;
    }
    if (static_cast<double>(now - t0) * 1e-9 > timeout_s) return false;
    ::usleep(10000);
  }
  return false;
}

void Observer::SetTaps(bool on) {
  want_taps_ = on;
  ApplyTaps();
}

void Observer::ApplyTaps() {
  // Readers on the data topics are created only while no process is in its start-up handshake:
  // the nodes count matched readers before they start, and a tool's reader must not be counted
  // in place of a missing role (the run would start without it).
  const bool on = want_taps_ && TapsAreSafe(processes_);
  if (on == taps_on_) return;
  taps_on_ = on;
  if (!on) {
    PollTaps(dds::WallClockNs());  // keep what arrived
    *taps_ = Taps{};
    return;
  }
  // A new tap starts a new tick sequence: the steps between two taps are not lost samples.
  for (auto& [id, t] : topics_) {
    if (id != TopicId::kStatus) t.last_tick.clear();
  }
  const int depth = std::max(1, options_.tap_depth);
  if (options_.all_topics) {
    taps_->plant = std::make_unique<Tap<quadsmc_msg_PlantState>>(*participant_, TopicId::kPlantState, TapQos(depth));
    taps_->reference = std::make_unique<Tap<quadsmc_msg_Reference>>(*participant_, TopicId::kReference, TapQos(depth));
    taps_->disturbance = std::make_unique<Tap<quadsmc_msg_Disturbance>>(*participant_, TopicId::kDisturbance, TapQos(depth));
    taps_->command = std::make_unique<Tap<quadsmc_msg_Command>>(*participant_, TopicId::kCommand, TapQos(depth));
  }
  if (options_.all_topics || options_.telemetry) {
    taps_->telemetry = std::make_unique<Tap<quadsmc_msg_Telemetry>>(
        *participant_, TopicId::kTelemetry, TapQos(options_.all_topics ? depth : 64));
  }
}

void Observer::PollStatus(std::int64_t now) {
  TopicTrack& track = topics_[TopicId::kStatus];
  track.subscribed = true;
  while (dds::TakeWithMeta(*status_reader_, &status_buf_, &meta_buf_, 64) > 0) {
    for (std::size_t i = 0; i < status_buf_.size(); ++i) {
      const dds::SampleMeta& m = meta_buf_[i];
      if (!m.valid) {
        if (m.state != dds::SampleMeta::State::kAlive) {
          const auto k = instance_keys_.find(m.instance);
          if (k != instance_keys_.end()) {
            ProcessTrack& p = processes_[k->second];
            if (!p.gone) {
              p.gone = true;
              p.gone_ns = m.received_ns;
            }
          }
        }
        continue;
      }
      const quadsmc_msg_Status& s = status_buf_[i];
      const ProcessKey key{s.vehicle_id, s.role, s.pid};
      instance_keys_[m.instance] = key;
      ProcessTrack& p = processes_[key];
      if (p.samples == 0) p.first_recv_ns = m.received_ns;
      ++p.samples;
      p.last = msg::ViewOf(s);
      p.last_src_ns = m.source_ns;
      p.last_recv_ns = m.received_ns;
      p.gone = false;
      p.history.push_back({m.source_ns, m.received_ns, s.tick, s.t, s.misses, s.state});
      while (p.history.size() > 64) p.history.pop_front();
      if (!p.participant) {
        if (const auto w = dds::MatchedWriter(*status_reader_, m.publication)) {
          p.participant = w->participant;
        }
      }
      ++track.samples;
      track.recent.push_back({m.source_ns, m.received_ns, m.publication});
    }
    if (status_buf_.size() < 64) break;
  }
  while (!track.recent.empty() && track.recent.front().received_ns < now - 3'000'000'000LL) {
    track.recent.pop_front();
  }
}

void Observer::Poll() {
  const std::int64_t now = dds::WallClockNs();
  discovery_->Poll();
  PollStatus(now);
  agent_buf_.clear();
  if (agent_reader_) agent_reader_->Take(&agent_buf_, 64);
  for (const quadsmc_msg_AgentReport& r : agent_buf_) {
    if (r.kind != 0) continue;
    AgentTrack& t = agents_[r.pid];
    t.host = msg::GetText(r.host);
    t.pid = r.pid;
    t.running = r.running;
    t.last_recv_ns = now;
  }
  ApplyTaps();
  PollTaps(now);
}

void Observer::PollTaps(std::int64_t now) {
  auto none = [](const auto&, const dds::SampleMeta&) {};
  if (taps_->plant) taps_->plant->Poll(&topics_[TopicId::kPlantState], now, none);
  if (taps_->reference) taps_->reference->Poll(&topics_[TopicId::kReference], now, none);
  if (taps_->disturbance) taps_->disturbance->Poll(&topics_[TopicId::kDisturbance], now, none);
  if (taps_->command) taps_->command->Poll(&topics_[TopicId::kCommand], now, none);
  if (taps_->telemetry) {
    taps_->telemetry->Poll(&topics_[TopicId::kTelemetry], now,
                           [&](const quadsmc_msg_Telemetry& t, const dds::SampleMeta& m) {
      // The shadow comparison: every variant's command of the step.
      auto& ticks = offers_[t.vehicle_id];
      ticks[t.tick][t.variant] = {t.t, t.yaw_rate, t.forward_accel};
      while (ticks.size() > 512) ticks.erase(ticks.begin());
      std::deque<TelemetryPoint>& q = telemetry_[t.vehicle_id];
      // Decimate to one point per 5 ms of source time: the trend is what matters.
      if (!q.empty() && m.source_ns - q.back().src_ns < 5'000'000 && t.tick > q.back().tick) {
        q.back() = {m.received_ns, m.source_ns, t.tick, t.t, t.s1, t.s2, t.phase, t.variant};
        return;
      }
      q.push_back({m.received_ns, m.source_ns, t.tick, t.t, t.s1, t.s2, t.phase, t.variant});
      while (q.size() > 1200) q.pop_front();
    });
    CompareOffers();
  }
}

void Observer::CompareOffers() {
  for (auto& [vehicle, ticks] : offers_) {
    std::int32_t active = -1;  // the controller whose Status says its commands are applied
    for (const auto& [key, p] : processes_) {
      if (std::get<0>(key) == vehicle && std::get<1>(key) == 3 && !p.gone && p.last.active == 1) {
        active = p.last.variant;
      }
    }
    if (active < 0) continue;
    for (auto it = ticks.begin(); it != ticks.end();) {
      const auto applied = it->second.find(active);
      if (applied == it->second.end()) {
        ++it;
        continue;
      }
      for (const auto& [variant, offer] : it->second) {
        if (variant == active) continue;
        ShadowTrack& tr = shadow_[vehicle][variant];
        if (it->first <= tr.tick) continue;
        tr.tick = it->first;
        tr.t = offer.t;
        tr.du1 = std::abs(offer.forward_accel - applied->second.forward_accel);
        tr.dyaw = std::abs(offer.yaw_rate - applied->second.yaw_rate);
        ++tr.samples;
        tr.window.push_back({offer.t, tr.du1, tr.dyaw});
        while (!tr.window.empty() && tr.window.front().t < offer.t - kShadowWindowS) {
          tr.window.pop_front();
        }
        tr.du1_max = 0;
        tr.dyaw_max = 0;
        for (const ShadowPoint& p : tr.window) {
          tr.du1_max = std::max(tr.du1_max, p.du1);
          tr.dyaw_max = std::max(tr.dyaw_max, p.dyaw);
        }
      }
      it = ticks.erase(it);
    }
    // Steps the active variant never sent to this tap are dropped once later ones are compared.
    while (!ticks.empty() && ticks.size() > 256) ticks.erase(ticks.begin());
  }
}

bool Observer::Spin(double seconds) {
  const std::int64_t until = dds::WallClockNs() + static_cast<std::int64_t>(seconds * 1e9);
  std::vector<dds::Handle> fired;
  do {
    if (dds::ShutdownRequested()) return false;
    const std::int64_t left = until - dds::WallClockNs();
    waitset_->Wait(std::chrono::nanoseconds(std::clamp<std::int64_t>(left, 0, 10'000'000)), &fired);
    Poll();
  } while (dds::WallClockNs() < until);
  return !dds::ShutdownRequested();
}

bool Observer::WaitDiscovery(double timeout_s, bool agents_suffice) {
  const std::int64_t t0 = dds::WallClockNs();
  const auto deadline = t0 + static_cast<std::int64_t>(timeout_s * 1e9);
  std::size_t last_count = 0;
  std::int64_t last_new = t0;
  while (true) {
    if (!Spin(0.01)) return false;
    const std::int64_t now = dds::WallClockNs();
    std::size_t alive = 0;
    for (const auto& [k, p] : processes_) alive += p.gone ? 0 : 1;
    if (alive != last_count) {
      last_count = alive;
      last_new = now;
    }
    const std::int64_t quiet_since = std::max(last_new, discovery_->last_change_ns());
    // Every Status writer of another participant has delivered its Status, or has been silent
    // long enough to be a process that cannot (stopped, or dying before its lease ends). A role
    // publishes its Status when it starts and every 0.25 s, transient-local, so it normally comes
    // within milliseconds of the writer; 1 s leaves room for a loaded machine (with 0.15 s, a
    // busy 2-core machine listed processes whose Status was still on its way, without a version).
    constexpr std::int64_t kStatusPendingNs = 1'000'000'000;
    bool pending = false;
    for (const auto& [g, w] : discovery_->writers()) {
      if (w.participant.Participant() == discovery_->self()) continue;
      // An agent's heartbeat (4 Hz, volatile): listed as an agent once one has come.
      if (w.topic == "quadsmc_AgentReport") {
        const auto pi = discovery_->participants().find(w.participant.Participant());
        const int pid = pi == discovery_->participants().end() ? -1 : pi->second.pid;
        if (agents_.count(pid) == 0 && now - w.first_seen_ns < kStatusPendingNs) pending = true;
        continue;
      }
      if (w.topic != "quadsmc_Status") continue;
      bool seen = false;
      for (const auto& [k, p] : processes_) {
        if (p.participant && *p.participant == w.participant.Participant()) seen = true;
      }
      if (!seen && now - w.first_seen_ns < kStatusPendingNs) pending = true;
    }
    if (alive > 0 && !pending && now - quiet_since > 100'000'000) return true;
    if (agents_suffice && !agents_.empty() && !pending && now - quiet_since > 500'000'000) return false;
    if (now >= deadline) return alive > 0;
  }
}

void Observer::ResolveConfig(const Snapshot& s, RunConfig* out) {
  if (config_cache_key_ == "--config") {
    *out = *config_cache_;
    return;
  }
  // The plant's own command line, when it runs here: the config it actually uses.
  for (const auto& [key, p] : s.processes) {
    if (std::get<1>(key) != 0 || p.gone || p.last.host != s.local_host) continue;
    const auto l = s.local.find(std::get<2>(key));
    const ProcInfo info = l != s.local.end() ? l->second : ReadProc(std::get<2>(key));
    if (!info.exists) continue;
    const std::string cache_key = std::to_string(std::get<2>(key)) + p.last.config_hash;
    if (cache_key == config_cache_key_) {
      if (config_cache_) *out = *config_cache_;
      return;
    }
    config_cache_key_ = cache_key;
    config_cache_.reset();
    const std::vector<std::string>& argv = info.cmdline;
    if (argv.size() < 2) return;
    std::string path = argv[1];
    std::vector<std::string> sets;
    for (std::size_t i = 2; i + 1 < argv.size(); ++i) {
      if (argv[i] == "--set") sets.push_back(argv[++i]);
    }
    if (!path.empty() && path[0] != '/' && !info.cwd.empty()) path = info.cwd + "/" + path;
    try {
      const config::Scenario sc = config::LoadScenario(path, sets);
      if (sc.config_hash != p.last.config_hash) return;  // not the same config
      const RunConfig rc = RunConfigOf(
          sc, "the plant's command line (pid " + std::to_string(std::get<2>(key)) + "): " + path);
      config_cache_ = rc;
      *out = rc;
    } catch (const std::exception&) {
      // Unreadable or not parseable with this build: the tool works without it.
    }
    return;
  }
}

Snapshot Observer::Snap() {
  Snapshot s;
  s.now_ns = dds::WallClockNs();
  s.local_host = LocalHostName();
  s.self = discovery_->self();
  s.participants = discovery_->participants();
  s.writers = discovery_->writers();
  s.readers = discovery_->readers();
  s.processes = processes_;
  s.telemetry = telemetry_;
  s.shadow = shadow_;
  s.topics = topics_;
  s.connection = DescribeConnection(args_);
  s.agents = agents_;
  s.join_option = JoinOption(args_);
  s.multihost = !args_.dds_xml.empty();
  s.joined_xml = JoinedXml(args_);
  s.observed_s = static_cast<double>(s.now_ns - start_ns_) * 1e-9;
  if (args_.use_proc) {
    for (const auto& [key, p] : s.processes) {
      if (p.last.host == s.local_host) s.local[std::get<2>(key)] = ReadProc(std::get<2>(key));
    }
    for (const auto& [g, p] : s.participants) {
      if (p.host == s.local_host && p.pid > 0 && s.local.count(p.pid) == 0) s.local[p.pid] = ReadProc(p.pid);
    }
  }
  // Scanning /proc for this tag's processes costs a few ms: only when DDS misses something (a
  // role not visible, or a process silent), which is when it can explain it.
  bool suspicious = false;
  {
    std::map<std::int32_t, std::set<std::int32_t>> roles;
    for (const auto& [key, p] : s.processes) {
      if (p.gone) continue;
      roles[std::get<0>(key)].insert(std::get<1>(key));
      if (p.last.state == 2 && (static_cast<double>(s.now_ns - p.last_src_ns) * 1e-9 > kStallS ||
                                p.last.waiting_s > kStallS)) {
        suspicious = true;
      }
    }
    for (const auto& [v, rs] : roles) {
      for (std::int32_t r = 0; r <= 4; ++r) suspicious = suspicious || rs.count(r) == 0;
    }
    suspicious = suspicious || roles.empty();
  }
  if (args_.use_proc && !args_.tag.empty() && suspicious) {
    const auto tags = LocalTags();
    const auto it = tags.find(args_.tag);
    if (it != tags.end()) {
      for (const int pid : it->second) {
        ProcInfo info = ReadProc(pid);
        if (!info.cmdline.empty() && RoleOfExecutable(info.cmdline[0]) >= 0) s.tagged[pid] = std::move(info);
      }
    }
  }
  ResolveConfig(s, &s.config);
  return s;
}

}  // namespace quadsmc::health
