// quadsmc echo TOPIC / quadsmc hz TOPIC. Readers are best effort and KEEP_LAST by default, so
// they never hold up a reliable KEEP_ALL lockstep writer (no acknowledgements, no flow control).
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <thread>

#include "quadsmc/health/health_model.hpp"

namespace quadsmc::health {

// ------------------------------------------------------------------------------ --qos

namespace {
std::chrono::nanoseconds ParseDuration(const std::string& text) {
  if (text == "inf" || text == "infinite") return dds::kInfinite;
  std::size_t pos = 0;
  double v = 0;
  try {
    v = std::stod(text, &pos);
  } catch (const std::exception&) {
    throw std::invalid_argument("--qos: bad duration '" + text + "' (e.g. 10ms, 1.5s, 200us, inf)");
  }
  const std::string unit = text.substr(pos);
  double scale = 1e9;
  if (unit == "ns") scale = 1;
  else if (unit == "us") scale = 1e3;
  else if (unit == "ms") scale = 1e6;
  else if (unit == "s" || unit.empty()) scale = 1e9;
  else throw std::invalid_argument("--qos: bad duration unit in '" + text + "' (ns, us, ms, s)");
  if (!(v >= 0)) throw std::invalid_argument("--qos: negative duration '" + text + "'");
  return std::chrono::nanoseconds(static_cast<std::int64_t>(v * scale));
}
}  // namespace

dds::Qos ParseQosSpec(const std::string& spec, const dds::Qos& base) {
  dds::Qos q = base;
  std::size_t start = 0;
  while (start <= spec.size()) {
    const std::size_t end = std::min(spec.find(',', start), spec.size());
    const std::string item = spec.substr(start, end - start);
    start = end + 1;
    if (item.empty()) {
      if (end >= spec.size()) break;
      continue;
    }
    const std::size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    const std::string val = eq == std::string::npos ? "" : item.substr(eq + 1);
    if (key == "reliable") q.Reliable();
    else if (key == "best-effort") q.BestEffort();
    else if (key == "volatile") q.Volatile();
    else if (key == "transient-local") q.TransientLocal(1);
    else if (key == "keep-all") q.KeepAll();
    else if (key == "keep-last") {
      const int depth = val.empty() ? 1 : std::atoi(val.c_str());
      if (depth <= 0) throw std::invalid_argument("--qos: keep-last needs a depth > 0");
      q.KeepLast(depth);
    } else if (key == "deadline") q.Deadline(ParseDuration(val));
    else if (key == "exclusive") q.ExclusiveOwnership();
    else if (key == "shared") q.SharedOwnership();
    else if (key == "partition") q.Partition(val);
    else if (key == "liveliness") {
      const std::size_t slash = val.find('/');
      const std::string kind = val.substr(0, slash);
      const auto lease = slash == std::string::npos ? dds::kInfinite : ParseDuration(val.substr(slash + 1));
      dds::LivelinessKind k = dds::LivelinessKind::kAutomatic;
      if (kind == "automatic") k = dds::LivelinessKind::kAutomatic;
      else if (kind == "manual-participant") k = dds::LivelinessKind::kManualByParticipant;
      else if (kind == "manual-topic") k = dds::LivelinessKind::kManualByTopic;
      else throw std::invalid_argument("--qos: liveliness kind '" + kind + "' (automatic, manual-participant, manual-topic)");
      q.Liveliness(k, lease);
    } else {
      throw std::invalid_argument("--qos: unknown item '" + item + "'");
    }
    if (end >= spec.size()) break;
  }
  return q;
}

namespace {

dds::Qos DefaultQos(TopicId id, int depth) {
  if (id == TopicId::kStatus) return dds::Qos().Reliable().TransientLocal(1).KeepLast(16);
  return dds::Qos().BestEffort().KeepLast(depth).UserData(dds::kToolUserData);
}

/// Explains why nothing matched: writers seen in discovery and their QoS vs ours.
void ExplainNoWriter(const dds::Participant& p, const char* topic, const dds::ReaderBase& reader,
                     const dds::Qos& qos) {
  const auto inc = reader.RequestedIncompatibleQos();
  dds::Discovery d(p);
  for (int i = 0; i < 20; ++i) {
    d.Poll();
    ::usleep(10000);
  }
  const dds::QosView mine = dds::QosView::Of(qos, false);
  int writers = 0;
  for (const auto& [g, w] : d.writers()) {
    if (w.topic != topic || w.participant == d.self()) continue;
    ++writers;
    const auto conflicts = dds::Incompatibilities(w.qos, mine);
    for (const auto& c : conflicts) {
      std::fprintf(stderr, "  writer %s: %s: offers %s, this reader requests %s (%s)\n",
                   w.guid.ToString().c_str(), c.policy.c_str(), c.offered.c_str(), c.requested.c_str(),
                   c.rule.c_str());
    }
  }
  if (inc.total_count > 0) {
    std::fprintf(stderr, "  %u incompatible writers (last policy %s): change --qos\n", inc.total_count,
                 dds::QosPolicyName(inc.last_policy_id).c_str());
  } else if (writers == 0) {
    std::fprintf(stderr,
                 "  no writer of %s in the domain (is the run started? --tag T for a local launch, "
                 "--config FILE [--host NAME] for a multi-host one)\n",
                 topic);
  }
}

std::vector<Field> SelectFields(TopicId id, const std::vector<std::string>& names) {
  const std::vector<Field>& all = FieldsOf(id);
  if (names.empty()) return all;
  std::vector<Field> out;
  for (const std::string& n : names) {
    const auto it = std::find_if(all.begin(), all.end(), [&](const Field& f) { return f.name == n; });
    if (it == all.end()) {
      std::string list;
      for (const Field& f : all) list += (list.empty() ? "" : ", ") + f.name;
      throw std::invalid_argument("no field '" + n + "' in " + TopicName(id) + " (fields: " + list + ")");
    }
    out.push_back(*it);
  }
  return out;
}

/// Waits until a plant is past its start-up handshake, so that a data reader never stands in for
/// a missing role; false (explained on stderr unless shutting down) when none comes in time.
bool WaitForRunningSimulation(const dds::Participant& p, const CommonArgs& a, const char* verb) {
  if (WaitUntilSafeToSubscribe(p, a.timeout_s)) return true;
  if (!dds::ShutdownRequested()) {
    std::fprintf(stderr,
                 "quadsmc %s: no running simulation on %s within %s (no plant past its start-up "
                 "handshake). A data reader is only attached once every role is running: the nodes "
                 "count matched readers at start-up, and a tool must not stand in for a missing one. "
                 "--now subscribes at once.\n",
                 verb, DescribeConnection(a).c_str(), Seconds(a.timeout_s).c_str());
  }
  return false;
}

template <class T>
int EchoT(const CommonArgs& a, const EchoArgs& e, TopicId id) {
  const std::vector<Field> fields = SelectFields(id, e.fields);
  const dds::Qos base = DefaultQos(id, 64);
  const dds::Qos qos = e.qos.empty() ? base : ParseQosSpec(e.qos, base);
  if (id != TopicId::kStatus && dds::QosView::Of(qos, false).reliability == dds::QosView::Reliability::kReliable) {
    std::fprintf(stderr, "quadsmc echo: note: a reliable reader takes part in the flow control of the "
                         "reliable KEEP_ALL lockstep streams: a slow terminal then slows the run\n");
  }
  auto p = Join(a);
  if (id != TopicId::kStatus && !e.now && !WaitForRunningSimulation(*p, a, "echo")) {
    return dds::ShutdownRequested() ? 0 : 5;
  }
  dds::Topic<T> topic(*p);
  dds::Reader<T> reader(*p, topic, qos);
  dds::WaitSet ws;
  ws.AttachReadCondition(reader);
  ws.AttachShutdown();
  std::vector<dds::Handle> fired;
  std::vector<T> buf;
  std::vector<dds::SampleMeta> meta;
  const std::int64_t t0 = dds::WallClockNs();
  bool matched = false;
  long printed = 0;
  if (e.csv) {
    std::string h;
    for (const Field& f : fields) h += (h.empty() ? "" : ",") + f.name;
    std::printf("%s\n", h.c_str());
    std::fflush(stdout);
  }
  while (!dds::ShutdownRequested()) {
    ws.Wait(std::chrono::milliseconds(100), &fired);
    const std::int64_t now = dds::WallClockNs();
    if (!matched && reader.MatchedCount() > 0) matched = true;
    while (dds::TakeWithMeta(reader, &buf, &meta, 256) > 0) {
      for (std::size_t i = 0; i < buf.size(); ++i) {
        if (!meta[i].valid) continue;
        if (e.vehicle >= 0 && buf[i].vehicle_id != e.vehicle) continue;
        if (e.csv) {
          std::string row;
          for (const Field& f : fields) row += (row.empty() ? "" : ",") + FormatField(&buf[i], f);
          std::printf("%s\n", row.c_str());
        } else if (!e.fields.empty()) {
          std::string row;
          for (const Field& f : fields) row += (row.empty() ? "" : " ") + FormatField(&buf[i], f);
          std::printf("%s\n", row.c_str());
        } else {
          std::printf("--- %s (source %.6f s, received +%.3f ms)\n", TopicName(id),
                      static_cast<double>(meta[i].source_ns) * 1e-9,
                      static_cast<double>(meta[i].received_ns - meta[i].source_ns) * 1e-6);
          for (const Field& f : fields) std::printf("%s: %s\n", f.name.c_str(), FormatField(&buf[i], f).c_str());
        }
        ++printed;
        if (e.once || (e.count > 0 && printed >= e.count)) {
          std::fflush(stdout);
          return 0;
        }
      }
      std::fflush(stdout);
      if (buf.size() < 256) break;
    }
    const double elapsed = static_cast<double>(now - t0) * 1e-9;
    if (e.duration_s > 0 && elapsed >= e.duration_s) break;
    if (printed == 0 && elapsed > a.timeout_s && (!matched || e.once)) {
      std::fprintf(stderr, "quadsmc echo: %s within %s on %s\n",
                   matched ? "no sample" : "no writer matched", Seconds(a.timeout_s).c_str(),
                   DescribeConnection(a).c_str());
      ExplainNoWriter(*p, TopicName(id), reader, qos);
      return 5;
    }
  }
  return printed > 0 || e.duration_s > 0 ? 0 : 5;
}

// ------------------------------------------------------------------------------ hz

struct Point {
  std::int64_t recv_ns;
  std::int64_t src_ns;
  std::int64_t tick;
  double t;
  bool opens_slice;  // first sample after the reader was (re)attached: no period before it
};

// Above this rate (a lockstep run: 5-9 kHz on two cores) hz listens in slices, kSliceNs of
// every kSlicePeriodNs: a reader that receives every sample costs the plant one more send per
// step, ~5-10 % of a lockstep run's wall time (bench/health_overhead.sh, condition hz).
// Periods are only taken within a slice, so every statistic stays exact; `--continuous` listens
// all the time.
constexpr double kSliceAboveHz = 2000.0;
constexpr std::int64_t kSliceNs = 150'000'000;
constexpr std::int64_t kSlicePeriodNs = 1'000'000'000;

struct Stats {
  int n{0};
  double rate{0}, mean{0}, min{0}, max{0}, std{0};  // rate [Hz], periods [s]
};

/// Periods between consecutive points of one slice (a pair across a slice boundary is skipped).
Stats PeriodStats(const std::deque<Point>& pts, std::int64_t Point::*field) {
  Stats s;
  s.n = static_cast<int>(pts.size());
  if (pts.size() < 2) return s;
  std::vector<double> d;
  d.reserve(pts.size());
  for (std::size_t i = 1; i < pts.size(); ++i) {
    if (pts[i].opens_slice) continue;
    d.push_back(static_cast<double>(pts[i].*field - pts[i - 1].*field) * 1e-9);
  }
  if (d.empty()) {
    s.n = 0;
    return s;
  }
  double sum = 0;
  s.min = d[0];
  s.max = d[0];
  for (double v : d) {
    sum += v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  s.mean = sum / static_cast<double>(d.size());
  double var = 0;
  for (double v : d) var += (v - s.mean) * (v - s.mean);
  s.std = std::sqrt(var / static_cast<double>(d.size()));
  s.rate = s.mean > 0 ? 1.0 / s.mean : 0;
  return s;
}

std::string Ms(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f ms", s * 1e3);
  return b;
}

void Report(const char* topic, const std::string& key, const std::deque<Point>& pts, bool stamps, bool json,
            bool sliced) {
  const Stats arr = PeriodStats(pts, &Point::recv_ns);
  const Stats src = PeriodStats(pts, &Point::src_ns);
  std::int64_t dmin = 0, dmax = 0, gaps = 0, backwards = 0;
  double steps_per_s = 0, rtf = 0, sim_period = 0;
  if (pts.size() >= 2) {
    dmin = dmax = pts[1].tick - pts[0].tick;
    for (std::size_t i = 1; i < pts.size(); ++i) {
      const std::int64_t d = pts[i].tick - pts[i - 1].tick;
      dmin = std::min(dmin, d);
      dmax = std::max(dmax, d);
      if (pts[i].opens_slice) continue;  // the steps between two slices were not listened to
      if (d > 1) gaps += d - 1;
      if (d <= 0) ++backwards;
    }
    const double wall = static_cast<double>(pts.back().src_ns - pts.front().src_ns) * 1e-9;
    const double dticks = static_cast<double>(pts.back().tick - pts.front().tick);
    if (wall > 0) {
      steps_per_s = dticks / wall;
      rtf = (pts.back().t - pts.front().t) / wall;
    }
    sim_period = (pts.back().t - pts.front().t) / static_cast<double>(pts.size() - 1);
  }
  if (json) {
    nlohmann::json j = {
        {"topic", topic}, {"key", key}, {"samples", src.n},
        {"arrival", {{"rate_hz", arr.rate}, {"mean_s", arr.mean}, {"min_s", arr.min}, {"max_s", arr.max}, {"std_s", arr.std}}},
        {"source", {{"rate_hz", src.rate}, {"mean_s", src.mean}, {"min_s", src.min}, {"max_s", src.max}, {"std_s", src.std}}}};
    j["sliced"] = sliced;  // listening 0.15 s of every second (rate above 2 kHz)
    if (stamps) {
      j["stamps"] = {{"dtick_min", dmin}, {"dtick_max", dmax}, {"gaps", gaps}, {"backwards", backwards},
                     {"sim_period_s", sim_period}, {"steps_per_wall_s", steps_per_s}, {"rtf", rtf}};
    }
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf("%s %s: %d samples%s\n", topic, key.c_str(), src.n,
                sliced ? " (above 2 kHz: listening 0.15 s of every second, periods within slices; "
                         "--continuous for all)" : "");
    std::printf("  arrival: rate %.3f Hz  period mean %s  min %s  max %s  std %s\n", arr.rate,
                Ms(arr.mean).c_str(), Ms(arr.min).c_str(), Ms(arr.max).c_str(), Ms(arr.std).c_str());
    std::printf("  source : rate %.3f Hz  period mean %s  min %s  max %s  std %s\n", src.rate,
                Ms(src.mean).c_str(), Ms(src.min).c_str(), Ms(src.max).c_str(), Ms(src.std).c_str());
    if (stamps) {
      std::printf("  stamps : step +%lld..+%lld per sample, sim period %s, %.1f steps per wall s, RTF %.3f, "
                  "gaps %lld, out of order %lld\n",
                  static_cast<long long>(dmin), static_cast<long long>(dmax), Ms(sim_period).c_str(),
                  steps_per_s, rtf, static_cast<long long>(gaps), static_cast<long long>(backwards));
    }
  }
  std::fflush(stdout);
}

template <class T>
std::string KeyOf(const T& s) {
  return "vehicle " + std::to_string(s.vehicle_id);
}
template <>
std::string KeyOf(const quadsmc_msg_Status& s) {
  return "vehicle " + std::to_string(s.vehicle_id) + " " + RoleLabel(s.role) + " pid " + std::to_string(s.pid);
}

template <class T>
int HzT(const CommonArgs& a, const HzArgs& h, TopicId id) {
  auto p = Join(a);
  if (id != TopicId::kStatus && !h.now && !WaitForRunningSimulation(*p, a, "hz")) {
    return dds::ShutdownRequested() ? 0 : 5;
  }
  dds::Topic<T> topic(*p);
  const dds::Qos qos = DefaultQos(id, 4096);
  std::optional<dds::Reader<T>> reader(std::in_place, *p, topic, qos);
  dds::WaitSet ws;
  dds::Handle data = ws.AttachReadCondition(*reader);
  ws.AttachShutdown();
  std::vector<dds::Handle> fired;
  std::vector<T> buf;
  std::vector<dds::SampleMeta> meta;
  std::map<std::string, std::deque<Point>> windows;
  const std::int64_t t0 = dds::WallClockNs();
  std::int64_t next_report = t0 + 1'000'000'000;
  std::int64_t next_decision = t0 + 200'000'000;  // auto: rate check every 0.2 s
  bool matched = false;
  std::uint64_t total = 0;
  const bool stamps = id != TopicId::kStatus;
  const std::size_t window = static_cast<std::size_t>(h.window);
  bool sliced = false;              // listening kSliceNs of every kSlicePeriodNs
  std::int64_t slice_end = 0;       // sliced, reader attached: when it is let go
  std::int64_t next_slice = 0;      // sliced, no reader: when the next slice starts
  std::map<std::string, bool> slice_start;  // per key: the next point opens a slice
  auto fastest_rate = [&] {         // the busiest key's rate, by source timestamps within slices
    double fastest = 0;
    for (const auto& [key, w] : windows) {
      const Stats st = PeriodStats(w, &Point::src_ns);
      fastest = std::max(fastest, st.rate);
    }
    return fastest;
  };
  while (!dds::ShutdownRequested()) {
    if (reader) {
      ws.Wait(std::chrono::milliseconds(sliced ? 10 : 50), &fired);
      while (dds::TakeWithMeta(*reader, &buf, &meta, 256) > 0) {
        for (std::size_t i = 0; i < buf.size(); ++i) {
          if (!meta[i].valid) continue;
          if (h.vehicle >= 0 && buf[i].vehicle_id != h.vehicle) continue;
          const std::string key = KeyOf(buf[i]);
          std::deque<Point>& w = windows[key];
          bool& opens = slice_start[key];
          w.push_back({meta[i].received_ns, meta[i].source_ns, buf[i].tick, buf[i].t, opens});
          opens = false;
          while (w.size() > window) w.pop_front();
          ++total;
        }
        if (buf.size() < 256) break;
      }
      if (!matched && reader->MatchedCount() > 0) matched = true;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    const std::int64_t now = dds::WallClockNs();
    const double elapsed = static_cast<double>(now - t0) * 1e-9;
    // Auto: above kSliceAboveHz (a lockstep run) listen in slices; a reader that receives every
    // sample costs the plant one more send per step (bench/health_overhead.sh, condition hz).
    if (!h.continuous && !sliced && now >= next_decision) {
      next_decision = now + 200'000'000;
      if (fastest_rate() > kSliceAboveHz) {
        sliced = true;
        slice_end = now + kSliceNs;
      }
    }
    if (sliced && reader && now >= slice_end) {
      ws.Detach(data);
      reader.reset();  // the writers stop sending to us
      next_slice = slice_end - kSliceNs + kSlicePeriodNs;
      if (fastest_rate() < 0.75 * kSliceAboveHz) sliced = false;  // slowed down: listen again
    }
    if (!reader && (!sliced || now >= next_slice)) {
      reader.emplace(*p, topic, qos);
      data = ws.AttachReadCondition(*reader);
      for (auto& [key, opens] : slice_start) opens = true;
      slice_end = now + kSliceNs;
    }
    if (now >= next_report) {
      next_report += 1'000'000'000;
      for (const auto& [key, w] : windows) Report(TopicName(id), key, w, stamps, a.json, sliced);
      if (windows.empty() && !a.json) {
        std::printf("%s: %s\n", TopicName(id), matched ? "matched, no samples yet" : "waiting for a writer");
        std::fflush(stdout);
      }
    }
    if (h.duration_s > 0 && elapsed >= h.duration_s) break;
    if (total == 0 && elapsed > a.timeout_s && (h.duration_s < 0 || !matched)) {
      std::fprintf(stderr, "quadsmc hz: %s within %s on %s\n", matched ? "no sample" : "no writer matched",
                   Seconds(a.timeout_s).c_str(), DescribeConnection(a).c_str());
      if (reader) ExplainNoWriter(*p, TopicName(id), *reader, qos);
      return 5;
    }
  }
  if (!a.json) std::printf("final:\n");
  for (const auto& [key, w] : windows) Report(TopicName(id), key, w, stamps, a.json, sliced);
  return total > 0 ? 0 : 5;
}

}  // namespace

int EchoMain(const CommonArgs& a, const EchoArgs& e) {
  const TopicId id = *ParseTopic(e.topic);
  switch (id) {
    case TopicId::kPlantState: return EchoT<quadsmc_msg_PlantState>(a, e, id);
    case TopicId::kReference: return EchoT<quadsmc_msg_Reference>(a, e, id);
    case TopicId::kDisturbance: return EchoT<quadsmc_msg_Disturbance>(a, e, id);
    case TopicId::kCommand: return EchoT<quadsmc_msg_Command>(a, e, id);
    case TopicId::kTelemetry: return EchoT<quadsmc_msg_Telemetry>(a, e, id);
    case TopicId::kStatus: return EchoT<quadsmc_msg_Status>(a, e, id);
  }
  return 2;
}

int HzMain(const CommonArgs& a, const HzArgs& h) {
  const TopicId id = *ParseTopic(h.topic);
  switch (id) {
    case TopicId::kPlantState: return HzT<quadsmc_msg_PlantState>(a, h, id);
    case TopicId::kReference: return HzT<quadsmc_msg_Reference>(a, h, id);
    case TopicId::kDisturbance: return HzT<quadsmc_msg_Disturbance>(a, h, id);
    case TopicId::kCommand: return HzT<quadsmc_msg_Command>(a, h, id);
    case TopicId::kTelemetry: return HzT<quadsmc_msg_Telemetry>(a, h, id);
    case TopicId::kStatus: return HzT<quadsmc_msg_Status>(a, h, id);
  }
  return 2;
}

}  // namespace quadsmc::health
