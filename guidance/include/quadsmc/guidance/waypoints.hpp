#pragma once
/// The `waypoints` law's path: a polygon of waypoints flown at constant speed V, each corner
/// replaced by a curvature-continuous turn (docs/guidance.md section 5).
///
/// A turn of signed heading change D at a corner is a curvature profile along the arc length s:
///   ramp up   kappa = k_m S(s / L_r)              S(u) = 10u^3 - 15u^4 + 6u^5 (smoothstep C2)
///   arc       kappa = k_m                          (length L_a >= 0)
///   ramp down kappa = k_m S(1 - (s - L_r - L_a) / L_r)
/// so kappa, kappa', kappa'' are continuous everywhere (S' = S'' = 0 at u = 0 and 1): the heading
/// psi* of v*' + D v* and its first two derivatives have no jump at a leg/turn junction.
///   turn_radius R: k_m = min(1 / R, |D| / L_r), L_a = |D| / k_m - L_r (L_r = transition_length);
///   switching_radius r: no arc (L_a = 0), L_r chosen so that the turn starts r before the corner
///                       and ends r after it.
/// A turn is symmetric about the corner's bisector; it starts d before the corner on the incoming
/// leg and ends d after it on the outgoing leg, d = Q_y / sin|D| with Q the turn's chord in the
/// frame of the incoming leg. Positions inside a turn are integrated once at construction (a node
/// table, 2-point Gauss-Legendre per interval) and from the nearest node at run time, the tangent
/// rotated from the node's by the small angle chi - chi_i (a series, no trigonometric call).
///
/// The reference point moves along the path at s = V t: v* = V T, v*' = V^2 kappa N,
/// v*'' = V^3 (kappa' N - kappa^2 T), v*''' = V^4 ((kappa'' - kappa^3) N - 3 kappa kappa' T)
/// (T the unit tangent, N = J T). An open path starts at points[0] and continues straight past
/// the last point; a closed path starts where the turn at points[0] ends and repeats.
#include <string>
#include <vector>

#include "quadsmc/config.hpp"

namespace quadsmc::guidance {

struct Waypoint {
  double x{0}, y{0};  // [m]
  template <class A>
  void Visit(A& a) {
    a("x", x);
    a("y", y);
  }
};

struct WaypointsLaw {
  std::vector<Waypoint> points{{0, 0}, {20, 0}, {20, 20}, {0, 20}};  // at least 2 (3 if closed)
  bool closed{true};              // true: a loop back to points[0], flown round and round
  double speed{2.0};              // V [m/s], > 0
  double turn_radius{4.0};        // R [m]: smallest turn radius (> 0; 0 with switching_radius)
  double switching_radius{0.0};   // r [m]: turns start r before a corner instead (> 0, or 0)
  double transition_length{2.0};  // L_r [m], > 0: length of each curvature ramp (turn_radius)
  template <class A>
  void Visit(A& a) {
    a("points", points);
    a("closed", closed);
    a("speed", speed);
    a("turn_radius", turn_radius);
    a("switching_radius", switching_radius);
    a("transition_length", transition_length);
  }
};

/// A point of the path and its derivatives along the arc length.
struct PathState {
  double x{0}, y{0};     // position [m]
  double chi{0};         // course (tangent direction) [rad]
  double cos_chi{1}, sin_chi{0};  // the unit tangent
  double kappa{0};       // signed curvature [1/m] (> 0: left turn)
  double dkappa{0};      // d kappa / ds [1/m^2]
  double ddkappa{0};     // d^2 kappa / ds^2 [1/m^3]
};

class WaypointPath {
 public:
  WaypointPath() = default;
  /// Builds the path; every problem goes to `errors` with a path relative to the law block
  /// ("points.2", "turn_radius", ...). Empty path when there are errors.
  WaypointPath(const WaypointsLaw& law, std::vector<FieldError>* errors);
  [[nodiscard]] bool empty() const { return pieces_.empty(); }
  /// The state at arc length s >= 0 (a closed path wraps; an open one runs on straight). The
  /// last answer is kept (a driver asks for the reference and the path point of one instant):
  /// not to be shared between threads.
  [[nodiscard]] PathState At(double s) const;
  [[nodiscard]] double length() const { return length_; }  // one lap (closed) / to the last point
  /// Arc-length intervals [begin, end) of the turns over one lap (for the tests and the docs).
  [[nodiscard]] std::vector<std::pair<double, double>> Turns() const;

 private:
  struct Piece {
    bool turn{false};
    double s0{0}, len{0};      // start along the path and length [m]
    double x0{0}, y0{0};       // start point
    double chi0{0};            // course at the start
    double sign{1};            // turn direction
    double km{0}, lr{0}, la{0};  // turn profile
    double c0{1}, s0_{0};        // cos, sin of chi0
    std::vector<double> nx, ny;  // turn: positions at s0 + i len / (n - 1)
    std::vector<double> nchi, nc, ns;  // turn: course and its cos, sin at the nodes
  };
  static void Profile(const Piece& p, double sigma, PathState* out);
  static void FillNodes(Piece* p);
  [[nodiscard]] const Piece& Find(double s) const;
  [[nodiscard]] PathState Compute(double s) const;
  std::vector<Piece> pieces_;
  double length_{0};
  bool closed_{false};
  mutable double last_s_{-1};  // At's one-entry cache (s >= 0 always)
  mutable PathState last_;
};

}  // namespace quadsmc::guidance
