// The Pioneer ARCOS driver (robot.h) through a real serial port (tilam::serial) on the pseudo-terminal of an
// emulated Pioneer (tilam::emulate::ArcosDevice) driving a simulator world: the handshake, a stale connection,
// speed commands against the world's distance over ground, stop, the watchdog, encoder noise, corrupted lines
// and a port that vanishes. Every wait is bounded by the driver's timeouts or a loop on the world's clock.
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <thread>

#include <gtest/gtest.h>

#include "paper_world.h"

#include "tilam/drivers/arcos/robot.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/emulate/arcos_device.h"
#include "tilam/emulate/emulated_world.h"
#include "tilam/emulate/pty_port.h"
#include "tilam/serial/serial_port.h"

namespace tilam {
namespace {

double yawOf(const Eigen::Isometry3d& T) { return std::atan2(T.linear()(1, 0), T.linear()(0, 0)); }

struct EmulatedPioneer {
  std::shared_ptr<emulate::EmulatedWorld> world;
  emulate::ArcosDeviceConfig config;
  std::unique_ptr<emulate::PtyPort> port;
  emulate::ArcosDevice* device = nullptr;

  explicit EmulatedPioneer(double noise_scale = 0.0, const emulate::FaultConfig& faults = {},
                           const emulate::ArcosDeviceConfig& device_config = {})
      : world(test::paperWorld(noise_scale)), config(device_config) {
    auto dev = std::make_unique<emulate::ArcosDevice>(world, config);
    device = dev.get();
    auto w = world;
    auto p = emulate::PtyPort::open(std::move(dev), faults, [w] { return w->now(); });
    EXPECT_TRUE(p.isOk()) << p.message();
    port = std::move(*p);
  }
  /// The world's robot's distance over ground from the path's start: what its wheels roll.
  double groundM() const { return world->simulator().groundDistance(world->pathDistance()); }
  arcos::RobotOptions options() const {
    arcos::RobotOptions o;
    o.baud = config.baud;
    auto w = world;
    o.clock = [w] { return w->now(); };
    return o;
  }
};

std::unique_ptr<drivers::ByteLink> openAt(const std::string& path, int baud = 9600) {
  auto link = serial::openSerialPort(path, baud);
  EXPECT_TRUE(link.isOk()) << link.message();
  return std::move(*link);
}

// Reads SIPs for `seconds` of the world's clock.
std::vector<arcos::SipReading> readFor(arcos::Robot& robot, const emulate::EmulatedWorld& world, double seconds) {
  std::vector<arcos::SipReading> all;
  const double end = world.now() + seconds;
  while (world.now() < end) {
    auto sips = robot.readSips(0.2);
    EXPECT_TRUE(sips.isOk()) << sips.message();
    if (!sips) break;
    all.insert(all.end(), sips->begin(), sips->end());
  }
  return all;
}

// Reads SIPs until `done` (called under the port's lock after each read) holds. `limit_s` of the world's clock
// bounds the wait for a device that never gets there; it is no measure of anything.
template <class Done>
std::vector<arcos::SipReading> readUntil(arcos::Robot& robot, EmulatedPioneer& emu, Done done, double limit_s = 30.0) {
  std::vector<arcos::SipReading> all;
  const double end = emu.world->now() + limit_s;
  for (;;) {
    {
      auto lock = emu.port->lock();
      if (done(all)) return all;
    }
    if (emu.world->now() > end) {
      ADD_FAILURE() << "not there after " << limit_s << " s of the world's clock";
      return all;
    }
    auto sips = robot.readSips(0.2);
    EXPECT_TRUE(sips.isOk()) << sips.message();
    if (!sips) return all;
    all.insert(all.end(), sips->begin(), sips->end());
  }
}

// Commands `speed`, reads until the emulated drive is at it, then `cycles` more SIP cycles. Every reading, and
// the device's number of the first SIP built at the setpoint.
struct Cruise {
  std::vector<arcos::SipReading> readings;
  std::uint64_t cruise_from = 0;
};
Cruise cruiseAt(arcos::Robot& robot, EmulatedPioneer& emu, double speed, std::uint64_t cycles) {
  Cruise c;
  EXPECT_TRUE(robot.commandSpeed(speed));
  c.readings = readUntil(robot, emu, [&](const std::vector<arcos::SipReading>&) {
    if (emu.device->driveSpeedMps() != speed) return false;
    c.cruise_from = emu.device->sipsSent();
    return true;
  });
  const auto more = readUntil(robot, emu, [&](const std::vector<arcos::SipReading>&) {
    return emu.device->sipsSent() >= c.cruise_from + cycles + 1;
  });
  c.readings.insert(c.readings.end(), more.begin(), more.end());
  return c;
}

// The device's number of each reading (0: the first SIP it sent), found in order in its log of SIPs sent.
std::vector<std::uint64_t> sipNumbers(const std::vector<arcos::SipReading>& readings, EmulatedPioneer& emu) {
  auto lock = emu.port->lock();
  const std::deque<arcos::StandardSip>& sent = emu.device->sentSips();
  const std::uint64_t first = emu.device->sipsSent() - sent.size();
  std::vector<std::uint64_t> numbers;
  std::size_t at = 0;
  for (const auto& r : readings) {
    while (at < sent.size() && sent[at] != r.sip) ++at;
    if (at == sent.size()) {
      ADD_FAILURE() << "a SIP the robot never sent (or no longer in its log), at " << r.sample.t_s;
      return {};
    }
    numbers.push_back(first + at);
    ++at;
  }
  return numbers;
}

// The distance between two SIPs' positions (XPOS, YPOS: 15-bit counters that wrap), mm.
double stepMm(const arcos::SipReading& a, const arcos::SipReading& b, const arcos::ConversionFactors& f) {
  const auto delta = [](int p, int q) { return static_cast<double>(((q - p) % 32768 + 49152) % 32768 - 16384); };
  return std::hypot(delta(a.sip.x, b.sip.x), delta(a.sip.y, b.sip.y)) * f.dist_conv_mm;
}

TEST(ArcosEmulated, HandshakeReadsTheIdentityOpensAndEnablesTheMotors) {
  EmulatedPioneer emu;
  auto link = openAt(emu.port->path());
  arcos::Robot robot(*link, emu.options());
  ASSERT_TRUE(robot.connect());
  EXPECT_EQ(robot.identity(), emu.config.identity);
  EXPECT_EQ(robot.counters().sync_packets, 3u);
  EXPECT_EQ(robot.counters().sync_timeouts, 0u);
  {
    auto lock = emu.port->lock();
    EXPECT_TRUE(emu.device->connected());
    EXPECT_TRUE(emu.device->open());
    EXPECT_TRUE(emu.device->motorsEnabled());
  }
  const auto sips = readFor(robot, *emu.world, 0.6);
  ASSERT_GE(sips.size(), 3u);
  for (std::size_t k = 0; k < sips.size(); ++k) {
    EXPECT_TRUE(sips[k].sip.motorsEnabled());
    EXPECT_EQ(sips[k].sample.speed_m_s, 0.0);
    EXPECT_EQ(sips[k].distance_m, 0.0);
    EXPECT_LE(sips[k].sample.t_s, emu.world->now());
    if (k > 0) {
      EXPECT_GT(sips[k].sample.t_s, sips[k - 1].sample.t_s);
    }
  }
  ASSERT_TRUE(robot.close());
  EXPECT_FALSE(robot.isConnected());
  // CLOSE takes the robot back to waiting for a handshake (bounded wait for the bytes to arrive).
  bool closed = false;
  for (int k = 0; k < 100 && !closed; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    auto lock = emu.port->lock();
    closed = !emu.device->connected() && !emu.device->open();
  }
  EXPECT_TRUE(closed);
}

TEST(ArcosEmulated, ARobotStillOpenForAnEarlierClientIsClosedFirst) {
  EmulatedPioneer emu;
  {
    // A client that connected by hand and went away without CLOSE: the robot keeps sending SIPs.
    auto link = openAt(emu.port->path());
    for (const arcos::Command& c :
         {arcos::sync0Command(), arcos::sync1Command(), arcos::sync2Command(), arcos::openCommand()}) {
      ASSERT_TRUE(link->write(arcos::encode(c)));
      ASSERT_TRUE(link->read(0.3).isOk());
    }
    bool open = false;
    for (int k = 0; k < 100 && !open; ++k) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      auto lock = emu.port->lock();
      open = emu.device->open();
    }
    ASSERT_TRUE(open);
  }
  auto link = openAt(emu.port->path());
  arcos::Robot robot(*link, emu.options());
  ASSERT_TRUE(robot.connect());
  EXPECT_GE(robot.counters().closed_stale, 1u);
  EXPECT_EQ(robot.identity(), emu.config.identity);
  EXPECT_FALSE(readFor(robot, *emu.world, 0.3).empty());
}

// Oracle: the world's robot and the SIP cycle's clock, not the host's: once the drive runs at the setpoint, every
// SIP reports the commanded speed and lies one cycle of driving (speed x sip_period_s) beyond the one before; after
// STOP the odometry's distance is the world's distance over ground.
TEST(ArcosEmulated, DrivesAtTheCommandedSpeedAndTheOdometryAgreesWithTheWorld) {
  EmulatedPioneer emu(0.0);  // noise-free: the world is an exact oracle, to the SIP quantisation
  auto link = openAt(emu.port->path());
  arcos::Robot robot(*link, emu.options());
  ASSERT_TRUE(robot.connect());
  const double ground0 = emu.groundM();
  const double s0 = emu.world->pathDistance();
  const double yaw0 = yawOf(emu.world->basePose(emu.world->now()));

  const double speed = 0.5;
  // Until the drive has reached the setpoint (0.5 m/s^2: about 1 s), then 25 SIP cycles (2.5 s: longer than the
  // 2 s watchdog, so read()'s PULSEs must keep the robot going).
  constexpr std::uint64_t kCruise = 25;
  Cruise cruise = cruiseAt(robot, emu, speed, kCruise);
  std::vector<arcos::SipReading>& driving = cruise.readings;
  const std::uint64_t cruise_from = cruise.cruise_from;
  ASSERT_TRUE(robot.stop());
  // Until the drive has stopped, and then two SIPs built after it: the last one is where the robot stands.
  std::uint64_t stopped_at = 0;
  const auto braking = readUntil(robot, emu, [&](const std::vector<arcos::SipReading>& read) {
    if (stopped_at == 0 && emu.device->driveSpeedMps() == 0.0) stopped_at = emu.device->sipsSent();
    return stopped_at > 0 && !read.empty() && emu.device->sipsSent() >= stopped_at + 2 &&
           read.back().sip == emu.device->sentSips().back();
  });
  ASSERT_FALSE(braking.empty());

  const std::vector<std::uint64_t> numbers = sipNumbers(driving, emu);
  ASSERT_EQ(numbers.size(), driving.size());
  const arcos::ConversionFactors& f = emu.config.factors;
  const double cycle_mm = speed * emu.config.sip_period_s * 1000.0;
  int cruising = 0, steps = 0;
  for (std::size_t k = 0; k < driving.size(); ++k) {
    EXPECT_LE(driving[k].sample.speed_m_s, speed + 0.001) << "SIP " << numbers[k] << ": above the setpoint";
    if (numbers[k] < cruise_from) continue;
    EXPECT_NEAR(driving[k].sample.speed_m_s, speed, 0.001) << "SIP " << numbers[k];  // 1 mm/s: L VEL, R VEL
    ++cruising;
    // One cycle at the speed since the SIP before, to the counters' rounding (half a mm each, on each axis).
    if (k > 0 && numbers[k - 1] + 1 == numbers[k] && numbers[k - 1] >= cruise_from) {
      EXPECT_NEAR(stepMm(driving[k - 1], driving[k], f), cycle_mm, 1.5) << "SIP " << numbers[k];
      ++steps;
    }
  }
  EXPECT_GE(cruising, static_cast<int>(kCruise)) << "every SIP sent at the setpoint came";
  EXPECT_GE(steps, static_cast<int>(kCruise) - 1);
  EXPECT_EQ(braking.back().sample.speed_m_s, 0.0);
  {
    auto lock = emu.port->lock();
    EXPECT_EQ(emu.device->watchdogTrips(), 0u);
    EXPECT_EQ(emu.device->setpointMps(), 0.0);
  }

  const double driven = emu.groundM() - ground0;
  const double along_path = emu.world->pathDistance() - s0;  // horizontal: shorter on the incline
  EXPECT_LT(along_path, driven);
  EXPECT_GT(along_path, 0.95 * driven);
  // The odometry's distance is the wheels' distance over ground, to the millimetre counters.
  EXPECT_NEAR(robot.distanceM(), driven, 0.01);
  EXPECT_NEAR(braking.back().distance_m, robot.distanceM(), 1e-12);
  // The pose: on the arch the chord is shorter than the distance; the heading turned with the world's robot.
  const double chord = std::hypot(robot.pose().x_m, robot.pose().y_m);
  EXPECT_LE(chord, robot.distanceM() + 0.002);
  EXPECT_GT(chord, 0.95 * robot.distanceM());
  const double yaw1 = yawOf(emu.world->basePose(emu.world->now()));
  EXPECT_NEAR(robot.pose().theta_rad, std::remainder(yaw1 - yaw0, 2 * M_PI), 0.005);

  // Stopped: the world's robot stays where it is, SIP after SIP.
  const double s_stopped = emu.world->pathDistance();
  std::uint64_t still_from = 0;
  const auto still = readUntil(robot, emu, [&](const std::vector<arcos::SipReading>& read) {
    if (still_from == 0) still_from = emu.device->sipsSent() + 1;
    return read.size() >= 3 && emu.device->sipsSent() >= still_from + 3;
  });
  EXPECT_EQ(emu.world->pathDistance(), s_stopped);
  for (const auto& r : still) EXPECT_EQ(r.sample.speed_m_s, 0.0);
}

// Oracle: the scenario's encoder model (simulator.h), recovered from the SIPs at the setpoint. Their speed is
// v (1 + slip) + noise: the white noise's sigma comes back from the differences of consecutive speeds (the slip
// hardly moves in one cycle; its share, and the rounding's, are taken out), within 4 standard errors of the
// variance for that many differences; the slip (one slowly varying draw over a few seconds) is the same in the
// reported speeds and in the distance counters, and a draw of the scenario's sigma.
TEST(ArcosEmulated, EncoderSlipAndNoiseComeFromTheScenario) {
  emulate::ArcosDeviceConfig fast;  // SIPs at 100 Hz on a 115200 baud line: hundreds of samples in seconds
  fast.baud = 115200;
  fast.sip_period_s = 0.01;
  EmulatedPioneer emu(1.0, {}, fast);
  const sim::SimulatorConfig& scenario = emu.world->simulator().config();
  ASSERT_EQ(scenario.slip_model, sim::SlipModel::Constant) << "no grade slip in this oracle";
  const double sigma_noise = scenario.odometry.speed_noise_m_s * scenario.noise_scale;
  const double sigma_slip = scenario.odometry.slip_fraction * scenario.noise_scale;
  ASSERT_GT(sigma_noise, 0.0);
  ASSERT_GT(sigma_slip, 0.0);

  auto link = openAt(emu.port->path(), fast.baud);
  arcos::Robot robot(*link, emu.options());
  ASSERT_TRUE(robot.connect());
  const double ground0 = emu.groundM();
  const double speed = 0.5;
  constexpr std::uint64_t kCruise = 400;
  Cruise cruise = cruiseAt(robot, emu, speed, kCruise);
  const std::vector<arcos::SipReading>& readings = cruise.readings;
  const std::uint64_t cruise_from = cruise.cruise_from;
  const std::vector<std::uint64_t> numbers = sipNumbers(readings, emu);
  ASSERT_EQ(numbers.size(), readings.size());
  ASSERT_TRUE(robot.stop());
  readUntil(robot, emu, [&](const std::vector<arcos::SipReading>&) { return emu.device->driveSpeedMps() == 0.0; });
  readFor(robot, *emu.world, 0.1);
  const double driven = emu.groundM() - ground0;

  // The SIPs at the setpoint, consecutive ones only.
  std::vector<const arcos::SipReading*> at_speed;
  for (std::size_t k = 0; k < readings.size(); ++k) {
    if (numbers[k] < cruise_from) continue;
    if (!at_speed.empty()) {
      ASSERT_EQ(numbers[k], numbers[k - 1] + 1) << "a SIP at the setpoint was lost";
    }
    at_speed.push_back(&readings[k]);
  }
  ASSERT_GE(at_speed.size(), kCruise);
  const double n = static_cast<double>(at_speed.size());

  // The noise: E[(v_k+1 - v_k)^2] / 2 = sigma_noise^2 + (v sigma_slip)^2 (1 - phi^2) / 2 + rounding, phi the slip's
  // correlation over one cycle and the rounding that of (L VEL + R VEL) / 2 (two independent halves of a mm/s).
  double sum_d2 = 0.0;
  for (std::size_t k = 1; k < at_speed.size(); ++k) {
    const double d = at_speed[k]->sample.speed_m_s - at_speed[k - 1]->sample.speed_m_s;
    sum_d2 += d * d;
  }
  const double m = n - 1.0;
  const double phi = std::exp(-fast.sip_period_s / scenario.slip_correlation_time_s);
  const double quantum = emu.config.factors.vel_conv_mm_s / 1000.0;
  const double rounding = 2.0 * quantum * quantum / 12.0 / 4.0;
  const double slip_share = std::pow(speed * sigma_slip, 2) * (1.0 - phi * phi) / 2.0;
  const double noise_var = sum_d2 / m / 2.0 - slip_share - rounding;
  // Differences of white noise: var(d^2) = 8 sigma^4, neighbours' covariance 2 sigma^4, so the variance of the
  // estimate is 3 sigma^4 / m.
  const double noise_var_se = std::sqrt(3.0 / m) * sigma_noise * sigma_noise;
  EXPECT_NEAR(noise_var, sigma_noise * sigma_noise, 4.0 * noise_var_se)
      << "recovered sigma " << std::sqrt(std::max(0.0, noise_var)) << " m/s, configured " << sigma_noise << " from "
      << m << " differences";

  // The slip over those SIPs, twice: from the mean reported speed, and from the counters' distance against the
  // world's (speed x cycle each, exactly). They differ by the noise's mean and the counters' rounding only.
  double sum_v = 0.0;
  for (const auto* r : at_speed) sum_v += r->sample.speed_m_s;
  const double slip_from_speed = sum_v / n / speed - 1.0;
  double counted_mm = 0.0;
  for (std::size_t k = 1; k < at_speed.size(); ++k)
    counted_mm += stepMm(*at_speed[k - 1], *at_speed[k], emu.config.factors);
  const double world_mm = speed * fast.sip_period_s * 1000.0 * m;
  const double slip_from_distance = counted_mm / world_mm - 1.0;
  const double slip_se = sigma_noise / speed / std::sqrt(n) + 2.0 / world_mm;
  EXPECT_NEAR(slip_from_speed, slip_from_distance, 4.0 * slip_se);
  // A draw of the scenario's slip: within 4 sigma, and there (the counters resolve it).
  EXPECT_LT(std::abs(slip_from_distance), 4.0 * sigma_slip);
  EXPECT_GT(std::abs(slip_from_distance), 4.0 * slip_se) << "no slip in the counters";
  // The whole run's odometry is off by about that slip.
  EXPECT_NEAR(robot.distanceM() / driven, 1.0, 4 * sigma_slip);
}

TEST(ArcosEmulated, TheWatchdogStopsARobotWhoseClientWentSilent) {
  EmulatedPioneer emu;
  auto link = openAt(emu.port->path());
  arcos::Robot robot(*link, emu.options());
  ASSERT_TRUE(robot.connect());
  ASSERT_TRUE(robot.commandSpeed(0.5));
  readFor(robot, *emu.world, 1.5);
  ASSERT_GT(emu.world->speed(emu.world->now()), 0.3);
  // The client stops talking (no read(), so no PULSE).
  const double t_silent = emu.world->now();
  double t_stopped = -1;
  while (emu.world->now() < t_silent + 8.0) {
    if (emu.world->speed(emu.world->now()) == 0.0) {
      t_stopped = emu.world->now();
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_GE(t_stopped, 0.0) << "the robot was still driving 8 s after its client went silent";
  // Not before the watchdog time since the last PULSE (sent at most pulse_interval_s before t_silent).
  EXPECT_GE(t_stopped - t_silent, emu.config.watchdog_s - robot.options().pulse_interval_s);
  {
    auto lock = emu.port->lock();
    EXPECT_TRUE(emu.device->watchdogTripped());
    EXPECT_EQ(emu.device->watchdogTrips(), 1u);
  }
  // ARCOS resumes the setpoint once the client talks again.
  const auto resumed = readFor(robot, *emu.world, 1.5);
  ASSERT_FALSE(resumed.empty());
  EXPECT_GT(resumed.back().sample.speed_m_s, 0.3);
  ASSERT_TRUE(robot.stop());
}

// Bursts of 32 corrupted bytes cover 5 % of what the robot sends: SIPs are lost, but every SIP the driver
// passes on is one the robot sent, and the distance still agrees with the world. SIPs at 100 Hz on a 115200
// baud line, so that a few hundred SIPs meet a few dozen bursts.
TEST(ArcosEmulated, CorruptedBurstsLoseSipsButNeverGiveAWrongOne) {
  emulate::FaultConfig faults;
  faults.corrupt_rate = 0.05;
  faults.corrupt_burst_bytes = 32;
  faults.seed = 7;
  emulate::ArcosDeviceConfig fast;
  fast.baud = 115200;
  fast.sip_period_s = 0.01;
  EmulatedPioneer emu(0.0, faults, fast);
  auto link = openAt(emu.port->path(), fast.baud);
  arcos::Robot robot(*link, emu.options());
  ASSERT_TRUE(robot.connect());
  const double ground0 = emu.groundM();
  ASSERT_TRUE(robot.commandSpeed(0.3));
  auto readings = readFor(robot, *emu.world, 4.0);
  ASSERT_TRUE(robot.stop());
  const auto braking = readFor(robot, *emu.world, 1.5);
  readings.insert(readings.end(), braking.begin(), braking.end());

  std::deque<arcos::StandardSip> sent;
  std::uint64_t sips_sent = 0;
  {
    auto lock = emu.port->lock();
    sent = emu.device->sentSips();
    sips_sent = emu.device->sipsSent();
  }
  ASSERT_LT(sips_sent, fast.sip_log_size) << "the device's log no longer holds every SIP";
  // In order: each SIP read is found among those sent after the one before it.
  std::size_t at = 0;
  for (const auto& r : readings) {
    while (at < sent.size() && sent[at] != r.sip) ++at;
    ASSERT_LT(at, sent.size()) << "a SIP the robot never sent got through, at " << r.sample.t_s;
    ++at;
  }
  const auto c = robot.counters();
  EXPECT_GT(emu.port->counters().corrupted, 0u);
  EXPECT_GT(c.decoder.checksum_errors + c.decoder.bad_lengths, 10u);
  EXPECT_LT(c.sips, sips_sent);                             // some were lost ...
  EXPECT_GT(static_cast<double>(c.sips), 0.8 * sips_sent);  // ... most came
  EXPECT_NEAR(robot.distanceM(), emu.groundM() - ground0, 0.01);
}

TEST(ArcosEmulated, ASilentRobotIsAnErrorNamingThePort) {
  emulate::FaultConfig faults;
  faults.silent_after_s = 0.0;
  EmulatedPioneer emu(0.0, faults);
  auto link = openAt(emu.port->path());
  auto options = emu.options();
  options.sync_timeout_s = 0.2;
  options.sync_attempts = 4;
  arcos::Robot robot(*link, options);
  const Status s = robot.connect();
  ASSERT_FALSE(s);
  EXPECT_NE(s.message().find(emu.port->path()), std::string::npos) << s.message();
  EXPECT_NE(s.message().find("handshake"), std::string::npos) << s.message();
  EXPECT_FALSE(robot.isConnected());
}

TEST(ArcosEmulated, AVanishedPortEndsWithAnErrorNamingIt) {
  EmulatedPioneer emu;
  const std::string path = emu.port->path();
  auto link = openAt(path);
  arcos::Robot robot(*link, emu.options());
  ASSERT_TRUE(robot.connect());
  ASSERT_TRUE(robot.readSips(1.0).isOk());
  emu.port->vanish();
  Status failure;
  for (int k = 0; k < 10 && failure; ++k) failure = robot.readSips(0.5).status();
  ASSERT_FALSE(failure);
  EXPECT_NE(failure.message().find(path), std::string::npos) << failure.message();
}

}  // namespace
}  // namespace tilam
