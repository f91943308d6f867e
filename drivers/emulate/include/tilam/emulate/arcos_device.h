#pragma once
// An emulated Pioneer 3 with ARCOS: the robot's side of arcos/packet.h as a Device, driving an EmulatedWorld.
// While it waits for a client it echoes SYNC0 and SYNC1 in order and answers SYNC2 with its name, class and
// subclass; once connected, OPEN starts a SIP every sip_period_s (on the world's clock: a late poll sends every
// SIP it owes, each as of its cycle's time), ENABLE switches the motors, VEL sets the
// forward speed (reached with the scenario's acceleration), STOP decelerates, E_STOP stops at once, CLOSE ends
// the connection (the robot decelerates to a stop, motors off). The watchdog halts the robot (with the normal
// deceleration) when the client sent nothing for watchdog_s, and resumes the setpoint when it talks again.
//
// The SIPs carry what the wheel encoders of the world's robot would count: L VEL and R VEL are the world's
// speed under the slip plus white noise (the scenario's OdometrySensor scaled by noise_scale; the slip a
// Gauss-Markov process as in the simulator, plus the grade's slip under the slope model of wheel_slip.h), split
// by the yaw rate; XPOS and YPOS integrate the distance over ground under the same slip along the heading, THPOS
// is the world's yaw since OPEN. What it does not model is in
// docs/devices.md §Pioneer ARCOS driver and emulator.

#include <cstdint>
#include <deque>
#include <memory>
#include <random>
#include <vector>

#include "tilam/drivers/arcos/packet.h"
#include "tilam/emulate/device.h"
#include "tilam/emulate/emulated_world.h"

namespace tilam::emulate {

struct ArcosDeviceConfig {
  arcos::RobotIdentity identity{"tilam-emulated", "Pioneer", "p3dx-sh"};
  arcos::ConversionFactors factors;  ///< the units of its SIPs (a P3-DX with ARCOS)
  int baud = 9600;                   ///< the HOST port's rate
  double sip_period_s = 0.1;         ///< ARCOS's standard SIP cycle
  double watchdog_s = 2.0;           ///< ARCOS's nominal watchdog time
  double reply_delay_s = 0.002;      ///< from a handshake packet's last byte to the echo
  double max_speed_m_s = 1.5;        ///< VEL is clamped to this (ARCOS's TransVelTop)
  std::uint8_t battery_dV = 130;     ///< reported battery voltage, tenths of a volt
  std::size_t sip_log_size = 2000;   ///< SIPs kept for sentSips()

  [[nodiscard]] Status validate() const;
};

class ArcosDevice final : public Device {
 public:
  /// The robot standing in `world`, waiting for a client, motors off. Throws std::invalid_argument for a null
  /// world or an invalid config.
  ArcosDevice(std::shared_ptr<EmulatedWorld> world, ArcosDeviceConfig config = {});

  std::string kind() const override { return "odometry"; }
  int baudRate() const override { return config_.baud; }
  void receive(const std::uint8_t* bytes, std::size_t n, double t_s) override;
  std::vector<std::uint8_t> poll(double t_s, bool line_idle) override;

  /// Connected: the handshake is done (open() once OPEN came).
  bool connected() const { return state_ == State::Connected; }
  bool open() const { return open_; }
  bool motorsEnabled() const { return motors_; }
  /// True while the watchdog holds the robot (the client has been silent for watchdog_s).
  bool watchdogTripped() const { return tripped_; }
  /// The VEL setpoint taken, m/s (after clamping), and the speed the emulated drive runs at now.
  double setpointMps() const { return setpoint_m_s_; }
  double driveSpeedMps() const { return drive_m_s_; }
  /// The last sip_log_size SIPs sent, oldest first, as built (before any fault on the line).
  const std::deque<arcos::StandardSip>& sentSips() const { return sent_; }
  std::uint64_t sipsSent() const { return sips_sent_; }
  std::uint64_t commandsTaken() const { return commands_; }
  std::uint64_t watchdogTrips() const { return watchdog_trips_; }
  const arcos::DecoderCounters& decoderCounters() const { return decoder_.counters(); }

 private:
  enum class State { WaitSync0, WaitSync1, WaitSync2, Connected };
  void handle(const arcos::Command& c, double t_s);
  void handleSync(std::uint8_t number, double t_s);
  void openStream(double t_s);
  void closeConnection();
  void drive(double t_s);
  std::vector<std::uint8_t> sip(double t_s);

  std::shared_ptr<EmulatedWorld> world_;
  ArcosDeviceConfig config_;
  double acceleration_m_s2_ = 0.5;
  arcos::PacketDecoder decoder_;
  std::deque<std::pair<double, std::vector<std::uint8_t>>> replies_;  // due time, bytes

  State state_ = State::WaitSync0;
  bool open_ = false;
  bool motors_ = false;
  bool tripped_ = false;
  double last_heard_s_ = 0.0;
  double setpoint_m_s_ = 0.0;
  double drive_m_s_ = 0.0;  // what the emulated drive runs at (given to the world)
  double last_drive_s_ = 0.0;

  // Encoders.
  double next_sip_s_ = 0.0;
  double last_sip_s_ = 0.0;
  double ground_m_ = 0.0;                             // the world's distance over ground at the last SIP
  double yaw_rad_ = 0.0;                              // the world's yaw at the last SIP
  double x_mm_ = 0.0, y_mm_ = 0.0, theta_rad_ = 0.0;  // the integrated odometry
  double slip_ = 0.0;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};

  std::deque<arcos::StandardSip> sent_;
  std::uint64_t sips_sent_ = 0;
  std::uint64_t commands_ = 0;
  std::uint64_t watchdog_trips_ = 0;
};

}  // namespace tilam::emulate
