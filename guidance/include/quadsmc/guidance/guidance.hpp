#pragma once
/// Velocity guidance laws: the reference (x_dot*, y_dot*, psi*, theta* and their derivatives) as a
/// pure function of simulated time.
///
///  - constant (the paper's Section V law): x_dot* = vx, y_dot* = vy, psi* = psi, theta* = theta.
///  - sine_heading: heading psi*(t) = psi0 + A sin(2 pi f t) flown at a constant speed V,
///    x_dot* = V cos psi*, y_dot* = V sin psi* (exercises d2 = cos psi* != 1 and psi_dot* != 0).
#include <vector>

#include "quadsmc/config.hpp"
#include "quadsmc/types.hpp"

namespace quadsmc::guidance {

enum class GuidanceLaw { kConstant, kSineHeading };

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
  double speed{1.0};          // V [m/s]
  double psi0{0.0};           // mean heading [rad]
  double amplitude{0.3};      // A [rad]
  double frequency_hz{0.05};  // f [Hz]
  template <class A>
  void Visit(A& a) {
    a("speed", speed);
    a("psi0", psi0);
    a("amplitude", amplitude);
    a("frequency_hz", frequency_hz);
  }
};

struct GuidanceParams {
  GuidanceLaw law{GuidanceLaw::kConstant};
  ConstantLaw constant;
  SineHeadingLaw sine_heading;
  template <class A>
  void Visit(A& a) {
    static constexpr EnumName<GuidanceLaw> kLaws[] = {{"constant", GuidanceLaw::kConstant},
                                                      {"sine_heading", GuidanceLaw::kSineHeading}};
    a.Enum("law", law, kLaws);
    a("constant", constant);
    a("sine_heading", sine_heading);
  }
  [[nodiscard]] std::vector<FieldError> Validate() const;
  /// Largest |psi*| - |psi0| excursion the law can produce, for the d2 = cos psi* check.
  [[nodiscard]] double MinAbsCosPsi() const;
};

struct GuidanceInput {
  Tick tick{0};
  double t{0};  // simulated time of the tick [s]
};
struct GuidanceState {};  // the laws are stateless; kept for the common Step shape

class Guidance {
 public:
  explicit Guidance(GuidanceParams params);  // throws ConfigError
  [[nodiscard]] Reference Step(const GuidanceInput& in, double dt, GuidanceState* state) const;

 private:
  GuidanceParams params_;
};

}  // namespace quadsmc::guidance
