// The wheel-slip models of the simulator (wheel_slip.h) against the Janosi-Hanamoto law solved here by Newton's
// method, and their wiring into the simulated encoders.
#include <cmath>

#include <gtest/gtest.h>

#include "tilam/core/rotation.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/drivers/sim/wheel_slip.h"

namespace tilam::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Thrust over weight of the law at slip i for soil constant k = K / l: cos(theta) tan(phi) [1 - k/i (1 - e^-i/k)].
double thrust(const SlopeSlipLaw& law, double grade, double slip, double k) {
  const double x = slip / k;
  return std::cos(grade) * std::tan(law.friction_angle_deg * kDeg) * (1.0 - (1.0 - std::exp(-x)) / x);
}

double needed(const SlopeSlipLaw& law, double grade) {
  return std::sin(grade) + law.rolling_resistance * std::cos(grade);
}

// The slip at which the law's thrust meets the need, by Newton's method on the slip with a numeric derivative.
double newtonSlip(const SlopeSlipLaw& law, double grade, double k) {
  double i = 0.05;
  for (int n = 0; n < 60; ++n) {
    const double f = thrust(law, grade, i, k) - needed(law, grade);
    const double h = 1e-7;
    const double df = (thrust(law, grade, i + h, k) - thrust(law, grade, i - h, k)) / (2 * h);
    i = std::max(1e-9, i - f / df);
  }
  return i;
}

TEST(SlopeSlip, MeetsTheJanosiHanamotoLawAtEveryGradeWithTheSoilOfTheReferenceClimb) {
  const SlopeSlipLaw law;
  for (double reference : {0.03, 0.1, 0.2}) {
    EXPECT_NEAR(slopeSlip(law, law.reference_grade_deg * kDeg, reference), reference, 1e-9);
    // The soil constant k that makes the reference climb slip `reference`, found by bisection on k.
    double lo = 1e-6, hi = 10.0;
    for (int n = 0; n < 200; ++n) {
      const double mid = 0.5 * (lo + hi);
      // More k (a softer soil: i = x k) means more slip at the same demand.
      (newtonSlip(law, law.reference_grade_deg * kDeg, mid) < reference ? lo : hi) = mid;
    }
    const double k = 0.5 * (lo + hi);
    for (double grade_deg : {0.0, 3.0, 6.0, 15.0, 20.0}) {
      const double slip = slopeSlip(law, grade_deg * kDeg, reference);
      EXPECT_NEAR(slip, newtonSlip(law, grade_deg * kDeg, k), 1e-6 * reference) << grade_deg << " deg";
      EXPECT_NEAR(thrust(law, grade_deg * kDeg, slip, k), needed(law, grade_deg * kDeg), 1e-9);
    }
  }
}

TEST(SlopeSlip, GrowsFasterThanTheGradeAndSkidsOnDescents) {
  const SlopeSlipLaw law;
  double previous = -1.0;
  for (double grade_deg = -5.0; grade_deg <= 25.0; grade_deg += 1.0) {
    const double slip = slopeSlip(law, grade_deg * kDeg, 0.1);
    EXPECT_GT(slip, previous) << grade_deg;
    previous = slip;
  }
  // Convex: a 20 deg climb slips more than twice a 10 deg one.
  EXPECT_GT(slopeSlip(law, 20 * kDeg, 0.1), 2.0 * slopeSlip(law, 10 * kDeg, 0.1));
  // Below -atan(f_r) the wheels brake: negative slip (skid); just above it they still drive.
  const double neutral = -std::atan(law.rolling_resistance);
  EXPECT_LT(slopeSlip(law, neutral - 0.01, 0.1), 0.0);
  EXPECT_GT(slopeSlip(law, neutral + 0.01, 0.1), 0.0);
  EXPECT_LT(slopeSlip(law, -15 * kDeg, 0.1), -0.05);
  // No slip without a reference slip; the soil's limit clamps.
  EXPECT_EQ(slopeSlip(law, 10 * kDeg, 0.0), 0.0);
  EXPECT_EQ(slopeSlip(law, 40 * kDeg, 0.1), law.max_slip);
}

TEST(SlopeSlip, EncodersReportTheWheelSpeedOfDriveAndSkid) {
  EXPECT_DOUBLE_EQ(encoderSpeed(0.1, 0.0, 0.0), 0.1);
  EXPECT_DOUBLE_EQ(encoderSpeed(0.1, 0.2, 0.0), 0.1 / 0.8);
  EXPECT_DOUBLE_EQ(encoderSpeed(0.1, -0.2, 0.0), 0.1 * 0.8);
  EXPECT_DOUBLE_EQ(encoderSpeed(0.1, 0.2, 0.05), 0.1 / 0.8 * 1.05);
}

TEST(SlopeSlip, ModelNamesParseAndTheLawValidates) {
  SlipModel m = SlipModel::Constant;
  ASSERT_TRUE(fromString("slope", m));
  EXPECT_EQ(m, SlipModel::Slope);
  EXPECT_STREQ(toString(m), "slope");
  const Status bad = fromString("sand", m);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("constant, slope"), std::string::npos);
  SlopeSlipLaw law;
  law.friction_angle_deg = 5.0;  // cannot carry the robot up 10 deg
  EXPECT_FALSE(law.validate());
}

SimulatorConfig coarse(std::uint64_t seed) {
  SimulatorConfig config = scenarioConfig("paper-tilam", seed).value();
  config.laser.turntable_step_deg = 4.0;
  config.laser.beam_step_deg = 4.0;
  config.odometry.speed_noise_m_s = 0.0;
  config.odometry.slip_fraction = 0.1;
  return config;
}

TEST(SimSlip, TheSlopeModelAddsTheLawsSlipAtTheTrueGradeToTheSameMarkovSlip) {
  SimulatorConfig constant = coarse(3);
  SimulatorConfig slope = constant;
  slope.slip_model = SlipModel::Slope;
  const Simulator sim = Simulator::create(slope).value();
  const Session a = Simulator::create(constant).value().run().value();
  const Session b = sim.run().value();
  ASSERT_EQ(a.odometry.size(), b.odometry.size());
  std::size_t driving = 0;
  double climb_min = 1.0, climb_max = -1.0;
  for (std::size_t j = 0; j < a.odometry.size(); ++j) {
    const double t = a.odometry[j].t_s;
    if (sim.trueSpeed(t) <= 0.0) {
      EXPECT_EQ(b.odometry[j].speed_m_s, 0.0);
      continue;
    }
    ++driving;
    const Eigen::Vector3d forward = sim.truePose(t).linear().col(0);
    const double climb = std::asin(forward.z());
    climb_min = std::min(climb_min, climb), climb_max = std::max(climb_max, climb);
    const double grade_slip = slopeSlip(slope.slope_slip, climb, 0.1);
    const double factor = grade_slip >= 0.0 ? 1.0 / (1.0 - grade_slip) : 1.0 + grade_slip;
    EXPECT_NEAR(b.odometry[j].speed_m_s, a.odometry[j].speed_m_s * factor, 1e-12) << "t " << t;
  }
  EXPECT_GT(driving, 1000u);
  EXPECT_LT(climb_min, climb_max);  // the path climbs at varying grades
  ASSERT_TRUE(b.manifest.source.conditions);
  EXPECT_EQ(b.manifest.source.conditions->slip_model, "slope");
  EXPECT_EQ(a.manifest.source.conditions->slip_model, "constant");
}

TEST(SimRelief, ReliefScalesTheHillsHeightsAboveThePlaneExactly) {
  SimulatorConfig flat = coarse(5), one = flat, three = flat;
  flat.world.relief = 0.0;
  three.world.relief = 3.0;
  const Simulator s0 = Simulator::create(flat).value();
  const Simulator s1 = Simulator::create(one).value();
  const Simulator s3 = Simulator::create(three).value();
  double largest = 0.0;
  for (double x = -2.0; x <= 16.0; x += 0.7)
    for (double y = -6.0; y <= 6.0; y += 0.7) {
      const double h0 = s0.world().terrain().smoothHeight(x, y);
      const double hills = s1.world().terrain().smoothHeight(x, y) - h0;
      EXPECT_NEAR(s3.world().terrain().smoothHeight(x, y) - h0, 3.0 * hills, 1e-9);
      largest = std::max(largest, std::abs(hills));
    }
  EXPECT_GT(largest, 0.05);  // there are hills to scale
  const Session session = s3.run().value();
  EXPECT_DOUBLE_EQ(session.manifest.source.conditions->relief, 3.0);
  three.world.relief = -1.0;
  const Status bad = three.validate();
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.message().find("relief"), std::string::npos);
}

}  // namespace
}  // namespace tilam::sim
