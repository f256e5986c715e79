#include "quadsmc/disturbance/disturbance.hpp"

#include <cmath>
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
  double v[kNumChannels] = {};
  for (int c = 0; c < kNumChannels; ++c) {
    const std::vector<Sinusoid>& ch = params_.channel(c);
    for (std::size_t i = 0; i < ch.size(); ++i) {
      v[c] += ch[i].amplitude * std::sin(kTwoPi * ch[i].frequency_hz * t + state.phase[c][i]);
    }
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
  d.start = At(in.t, *state);
  d.mid = At(in.t + 0.5 * dt, *state);
  d.end = At(in.t + dt, *state);
  return d;
}

}  // namespace quadsmc::disturbance
