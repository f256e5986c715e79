#include "quadsmc/config/sim_config.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <set>

#include "quadsmc/controller/chained.hpp"
#include "quadsmc/plugin/loader.hpp"

namespace quadsmc::config {
namespace {

SimConfig ReadValidSim(config::Document* doc);

std::string UnknownVariant(const SimConfig& s, const std::string& name) {
  return "must be one of " + s.VariantNames() + " (got '" + name + "')";
}

/// variants.plugins: names distinct, not a builtin's, spelled as a variant name can be; a
/// library named; at most kMaxPlugins.
void ValidatePluginList(const SimConfig& s, std::vector<FieldError>* e) {
  const std::vector<controller::PluginSpec>& ps = s.variants.params.plugins;
  if (ps.size() > static_cast<std::size_t>(controller::kMaxPlugins)) {
    e->push_back({"variants.plugins", "at most " + std::to_string(controller::kMaxPlugins) +
                                          " plugins (wire ids 100..199; got " +
                                          std::to_string(ps.size()) + ")"});
  }
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const std::string path = "variants.plugins." + std::to_string(i);
    const std::string& n = ps[i].name;
    const bool spelled = !n.empty() && n.find_first_of(" \t,=") == std::string::npos;
    if (!spelled) {
      e->push_back({path + ".name", "must be a non-empty name without spaces, ',' or '=' (got '" + n + "')"});
    } else if (controller::ParseVariant(n)) {
      e->push_back({path + ".name", "'" + n + "' is a builtin variant's name: choose another"});
    } else {
      for (std::size_t j = 0; j < i; ++j) {
        if (ps[j].name == n) {
          e->push_back({path + ".name", "'" + n + "' is already variants.plugins." + std::to_string(j)});
        }
      }
    }
    if (ps[i].library.empty()) e->push_back({path + ".library", "must name a library"});
  }
}

std::string NotLaunchable(const SimConfig& s, const std::string& name);

/// The events' start and stop (docs/control-room.md): a variant is started at most once and
/// stopped at most once (a started one after its start); it is not started while it runs (hot
/// from t0: initial, standbys, the schedule) and not stopped while it does not run, while it is
/// the active variant, or when it is the last controller; a swap goes to a variant that runs then.
void ValidateStartStop(const SimConfig& s, std::vector<FieldError>* e) {
  const std::vector<controller::VariantKind> hot = s.HotVariants();
  std::map<controller::VariantKind, std::pair<double, std::string>> started, stopped;  // t_s, path
  for (std::size_t i = 0; i < s.events.size(); ++i) {
    const EventEntry& ev = s.events[i];
    const std::string path = "events." + std::to_string(i) + ".action";
    std::string name;
    const bool start = ParseStartAction(ev.action, &name);
    if (!start && !ParseStopAction(ev.action, &name)) continue;
    const std::optional<controller::VariantKind> k = s.KindOf(name);
    if (!k) {
      e->push_back({path, NotLaunchable(s, name)});
      continue;
    }
    auto& seen = start ? started : stopped;
    if (seen.count(*k) != 0) {
      e->push_back({path, name + " is " + (start ? "started" : "stopped") + " a second time (" +
                              seen[*k].second + "): a variant starts and stops at most once"});
      continue;
    }
    const bool hot_at_t0 = std::find(hot.begin(), hot.end(), *k) != hot.end();
    if (start && hot_at_t0) {
      e->push_back({path, name + " runs from t0 (variants.initial, variants.standbys or a swap to it): "
                              "it cannot be started"});
      continue;
    }
    if (start && stopped.count(*k) != 0) {
      e->push_back({path, name + " is started after its stop (" + stopped[*k].second +
                              "): a variant starts and stops at most once"});
      continue;
    }
    if (!start && !hot_at_t0 && started.count(*k) == 0) {
      e->push_back({path, name + " is not running then (it is neither hot from t0 nor started before)"});
      continue;
    }
    seen[*k] = {ev.t_s, "events." + std::to_string(i)};
  }
  auto runs_at = [&](controller::VariantKind k, double t) {
    const bool hot_at_t0 = std::find(hot.begin(), hot.end(), k) != hot.end();
    const auto st = started.find(k);
    const auto sp = stopped.find(k);
    if (!hot_at_t0 && (st == started.end() || t < st->second.first)) return false;
    return sp == stopped.end() || t < sp->second.first;
  };
  // The swaps against the intervals: the target runs at the swap; nobody stops while active.
  controller::VariantKind active = s.variants.initial;
  const std::vector<SwapAt> swaps = s.SwapSchedule();
  std::size_t next = 0;
  for (std::size_t i = 0; i < s.events.size(); ++i) {
    const EventEntry& ev = s.events[i];
    const Tick k = s.StepOf(ev.t_s);
    while (next < swaps.size() && swaps[next].step <= k) active = swaps[next++].to;
    std::string name;
    const std::string path = "events." + std::to_string(i) + ".action";
    if (ParseSwapAction(ev.action, &name)) {
      const std::optional<controller::VariantKind> to = s.KindOf(name);
      if (to && !runs_at(*to, ev.t_s)) {
        e->push_back({path, name + " is not running at t_s = " + Num(ev.t_s) + " (start it first: "
                                "'start " + name + "' at or before it)"});
      }
    } else if (ParseStopAction(ev.action, &name)) {
      const std::optional<controller::VariantKind> v = s.KindOf(name);
      if (!v || stopped.count(*v) == 0 || stopped[*v].second != "events." + std::to_string(i)) continue;
      if (*v == active) {
        e->push_back({path, name + " is the active variant at t_s = " + Num(ev.t_s) + ": swap to another one first"});
      }
      int others = 0;
      std::vector<controller::VariantKind> all(controller::kAllVariants.begin(), controller::kAllVariants.end());
      for (const controller::PluginSpec& ps : s.variants.params.plugins) {
        if (const auto pk = s.KindOf(ps.name)) all.push_back(*pk);
      }
      for (const controller::VariantKind o : all) {
        others += (o != *v && runs_at(o, ev.t_s)) ? 1 : 0;
      }
      if (others == 0) e->push_back({path, name + " is the last controller at t_s = " + Num(ev.t_s)});
    }
  }
  // The schedule's swaps (variants.schedule) go to variants hot from t0, so only a stop can end
  // them: a scheduled swap to a stopped variant is refused.
  for (std::size_t i = 0; i < s.variants.schedule.size(); ++i) {
    const ScheduleEntry& se = s.variants.schedule[i];
    const std::optional<controller::VariantKind> to = s.KindOf(se.variant);
    if (to && !runs_at(*to, se.t_s)) {
      e->push_back({"variants.schedule." + std::to_string(i) + ".variant",
                    se.variant + " is stopped before t_s = " + Num(se.t_s) + " (" + stopped[*to].second + ")"});
    }
  }
}

/// An unknown name in the launch-time lineup: an external variant gets its own reason.
std::string NotLaunchable(const SimConfig& s, const std::string& name) {
  const VariantsBlock& v = s.variants;
  if (std::find(v.external.begin(), v.external.end(), name) != v.external.end()) {
    return "'" + name + "' is an external variant (variants.external): its process is not started "
           "by quadsmc, so it cannot be in the launch-time lineup (initial, standbys, schedule, "
           "events); start it yourself and swap to it live (docs/external-controller.md)";
  }
  return UnknownVariant(s, name);
}

/// variants.external: names non-empty, unique, not a builtin's, at most kMaxExternalVariants.
void ValidateExternal(const VariantsBlock& v, std::vector<FieldError>* e) {
  if (v.external.size() > static_cast<std::size_t>(kMaxExternalVariants)) {
    e->push_back({"variants.external", "at most " + std::to_string(kMaxExternalVariants) +
                                           " external variants (got " + std::to_string(v.external.size()) + ")"});
  }
  std::set<std::string> seen;
  for (std::size_t i = 0; i < v.external.size(); ++i) {
    const std::string& n = v.external[i];
    const std::string path = "variants.external." + std::to_string(i);
    if (n.empty() || n.size() > 63) {
      e->push_back({path, "a name of 1..63 characters (got '" + n + "')"});
    } else if (controller::ParseVariant(n)) {
      e->push_back({path, "'" + n + "' is a builtin variant's name (builtins: " +
                              controller::VariantNameList() + ")"});
    } else if (std::any_of(v.params.plugins.begin(), v.params.plugins.end(),
                           [&n](const controller::PluginSpec& p) { return p.name == n; })) {
      e->push_back({path, "'" + n + "' is a plugin's name (variants.plugins)"});
    } else if (!seen.insert(n).second) {
      e->push_back({path, "'" + n + "' is listed twice"});
    }
  }
}

/// Names known, standbys distinct from each other and from `initial`, schedule times inside the
/// run on whole steps and strictly increasing, no swap to the variant already active.
void ValidateVariants(const SimConfig& s, std::vector<FieldError>* e) {
  const VariantsBlock& v = s.variants;
  AppendPrefixed(e, "variants", v.params.Validate());
  ValidateExternal(v, e);
  ValidatePluginList(s, e);
  std::map<controller::VariantKind, std::string> where;  // kind -> the key that made it hot
  where[v.initial] = "variants.initial";
  for (std::size_t i = 0; i < v.standbys.size(); ++i) {
    const std::string path = "variants.standbys." + std::to_string(i);
    const std::optional<controller::VariantKind> k = s.KindOf(v.standbys[i]);
    if (!k) {
      e->push_back({path, NotLaunchable(s, v.standbys[i])});
    } else if (where.count(*k) != 0) {
      e->push_back({path, v.standbys[i] + " is already hot (" + where[*k] + ")"});
    } else {
      where[*k] = path;
    }
  }
  const ScenarioBlock& b = s.scenario;
  const bool timing_ok = b.tick_ns > 0 && b.duration_s > 0;
  auto check_time = [&](double t_s, const std::string& path) {
    if (!(t_s > 0 && t_s <= b.duration_s)) {
      e->push_back({path, "must be inside the run (0, duration_s = " + Num(b.duration_s) +
                              "] (got " + Num(t_s) + ")"});
    } else if (timing_ok) {
      const double steps = t_s * 1e9 / static_cast<double>(b.tick_ns);
      Require(e, std::fabs(steps - std::round(steps)) < 1e-6, path, "a whole number of tick_ns steps",
              t_s);
    }
  };
  // The swaps of the schedule and of the events, in time order (stable: the schedule first).
  struct Swap {
    double t_s;
    std::string variant;
    std::string path;    // of the variant name
    std::string origin;  // the entry, for "already active then (...)"
  };
  std::vector<Swap> swaps;
  double t_prev = 0.0;
  for (std::size_t i = 0; i < v.schedule.size(); ++i) {
    const ScheduleEntry& se = v.schedule[i];
    const std::string path = "variants.schedule." + std::to_string(i);
    check_time(se.t_s, path + ".t_s");
    if (i > 0 && !(se.t_s > t_prev)) {
      e->push_back({path + ".t_s", "must be after the previous swap's t_s = " + Num(t_prev) +
                                       " (got " + Num(se.t_s) + ")"});
    }
    t_prev = se.t_s;
    swaps.push_back({se.t_s, se.variant, path + ".variant", path});
  }
  t_prev = 0.0;
  for (std::size_t i = 0; i < s.events.size(); ++i) {
    const EventEntry& ev = s.events[i];
    const std::string path = "events." + std::to_string(i);
    check_time(ev.t_s, path + ".t_s");
    if (i > 0 && ev.t_s < t_prev) {
      e->push_back({path + ".t_s", "must not be before the previous event's t_s = " +
                                       Num(t_prev) + " (got " + Num(ev.t_s) + ")"});
    }
    t_prev = ev.t_s;
    std::string name, key, value;
    if (ParseSwapAction(ev.action, &name)) {
      swaps.push_back({ev.t_s, name, path + ".action", path});
    } else if (ParseSetAction(ev.action, &key, &value)) {
      const std::string why = WhyNotLive(key);
      if (!why.empty()) e->push_back({path + ".action", "'" + ev.action + "': " + why});
    } else if (ParseStartAction(ev.action, &name) || ParseStopAction(ev.action, &name)) {
      // Checked below, against the variants' running intervals (ValidateStartStop).
    } else {
      e->push_back({path + ".action",
                    "must be 'swap VARIANT', 'set KEY=VALUE', 'start VARIANT' or 'stop VARIANT' (got '" +
                        ev.action + "')"});
    }
  }
  std::stable_sort(swaps.begin(), swaps.end(),
                   [](const Swap& x, const Swap& y) { return x.t_s < y.t_s; });
  controller::VariantKind active = v.initial;
  std::string active_from = "variants.initial";
  for (std::size_t i = 0; i < swaps.size(); ++i) {
    const Swap& sw = swaps[i];
    if (i > 0 && sw.t_s == swaps[i - 1].t_s) {
      e->push_back({sw.path, "a second swap at t_s = " + Num(sw.t_s) + " (" +
                                 swaps[i - 1].origin + ")"});
    }
    const std::optional<controller::VariantKind> k = s.KindOf(sw.variant);
    if (!k) {
      e->push_back({sw.path, NotLaunchable(s, sw.variant)});
      continue;
    }
    if (*k == active) {
      e->push_back({sw.path, sw.variant + " is already active then (" + active_from + ")"});
    }
    active = *k;
    active_from = sw.origin;
  }
  ValidateStartStop(s, e);
}

}  // namespace

void ReadSimBlocks(config::Document* doc, SimConfig* out) {
  doc->Read("scenario", out->scenario);
  doc->Read("plant", out->plant);
  doc->Read("initial", out->initial);
  doc->Read("guidance", out->guidance);
  doc->Read("disturbance", out->disturbance);
  doc->Read("controller", out->controller);
  doc->Read("monitor", out->monitor);
  doc->Read("variants", out->variants);
  doc->Read("uncertainty", out->uncertainty);
  doc->Read("events", out->events);
}

namespace {
std::string Trim(const std::string& x) {
  const auto a = x.find_first_not_of(" \t");
  const auto b = x.find_last_not_of(" \t");
  return a == std::string::npos ? std::string() : x.substr(a, b - a + 1);
}
/// "VERB REST" -> REST (trimmed) when the first word is `verb`.
bool ActionOf(const std::string& action, const char* verb, std::string* rest) {
  const std::string a = Trim(action);
  const std::string v = verb;
  if (a.size() <= v.size() || a.compare(0, v.size(), v) != 0 || (a[v.size()] != ' ' && a[v.size()] != '\t')) {
    return false;
  }
  *rest = Trim(a.substr(v.size()));
  return !rest->empty();
}
}  // namespace

bool ParseSwapAction(const std::string& action, std::string* variant) {
  return ActionOf(action, "swap", variant) && variant->find(' ') == std::string::npos;
}

bool ParseStartAction(const std::string& action, std::string* variant) {
  return ActionOf(action, "start", variant) && variant->find(' ') == std::string::npos;
}

bool ParseStopAction(const std::string& action, std::string* variant) {
  return ActionOf(action, "stop", variant) && variant->find(' ') == std::string::npos;
}

bool ParseSetAction(const std::string& action, std::string* key, std::string* value) {
  std::string rest;
  if (!ActionOf(action, "set", &rest)) return false;
  const auto eq = rest.find('=');
  if (eq == std::string::npos) return false;
  *key = Trim(rest.substr(0, eq));
  *value = Trim(rest.substr(eq + 1));
  return !key->empty() && !value->empty();
}

std::string WhyNotLive(const std::string& key) {
  if (key.rfind("controller.fourier", 0) == 0) {
    return key + " sizes the adaptive state (the Fourier basis): it needs a restart";
  }
  if (key == "guidance.law") {
    return "guidance.law decides whether guidance publishes ahead of the plant or per step: it needs a restart";
  }
  if (key.rfind("controller.", 0) == 0 || key.rfind("guidance.", 0) == 0 || key.rfind("disturbance.", 0) == 0) {
    return "";
  }
  return "only controller.*, guidance.* and disturbance.* keys are live-settable (" + key + " needs a restart)";
}

ParamBlock BlockOfKey(const std::string& key) {
  if (key.rfind("guidance.", 0) == 0) return ParamBlock::kGuidance;
  if (key.rfind("disturbance.", 0) == 0) return ParamBlock::kDisturbance;
  return ParamBlock::kController;
}

const char* BlockName(const std::string& key) {
  switch (BlockOfKey(key)) {
    case ParamBlock::kGuidance: return "guidance";
    case ParamBlock::kDisturbance: return "disturbance";
    case ParamBlock::kController: break;
  }
  return "controller";
}

Tick EarliestStepOf(std::int32_t window, const std::string& key, Tick now) {
  // The feeders publish up to (the plant's last reported step) + window; the plant's step is at
  // most `now`. One more step for the report that may be on its way.
  return BlockOfKey(key) == ParamBlock::kController ? now + 1 : now + window + 2;
}

const ParamAt* ParamDueAt(const std::vector<ParamAt>& timeline, Tick k, std::size_t* next, ParamBlock block) {
  const ParamAt* due = nullptr;
  while (*next < timeline.size() && timeline[*next].step <= k) {
    const ParamAt& c = timeline[(*next)++];
    if (c.block == block) due = &c;
  }
  return due;
}

namespace {
/// Flattens a Visit struct into "prefix.key" = value rows.
struct Flatten {
  std::string prefix;
  std::vector<ParamRow>* out;
  void Add(const char* key, std::string value) {
    const std::string k = prefix + key;
    out->push_back({k, std::move(value), WhyNotLive(k)});
  }
  void operator()(const char* key, double& v) {  // the shortest text that reads back as v
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    Add(key, std::string(buf, r.ptr));
  }
  void operator()(const char* key, bool& v) { Add(key, v ? "true" : "false"); }
  void operator()(const char* key, int& v) { Add(key, std::to_string(v)); }
  template <class E, std::size_t N>
  void Enum(const char* key, E& v, const EnumName<E> (&table)[N]) {
    for (const EnumName<E>& e : table) {
      if (e.value == v) Add(key, e.name);
    }
  }
  template <class T>
  auto operator()(const char* key, T& v) -> decltype(v.Visit(std::declval<Flatten&>()), void()) {
    Flatten nested{prefix + key + ".", out};
    v.Visit(nested);
  }
  template <class T>
  auto operator()(const char* key, std::vector<T>& v) -> decltype(v[0].Visit(std::declval<Flatten&>()), void()) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      Flatten nested{prefix + key + "." + std::to_string(i) + ".", out};
      v[i].Visit(nested);
    }
  }
};
}  // namespace

std::vector<ParamRow> ParamTable(const SimConfig& s, Tick step) {
  std::size_t next_c = 0, next_g = 0, next_d = 0;
  const ParamAt* c = ParamDueAt(s.param_changes, step, &next_c, ParamBlock::kController);
  const ParamAt* g = ParamDueAt(s.param_changes, step, &next_g, ParamBlock::kGuidance);
  const ParamAt* d = ParamDueAt(s.param_changes, step, &next_d, ParamBlock::kDisturbance);
  controller::AmsmcParams cp = c != nullptr ? c->controller : s.controller;
  guidance::GuidanceParams gp = g != nullptr ? g->guidance : s.guidance;
  disturbance::DisturbanceParams dp = d != nullptr ? d->disturbance : s.disturbance;
  std::vector<ParamRow> rows;
  Flatten fc{"controller.", &rows};
  cp.Visit(fc);
  Flatten fg{"guidance.", &rows};
  gp.Visit(fg);
  Flatten fd{"disturbance.", &rows};
  dp.Visit(fd);
  return rows;
}

namespace {
/// A validated change: the blocks of `changed` (the scenario with it and every earlier change),
/// or why it cannot be made live (guidance publishing ahead vs per step must stay as it is).
std::string ChangeOf(Tick step, const std::string& key, const std::string& value, const SimConfig& base,
                     const SimConfig& changed, ParamAt* out) {
  if (BlockOfKey(key) == ParamBlock::kGuidance &&
      guidance::Guidance(changed.guidance, changed.plant.drag).FeedsBackPosition() !=
          guidance::Guidance(base.guidance, base.plant.drag).FeedsBackPosition()) {
    const bool was = guidance::Guidance(base.guidance, base.plant.drag).FeedsBackPosition();
    return std::string("it would switch the guidance law's position feedback ") + (was ? "off" : "on") +
           " (guidance would then publish " + (was ? "ahead of the plant instead of per step" : "per step instead of ahead of the plant") +
           "): it needs a restart";
  }
  *out = {step, key, value, BlockOfKey(key), changed.controller, changed.guidance, changed.disturbance};
  return "";
}
}  // namespace

void ExpandParamEvents(const std::string& path, const std::vector<std::string>& overrides,
                       config::Document* doc, SimConfig* s, const config::ParsedFile* parsed) {
  s->param_changes.clear();
  std::vector<std::string> sets = overrides;
  std::vector<FieldError> errors;
  for (std::size_t i = 0; i < s->events.size(); ++i) {
    std::string key, value;
    if (!ParseSetAction(s->events[i].action, &key, &value)) continue;
    sets.push_back(key + "=" + value);
    // The same rules as the file: the whole simulation config, with this change, must load.
    try {
      config::Document changed_doc = parsed != nullptr ? config::Document::Load(*parsed, sets)
                                                       : config::Document::Load(path, sets);
      const SimConfig changed = ReadValidSim(&changed_doc);
      ParamAt c;
      const std::string why = ChangeOf(s->StepOf(s->events[i].t_s), key, value, *s, changed, &c);
      if (!why.empty()) {
        errors.push_back({"events." + std::to_string(i) + ".action", "'" + s->events[i].action + "': " + why});
        sets.pop_back();
        continue;
      }
      s->param_changes.push_back(std::move(c));
    } catch (const ConfigError& ex) {
      std::string why = ex.what();
      while (!why.empty() && why.back() == '\n') why.pop_back();
      for (char& c : why) c = c == '\n' ? ';' : c;  // one problem per line
      errors.push_back({"events." + std::to_string(i) + ".action",
                        "'" + s->events[i].action + "' is refused: " + why});
      sets.pop_back();
    }
  }
  doc->Check(errors);
}


std::string MergeLiveParams(const config::ParsedFile& parsed, const std::vector<std::string>& overrides,
                            const SimConfig& s, const std::vector<LiveParam>& live,
                            std::vector<ParamAt>* out) {
  struct Change {
    Tick step;
    std::string key;
    std::string value;
  };
  std::vector<Change> all;
  for (const EventEntry& e : s.events) {
    std::string key, value;
    if (ParseSetAction(e.action, &key, &value)) all.push_back({s.StepOf(e.t_s), key, value});
  }
  for (const LiveParam& l : live) all.push_back({l.step, l.key, l.value});
  // Step order; at one step the events (already in file order), then the live ones.
  std::stable_sort(all.begin(), all.end(), [](const Change& a, const Change& b) { return a.step < b.step; });
  std::vector<ParamAt> timeline;
  std::vector<std::string> sets = overrides;
  for (const Change& c : all) {
    const std::string action = "set " + c.key + "=" + c.value;
    const std::string why_not = WhyNotLive(c.key);
    if (!why_not.empty()) return "'" + action + "': " + why_not;
    sets.push_back(c.key + "=" + c.value);
    try {
      config::Document changed_doc = config::Document::Load(parsed, sets);
      const SimConfig changed = ReadValidSim(&changed_doc);
      ParamAt at;
      const std::string why = ChangeOf(c.step, c.key, c.value, s, changed, &at);
      if (!why.empty()) return "'" + action + "': " + why;
      timeline.push_back(std::move(at));
    } catch (const ConfigError& ex) {
      std::string why = ex.what();
      while (!why.empty() && why.back() == '\n') why.pop_back();
      for (char& ch : why) ch = ch == '\n' ? ';' : ch;
      return "'" + action + "' is refused: " + why;
    }
  }
  *out = std::move(timeline);
  return "";
}

std::int32_t ParamEpochAt(const std::vector<ParamAt>& changes, Tick k) {
  std::int32_t n = 0;
  for (const ParamAt& c : changes) n += c.step <= k ? 1 : 0;
  return n;
}

std::vector<FieldError> ValidateSim(const SimConfig& s) {
  std::vector<FieldError> e;
  AppendPrefixed(&e, "plant", s.plant.Validate());
  AppendPrefixed(&e, "guidance", s.guidance.Validate());
  AppendPrefixed(&e, "disturbance", s.disturbance.Validate());
  AppendPrefixed(&e, "controller", s.controller.Validate());
  AppendPrefixed(&e, "monitor", s.monitor.Validate());
  AppendPrefixed(&e, "uncertainty", s.uncertainty.Validate());
  const ScenarioBlock& b = s.scenario;
  Require(&e, b.tick_ns > 0, "scenario.tick_ns", "> 0 (the step dt)", b.tick_ns);
  Require(&e, b.duration_s > 0, "scenario.duration_s", "> 0", b.duration_s);
  Require(&e, b.speed_factor > 0, "scenario.speed_factor", "> 0", b.speed_factor);
  Require(&e, b.realtime_priority >= 0 && b.realtime_priority <= 99, "scenario.realtime_priority",
          "in [0, 99] (0: normal scheduling)", b.realtime_priority);
  Require(&e, b.vehicle_id >= 0, "scenario.vehicle_id", ">= 0", b.vehicle_id);
  if (b.tick_ns > 0 && b.duration_s > 0) {
    const double steps = b.duration_s * 1e9 / static_cast<double>(b.tick_ns);
    Require(&e, std::fabs(steps - std::round(steps)) < 1e-6 && steps <= 1e9, "scenario.duration_s",
            "a whole number of tick_ns steps (at most 1e9)", b.duration_s);
  }
  const bool timing_ok = b.tick_ns > 0 && b.duration_s > 0 && b.duration_s * 1e9 <= 1e18;
  if (timing_ok && s.guidance.Validate().empty() && s.plant.Validate().empty()) {
    // The reference must be flyable over the whole run (docs/guidance.md).
    AppendPrefixed(&e, "guidance", guidance::Guidance(s.guidance, s.plant.drag)
                                       .CheckFlyable(b.duration_s, s.dt()));
  }
  ValidateVariants(s, &e);
  return e;
}

void FinishSim(SimConfig* s) {
  s->disturbance.seed = s->scenario.random_seed;
  DrawDisturbance(s->uncertainty.disturbance, s->scenario.random_seed, &s->disturbance);
}

namespace {
/// The simulation blocks of `doc`, read and validated; the events' parameter changes are not
/// expanded (ExpandParamEvents reloads the file through this).
SimConfig ReadValidSim(config::Document* doc) {
  SimConfig s;
  ReadSimBlocks(doc, &s);
  doc->ThrowIfErrors();
  doc->Check(ValidateSim(s));
  doc->ThrowIfErrors();
  LoadPlugins(doc, &s);
  doc->ThrowIfErrors();
  FinishSim(&s);
  return s;
}
}  // namespace

SimConfig LoadSimConfig(const std::string& path, const std::vector<std::string>& overrides) {
  config::Document doc = config::Document::Load(path, overrides);
  SimConfig s = ReadValidSim(&doc);
  ExpandParamEvents(path, overrides, &doc, &s);
  doc.ThrowIfErrors();
  return s;
}

Tick SimConfig::last_tick() const {
  return static_cast<Tick>(std::llround(scenario.duration_s * 1e9 /
                                        static_cast<double>(scenario.tick_ns)));
}

controller::VehicleConstants SimConfig::vehicle() const {
  controller::VehicleConstants v;
  v.mass = plant.mass * uncertainty.model.mass_factor;
  v.iy = plant.iy * uncertainty.model.iy_factor;
  v.iz = plant.iz * uncertainty.model.iz_factor;
  v.gravity = plant.gravity;
  v.yaw_through_tau4 = plant.model == plant::PlantModel::kLevelD;
  v.drag = plant.drag;
  return v;
}

PlantState SimConfig::InitialPlantState(const guidance::LeaderState* leader) const {
  const guidance::Guidance g(guidance, plant.drag);
  guidance::GuidanceState gs;
  PlantState p;
  p.tick = 0;
  p.x = initial.position[0];
  p.y = initial.position[1];
  p.z = initial.position[2];
  Reference r0 = g.Step({0, TimeOf(0), leader}, dt(), &gs, leader != nullptr ? &p : nullptr);
  if (g.FeedsBackPosition()) {
    // The x1, x2 of `initial` are relative to the commanded v_c = v* + K (p* - p), which depends
    // on the position only; evaluate it at the initial position moving at v_c (two passes).
    for (int pass = 0; pass < 2; ++pass) {
      p.vx = r0.vx;
      p.vy = r0.vy;
      r0 = g.Step({0, TimeOf(0), leader}, dt(), &gs, &p);
    }
  }
  p.theta = initial.theta;
  p.theta_rate = initial.theta_rate;
  p.psi = initial.psi;
  controller::VelocityFromChained(p.psi, r0, initial.x1, initial.x2, &p.vx, &p.vy);
  p.vz = initial.vz;
  // Level K: the yaw rate is the commanded one; start from psi_dot* + u0(0) (E24).
  p.psi_rate = plant.model == plant::PlantModel::kLevelK
                   ? r0.psi_rate - controller.k0 * controller::WrapAngle(p.psi - r0.psi)
                   : initial.psi_rate;
  return p;
}

std::vector<controller::VariantKind> SimConfig::HotVariants() const {
  std::vector<controller::VariantKind> hot{variants.initial};
  auto add = [&hot](std::optional<controller::VariantKind> k) {
    if (k && std::find(hot.begin(), hot.end(), *k) == hot.end()) hot.push_back(*k);
  };
  for (const std::string& n : variants.standbys) add(KindOf(n));
  for (const ScheduleEntry& e : variants.schedule) add(KindOf(e.variant));
  // A swap event's target is hot from t0, unless an event starts it (StartedVariants).
  const std::vector<controller::VariantKind> started = StartedVariants();
  for (const SwapAt& sw : SwapSchedule()) {
    if (std::find(started.begin(), started.end(), sw.to) == started.end()) add(sw.to);
  }
  return hot;
}

std::vector<controller::VariantKind> SimConfig::StartedVariants() const {
  std::vector<controller::VariantKind> out;
  for (const EventEntry& e : events) {
    std::string name;
    if (!ParseStartAction(e.action, &name)) continue;
    const std::optional<controller::VariantKind> k = KindOf(name);
    if (k && *k != variants.initial &&
        std::find(variants.standbys.begin(), variants.standbys.end(), name) == variants.standbys.end() &&
        std::find(out.begin(), out.end(), *k) == out.end()) {
      out.push_back(*k);
    }
  }
  return out;
}

Tick SimConfig::StartStepOf(controller::VariantKind k) const {
  for (const EventEntry& e : events) {
    std::string name;
    if (ParseStartAction(e.action, &name) && KindOf(name) == k) return StepOf(e.t_s);
  }
  return 0;
}

Tick SimConfig::StopStepOf(controller::VariantKind k) const {
  for (const EventEntry& e : events) {
    std::string name;
    if (ParseStopAction(e.action, &name) && KindOf(name) == k) return StepOf(e.t_s);
  }
  return last_tick() + 1;
}

std::optional<controller::VariantKind> SimConfig::KindOf(const std::string& name) const {
  if (const auto k = controller::ParseVariant(name)) return k;
  const std::vector<controller::PluginSpec>& ps = variants.params.plugins;
  for (std::size_t i = 0; i < ps.size() && i < static_cast<std::size_t>(controller::kMaxPlugins); ++i) {
    if (ps[i].name == name) return controller::PluginKind(static_cast<int>(i));
  }
  return std::nullopt;
}

std::string SimConfig::NameOf(controller::VariantKind kind) const {
  if (controller::IsPlugin(kind)) {
    const auto i = static_cast<std::size_t>(controller::PluginIndex(kind));
    return i < variants.params.plugins.size()
               ? variants.params.plugins[i].name
               : "plugin " + std::to_string(controller::VariantId(kind));
  }
  return controller::VariantName(kind);
}

std::string SimConfig::VariantNames() const {
  std::string s = controller::VariantNameList();
  for (const controller::PluginSpec& p : variants.params.plugins) s += ", " + p.name;
  return s;
}

void LoadPlugins(config::Document* doc, SimConfig* s) {
  std::vector<FieldError> e;
  std::vector<controller::PluginSpec>& ps = s->variants.params.plugins;
  for (std::size_t i = 0; i < ps.size(); ++i) {
    controller::PluginSpec& p = ps[i];
    const std::string path = "variants.plugins." + std::to_string(i);
    p.dt_s = s->dt();
    plugin::Opened o = plugin::OpenPlugin(p.library, doc->path());
    if (!o.library) {
      e.push_back({path + ".library", "plugin " + p.name + ": " + o.error});
      continue;
    }
    p.loaded = std::move(o.library);
    AppendPrefixed(&e, path, controller::ProbePlugin(p, static_cast<int>(i), s->vehicle()));
  }
  doc->Check(e);
}

const controller::AmsmcParams* SimConfig::ParamsDueAt(Tick k, std::size_t* next) const {
  const ParamAt* due = ParamDueAt(param_changes, k, next, ParamBlock::kController);
  return due != nullptr ? &due->controller : nullptr;
}

Tick SimConfig::StepOf(double t_s) const {
  return static_cast<Tick>(std::llround(t_s * 1e9 / static_cast<double>(scenario.tick_ns)));
}

namespace {
std::mutex g_external_mutex;
std::map<std::int32_t, std::string> g_external_names;  // NoteExternalVariants
}  // namespace

std::string VariantNameOfId(std::int32_t id) {
  const auto kind = controller::VariantFromId(id);
  if (kind && controller::IsPlugin(*kind)) return "plugin " + std::to_string(id);
  if (kind) return controller::VariantName(*kind);
  {
    const std::lock_guard<std::mutex> lock(g_external_mutex);
    const auto it = g_external_names.find(id);
    if (it != g_external_names.end()) return it->second;
  }
  if (id >= kExternalVariantBase && id < kExternalVariantBase + kMaxExternalVariants) {
    return "external variant " + std::to_string(id);
  }
  return "variant " + std::to_string(id);
}

std::string VariantNameOfId(std::int32_t id, const SimConfig& s) {
  if (const std::string* n = s.ExternalVariantName(id)) return *n;
  const auto kind = controller::VariantFromId(id);
  if (kind && controller::IsPlugin(*kind)) return s.NameOf(*kind);
  return VariantNameOfId(id);
}

void NoteExternalVariants(const SimConfig& s) {
  const std::lock_guard<std::mutex> lock(g_external_mutex);
  for (std::size_t i = 0; i < s.variants.external.size(); ++i) {
    g_external_names[kExternalVariantBase + static_cast<std::int32_t>(i)] = s.variants.external[i];
  }
}

std::int32_t NotedExternalVariantId(const std::string& name) {
  const std::lock_guard<std::mutex> lock(g_external_mutex);
  for (const auto& [id, n] : g_external_names) {
    if (n == name) return id;
  }
  return -1;
}

std::int32_t SimConfig::ExternalVariantId(const std::string& name) const {
  const auto it = std::find(variants.external.begin(), variants.external.end(), name);
  if (it == variants.external.end()) return -1;
  return kExternalVariantBase + static_cast<std::int32_t>(it - variants.external.begin());
}

const std::string* SimConfig::ExternalVariantName(std::int32_t id) const {
  const std::int32_t i = id - kExternalVariantBase;
  if (i < 0 || i >= static_cast<std::int32_t>(variants.external.size())) return nullptr;
  return &variants.external[static_cast<std::size_t>(i)];
}

std::vector<SwapAt> SimConfig::SwapSchedule() const {
  std::vector<SwapAt> out;
  for (const ScheduleEntry& e : variants.schedule) {
    const std::optional<controller::VariantKind> k = KindOf(e.variant);
    if (!k) continue;  // rejected by validation
    out.push_back({StepOf(e.t_s), *k});
  }
  for (const EventEntry& e : events) {
    std::string name;
    if (!ParseSwapAction(e.action, &name)) continue;
    const std::optional<controller::VariantKind> k = KindOf(name);
    if (k) out.push_back({StepOf(e.t_s), *k});
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const SwapAt& a, const SwapAt& b) { return a.step < b.step; });
  return out;
}

}  // namespace quadsmc::config
