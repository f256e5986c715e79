#include "quadsmc/guidance/waypoints.hpp"

#include <algorithm>
#include <cmath>

namespace quadsmc::guidance {
namespace {
constexpr double kPi = 3.141592653589793;
constexpr double kMaxTurn = 160.0 * kPi / 180.0;  // [rad]: beyond, too sharp for a fillet
constexpr int kNodes = 257;       // node table of a turn

// S(u) = 10u^3 - 15u^4 + 6u^5 and its derivatives and integral from 0 (IS(1) = 1/2).
double S(double u) { return u * u * u * (10.0 + u * (-15.0 + 6.0 * u)); }
double S1(double u) { return 30.0 * u * u * (1.0 - u) * (1.0 - u); }
double S2(double u) { return 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u); }
double IS(double u) { return u * u * u * u * (2.5 + u * (-3.0 + u)); }

double Wrap(double a) { return std::remainder(a, 2.0 * kPi); }
}  // namespace

void WaypointPath::Profile(const Piece& p, double sigma, PathState* out) {
  double k = 0.0;
  double dk = 0.0;
  double ddk = 0.0;
  double th = 0.0;
  if (sigma < p.lr) {
    const double u = std::max(0.0, sigma / p.lr);
    k = p.km * S(u);
    dk = p.km * S1(u) / p.lr;
    ddk = p.km * S2(u) / (p.lr * p.lr);
    th = p.km * p.lr * IS(u);
  } else if (sigma < p.lr + p.la) {
    k = p.km;
    th = p.km * (sigma - 0.5 * p.lr);
  } else {
    const double v = 1.0 - std::min(1.0, (sigma - p.lr - p.la) / p.lr);
    k = p.km * S(v);
    dk = -p.km * S1(v) / p.lr;
    ddk = p.km * S2(v) / (p.lr * p.lr);
    th = p.km * (0.5 * p.lr + p.la + p.lr * (0.5 - IS(v)));
  }
  out->chi = p.chi0 + p.sign * th;
  out->kappa = p.sign * k;
  out->dkappa = p.sign * dk;
  out->ddkappa = p.sign * ddk;
}

namespace {
/// (cos, sin) of chi = chi_i + d from those of chi_i: a series in d for the small angles within
/// a node interval (|d| <= 0.1 rad: error below 1e-15), the library otherwise.
void Rotate(double ci, double si, double d, double* c, double* s) {
  double cd = 0.0;
  double sd = 0.0;
  if (std::fabs(d) <= 0.1) {
    const double d2 = d * d;
    cd = 1.0 - d2 * (1.0 / 2 - d2 * (1.0 / 24 - d2 * (1.0 / 720 - d2 / 40320)));
    sd = d * (1.0 - d2 * (1.0 / 6 - d2 * (1.0 / 120 - d2 * (1.0 / 5040 - d2 / 362880))));
  } else {
    cd = std::cos(d);
    sd = std::sin(d);
  }
  *c = ci * cd - si * sd;
  *s = si * cd + ci * sd;
}

/// Integral of the unit tangent over [a, b] of a turn, from the node at a (course chi_a, tangent
/// (ca, sa)): 2-point Gauss-Legendre (exact to degree 3; over an interval of len/256 of these
/// turns the error is below 1e-15 m).
template <class F>
void Tangent(const F& chi_at, double a, double b, double chi_a, double ca, double sa, double* dx,
             double* dy) {
  static constexpr double kNode = 0.5773502691896258;  // 1/sqrt(3)
  const double m = 0.5 * (a + b);
  const double h = 0.5 * (b - a);
  *dx = 0.0;
  *dy = 0.0;
  for (double q : {m - h * kNode, m + h * kNode}) {
    double ct = 0.0;
    double st = 0.0;
    Rotate(ca, sa, chi_at(q) - chi_a, &ct, &st);
    *dx += ct;
    *dy += st;
  }
  *dx *= h;
  *dy *= h;
}
}  // namespace

void WaypointPath::FillNodes(Piece* p) {
  p->nx.assign(kNodes, p->x0);
  p->ny.assign(kNodes, p->y0);
  p->nchi.assign(kNodes, 0.0);
  p->nc.assign(kNodes, 0.0);
  p->ns.assign(kNodes, 0.0);
  auto chi_at = [p](double sigma) {
    PathState st;
    Profile(*p, sigma, &st);
    return st.chi;
  };
  const double step = p->len / (kNodes - 1);
  for (int i = 0; i < kNodes; ++i) {
    p->nchi[i] = chi_at(i * step);
    p->nc[i] = std::cos(p->nchi[i]);
    p->ns[i] = std::sin(p->nchi[i]);
  }
  for (int i = 1; i < kNodes; ++i) {
    double dx = 0.0;
    double dy = 0.0;
    Tangent(chi_at, (i - 1) * step, i * step, p->nchi[i - 1], p->nc[i - 1], p->ns[i - 1], &dx,
            &dy);
    p->nx[i] = p->nx[i - 1] + dx;
    p->ny[i] = p->ny[i - 1] + dy;
  }
}

WaypointPath::WaypointPath(const WaypointsLaw& law, std::vector<FieldError>* errors) {
  const std::size_t before = errors->size();
  const std::size_t n = law.points.size();
  closed_ = law.closed;
  const bool radius_mode = law.turn_radius > 0;
  Require(errors, n >= (law.closed ? 3u : 2u), "points",
          law.closed ? "at least 3 waypoints for a closed path" : "at least 2 waypoints",
          static_cast<double>(n));
  Require(errors, law.speed > 0, "speed", "> 0 [m/s]", law.speed);
  Require(errors, law.turn_radius >= 0, "turn_radius", ">= 0 [m]", law.turn_radius);
  Require(errors, law.switching_radius >= 0, "switching_radius", ">= 0 [m]",
          law.switching_radius);
  if ((law.turn_radius > 0) == (law.switching_radius > 0)) {
    errors->push_back({"turn_radius", "set exactly one of turn_radius (fillets of that smallest "
                                      "radius) and switching_radius (turns start that far from "
                                      "the corner) > 0; the other 0 (got " +
                                          Num(law.turn_radius) + " and " +
                                          Num(law.switching_radius) + ")"});
  }
  Require(errors, law.transition_length > 0, "transition_length", "> 0 [m]",
          law.transition_length);
  if (errors->size() != before) return;

  const std::size_t legs = law.closed ? n : n - 1;
  std::vector<double> chi(legs), len(legs);
  for (std::size_t j = 0; j < legs; ++j) {
    const Waypoint& a = law.points[j];
    const Waypoint& b = law.points[(j + 1) % n];
    len[j] = std::hypot(b.x - a.x, b.y - a.y);
    chi[j] = std::atan2(b.y - a.y, b.x - a.x);
    if (!(len[j] > 1e-9)) {
      errors->push_back({"points." + std::to_string((j + 1) % n),
                         "repeats the previous waypoint (a leg of length 0)"});
    }
  }
  if (errors->size() != before) return;

  // The turn at each point (d: distance from the corner at which it starts and ends).
  std::vector<Piece> turn(n);
  std::vector<double> d(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const bool corner = law.closed || (i > 0 && i + 1 < n);
    if (!corner) continue;
    const std::size_t in = (i + legs - 1) % legs;  // leg arriving at i
    const std::size_t out = i % legs;              // leg leaving i
    const double delta = Wrap(chi[out] - chi[in]);
    const double mag = std::fabs(delta);
    if (mag < 1e-9) continue;  // collinear: no turn
    if (mag > kMaxTurn) {
      errors->push_back({"points." + std::to_string(i),
                         "turns by " + Num(mag * 180.0 / kPi) +
                             " deg here: at most " + Num(kMaxTurn * 180.0 / kPi) +
                             " deg per corner (add a waypoint to split the turn)"});
      continue;
    }
    Piece p;
    p.turn = true;
    if (radius_mode) {
      p.lr = law.transition_length;
      p.km = std::min(1.0 / law.turn_radius, mag / p.lr);
      p.la = std::max(0.0, mag / p.km - p.lr);
    } else {
      p.lr = 1.0;  // unit shape, scaled below
      p.km = mag;
    }
    p.len = 2.0 * p.lr + p.la;
    FillNodes(&p);
    double dist = p.ny.back() / std::sin(mag);
    if (!radius_mode) {
      const double scale = law.switching_radius / dist;
      p.lr *= scale;
      p.km /= scale;
      p.len = 2.0 * p.lr;
      dist = law.switching_radius;
    }
    const Waypoint& c = law.points[i];
    p.sign = delta > 0 ? 1.0 : -1.0;
    p.chi0 = chi[in];
    p.x0 = c.x - dist * std::cos(chi[in]);
    p.y0 = c.y - dist * std::sin(chi[in]);
    FillNodes(&p);
    turn[i] = p;
    d[i] = dist;
  }
  for (std::size_t j = 0; j < legs && errors->size() == before; ++j) {
    const std::size_t b = (j + 1) % n;
    if (d[j] + d[b] > len[j] + 1e-9) {
      errors->push_back(
          {"points." + std::to_string(b),
           "the leg from point " + std::to_string(j) + " to point " + std::to_string(b) + " is " +
               Num(len[j]) + " m but its turns need " + Num(d[j] + d[b]) +
               " m of it; lower " + (radius_mode ? "turn_radius or transition_length" :
                                                   "switching_radius") +
               " or move the points apart"});
    }
  }
  if (errors->size() != before) return;

  double s = 0.0;
  auto add_line = [&](std::size_t j, double from, double to, bool keep) {
    Piece p;
    p.s0 = s;
    p.len = to - from;
    p.chi0 = chi[j];
    p.c0 = std::cos(chi[j]);
    p.s0_ = std::sin(chi[j]);
    p.x0 = law.points[j].x + from * std::cos(chi[j]);
    p.y0 = law.points[j].y + from * std::sin(chi[j]);
    if (p.len > 0 || keep) pieces_.push_back(p);
    s += p.len;
  };
  for (std::size_t j = 0; j < legs; ++j) {
    const std::size_t b = (j + 1) % n;
    // An open path keeps its last leg (it runs on along it) even if the turns use all of it.
    add_line(j, d[j], len[j] - d[b], pieces_.empty() || (!law.closed && j + 1 == legs));
    if (turn[b].turn) {
      turn[b].s0 = s;
      pieces_.push_back(turn[b]);
      s += turn[b].len;
    }
  }
  length_ = s;
}

const WaypointPath::Piece& WaypointPath::Find(double s) const {
  auto it = std::upper_bound(pieces_.begin(), pieces_.end(), s,
                             [](double v, const Piece& p) { return v < p.s0; });
  return it == pieces_.begin() ? pieces_.front() : *(it - 1);
}

PathState WaypointPath::At(double s) const {
  if (s != last_s_) {
    last_ = Compute(s);
    last_s_ = s;
  }
  return last_;
}

PathState WaypointPath::Compute(double s) const {
  PathState st;
  if (pieces_.empty()) return st;
  if (closed_ && length_ > 0) {
    s = std::fmod(s, length_);
    if (s < 0) s += length_;
  }
  const Piece& p = Find(std::max(0.0, s));
  const double sigma = std::max(0.0, s - p.s0);
  if (!p.turn) {  // a straight leg (the last one of an open path runs on past its end)
    st.chi = p.chi0;
    st.cos_chi = p.c0;
    st.sin_chi = p.s0_;
    st.x = p.x0 + sigma * p.c0;
    st.y = p.y0 + sigma * p.s0_;
    return st;
  }
  const double sc = std::min(sigma, p.len);
  Profile(p, sc, &st);
  const double step = p.len / (kNodes - 1);
  const auto i = std::min(static_cast<std::size_t>(sc / step), p.nx.size() - 1);
  double dx = 0.0;
  double dy = 0.0;
  auto chi_at = [&p](double q) {
    PathState tmp;
    Profile(p, q, &tmp);
    return tmp.chi;
  };
  Tangent(chi_at, static_cast<double>(i) * step, sc, p.nchi[i], p.nc[i], p.ns[i], &dx, &dy);
  st.x = p.nx[i] + dx;
  st.y = p.ny[i] + dy;
  Rotate(p.nc[i], p.ns[i], st.chi - p.nchi[i], &st.cos_chi, &st.sin_chi);
  return st;
}

std::vector<std::pair<double, double>> WaypointPath::Turns() const {
  std::vector<std::pair<double, double>> out;
  for (const Piece& p : pieces_) {
    if (p.turn) out.emplace_back(p.s0, p.s0 + p.len);
  }
  return out;
}

}  // namespace quadsmc::guidance
