// Accuracy regression on the noisy paper scenario: the mean marker error (Table 1, d) of TILAM, TILAM without
// the terrain update, the ICP-SLAM baseline and odometry on simulated sessions of several seeds, each with
// the simulator's default sensor noise, against the simulator's markers.
//
// Measured on 2026-12-16 (this test's own runs; the pipeline is deterministic, repeated runs give the same numbers;
// they agree with the README's Table 1, made by `tilam compare` on the same seeds). Mean marker error d in m:
//
//   seed | tilam   | tilam --no-terrain-update | icp-slam | odometry
//   -----+---------+---------------------------+----------+---------
//     1  | 0.05286 | 0.06257                   | 0.04011  | 0.06410
//     2  | 0.05276 | 0.05544                   | 0.03157  | 0.13077
//     3  | 0.03615 | 0.03026                   | 0.01764  | 0.03264
//     4  | 0.04384 | 0.04722                   | 0.03173  | 0.06507
//     5  | 0.03305 | 0.03270                   | 0.02826  | 0.04294
//   mean | 0.04373 | 0.04564                   | 0.02986  | 0.06710
//
// Bounds: each seed's value plus 3 mm, each mean plus 1.5 mm (room for rounding differences between compilers
// and libm, not for a change of the method: a change that makes any method worse by more must update this
// table, with the new measurement, in the same commit). The ordering the README states: icp-slam best on every
// seed, odometry worst on the mean (not on every seed: on seed 3 odometry beats tilam), and tilam with the
// terrain update better than without on the mean.
//
// Run time: 5 simulations of the full-resolution scenario and 20 pipeline runs, 10-12 s of CPU on this 2-core
// machine; its own executable so that CTest runs it beside the other suites.
#include <cstddef>
#include <cstdint>
#include <memory>

#include <gtest/gtest.h>

#include "tilam/core/pipeline/pipeline.h"
#include "tilam/core/pipeline/report.h"
#include "tilam/drivers/sim/simulator.h"

namespace tilam {
namespace {

constexpr int kSeeds = 5;  // seeds 1..5, the paper's five trials
constexpr int kVariants = 4;
constexpr const char* kNames[kVariants] = {"tilam", "tilam --no-terrain-update", "icp-slam", "odometry"};
enum Variant { kTilam, kNoTerrain, kIcpSlam, kOdometry };

// The table above.
constexpr double kMeasuredM[kSeeds][kVariants] = {{0.05286, 0.06257, 0.04011, 0.06410},
                                                  {0.05276, 0.05544, 0.03157, 0.13077},
                                                  {0.03615, 0.03026, 0.01764, 0.03264},
                                                  {0.04384, 0.04722, 0.03173, 0.06507},
                                                  {0.03305, 0.03270, 0.02826, 0.04294}};
constexpr double kMeasuredMeanM[kVariants] = {0.04373, 0.04564, 0.02986, 0.06710};
constexpr double kSeedMarginM = 0.003;
constexpr double kMeanMarginM = 0.0015;

PipelineSettings settingsOf(int variant) {
  PipelineSettings s;
  s.method = variant == kIcpSlam    ? LocalizationMethod::IcpSlam
             : variant == kOdometry ? LocalizationMethod::Odometry
                                    : LocalizationMethod::Tilam;
  s.terrain_update = variant != kNoTerrain;
  return s;
}

struct Measured {
  double d_mean_m[kSeeds][kVariants] = {};
  std::size_t scored[kSeeds][kVariants] = {};
  std::size_t markers[kSeeds] = {};
};

class PipelineNoise : public ::testing::Test {
 protected:
  // Simulates each seed with the scenario's default noise and runs the four variants on it, once per process.
  static void SetUpTestSuite() {
    auto measured = std::make_unique<Measured>();
    for (int k = 0; k < kSeeds; ++k) {
      Result<sim::SimulatorConfig> config = sim::scenarioConfig("paper", static_cast<std::uint64_t>(k + 1));
      ASSERT_TRUE(config) << config.message();
      ASSERT_EQ(config->noise_scale, 1.0) << "the scenario's default noise";
      Result<Session> session = sim::simulate(*config);
      ASSERT_TRUE(session) << session.message();
      measured->markers[k] = session->markers.size();
      for (int v = 0; v < kVariants; ++v) {
        Result<PipelineResult> run = runPipeline(*session, settingsOf(v));
        ASSERT_TRUE(run) << kNames[v] << ", seed " << k + 1 << ": " << run.message();
        const ProcessReport report = makeReport(*session, *run);
        ASSERT_TRUE(report.markers) << kNames[v];
        measured->d_mean_m[k][v] = report.markers->d.mean_m;
        measured->scored[k][v] = report.markers->num_scored;
      }
    }
    measured_ = std::move(measured);
  }
  static void TearDownTestSuite() { measured_.reset(); }
  void SetUp() override { ASSERT_TRUE(measured_) << "the simulations or runs failed (see above)"; }

  static double d(int seed_index, int variant) { return measured_->d_mean_m[seed_index][variant]; }
  static double mean(int variant) {
    double sum = 0.0;
    for (int k = 0; k < kSeeds; ++k) sum += d(k, variant);
    return sum / kSeeds;
  }
  static std::unique_ptr<Measured> measured_;
};

std::unique_ptr<Measured> PipelineNoise::measured_;

TEST_F(PipelineNoise, EveryMarkerIsScored) {
  for (int k = 0; k < kSeeds; ++k) {
    EXPECT_EQ(measured_->markers[k], 12u) << "seed " << k + 1;
    for (int v = 0; v < kVariants; ++v)
      EXPECT_EQ(measured_->scored[k][v], measured_->markers[k]) << kNames[v] << ", seed " << k + 1;
  }
}

TEST_F(PipelineNoise, NoMethodGetsWorseOnAnySeed) {
  for (int k = 0; k < kSeeds; ++k)
    for (int v = 0; v < kVariants; ++v)
      EXPECT_LE(d(k, v), kMeasuredM[k][v] + kSeedMarginM) << kNames[v] << ", seed " << k + 1 << ": mean marker error "
                                                          << d(k, v) << " m, measured " << kMeasuredM[k][v] << " m";
}

TEST_F(PipelineNoise, NoMethodGetsWorseOnTheMean) {
  for (int v = 0; v < kVariants; ++v)
    EXPECT_LE(mean(v), kMeasuredMeanM[v] + kMeanMarginM)
        << kNames[v] << ": mean over seeds " << mean(v) << " m, measured " << kMeasuredMeanM[v] << " m";
}

TEST_F(PipelineNoise, OrderingOfTheMethodsIsTheReadmes) {
  for (int v : {kTilam, kNoTerrain, kIcpSlam})
    EXPECT_LT(mean(v), mean(kOdometry)) << kNames[v] << " against odometry, the worst on the mean";
  for (int k = 0; k < kSeeds; ++k)
    for (int v : {kTilam, kNoTerrain, kOdometry})
      EXPECT_LT(d(k, kIcpSlam), d(k, v)) << "icp-slam against " << kNames[v] << ", seed " << k + 1;
  EXPECT_LT(mean(kTilam), mean(kNoTerrain)) << "the terrain update helps on the mean";
}

}  // namespace
}  // namespace tilam
