#include "quadsmc/disturbance/disturbance.hpp"

#include <cmath>
#include <cstring>
#include <random>
#include <string>

namespace quadsmc::disturbance {
namespace {
constexpr double kTwoPi = 6.283185307179586;
constexpr const char* kNames[kNumChannels] = {"tau_d1", "tau_d2", "tau_d3", "tau_d4",
                                              "wind_x", "wind_y", "wind_z"};
// Salt so the disturbance stream differs from any other component seeded by the same scenario.
constexpr std::uint64_t kSalt = 0x9e3779b97f4a7c15ULL;
}  // namespace

const std::vector<Sinusoid>& DisturbanceParams::channel(int c) const {
  switch (c) {
    case kTauD1: return tau_d1;
    case kTauD2: return tau_d2;
    case kTauD3: return tau_d3;
    case kTauD4: return tau_d4;
    case kWindX: return wind_x;
    case kWindY: return wind_y;
    default: return wind_z;
  }
}

std::vector<FieldError> DisturbanceParams::Validate() const {
  std::vector<FieldError> e;
  for (int c = 0; c < kNumChannels; ++c) {
    const std::vector<Sinusoid>& ch = channel(c);
    for (std::size_t i = 0; i < ch.size(); ++i) {
      const std::string p = std::string(kNames[c]) + "." + std::to_string(i);
      Require(&e, std::isfinite(ch[i].amplitude), p + ".amplitude", "finite", ch[i].amplitude);
      Require(&e, ch[i].frequency_hz >= 0 && std::isfinite(ch[i].frequency_hz),
              p + ".frequency_hz", ">= 0 and finite", ch[i].frequency_hz);
      Require(&e, std::isfinite(ch[i].phase), p + ".phase", "finite", ch[i].phase);
    }
  }
  return e;
}

Disturbance::Disturbance(DisturbanceParams params) : params_(std::move(params)) {
  ThrowIfAny(params_.Validate(), "disturbance");
  for (int c = 0; c < kNumChannels; ++c) {
    const std::vector<Sinusoid>& ch = params_.channel(c);
    for (std::size_t i = 0; i < ch.size(); ++i) {
      terms_.push_back({c, i, ch[i].amplitude, kTwoPi * ch[i].frequency_hz});
    }
  }
}

DisturbanceState Disturbance::MakeInitialState() const {
  DisturbanceState s;
  std::mt19937_64 rng(params_.seed ^ kSalt);
  for (int c = 0; c < kNumChannels; ++c) {
    for (const Sinusoid& term : params_.channel(c)) {
      // Our own uniform map (53 random bits): std distributions differ between libraries.
      const double u = static_cast<double>(rng() >> 11) * 0x1.0p-53;
      s.phase[c].push_back(params_.random_phases ? kTwoPi * u : term.phase);
    }
  }
  return s;
}

Wrench Disturbance::At(double t, const DisturbanceState& state) const {
  // v[c] += a sin(2 pi f t + phi) over the terms in order; two terms with the same argument
  // (the paper's tau_d1 and tau_d3: 0.1 Hz, phase 0) share one sin.
  double v[kNumChannels] = {};
  double last_arg = 0.0;
  double last_sin = 0.0;
  bool have_last = false;
  for (const Term& term : terms_) {
    const double arg = term.omega * t + state.phase[static_cast<std::size_t>(term.channel)][term.index];
    if (!have_last || std::memcmp(&arg, &last_arg, sizeof arg) != 0) {
      last_sin = std::sin(arg);
      last_arg = arg;
      have_last = true;
    }
    v[term.channel] += term.amplitude * last_sin;
  }
  Wrench w;
  w.tau_d1 = v[kTauD1];
  w.tau_d2 = v[kTauD2];
  w.tau_d3 = v[kTauD3];
  w.tau_d4 = v[kTauD4];
  w.fx = v[kWindX];
  w.fy = v[kWindY];
  w.fz = v[kWindZ];
  return w;
}

DisturbanceSample Disturbance::Step(const DisturbanceInput& in, double dt,
                                    DisturbanceState* state) const {
  DisturbanceSample d;
  d.tick = in.tick;
  d.start = state->has_end && std::memcmp(&state->end_t, &in.t, sizeof in.t) == 0
                ? state->end
                : At(in.t, *state);
  d.mid = At(in.t + 0.5 * dt, *state);
  const double t_end = in.t + dt;
  d.end = At(t_end, *state);
  state->has_end = true;
  state->end_t = t_end;
  state->end = d.end;
  return d;
}

}  // namespace quadsmc::disturbance
