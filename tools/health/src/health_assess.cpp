// Turns a Snapshot into levels and reasons (status, top) and findings (doctor). Pure: no DDS
// calls, the Snapshot holds everything (times are the local wall clock, ns).
#include <arpa/inet.h>
#include <netdb.h>
#include <netinet/in.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <tuple>

#include "quadsmc/health/health_model.hpp"
#include "quadsmc/config.hpp"

namespace quadsmc::health {
namespace {

constexpr std::int32_t kPlant = 0, kGuidance = 1, kDisturbance = 2, kController = 3, kMonitor = 4;
constexpr std::int32_t kRunning = 2, kStarting = 0, kReady = 1, kDone = 3, kFailed = 4;

double Sec(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }
std::string Num(double v, const char* fmt = "%.3g") {
  char b[48];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

struct Ctx {
  const Snapshot& s;
  std::map<std::string, double> offset;  // host -> estimated clock offset [s] (remote hosts)
};

/// Clock offset of each remote host: min over live Status samples of (receive - source). The
/// first sample of each process may be transient-local history (sent long ago): skipped.
std::map<std::string, double> ClockOffsets(const Snapshot& s, std::map<std::string, double>* local_delay) {
  std::map<std::string, double> out;
  for (const auto& [key, p] : s.processes) {
    const std::string host = p.last.host;
    const std::size_t skip = static_cast<std::size_t>(p.samples) == p.history.size() ? 1 : 0;
    for (std::size_t i = skip; i < p.history.size(); ++i) {
      const double d = Sec(p.history[i].recv_ns - p.history[i].src_ns);
      auto& target = host == s.local_host ? *local_delay : out;
      const auto it = target.find(host);
      if (it == target.end() || d < it->second) target[host] = d;
    }
  }
  return out;
}

double AgeOf(const Ctx& c, const ProcessTrack& p) {
  const std::string host = p.last.host;
  double offset = 0;
  if (host != c.s.local_host) {
    const auto it = c.offset.find(host);
    if (it != c.offset.end()) offset = it->second;
  }
  return Sec(c.s.now_ns - p.last_src_ns) - offset;
}

/// Mean Status period from live samples, -1 when fewer than two.
double IntervalOf(const ProcessTrack& p) {
  const std::size_t skip = static_cast<std::size_t>(p.samples) == p.history.size() ? 1 : 0;
  if (p.history.size() < skip + 2) return -1;
  const auto& a = p.history[skip];
  const auto& b = p.history.back();
  return Sec(b.src_ns - a.src_ns) / static_cast<double>(p.history.size() - skip - 1);
}

/// The plant's progress model: tick at a given (source) time.
struct PlantModel {
  const ProcessTrack* p{nullptr};
  double rate{-1};     // steps per wall second, recent
  double avg_rate{-1}; // since start (its own report)
  bool fresh{false};
  double dt{0};
  std::int64_t TickAt(std::int64_t t_ns) const {
    if (p == nullptr || p->history.empty()) return -1;
    const auto& h = p->history;
    if (t_ns >= h.back().src_ns) {
      const double r = fresh && rate > 0 ? rate : 0;
      return h.back().tick + static_cast<std::int64_t>(r * Sec(t_ns - h.back().src_ns));
    }
    for (std::size_t i = h.size() - 1; i > 0; --i) {
      if (h[i - 1].src_ns <= t_ns) {
        const double f = static_cast<double>(t_ns - h[i - 1].src_ns) /
                         static_cast<double>(std::max<std::int64_t>(1, h[i].src_ns - h[i - 1].src_ns));
        return h[i - 1].tick + static_cast<std::int64_t>(f * static_cast<double>(h[i].tick - h[i - 1].tick));
      }
    }
    const double r = rate > 0 ? rate : 0;
    return std::max<std::int64_t>(0, h.front().tick - static_cast<std::int64_t>(r * Sec(h.front().src_ns - t_ns)));
  }
};

PlantModel ModelOf(const Ctx& c, const ProcessTrack* plant) {
  PlantModel m;
  m.p = plant;
  if (plant == nullptr) return m;
  m.avg_rate = plant->last.wall_rate_hz;
  m.fresh = !plant->gone && plant->last.state == kRunning && AgeOf(c, *plant) <= kStallS;
  if (plant->last.tick > 0) m.dt = plant->last.t / static_cast<double>(plant->last.tick);
  const auto& h = plant->history;
  if (h.size() >= 2) {
    // The oldest point within the last second of source time.
    std::size_t i = h.size() - 1;
    while (i > 0 && h.back().src_ns - h[i - 1].src_ns <= 1'000'000'000) --i;
    if (i < h.size() - 1 && h.back().src_ns > h[i].src_ns && h.back().tick > h[i].tick) {
      m.rate = static_cast<double>(h.back().tick - h[i].tick) / Sec(h.back().src_ns - h[i].src_ns);
    }
  }
  if (m.rate < 0 && m.avg_rate > 0) m.rate = m.avg_rate;
  return m;
}

bool IsLocal(const Snapshot& s, const ProcessTrack& p) { return p.last.host == s.local_host; }

const ProcInfo* LocalInfo(const Snapshot& s, const ProcessTrack& p) {
  if (!IsLocal(s, p)) return nullptr;
  const auto it = s.local.find(p.last.pid);
  return it == s.local.end() ? nullptr : &it->second;
}

std::string Who(const ProcessKey& k) {
  return RoleLabel(std::get<1>(k)) + " pid " + std::to_string(std::get<2>(k));
}

struct Stall {
  bool stalled{false};
  std::int64_t step{-1};
  double for_s{0};
  std::string culprit;        // "controller pid 12 (stopped ...)"
  std::optional<ProcessKey> culprit_key;
  bool plant_itself{false};
};

void Add(ProcessReport* r, Level l, std::string why) {
  r->level = Worse(r->level, l);
  r->reasons.push_back(std::move(why));
}
void Add(VehicleReport* r, Level l, std::string why) {
  r->level = Worse(r->level, l);
  r->reasons.push_back(std::move(why));
}

/// QoS conflicts between quadsmc endpoints and every other endpoint of the same topic.
struct QosIssue {
  const dds::EndpointInfo* writer;
  const dds::EndpointInfo* reader;
  std::vector<dds::QosConflict> conflicts;
  bool type_mismatch{false};
};
std::vector<QosIssue> QosIssues(const Snapshot& s) {
  std::vector<QosIssue> out;
  for (const auto& [rg, r] : s.readers) {
    if (r.participant == s.self) continue;
    for (const auto& [wg, w] : s.writers) {
      if (w.participant == s.self || w.topic != r.topic) continue;
      QosIssue q{&w, &r, dds::Incompatibilities(w.qos, r.qos), w.type != r.type};
      if (!q.conflicts.empty() || q.type_mismatch) out.push_back(std::move(q));
    }
  }
  return out;
}

bool Compatible(const dds::EndpointInfo& w, const dds::EndpointInfo& r) {
  return w.type == r.type && dds::Incompatibilities(w.qos, r.qos).empty();
}

std::string ConflictText(const QosIssue& q) {
  if (q.type_mismatch) {
    return "type " + q.reader->type + " requested, " + q.writer->type + " offered";
  }
  std::string out;
  for (const auto& c : q.conflicts) {
    if (!out.empty()) out += "; ";
    out += c.policy + ": requests " + c.requested + ", offered " + c.offered;
  }
  return out;
}

}  // namespace

std::string RoleOfParticipant(const Snapshot& s, const dds::Guid& participant) {
  for (const auto& [k, p] : s.processes) {
    if (p.participant && *p.participant == participant) return RoleLabel(std::get<1>(k));
  }
  return "";
}

std::string DescribeParticipant(const Snapshot& s, const dds::Guid& g) {
  if (g == s.self) return "this tool";
  for (const auto& [k, p] : s.processes) {
    if (p.participant && *p.participant == g) {
      return Who(k) + " (" + p.last.host + ")";
    }
  }
  const auto it = s.participants.find(g);
  if (it == s.participants.end()) return "participant " + g.ToString();
  const dds::ParticipantInfo& p = it->second;
  const auto [vendor_id, vendor] = VendorOfGuid(g);
  if (vendor_id != "01.10") {  // another DDS implementation: no Cyclone process properties
    return "participant " + g.ToString() + " of " + (vendor.empty() ? "vendor " + vendor_id
                                                                    : vendor + " (vendor " + vendor_id + ")");
  }
  std::string what = p.process.empty() ? "participant" : p.process;
  if (p.host == s.local_host) {
    const auto l = s.local.find(p.pid);
    if (l != s.local.end() && l->second.cmdline.size() >= 2 &&
        l->second.cmdline[0].find("quadsmc") != std::string::npos) {
      what += " " + l->second.cmdline[1];  // "quadsmc launch", "quadsmc echo"
    }
  }
  return what + " pid " + std::to_string(p.pid) + " (" + (p.host.empty() ? "?" : p.host) + ")";
}

// ------------------------------------------------------------------------------ assessment

namespace {

Stall AnalyzeStall(const Ctx& c, std::int32_t vehicle, const ProcessTrack& plant,
                   const std::map<ProcessKey, ProcessReport>& reports) {
  Stall st;
  const double age = AgeOf(c, plant);
  // A lockstep plant that waits for an input keeps its heartbeat and says how long it has waited
  // (waiting_s); a silent one is judged by the age of its last Status.
  const bool waits = plant.last.waiting_role >= 0 && plant.last.waiting_role != kMonitor;
  const double blocked_s = waits ? plant.last.waiting_s + age : 0.0;
  if (plant.gone || plant.last.state != kRunning || plant.last.waiting_role == kMonitor ||
      (age <= kStallS && blocked_s <= kStallS)) {
    return st;
  }
  st.stalled = true;
  st.step = plant.last.tick;
  st.for_s = std::max(age, blocked_s);
  const ProcessReport* controller = nullptr;
  const ProcessReport* disturbance = nullptr;
  const ProcessReport* guidance = nullptr;
  for (const auto& [k, r] : reports) {
    if (std::get<0>(k) != vehicle || r.gone) continue;
    const std::int32_t role = std::get<1>(k);
    if (role == kController && (controller == nullptr || r.active)) controller = &r;
    if (role == kDisturbance) disturbance = &r;
    if (role == kGuidance) guidance = &r;
  }
  if (controller != nullptr && controller->tick + 1 > st.step) st.step = controller->tick + 1;
  const std::string k = std::to_string(st.step);
  auto frozen = [](const ProcessReport* r) { return r != nullptr && IsBad(r->level); };
  // "process stopped (SIGSTOP or ...)" -> "process stopped".
  auto brief = [](const ProcessReport* r) {
    const std::string& why = r->reasons.front();
    return why.substr(0, why.find(" ("));
  };
  auto name = [&](const ProcessReport* r) {
    return r->role + " pid " + std::to_string(std::get<2>(r->key));
  };
  if (controller == nullptr) {
    st.culprit = "the controller: no controller process visible (nothing computes Command(" + k +
                 "); a stopped or dead process answers no discovery)";
  } else if (frozen(controller)) {
    st.culprit = name(controller) + " (" + brief(controller) + "): the plant waits for Command(" + k + ")";
    st.culprit_key = controller->key;
  } else if (disturbance == nullptr) {
    st.culprit = "the disturbance injector: no disturbance process visible (no Disturbance(" + k + "))";
  } else if (frozen(disturbance)) {
    st.culprit = name(disturbance) + " (" + brief(disturbance) + "): the plant waits for Disturbance(" + k + ")";
    st.culprit_key = disturbance->key;
  } else if (guidance == nullptr) {
    st.culprit = "guidance: no guidance process visible (the controller has no Reference(" + k + "))";
  } else if (frozen(guidance)) {
    st.culprit = name(guidance) + " (" + brief(guidance) + "): the controller waits for Reference(" + k + ")";
    st.culprit_key = guidance->key;
  } else if (controller->proc_state != 'T') {
    // Everyone heartbeats: look at what they say.
    const ProcessTrack* ct = nullptr;
    for (const auto& [kk, p] : c.s.processes) {
      if (kk == controller->key) ct = &p;
    }
    if (ct != nullptr && ct->last.waiting_role >= 0) {
      st.culprit = RoleLabel(ct->last.waiting_role) + ": the controller (pid " +
                   std::to_string(std::get<2>(controller->key)) + ") waits for its input of step " +
                   std::to_string(ct->last.waiting_tick) + " (" + ct->last.detail + ")";
    } else if (disturbance->tick < st.step) {
      st.culprit = name(disturbance) + ": it has published only up to Disturbance(" +
                   std::to_string(disturbance->tick) + ")";
      st.culprit_key = disturbance->key;
    } else if (controller->tick < st.step) {
      st.culprit = name(controller) + ": alive but it has not produced Command(" + k +
                   ") (its last is Command(" + std::to_string(controller->tick) +
                   ")); PlantState or Command may not reach their readers (see quadsmc doctor)";
      st.culprit_key = controller->key;
    } else {
      st.plant_itself = true;
      st.culprit = "the plant itself: its inputs of step " + k +
                   " were produced but it does not step (stopped, hung or overloaded)";
    }
  }
  return st;
}

Convergence ConvergenceOf(const Snapshot& s, std::int32_t vehicle, std::int32_t variant) {
  Convergence cv;
  const auto it = s.telemetry.find(vehicle);
  if (it == s.telemetry.end()) return cv;
  std::vector<TelemetryPoint> pts;
  for (const TelemetryPoint& p : it->second) {
    if (s.now_ns - p.recv_ns > 2'000'000'000LL) continue;
    if (variant >= 0 && p.variant != variant) continue;
    pts.push_back(p);
  }
  if (pts.empty()) return cv;
  const TelemetryPoint& last = pts.back();
  cv.s1 = std::fabs(last.s1);
  cv.s2 = std::fabs(last.s2);
  cv.phase = last.phase;
  cv.tick = last.tick;
  cv.samples = static_cast<int>(pts.size());
  const double thr = s.config.reach_threshold > 0 ? s.config.reach_threshold : 1e-3;
  if (!std::isfinite(cv.s1) || !std::isfinite(cv.s2)) {
    cv.state = "diverging";
    return cv;
  }
  if (cv.s1 <= thr && cv.s2 <= thr) {
    cv.state = "reached";
    return cv;
  }
  cv.state = "converging";
  if (pts.size() >= 4) {
    double m1 = 0, m2 = 0;
    const std::size_t half = pts.size() / 2;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const double m = std::max(std::fabs(pts[i].s1), std::fabs(pts[i].s2));
      (i < half ? m1 : m2) = std::max(i < half ? m1 : m2, m);
    }
    if (m2 > 1.2 * m1 + thr) cv.state = "diverging";
  }
  return cv;
}

/// Roles every vehicle needs.
constexpr std::int32_t kNeeded[] = {kPlant, kGuidance, kDisturbance, kController, kMonitor};

}  // namespace

std::pair<std::string, std::string> VendorOfGuid(const dds::Guid& guid) {
  char id[8];
  std::snprintf(id, sizeof id, "%02x.%02x", guid.v[0], guid.v[1]);
  // The OMG's list of DDS vendor ids (those whose GUID prefix is known to start with them).
  static const std::map<std::string, std::string> kVendors = {
      {"01.01", "RTI Connext DDS"}, {"01.02", "ADLINK OpenSplice"}, {"01.03", "OCI OpenDDS"},
      {"01.06", "Twin Oaks CoreDX"}, {"01.0f", "eProsima Fast DDS"},
      {"01.10", "Eclipse Cyclone DDS"}, {"01.11", "GurumNetworks GurumDDS"}};
  const auto it = kVendors.find(id);
  return {id, it == kVendors.end() ? std::string() : it->second};
}

std::optional<RestartInfo> ParseRestartNote(const std::string& detail) {
  // "restarted N/L at HH:MM:SS.mmm UTC: CAUSE[; more notes]" (the detail holds 127 characters:
  // a long cause may be cut)
  static const std::regex re(R"(^restarted ([0-9]+)/([0-9]+) at ([^:]+:[^:]+:[0-9.]+ UTC): ([^;]*))");
  std::smatch m;
  if (!std::regex_search(detail, m, re)) return std::nullopt;
  RestartInfo r;
  r.count = std::stoi(m[1]);
  r.limit = std::stoi(m[2]);
  r.at_utc = m[3];
  r.cause = m[4];
  return r;
}

Report Assess(const Snapshot& s, bool deep) {
  Report rep;
  std::map<std::string, double> local_delay;
  Ctx c{s, ClockOffsets(s, &local_delay)};
  rep.clock_offset_s = c.offset;
  const std::vector<QosIssue> qos = QosIssues(s);

  // Plants per vehicle.
  std::map<std::int32_t, const ProcessTrack*> plants;
  for (const auto& [k, p] : s.processes) {
    if (std::get<1>(k) == kPlant && !p.gone) plants[std::get<0>(k)] = &p;
  }

  // ---- processes
  std::map<ProcessKey, ProcessReport> reports;
  for (const auto& [k, p] : s.processes) {
    ProcessReport r;
    r.key = k;
    r.role = RoleLabel(std::get<1>(k));
    r.host = p.last.host;
    r.version = p.last.version;
    r.config_hash = p.last.config_hash;
    r.detail = p.last.detail;
    r.state = p.last.state;
    r.variant = p.last.variant;
    r.active = p.last.active != 0;
    r.fleet_vehicles = p.last.fleet_vehicles;
    r.shard = p.last.shard;
    r.shards = p.last.shards;
    r.tick = p.last.tick;
    r.t = p.last.t;
    r.age_s = AgeOf(c, p);
    r.uptime_s = p.last.uptime_s + std::max(0.0, r.age_s);
    r.interval_s = IntervalOf(p);
    r.gone = p.gone;
    const ProcInfo* li = LocalInfo(s, p);
    if (li != nullptr) r.proc_state = li->exists ? li->state : 'X';
    const std::int32_t role = std::get<1>(k);
    const std::int32_t vehicle = std::get<0>(k);
    const ProcessTrack* plant = plants.count(vehicle) ? plants[vehicle] : nullptr;
    const PlantModel pm = ModelOf(c, plant);
    const std::string age = Seconds(r.age_s);

    if (p.gone) {
      if (r.state == kDone) Add(&r, Level::kOk, "exited after finishing");
      else Add(&r, Level::kError, "left the domain while " + StateLabel(r.state) +
                                      " (exited, crashed, or its participant lease expired)");
    } else if (li != nullptr && !li->exists) {
      Add(&r, Level::kError, "process " + std::to_string(std::get<2>(k)) +
                                 " no longer exists (killed or crashed); DDS lists it until its "
                                 "participant lease expires");
    } else if (li != nullptr && (li->state == 'T' || li->state == 't')) {
      Add(&r, Level::kStale, "process stopped (SIGSTOP or a debugger; `kill -CONT " +
                                 std::to_string(std::get<2>(k)) + "` resumes it), no Status for " + age);
    } else if (li != nullptr && li->state == 'Z') {
      Add(&r, Level::kError, "process exited (zombie, not yet reaped)");
    } else if (r.state == kFailed) {
      Add(&r, Level::kError, "failed: " + (r.detail.empty() ? std::string("(no reason given)") : r.detail));
    } else if (r.state == kDone) {
      Add(&r, Level::kOk, "done");
    } else if (r.state == kStarting) {
      if (r.age_s > liveness::kStartGraceS) {
        Add(&r, Level::kWarn, "still starting after " + age + ": " + (r.detail.empty() ? "waiting" : r.detail));
      } else {
        Add(&r, Level::kOk, "starting: " + r.detail);
      }
    } else if (role == kPlant) {
      if (p.last.waiting_role == kMonitor) {
        Add(&r, Level::kOk, "finished stepping; waiting for the monitor to write its outputs (" + age + ")");
      } else if (r.age_s > kStallS && r.state == kRunning) {
        // Classified with the vehicle (who holds the step) below.
      } else if (r.age_s > kStaleS) {
        Add(&r, Level::kStale, "no Status for " + age);
      }
    } else if (role == kMonitor && r.state == kRunning && s.config.known && r.tick >= s.config.last_tick) {
      Add(&r, Level::kOk, "logged every step; writing its outputs");
    } else if (role == kMonitor && r.state == kRunning && plant != nullptr &&
               plant->last.waiting_role == kMonitor && r.age_s > kStaleS) {
      Add(&r, Level::kOk, "finishing: the plant waits for it (silent for " + age +
                              ", busy logging the last steps or writing its outputs)");
    } else if (r.age_s > kStaleS) {
      // DDS liveliness tells a silent process from a vanished one (until the participant lease
      // expires, a killed process still looks alive).
      const bool alive = p.participant && s.participants.count(*p.participant) != 0;
      Add(&r, Level::kStale, "no Status for " + age + " (heartbeat every " + Seconds(kHeartbeatS) + "): " +
                                 (alive ? "its DDS participant is still alive (lease not expired): hung, "
                                          "stopped, overloaded, or killed less than a lease ago"
                                        : "its DDS participant is gone as well: exited or unreachable"));
    }

    if (!IsBad(r.level) && !p.gone && (r.state == kRunning || r.state == kReady)) {
      if (role != kPlant && r.interval_s > 2 * kHeartbeatS) {
        Add(&r, Level::kWarn, "Status every " + Seconds(r.interval_s) + " (configured every " +
                                  Seconds(kHeartbeatS) + ")");
      }
      if (pm.fresh && pm.rate > 0 && role != kPlant && role != 5) {
        const std::int64_t lag = pm.TickAt(p.last_src_ns) - r.tick;
        r.lag_steps = lag;
        const double lag_s = static_cast<double>(lag) / pm.rate;
        if (role == kMonitor && r.tick < 0 && lag_s > kLagWarnS) {
          Add(&r, Level::kWarn, "has logged no step while the plant is at step " + std::to_string(lag) +
                                    ": it missed the first samples (its readers matched after the writers "
                                    "started) and will wait forever");
        } else if ((role == kController || role == kMonitor) && lag_s > kLagWarnS && lag > 16) {
          Add(&r, Level::kWarn, "lags the plant by " + std::to_string(lag) + " steps (" + Seconds(lag_s) + ")");
        }
        if ((role == kGuidance || role == kDisturbance) && lag > 0 &&
            (!s.config.known || r.tick < s.config.last_tick) && lag_s > 0.05) {
          Add(&r, Level::kWarn, "behind the plant by " + std::to_string(lag) +
                                    " steps (it should publish ahead)");
        }
      }
      if (role == kPlant && pm.fresh) {
        // Misses (real-time mode) and achieved rate.
        const auto& h = p.history;
        if (h.size() >= 2 && h.back().tick > h.front().tick) {
          const double share = static_cast<double>(h.back().misses - h.front().misses) /
                               static_cast<double>(h.back().tick - h.front().tick);
          if (share > kMissWarn) {
            Add(&r, Level::kWarn, "inputs late: " + Num(100 * share, "%.1f") +
                                      " % misses recently (held from the last value)");
          }
        } else if (p.last.tick > 100 && static_cast<double>(p.last.misses) / static_cast<double>(p.last.tick) > kMissWarn) {
          Add(&r, Level::kWarn, std::to_string(p.last.misses) + " misses in " +
                                    std::to_string(p.last.tick) + " steps");
        }
        if (s.config.known && !s.config.lockstep && pm.rate > 0) {
          const double want = s.config.speed_factor / s.config.dt;
          if (std::fabs(pm.rate / want - 1) > kRateTolerance) {
            Add(&r, Level::kWarn, "steps at " + Num(pm.rate, "%.1f") + " Hz, configured " +
                                      Num(want, "%.1f") + " Hz");
          }
        }
      }
      if (p.last.incompatible_qos > 0) {
        Add(&r, Level::kWarn, "reports " + std::to_string(p.last.incompatible_qos) + " incompatible-QoS events");
      }
      if (p.last.lost_samples > 0) {
        Add(&r, Level::kWarn, "reports " + std::to_string(p.last.lost_samples) + " lost samples");
      }
      if (p.last.deadline_misses > 0) {
        Add(&r, Level::kWarn, "reports " + std::to_string(p.last.deadline_misses) + " missed deadlines");
      }
      if (plant != nullptr && role != kPlant) {
        if (plant->last.version != r.version) {
          Add(&r, Level::kWarn, "version " + r.version + " differs from the plant's " +
                                    plant->last.version);
        }
        if (plant->last.config_hash != r.config_hash) {
          Add(&r, Level::kWarn, "config hash " + r.config_hash + " differs from the plant's " +
                                    plant->last.config_hash);
        }
      }
      if (p.participant) {
        for (const QosIssue& q : qos) {
          if (q.reader->participant == *p.participant || q.writer->participant == *p.participant) {
            const bool reader_side = q.reader->participant == *p.participant;
            Add(&r, Level::kWarn, std::string("QoS mismatch on ") + q.reader->topic + ": " +
                                      (reader_side ? "its reader vs " + DescribeParticipant(s, q.writer->participant)
                                                   : "its writer vs " + DescribeParticipant(s, q.reader->participant)) +
                                      " (" + ConflictText(q) + ")");
          }
        }
      }
    }
    // Pinned sources and supervision (docs/faults.md): the writers whose samples it rejected,
    // and a restart by the launcher or an agent, as the process says in its detail.
    if (!p.gone && p.last.rejected > 0) {
      const std::size_t at = r.detail.find("rejected ");
      Add(&r, Level::kWarn, "rejected " + std::to_string(p.last.rejected) + " samples" +
                                (at != std::string::npos ? " (" + r.detail.substr(at) + ")" : ""));
    }
    // A fleet's monitor says how the vehicles fare so far (docs/fleet.md).
    if (!p.gone && r.fleet_vehicles > 0 && std::get<1>(k) == kMonitor && r.state == kRunning &&
        r.detail.rfind("fleet verdict so far", 0) == 0) {
      Add(&r, Level::kOk, r.detail);
    }
    r.restart = ParseRestartNote(r.detail);
    if (!p.gone && r.restart) {
      Add(&r, Level::kOk, "restarted " + std::to_string(r.restart->count) + "/" + std::to_string(r.restart->limit) +
                              " at " + r.restart->at_utc + ": " + r.restart->cause);
    }
    if (r.reasons.empty()) r.reasons.push_back(StateLabel(r.state));
    reports[k] = std::move(r);
  }

  // ---- local processes of this tag that DDS does not show (stopped, hung before their first
  // Status, or dead but not reaped): a stopped process answers no discovery, so a tool that
  // starts after the stop never sees its participant.
  {
    std::set<int> known;
    std::set<std::int32_t> vs;
    for (const auto& [k, p] : s.processes) {
      if (!p.gone) known.insert(std::get<2>(k));
      if (std::get<1>(k) != 5) vs.insert(std::get<0>(k));
    }
    const std::int32_t vehicle = vs.size() == 1 ? *vs.begin() : 1;
    for (const auto& [pid, info] : s.tagged) {
      if (known.count(pid) != 0 || !info.exists || info.cmdline.empty()) continue;
      const bool stopped = info.state == 'T' || info.state == 't';
      if (!stopped && info.state != 'Z' && info.age_s >= 0 && info.age_s < liveness::kStartGraceS) continue;  // starting
      ProcessReport r;
      const int role = RoleOfExecutable(info.cmdline[0]);
      r.key = ProcessKey{vehicle, role, pid};
      r.role = RoleLabel(role);
      r.host = s.local_host;
      r.state = -1;
      r.proc_state = info.state;
      r.uptime_s = info.age_s;
      r.age_s = -1;
      if (stopped) {
        Add(&r, Level::kStale, "process stopped (SIGSTOP or a debugger; `kill -CONT " + std::to_string(pid) +
                                   "` resumes it): it answers no discovery, so DDS does not show it");
      } else if (info.state == 'Z') {
        Add(&r, Level::kError, "process exited (zombie, not yet reaped)");
      } else {
        Add(&r, Level::kStale, "runs on this host with this tag but DDS shows no participant or Status for it "
                               "(hung, blocked, or a different domain id)");
      }
      reports[r.key] = std::move(r);
    }
  }

  // ---- vehicles
  std::set<std::int32_t> vehicles;
  for (const auto& [k, r] : reports) {
    if (!r.gone && std::get<1>(k) != 5) vehicles.insert(std::get<0>(k));
  }
  for (const std::int32_t v : vehicles) {
    VehicleReport vr;
    vr.vehicle = v;
    std::map<std::int32_t, int> count;
    std::vector<const ProcessReport*> controllers;
    for (const auto& [k, r] : reports) {
      if (std::get<0>(k) != v || r.gone) continue;
      ++count[std::get<1>(k)];
      if (std::get<1>(k) == kController) controllers.push_back(&r);
      if (std::get<1>(k) == kPlant) vr.fleet_vehicles = r.fleet_vehicles;
      if (std::get<1>(k) == kController && r.shards > 0) vr.fleet_shards = r.shards;
    }
    for (const std::int32_t role : kNeeded) {
      if (count[role] == 0) {
        Add(&vr, Level::kError, "no " + RoleLabel(role) + " process in the domain");
      }
    }
    if (count[kPlant] > 1) Add(&vr, Level::kError, std::to_string(count[kPlant]) + " plants for one vehicle");
    // The active controller: the one whose Status says so; a lone controller is active.
    int active = 0;
    for (const ProcessReport* cr : controllers) {
      if (cr->active) {
        ++active;
        vr.active_variant = cr->variant;
        vr.active_pid = std::get<2>(cr->key);
      }
    }
    if (active == 0 && controllers.size() == 1) {
      vr.active_variant = controllers[0]->variant;
      vr.active_pid = std::get<2>(controllers[0]->key);
    } else if (active == 0 && controllers.size() > 1 && vr.fleet_vehicles == 0) {  // a fleet's shards: none is
      Add(&vr, Level::kWarn, std::to_string(controllers.size()) + " controllers, none reports active");
    } else if (active > 1) {
      Add(&vr, Level::kError, std::to_string(active) + " controllers report active at once");
    }
    if (s.config.known) {
      vr.mode = s.config.lockstep ? "lockstep" : "realtime";
      vr.last_tick = s.config.last_tick;
    }
    const ProcessTrack* plant = plants.count(v) ? plants[v] : nullptr;
    if (plant != nullptr) {
      const PlantModel pm = ModelOf(c, plant);
      vr.tick = plant->last.tick;
      vr.t = plant->last.t;
      if (plant->last.waiting_role == kMonitor || plant->last.state == kDone) {
        vr.rate_hz = pm.avg_rate;  // finished stepping: the run's average
        if (pm.dt > 0 && pm.avg_rate > 0) vr.rtf = pm.avg_rate * pm.dt;
      } else if (pm.fresh && pm.rate > 0) {
        vr.rate_hz = pm.rate;
        if (pm.dt > 0) vr.rtf = pm.rate * pm.dt;
      } else if (plant->last.state == kRunning && !pm.fresh) {
        vr.rate_hz = 0;
        vr.rtf = 0;
      }
      const Stall st = AnalyzeStall(c, v, *plant, reports);
      if (st.stalled) {
        const bool realtime = s.config.known && !s.config.lockstep;
        const std::string what =
            realtime ? "real-time plant silent for " + Seconds(st.for_s) + " at step " + std::to_string(st.step) +
                           " (it reports at least every " + Seconds(kHeartbeatS) +
                           "): blocked in a write (a reliable KEEP_ALL reader that stopped fills the "
                           "writer's history until its lease expires) or not running; suspect " + st.culprit
                     : "lockstep stalled at step " + std::to_string(st.step) + " for " + Seconds(st.for_s) +
                           ": held by " + st.culprit;
        vr.stall = st.culprit;
        Add(&vr, Level::kError, what);
        ProcessReport& pr = reports[{v, kPlant, plant->last.pid}];
        if (st.plant_itself) Add(&pr, Level::kStale, "no progress for " + Seconds(st.for_s) + ": " + st.culprit);
        else Add(&pr, Level::kError, "waits since " + Seconds(st.for_s) + " at step " + std::to_string(st.step) + ", held by " + st.culprit);
        if (pr.reasons.size() > 1 && pr.reasons.front() == StateLabel(pr.state)) pr.reasons.erase(pr.reasons.begin());
      }
    }
    vr.convergence = ConvergenceOf(s, v, vr.active_variant);
    if (const auto sh = s.shadow.find(v); sh != s.shadow.end()) {
      for (const auto& [variant, track] : sh->second) {
        if (variant != vr.active_variant) vr.shadow[variant] = track;
      }
    }
    if (vr.convergence.state == "diverging") {
      const bool finite = std::isfinite(vr.convergence.s1) && std::isfinite(vr.convergence.s2);
      Add(&vr, finite ? Level::kWarn : Level::kError,
          finite ? "sliding variables diverging (|s1| " + Num(vr.convergence.s1) + ", |s2| " +
                       Num(vr.convergence.s2) + ")"
                 : "sliding variables not finite");
    }
    rep.vehicles.push_back(std::move(vr));
  }

  for (auto& [k, r] : reports) rep.processes.push_back(r);
  rep.nothing = rep.processes.empty();
  for (const ProcessReport& r : rep.processes) {
    if (!(r.gone && r.state == kDone)) rep.worst = Worse(rep.worst, r.level);
  }
  for (const VehicleReport& v : rep.vehicles) rep.worst = Worse(rep.worst, v.level);

  // ---- participants without a Status
  for (const auto& [g, p] : s.participants) {
    if (g == s.self) continue;
    if (!RoleOfParticipant(s, g).empty()) continue;
    OtherParticipant o;
    o.guid = g;
    o.process = p.process;
    o.host = p.host;
    o.pid = p.pid;
    o.kind = "foreign";
    std::tie(o.vendor_id, o.vendor) = VendorOfGuid(g);
    for (const auto* side : {&s.writers, &s.readers}) {
      for (const auto& [eg, e] : *side) {
        if (e.participant.Participant() != g) continue;
        o.endpoints.push_back(std::string(e.writer ? "writer " : "reader ") + e.topic + " (" + e.type + ")");
      }
    }
    const auto agent = s.agents.find(p.pid);
    bool agent_writer = false;  // only agents write quadsmc_AgentReport
    for (const auto& [wg, w] : s.writers) {
      agent_writer = agent_writer || (w.participant.Participant() == g && w.topic == "quadsmc_AgentReport");
    }
    if (agent == s.agents.end() && agent_writer) {
      o.kind = "agent";
      o.state = "starting (no heartbeat yet)";
      o.process = "agent";
    } else if (agent != s.agents.end() && p.process.find("quadsmc") != std::string::npos) {
      // A multi-host agent: its hosts[].name and what it does, from its heartbeat.
      o.kind = "agent";
      const double age = static_cast<double>(s.now_ns - agent->second.last_recv_ns) * 1e-9;
      o.state = age > 2 * kStaleS ? "silent " + Seconds(age)
                : agent->second.running == 0
                    ? std::string("idle")
                    : "running " + std::to_string(agent->second.running) + " process(es)";
      o.process = "agent for host " + agent->second.host;
    } else if (p.process.find("quadsmc") != std::string::npos) {
      o.kind = "tool";
      const auto l = s.local.find(p.pid);
      if (p.host == s.local_host && l != s.local.end() && l->second.cmdline.size() >= 2 &&
          l->second.cmdline[1] == "launch") {
        o.kind = "launcher";
      }
    }
    rep.others.push_back(o);
  }

  if (!deep) return rep;

  // ==================================================================== doctor findings
  auto find = [&](Level l, std::string area, std::string what, std::string why = "",
                  std::string hint = "") {
    rep.findings.push_back({l, std::move(area), std::move(what), std::move(why), std::move(hint)});
    rep.worst = Worse(rep.worst, l);
  };

  // Discovery.
  std::size_t remote = 0;
  for (const auto& [g, p] : s.participants) remote += g == s.self ? 0 : 1;
  if (remote == 0) {
    std::string why = "no other DDS participant answered on " + s.connection + " within " +
                      Seconds(s.observed_s) + ".";
    std::string hint;
    const auto tags = LocalTags();
    if (!tags.empty()) {
      hint = "quadsmc processes on this host use:";
      for (const auto& [tag, pids] : tags) {
        hint += " --tag " + tag + " (" + std::to_string(pids.size()) + " processes)";
      }
    } else if (s.multihost) {
      hint = "is the multi-host run going (its agents and `quadsmc launch`, with the same --tag)? "
             "Is UDP open between the hosts (`quadsmc launch CONFIG --print-dds-config HOST "
             "--firewall nft` prints the commands)?";
    } else {
      hint = "is a launch running? (`quadsmc launch CONFIG --out DIR` prints how to watch it: "
             "--tag T for a local launch, --config FILE for a multi-host one)";
    }
    for (const auto& [config, run] : LocalMultiHostRuns()) {
      hint += "; " + std::to_string(run.second) + " quadsmc process(es) of a multi-host run of " + config +
              " on this host: --config " + config + (run.first.empty() ? "" : " --host " + run.first);
    }
    if (!s.multihost) {
      hint += "; a secured run (security.dir in its config) is only visible with --security DIR (a "
              "multi-host one with --config FILE)";
    }
    find(Level::kError, "discovery", "no participant found", why, hint);
  } else {
    find(Level::kOk, "discovery",
         std::to_string(remote) + " participants found (" + std::to_string(s.processes.size()) +
             " with a quadsmc Status) on " + s.connection);
  }
  if (!s.connection.empty() && s.connection.rfind("tag ", 0) == 0) {
    // Loopback unicast discovery: each process on this host takes one participant index.
    const std::string tag = s.connection.substr(4, s.connection.find(' ', 4) - 4);
    const auto tags = LocalTags();
    const auto it = tags.find(tag);
    const std::size_t here = (it == tags.end() ? 0 : it->second.size()) + 1;
    const int max_index = dds::LoopbackOptions{}.max_auto_participant_index;
    if (static_cast<int>(here) > max_index - 2) {
      find(Level::kWarn, "discovery",
           "participant indices nearly exhausted: " + std::to_string(here) + " processes on this host share tag " + tag,
           "unicast discovery probes ports of indices 0.." + std::to_string(max_index) +
               "; a process beyond that cannot create its participant",
           "stop unused tools");
    }
  } else if (s.join_option.rfind("--domain ", 0) == 0) {
    // --domain N alone: the generated loopback config without a tag (dds.isolation: domain).
    find(Level::kOk, "discovery", "loopback DDS config without a discovery tag (" + s.join_option +
                                      ": a launch with dds.isolation: domain); other DDS "
                                      "implementations on this domain are seen too");
  } else if (s.multihost) {
    // Generated from --config: checked by the config loader; nothing to analyse.
    find(Level::kOk, "discovery", "DDS config generated from " + s.join_option +
                                      " (as `quadsmc launch CONFIG --print-dds-config HOST` prints it)");
  } else {
    // CYCLONEDDS_URI analysis.
    const char* uri = std::getenv("CYCLONEDDS_URI");
    std::string xml;
    if (uri != nullptr) {
      std::string u = uri;
      std::stringstream list(u);
      std::string item;
      while (std::getline(list, item, ',')) {
        while (!item.empty() && item.front() == ' ') item.erase(item.begin());
        if (item.rfind("file://", 0) == 0) {
          std::ifstream in(item.substr(7));
          if (!in) {
            find(Level::kError, "discovery", "CYCLONEDDS_URI names a file that cannot be read: " + item.substr(7));
            continue;
          }
          std::stringstream ss;
          ss << in.rdbuf();
          xml += ss.str();
        } else {
          xml += item;
        }
      }
    }
    if (xml.empty()) {
      find(Level::kOk, "discovery", "CYCLONEDDS_URI unset: Cyclone defaults (multicast discovery)",
           "processes started with --tag (as `quadsmc launch` does) live in isolated loopback domains "
           "and are invisible here",
           "pass --tag TAG to watch a local launch, or --config FILE [--host NAME] for a multi-host "
           "run (a config with hosts:): `quadsmc launch` prints the command");
    } else {
      auto has = [&](const std::string& re) { return std::regex_search(xml, std::regex(re, std::regex::icase)); };
      std::smatch m;
      const bool no_mc = has("<AllowMulticast>\\s*false\\s*</AllowMulticast>");
      const bool peers = has("<Peer[ >]");
      if (no_mc && !peers) {
        find(Level::kError, "discovery", "multicast disabled and no <Peers>: nothing can be discovered",
             "with AllowMulticast false, SPDP goes only to the configured peers", "add <Discovery><Peers><Peer Address=\"HOST\"/>");
      }
      if (no_mc && has("<ParticipantIndex>\\s*none\\s*</ParticipantIndex>")) {
        find(Level::kError, "discovery", "ParticipantIndex none with unicast discovery",
             "peers are probed on the ports of participant indices; 'none' picks random ports",
             "use <ParticipantIndex>auto</ParticipantIndex>");
      }
      int max_index = 9;
      if (std::regex_search(xml, m, std::regex("<MaxAutoParticipantIndex>\\s*([0-9]+)", std::regex::icase))) {
        max_index = std::atoi(m[1].str().c_str());
      }
      std::size_t local_dds = 0;
      for (const auto& [g, p] : s.participants) local_dds += p.host == s.local_host ? 1 : 0;
      if (no_mc && static_cast<int>(local_dds) >= max_index) {
        find(Level::kWarn, "discovery",
             std::to_string(local_dds) + " participants on this host, MaxAutoParticipantIndex " + std::to_string(max_index),
             "the next process on this host finds no free participant index", "raise MaxAutoParticipantIndex");
      }
      const std::regex peer_re("<Peer\\s+[Aa]ddress\\s*=\\s*\"([^\"]+)\"");
      for (auto i = std::sregex_iterator(xml.begin(), xml.end(), peer_re); i != std::sregex_iterator(); ++i) {
        std::string host = (*i)[1].str();
        const auto colon = host.rfind(':');
        if (colon != std::string::npos && host.find(']') == std::string::npos && host.find(':') == colon) host = host.substr(0, colon);
        addrinfo hints{};
        hints.ai_family = AF_INET;
        addrinfo* res = nullptr;
        if (::getaddrinfo(host.c_str(), nullptr, &hints, &res) != 0) {
          find(Level::kError, "discovery", "peer " + host + " does not resolve", "SPDP cannot reach it", "fix the <Peer> address");
          continue;
        }
        // A peer none of whose addresses appears in a discovered participant's locators.
        bool seen = false;
        bool local = false;
        for (addrinfo* ai = res; ai != nullptr; ai = ai->ai_next) {
          char ip[64] = {};
          const auto* sin = reinterpret_cast<const sockaddr_in*>(ai->ai_addr);
          ::inet_ntop(AF_INET, &sin->sin_addr, ip, sizeof ip);
          const std::string addr = ip;
          if (addr.rfind("127.", 0) == 0) local = true;
          for (const auto& [g, p] : s.participants) {
            if (g != s.self && p.addresses.find("/" + addr + ":") != std::string::npos) seen = true;
          }
        }
        ::freeaddrinfo(res);
        if (!seen && !local && remote > 0) {
          find(Level::kWarn, "discovery", "no participant discovered at peer " + host,
               "it is configured in <Peers> but nothing answered from its addresses: unreachable "
               "(routing, firewall on UDP 7400+), nothing running there, or a different domain id/tag",
               "check the network path and the remote processes' domain");
        }
      }
    }
  }

  // Process and vehicle problems.
  for (const ProcessReport& r : rep.processes) {
    if (r.level == Level::kOk) continue;
    for (const std::string& why : r.reasons) {
      find(r.level, "process", Who(r.key) + " (vehicle " + std::to_string(std::get<0>(r.key)) + ", " + r.host + "): " + why);
    }
  }
  for (const VehicleReport& v : rep.vehicles) {
    for (const std::string& why : v.reasons) {
      std::string hint;
      if (why.find("lockstep stalled") != std::string::npos) {
        hint = "the plant's watchdog (dds.watchdog_s) ends the run if this lasts";
      } else if (why.rfind("no ", 0) == 0) {
        hint = s.multihost
                   ? "check that the agent of its host runs (quadsmc agent --host NAME CONFIG, same --tag) "
                     "and that UDP is open towards it (launch CONFIG --print-dds-config NAME --firewall nft)"
                   : "start the missing role (build/bin/quadsmc-ROLE CONFIG --tag TAG) or check that it "
                     "uses the same tag/domain";
      }
      find(v.level == Level::kOk ? Level::kWarn : v.level, why.find("lockstep") != std::string::npos ? "lockstep" : "roles",
           "vehicle " + std::to_string(v.vehicle) + ": " + why, "", hint);
    }
    if (v.reasons.empty()) {
      find(Level::kOk, "roles", "vehicle " + std::to_string(v.vehicle) + ": every role present" +
                                    (v.stall.empty() ? "" : ""));
    }
  }
  if (rep.vehicles.empty() && remote > 0) {
    find(Level::kError, "roles", "participants found but no quadsmc Status",
         "quadsmc processes publish quadsmc_Status every " + quadsmc::Num(kHeartbeatS) +
             " s; these participants are other tools or programs",
         s.multihost ? "check the --tag of the multi-host run (agents and launch; default quadsmc)"
                     : "check the tag / domain of the launch (--tag T for a local launch, --config FILE "
                       "for a multi-host run)");
  }

  // QoS.
  if (qos.empty()) {
    std::size_t nw = 0, nr = 0;
    for (const auto& [g, w] : s.writers) nw += w.participant == s.self ? 0 : 1;
    for (const auto& [g, r] : s.readers) nr += r.participant == s.self ? 0 : 1;
    find(Level::kOk, "qos", "offered and requested QoS agree on every topic (" + std::to_string(nw) +
                                " writers, " + std::to_string(nr) + " readers)");
  }
  for (const QosIssue& q : qos) {
    const bool both_roles = !RoleOfParticipant(s, q.writer->participant).empty() &&
                            !RoleOfParticipant(s, q.reader->participant).empty();
    std::string why;
    for (const auto& cf : q.conflicts) {
      why += (why.empty() ? "" : " ") + cf.policy + ": " + cf.rule + ".";
    }
    if (q.type_mismatch) why = "the same topic name with two type names: they never match.";
    find(both_roles ? Level::kError : Level::kWarn, "qos",
         "QoS mismatch on " + q.reader->topic + ": reader of " + DescribeParticipant(s, q.reader->participant) +
             " vs writer of " + DescribeParticipant(s, q.writer->participant) + ": " + ConflictText(q),
         why + " The reader receives nothing from that writer (Cyclone reports REQUESTED/OFFERED_INCOMPATIBLE_QOS).",
         "the writers offer: " + q.writer->qos.Describe() + "; request at most that");
  }

  // Endpoints without peers (the tool's own endpoints do not count).
  // Only the step protocol's topics must always have both ends; request/response topics (e.g.
  // a variant swap) legitimately idle without a peer.
  auto core = [](const std::string& topic) { return ParseTopic(topic).has_value() && topic.rfind("quadsmc_", 0) == 0; };
  for (const auto& [g, w] : s.writers) {
    if (w.participant == s.self || !core(w.topic)) continue;
    int n = 0;
    for (const auto& [rg, r] : s.readers) {
      if (r.participant != s.self && r.topic == w.topic && Compatible(w, r)) ++n;
    }
    if (n == 0) {
      find(Level::kWarn, "topics", "writer without readers: " + w.topic + " of " + DescribeParticipant(s, w.participant),
           "no compatible reader in the domain: what it writes goes nowhere",
           "start the role that reads " + w.topic + ", or check its QoS");
    }
  }
  for (const auto& [g, r] : s.readers) {
    if (r.participant == s.self || !core(r.topic)) continue;
    int n = 0;
    for (const auto& [wg, w] : s.writers) {
      if (w.participant != s.self && w.topic == r.topic && Compatible(w, r)) ++n;
    }
    if (n == 0 && !RoleOfParticipant(s, r.participant).empty()) {
      find(Level::kWarn, "topics", "reader without writers: " + r.topic + " of " + DescribeParticipant(s, r.participant),
           "no compatible writer: it waits for data that cannot come", "start the role that writes " + r.topic);
    }
  }

  // Clock skew.
  for (const auto& [host, off] : c.offset) {
    if (std::fabs(off) > kSkewWarnS) {
      find(Level::kWarn, "clock", "clock of " + host + " differs from this machine's by about " + Seconds(std::fabs(off)) +
                                      (off > 0 ? " (behind)" : " (ahead)"),
           "estimated as the smallest (local receive time - source timestamp) of its Status samples; includes the network latency",
           "synchronise the clocks (chrony/NTP/PTP); DDS timestamps and this tool's ages use them");
    } else {
      find(Level::kOk, "clock", "clock of " + host + " within " + Seconds(kSkewWarnS) + " of this machine's (offset " +
                                    Num(off * 1e3, "%.2f") + " ms incl. latency)");
    }
  }
  for (const auto& [host, d] : local_delay) {
    if (d > 0.1) {
      find(Level::kWarn, "clock", "Status samples from this host arrive " + Seconds(d) + " after they were written",
           "same clock, so this is delivery delay: the machine is overloaded or this tool was descheduled");
    }
  }
  if (c.offset.empty() && !local_delay.empty()) {
    find(Level::kOk, "clock", "every process runs on this host (one clock)");
  }

  // Config agreement across processes.
  std::map<std::int32_t, std::set<std::string>> hashes;
  for (const ProcessReport& r : rep.processes) {
    if (!r.gone && std::get<1>(r.key) != 5) hashes[std::get<0>(r.key)].insert(r.config_hash);
  }
  for (const auto& [v, hs] : hashes) {
    if (hs.size() > 1) {
      find(Level::kWarn, "config", "vehicle " + std::to_string(v) + ": processes run " + std::to_string(hs.size()) +
                                       " different configs (hashes differ)",
           "every role should load the same scenario with the same --set overrides");
    }
  }
  if (s.config.known) find(Level::kOk, "config", "configured rates from " + s.config.source);
  return rep;
}

std::map<std::string, int> QosMismatchesByTopic(const Snapshot& s) {
  std::map<std::string, int> out;
  for (const QosIssue& q : QosIssues(s)) ++out[q.reader->topic];
  return out;
}

int ExitCodeOf(const Report& r) {
  if (r.nothing) return 5;
  if (IsBad(r.worst)) return 4;
  if (r.worst == Level::kWarn) return 1;
  return 0;
}

}  // namespace quadsmc::health
