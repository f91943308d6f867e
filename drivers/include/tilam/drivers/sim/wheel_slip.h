#pragma once
// How the simulated encoders slip (docs/method.md §Simulator, "Wheel slip").
//
// Two models of the slip i, the fraction by which the wheels' turning overstates the distance over ground:
//   constant  a first-order Gauss-Markov process of stationary 1-sigma F (the slip of a robot on even ground:
//             tyre deflection, grass, small soil give), whatever the grade;
//   slope     the same process plus the slip the grade demands on soft ground, from the Janosi-Hanamoto
//             shear-displacement law (Janosi & Hanamoto 1961; Wong, Theory of Ground Vehicles, ch. 2): a wheel
//             of contact length l on soil of friction angle phi develops the thrust
//                 H(i) = W cos(theta) tan(phi) * [1 - K / (i l) * (1 - exp(-i l / K))],
//             and the robot climbing a grade theta at constant speed needs H = W (sin(theta) + f_r cos(theta))
//             (gravity plus rolling resistance f_r). The slip solves H(i) = H_needed: it grows with the grade,
//             faster and faster towards the soil's limit, and changes sign on descents steeper than the rolling
//             resistance (the wheels brake and skid). The soil's K / l is set so that a climb of the reference
//             grade slips F: one knob, F, sets both parts.
//
// The encoders report the wheel speed r omega = v / (1 - i) for i >= 0 (drive) and v (1 + i) for i < 0 (skid,
// Wong's skid ratio), times (1 + the Gauss-Markov part).

#include <string_view>

#include "tilam/core/result.h"

namespace tilam::sim {

enum class SlipModel { Constant, Slope };

const char* toString(SlipModel model);  ///< "constant", "slope"
/// Parses the names above; the error lists the accepted names.
[[nodiscard]] Status fromString(std::string_view text, SlipModel& out);

/// The soil and the robot of the slope law.
struct SlopeSlipLaw {
  double friction_angle_deg = 30.0;   ///< phi, a cohesionless loam or grass sod
  double rolling_resistance = 0.05;   ///< f_r, rolling resistance over weight on level ground
  double reference_grade_deg = 10.0;  ///< a climb of this grade slips F (the paper's incline)
  double max_slip = 0.9;              ///< where the soil gives way: the slip is clamped here

  [[nodiscard]] Status validate() const;
};

/// The grade-demanded slip of the slope law on a climb of `grade_rad` (negative: descent) for a robot whose
/// reference climb slips `reference_slip` (>= 0): 0 when reference_slip is 0, reference_slip at the reference
/// grade, odd in the thrust demand. Clamped to [-max_slip, max_slip].
double slopeSlip(const SlopeSlipLaw& law, double grade_rad, double reference_slip);

/// What the encoders report for ground speed `speed_m_s`: the wheel speed under the law's slip `grade_slip`
/// (see the header comment) times (1 + markov_slip).
double encoderSpeed(double speed_m_s, double grade_slip, double markov_slip);

}  // namespace tilam::sim
