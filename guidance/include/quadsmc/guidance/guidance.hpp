#pragma once
/// Guidance laws: the reference (x_dot*, y_dot*, psi* and their derivatives) as a pure function of
/// simulated time. Equations, derivations and the feasibility rule: docs/guidance.md.
///
///  - constant (the paper's Section V law): x_dot* = vx, y_dot* = vy, psi* = psi, theta* = theta,
///    for any heading. With plant drag D > 0 the constant velocity needs u1 = D V along the course,
///    so psi* must be the course atan2(vy, vx) (checked).
///  - the curved laws give a desired velocity v*(t) and its derivatives; the heading is made
///    flyable: psi* is the direction of the required horizontal acceleration
///        a = v*' + D v*,   psi* = atan2(a_y, a_x),
///        psi*'  = (a x a') / |a|^2,
///        psi*'' = (a x a'') / |a|^2 - 2 (a x a')(a . a') / |a|^4        (x: planar cross product)
///    so that R(psi*)^T a has no lateral part: at zero error u1 = |a| along the heading flies it.
///      sine_heading: course chi = psi0 + A sin(2 pi f t) at speed V (v* = V (cos chi, sin chi));
///      orbit:        p* = c + R (cos phi, sin phi), phi = phase + dir (V / R) t (a loiter circle);
///      lemniscate:   p* = c + (A sin phi, (B/2) sin 2 phi), phi = phase + 2 pi t / T (figure 8;
///                    the turn rate changes sign at the crossing).
///      waypoints:    a polygon with curvature-continuous turns flown at speed V (waypoints.hpp).
///    Where |a| vanishes (D = 0 and no curvature) psi* is undefined and would jump by pi: such a
///    reference is refused by CheckFlyable, which samples the whole run (a pure function of t).
/// Position feedback (orbit, lemniscate, waypoints with position_gain K > 0): the commanded
/// velocity is
///        v_c = v* + K (p* - p),   v_c' = v*' + K (v* - v)          (p, v measured)
/// and the heading is made flyable from a_c = v_c' + D v_c; its derivatives use v' ~ v_c' (the
/// velocity loop tracks v_c): v_c'' ~ v*'' + K (v*' - v_c'), v_c''' ~ v*''' + K (v*'' - v_c'').
/// Then (p* - p)' = -K (p* - p) + (v_c - v): the position error decays at the rate K.
/// Such a law needs the PlantState of the step: the in-process runner passes it, and the guidance
/// node then answers each PlantState(k) with Reference(k) (FeedsBackPosition), so the lockstep
/// trace still equals the in-process one. With K = 0 the reference is a function of the tick only
/// and the node publishes ahead of the plant.
#include <vector>

#include "quadsmc/config.hpp"
#include "quadsmc/guidance/waypoints.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::guidance {

enum class GuidanceLaw { kConstant, kSineHeading, kOrbit, kLemniscate, kPursuit, kWaypoints, kFollow };

struct ConstantLaw {
  double vx{1.5707963267948966};  // x_dot* [m/s]
  double vy{0.0};                 // y_dot* [m/s]
  double psi{0.0};                // psi* [rad]
  double theta{0.0};              // theta* [rad]
  template <class A>
  void Visit(A& a) {
    a("vx", vx);
    a("vy", vy);
    a("psi", psi);
    a("theta", theta);
  }
};

struct SineHeadingLaw {
  double speed{1.0};          // V [m/s], > 0
  double psi0{0.0};           // mean course [rad]
  double amplitude{0.3};      // A [rad], >= 0
  double frequency_hz{0.05};  // f [Hz], >= 0
  template <class A>
  void Visit(A& a) {
    a("speed", speed);
    a("psi0", psi0);
    a("amplitude", amplitude);
    a("frequency_hz", frequency_hz);
  }
};

struct OrbitLaw {
  double center_x{0.0};  // [m]
  double center_y{0.0};  // [m]
  double radius{10.0};   // R [m], > 0
  double speed{2.0};     // V [m/s], > 0
  int direction{1};      // +1 counter-clockwise (left turns), -1 clockwise
  double phase{0.0};     // polar angle of p*(0) about the centre [rad]
  template <class A>
  void Visit(A& a) {
    a("center_x", center_x);
    a("center_y", center_y);
    a("radius", radius);
    a("speed", speed);
    a("direction", direction);
    a("phase", phase);
  }
};

struct LemniscateLaw {
  double center_x{0.0};  // [m]
  double center_y{0.0};  // [m]
  double half_width{8.0};  // A [m], > 0
  double height{8.0};      // B [m], > 0: y* spans [-B/2, B/2]
  double period_s{30.0};   // T [s], > 0
  double phase{0.0};       // phi(0) [rad]
  template <class A>
  void Visit(A& a) {
    a("center_x", center_x);
    a("center_y", center_y);
    a("half_width", half_width);
    a("height", height);
    a("period_s", period_s);
    a("phase", phase);
  }
};

/// Pursuit of a moving target p_T(t) (a straight line at constant velocity, or a circle when
/// target_radius > 0), by a saturated pursuit law with target-velocity feed-forward:
///   v_c = v_T + sigma(K (p_T - p)),  sigma(u) = u / sqrt(1 + |u|^2 / c^2)  (|sigma| < c)
/// so the closing speed is at most c and the range decays at K when close. Always feeds back
/// position. Capture (range <= capture radius) is judged by monitor.capture.
struct PursuitLaw {
  double target_x{20.0};    // line: p_T(0); circle: centre [m]
  double target_y{10.0};
  double target_vx{1.0};    // line: constant target velocity [m/s]
  double target_vy{0.0};
  double target_radius{0.0};  // > 0: the target circles (target_x, target_y) at this radius [m]
  double target_speed{1.0};   // circle: target speed [m/s], counter-clockwise from angle 0
  double gain{1.0};           // K [1/s], > 0
  double max_closing_speed{2.0};  // c [m/s], > 0
  template <class A>
  void Visit(A& a) {
    a("target_x", target_x);
    a("target_y", target_y);
    a("target_vx", target_vx);
    a("target_vy", target_vy);
    a("target_radius", target_radius);
    a("target_speed", target_speed);
    a("gain", gain);
    a("max_closing_speed", max_closing_speed);
  }
};

/// Following another vehicle of a fleet (docs/fleet.md): the pursuit law above with the target at
/// the leader's position of the same step, `back` metres behind it along its course and `left`
/// metres to its left, turning with it:
///   o = -back T + left N,  p_T = p_L + o,  v_T = v_L + w J o,  a_T = a_L - w^2 o,
///   T = v_L / |v_L|, N = J T (T turned by +90 deg), w = (v_L x a_L) / |v_L|^2 (its turn rate)
/// (the target's jerk and snap taken as zero: the feedback absorbs them). Flies only
/// in a fleet, whose runner gives the leader's state (GuidanceInput::leader); needs plant.drag > 0
/// (on station the follower needs no acceleration, so without drag its heading is undefined).
struct FollowLaw {
  int leader{0};                  // the leader's index in the fleet (fleet.vehicles: index)
  double back{5.0};               // [m] behind the leader along its course
  double left{0.0};               // [m] to the leader's left
  double gain{1.0};               // K [1/s], > 0
  double max_closing_speed{2.0};  // c [m/s], > 0
  template <class A>
  void Visit(A& a) {
    a("leader", leader);
    a("back", back);
    a("left", left);
    a("gain", gain);
    a("max_closing_speed", max_closing_speed);
  }
};

/// What the vehicle can fly; CheckFlyable refuses a reference beyond them.
struct FlyableLimits {
  double max_yaw_rate{3.0};    // |psi*'| [rad/s], > 0
  double max_yaw_accel{20.0};  // |psi*''| [rad/s^2], > 0
  double max_accel{20.0};      // |v*' + D v*| [m/s^2], > 0
  template <class A>
  void Visit(A& a) {
    a("max_yaw_rate", max_yaw_rate);
    a("max_yaw_accel", max_yaw_accel);
    a("max_accel", max_accel);
  }
};

struct GuidanceParams {
  GuidanceLaw law{GuidanceLaw::kConstant};
  ConstantLaw constant;
  SineHeadingLaw sine_heading;
  OrbitLaw orbit;
  LemniscateLaw lemniscate;
  PursuitLaw pursuit;
  WaypointsLaw waypoints;
  FollowLaw follow;
  FlyableLimits limits;
  double position_gain{0.0};  // K [1/s] >= 0: position feedback of orbit / lemniscate / waypoints
  template <class A>
  void Visit(A& a) {
    static constexpr EnumName<GuidanceLaw> kLaws[] = {{"constant", GuidanceLaw::kConstant},
                                                      {"sine_heading", GuidanceLaw::kSineHeading},
                                                      {"orbit", GuidanceLaw::kOrbit},
                                                      {"lemniscate", GuidanceLaw::kLemniscate},
                                                      {"pursuit", GuidanceLaw::kPursuit},
                                                      {"waypoints", GuidanceLaw::kWaypoints},
                                                      {"follow", GuidanceLaw::kFollow}};
    a.Enum("law", law, kLaws);
    a("constant", constant);
    a("sine_heading", sine_heading);
    a("orbit", orbit);
    a("lemniscate", lemniscate);
    a("pursuit", pursuit);
    a("waypoints", waypoints);
    a("follow", follow);
    a("limits", limits);
    a("position_gain", position_gain);
  }
  [[nodiscard]] std::vector<FieldError> Validate() const;
};

/// The leader's state at the step (the follow law, in a fleet).
struct LeaderState {
  double x{0}, y{0};    // its position [m]
  double vx{0}, vy{0};  // its commanded velocity (its Reference: smooth, unlike the flown one) [m/s]
  double ax{0}, ay{0};  // its commanded acceleration [m/s^2]
};
struct GuidanceInput {
  Tick tick{0};
  double t{0};  // simulated time of the tick [s]
  const LeaderState* leader{nullptr};  // the follow law: its leader now (null for every other law)
};
struct GuidanceState {};  // the laws are stateless; kept for the common Step shape

/// The reference point of a path law at one instant (for the path metrics and figures).
struct PathPoint {
  bool valid{false};      // false: the law has no reference position (constant, sine_heading)
  double x{0}, y{0};      // p*(t) in W [m] (pursuit: the target)
  double tx{1}, ty{0};    // unit tangent of the path at p*(t)
  bool straight{false};   // on a straight leg of a waypoint path (curvature 0)
};

/// Signed lateral (cross-track) error of (x, y) from the reference point, positive to the left of
/// the tangent [m], and the along-track error [m].
struct PathError {
  double cross{0};
  double along{0};
};
[[nodiscard]] PathError ErrorFrom(const PathPoint& p, double x, double y);

/// The run-time feasibility of one computed reference (docs/guidance.md section 3): under
/// position feedback the commanded reference depends on the measured state, so CheckFlyable
/// (nominal, before the run) cannot see it. `rule` is nullptr when it is flyable.
struct Feasibility {
  const char* rule{nullptr};  // e.g. "|psi*'| beyond limits.max_yaw_rate"
  double value{0};            // the offending magnitude
  double limit{0};            // the bound it broke (the undefined-heading threshold for |a|)
};

class Guidance {
 public:
  /// `drag` is the plant's linear drag D [1/s] (the heading is that of v*' + D v*).
  explicit Guidance(GuidanceParams params, double drag = 0.0);  // throws ConfigError
  [[nodiscard]] const GuidanceParams& params() const { return params_; }
  [[nodiscard]] Reference Step(const GuidanceInput& in, double dt, GuidanceState* state) const;
  /// With position feedback the measured state of the same step (nullptr: none, as K = 0).
  [[nodiscard]] Reference Step(const GuidanceInput& in, double dt, GuidanceState* state,
                               const PlantState* measured) const;
  /// Whether Step uses the measured state (position_gain > 0 on a law with a reference position).
  [[nodiscard]] bool FeedsBackPosition() const;
  /// The feasibility rule applied to a reference this law computed (at run time, every step):
  /// the heading undefined (|v_c' + D v_c| below the threshold CheckFlyable uses) or |psi*'|,
  /// |psi*''|, |a| beyond `limits`. Always flyable for `constant` (its heading is given).
  [[nodiscard]] Feasibility CheckReference(const Reference& r) const;
  /// p*(t) and its tangent (valid for orbit, lemniscate, waypoints and pursuit's target).
  [[nodiscard]] PathPoint Path(double t) const;
  /// Samples every step of [0, duration_s] and reports what cannot be flown: |psi*'|, |psi*''| or
  /// |a| beyond `limits`, an undefined heading (|a| ~ 0 on a curve: needs plant.drag > 0), or a
  /// constant reference whose heading is not its course under drag. Paths are "guidance.<key>";
  /// each message names the first time it happens.
  [[nodiscard]] std::vector<FieldError> CheckFlyable(double duration_s, double dt) const;

 private:
  GuidanceParams params_;
  double drag_;
  WaypointPath path_;  // the waypoints law's path (empty for the other laws)
};

}  // namespace quadsmc::guidance
