// The emulated Pioneer of arcos_device.h.
#include "tilam/emulate/arcos_device.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tilam::emulate {
namespace {

constexpr double kPi = 3.14159265358979323846;

double wrapPi(double a) { return std::remainder(a, 2.0 * kPi); }

std::int16_t toInt16(double v) {
  const double r = std::round(v);
  return static_cast<std::int16_t>(std::clamp(r, -32768.0, 32767.0));
}

// A position in counter units on the 15-bit circle of XPOS and YPOS.
std::uint16_t toCounter(double units) {
  const auto r = static_cast<std::int64_t>(std::llround(units));
  return static_cast<std::uint16_t>(((r % 32768) + 32768) % 32768);
}

}  // namespace

Status ArcosDeviceConfig::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (Status s = factors.validate(); !s) return s;
  if (baud <= 0) return Error("ARCOS device: baud must be positive");
  if (!positive(sip_period_s)) return Error("ARCOS device: sip_period_s must be positive");
  if (!positive(watchdog_s)) return Error("ARCOS device: watchdog_s must be positive");
  if (!std::isfinite(reply_delay_s) || reply_delay_s < 0) return Error("ARCOS device: reply_delay_s must be >= 0");
  if (!positive(max_speed_m_s)) return Error("ARCOS device: max_speed_m_s must be positive");
  return Status::ok();
}

ArcosDevice::ArcosDevice(std::shared_ptr<EmulatedWorld> world, ArcosDeviceConfig config)
    : world_(std::move(world)), config_(std::move(config)) {
  if (!world_) throw std::invalid_argument("ArcosDevice: no world");
  if (Status s = config_.validate(); !s) throw std::invalid_argument(s.message());
  const sim::SimulatorConfig& c = world_->simulator().config();
  acceleration_m_s2_ = c.acceleration_m_s2;
  rng_.seed(c.seed ^ 0x415243ull);  // its own stream, apart from the laser's
}

void ArcosDevice::receive(const std::uint8_t* bytes, std::size_t n, double t_s) {
  decoder_.feed(bytes, n);
  while (auto p = decoder_.next()) {
    // Any packet from the client feeds the watchdog; a held robot resumes its setpoint.
    last_heard_s_ = t_s;
    tripped_ = false;
    auto c = arcos::parseCommand(*p);
    if (!c) continue;  // ARCOS ignores what it cannot read
    handle(*c, t_s);
  }
}

void ArcosDevice::handleSync(std::uint8_t number, double t_s) {
  const double at = t_s + config_.reply_delay_s;
  auto echo = [&](arcos::Packet p) { replies_.emplace_back(at, arcos::encode(p)); };
  switch (state_) {
    case State::WaitSync0:
      if (number == arcos::command::kSync0) {
        echo(arcos::sync0Reply());
        state_ = State::WaitSync1;
      }
      break;
    case State::WaitSync1:
    case State::WaitSync2: {
      const bool awaited = number == (state_ == State::WaitSync1 ? arcos::command::kSync1 : arcos::command::kSync2);
      if (number == arcos::command::kSync0) {
        echo(arcos::sync0Reply());  // a client starting over
        state_ = State::WaitSync1;
      } else if (!awaited) {
        state_ = State::WaitSync0;
      } else if (state_ == State::WaitSync1) {
        echo(arcos::sync1Reply());
        state_ = State::WaitSync2;
      } else {
        echo(arcos::sync2Reply(config_.identity));
        state_ = State::Connected;
      }
      break;
    }
    case State::Connected:
      break;
  }
}

void ArcosDevice::handle(const arcos::Command& c, double t_s) {
  ++commands_;
  if (state_ != State::Connected) {
    if (c.number <= arcos::command::kSync2) handleSync(c.number, t_s);
    return;
  }
  switch (c.number) {
    case arcos::command::kPulse:
      break;
    case arcos::command::kOpen:
      if (!open_) openStream(t_s);
      break;
    case arcos::command::kClose:
      closeConnection();
      break;
    case arcos::command::kEnable:
      if (!open_) break;
      motors_ = c.intArgument().value_or(0) != 0;
      if (!motors_) {
        // Motor power off: the drive stops where it is.
        setpoint_m_s_ = 0.0;
        drive_m_s_ = 0.0;
        world_->commandSpeed(0.0, t_s);
      }
      break;
    case arcos::command::kVel:
      // The world's robot drives its path forward only: a reverse setpoint stops it.
      if (open_ && motors_)
        setpoint_m_s_ = std::clamp(c.intArgument().value_or(0) / 1000.0, 0.0, config_.max_speed_m_s);
      break;
    case arcos::command::kStop:
      setpoint_m_s_ = 0.0;
      break;
    case arcos::command::kEStop:
      setpoint_m_s_ = 0.0;
      drive_m_s_ = 0.0;
      world_->commandSpeed(0.0, t_s);
      break;
    default:
      break;  // RVEL and the commands TILAM does not use: the emulated robot follows its path
  }
}

void ArcosDevice::openStream(double t_s) {
  open_ = true;
  last_heard_s_ = t_s;
  next_sip_s_ = t_s + config_.reply_delay_s;
  last_sip_s_ = t_s;
  // The odometry starts at (0, 0, 0) with the connection, from where the world's robot stands.
  const Eigen::Isometry3d T_W_B = world_->basePose(t_s);
  yaw_rad_ = std::atan2(T_W_B.linear()(1, 0), T_W_B.linear()(0, 0));
  ground_m_ = world_->simulator().groundDistance(world_->pathDistance());
  x_mm_ = y_mm_ = theta_rad_ = 0.0;
  const sim::SimulatorConfig& c = world_->simulator().config();
  slip_ = c.odometry.slip_fraction * c.noise_scale * normal_(rng_);
}

void ArcosDevice::closeConnection() {
  // The robot decelerates to a stop with its motors then off (drive() ramps the speed down).
  open_ = false;
  motors_ = false;
  tripped_ = false;
  setpoint_m_s_ = 0.0;
  state_ = State::WaitSync0;
}

void ArcosDevice::drive(double t_s) {
  const double dt = std::max(0.0, t_s - last_drive_s_);
  last_drive_s_ = t_s;
  if (open_ && !tripped_ && t_s - last_heard_s_ > config_.watchdog_s) {
    tripped_ = true;
    ++watchdog_trips_;
  }
  const double target = open_ && motors_ && !tripped_ ? setpoint_m_s_ : 0.0;
  const double step = acceleration_m_s2_ * dt;
  const double next = drive_m_s_ + std::clamp(target - drive_m_s_, -step, step);
  if (next != drive_m_s_) {
    drive_m_s_ = next;
    world_->commandSpeed(drive_m_s_, t_s);
  }
}

std::vector<std::uint8_t> ArcosDevice::sip(double t_s) {
  const sim::SimulatorConfig& c = world_->simulator().config();
  const arcos::ConversionFactors& f = config_.factors;
  const double dt = std::max(0.0, t_s - last_sip_s_);
  last_sip_s_ = t_s;

  // Where the world's robot is now.
  const double v = world_->speed(t_s);
  const Eigen::Isometry3d T_W_B = world_->basePose(t_s);
  const double yaw = std::atan2(T_W_B.linear()(1, 0), T_W_B.linear()(0, 0));
  const double ground = world_->simulator().groundDistance(world_->pathDistance());
  const double d_ground_m = ground - ground_m_;
  const double d_yaw = wrapPi(yaw - yaw_rad_);
  ground_m_ = ground;
  yaw_rad_ = yaw;

  // The wheel slip, a first-order Gauss-Markov process (the simulator's encoder model); both draws every cycle.
  const double slip_sigma = c.odometry.slip_fraction * c.noise_scale;
  const double phi = std::exp(-dt / c.slip_correlation_time_s);
  slip_ = phi * slip_ + slip_sigma * std::sqrt(1.0 - phi * phi) * normal_(rng_);
  const double speed_noise = c.odometry.speed_noise_m_s * c.noise_scale * normal_(rng_);
  // The grade's slip on soft ground, for the slope model (wheel_slip.h), at the climb angle of x_B.
  const double grade_slip =
      c.slip_model == sim::SlipModel::Slope
          ? sim::slopeSlip(c.slope_slip, std::asin(std::clamp(T_W_B.linear()(2, 0), -1.0, 1.0)), slip_sigma)
          : 0.0;

  // The encoders count the wheels' turning: the distance over ground under the slip, along the heading
  // (midpoint rule over the cycle).
  const double d_mm = sim::encoderSpeed(d_ground_m, grade_slip, slip_) * 1000.0;
  const double mid = theta_rad_ + d_yaw / 2.0;
  x_mm_ += d_mm * std::cos(mid);
  y_mm_ += d_mm * std::sin(mid);
  theta_rad_ = wrapPi(theta_rad_ + d_yaw);

  // The wheel speeds: the forward speed (exactly 0 while standing) split by the yaw rate, DiffConvFactor's way.
  const double v_reported = v > 0.0 ? sim::encoderSpeed(v, grade_slip, slip_) + speed_noise : 0.0;
  const double omega = dt > 0.0 ? d_yaw / dt : 0.0;
  const double forward_units = v_reported * 1000.0 / f.vel_conv_mm_s;
  const double half_diff_units = omega / (f.vel_conv_mm_s * f.diff_conv_rad_per_mm);

  arcos::StandardSip s;
  s.moving = drive_m_s_ > 0.0 || v > 0.0;
  s.x = toCounter(x_mm_ / f.dist_conv_mm);
  s.y = toCounter(y_mm_ / f.dist_conv_mm);
  s.theta = toInt16(theta_rad_ / f.angle_conv_rad);
  s.left_vel = toInt16(forward_units - half_diff_units);
  s.right_vel = toInt16(forward_units + half_diff_units);
  s.battery_dV = config_.battery_dV;
  s.flags = motors_ ? 0x0001 : 0x0000;
  s.io = arcos::SipIo{};
  s.battery_x10 = config_.battery_dV;
  s.charge_state = 0;
  s.rot_vel = toInt16(omega * 180.0 / kPi * 10.0);
  s.fault_flags = 0;

  sent_.push_back(s);
  while (sent_.size() > config_.sip_log_size) sent_.pop_front();
  ++sips_sent_;
  return arcos::encode(arcos::sipPacket(s));
}

std::vector<std::uint8_t> ArcosDevice::poll(double t_s, bool /*line_idle*/) {
  std::vector<std::uint8_t> out;
  const auto sendRepliesDue = [&](double t) {
    while (!replies_.empty() && replies_.front().first <= t) {
      out.insert(out.end(), replies_.front().second.begin(), replies_.front().second.end());
      replies_.pop_front();
    }
  };
  // The SIP cycle runs on its own clock, whatever the line carries (at 9600 baud a SIP takes 37 ms of 100). A
  // late poll (a busy machine) sends the SIP of every cycle it owes, each as of its cycle's time (the drive
  // ramped up to then), so that the SIPs do not depend on how punctual the port's thread is.
  while (open_ && next_sip_s_ <= t_s) {
    const double t_sip = next_sip_s_;
    drive(t_sip);
    sendRepliesDue(t_sip);
    const std::vector<std::uint8_t> bytes = sip(t_sip);
    out.insert(out.end(), bytes.begin(), bytes.end());
    next_sip_s_ += config_.sip_period_s;
  }
  drive(t_s);
  sendRepliesDue(t_s);
  return out;
}

}  // namespace tilam::emulate
