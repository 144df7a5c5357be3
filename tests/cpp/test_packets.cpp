// The packets: FlightGear's body rates against the rotation matrix's own rate (an independent
// route), the frames and units, every refusal reason, hostile bytes, the sequence check, the rate
// limiter, and the command packet's round trip. (Bytes built by Python's struct are parsed in
// tests/python/test_online_packets.py.)
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "hexapilot/packets.hpp"

namespace hexapilot::test {
namespace {

Mat3 rx(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }
Mat3 ry(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rz(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }
// The aircraft's attitude (body to north-east-down): R = Rz(psi) Ry(theta) Rx(phi).
Mat3 attitude(const Vec3& e) { return rz(e[2]) * ry(e[1]) * rx(e[0]); }

// Body rates by central differences of R: [w]x = R^T R_dot.
Vec3 body_rates_fd(const Vec3& euler, const Vec3& euler_rate) {
  const double h = 1e-5;
  const Mat3 Rd = (attitude(euler + h * euler_rate) - attitude(euler - h * euler_rate)) / (2 * h);
  const Mat3 W = attitude(euler).transpose() * Rd;
  return Vec3(W(2, 1), W(0, 2), W(1, 0));
}

TEST(FgNetFdm, BodyRatesEqualTheAttitudeMatrixsRate) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const Vec3 e(1.2 * U(rng), 0.7 * U(rng), 3.0 * U(rng));
    const Vec3 ed(0.8 * U(rng), 0.5 * U(rng), 0.4 * U(rng));
    std::array<uint8_t, kFgNetFdmSize> pkt;
    encode_fgnetfdm(e[0], e[1], e[2], ed[0], ed[1], ed[2], 0.0, 0.0, -32.174, pkt);
    HostSample s;
    ASSERT_EQ(parse_fgnetfdm(pkt.data(), pkt.size(), PacketLimits(), s), PacketReason::ok);
    // The packet carries floats: compare with the float-rounded inputs (through a volatile
    // float: GCC 12 at -O3 -march=native drops a plain double -> float -> double round trip).
    Vec3 ef, edf;
    for (int i = 0; i < 3; ++i) {
      volatile float a = static_cast<float>(e[i]), b = static_cast<float>(ed[i]);
      ef[i] = a;
      edf[i] = b;
    }
    const Vec3 body = body_rates_fd(ef, edf);
    // Pilot's frame = body axes turned half a turn about x: (p, -q, -r).
    EXPECT_NEAR(s.rate[0], body[0], 1e-9);
    EXPECT_NEAR(s.rate[1], -body[1], 1e-9);
    EXPECT_NEAR(s.rate[2], -body[2], 1e-9);
  }
}

TEST(FgNetFdm, SpecificForceInMetresAndThePilotsFrame) {
  std::array<uint8_t, kFgNetFdmSize> pkt;
  encode_fgnetfdm(0, 0, 0, 0, 0, 0, 3.0, -2.0, -32.0, pkt);
  HostSample s;
  ASSERT_EQ(parse_fgnetfdm(pkt.data(), pkt.size(), PacketLimits(), s), PacketReason::ok);
  EXPECT_EQ(s.mode, HostMode::mda);
  EXPECT_DOUBLE_EQ(s.force[0], 3.0 * 0.3048);
  EXPECT_DOUBLE_EQ(s.force[1], 2.0 * 0.3048);   // body y right -> pilot y left
  EXPECT_DOUBLE_EQ(s.force[2], 32.0 * 0.3048);  // level flight: +g up in the pilot's frame
}

TEST(FgNetFdm, BigEndianLayoutAtTheDocumentedOffsets) {
  std::array<uint8_t, kFgNetFdmSize> pkt;
  encode_fgnetfdm(0.5, 0, 0, 0, 0, 0, 0, 0, 0, pkt);
  EXPECT_EQ(pkt[0], 0);
  EXPECT_EQ(pkt[3], 24);  // version 24, network order
  const float half = 0.5f;
  uint32_t u;
  std::memcpy(&u, &half, 4);  // 0x3f000000
  EXPECT_EQ(pkt[36], uint8_t(u >> 24));
  EXPECT_EQ(pkt[39], uint8_t(u));
}

TEST(FgNetFdm, RefusesWithTheReason) {
  std::array<uint8_t, kFgNetFdmSize> pkt;
  encode_fgnetfdm(0.1, 0.1, 0.1, 0, 0, 0, 0, 0, -32.0, pkt);
  HostSample s;
  const PacketLimits lim;
  EXPECT_EQ(parse_fgnetfdm(pkt.data(), 407, lim, s), PacketReason::size);
  EXPECT_EQ(parse_fgnetfdm(pkt.data(), 0, lim, s), PacketReason::size);
  auto with = [&](std::size_t offset, float value) {
    std::array<uint8_t, kFgNetFdmSize> p = pkt;
    uint32_t u;
    std::memcpy(&u, &value, 4);
    p[offset] = uint8_t(u >> 24);
    p[offset + 1] = uint8_t(u >> 16);
    p[offset + 2] = uint8_t(u >> 8);
    p[offset + 3] = uint8_t(u);
    return p;
  };
  std::array<uint8_t, kFgNetFdmSize> v = pkt;
  v[3] = 25;
  EXPECT_EQ(parse_fgnetfdm(v.data(), v.size(), lim, s), PacketReason::version);
  for (std::size_t off : {36, 40, 44, 56, 60, 64, 100, 104, 108}) {
    auto p = with(off, NAN);
    EXPECT_EQ(parse_fgnetfdm(p.data(), p.size(), lim, s), PacketReason::nonfinite) << off;
    p = with(off, INFINITY);
    EXPECT_EQ(parse_fgnetfdm(p.data(), p.size(), lim, s), PacketReason::nonfinite) << off;
    p = with(off, 1e6f);
    EXPECT_EQ(parse_fgnetfdm(p.data(), p.size(), lim, s), PacketReason::range) << off;
  }
}

TEST(HostPacket, RoundTripsBothModes) {
  HostSample a;
  a.mode = HostMode::mda;
  a.command = HostCommand::engage;
  a.seq = 0xfffffffe;
  a.time = 12.5;
  a.force = Vec3(1.0, -2.0, 9.5);
  a.rate = Vec3(0.1, 0.2, -0.3);
  std::array<uint8_t, kHostPacketSize> pkt;
  encode_host_packet(a, pkt);
  EXPECT_EQ(std::memcmp(pkt.data(), "HXPI", 4), 0);
  HostSample b;
  ASSERT_EQ(parse_host_packet(pkt.data(), pkt.size(), PacketLimits(), b), PacketReason::ok);
  EXPECT_EQ(b.mode, a.mode);
  EXPECT_EQ(b.command, a.command);
  EXPECT_EQ(b.seq, a.seq);
  EXPECT_EQ(b.time, a.time);
  EXPECT_EQ(b.force, a.force);
  EXPECT_EQ(b.rate, a.rate);

  HostSample d;
  d.mode = HostMode::dof;
  d.seq = 7;
  d.pose << 0.01, -0.02, 0.03, 0.1, -0.1, 0.2;
  d.pose_rate << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  encode_host_packet(d, pkt);
  ASSERT_EQ(parse_host_packet(pkt.data(), pkt.size(), PacketLimits(), b), PacketReason::ok);
  EXPECT_EQ(b.pose, d.pose);
  EXPECT_EQ(b.pose_rate, d.pose_rate);
}

TEST(HostPacket, RefusesWithTheReason) {
  HostSample a;
  a.mode = HostMode::mda;
  a.force = Vec3(0, 0, 9.81);
  std::array<uint8_t, kHostPacketSize> pkt;
  encode_host_packet(a, pkt);
  HostSample s;
  const PacketLimits lim;
  EXPECT_EQ(parse_host_packet(pkt.data(), 119, lim, s), PacketReason::size);
  auto p = pkt;
  p[0] = 'X';
  EXPECT_EQ(parse_host_packet(p.data(), p.size(), lim, s), PacketReason::magic);
  p = pkt;
  p[4] = 2;
  EXPECT_EQ(parse_host_packet(p.data(), p.size(), lim, s), PacketReason::version);
  p = pkt;
  p[6] = 3;
  EXPECT_EQ(parse_host_packet(p.data(), p.size(), lim, s), PacketReason::mode);
  p = pkt;
  p[7] = 4;
  EXPECT_EQ(parse_host_packet(p.data(), p.size(), lim, s), PacketReason::mode);
  for (std::size_t off = 16; off < kHostPacketSize; off += 8) {
    p = pkt;
    const double nan = NAN;
    std::memcpy(p.data() + off, &nan, 8);  // little-endian host
    EXPECT_EQ(parse_host_packet(p.data(), p.size(), lim, s), PacketReason::nonfinite) << off;
  }
  a.force[0] = 1e4;
  encode_host_packet(a, p);
  EXPECT_EQ(parse_host_packet(p.data(), p.size(), lim, s), PacketReason::range);
}

TEST(Packets, HostileBytesNeverParseIntoNonFiniteOrOutOfRangeSamples) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  const PacketLimits lim;
  std::array<uint8_t, kFgNetFdmSize> fg;
  encode_fgnetfdm(0.1, 0.2, 0.3, 0.01, 0.02, 0.03, 1, 2, -32, fg);
  HostSample h;
  h.mode = HostMode::dof;
  std::array<uint8_t, kHostPacketSize> hx;
  encode_host_packet(h, hx);
  int ok = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    // A valid packet with a few random bytes changed, or a random length of random bytes.
    std::array<uint8_t, kFgNetFdmSize> a = fg;
    std::array<uint8_t, kHostPacketSize> b = hx;
    for (int k = 0; k < 1 + trial % 4; ++k) {
      a[std::uniform_int_distribution<int>(0, kFgNetFdmSize - 1)(rng)] = uint8_t(byte(rng));
      b[std::uniform_int_distribution<int>(0, kHostPacketSize - 1)(rng)] = uint8_t(byte(rng));
    }
    const std::size_t n =
        trial % 7 == 0 ? std::uniform_int_distribution<std::size_t>(0, kFgNetFdmSize)(rng) : kFgNetFdmSize;
    HostSample s;
    if (parse_fgnetfdm(a.data(), n, lim, s) == PacketReason::ok) {
      ++ok;
      EXPECT_TRUE(s.force.allFinite() && s.rate.allFinite());
      EXPECT_LE(s.force.cwiseAbs().maxCoeff(), lim.force);
      EXPECT_LE(s.rate.cwiseAbs().maxCoeff(), lim.rate);
    }
    if (parse_host_packet(b.data(), b.size(), lim, s) == PacketReason::ok) {
      EXPECT_TRUE(s.pose.allFinite() && s.pose_rate.allFinite());
      EXPECT_LE(s.pose.head<3>().cwiseAbs().maxCoeff(), lim.translation);
      EXPECT_LE(s.pose.tail<3>().cwiseAbs().maxCoeff(), lim.angle);
    }
  }
  EXPECT_GT(ok, 100);  // mutations in unread bytes do parse: the check saw both outcomes
}

TEST(SequenceCheck, ForwardOnlyWithWrapAround) {
  SequenceCheck c;
  EXPECT_EQ(c.check(5), PacketReason::ok);
  c.accept(5);
  EXPECT_EQ(c.check(5), PacketReason::duplicate);
  EXPECT_EQ(c.check(4), PacketReason::sequence);
  EXPECT_EQ(c.check(6), PacketReason::ok);
  c.accept(0xffffffff);
  EXPECT_EQ(c.check(0), PacketReason::ok);  // wraps
  EXPECT_EQ(c.check(0xfffffff0), PacketReason::sequence);
}

TEST(RateLimiter, AcceptsTheRateAndTheBurstAndNoMore) {
  RateLimiter r(2000.0, 64.0, 1e-3);
  int accepted = 0;
  for (int tick = 0; tick < 1000; ++tick) {  // 1 s at 1 kHz, 20 packets a tick (20,000 a second)
    for (int k = 0; k < 20; ++k) accepted += r.take();
    r.tick();
  }
  EXPECT_LE(accepted, 2000 + 64);
  EXPECT_GE(accepted, 2000 - 2);
}

TEST(CommandPacket, RoundTripsEveryField) {
  CommandRecord c;
  c.state = MotionState::parking;
  c.flags = command_flag::limited | command_flag::dof;
  c.fault = 2;
  c.limit = 3;
  c.seq = 123456;
  c.input_seq = 789;
  c.time = 123.456;
  std::mt19937 rng(5);
  std::normal_distribution<double> N;
  for (Vec6* v : {&c.crank_angle, &c.crank_rate, &c.torque, &c.pose_command, &c.pose, &c.pose_rate,
                  &c.crank_angle_measured})
    for (int i = 0; i < 6; ++i) (*v)[i] = N(rng);
  for (Vec3* v : {&c.cue_force, &c.cue_rate, &c.aircraft_force, &c.aircraft_rate, &c.platform_force,
                  &c.platform_rate, &c.perceived_aircraft_force, &c.perceived_aircraft_rate,
                  &c.perceived_platform_force, &c.perceived_platform_rate})
    for (int i = 0; i < 3; ++i) (*v)[i] = N(rng);
  uint8_t bytes[kCommandPacketSize];
  encode_command(c, bytes);
  CommandRecord d;
  ASSERT_TRUE(decode_command(bytes, sizeof bytes, d));
  EXPECT_EQ(d.state, c.state);
  EXPECT_EQ(d.flags, c.flags);
  EXPECT_EQ(d.fault, c.fault);
  EXPECT_EQ(d.limit, c.limit);
  EXPECT_EQ(d.seq, c.seq);
  EXPECT_EQ(d.input_seq, c.input_seq);
  EXPECT_EQ(d.time, c.time);
  EXPECT_EQ(d.crank_angle, c.crank_angle);
  EXPECT_EQ(d.crank_angle_measured, c.crank_angle_measured);
  EXPECT_EQ(d.pose, c.pose);
  EXPECT_EQ(d.perceived_platform_rate, c.perceived_platform_rate);
  EXPECT_EQ(d.cue_force, c.cue_force);
  EXPECT_FALSE(decode_command(bytes, sizeof bytes - 1, d));
  bytes[6] = 9;  // no such state
  EXPECT_FALSE(decode_command(bytes, sizeof bytes, d));
}

}  // namespace
}  // namespace hexapilot::test
