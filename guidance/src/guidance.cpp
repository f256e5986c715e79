#include "quadsmc/guidance/guidance.hpp"

#include <algorithm>
#include <cmath>

namespace quadsmc::guidance {
namespace {
constexpr double kTwoPi = 6.283185307179586;

struct V2 {
  double x{0}, y{0};
};
V2 operator+(V2 a, V2 b) { return {a.x + b.x, a.y + b.y}; }
V2 operator*(double k, V2 a) { return {k * a.x, k * a.y}; }
double Cross(V2 a, V2 b) { return a.x * b.y - a.y * b.x; }
double Dot(V2 a, V2 b) { return a.x * b.x + a.y * b.y; }

/// A desired planar motion and its time derivatives: p, v = p', a = p'', j = p''', s = p''''.
struct Kinematics {
  bool has_position{false};
  V2 p, v, a, j, s;
};

/// |a| below this [m/s^2] leaves psi* undefined (CheckFlyable refuses it before a run).
constexpr double kUndefinedAccel = 1e-6;
/// Below 1e-3 m/s^2 the heading swings by up to pi within a step: undefined, not flyable.
constexpr double kFlyableAccel = 1e-3;

Kinematics SineHeading(const SineHeadingLaw& q, double t) {
  // chi = psi0 + A sin(w t); v = V T, T = (c chi, s chi), N = (-s chi, c chi), T' = chi' N,
  // N' = -chi' T:  v' = V chi' N,  v'' = V (chi'' N - chi'^2 T),
  // v''' = V ((chi''' - chi'^3) N - 3 chi' chi'' T).
  const double w = kTwoPi * q.frequency_hz;
  const double sw = std::sin(w * t);
  const double cw = std::cos(w * t);
  const double chi = q.psi0 + q.amplitude * sw;
  const double c1 = q.amplitude * w * cw;
  const double c2 = -q.amplitude * w * w * sw;
  const double c3 = -q.amplitude * w * w * w * cw;
  const V2 tt{std::cos(chi), std::sin(chi)};
  const V2 nn{-tt.y, tt.x};
  Kinematics k;
  k.v = q.speed * tt;
  k.a = (q.speed * c1) * nn;
  k.j = (q.speed * c2) * nn + (-q.speed * c1 * c1) * tt;
  k.s = (q.speed * (c3 - c1 * c1 * c1)) * nn + (-3.0 * q.speed * c1 * c2) * tt;
  return k;
}

Kinematics Orbit(const OrbitLaw& q, double t) {
  // p = c + R u(phi), phi' = W = dir V / R, u = (c, s), u' = (-s, c) = J u:
  // v = R W J u, a = -R W^2 u, j = -R W^3 J u, s = R W^4 u.
  const double w = static_cast<double>(q.direction) * q.speed / q.radius;
  const double phi = q.phase + w * t;
  const V2 u{std::cos(phi), std::sin(phi)};
  const V2 ju{-u.y, u.x};
  Kinematics k;
  k.has_position = true;
  k.p = V2{q.center_x, q.center_y} + q.radius * u;
  k.v = (q.radius * w) * ju;
  k.a = (-q.radius * w * w) * u;
  k.j = (-q.radius * w * w * w) * ju;
  k.s = (q.radius * w * w * w * w) * u;
  return k;
}

Kinematics Lemniscate(const LemniscateLaw& q, double t) {
  // x = A sin phi, y = (B/2) sin 2 phi, phi' = W.
  const double w = kTwoPi / q.period_s;
  const double phi = q.phase + w * t;
  const double s1 = std::sin(phi);
  const double c1 = std::cos(phi);
  const double s2 = std::sin(2.0 * phi);
  const double c2 = std::cos(2.0 * phi);
  const double a = q.half_width;
  const double b = 0.5 * q.height;
  Kinematics k;
  k.has_position = true;
  k.p = {q.center_x + a * s1, q.center_y + b * s2};
  k.v = {a * w * c1, 2.0 * b * w * c2};
  k.a = {-a * w * w * s1, -4.0 * b * w * w * s2};
  k.j = {-a * w * w * w * c1, -8.0 * b * w * w * w * c2};
  k.s = {a * w * w * w * w * s1, 16.0 * b * w * w * w * w * s2};
  return k;
}

Kinematics Target(const PursuitLaw& q, double t) {
  if (q.target_radius > 0) {
    OrbitLaw o;
    o.center_x = q.target_x;
    o.center_y = q.target_y;
    o.radius = q.target_radius;
    o.speed = q.target_speed;
    return Orbit(o, t);
  }
  Kinematics k;
  k.has_position = true;
  k.p = {q.target_x + q.target_vx * t, q.target_y + q.target_vy * t};
  k.v = {q.target_vx, q.target_vy};
  return k;
}

Kinematics Waypoints(const WaypointPath& path, double speed, double t) {
  // s = V t: v = V T, v' = V^2 kappa N, v'' = V^3 (kappa' N - kappa^2 T),
  // v''' = V^4 ((kappa'' - kappa^3) N - 3 kappa kappa' T)   (waypoints.hpp).
  const PathState st = path.At(speed * t);
  const V2 tt{st.cos_chi, st.sin_chi};
  const V2 nn{-tt.y, tt.x};
  const double v2 = speed * speed;
  const double k = st.kappa;
  Kinematics q;
  q.has_position = true;
  q.p = {st.x, st.y};
  q.v = speed * tt;
  q.a = (v2 * k) * nn;
  q.j = (v2 * speed * st.dkappa) * nn + (-v2 * speed * k * k) * tt;
  q.s = (v2 * v2 * (st.ddkappa - k * k * k)) * nn + (-3.0 * v2 * v2 * k * st.dkappa) * tt;
  return q;
}

Kinematics Evaluate(const GuidanceParams& p, const WaypointPath& path, double t) {
  switch (p.law) {
    case GuidanceLaw::kWaypoints:
      return Waypoints(path, p.waypoints.speed, t);
    case GuidanceLaw::kPursuit:
      return Target(p.pursuit, t);
    case GuidanceLaw::kSineHeading:
      return SineHeading(p.sine_heading, t);
    case GuidanceLaw::kOrbit:
      return Orbit(p.orbit, t);
    case GuidanceLaw::kLemniscate:
      return Lemniscate(p.lemniscate, t);
    case GuidanceLaw::kConstant:
    case GuidanceLaw::kFollow:  // its target comes with the step (Step), not from t
      break;
  }
  Kinematics k;
  k.v = {p.constant.vx, p.constant.vy};
  return k;
}

/// The flyable heading of a curved law and its derivatives (header comment). |acc| is the
/// required acceleration magnitude.
struct Heading {
  double psi{0}, rate{0}, accel{0}, acc{0};
};
Heading FlyableHeading(const Kinematics& k, double drag) {
  const V2 a = k.a + drag * k.v;
  const V2 a1 = k.j + drag * k.a;
  const V2 a2 = k.s + drag * k.j;
  Heading h;
  const double n2 = Dot(a, a);
  h.acc = std::sqrt(n2);
  if (h.acc < kUndefinedAccel) return h;  // undefined: refused by CheckFlyable
  h.psi = std::atan2(a.y, a.x);
  const double cross1 = Cross(a, a1);
  h.rate = cross1 / n2;
  h.accel = Cross(a, a2) / n2 - 2.0 * cross1 * Dot(a, a1) / (n2 * n2);
  return h;
}
}  // namespace

PathError ErrorFrom(const PathPoint& p, double x, double y) {
  const double dx = x - p.x;
  const double dy = y - p.y;
  return {p.tx * dy - p.ty * dx, p.tx * dx + p.ty * dy};
}

std::vector<FieldError> GuidanceParams::Validate() const {
  std::vector<FieldError> e;
  Require(&e, sine_heading.speed > 0, "sine_heading.speed", "> 0", sine_heading.speed);
  Require(&e, sine_heading.amplitude >= 0, "sine_heading.amplitude", ">= 0",
          sine_heading.amplitude);
  Require(&e, sine_heading.frequency_hz >= 0, "sine_heading.frequency_hz", ">= 0",
          sine_heading.frequency_hz);
  Require(&e, orbit.radius > 0, "orbit.radius", "> 0 [m]", orbit.radius);
  Require(&e, orbit.speed > 0, "orbit.speed", "> 0 [m/s]", orbit.speed);
  Require(&e, orbit.direction == 1 || orbit.direction == -1, "orbit.direction",
          "+1 (counter-clockwise) or -1 (clockwise)", orbit.direction);
  Require(&e, lemniscate.half_width > 0, "lemniscate.half_width", "> 0 [m]",
          lemniscate.half_width);
  Require(&e, lemniscate.height > 0, "lemniscate.height", "> 0 [m]", lemniscate.height);
  Require(&e, lemniscate.period_s > 0, "lemniscate.period_s", "> 0 [s]", lemniscate.period_s);
  Require(&e, limits.max_yaw_rate > 0, "limits.max_yaw_rate", "> 0 [rad/s]", limits.max_yaw_rate);
  Require(&e, limits.max_yaw_accel > 0, "limits.max_yaw_accel", "> 0 [rad/s^2]",
          limits.max_yaw_accel);
  Require(&e, limits.max_accel > 0, "limits.max_accel", "> 0 [m/s^2]", limits.max_accel);
  Require(&e, pursuit.target_radius >= 0, "pursuit.target_radius", ">= 0 [m] (0: a straight line)",
          pursuit.target_radius);
  Require(&e, pursuit.target_radius == 0 || pursuit.target_speed > 0, "pursuit.target_speed",
          "> 0 [m/s] for a circling target", pursuit.target_speed);
  Require(&e, pursuit.gain > 0, "pursuit.gain", "> 0 [1/s]", pursuit.gain);
  Require(&e, pursuit.max_closing_speed > 0, "pursuit.max_closing_speed", "> 0 [m/s]",
          pursuit.max_closing_speed);
  std::vector<FieldError> wp;
  const WaypointPath path(waypoints, &wp);
  AppendPrefixed(&e, "waypoints", wp);
  Require(&e, follow.leader >= 0, "follow.leader", ">= 0 (a vehicle index of the fleet)", follow.leader);
  Require(&e, std::isfinite(follow.back), "follow.back", "finite [m]", follow.back);
  Require(&e, std::isfinite(follow.left), "follow.left", "finite [m]", follow.left);
  Require(&e, follow.gain > 0, "follow.gain", "> 0 [1/s]", follow.gain);
  Require(&e, follow.max_closing_speed > 0, "follow.max_closing_speed", "> 0 [m/s]", follow.max_closing_speed);
  Require(&e, position_gain >= 0, "position_gain", ">= 0 [1/s]", position_gain);
  if (position_gain > 0 && law != GuidanceLaw::kOrbit && law != GuidanceLaw::kLemniscate &&
      law != GuidanceLaw::kWaypoints) {
    e.push_back({"position_gain", "must be 0 for a law without a reference position (only orbit, "
                                  "lemniscate and waypoints feed back position; got " +
                                      Num(position_gain) + ")"});
  }
  return e;
}

Guidance::Guidance(GuidanceParams params, double drag) : params_(params), drag_(drag) {
  std::vector<FieldError> e = params_.Validate();
  Require(&e, drag_ >= 0, "drag", ">= 0 [1/s] (plant.drag)", drag_);
  ThrowIfAny(e, "guidance");
  if (params_.law == GuidanceLaw::kWaypoints) path_ = WaypointPath(params_.waypoints, &e);
}

bool Guidance::FeedsBackPosition() const {
  if (params_.law == GuidanceLaw::kPursuit || params_.law == GuidanceLaw::kFollow) return true;
  return params_.position_gain > 0 &&
         (params_.law == GuidanceLaw::kOrbit || params_.law == GuidanceLaw::kLemniscate ||
          params_.law == GuidanceLaw::kWaypoints);
}

Reference Guidance::Step(const GuidanceInput& in, double dt, GuidanceState* state) const {
  return Step(in, dt, state, nullptr);
}

Reference Guidance::Step(const GuidanceInput& in, double /*dt*/, GuidanceState* /*state*/,
                         const PlantState* measured) const {
  Reference r;
  r.tick = in.tick;
  if (params_.law == GuidanceLaw::kConstant) {
    r.vx = params_.constant.vx;
    r.vy = params_.constant.vy;
    r.psi = params_.constant.psi;
    r.theta = params_.constant.theta;
    return r;
  }
  Kinematics k = Evaluate(params_, path_, in.t);
  double pursuit_gain = params_.pursuit.gain;
  double closing = params_.pursuit.max_closing_speed;
  if (params_.law == GuidanceLaw::kFollow) {  // the target: the leader's offset point (FollowLaw)
    // Without a leader (only outside a fleet, which the runners refuse: a config check, the
    // fuzzer): a target at rest where the vehicle is.
    LeaderState still;
    if (measured != nullptr) still = {measured->x, measured->y, 0.0, 0.0};
    const LeaderState& leader = in.leader != nullptr ? *in.leader : still;
    const FollowLaw& f = params_.follow;
    const V2 vl{leader.vx, leader.vy};
    const V2 al{leader.ax, leader.ay};
    const double v2 = Dot(vl, vl);
    const double speed = std::sqrt(v2);
    const V2 tt = speed > 0 ? (1.0 / speed) * vl : V2{1.0, 0.0};
    const V2 nn{-tt.y, tt.x};
    const double w = v2 > 0 ? Cross(vl, al) / v2 : 0.0;
    const V2 o = in.leader != nullptr ? (-f.back) * tt + f.left * nn : V2{0.0, 0.0};
    k = Kinematics{};
    k.has_position = true;
    k.p = V2{leader.x, leader.y} + o;
    k.v = vl + w * V2{-o.y, o.x};
    k.a = al + (-w * w) * o;
    pursuit_gain = f.gain;
    closing = f.max_closing_speed;
  }
  if (params_.law == GuidanceLaw::kPursuit || params_.law == GuidanceLaw::kFollow) {
    // v_c = v_T + sigma(K e), e = p_T - p (PursuitLaw). Without a measured state: on the target.
    struct {
      double gain, max_closing_speed;
    } const q{pursuit_gain, closing};
    V2 e{0.0, 0.0};
    V2 e_dot{0.0, 0.0};
    if (measured != nullptr) {
      e = k.p + (-1.0) * V2{measured->x, measured->y};
      e_dot = k.v + (-1.0) * V2{measured->vx, measured->vy};
    }
    const double c2 = q.max_closing_speed * q.max_closing_speed;
    const V2 u = q.gain * e;
    const V2 u_dot = q.gain * e_dot;
    // sigma = u / s, s = sqrt(1 + |u|^2 / c^2): s' = (u . u') / (c^2 s),
    // sigma' = u' / s - u s' / s^2,
    // sigma'' = u'' / s - 2 u' s' / s^2 - u s'' / s^2 + 2 u s'^2 / s^3,
    // s'' = (|u'|^2 + u . u'') / (c^2 s) - s'^2 / s, with u'' = K (a_T - v') and v' ~ v_c' (the
    // velocity loop tracks v_c); sigma''' is taken with the saturation frozen.
    const double s = std::sqrt(1.0 + Dot(u, u) / c2);
    const double s_dot = Dot(u, u_dot) / (c2 * s);
    const V2 sigma = (1.0 / s) * u;
    const V2 sigma_dot = (1.0 / s) * u_dot + (-s_dot / (s * s)) * u;
    const V2 v_c = k.v + sigma;
    const V2 a_c = k.a + sigma_dot;
    const V2 u_ddot = q.gain * (k.a + (-1.0) * a_c);
    const double s_ddot = (Dot(u_dot, u_dot) + Dot(u, u_ddot)) / (c2 * s) - s_dot * s_dot / s;
    const V2 sigma_ddot = (1.0 / s) * u_ddot + (-2.0 * s_dot / (s * s)) * u_dot +
                          (-s_ddot / (s * s) + 2.0 * s_dot * s_dot / (s * s * s)) * u;
    const V2 j_c = k.j + sigma_ddot;
    const V2 s_c = k.s + (q.gain / s) * (k.j + (-1.0) * j_c);
    k.v = v_c;
    k.a = a_c;
    k.j = j_c;
    k.s = s_c;
  } else if (measured != nullptr && FeedsBackPosition()) {
    // v_c = v* + K (p* - p) and its derivatives (header comment).
    const double gain = params_.position_gain;
    const V2 v_meas{measured->vx, measured->vy};
    const V2 v_c = k.v + gain * (k.p + (-1.0) * V2{measured->x, measured->y});
    const V2 a_c = k.a + gain * (k.v + (-1.0) * v_meas);
    const V2 j_c = k.j + gain * (k.a + (-1.0) * a_c);
    const V2 s_c = k.s + gain * (k.j + (-1.0) * j_c);
    k.v = v_c;
    k.a = a_c;
    k.j = j_c;
    k.s = s_c;
  }
  const Heading h = FlyableHeading(k, drag_);
  r.vx = k.v.x;
  r.vy = k.v.y;
  r.ax = k.a.x;
  r.ay = k.a.y;
  r.psi = h.psi;
  r.psi_rate = h.rate;
  r.psi_accel = h.accel;
  return r;
}

Feasibility Guidance::CheckReference(const Reference& r) const {
  Feasibility f;
  if (params_.law == GuidanceLaw::kConstant) return f;
  const FlyableLimits& lim = params_.limits;
  const double ax = r.ax + drag_ * r.vx;
  const double ay = r.ay + drag_ * r.vy;
  const double acc = std::sqrt(ax * ax + ay * ay);
  if (!(acc >= kFlyableAccel)) {  // NaN too
    f = {"heading undefined: |v*' + D v*| below", acc,
         kFlyableAccel};
  } else if (!(std::fabs(r.psi_rate) <= lim.max_yaw_rate)) {
    f = {"|psi*'| beyond limits.max_yaw_rate", std::fabs(r.psi_rate), lim.max_yaw_rate};
  } else if (!(std::fabs(r.psi_accel) <= lim.max_yaw_accel)) {
    f = {"|psi*''| beyond limits.max_yaw_accel", std::fabs(r.psi_accel), lim.max_yaw_accel};
  } else if (!(acc <= lim.max_accel)) {
    f = {"|v*' + D v*| beyond limits.max_accel", acc, lim.max_accel};
  }
  return f;
}

PathPoint Guidance::Path(double t) const {
  PathPoint pp;
  if (params_.law == GuidanceLaw::kWaypoints) {  // the tangent is the path's own (speed > 0)
    const PathState st = path_.At(params_.waypoints.speed * t);
    pp = {true, st.x, st.y, st.cos_chi, st.sin_chi, st.kappa == 0.0};
    return pp;
  }
  const Kinematics k = Evaluate(params_, path_, t);
  if (!k.has_position) return pp;
  const double speed = std::hypot(k.v.x, k.v.y);
  pp.valid = speed > 0.0;
  pp.x = k.p.x;
  pp.y = k.p.y;
  if (pp.valid) {
    pp.tx = k.v.x / speed;
    pp.ty = k.v.y / speed;
  }
  return pp;
}

std::vector<FieldError> Guidance::CheckFlyable(double duration_s, double dt) const {
  std::vector<FieldError> e;
  const FlyableLimits& lim = params_.limits;
  if (params_.law == GuidanceLaw::kConstant) {
    const ConstantLaw& c = params_.constant;
    // Required acceleration D v*: its lateral part in the psi* frame must vanish.
    const double lateral = drag_ * (std::cos(c.psi) * c.vy - std::sin(c.psi) * c.vx);
    if (std::fabs(lateral) > 1e-9) {
      e.push_back({"constant.psi",
                   "not flyable with plant.drag = " + Num(drag_) +
                       ": straight flight against drag needs psi* = atan2(vy, vx) = " +
                       Num(std::atan2(c.vy, c.vx)) + " (got " + Num(c.psi) + ")"});
    }
    const double need = drag_ * std::hypot(c.vx, c.vy);
    Require(&e, need <= lim.max_accel, "constant",
            "within limits.max_accel = " + Num(lim.max_accel) + " m/s^2 (drag D V)", need);
    return e;
  }
  if (params_.law == GuidanceLaw::kFollow) {  // its target is the leader's flight: no nominal check
    if (!(drag_ > 0)) {
      e.push_back({"follow", "needs plant.drag > 0: on station a follower needs no acceleration, so without "
                             "drag its heading is undefined (docs/guidance.md)"});
    }
    return e;
  }
  if (!(dt > 0) || !(duration_s >= 0)) return e;
  const char* law = params_.law == GuidanceLaw::kOrbit        ? "orbit"
                    : params_.law == GuidanceLaw::kLemniscate ? "lemniscate"
                    : params_.law == GuidanceLaw::kPursuit    ? "pursuit"
                    : params_.law == GuidanceLaw::kWaypoints  ? "waypoints"
                                                              : "sine_heading";
  const auto steps = static_cast<long long>(std::llround(duration_s / dt));
  bool undefined = false;
  bool rate = false;
  bool accel = false;
  bool big = false;
  for (long long i = 0; i <= steps; ++i) {
    const double t = static_cast<double>(i) * dt;
    const Heading h = FlyableHeading(Evaluate(params_, path_, t), drag_);
    if (!undefined && h.acc < kFlyableAccel) {
      undefined = true;
      e.push_back({law, "heading undefined at t = " + Num(t) +
                            " s: the required acceleration v*' + D v* vanishes (" + Num(h.acc) +
                            " m/s^2) so psi* would jump; set plant.drag > 0 (D v* then sets "
                            "the heading on straight parts)"});
    }
    if (undefined) continue;
    if (!rate && std::fabs(h.rate) > lim.max_yaw_rate) {
      rate = true;
      e.push_back({law, "needs |psi*'| = " + Num(std::fabs(h.rate)) + " rad/s at t = " + Num(t) +
                            " s, beyond limits.max_yaw_rate = " + Num(lim.max_yaw_rate)});
    }
    if (!accel && std::fabs(h.accel) > lim.max_yaw_accel) {
      accel = true;
      e.push_back({law, "needs |psi*''| = " + Num(std::fabs(h.accel)) + " rad/s^2 at t = " +
                            Num(t) + " s, beyond limits.max_yaw_accel = " +
                            Num(lim.max_yaw_accel)});
    }
    if (!big && h.acc > lim.max_accel) {
      big = true;
      e.push_back({law, "needs |v*' + D v*| = " + Num(h.acc) + " m/s^2 at t = " + Num(t) +
                            " s, beyond limits.max_accel = " + Num(lim.max_accel)});
    }
  }
  return e;
}

}  // namespace quadsmc::guidance
