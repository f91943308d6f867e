#pragma once
// An emulated Crossbow NAV440: the unit's side of packet.h as a Device. Its algorithm runs at 100 Hz: each tick
// takes the robot's attitude from a PoseSource (the simulator's world in `tilam emulate`) and its body rate from
// the tick before (log(R_prev^T R) / dt, as the simulator does), with the scenario's attitude noise, rate noise
// and a constant rate bias drawn from the seed. It answers the host's commands with deviceReplies() and streams
// the continuous packet (A1 at 100 Hz at power-up) every `divider` ticks when the line is free; a packet due
// while the line is still busy is not sent. Every tick is computed, in order, on the unit's clock, and whether the
// line is free at a tick is decided on that clock too (the bytes sent before, at the baud rate, from their own
// times): a poll that comes late (a busy machine) sends the packets of every tick it owes, each with its tick's
// data and time, so what the unit sends does not depend on how punctual its thread is. A baud rate set with SF
// takes effect once its reply has left.

#include <cstdint>
#include <deque>
#include <functional>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "tilam/drivers/nav440/packet.h"
#include "tilam/drivers/sim/simulator.h"
#include "tilam/emulate/device.h"

namespace tilam::emulate {

/// The base pose T_W_B at t_s (EmulatedWorld::basePose). The world's x is taken as magnetic north.
using PoseSource = std::function<Eigen::Isometry3d(double t_s)>;

struct Nav440DeviceConfig {
  double attitude_noise_rad = 0.0;   ///< 1-sigma white noise of roll, pitch, yaw (TILAM's angles)
  double rate_noise_rad_s = 0.0;     ///< 1-sigma white noise of each body rate
  double rate_bias_rad_s = 0.0;      ///< 1-sigma of the constant per-axis rate bias, drawn once from the seed
  std::uint64_t seed = 1;            ///< of the bias and the noise
  nav440::DeviceFields power_up;     ///< the fields at power-up (A1 at 100 Hz, 38400 baud)
  std::uint32_t time_offset_ms = 0;  ///< the unit's time field at t = 0 (its time of week)
  double reply_delay_s = 0.002;      ///< from a command's last byte to its reply
  double temperature_c = 25.0;       ///< of the rate sensors

  /// The scenario's IMU noise (its sigmas times noise_scale) and seed.
  static Nav440DeviceConfig fromScenario(const sim::SimulatorConfig& config);
};

class Nav440Device final : public Device {
 public:
  Nav440Device(PoseSource source, Nav440DeviceConfig config = {});

  std::string kind() const override { return "imu"; }
  int baudRate() const override { return baud_; }
  void receive(const std::uint8_t* bytes, std::size_t n, double t_s) override;
  std::vector<std::uint8_t> poll(double t_s, bool line_idle) override;

  const nav440::DeviceFields& fields() const { return fields_; }
  /// The constant rate bias drawn from the seed (in TILAM's body frame), rad/s.
  const Eigen::Vector3d& rateBias() const { return bias_B_rad_s_; }
  /// Continuous packets sent, and those due while the line was busy (not sent).
  std::uint64_t packetsSent() const { return packets_sent_; }
  std::uint64_t packetsSkipped() const { return packets_skipped_; }
  std::uint64_t commandsTaken() const { return commands_; }
  const nav440::DecoderCounters& decoderCounters() const { return decoder_.counters(); }

 private:
  struct Scheduled {
    double at_s = 0.0;
    std::vector<std::uint8_t> bytes;
    int baud_after = 0;  // switch to this rate once these bytes have left (0: no change)
  };
  void handle(const nav440::Packet& command, double t_s);
  void tick(std::int64_t k);  // the algorithm's tick k (at k / 100 s): latest_ from the source
  // Runs every tick after the latest up to k, each with the replies due by then and its continuous packet.
  void advance(std::int64_t k);
  // Sends the replies due by t_s, in order; false when one switches the rate (the rest wait for it).
  bool sendRepliesDue(double t_s);
  void send(const std::vector<std::uint8_t>& bytes, double t_s);  // into out_, on the line from t_s
  std::int64_t tickAt(double t_s) const;

  PoseSource source_;
  Nav440DeviceConfig config_;
  nav440::PacketDecoder decoder_{nav440::PacketDecoder::Side::Device};
  nav440::DeviceFields fields_;
  int baud_ = 38400;
  int baud_pending_ = 0;
  double last_input_s_ = 0.0;
  std::mt19937_64 rng_;
  Eigen::Vector3d bias_B_rad_s_ = Eigen::Vector3d::Zero();
  std::int64_t tick_ = -1;  // the latest tick computed
  std::int64_t next_output_tick_ = 0;
  Eigen::Matrix3d R_W_B_prev_ = Eigen::Matrix3d::Identity();
  nav440::AngleData latest_;
  std::deque<Scheduled> queue_;
  std::vector<std::uint8_t> out_;  // for the next poll()
  double line_free_s_ = 0.0;       // when the bytes sent so far have left the line, on the unit's clock
  std::uint64_t packets_sent_ = 0;
  std::uint64_t packets_skipped_ = 0;
  std::uint64_t commands_ = 0;
};

}  // namespace tilam::emulate
