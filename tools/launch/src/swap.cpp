#include "quadsmc/launch/swap.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <map>
#include <thread>
#include <optional>

#include "quadsmc/config/scenario.hpp"
#include "quadsmc/controller/variants.hpp"
#include "quadsmc/dds/builtin.hpp"
#include "quadsmc/launch/multihost.hpp"
#include "quadsmc/msg/codec.hpp"
#include "quadsmc/sim/lineup.hpp"
#include "quadsmc/dds/security.hpp"
#include "quadsmc/dds/wrapper.hpp"

namespace quadsmc::launch {

std::string ToolJoinXml(const std::string& tool, const std::string& tag, bool local, const std::string& security,
                        std::string* error) {
  if (!security.empty() && !local) {
    *error = tool + ": --security needs --tag T or --domain N (a local run; a secured multi-host run is joined "
                    "with --config FILE, whose security.dir is used, without --security)";
    return "";
  }
  if (!local) return "";
  dds::LoopbackOptions o;
  if (!security.empty()) {
    try {
      o.security_xml = dds::SecurityConfigXml(security, "tool");  // the identity that may ask
    } catch (const std::exception& e) {
      *error = tool + ": --security " + security + ": " + e.what();
      return "";
    }
  }
  return dds::LoopbackConfigXml(tag, o);
}

namespace {

/// How a tool joins the run its options name, and what to say when nothing answers.
struct Joined {
  std::string xml;
  std::int32_t domain{0};
  std::string looked;  // how the run was looked for
  std::string hint;    // what else finds a run
};

/// Fills *j from the options (--tag, --domain, --config [--host], CYCLONEDDS_URI, --security);
/// returns 0, or the exit code after printing why (2: bad arguments).
int FindRun(const SwapArgs& a, const char* tool, Joined* j) {
  const char* uri = std::getenv("CYCLONEDDS_URI");
  // --domain N alone: the isolated loopback domain of a launch with dds.isolation: domain.
  const bool domain_isolated = a.domain_given && a.tag.empty() && a.config.empty() &&
                               (uri == nullptr || *uri == '\0');
  std::string error;
  j->xml = ToolJoinXml(std::string("quadsmc ") + tool, a.tag, !a.tag.empty() || domain_isolated, a.security, &error);
  if (!error.empty()) {
    std::fprintf(stderr, "%s\n", error.c_str());
    return 2;
  }
  j->domain = a.domain;
  j->looked = domain_isolated ? "--domain " + std::to_string(a.domain)
              : a.tag.empty() ? "CYCLONEDDS_URI" : "--tag " + a.tag;
  j->hint = a.tag.empty()
                ? "pass --tag T (or --domain N, dds.isolation: domain) for a local launch, --config FILE [--host NAME] for a multi-host "
                  "run (`quadsmc launch` prints the command)"
                : "--tag finds a local launch; a multi-host run (hosts: in its config) is found "
                  "with --config FILE [--host NAME]";
  if (!a.host.empty() && a.config.empty()) {
    std::fprintf(stderr, "quadsmc %s: --host needs --config FILE (the config of a multi-host run)\n", tool);
    return 2;
  }
  // As the health tools: a CYCLONEDDS_URI set by hand keeps working unless --host or --tag asks
  // for the generated config.
  const bool by_uri = a.host.empty() && a.tag.empty() && uri != nullptr && *uri != '\0';
  if (!a.config.empty()) {
    const config::Scenario sc = config::LoadScenario(a.config, a.sets);  // ConfigError: exit 2
    config::NoteExternalVariants(sc);  // the messages name its external variants
    const auto join = by_uri && !sc.hosts.empty() ? std::nullopt : JoinOfConfig(sc, a.config, a.host, a.tag);
    if (join) {
      j->xml = join->xml;
      if (!a.domain_given) j->domain = join->domain;
      j->looked = join->option + " (host " + join->host + ")";
      j->hint = "is the multi-host run going (its agents and `quadsmc launch`, with the same --tag)? "
                "Is UDP open between the hosts (`quadsmc launch " + a.config + " --print-dds-config " +
                join->host + " --firewall nft`)?";
    } else if (!a.host.empty()) {
      std::fprintf(stderr, "quadsmc %s: --host %s: %s has hosts: [] (a local run: use --tag T)\n", tool,
                   a.host.c_str(), a.config.c_str());
      return 2;
    }
  }
  return 0;
}

std::int64_t NewRequestId() {
  static std::int64_t counter = 0;
  const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
  return (static_cast<std::int64_t>(::getpid()) << 32) |
         (static_cast<std::int64_t>((now + ++counter) & 0xffffffff));
}

class Clock {
 public:
  [[nodiscard]] double s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
  }

 private:
  std::chrono::steady_clock::time_point t0_{std::chrono::steady_clock::now()};
};

std::string Ms(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f ms", 1e3 * s);
  return buf;
}

const dds::Qos& RequestQos() {
  static const dds::Qos q = dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll();
  return q;
}
// Transient-local: matching is per direction, and the answering side's writer may discover this
// reader only after it has written the result; it keeps its results for late readers.
const dds::Qos& ResultQos() {
  static const dds::Qos q = dds::Qos().Reliable(std::chrono::seconds(1)).KeepAll().TransientLocal(1);
  return q;
}

/// The launcher's side of a tool: ControlRequest out, ControlResult in.
struct LauncherLink {
  explicit LauncherLink(const dds::Participant& p)
      : req_topic(p), res_topic(p), writer(p, req_topic, RequestQos()), reader(p, res_topic, ResultQos()) {}
  [[nodiscard]] bool Matched() const { return writer.MatchedCount() >= 1 && reader.MatchedCount() >= 1; }
  dds::Topic<quadsmc_msg_ControlRequest> req_topic;
  dds::Topic<quadsmc_msg_ControlResult> res_topic;
  dds::Writer<quadsmc_msg_ControlRequest> writer;
  dds::Reader<quadsmc_msg_ControlResult> reader;
};

/// Sends verb (1 start, 2 stop, 3 start unless running) for a.variant and waits for the answer;
/// returns 0 with *out filled, or 3 (no answer in time).
int Ask(LauncherLink* link, const SwapArgs& a, const char* tool, std::int32_t verb, const Clock& clock,
        quadsmc_msg_ControlResult* out) {
  quadsmc_msg_ControlRequest r{};
  r.vehicle_id = a.vehicle;
  r.request_id = NewRequestId();
  r.verb = verb;
  msg::SetText(r.variant, a.variant);
  msg::SetText(r.host, a.place);
  link->writer.Write(r);
  std::vector<quadsmc_msg_ControlResult> buf;
  const double deadline = clock.s() + a.timeout_s;
  while (clock.s() < deadline) {
    if (link->reader.Take(&buf, 16) > 0) {
      for (const quadsmc_msg_ControlResult& res : buf) {
        if (res.request_id != r.request_id) continue;
        *out = res;
        return 0;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::fprintf(stderr, "quadsmc %s: no answer from the launcher within %.1f s\n", tool, a.timeout_s);
  return 3;
}

/// What "in sync" was judged on.
struct Sync {
  Tick step{-1};     // the last step compared
  double du1{0};     // max |u1 offered - u1 applied| over the compared steps [m/s^2]
  double bound{0};   // 10 x the applied u1's largest step change over the 100 steps before
  int compared{0};
};

/// Waits until variant `id` offers commands for the plant's current steps within the bumpless
/// bound of the applied ones (docs/control-room.md): over at least 5 of the last 50 steps,
/// |u1 offered - u1 applied| <= 10 x the largest |Δu1| of the applied command over the 100
/// steps before. With a.force it only waits for its offers. Returns 0, 1 (the run ended first,
/// or the offer stays out of bound: *why), 3 (timeout).
int WaitInSync(const dds::Participant& p, const SwapArgs& a, std::int32_t id, double timeout_s,
               Sync* out, std::string* why) {
  const dds::Qos tap = dds::Qos().BestEffort().KeepLast(2048).UserData(dds::kToolUserData);
  dds::Topic<quadsmc_msg_PlantState> st_topic(p);
  dds::Topic<quadsmc_msg_Command> cmd_topic(p);
  dds::Reader<quadsmc_msg_PlantState> states(p, st_topic, tap);
  dds::Reader<quadsmc_msg_Command> commands(p, cmd_topic, tap);
  std::map<Tick, double> applied;  // step -> u1 applied at that step
  std::map<Tick, double> offered;  // step -> u1 variant `id` offered
  std::vector<quadsmc_msg_PlantState> sb;
  std::vector<quadsmc_msg_Command> cb;
  Tick newest = -1;
  const Clock clock;
  Sync best;
  bool seen_offer = false;
  while (clock.s() < timeout_s) {
    while (states.Take(&sb, 256) > 0) {
      for (const quadsmc_msg_PlantState& m : sb) {
        if (m.vehicle_id != a.vehicle) continue;
        newest = std::max<Tick>(newest, m.tick);
        if (m.applied_variant >= 0 && m.tick > 0) applied[m.tick - 1] = m.applied_forward_accel;
      }
    }
    while (commands.Take(&cb, 256) > 0) {
      for (const quadsmc_msg_Command& m : cb) {
        if (m.vehicle_id == a.vehicle && m.variant == id) {
          offered[m.tick] = m.forward_accel;
          seen_offer = true;
        }
      }
    }
    // The compared steps: offered and applied known, among the last 50 the plant published.
    Sync s;
    Tick first = -1;
    for (auto it = offered.lower_bound(newest - 50); it != offered.end(); ++it) {
      const auto ap = applied.find(it->first);
      if (ap == applied.end()) continue;
      if (first < 0) first = it->first;
      s.du1 = std::max(s.du1, std::fabs(it->second - ap->second));
      s.step = it->first;
      ++s.compared;
    }
    int pairs = 0;
    for (auto it = applied.lower_bound(first - 100); first >= 0 && it != applied.end() && it->first < first; ++it) {
      const auto prev = applied.find(it->first - 1);
      if (prev == applied.end()) continue;
      s.bound = std::max(s.bound, 10.0 * std::fabs(it->second - prev->second));
      ++pairs;
    }
    s.bound = std::max(s.bound, 1e-9);
    if (s.compared >= 5 && (a.force || (pairs >= 20 && s.du1 <= s.bound))) {
      *out = s;
      return 0;
    }
    if (s.compared >= 5 && pairs >= 20) best = s;
    // Keep the maps short: what is older than the window is not needed again.
    if (newest > 400) {
      applied.erase(applied.begin(), applied.lower_bound(newest - 400));
      offered.erase(offered.begin(), offered.lower_bound(newest - 400));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (!seen_offer) {
    *why = "no command of it arrived within " + quadsmc::Num(timeout_s) + " s";
  } else if (best.compared > 0) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "its offer stayed %.3g m/s^2 from the applied u1 (bound %.3g) "
                  "within %.1f s: a swap now would bump (--force swaps anyway)", best.du1, best.bound, timeout_s);
    *why = buf;
  } else {
    *why = "too few steps seen to judge its offer within " + quadsmc::Num(timeout_s) + " s";
  }
  return 3;
}

/// Prints the sync line and returns the wall time it took [ms].
void PrintSync(const char* tool, const std::string& name, const Sync& s, double ms, bool force) {
  if (force) {
    std::printf("%s: %s offers commands (step %lld; |du1| %.3g m/s^2, not checked: --force), %.1f ms\n", tool,
                name.c_str(), static_cast<long long>(s.step), s.du1, ms);
    return;
  }
  std::printf("%s: %s in sync as a standby at step %lld: |du1| %.3g <= %.3g m/s^2 over %d steps "
              "(10x the applied u1's largest step change), %.1f ms after the request\n",
              tool, name.c_str(), static_cast<long long>(s.step), s.du1, s.bound, s.compared, ms);
}

}  // namespace

int Swap(const SwapArgs& a) {
  Joined j;
  if (const int rc = FindRun(a, "swap", &j); rc != 0) return rc;
  // The id: a builtin name here; a name only the run knows (a plugin) is resolved by its
  // launcher below.
  // A builtin by its name; with --config, a plugin (variants.plugins) or an external variant by
  // the scenario's name; else the run's launcher resolves the name below.
  std::optional<config::Scenario> scenario;
  if (!a.config.empty()) scenario = config::LoadScenario(a.config, a.sets);  // ConfigError: exit 2
  std::optional<controller::VariantKind> kind = controller::ParseVariant(a.variant);
  if (!kind && scenario) kind = scenario->KindOf(a.variant);
  std::int32_t target = kind ? controller::VariantId(*kind) : config::NotedExternalVariantId(a.variant);
  if (scenario && target < 0) {  // the scenario names every variant of the run: a bad argument now
    std::fprintf(stderr, "quadsmc swap: unknown variant '%s' (known: %s)\n", a.variant.c_str(),
                 sim::VariantNamesOf(*scenario).c_str());
    return 2;
  }
  dds::Participant participant(static_cast<std::uint32_t>(j.domain), j.xml);
  dds::Topic<quadsmc_msg_SwapRequest> req_topic(participant);
  dds::Topic<quadsmc_msg_SwapResult> res_topic(participant);
  dds::Writer<quadsmc_msg_SwapRequest> writer(participant, req_topic, RequestQos());
  dds::Reader<quadsmc_msg_SwapResult> reader(participant, res_topic, ResultQos());
  LauncherLink link(participant);
  const Clock clock;
  // Both directions must be matched before the request goes out (volatile, reliable).
  while (writer.MatchedCount() < 1 || reader.MatchedCount() < 1) {
    if (clock.s() > a.timeout_s) {
      std::fprintf(stderr, "quadsmc swap: no plant found within %.1f s (%s)\n  hint: %s\n", a.timeout_s,
                   j.looked.c_str(), j.hint.c_str());
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  // A launcher runs the run (it is discovered with the plant; give it a moment): a variant that
  // is not running is started first. Without one (roles started by hand), as before.
  const double found = clock.s();
  while (!link.Matched() && clock.s() - found < 0.5) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::string started;
  if (link.Matched()) {
    quadsmc_msg_ControlResult res{};
    if (const int rc = Ask(&link, a, "swap", 3, clock, &res); rc != 0) return rc;
    if (!res.ok && res.variant_id < 0) {  // bad input: an unknown name
      std::fprintf(stderr, "quadsmc swap: %s\n", msg::GetText(res.reason).c_str());
      return 2;
    }
    if (!res.ok) {
      std::printf("swap: refused: %s\n", msg::GetText(res.reason).c_str());
      return 1;
    }
    target = res.variant_id;
    if (res.pid != 0) {  // started now (-1: on another host, its pid not known yet)
      std::printf("swap: %s was not running: %s\n", a.variant.c_str(), msg::GetText(res.reason).c_str());
      std::fflush(stdout);
      Sync s;
      std::string why;
      if (WaitInSync(participant, a, target, a.timeout_s, &s, &why) != 0) {
        std::printf("swap: refused: %s was started but is not in sync: %s\n", a.variant.c_str(), why.c_str());
        return 1;
      }
      PrintSync("swap", a.variant, s, 1e3 * clock.s(), a.force);
      started = a.variant + " started and in sync " + Ms(clock.s());
    }
  }
  if (target < 0) {  // no launcher resolved it either
    std::fprintf(stderr, "quadsmc swap: unknown variant '%s' (known: %s)%s\n", a.variant.c_str(),
                 scenario ? scenario->VariantNames().c_str() : controller::VariantNameList().c_str(),
                 a.config.empty() ? "; a plugin variant (variants.plugins) is named by its scenario: "
                                    "add --config SCENARIO"
                                  : "");
    return 2;
  }
  quadsmc_msg_SwapRequest r{};
  r.vehicle_id = a.vehicle;
  r.request_id = NewRequestId();
  r.variant = target;
  r.at_step = a.at_step;
  const double sent = clock.s();
  writer.Write(r);
  std::vector<quadsmc_msg_SwapResult> buf;
  while (clock.s() < sent + a.timeout_s + (a.at_step >= 0 ? 600.0 : 0.0)) {
    if (reader.Take(&buf, 16) > 0) {
      for (const quadsmc_msg_SwapResult& res : buf) {
        if (res.request_id != r.request_id) continue;
        const double latency_ms = 1e3 * (clock.s() - sent);
        if (res.ok) {
          const std::string total =
              started.empty() ? "" : "; " + started + ", active " + Ms(clock.s()) + " after the command";
          const std::string from_name = scenario ? config::VariantNameOfId(res.from_variant, *scenario)
                                                 : config::VariantNameOfId(res.from_variant);
          std::printf("swap: done: %s -> %s effective at step %lld, wall latency %.1f ms%s\n",
                      from_name.c_str(), a.variant.c_str(),
                      static_cast<long long>(res.effective_step), latency_ms, total.c_str());
          return 0;
        }
        std::printf("swap: refused: %s (wall latency %.1f ms)\n", msg::GetText(res.reason).c_str(),
                    latency_ms);
        return 1;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::fprintf(stderr, "quadsmc swap: no answer from the plant within %.1f s\n", a.timeout_s);
  return 3;
}

namespace {

/// start / stop: find the launcher, ask, report.
int StartOrStop(const SwapArgs& a, bool start) {
  const char* tool = start ? "start" : "stop";
  Joined j;
  if (const int rc = FindRun(a, tool, &j); rc != 0) return rc;
  dds::Participant participant(static_cast<std::uint32_t>(j.domain), j.xml);
  LauncherLink link(participant);
  const Clock clock;
  while (!link.Matched()) {
    if (clock.s() > a.timeout_s) {
      std::fprintf(stderr, "quadsmc %s: no launcher found within %.1f s (%s): a run started with "
                   "`quadsmc launch` answers %s; one whose roles were started by hand does not\n  hint: %s\n",
                   tool, a.timeout_s, j.looked.c_str(), tool, j.hint.c_str());
      return 3;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  quadsmc_msg_ControlResult res{};
  if (const int rc = Ask(&link, a, tool, start ? 1 : 2, clock, &res); rc != 0) return rc;
  if (!res.ok && res.variant_id < 0) {  // bad input: an unknown name
    std::fprintf(stderr, "quadsmc %s: %s\n", tool, msg::GetText(res.reason).c_str());
    return 2;
  }
  if (!res.ok) {
    std::printf("%s: refused: %s\n", tool, msg::GetText(res.reason).c_str());
    return 1;
  }
  std::printf("%s: %s (at step %lld, %.1f ms)\n", tool, msg::GetText(res.reason).c_str(),
              static_cast<long long>(res.step), 1e3 * clock.s());
  std::fflush(stdout);
  if (!start) return 0;
  Sync s;
  std::string why;
  if (WaitInSync(participant, a, res.variant_id, a.timeout_s, &s, &why) != 0) {
    std::printf("start: %s was started but is not in sync: %s\n", a.variant.c_str(), why.c_str());
    return 1;
  }
  PrintSync("start", a.variant, s, 1e3 * clock.s(), a.force);
  return 0;
}

}  // namespace

int Start(const SwapArgs& a) { return StartOrStop(a, true); }
int Stop(const SwapArgs& a) { return StartOrStop(a, false); }

}  // namespace quadsmc::launch
