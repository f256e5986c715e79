#pragma once
/// Disturbance injector: every channel is a sum of low-frequency sinusoids
///   d(t) = sum_i a_i sin(2 pi f_i t + phi_i)
/// (a constant is written with f = 0, phi = pi/2). Matched channels follow eq. (1)-(3):
/// tau_d1 along the thrust axis, tau_d2..tau_d4 body moments; the wind channels are an unmatched
/// world-frame force, the case where the method's structural assumption delta1 = O(x0) fails.
/// With random_phases every phi_i is drawn once from std::mt19937_64(seed) (deterministic).
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "quadsmc/config.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::disturbance {

struct Sinusoid {
  double amplitude{0};     // a [N or N m]
  double frequency_hz{0};  // f [Hz], >= 0
  double phase{0};         // phi [rad]
  template <class A>
  void Visit(A& a) {
    a("amplitude", amplitude);
    a("frequency_hz", frequency_hz);
    a("phase", phase);
  }
};

enum Channel : int { kTauD1 = 0, kTauD2, kTauD3, kTauD4, kWindX, kWindY, kWindZ, kNumChannels };

struct DisturbanceParams {
  std::vector<Sinusoid> tau_d1, tau_d2, tau_d3, tau_d4;  // matched [N], [N m] x3
  std::vector<Sinusoid> wind_x, wind_y, wind_z;          // unmatched world force [N]
  bool random_phases{false};  // replace every phase by a seeded uniform draw in [0, 2 pi)
  std::uint64_t seed{0};      // filled from scenario.random_seed (not a YAML key of this block)

  template <class A>
  void Visit(A& a) {
    a("tau_d1", tau_d1);
    a("tau_d2", tau_d2);
    a("tau_d3", tau_d3);
    a("tau_d4", tau_d4);
    a("wind_x", wind_x);
    a("wind_y", wind_y);
    a("wind_z", wind_z);
    a("random_phases", random_phases);
  }
  [[nodiscard]] std::vector<FieldError> Validate() const;
  [[nodiscard]] const std::vector<Sinusoid>& channel(int c) const;
};

struct DisturbanceInput {
  Tick tick{0};
  double t{0};  // simulated time of the tick [s]
};

/// Resolved phases (drawn once at MakeInitialState); Step only reads them.
struct DisturbanceState {
  std::array<std::vector<double>, kNumChannels> phase;
  // The last step's end sample and its instant: the next step's start when that step's t has
  // the very same bits (At is a function of t alone), so it is not computed twice.
  bool has_end{false};
  double end_t{0};
  Wrench end{};
};

class Disturbance {
 public:
  explicit Disturbance(DisturbanceParams params);  // throws ConfigError
  [[nodiscard]] DisturbanceState MakeInitialState() const;
  [[nodiscard]] Wrench At(double t, const DisturbanceState& state) const;
  /// Samples the disturbance at t_k, t_k + dt/2, t_k + dt (the plant's RK4 instants).
  [[nodiscard]] DisturbanceSample Step(const DisturbanceInput& in, double dt,
                                       DisturbanceState* state) const;

 private:
  /// One sinusoid of one channel, in the order of At's sum (channels, then their terms).
  struct Term {
    int channel;
    std::size_t index;  // in the channel (state.phase[channel][index])
    double amplitude;
    double omega;  // 2 pi f, as At's (2 pi * f) * t evaluates it
  };
  DisturbanceParams params_;
  std::vector<Term> terms_;
};

}  // namespace quadsmc::disturbance
