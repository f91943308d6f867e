#include "tilam/drivers/sim/wheel_slip.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "tilam/core/rotation.h"

namespace tilam::sim {
namespace {

// The shear-displacement law's thrust fraction at x = i l / K: 1 - (1 - exp(-x)) / x, rising from 0 (x -> 0,
// slope 1/2) to 1 (x -> infinity).
double thrustFraction(double x) {
  if (x < 1e-6) return 0.5 * x;
  return 1.0 - (1.0 - std::exp(-x)) / x;
}

// The x at which the thrust fraction is `demand` in [0, 1); bisection (the fraction is monotonic).
double shearAtDemand(double demand) {
  double lo = 0.0, hi = 1.0;
  while (thrustFraction(hi) < demand && hi < 1e6) hi *= 2.0;
  for (int k = 0; k < 100; ++k) {
    const double mid = 0.5 * (lo + hi);
    (thrustFraction(mid) < demand ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// Thrust needed over the soil's frictional limit on a climb of `grade_rad` (negative when the wheels must
// brake).
double thrustDemand(const SlopeSlipLaw& law, double grade_rad) {
  const double needed = std::sin(grade_rad) + law.rolling_resistance * std::cos(grade_rad);
  return needed / (std::cos(grade_rad) * std::tan(law.friction_angle_deg * kDegToRad));
}

}  // namespace

const char* toString(SlipModel model) { return model == SlipModel::Slope ? "slope" : "constant"; }

Status fromString(std::string_view text, SlipModel& out) {
  if (text == "constant") {
    out = SlipModel::Constant;
  } else if (text == "slope") {
    out = SlipModel::Slope;
  } else {
    return Error("unknown slip model '" + std::string(text) + "'; valid models: constant, slope");
  }
  return Status::ok();
}

Status SlopeSlipLaw::validate() const {
  auto inRange = [](const char* what, double v, double lo, double hi) -> Status {
    if (!std::isfinite(v) || !(v > lo) || !(v < hi))
      return Error(std::string("slope slip law: ") + what + " must be in (" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "), is " + std::to_string(v));
    return Status::ok();
  };
  TILAM_RETURN_IF_ERROR(inRange("friction_angle_deg", friction_angle_deg, 0.0, 90.0));
  TILAM_RETURN_IF_ERROR(inRange("rolling_resistance", rolling_resistance, -1e-12, 1.0));
  TILAM_RETURN_IF_ERROR(inRange("max_slip", max_slip, 0.0, 1.0));
  TILAM_RETURN_IF_ERROR(inRange("reference_grade_deg", reference_grade_deg, 0.0, 45.0));
  const double demand = thrustDemand(*this, reference_grade_deg * kDegToRad);
  if (!(demand < 0.999))
    return Error("slope slip law: the soil cannot carry the robot up the reference grade of " +
                 std::to_string(reference_grade_deg) + " deg (thrust demand " + std::to_string(demand) + ")");
  return Status::ok();
}

double slopeSlip(const SlopeSlipLaw& law, double grade_rad, double reference_slip) {
  if (!(reference_slip > 0.0)) return 0.0;
  // i = x K / l; K / l from the reference climb.
  const double x_reference = shearAtDemand(thrustDemand(law, law.reference_grade_deg * kDegToRad));
  const double k_over_l = reference_slip / x_reference;
  const double demand = thrustDemand(law, grade_rad);
  if (std::abs(demand) >= 1.0) return std::copysign(law.max_slip, demand);
  const double slip = std::copysign(k_over_l * shearAtDemand(std::abs(demand)), demand);
  return std::clamp(slip, -law.max_slip, law.max_slip);
}

double encoderSpeed(double speed_m_s, double grade_slip, double markov_slip) {
  const double wheel = grade_slip >= 0.0 ? speed_m_s / (1.0 - grade_slip) : speed_m_s * (1.0 + grade_slip);
  return wheel * (1.0 + markov_slip);
}

}  // namespace tilam::sim
