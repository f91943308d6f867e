// The emulated NAV440 of nav440_device.h.
#include "tilam/emulate/nav440_device.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tilam/core/rotation.h"

namespace tilam::emulate {
namespace {

// The unit's algorithm rate; the continuous outputs are divided down from it.
constexpr double kTickHz = 100.0;
constexpr std::uint32_t kMsPerTick = 10;
// Start bit, 8 data bits, stop bit: the line's time of a byte is this over the baud rate.
constexpr double kBitsPerByte = 10.0;
// A pause in the host's bytes this long ends a terminal ping "UUPK" (a person at a terminal types no faster).
constexpr double kInputPauseS = 0.05;
// Mixed into the seed so that the IMU's numbers differ from the other devices' of the same scenario.
constexpr std::uint64_t kSeedSalt = 0x4E4156343430ull;  // "NAV440"

int baudOfCode(std::uint16_t code) {
  switch (code) {
    case 0:
      return 9600;
    case 1:
      return 19200;
    case 2:
      return 38400;
    case 3:
      return 57600;
    default:
      throw std::invalid_argument("Nav440Device: baud code " + std::to_string(code) + " (0 to 3)");
  }
}

}  // namespace

Nav440DeviceConfig Nav440DeviceConfig::fromScenario(const sim::SimulatorConfig& c) {
  Nav440DeviceConfig config;
  config.attitude_noise_rad = c.imu.attitude_noise_rad * c.noise_scale;
  config.rate_noise_rad_s = c.imu.rate_noise_rad_s * c.noise_scale;
  config.rate_bias_rad_s = c.imu.rate_bias_rad_s * c.noise_scale;
  config.seed = c.seed;
  return config;
}

Nav440Device::Nav440Device(PoseSource source, Nav440DeviceConfig config)
    : source_(std::move(source)),
      config_(std::move(config)),
      fields_(config_.power_up),
      baud_(baudOfCode(config_.power_up.baud_code)),
      rng_(config_.seed ^ kSeedSalt) {
  if (!source_) throw std::invalid_argument("Nav440Device: no pose source");
  if (Status s = nav440::validateRateDivider(fields_.rate_divider); !s) throw std::invalid_argument(s.message());
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int axis = 0; axis < 3; ++axis) bias_B_rad_s_[axis] = config_.rate_bias_rad_s * normal(rng_);
}

std::int64_t Nav440Device::tickAt(double t_s) const { return static_cast<std::int64_t>(std::floor(t_s * kTickHz)); }

void Nav440Device::tick(std::int64_t k) {
  if (k <= tick_) return;
  const double t_s = static_cast<double>(k) / kTickHz;
  const Eigen::Matrix3d R_W_B = source_(t_s).linear();
  std::normal_distribution<double> normal(0.0, 1.0);
  ImuSample sample;
  // As the simulator: the true angles plus white noise; the mean body rate since the last tick, so that
  // R = R_prev exp([w] dt), plus the bias and white noise (0 at the first tick).
  const EulerZYX truth = eulerFromRotation(R_W_B);
  sample.attitude.yaw_rad = wrapAngle(truth.yaw_rad + config_.attitude_noise_rad * normal(rng_));
  sample.attitude.pitch_rad = truth.pitch_rad + config_.attitude_noise_rad * normal(rng_);
  sample.attitude.roll_rad = wrapAngle(truth.roll_rad + config_.attitude_noise_rad * normal(rng_));
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  if (tick_ >= 0) {
    const Eigen::AngleAxisd delta(R_W_B_prev_.transpose() * R_W_B);
    w = delta.angle() * delta.axis() * kTickHz / static_cast<double>(k - tick_);
  }
  for (int axis = 0; axis < 3; ++axis)
    sample.rate_B_rad_s[axis] = w[axis] + bias_B_rad_s_[axis] + config_.rate_noise_rad_s * normal(rng_);
  latest_ = nav440::fromImuSample(sample);
  // Specific force of a unit at rest (the robot's own accelerations are small and not modelled): gravity's
  // reaction, +1 g along the world's up in TILAM's body frame, into the NAV440's forward-right-down axes.
  const Eigen::Vector3d f_B_g = R_W_B.transpose() * Eigen::Vector3d::UnitZ();
  latest_.accel_g = {f_B_g.x(), -f_B_g.y(), -f_B_g.z()};
  latest_.rate_temp_c = {config_.temperature_c, 0.0, 0.0};
  latest_.time_ms = config_.time_offset_ms + static_cast<std::uint32_t>(k) * kMsPerTick;  // modulo 2^32
  R_W_B_prev_ = R_W_B;
  tick_ = k;
}

void Nav440Device::receive(const std::uint8_t* bytes, std::size_t n, double t_s) {
  last_input_s_ = t_s;
  decoder_.feed(bytes, n);
  while (std::optional<nav440::Packet> command = decoder_.next()) handle(*command, t_s);
}

void Nav440Device::handle(const nav440::Packet& command, double t_s) {
  advance(tickAt(t_s));  // a polled packet carries the latest tick
  const std::uint16_t baud_code = fields_.baud_code;
  const std::vector<nav440::Packet> replies = nav440::deviceReplies(command, fields_, latest_);
  for (const nav440::Packet& p : replies) queue_.push_back({t_s + config_.reply_delay_s, nav440::encode(p), 0});
  // A new rate applies once the replies have gone out at the old one.
  if (fields_.baud_code != baud_code && !queue_.empty()) queue_.back().baud_after = baudOfCode(fields_.baud_code);
  ++commands_;
}

void Nav440Device::send(const std::vector<std::uint8_t>& bytes, double t_s) {
  out_.insert(out_.end(), bytes.begin(), bytes.end());
  line_free_s_ = std::max(line_free_s_, t_s) + static_cast<double>(bytes.size()) * kBitsPerByte / baud_;
}

bool Nav440Device::sendRepliesDue(double t_s) {
  while (!queue_.empty() && queue_.front().at_s <= t_s) {
    const Scheduled s = std::move(queue_.front());
    queue_.pop_front();
    send(s.bytes, s.at_s);
    if (s.baud_after != 0) {
      baud_pending_ = s.baud_after;
      return false;
    }
  }
  return true;
}

void Nav440Device::advance(std::int64_t k) {
  // From power-up (the first call's tick) on, every tick once.
  for (std::int64_t j = tick_ < 0 ? k : tick_ + 1; j <= k; ++j) {
    const double t_j = static_cast<double>(j) / kTickHz;
    tick(j);
    if (baud_pending_ == 0) sendRepliesDue(t_j);
    const std::int64_t divider = fields_.rate_divider;
    if (divider <= 0) {
      next_output_tick_ = j + 1;  // no output owed while it is off
      continue;
    }
    if (j < next_output_tick_) continue;
    next_output_tick_ = (j / divider + 1) * divider;
    // The continuous packet of tick j, when the line (at its rate, on the unit's clock) has carried everything
    // before it by then and no reply or rate change is waiting.
    if (line_free_s_ <= t_j + 1e-9 && queue_.empty() && baud_pending_ == 0) {
      send(nav440::encode(nav440::angleDataPacket(latest_, fields_.continuous_type)), t_j);
      ++packets_sent_;
    } else {
      ++packets_skipped_;
    }
  }
}

std::vector<std::uint8_t> Nav440Device::poll(double t_s, bool line_idle) {
  if (decoder_.pending() > 0 && t_s - last_input_s_ > kInputPauseS) {
    if (std::optional<nav440::Packet> ping = decoder_.idle()) handle(*ping, t_s);
  }
  // Every tick up to now, in order: a late call sends what each tick owed, stamped with that tick's time.
  advance(tickAt(t_s));
  if (baud_pending_ == 0) sendRepliesDue(t_s);
  std::vector<std::uint8_t> out;
  out.swap(out_);
  if (baud_pending_ != 0 && out.empty() && line_idle) {
    baud_ = baud_pending_;
    baud_pending_ = 0;
    line_free_s_ = t_s;
  }
  return out;
}

}  // namespace tilam::emulate
