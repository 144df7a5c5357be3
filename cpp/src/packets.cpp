#include "hexapilot/packets.hpp"

#include <cmath>
#include <cstring>

namespace hexapilot {

namespace {

// Big-endian (network order) reads: FlightGear swaps floats like integers.
uint32_t be_u32(const uint8_t* p) {
  return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
}
double be_f32(const uint8_t* p) {
  const uint32_t u = be_u32(p);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}
void put_be_u32(uint8_t* p, uint32_t u) {
  p[0] = uint8_t(u >> 24);
  p[1] = uint8_t(u >> 16);
  p[2] = uint8_t(u >> 8);
  p[3] = uint8_t(u);
}
void put_be_f32(uint8_t* p, double x) {
  const float f = static_cast<float>(x);
  uint32_t u;
  std::memcpy(&u, &f, 4);
  put_be_u32(p, u);
}

// Little-endian reads and writes.
uint16_t le_u16(const uint8_t* p) { return uint16_t(p[0] | (p[1] << 8)); }
uint32_t le_u32(const uint8_t* p) {
  return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
double le_f64(const uint8_t* p) {
  uint64_t u = 0;
  for (int i = 7; i >= 0; --i) u = (u << 8) | p[i];
  double d;
  std::memcpy(&d, &u, 8);
  return d;
}
void put_le_u16(uint8_t* p, uint16_t u) {
  p[0] = uint8_t(u);
  p[1] = uint8_t(u >> 8);
}
void put_le_u32(uint8_t* p, uint32_t u) {
  for (int i = 0; i < 4; ++i) p[i] = uint8_t(u >> (8 * i));
}
void put_le_f64(uint8_t* p, double d) {
  uint64_t u;
  std::memcpy(&u, &d, 8);
  for (int i = 0; i < 8; ++i) p[i] = uint8_t(u >> (8 * i));
}
template <int N>
void put_le_vec(uint8_t* p, const Eigen::Matrix<double, N, 1>& v) {
  for (int i = 0; i < N; ++i) put_le_f64(p + 8 * i, v[i]);
}
template <int N>
Eigen::Matrix<double, N, 1> le_vec(const uint8_t* p) {
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = le_f64(p + 8 * i);
  return v;
}

bool within(const Vec3& v, double limit) { return v.cwiseAbs().maxCoeff() <= limit; }

}  // namespace

const char* packet_reason_name(PacketReason r) {
  switch (r) {
    case PacketReason::ok:
      return "ok";
    case PacketReason::size:
      return "size";
    case PacketReason::magic:
      return "magic";
    case PacketReason::version:
      return "version";
    case PacketReason::mode:
      return "mode";
    case PacketReason::nonfinite:
      return "nonfinite";
    case PacketReason::range:
      return "range";
    case PacketReason::sequence:
      return "sequence";
    case PacketReason::duplicate:
      return "duplicate";
    case PacketReason::flood:
      return "flood";
    case PacketReason::count_:
      break;
  }
  return "unknown";
}

const char* motion_state_name(MotionState s) {
  switch (s) {
    case MotionState::settled:
      return "settled";
    case MotionState::engaging:
      return "engaging";
    case MotionState::engaged:
      return "engaged";
    case MotionState::parking:
      return "parking";
    case MotionState::fault:
      return "fault";
  }
  return "unknown";
}

PacketReason parse_fgnetfdm(const uint8_t* data, std::size_t size, const PacketLimits& limits,
                            HostSample& out) {
  namespace f = fgnetfdm;
  if (size != kFgNetFdmSize) return PacketReason::size;
  if (be_u32(data + f::version) != kFgNetFdmVersion) return PacketReason::version;
  const double phi = be_f32(data + f::phi), theta = be_f32(data + f::theta), psi = be_f32(data + f::psi);
  const Vec3 euler_rate(be_f32(data + f::phidot), be_f32(data + f::thetadot), be_f32(data + f::psidot));
  const Vec3 a_body(be_f32(data + f::a_x_pilot), be_f32(data + f::a_y_pilot), be_f32(data + f::a_z_pilot));
  if (!(std::isfinite(phi) && std::isfinite(theta) && std::isfinite(psi) && euler_rate.allFinite() &&
        a_body.allFinite()))
    return PacketReason::nonfinite;
  const Vec3 force = a_body * f::kFoot;
  if (!(std::fabs(phi) <= limits.attitude && std::fabs(psi) <= limits.attitude &&
        std::fabs(theta) <= limits.attitude_pitch && within(euler_rate, limits.rate) &&
        within(force, limits.force)))
    return PacketReason::range;
  // Euler-angle rates to body rates (the header's formula), then body axes to the pilot's frame.
  const double sf = std::sin(phi), cf = std::cos(phi), st = std::sin(theta), ct = std::cos(theta);
  const double p = euler_rate[0] - euler_rate[2] * st;
  const double q = euler_rate[1] * cf + euler_rate[2] * sf * ct;
  const double r = -euler_rate[1] * sf + euler_rate[2] * cf * ct;
  const Vec3 rate(p, -q, -r);
  if (!within(rate, limits.rate)) return PacketReason::range;
  out = HostSample();
  out.mode = HostMode::mda;
  out.force = Vec3(force[0], -force[1], -force[2]);
  out.rate = rate;
  return PacketReason::ok;
}

void encode_fgnetfdm(double phi, double theta, double psi, double phidot, double thetadot, double psidot,
                     double a_x_ft_s2, double a_y_ft_s2, double a_z_ft_s2,
                     std::array<uint8_t, kFgNetFdmSize>& out) {
  namespace f = fgnetfdm;
  out.fill(0);
  put_be_u32(out.data() + f::version, kFgNetFdmVersion);
  put_be_f32(out.data() + f::phi, phi);
  put_be_f32(out.data() + f::theta, theta);
  put_be_f32(out.data() + f::psi, psi);
  put_be_f32(out.data() + f::phidot, phidot);
  put_be_f32(out.data() + f::thetadot, thetadot);
  put_be_f32(out.data() + f::psidot, psidot);
  put_be_f32(out.data() + f::a_x_pilot, a_x_ft_s2);
  put_be_f32(out.data() + f::a_y_pilot, a_y_ft_s2);
  put_be_f32(out.data() + f::a_z_pilot, a_z_ft_s2);
}

PacketReason parse_host_packet(const uint8_t* data, std::size_t size, const PacketLimits& limits,
                               HostSample& out) {
  if (size != kHostPacketSize) return PacketReason::size;
  if (std::memcmp(data, kHostPacketMagic, 4) != 0) return PacketReason::magic;
  if (le_u16(data + 4) != kHostPacketVersion) return PacketReason::version;
  const uint8_t mode = data[6], command = data[7];
  if (mode > static_cast<uint8_t>(HostMode::dof) || command > static_cast<uint8_t>(HostCommand::reset))
    return PacketReason::mode;
  const double time = le_f64(data + 16);
  const Vec3 a = le_vec<3>(data + 24), b = le_vec<3>(data + 48), c = le_vec<3>(data + 72),
             d = le_vec<3>(data + 96);
  if (!(std::isfinite(time) && a.allFinite() && b.allFinite() && c.allFinite() && d.allFinite()))
    return PacketReason::nonfinite;
  HostSample s;
  s.mode = static_cast<HostMode>(mode);
  s.command = static_cast<HostCommand>(command);
  s.seq = le_u32(data + 8);
  s.time = time;
  if (s.mode == HostMode::mda) {
    if (!(within(a, limits.force) && within(b, limits.rate))) return PacketReason::range;
    s.force = a;
    s.rate = b;
  } else if (s.mode == HostMode::dof) {
    if (!(within(a, limits.translation) && within(b, limits.angle) && within(c, limits.pose_speed) &&
          within(d, limits.rate)))
      return PacketReason::range;
    // Element by element: GCC 12's -Warray-bounds misreads Eigen's packet copy of a Vec3 into a
    // Vec6 on AVX2-only targets.
    for (int i = 0; i < 3; ++i) {
      s.pose[i] = a[i], s.pose[3 + i] = b[i];
      s.pose_rate[i] = c[i], s.pose_rate[3 + i] = d[i];
    }
  }
  out = s;
  return PacketReason::ok;
}

void encode_host_packet(const HostSample& s, std::array<uint8_t, kHostPacketSize>& out) {
  out.fill(0);
  std::memcpy(out.data(), kHostPacketMagic, 4);
  put_le_u16(out.data() + 4, kHostPacketVersion);
  out[6] = static_cast<uint8_t>(s.mode);
  out[7] = static_cast<uint8_t>(s.command);
  put_le_u32(out.data() + 8, s.seq);
  put_le_f64(out.data() + 16, s.time);
  if (s.mode == HostMode::mda) {
    put_le_vec<3>(out.data() + 24, s.force);
    put_le_vec<3>(out.data() + 48, s.rate);
  } else if (s.mode == HostMode::dof) {
    for (int i = 0; i < 3; ++i) {
      put_le_f64(out.data() + 24 + 8 * i, s.pose[i]);
      put_le_f64(out.data() + 48 + 8 * i, s.pose[3 + i]);
      put_le_f64(out.data() + 72 + 8 * i, s.pose_rate[i]);
      put_le_f64(out.data() + 96 + 8 * i, s.pose_rate[3 + i]);
    }
  }
}

PacketReason SequenceCheck::check(uint32_t seq) const {
  if (!started_) return PacketReason::ok;
  const int32_t ahead = static_cast<int32_t>(seq - last_);
  if (ahead == 0) return PacketReason::duplicate;
  return ahead > 0 ? PacketReason::ok : PacketReason::sequence;
}

RateLimiter::RateLimiter(double rate_hz, double burst, double tick_s)
    : rate_(rate_hz), burst_(burst), per_tick_(rate_hz * tick_s), tokens_(burst) {}

void RateLimiter::tick() { tokens_ = std::fmin(burst_, tokens_ + per_tick_); }

bool RateLimiter::take() {
  if (tokens_ < 1.0) return false;
  tokens_ -= 1.0;
  return true;
}

void encode_command(const CommandRecord& c, uint8_t* out) {
  std::memset(out, 0, kCommandPacketSize);
  std::memcpy(out, kCommandPacketMagic, 4);
  put_le_u16(out + 4, kCommandPacketVersion);
  out[6] = static_cast<uint8_t>(c.state);
  out[7] = c.flags;
  put_le_u32(out + 8, c.seq);
  put_le_u32(out + 12, c.input_seq);
  out[16] = c.fault;
  out[17] = c.limit;
  put_le_f64(out + 24, c.time);
  put_le_vec<6>(out + 32, c.crank_angle);
  put_le_vec<6>(out + 80, c.crank_rate);
  put_le_vec<6>(out + 128, c.torque);
  put_le_vec<6>(out + 176, c.pose_command);
  put_le_vec<6>(out + 224, c.pose);
  put_le_vec<6>(out + 272, c.pose_rate);
  put_le_vec<6>(out + 320, c.crank_angle_measured);
  const Vec3* tail[10] = {&c.cue_force,
                          &c.cue_rate,
                          &c.aircraft_force,
                          &c.aircraft_rate,
                          &c.platform_force,
                          &c.platform_rate,
                          &c.perceived_aircraft_force,
                          &c.perceived_aircraft_rate,
                          &c.perceived_platform_force,
                          &c.perceived_platform_rate};
  for (int i = 0; i < 10; ++i) put_le_vec<3>(out + 368 + 24 * i, *tail[i]);
}

bool decode_command(const uint8_t* data, std::size_t size, CommandRecord& out) {
  if (size != kCommandPacketSize || std::memcmp(data, kCommandPacketMagic, 4) != 0 ||
      le_u16(data + 4) != kCommandPacketVersion || data[6] >= kMotionStates)
    return false;
  CommandRecord c;
  c.state = static_cast<MotionState>(data[6]);
  c.flags = data[7];
  c.seq = le_u32(data + 8);
  c.input_seq = le_u32(data + 12);
  c.fault = data[16];
  c.limit = data[17];
  c.time = le_f64(data + 24);
  c.crank_angle = le_vec<6>(data + 32);
  c.crank_rate = le_vec<6>(data + 80);
  c.torque = le_vec<6>(data + 128);
  c.pose_command = le_vec<6>(data + 176);
  c.pose = le_vec<6>(data + 224);
  c.pose_rate = le_vec<6>(data + 272);
  c.crank_angle_measured = le_vec<6>(data + 320);
  Vec3* tail[10] = {&c.cue_force,
                    &c.cue_rate,
                    &c.aircraft_force,
                    &c.aircraft_rate,
                    &c.platform_force,
                    &c.platform_rate,
                    &c.perceived_aircraft_force,
                    &c.perceived_aircraft_rate,
                    &c.perceived_platform_force,
                    &c.perceived_platform_rate};
  for (int i = 0; i < 10; ++i) *tail[i] = le_vec<3>(data + 368 + 24 * i);
  out = c;
  return true;
}

}  // namespace hexapilot
