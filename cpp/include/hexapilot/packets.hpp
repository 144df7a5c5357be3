// The motion computer's packets (docs/online.md): what a host sends (FlightGear's native FDM
// packet, version 24, and hexapilot's own input packet) and what the computer sends out (the
// command packet, one per tick). A packet is hostile until checked: every parser checks the
// size, the version, that every field it uses is finite and inside the plausibility limits
// below, and returns the reason it refused, never a partial sample.
//
// Byte orders: FlightGear's packet is big-endian (network order, floats and doubles swapped the
// same way as integers); hexapilot's packets are little-endian. Every field is read and written
// byte by byte, so the code does not depend on the host's order or alignment.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "hexapilot/types.hpp"

namespace hexapilot {

// What a host's sample carries, once parsed, in the units and frames of the cueing chain.
enum class HostMode : uint8_t {
  none = 0,  // a command only (engage, park, reset), no motion
  mda = 1,   // the aircraft's motion at the pilot's head, for the computer's own washout
  dof = 2,   // platform poses, relative to neutral
};
enum class HostCommand : uint8_t { none = 0, engage = 1, park = 2, reset = 3 };

struct HostSample {
  HostMode mode = HostMode::none;
  HostCommand command = HostCommand::none;
  uint32_t seq = 0;   // the host's sequence number (hexapilot packets; 0 for FlightGear)
  double time = 0.0;  // the host's time of the sample [s] (hexapilot packets; 0 for FlightGear)
  // MDA: specific force at the pilot's head, pilot's frame (x forward, y left, z up) [m/s^2]
  // (trim gives about (0, 0, +g)); angular velocity there (roll, pitch, yaw) [rad/s].
  Vec3 force = Vec3::Zero();
  Vec3 rate = Vec3::Zero();
  // DOF: the platform's pose relative to neutral, [X Y Z theta phi psi] [m, rad], and its rate.
  Vec6 pose = Vec6::Zero();
  Vec6 pose_rate = Vec6::Zero();
};

// Why a packet was refused (or "ok"). The names (packet_reason_name) are the keys of the
// session's packet counters.
enum class PacketReason : uint8_t {
  ok = 0,
  size,       // not the format's length
  magic,      // hexapilot packets: not "HXPI"
  version,    // not the version this computer reads
  mode,       // hexapilot packets: an unknown mode or command code
  nonfinite,  // NaN or infinity in a field the computer uses
  range,      // a field outside the plausibility limits (PacketLimits)
  sequence,   // hexapilot packets: the sequence number went back
  duplicate,  // the same sequence number again (hexapilot), the same bytes again (FlightGear)
  flood,      // above the accepted packet rate (RateLimiter), dropped unread
  count_      // the number of reasons
};
constexpr int kPacketReasons = static_cast<int>(PacketReason::count_);
const char* packet_reason_name(PacketReason r);

// Plausibility limits of a host's sample: anything beyond is a broken or hostile packet, not an
// aircraft (the envelope, not these, keeps the platform safe). Per component.
struct PacketLimits {
  double force = 200.0;         // |f_i| [m/s^2], about 20 g: beyond any aircraft's load factor
  double rate = 20.0;           // |omega_i| and |Euler-angle rate| [rad/s], about 1150 deg/s
  double translation = 2.0;     // DOF |X|, |Y|, |Z| from neutral [m]
  double angle = 1.6;           // DOF |theta|, |phi|, |psi| from neutral [rad], about 92 deg
  double pose_speed = 10.0;     // DOF |X_dot| ... [m/s]
  double attitude_pitch = 1.6;  // FlightGear |theta| [rad] (pi/2 and rounding)
  double attitude = 7.0;        // FlightGear |phi|, |psi| [rad] (2 pi and rounding)
};

// ---- FlightGear's native FDM packet, version 24 (FlightGear's and JSBSim's net_fdm.hxx) ----
constexpr std::size_t kFgNetFdmSize = 408;
constexpr uint32_t kFgNetFdmVersion = 24;
// Byte offsets of the fields the computer reads (all big-endian 4-byte floats but version).
namespace fgnetfdm {
constexpr std::size_t version = 0;                                        // uint32
constexpr std::size_t phi = 36, theta = 40, psi = 44;                     // roll, pitch, heading [rad]
constexpr std::size_t phidot = 56, thetadot = 60, psidot = 64;            // Euler-angle rates [rad/s]
constexpr std::size_t a_x_pilot = 100, a_y_pilot = 104, a_z_pilot = 108;  // body axes [ft/s^2]
constexpr double kFoot = 0.3048;                                          // m per ft
}  // namespace fgnetfdm

// Parses a FlightGear packet into an MDA sample at the pilot's eye point: the specific force
// from A_{X,Y,Z}_pilot (ft/s^2, body axes x forward, y right, z down) in m/s^2 in the pilot's
// frame (x, -y, -z); the body rates from the Euler-angle rates and the attitude,
//   p = phidot - psidot sin(theta)
//   q = thetadot cos(phi) + psidot sin(phi) cos(theta)
//   r = -thetadot sin(phi) + psidot cos(phi) cos(theta)
// (Stevens and Lewis, Aircraft Control and Simulation, Eq. 1.4-4 inverted), then (p, -q, -r) in
// the pilot's frame. No heap allocation.
PacketReason parse_fgnetfdm(const uint8_t* data, std::size_t size, const PacketLimits& limits,
                            HostSample& out);

// Writes a FlightGear packet (version 24; every field the parser does not read is zero) with
// the given attitude, Euler-angle rates and pilot accelerations in FlightGear's own units and
// axes: for the C++ example program and the tests' senders.
void encode_fgnetfdm(double phi, double theta, double psi, double phidot, double thetadot, double psidot,
                     double a_x_ft_s2, double a_y_ft_s2, double a_z_ft_s2,
                     std::array<uint8_t, kFgNetFdmSize>& out);

// ---- hexapilot's input packet, version 1 (little-endian, 120 bytes) ----
//   0  char[4]    magic "HXPI"
//   4  uint16     version (1)
//   6  uint8      mode: 0 none (a command only), 1 MDA, 2 DOF
//   7  uint8      command: 0 none, 1 engage, 2 park, 3 reset
//   8  uint32     sequence number (must increase; wraps modulo 2^32)
//  12  uint32     flags (0; reserved)
//  16  float64    the host's time of the sample [s]
//  24  float64[3] MDA: specific force at the head, pilot's frame [m/s^2] | DOF: X Y Z [m]
//  48  float64[3] MDA: angular velocity, pilot's frame [rad/s]          | DOF: theta phi psi [rad]
//  72  float64[3] MDA: zero (reserved)                                  | DOF: X_dot Y_dot Z_dot [m/s]
//  96  float64[3] MDA: zero (reserved)                                  | DOF: angle rates [rad/s]
constexpr std::size_t kHostPacketSize = 120;
constexpr uint16_t kHostPacketVersion = 1;
constexpr char kHostPacketMagic[4] = {'H', 'X', 'P', 'I'};

// Parses a hexapilot input packet (the sequence check is the Sequence's, below).
PacketReason parse_host_packet(const uint8_t* data, std::size_t size, const PacketLimits& limits,
                               HostSample& out);
void encode_host_packet(const HostSample& sample, std::array<uint8_t, kHostPacketSize>& out);

// The sequence check of hexapilot packets: a sample is new when its number is after the last
// accepted one in serial-number arithmetic (RFC 1982: (int32)(seq - last) > 0).
class SequenceCheck {
 public:
  PacketReason check(uint32_t seq) const;  // ok, duplicate or sequence
  void accept(uint32_t seq) {
    last_ = seq;
    started_ = true;
  }
  void reset() { started_ = false; }

 private:
  uint32_t last_ = 0;
  bool started_ = false;
};

// A token bucket on accepted packets: at most `rate` packets a second on average and `burst`
// at once; a packet without a token is a flood, dropped unread. Time in ticks of the loop.
class RateLimiter {
 public:
  RateLimiter(double rate_hz = 2000.0, double burst = 64.0, double tick_s = 1e-3);
  void tick();  // once per loop tick: adds rate * tick_s tokens, up to burst
  bool take();  // a packet: true (and one token less) or false (flood)
  double rate_hz() const { return rate_; }

 private:
  double rate_, burst_, per_tick_, tokens_;
};

// ---- the command packet, version 1 (little-endian, 608 bytes), one per loop tick ----
enum class MotionState : uint8_t { settled = 0, engaging = 1, engaged = 2, parking = 3, fault = 4 };
constexpr int kMotionStates = 5;
const char* motion_state_name(MotionState s);

// Flags of a command (bits).
namespace command_flag {
constexpr uint8_t limited = 1;     // the envelope limited the pose command this tick
constexpr uint8_t host_fresh = 2;  // the newest host sample is younger than the watchdog's time
constexpr uint8_t saturated = 4;   // a torque was clipped at torque_max
constexpr uint8_t dof = 8;         // DOF mode (else MDA)
constexpr uint8_t measured = 16;   // the achieved pose is measured (hardware adapter), not simulated
}  // namespace command_flag

struct CommandRecord {
  MotionState state = MotionState::settled;
  uint8_t flags = 0;
  uint8_t fault = 0;                         // FaultCause of the latched fault (sequencer.hpp), 0 none
  uint8_t limit = 0;                         // EnvelopeLimit that bound this tick (envelope.hpp), 0 none
  uint32_t seq = 0;                          // the tick's number from the start
  uint32_t input_seq = 0;                    // how many host samples were accepted when this command was made
  double time = 0.0;                         // the tick's time from the start, seq / rate [s]
  Vec6 crank_angle = Vec6::Zero();           // commanded beta_n [rad]
  Vec6 crank_rate = Vec6::Zero();            // commanded beta_dot_n [rad/s]
  Vec6 torque = Vec6::Zero();                // crank torques tau_n [N m]
  Vec6 pose_command = Vec6::Zero();          // u_d after the envelope [m, rad]
  Vec6 pose = Vec6::Zero();                  // achieved u [m, rad]
  Vec6 pose_rate = Vec6::Zero();             // achieved u_dot [m/s, rad/s]
  Vec6 crank_angle_measured = Vec6::Zero();  // achieved beta_n [rad]
  Vec3 cue_force = Vec3::Zero();             // the washout's input this tick (after the fade) [m/s^2]
  Vec3 cue_rate = Vec3::Zero();              // [rad/s]
  // The motion at the pilot's head, pilot's frame [m/s^2, rad/s] (the viewer's names): the
  // aircraft's (the host's sample at the loop's rate, before the fade; in DOF mode the
  // neutral (0, 0, g), (0, 0, 0)), the
  // platform's (its achieved motion), and both through the otolith and canal models.
  Vec3 aircraft_force = Vec3::Zero(), aircraft_rate = Vec3::Zero();
  Vec3 platform_force = Vec3::Zero(), platform_rate = Vec3::Zero();
  Vec3 perceived_aircraft_force = Vec3::Zero(), perceived_aircraft_rate = Vec3::Zero();
  Vec3 perceived_platform_force = Vec3::Zero(), perceived_platform_rate = Vec3::Zero();
};
//   0  char[4]    magic "HXPC"
//   4  uint16     version (1)
//   6  uint8      state (MotionState)
//   7  uint8      flags (command_flag)
//   8  uint32     seq
//  12  uint32     input_seq
//  16  uint8      fault, 17 uint8 limit, 18..23 zero
//  24  float64    time [s]
//  32  float64[6] crank_angle, 80 crank_rate, 128 torque, 176 pose_command, 224 pose,
//                 272 pose_rate, 320 crank_angle_measured
// 368  float64[3] cue_force, 392 cue_rate, 416 aircraft_force, 440 aircraft_rate,
//                 464 platform_force, 488 platform_rate, 512 perceived_aircraft_force,
//                 536 perceived_aircraft_rate, 560 perceived_platform_force,
//                 584 perceived_platform_rate
constexpr std::size_t kCommandPacketSize = 608;
constexpr uint16_t kCommandPacketVersion = 1;
constexpr char kCommandPacketMagic[4] = {'H', 'X', 'P', 'C'};
void encode_command(const CommandRecord& c, uint8_t* out);  // kCommandPacketSize bytes
// The inverse, for replay and tests: false (out untouched) for a wrong size, magic or version.
bool decode_command(const uint8_t* data, std::size_t size, CommandRecord& out);

}  // namespace hexapilot
