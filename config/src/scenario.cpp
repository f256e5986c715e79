#include "quadsmc/config/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <algorithm>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <type_traits>

#include "quadsmc/controller/chained.hpp"

namespace quadsmc::app {
namespace {

/// Where each key path came from, and the problems found so far.
struct Context {
  std::string file;
  std::map<std::string, std::string> overrides;  // path -> "--set path=value"
  std::map<std::string, std::string> where;      // path -> "file:line:col" or "--set ..."
  std::vector<std::string> errors;

  std::string Origin(const std::string& path, const YAML::Mark& mark) const {
    for (const auto& [p, text] : overrides) {
      if (path == p || path.rfind(p + ".", 0) == 0) return text;
    }
    if (mark.is_null()) return file;
    return file + ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
  }
  void Error(const std::string& path, const YAML::Mark& mark, const std::string& msg) {
    errors.push_back(Origin(path, mark) + ": " + path + ": " + msg);
  }
  /// Location of a validated value: its own entry, else the nearest recorded parent.
  std::string Locate(std::string path) const {
    while (true) {
      auto it = where.find(path);
      if (it != where.end()) return it->second;
      const std::size_t dot = path.rfind('.');
      if (dot == std::string::npos) return file;
      path.resize(dot);
    }
  }
};

std::string Join(const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; }

template <class T, class = void>
struct HasVisit : std::false_type {};
template <class T>
struct HasVisit<T, std::void_t<decltype(&T::template Visit<struct Probe>)>> : std::true_type {};

template <class T>
void Decode(const YAML::Node& n, const std::string& path, T& v, Context* ctx);
template <class T>
void DecodeSeq(const YAML::Node& n, const std::string& path, std::vector<T>& v, Context* ctx);
template <class T, std::size_t N>
void DecodeSeq(const YAML::Node& n, const std::string& path, std::array<T, N>& v, Context* ctx);

/// Strict map reader: every visited key must exist, every existing key must be visited.
class Reader {
 public:
  Reader(const YAML::Node& node, std::string path, Context* ctx)
      : node_(node), path_(std::move(path)), ctx_(ctx) {}

  template <class T>
  void operator()(const char* key, T& v) {
    const YAML::Node child = Child(key);
    if (child) Decode(child, Join(path_, key), v, ctx_);
  }

  template <class E, std::size_t N>
  void Enum(const char* key, E& v, const EnumName<E> (&table)[N]) {
    const YAML::Node child = Child(key);
    if (!child) return;
    const std::string path = Join(path_, key);
    std::string text;
    std::string names;
    if (child.IsScalar()) text = child.Scalar();
    for (std::size_t i = 0; i < N; ++i) {
      if (text == table[i].name) {
        v = table[i].value;
        return;
      }
      names += (i ? ", " : "") + std::string(table[i].name);
    }
    ctx_->Error(path, child.Mark(), "must be one of " + names + " (got '" + text + "')");
  }

  void Finish() {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      const std::string key = it->first.Scalar();
      if (seen_.count(key) == 0) {
        ctx_->Error(Join(path_, key), it->first.Mark(), "unknown key");
      }
    }
  }

 private:
  YAML::Node Child(const char* key) {
    seen_.insert(key);
    const std::string path = Join(path_, key);
    const YAML::Node& cnode = node_;
    YAML::Node child = cnode[key];
    if (!child || child.IsNull()) {
      ctx_->Error(path, node_.Mark(), child ? "value is empty" : "missing key");
      return YAML::Node(YAML::NodeType::Undefined);
    }
    ctx_->where[path] = ctx_->Origin(path, child.Mark());
    return child;
  }

  YAML::Node node_;
  std::string path_;
  Context* ctx_;
  std::set<std::string> seen_;
};

template <class T>
const char* TypeName() {
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  if constexpr (std::is_floating_point_v<T>) return "a number";
  if constexpr (std::is_integral_v<T>) return "an integer";
  return "a string";
}

template <class T>
void Decode(const YAML::Node& n, const std::string& path, T& v, Context* ctx) {
  if constexpr (HasVisit<T>::value) {
    if (!n.IsMap()) {
      ctx->Error(path, n.Mark(), "expected a mapping");
      return;
    }
    Reader r(n, path, ctx);
    v.Visit(r);
    r.Finish();
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!n.IsScalar()) {
      ctx->Error(path, n.Mark(), "expected a string");
      return;
    }
    v = n.Scalar();
  } else if constexpr (std::is_arithmetic_v<T>) {
    T out{};
    bool ok = n.IsScalar() && YAML::convert<T>::decode(n, out);
    if constexpr (std::is_floating_point_v<T>) ok = ok && std::isfinite(out);
    if (!ok) {
      const std::string got = n.IsScalar() ? "'" + n.Scalar() + "'" : "a collection";
      ctx->Error(path, n.Mark(), std::string("expected ") + TypeName<T>() + " (got " + got + ")");
      return;
    }
    v = out;
  } else {
    DecodeSeq(n, path, v, ctx);
  }
}

template <class T>
void DecodeSeq(const YAML::Node& n, const std::string& path, std::vector<T>& v, Context* ctx) {
  if (!n.IsSequence()) {
    ctx->Error(path, n.Mark(), "expected a list (use [] for none)");
    return;
  }
  v.assign(n.size(), T{});
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string p = path + "." + std::to_string(i);
    ctx->where[p] = ctx->Origin(p, n[i].Mark());
    Decode(n[i], p, v[i], ctx);
  }
}

template <class T, std::size_t N>
void DecodeSeq(const YAML::Node& n, const std::string& path, std::array<T, N>& v, Context* ctx) {
  if (!n.IsSequence() || n.size() != N) {
    ctx->Error(path, n.Mark(), "expected a list of " + std::to_string(N) + " values");
    return;
  }
  for (std::size_t i = 0; i < N; ++i) Decode(n[i], path + "." + std::to_string(i), v[i], ctx);
}

/// The root document: one block per component.
struct Root {
  Scenario* s;
  template <class A>
  void Visit(A& a) {
    a("scenario", s->scenario);
    a("plant", s->plant);
    a("initial", s->initial);
    a("guidance", s->guidance);
    a("disturbance", s->disturbance);
    a("controller", s->controller);
    a("monitor", s->monitor);
    a("variants", s->variants);
    a("dds", s->dds);
    a("security", s->security);
    a("hosts", s->hosts);
    a("placement", s->placement);
  }
};

void ApplyOverride(YAML::Node* root, const std::string& text, Context* ctx) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    ctx->errors.push_back("--set " + text + ": expected key.path=value");
    return;
  }
  const std::string path = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    ctx->errors.push_back("--set " + text + ": " + path + ": cannot parse value: " + e.msg);
    return;
  }
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) parts.push_back(p);
  YAML::Node cur;
  cur.reset(*root);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    YAML::Node next;
    if (cur.IsSequence()) {
      char* end = nullptr;
      const long idx = std::strtol(parts[i].c_str(), &end, 10);
      if (*end != '\0' || idx < 0 || static_cast<std::size_t>(idx) >= cur.size()) {
        ctx->errors.push_back("--set " + text + ": " + path + ": no element '" + parts[i] + "'");
        return;
      }
      next.reset(cur[static_cast<std::size_t>(idx)]);
    } else if (cur.IsMap() || !cur.IsDefined() || cur.IsNull()) {
      next.reset(cur[parts[i]]);
    } else {
      ctx->errors.push_back("--set " + text + ": " + path + ": '" + parts[i] +
                            "' is not a mapping (cannot set a key inside a scalar)");
      return;
    }
    cur.reset(next);
  }
  if (cur.IsDefined() && !cur.IsNull() && !cur.IsMap() && !cur.IsSequence()) {
    ctx->errors.push_back("--set " + text + ": " + path + ": the parent of '" + parts.back() +
                          "' is a scalar, not a mapping");
    return;
  }
  if (cur.IsSequence()) {
    char* end = nullptr;
    const long idx = std::strtol(parts.back().c_str(), &end, 10);
    if (*end != '\0' || idx < 0 || static_cast<std::size_t>(idx) >= cur.size()) {
      ctx->errors.push_back("--set " + text + ": " + path + ": no element '" + parts.back() + "'");
      return;
    }
    cur[static_cast<std::size_t>(idx)] = parsed;
  } else {
    cur[parts.back()] = parsed;
  }
  ctx->overrides[path] = "--set " + text;
}

std::string Fnv1a64(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string UnknownVariant(const std::string& name) {
  return "must be one of " + controller::VariantNameList() + " (got '" + name + "')";
}

/// Names known, standbys distinct from each other and from `initial`, schedule times inside the
/// run on whole steps and strictly increasing, no swap to the variant already active.
void ValidateVariants(const Scenario& s, std::vector<FieldError>* e) {
  const VariantsBlock& v = s.variants;
  AppendPrefixed(e, "variants", v.params.Validate());
  std::map<controller::VariantKind, std::string> where;  // kind -> the key that made it hot
  where[v.initial] = "variants.initial";
  for (std::size_t i = 0; i < v.standbys.size(); ++i) {
    const std::string path = "variants.standbys." + std::to_string(i);
    const std::optional<controller::VariantKind> k = controller::ParseVariant(v.standbys[i]);
    if (!k) {
      e->push_back({path, UnknownVariant(v.standbys[i])});
    } else if (where.count(*k) != 0) {
      e->push_back({path, v.standbys[i] + " is already hot (" + where[*k] + ")"});
    } else {
      where[*k] = path;
    }
  }
  const ScenarioBlock& b = s.scenario;
  const bool timing_ok = b.tick_ns > 0 && b.duration_s > 0;
  controller::VariantKind active = v.initial;
  std::string active_from = "variants.initial";
  double t_prev = 0.0;
  for (std::size_t i = 0; i < v.schedule.size(); ++i) {
    const ScheduleEntry& se = v.schedule[i];
    const std::string path = "variants.schedule." + std::to_string(i);
    if (!(se.t_s > 0 && se.t_s <= b.duration_s)) {
      e->push_back({path + ".t_s", "must be inside the run (0, duration_s = " + Num(b.duration_s) +
                                       "] (got " + Num(se.t_s) + ")"});
    } else if (timing_ok) {
      const double steps = se.t_s * 1e9 / static_cast<double>(b.tick_ns);
      Require(e, std::fabs(steps - std::round(steps)) < 1e-6, path + ".t_s",
              "a whole number of tick_ns steps", se.t_s);
    }
    if (i > 0 && !(se.t_s > t_prev)) {
      e->push_back({path + ".t_s", "must be after the previous swap's t_s = " + Num(t_prev) +
                                       " (got " + Num(se.t_s) + ")"});
    }
    t_prev = se.t_s;
    const std::optional<controller::VariantKind> k = controller::ParseVariant(se.variant);
    if (!k) {
      e->push_back({path + ".variant", UnknownVariant(se.variant)});
      continue;
    }
    if (*k == active) {
      e->push_back({path + ".variant", se.variant + " is already active then (" + active_from +
                                           ")"});
    }
    active = *k;
    active_from = path;
  }
}

bool IsIpv4(const std::string& text) {
  int parts = 0;
  std::size_t i = 0;
  while (i <= text.size()) {
    std::size_t j = i;
    while (j < text.size() && text[j] >= '0' && text[j] <= '9') ++j;
    if (j == i || j - i > 3 || std::stoi(text.substr(i, j - i)) > 255) return false;
    ++parts;
    if (j == text.size()) break;
    if (text[j] != '.') return false;
    i = j + 1;
  }
  return parts == 4;
}

/// hosts: names and addresses unique, addresses IPv4; placement: known hosts, every hot
/// variant placed exactly once and nothing else. With hosts: [] the placement must be empty.
void ValidateHosts(const Scenario& s, std::vector<FieldError>* e) {
  const PlacementBlock& p = s.placement;
  const std::pair<const char*, const std::string*> roles[] = {
      {"plant", &p.plant}, {"guidance", &p.guidance}, {"disturbance", &p.disturbance},
      {"monitor", &p.monitor}};
  if (s.hosts.empty()) {
    for (const auto& [key, value] : roles) {
      if (!value->empty()) {
        e->push_back({std::string("placement.") + key,
                      "must be \"\" with hosts: [] (everything runs on this machine); got '" +
                          *value + "'"});
      }
    }
    if (!p.controllers.empty()) {
      e->push_back({"placement.controllers", "must be [] with hosts: [] (got " +
                                                 std::to_string(p.controllers.size()) +
                                                 " entries)"});
    }
    return;
  }
  std::map<std::string, std::string> names;      // name -> path
  std::map<std::string, std::string> addresses;  // address -> path
  for (std::size_t i = 0; i < s.hosts.size(); ++i) {
    const HostEntry& h = s.hosts[i];
    const std::string path = "hosts." + std::to_string(i);
    if (h.name.empty() || h.name.size() > 31 ||
        h.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") !=
            std::string::npos) {
      e->push_back({path + ".name", "1 to 31 characters of [A-Za-z0-9_-] (got '" + h.name + "')"});
    } else if (names.count(h.name) != 0) {
      e->push_back({path + ".name", "duplicate host name '" + h.name + "' (" + names[h.name] + ")"});
    } else {
      names[h.name] = path;
    }
    if (!IsIpv4(h.address)) {
      e->push_back({path + ".address", "an IPv4 address like 192.168.1.10 (got '" + h.address + "')"});
    } else if (addresses.count(h.address) != 0) {
      e->push_back({path + ".address", "duplicate address " + h.address + " (" +
                                           addresses[h.address] + ")"});
    } else {
      addresses[h.address] = path;
    }
    if (h.interface.size() > 15 || h.interface.find_first_of(" \t<>&\"'/") != std::string::npos) {
      e->push_back({path + ".interface", "a network interface name of at most 15 characters, or \"\" "
                                         "(got '" + h.interface + "')"});
    }
  }
  auto known = [&](const std::string& path, const std::string& host) {
    if (names.count(host) != 0) return;
    std::string list;
    for (const auto& [n, unused] : names) list += (list.empty() ? "" : ", ") + n;
    e->push_back({path, "unknown host '" + host + "' (hosts: " + list + ")"});
  };
  for (const auto& [key, value] : roles) known(std::string("placement.") + key, *value);
  const std::vector<controller::VariantKind> hot = s.HotVariants();
  std::map<controller::VariantKind, std::string> placed;
  for (std::size_t i = 0; i < p.controllers.size(); ++i) {
    const ControllerPlacement& c = p.controllers[i];
    const std::string path = "placement.controllers." + std::to_string(i);
    known(path + ".host", c.host);
    const std::optional<controller::VariantKind> k = controller::ParseVariant(c.variant);
    if (!k) {
      e->push_back({path + ".variant", UnknownVariant(c.variant)});
    } else if (std::find(hot.begin(), hot.end(), *k) == hot.end()) {
      e->push_back({path + ".variant", c.variant +
                                           " is not hot (variants.initial, variants.standbys or "
                                           "variants.schedule): nothing would run it"});
    } else if (placed.count(*k) != 0) {
      e->push_back({path + ".variant", c.variant + " is already placed (" + placed[*k] + ")"});
    } else {
      placed[*k] = path;
    }
  }
  for (const controller::VariantKind k : hot) {
    if (placed.count(k) == 0) {
      e->push_back({"placement.controllers",
                    std::string("hot variant ") + controller::VariantName(k) +
                        " has no host: add {variant: " + controller::VariantName(k) +
                        ", host: NAME}"});
    }
  }
}

void Validate(const Scenario& s, Context* ctx) {
  std::vector<FieldError> e;
  AppendPrefixed(&e, "plant", s.plant.Validate());
  AppendPrefixed(&e, "guidance", s.guidance.Validate());
  AppendPrefixed(&e, "disturbance", s.disturbance.Validate());
  AppendPrefixed(&e, "controller", s.controller.Validate());
  AppendPrefixed(&e, "monitor", s.monitor.Validate());
  const ScenarioBlock& b = s.scenario;
  Require(&e, b.tick_ns > 0, "scenario.tick_ns", "> 0 (the step dt)", b.tick_ns);
  Require(&e, b.duration_s > 0, "scenario.duration_s", "> 0", b.duration_s);
  Require(&e, b.speed_factor > 0, "scenario.speed_factor", "> 0", b.speed_factor);
  Require(&e, b.vehicle_id >= 0, "scenario.vehicle_id", ">= 0", b.vehicle_id);
  Require(&e, s.dds.domain >= 0 && s.dds.domain <= 230, "dds.domain", "in [0, 230]", s.dds.domain);
  Require(&e, s.dds.window >= 256 && s.dds.window <= 100000, "dds.window", "in [256, 100000]",
          s.dds.window);
  Require(&e, s.dds.watchdog_s > 0, "dds.watchdog_s", "> 0", s.dds.watchdog_s);
  Require(&e, s.dds.discovery_timeout_s > 0, "dds.discovery_timeout_s", "> 0",
          s.dds.discovery_timeout_s);
  if (s.dds.discovery != "unicast" && s.dds.discovery != "multicast") {
    e.push_back({"dds.discovery", "must be unicast or multicast (got '" + s.dds.discovery + "')"});
  }
  Require(&e, s.dds.failover_timeout_s > 0 && s.dds.failover_timeout_s < s.dds.watchdog_s,
          "dds.failover_timeout_s", "in (0, dds.watchdog_s)", s.dds.failover_timeout_s);
  Require(&e, s.dds.invalid_hold_steps >= 0, "dds.invalid_hold_steps", ">= 0",
          s.dds.invalid_hold_steps);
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
  ValidateHosts(s, &e);
  for (const FieldError& fe : e) ctx->errors.push_back(ctx->Locate(fe.path) + ": " + fe.path +
                                                        ": " + fe.message);
}

}  // namespace

Tick Scenario::last_tick() const {
  return static_cast<Tick>(std::llround(scenario.duration_s * 1e9 /
                                        static_cast<double>(scenario.tick_ns)));
}

controller::VehicleConstants Scenario::vehicle() const {
  controller::VehicleConstants v;
  v.mass = plant.mass;
  v.iy = plant.iy;
  v.iz = plant.iz;
  v.gravity = plant.gravity;
  v.yaw_through_tau4 = plant.model == plant::PlantModel::kLevelD;
  v.drag = plant.drag;
  return v;
}

PlantState Scenario::InitialPlantState() const {
  const guidance::Guidance g(guidance, plant.drag);
  guidance::GuidanceState gs;
  PlantState p;
  p.tick = 0;
  p.x = initial.position[0];
  p.y = initial.position[1];
  p.z = initial.position[2];
  Reference r0 = g.Step({0, TimeOf(0)}, dt(), &gs);
  if (g.FeedsBackPosition()) {
    // The x1, x2 of `initial` are relative to the commanded v_c = v* + K (p* - p), which depends
    // on the position only; evaluate it at the initial position moving at v_c (two passes).
    for (int pass = 0; pass < 2; ++pass) {
      p.vx = r0.vx;
      p.vy = r0.vy;
      r0 = g.Step({0, TimeOf(0)}, dt(), &gs, &p);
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

std::vector<controller::VariantKind> Scenario::HotVariants() const {
  std::vector<controller::VariantKind> hot{variants.initial};
  auto add = [&hot](const std::string& name) {
    const std::optional<controller::VariantKind> k = controller::ParseVariant(name);
    if (k && std::find(hot.begin(), hot.end(), *k) == hot.end()) hot.push_back(*k);
  };
  for (const std::string& n : variants.standbys) add(n);
  for (const ScheduleEntry& e : variants.schedule) add(e.variant);
  return hot;
}

std::string VariantNameOfId(std::int32_t id) {
  const auto kind = controller::VariantFromId(id);
  return kind ? std::string(controller::VariantName(*kind)) : "variant " + std::to_string(id);
}

const HostEntry* Scenario::HostNamed(const std::string& name) const {
  for (const HostEntry& h : hosts) {
    if (h.name == name) return &h;
  }
  return nullptr;
}

std::vector<SwapAt> Scenario::SwapSchedule() const {
  std::vector<SwapAt> out;
  for (const ScheduleEntry& e : variants.schedule) {
    const std::optional<controller::VariantKind> k = controller::ParseVariant(e.variant);
    if (!k) continue;  // rejected by validation
    out.push_back({static_cast<Tick>(std::llround(e.t_s * 1e9 /
                                                  static_cast<double>(scenario.tick_ns))),
                   *k});
  }
  return out;
}

namespace {
/// One error line as printed: control characters (from a key, a value or a --set text) are shown
/// as \xNN so they cannot corrupt the terminal or split the line.
std::string Printable(const std::string& line) {
  std::string out;
  out.reserve(line.size());
  for (const char ch : line) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out;
}
}  // namespace

Scenario LoadScenario(const std::string& path, const std::vector<std::string>& overrides) {
  Context ctx;
  ctx.file = path;
  YAML::Node root;
  try {
    std::ifstream in(path);
    if (!in) throw ConfigError(Printable(path + ": cannot open file") + "\n");
    root = YAML::Load(in);
  } catch (const YAML::Exception& e) {
    throw ConfigError(Printable(path + ":" + std::to_string(e.mark.line + 1) + ":" +
                                std::to_string(e.mark.column + 1) + ": YAML syntax error: " + e.msg) +
                      "\n");
  }
  try {
    for (const std::string& o : overrides) ApplyOverride(&root, o, &ctx);
  } catch (const YAML::Exception& e) {  // found by fuzz_scenario: never let yaml-cpp escape
    ctx.errors.push_back("--set: " + e.msg);
  }
  Scenario s;
  s.source = path;
  if (ctx.errors.empty()) {
    Root r{&s};
    try {
      Decode(root, "", r, &ctx);
    } catch (const YAML::Exception& e) {
      ctx.errors.push_back(path + ": " + e.msg);
    }
  }
  if (ctx.errors.empty()) Validate(s, &ctx);
  if (!ctx.errors.empty()) {
    std::string all;
    for (const std::string& e : ctx.errors) all += Printable(e) + "\n";
    throw ConfigError(all);
  }
  s.disturbance.seed = s.scenario.random_seed;
  YAML::Emitter em;
  em << root;
  s.effective_yaml = em.c_str();
  s.config_hash = Fnv1a64(s.effective_yaml);
  return s;
}

}  // namespace quadsmc::app
