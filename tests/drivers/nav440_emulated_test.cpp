// The NAV440 driver (imu.h) through a real serial port (tilam::serial) on the pseudo-terminal of an emulated
// NAV440 (tilam::emulate), backed by a simulator world: connect to a unit that is already streaming, the output
// rate, attitudes and rates against the simulator's truth along the hilly paper path, the scenario's noise,
// corrupted lines, a silent unit and a port that vanishes. Every wait is bounded by the driver's timeouts.
#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <random>

#include <gtest/gtest.h>

#include "paper_world.h"

#include "tilam/core/rotation.h"
#include "tilam/drivers/nav440/imu.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/emulate/emulated_world.h"
#include "tilam/emulate/nav440_device.h"
#include "tilam/emulate/pty_port.h"
#include "tilam/serial/serial_port.h"

namespace tilam {
namespace {

// Half a count of A1's angles and rates: what rounding to the packet's counts may change.
constexpr double kAngleQuantum_rad = nav440::kAngleRadPerCount / 2;
constexpr double kRateQuantum_rad_s = nav440::kRateRadSPerCount / 2;
// The emulated unit's algorithm rate (its ticks are at k / 100 s on the world's clock).
constexpr double kTickHz = 100.0;

struct EmulatedImu {
  std::shared_ptr<emulate::EmulatedWorld> world;
  std::unique_ptr<emulate::PtyPort> port;
  emulate::Nav440Device* device = nullptr;
  double speed_m_s = 0.0;

  // The paper scenario's hilly world, the robot driving at `speed` from t = 0 (the world's clock).
  EmulatedImu(double noise_scale, double speed, const emulate::FaultConfig& faults = {}) : speed_m_s(speed) {
    const sim::SimulatorConfig config = test::paperScenario(noise_scale);
    world = test::paperWorld(noise_scale);
    world->commandSpeed(speed_m_s, 0.0);
    auto source = [w = world](double t_s) { return w->basePose(t_s); };
    auto dev = std::make_unique<emulate::Nav440Device>(source, emulate::Nav440DeviceConfig::fromScenario(config));
    device = dev.get();
    auto p = emulate::PtyPort::open(std::move(dev), faults, clock());
    EXPECT_TRUE(p.isOk()) << p.message();
    port = std::move(*p);
  }

  std::function<double()> clock() const {
    return [w = world] { return w->now(); };
  }

  // The oracle: the simulator's true pose at the path distance the robot has reached at t_s, driving at the
  // constant speed over ground from the start (EmulatedWorld integrates the same).
  Eigen::Matrix3d trueRotation(double t_s) const {
    const sim::Simulator& sim = world->simulator();
    const double s_m = sim.pathDistanceAtGround(sim.groundDistance(0.0) + speed_m_s * t_s);
    return sim.poseAtPathDistance(s_m).linear();
  }

  // The unit's tick nearest in attitude to `sample` within 0.5 s of its stamp, and the angle between them.
  std::pair<std::int64_t, double> bestTick(const ImuSample& sample) const {
    const Eigen::Matrix3d R = rotationFromEuler(sample.attitude);
    std::pair<std::int64_t, double> best{-1, 1e9};
    const auto centre = static_cast<std::int64_t>(std::llround(sample.t_s * kTickHz));
    for (std::int64_t k = std::max<std::int64_t>(0, centre - 50); k <= centre + 50; ++k) {
      const double angle = Eigen::AngleAxisd(trueRotation(k / kTickHz).transpose() * R).angle();
      if (angle < best.second) best = {k, angle};
    }
    return best;
  }
};

std::unique_ptr<drivers::ByteLink> openLink(const std::string& path) {
  auto link = serial::openSerialPort(path, nav440::kDefaultBaud);
  EXPECT_TRUE(link.isOk()) << link.message();
  return std::move(*link);
}

// Reads until `n` samples came (or 3 n reads of a second came back empty-handed).
std::vector<ImuSample> readSamples(nav440::Imu& imu, std::size_t n) {
  std::vector<ImuSample> all;
  for (std::size_t k = 0; k < 3 * n && all.size() < n; ++k) {
    auto samples = imu.read(1.0);
    EXPECT_TRUE(samples.isOk()) << samples.message();
    if (!samples) break;
    all.insert(all.end(), samples->begin(), samples->end());
  }
  return all;
}

TEST(Nav440Emulated, ConnectsToAStreamingUnitAndSetsA1AtTheRate) {
  EmulatedImu emu(0.0, 0.0);
  {
    // At power-up the unit streams A1 at 100 Hz: more than 38400 baud carries, so it fills the line.
    auto lock = emu.port->lock();
    EXPECT_EQ(emu.device->fields().rate_divider, 1);
  }
  auto link = openLink(emu.port->path());
  nav440::Imu imu(*link, {}, emu.clock());
  const Status s = imu.connect();
  ASSERT_TRUE(s) << s.message();
  EXPECT_EQ(imu.rateDivider(), 10);
  {
    auto lock = emu.port->lock();
    EXPECT_EQ(emu.device->fields().rate_divider, 10);
    EXPECT_EQ(emu.device->fields().continuous_type, nav440::kAngle1);
    EXPECT_EQ(emu.device->baudRate(), nav440::kDefaultBaud);
  }
  const nav440::ImuCounters c = imu.counters();
  EXPECT_EQ(c.exchanges, 4u);  // PK, SF (stop), SF (A1 at the rate), GF
  EXPECT_EQ(c.decoder.crc_errors, 0u);
}

// A ByteLink that passes everything through and, once tapping, decodes a copy of what is read: the unit's time
// field of every A1 packet the host received, as the unit stamped it.
class TapLink final : public drivers::ByteLink {
 public:
  explicit TapLink(drivers::ByteLink& inner) : inner_(inner) {}
  const std::string& name() const override { return inner_.name(); }
  Status write(const std::vector<std::uint8_t>& bytes) override { return inner_.write(bytes); }
  Result<std::vector<std::uint8_t>> read(double timeout_s) override {
    auto bytes = inner_.read(timeout_s);
    if (bytes && tapping_) {
      decoder_.feed(*bytes);
      while (std::optional<nav440::Packet> p = decoder_.next()) {
        if (p->type != nav440::kAngle1) continue;
        const Result<nav440::AngleData> data = nav440::parseAngleData(*p);
        EXPECT_TRUE(data.isOk()) << data.message();
        if (data) times_ms_.push_back(data->time_ms);
      }
    }
    return bytes;
  }
  Status setBaudRate(int baud) override { return inner_.setBaudRate(baud); }
  int baudRate() const override { return inner_.baudRate(); }
  void discardInput() override { inner_.discardInput(); }
  drivers::LinkCounters counters() const override { return inner_.counters(); }

  void startTapping() { tapping_ = true; }
  const std::vector<std::uint32_t>& a1TimesMs() const { return times_ms_; }

 private:
  drivers::ByteLink& inner_;
  nav440::PacketDecoder decoder_{nav440::PacketDecoder::Side::Host};
  bool tapping_ = false;
  std::vector<std::uint32_t> times_ms_;
};

// Oracle: the unit's clock. The rate is what the unit's time field says, not when the packets arrived (a busy
// machine delays them): every A1 packet the host receives is stamped exactly one period (10 ms x the divider of
// the configured rate) after the one before (38400 baud carries A1 at 10 and 50 Hz: none is skipped), and the
// driver passed on each of them as a sample.
TEST(Nav440Emulated, StreamsAtTheConfiguredRate) {
  for (double rate_hz : {10.0, 50.0}) {
    EmulatedImu emu(0.0, 0.0);
    auto serial_link = openLink(emu.port->path());
    TapLink link(*serial_link);
    nav440::ImuOptions options;
    options.rate_hz = rate_hz;
    nav440::Imu imu(link, options, emu.clock());
    ASSERT_TRUE(imu.connect());
    const auto period_ms = static_cast<std::uint32_t>(std::lround(1000.0 / rate_hz));
    ASSERT_EQ(static_cast<std::uint32_t>(imu.rateDivider()) * 10u, period_ms);
    link.startTapping();
    const std::size_t n = rate_hz > 20 ? 100 : 30;
    const std::vector<ImuSample> samples = readSamples(imu, n);
    ASSERT_GE(samples.size(), n) << rate_hz << " Hz";
    const std::vector<std::uint32_t>& times = link.a1TimesMs();
    ASSERT_EQ(times.size(), samples.size()) << rate_hz << " Hz: A1 packets received and samples passed on";
    int off_period = 0;
    for (std::size_t k = 1; k < times.size(); ++k) {
      const std::uint32_t step_ms = times[k] - times[k - 1];
      if (step_ms != period_ms && ++off_period <= 5)
        ADD_FAILURE() << rate_hz << " Hz: packet " << k << " stamped " << step_ms << " ms after the one before, not "
                      << period_ms;
    }
    EXPECT_EQ(off_period, 0) << rate_hz << " Hz: steps of the unit's clock other than one period";
    // The count over the unit's time: one packet per period, none twice.
    EXPECT_EQ(times.back() - times.front(), period_ms * (times.size() - 1)) << rate_hz << " Hz";
    const nav440::ImuCounters c = imu.counters();
    EXPECT_EQ(c.gaps, 0u) << rate_hz << " Hz";
    EXPECT_EQ(c.missed, 0u) << rate_hz << " Hz";
    EXPECT_EQ(c.duplicates, 0u) << rate_hz << " Hz";
    EXPECT_EQ(c.samples, samples.size());
  }
}

// Oracle: the unit's clock and the pose source. The device driven directly (no thread, no terminal), with polls
// as a late thread makes them: however far apart the polls, the packets are those of every output tick up to
// the last poll, each stamped with its tick's time and carrying its tick's attitude.
TEST(Nav440Device, ALatePollSendsEveryPacketItOwesStampedWithItsTick) {
  constexpr double kYawRate_rad_s = 0.2;
  const auto yawAt = [](double t_s) { return wrapAngle(-1.0 + kYawRate_rad_s * t_s); };
  emulate::PoseSource source = [&](double t_s) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(yawAt(t_s), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return T;
  };
  emulate::Nav440DeviceConfig config;
  config.power_up.rate_divider = 10;  // 10 Hz: 38400 baud carries it
  emulate::Nav440Device device(source, config);
  nav440::PacketDecoder decoder(nav440::PacketDecoder::Side::Host);
  std::vector<nav440::AngleData> received;
  const auto poll = [&](double t_s, bool line_idle) {
    decoder.feed(device.poll(t_s, line_idle));
    while (std::optional<nav440::Packet> p = decoder.next()) {
      const Result<nav440::AngleData> data = nav440::parseAngleData(*p);
      ASSERT_TRUE(data.isOk()) << data.message();
      received.push_back(*data);
    }
  };
  // Punctual polls every millisecond for 1 s, then polls 0 to 0.45 s apart (the line busy when the poll comes:
  // the bytes of the last one may still be going out), up to 6 s.
  double t = 0.0;
  for (; t < 1.0; t += 0.001) poll(t, true);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> gap(0.0, 0.45);
  for (int k = 0; t < 6.0; ++k) {
    t = std::min(6.0, t + gap(rng));
    poll(t, k % 2 == 0);
  }
  // Ticks 0, 10, ..., 600: every tick at k / 100 s up to t = 6 s that is a multiple of the divider.
  ASSERT_EQ(received.size(), 61u);
  for (std::size_t k = 0; k < received.size(); ++k) {
    EXPECT_EQ(received[k].time_ms, 100u * k) << "packet " << k;
    const ImuSample sample = nav440::toImuSample(received[k], 0.0);
    EXPECT_NEAR(std::remainder(sample.attitude.yaw_rad - yawAt(0.1 * static_cast<double>(k)), 2 * M_PI), 0.0,
                kAngleQuantum_rad + 1e-9)
        << "packet " << k << ": not the attitude of its tick";
  }
  EXPECT_EQ(device.packetsSent(), 61u);
  EXPECT_EQ(device.packetsSkipped(), 0u);
}

TEST(Nav440Emulated, AttitudesAndRatesMatchTheSimulatorAlongTheHillyPath) {
  EmulatedImu emu(0.0, 0.5);  // noise-free: the simulator's truth is exact to A1's rounding
  auto link = openLink(emu.port->path());
  nav440::Imu imu(*link, {}, emu.clock());
  ASSERT_TRUE(imu.connect());
  const std::vector<ImuSample> samples = readSamples(imu, 40);
  ASSERT_GE(samples.size(), 40u);
  double pitch_min = 1e9;
  double pitch_max = -1e9;
  double rate_max = 0.0;
  for (const ImuSample& s : samples) {
    const auto [k, angle] = emu.bestTick(s);
    // Roll, pitch and yaw each rounded by at most half a count.
    ASSERT_LE(angle, std::sqrt(3.0) * kAngleQuantum_rad + 1e-9) << "stamp " << s.t_s << ", tick " << k;
    // The stamp says when on the world's clock the unit measured it (within the line's and the host's delays).
    EXPECT_NEAR(s.t_s, k / kTickHz, 0.25);
    // The mean body rate over the tick before, in TILAM's body frame.
    const Eigen::AngleAxisd delta(emu.trueRotation((k - 1) / kTickHz).transpose() * emu.trueRotation(k / kTickHz));
    const Eigen::Vector3d w_true = delta.angle() * delta.axis() * kTickHz;
    // Half a count, and a margin for a tick the emulator's thread was late for (its rate is then the mean over
    // 20 ms, which on a path this smooth differs by far less).
    EXPECT_LE((s.rate_B_rad_s - w_true).cwiseAbs().maxCoeff(), kRateQuantum_rad_s + 5e-4) << "tick " << k;
    pitch_min = std::min(pitch_min, s.attitude.pitch_rad);
    pitch_max = std::max(pitch_max, s.attitude.pitch_rad);
    rate_max = std::max(rate_max, s.rate_B_rad_s.norm());
  }
  // The robot drove over the hills: the test saw the attitude change.
  EXPECT_GT(pitch_max - pitch_min, 1.0 * kDegToRad);
  EXPECT_GT(rate_max, 10 * kRateQuantum_rad_s);
  EXPECT_GT(emu.world->pathDistance(), 1.0);
}

TEST(Nav440Emulated, TheScenarioNoiseScattersAttitudesByItsSigmaAndBiasesTheRates) {
  EmulatedImu emu(1.0, 0.0);  // the robot stands: the truth is its start pose, its rate zero
  const ImuSensor sensor = emu.world->simulator().config().imu;
  auto link = openLink(emu.port->path());
  nav440::Imu imu(*link, {}, emu.clock());
  ASSERT_TRUE(imu.connect());
  const std::vector<ImuSample> samples = readSamples(imu, 50);
  ASSERT_GE(samples.size(), 50u);
  const EulerZYX truth = eulerFromRotation(emu.trueRotation(0.0));
  double sum_sq = 0.0;
  Eigen::Vector3d rate_sum = Eigen::Vector3d::Zero();
  for (const ImuSample& s : samples) {
    for (double e : {wrapAngle(s.attitude.yaw_rad - truth.yaw_rad), s.attitude.pitch_rad - truth.pitch_rad,
                     wrapAngle(s.attitude.roll_rad - truth.roll_rad)}) {
      EXPECT_LT(std::abs(e), 5 * sensor.attitude_noise_rad + kAngleQuantum_rad);
      sum_sq += e * e;
    }
    rate_sum += s.rate_B_rad_s;
  }
  const double n = static_cast<double>(samples.size());
  const double rms = std::sqrt(sum_sq / (3 * n));
  // 150 draws: the RMS is within about 6 % of sigma (1 standard error); these bounds are 5 of them.
  EXPECT_GT(rms, 0.7 * sensor.attitude_noise_rad);
  EXPECT_LT(rms, 1.3 * sensor.attitude_noise_rad);
  // The mean rate of a standing robot is the unit's constant bias, to the white noise's standard error.
  Eigen::Vector3d bias;
  {
    auto lock = emu.port->lock();
    bias = emu.device->rateBias();
  }
  EXPECT_GT(bias.norm(), 0.0);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_NEAR(rate_sum[axis] / n, bias[axis], 4 * sensor.rate_noise_rad_s / std::sqrt(n) + kRateQuantum_rad_s)
        << "axis " << axis;
  }
}

// Bursts as in the LMS200 test (docs/devices.md §Faults): 5 % of the bytes, 32 at a time.
TEST(Nav440Emulated, CorruptedBurstsLoseSamplesButNeverGiveAWrongOne) {
  emulate::FaultConfig faults;
  faults.corrupt_rate = 0.05;
  faults.corrupt_burst_bytes = 32;
  faults.seed = 7;
  EmulatedImu emu(0.0, 0.5, faults);
  auto link = openLink(emu.port->path());
  nav440::ImuOptions options;
  options.rate_hz = 50.0;
  options.attempts = 20;
  nav440::Imu imu(*link, options, emu.clock());
  const Status s = imu.connect();
  ASSERT_TRUE(s) << s.message();
  const std::vector<ImuSample> samples = readSamples(imu, 150);
  ASSERT_GE(samples.size(), 150u);
  for (const ImuSample& sample : samples) {
    ASSERT_LE(emu.bestTick(sample).second, std::sqrt(3.0) * kAngleQuantum_rad + 1e-9) << "a corrupted sample";
  }
  const nav440::ImuCounters c = imu.counters();
  EXPECT_GT(c.decoder.crc_errors, 0u);
  EXPECT_GT(c.gaps, 0u);
  EXPECT_GE(c.missed, c.gaps);
  EXPECT_GT(emu.port->counters().corrupted, 0u);
}

TEST(Nav440Emulated, ASilentUnitIsAnErrorNamingThePortAndThePing) {
  emulate::FaultConfig faults;
  faults.silent_after_s = 0.0;
  EmulatedImu emu(0.0, 0.0, faults);
  auto link = openLink(emu.port->path());
  nav440::ImuOptions options;
  options.attempts = 2;
  nav440::Imu imu(*link, options, emu.clock());
  const Status s = imu.connect();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find(emu.port->path()), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("did not answer PK"), std::string::npos) << s.message();
  EXPECT_EQ(imu.counters().retries, 1u);
}

TEST(Nav440Emulated, ARateTheLineCannotCarryIsRefusedAtConnect) {
  EmulatedImu emu(0.0, 0.0);
  auto link = openLink(emu.port->path());
  nav440::ImuOptions options;
  options.rate_hz = 100.0;  // 39 bytes of 10 bits, 100 times a second
  nav440::Imu imu(*link, options, emu.clock());
  const Status s = imu.connect();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find(emu.port->path()), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("needs 39000 baud"), std::string::npos) << s.message();
  EXPECT_THROW(nav440::Imu(*link, nav440::ImuOptions{3.0}), std::invalid_argument);
}

TEST(Nav440Emulated, AVanishedPortEndsTheStreamWithAnErrorNamingIt) {
  EmulatedImu emu(0.0, 0.0);
  const std::string path = emu.port->path();
  auto link = openLink(path);
  nav440::Imu imu(*link, {}, emu.clock());
  ASSERT_TRUE(imu.connect());
  ASSERT_FALSE(readSamples(imu, 2).empty());
  emu.port->vanish();
  Status failure;
  for (int k = 0; k < 10 && failure; ++k) failure = imu.read(0.5).status();
  ASSERT_FALSE(failure);
  EXPECT_NE(failure.message().find(path), std::string::npos) << failure.message();
  EXPECT_NE(failure.message().find("stopped working"), std::string::npos) << failure.message();
}

}  // namespace
}  // namespace tilam
