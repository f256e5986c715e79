#pragma once
// Internal to controller/: the telemetry row of one step's sliding surfaces, written the same way
// by the AMSMC laws (amsmc.cpp) and the baseline laws (variants.cpp), and the step memory the
// next step's s2-dot needs.
#include "quadsmc/controller/chained.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::controller::detail {

/// What a law computed in one step, beyond the chained state.
struct SurfaceValues {
  double z1{0}, s1{0}, s2{0}, alpha1{0};
  double u0{0}, u1{0}, u1_bar{0}, u1_tilde{0}, nu{0};
};

/// Fills the common fields of `tel` for step `tick` and advances the state's s2 / x0 memory.
/// `State` has s2_prev, has_prev, x0_prev and phase (AmsmcState, the baseline's VariantState).
template <class State>
void RecordSurfaces(Tick tick, const Chained& c, const SurfaceValues& v, double dt, State* st,
                    SlidingTelemetry* tel) {
  tel->tick = tick;
  tel->x0 = c.x0;
  tel->x1 = c.x1;
  tel->x2 = c.x2;
  tel->z1 = v.z1;
  tel->s1 = v.s1;
  tel->s2 = v.s2;
  tel->s2dot = st->has_prev ? (v.s2 - st->s2_prev) / dt : 0.0;
  tel->alpha1 = v.alpha1;
  tel->u0 = v.u0;
  tel->u1 = v.u1;
  tel->u1_bar = v.u1_bar;
  tel->u1_tilde = v.u1_tilde;
  tel->nu = v.nu;
  tel->d2 = c.d2;
  tel->phase = st->phase;
  st->s2_prev = v.s2;
  st->has_prev = true;
  st->x0_prev = c.x0;
}

}  // namespace quadsmc::controller::detail
