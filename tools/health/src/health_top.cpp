// quadsmc top: a live table (topics and processes) refreshed about once a second. The terminal
// goes to raw mode (termios: no echo, no line buffering; signals kept, so Ctrl-C works) and the
// alternate screen (ANSI escapes); both are restored on q, Ctrl-C, SIGTERM and errors.
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <ctime>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "quadsmc/health/health_model.hpp"
#include "quadsmc/config/scenario.hpp"

namespace quadsmc::health {
namespace {

class Terminal {
 public:
  Terminal() {
    in_tty_ = ::isatty(STDIN_FILENO) != 0;
    out_tty_ = ::isatty(STDOUT_FILENO) != 0;
    if (in_tty_ && ::tcgetattr(STDIN_FILENO, &saved_) == 0) {
      termios raw = saved_;
      raw.c_lflag &= static_cast<tcflag_t>(~(ICANON | ECHO));  // ISIG stays: Ctrl-C -> SIGINT
      raw.c_cc[VMIN] = 0;
      raw.c_cc[VTIME] = 0;
      raw_ = ::tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
    }
    if (out_tty_) Write("\x1b[?1049h\x1b[?25l");  // alternate screen, hide the cursor
  }
  ~Terminal() { Restore(); }
  Terminal(const Terminal&) = delete;
  Terminal& operator=(const Terminal&) = delete;

  void Restore() {
    if (out_tty_) {
      Write("\x1b[?25h\x1b[?1049l");
      out_tty_ = false;
    }
    if (raw_) {
      ::tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
      raw_ = false;
    }
  }
  /// True when 'q' or 'Q' was typed (non-blocking).
  bool QuitPressed() {
    if (!in_tty_) return false;
    pollfd p{STDIN_FILENO, POLLIN, 0};
    while (::poll(&p, 1, 0) > 0 && (p.revents & POLLIN) != 0) {
      char c = 0;
      if (::read(STDIN_FILENO, &c, 1) != 1) return false;
      if (c == 'q' || c == 'Q') return true;
    }
    return false;
  }
  void Frame(const std::string& text) {
    if (out_tty_) Write("\x1b[H\x1b[2J" + text);
    else Write(text + "\n");
  }
  bool tty() const { return out_tty_; }

 private:
  static void Write(const std::string& s) {
    std::fwrite(s.data(), 1, s.size(), stdout);
    std::fflush(stdout);
  }
  bool in_tty_{false};
  bool out_tty_{false};
  bool raw_{false};
  termios saved_{};
};

std::string Fmt(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string Fmt(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

struct RateStats {
  double rate{-1};
  double period{-1};
  double jitter{-1};
};

/// Rate and period jitter over the last second, from the writers' source timestamps (the tool
/// polls, so arrival times would only show its own polling). Several writers of one topic (hot
/// standby controllers): the rate is their sum, period and jitter the median writer's.
RateStats RateOf(const TopicTrack& t, std::int64_t now) {
  RateStats r;
  std::map<dds::InstanceHandle, std::vector<std::int64_t>> by_writer;
  for (const TopicTrack::Arrival& a : t.recent) {
    if (now - a.received_ns <= 1'000'000'000) by_writer[a.writer].push_back(a.source_ns);
  }
  if (by_writer.empty()) return r;  // nothing in the last second (e.g. a writer that bursts)
  std::vector<double> periods, jitters;
  double total = 0;
  for (auto& [w, src] : by_writer) {
    if (src.size() < 2) continue;
    std::sort(src.begin(), src.end());
    const double span = static_cast<double>(src.back() - src.front()) * 1e-9;
    if (span <= 0) continue;
    const double period = span / static_cast<double>(src.size() - 1);
    double var = 0;
    for (std::size_t i = 1; i < src.size(); ++i) {
      const double d = static_cast<double>(src[i] - src[i - 1]) * 1e-9 - period;
      var += d * d;
    }
    total += 1.0 / period;
    periods.push_back(period);
    jitters.push_back(std::sqrt(var / static_cast<double>(src.size() - 1)));
  }
  if (periods.empty()) return r;
  std::sort(periods.begin(), periods.end());
  std::sort(jitters.begin(), jitters.end());
  r.rate = total;
  r.period = periods[periods.size() / 2];
  r.jitter = jitters[jitters.size() / 2];
  return r;
}

std::string Render(const Snapshot& s, const Report& rep, double period, bool with_data) {
  std::string out;
  const std::time_t now = static_cast<std::time_t>(s.now_ns / 1'000'000'000);
  char clock[16];
  std::strftime(clock, sizeof clock, "%H:%M:%S", std::localtime(&now));
  out += Fmt("quadsmc top  %s  %s  refresh %.1f s  (q quits)\n", s.connection.c_str(), clock, period);
  if (rep.nothing) out += "no quadsmc process found yet\n";
  for (const VehicleReport& v : rep.vehicles) {
    out += Fmt("vehicle %d: %-5s %s", v.vehicle, LevelName(v.level), v.mode.c_str());
    if (v.tick >= 0) out += Fmt("  step %lld", static_cast<long long>(v.tick));
    if (v.last_tick >= 0) out += Fmt("/%lld", static_cast<long long>(v.last_tick));
    if (v.tick >= 0) out += Fmt("  t %.3f s", v.t);
    if (v.rtf >= 0) out += Fmt("  RTF %.3g (%.0f steps/s)", v.rtf, v.rate_hz);
    if (v.active_pid >= 0) {
      out += "  controller " + config::VariantNameOfId(v.active_variant) + " pid " + std::to_string(v.active_pid);
    }
    const Convergence& c = v.convergence;
    if (c.samples > 0) out += Fmt("  s: %s |s1| %.3g |s2| %.3g", c.state.c_str(), c.s1, c.s2);
    out += "\n";
    for (const auto& [variant, t] : v.shadow) out += "  " + ShadowLine(variant, t) + "\n";
    for (const std::string& why : v.reasons) out += "  ! " + why + "\n";
  }

  // Topics: everything discovery knows, the tool's own endpoints excluded.
  std::set<std::string> names;
  for (TopicId id : kAllTopics) names.insert(TopicName(id));
  for (const auto& [g, w] : s.writers) names.insert(w.topic);
  for (const auto& [g, r] : s.readers) names.insert(r.topic);
  const std::map<std::string, int> mismatches = QosMismatchesByTopic(s);
  out += Fmt("\n%-22s %3s %3s %10s %10s %10s %8s %10s %5s\n", "TOPIC", "W", "R", "RATE/s", "PERIOD",
             "JITTER", "LOST", "LAST STEP", "QOS");
  for (const std::string& name : names) {
    if (name.rfind("DCPS", 0) == 0) continue;
    int w = 0, r = 0;
    for (const auto& [g, e] : s.writers) w += e.topic == name && e.participant != s.self ? 1 : 0;
    for (const auto& [g, e] : s.readers) r += e.topic == name && e.participant != s.self ? 1 : 0;
    const TopicTrack* t = nullptr;
    for (const auto& [id, tr] : s.topics) {
      if (name == TopicName(id) && tr.subscribed) t = &tr;
    }
    std::string rate = "-", per = "-", jit = "-", lost = "-", last = "-";
    if (t != nullptr) {
      const RateStats rs = RateOf(*t, s.now_ns);
      if (rs.rate >= 0) rate = Fmt("%.1f", rs.rate);
      if (rs.period >= 0) per = Seconds(rs.period);
      if (rs.jitter >= 0) jit = Seconds(rs.jitter);
      if (t->id != TopicId::kStatus) {
        lost = std::to_string(t->gaps + t->sample_lost);
        std::int64_t lt = -1;
        for (const auto& [veh, tick] : t->max_tick) lt = std::max(lt, tick);
        if (lt >= 0) last = std::to_string(lt);
      }
    } else if (!with_data && name == "quadsmc_PlantState") {
      // Without data taps: one PlantState per step, so the plant's step rate is its rate.
      for (const VehicleReport& v : rep.vehicles) {
        if (v.rate_hz >= 0) rate = Fmt("%.1f*", v.rate_hz);
        if (v.tick >= 0) last = std::to_string(v.tick);
      }
    }
    const auto mm = mismatches.find(name);
    const std::string q = mm == mismatches.end() ? "ok" : Fmt("%d!", mm->second);
    out += Fmt("%-22s %3d %3d %10s %10s %10s %8s %10s %5s\n", name.c_str(), w, r, rate.c_str(), per.c_str(),
               jit.c_str(), lost.c_str(), last.c_str(), q.c_str());
  }
  if (!with_data) out += "(* from the plant's Status: --no-data)\n";

  out += Fmt("\n%-6s %-25s %-8s %-10s %-8s %9s %7s %8s  %s\n", "LEVEL", "ROLE", "PID", "HOST", "STATE",
             "STEP", "LAG", "AGE", "REASON");
  for (const ProcessReport& p : rep.processes) {
    std::string reason;
    for (const std::string& x : p.reasons) reason += (reason.empty() ? "" : "; ") + x;
    if (reason.size() > 90) reason = reason.substr(0, 87) + "...";
    const std::string lag = p.lag_steps ? std::to_string(*p.lag_steps) : "-";
    const std::string role = RoleText(p);
    out += Fmt("%-6s %-25s %-8d %-10s %-8s %9lld %7s %8s  %s\n", LevelName(p.level), role.c_str(),
               std::get<2>(p.key), p.host.substr(0, 10).c_str(), StateLabel(p.state).c_str(),
               static_cast<long long>(p.tick), lag.c_str(), Seconds(p.age_s).c_str(), reason.c_str());
  }
  for (const OtherParticipant& o : rep.others) {
    out += Fmt("%-6s %-25s %-8d %-10s %s\n", "-", o.kind.c_str(), o.pid, o.host.substr(0, 10).c_str(),
               (o.kind == "agent" ? o.process + ", " + o.state : o.process).c_str());
  }
  return out;
}

/// Above this step rate top listens in slices (a lockstep run: 5-9 kHz on two cores), as hz does.
constexpr double kSliceAboveHz = 2000.0;

/// True when the data taps should stay on: a real-time run (its mode known from its config, or
/// its step rate at most kSliceAboveHz). A reader per sample costs its writer one send per step,
/// which a real-time run at 1 kHz does not feel but a lockstep run does (README: +34 % with
/// --full); re-creating the readers every refresh instead grew every process of the run by
/// ~0.5 KB per reader and refresh (Cyclone DDS 0.10.2 keeps some memory per reader and per
/// proxy reader that it never frees: `quadsmc top` grew ~10 MB/h in a soak).
bool KeepTapsOn(const Report& rep) {
  bool realtime = false;
  bool any = false;
  for (const VehicleReport& v : rep.vehicles) {
    if (v.mode == "lockstep") return false;
    if (v.mode == "realtime") realtime = true;
    if (v.rate_hz > kSliceAboveHz) return false;
    any = any || v.rate_hz > 0;
  }
  return realtime || any;
}

}  // namespace

int TopMain(const CommonArgs& a, int iterations, double period_s, double slice_s) {
  Observer::Options o;
  const bool with_data = slice_s > 0;
  bool always = slice_s >= period_s;  // --full; or (below) a real-time run
  o.telemetry = with_data;
  o.all_topics = with_data;
  o.taps_on_start = always;
  Observer obs(a, o);
  std::optional<Terminal> term_storage;
  if (!a.json) term_storage.emplace();
  struct NoTerminal {
    bool QuitPressed() { return false; }
  } no_term;
  auto quit_pressed = [&] { return term_storage ? term_storage->QuitPressed() : no_term.QuitPressed(); };
  int frames = 0;
  bool quit = false;
  // Listens until `until` (wall ns), checking the keyboard every 50 ms.
  auto listen = [&](std::int64_t until) {
    while (!quit && dds::WallClockNs() < until) {
      const double left = static_cast<double>(until - dds::WallClockNs()) * 1e-9;
      if (!obs.Spin(std::clamp(left, 0.0, 0.05)) || quit_pressed()) quit = true;
    }
  };
  double step_rate = -1;  // of the fastest plant, from the last frame
  while (!quit && !dds::ShutdownRequested()) {
    const std::int64_t t0 = dds::WallClockNs();
    const std::int64_t end = t0 + static_cast<std::int64_t>(period_s * 1e9);
    if (with_data && !always) {
      // The data taps are on for the last slice of each period only: a best-effort reader still
      // costs its writer one send per sample, so top samples instead of listening always, and
      // for no longer than ~250 steps take.
      const double slice = step_rate > 0 ? std::clamp(250.0 / step_rate, 0.02, slice_s) : slice_s;
      listen(end - static_cast<std::int64_t>(slice * 1e9));
      obs.SetTaps(true);
      listen(end);
      obs.SetTaps(false);
    } else {
      listen(end);
    }
    if (quit && frames > 0) break;
    const Snapshot s = obs.Snap();
    const Report rep = Assess(s, false);
    step_rate = -1;
    for (const VehicleReport& v : rep.vehicles) step_rate = std::max(step_rate, v.rate_hz);
    const bool sliced = with_data && !always;
    if (sliced && KeepTapsOn(rep)) {
      // From now on the taps stay: no reader is created or deleted per refresh.
      always = true;
      obs.SetTaps(true);
    }
    if (a.json) {
      // Machine-readable frames: no terminal handling, one line each.
      nlohmann::json j = nlohmann::json::parse(ReportJson(s, rep, 0));
      j.erase("answered_s");
      nlohmann::json topics = nlohmann::json::array();
      for (const auto& [id, t] : s.topics) {
        if (!t.subscribed) continue;
        const RateStats rs = RateOf(t, s.now_ns);
        topics.push_back({{"topic", TopicName(id)}, {"rate_hz", rs.rate}, {"period_s", rs.period},
                          {"jitter_s", rs.jitter}, {"lost", t.gaps + t.sample_lost}, {"samples", t.samples}});
      }
      j["topics"] = topics;
      std::printf("%s\n", j.dump().c_str());
      std::fflush(stdout);
      ++frames;
      if (iterations > 0 && frames >= iterations) break;
      continue;
    }
    std::string text = Render(s, rep, period_s, with_data);
    if (sliced) {
      text += Fmt("(data topics sampled up to %.0f ms per refresh: rate, jitter and lost over that slice; "
                  "--full listens always, --no-data never)\n", slice_s * 1e3);
    } else if (with_data && slice_s < period_s) {
      text += "(real-time run: data topics listened to all along; a lockstep run is sampled in slices)\n";
    }
    term_storage->Frame(text);
    ++frames;
    if (iterations > 0 && frames >= iterations) break;
  }
  if (term_storage) term_storage->Restore();
  return 0;
}

}  // namespace quadsmc::health
