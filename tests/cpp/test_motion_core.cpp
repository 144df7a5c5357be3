// The motion computer's tick, without clock or sockets: sequencing from the host's packets
// (FlightGear's with the automatic engage, hexapilot's with commands), the watchdog's timing,
// hostile packets counted by reason and never moving the platform, the envelope (checked against
// inverse kinematics and the limits directly), faults and their latching, the hardware adapter
// path (forward kinematics of the simulated drive's angles), and determinism (a replay of the
// same datagrams at the same ticks gives the same commands, bit for bit).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "hexapilot/motion_core.hpp"
#include "hexapilot/motion_pipeline.hpp"
#include "hexapilot/preset.hpp"

namespace hexapilot::test {
namespace {

// A stand-in for the cueing pipeline: a "washout" proportional to the specific force's deviation
// from trim (no filter, no latency) and a perfect plant (the achieved state is the reference).
class StandIn : public TickPipeline {
 public:
  explicit StandIn(const Platform& p) : home_(p.params().home_pose), g_(p.params().gravity) {}
  void reset_cueing() override { ++cueing_resets; }
  CueStatus cue(const Vec3& f, const Vec3& w, Desired& ref) override {
    ref = Desired{home_, Vec6::Zero(), Vec6::Zero()};
    for (int i = 0; i < 3; ++i) ref.u[i] += gain * (f[i] - (i == 2 ? g_ : 0.0));
    for (int i = 0; i < 3; ++i) ref.u[3 + i] += gain * w[i];
    return CueStatus::ok;
  }
  void reset_plant(const Vec6& u, const Vec6&) override { reset_at = u; }
  PlantStatus follow(const Desired& ref, AchievedState& s) override {
    if (diverge_at >= 0 && steps++ == diverge_at) return PlantStatus::diverged;
    s.u = ref.u;
    s.u_dot = ref.u_dot;
    s.u_ddot = ref.u_ddot;
    s.tau.setZero();
    return PlantStatus::ok;
  }
  void observe(const AchievedState&, const Vec3&, const Vec3&, CommandRecord&) override {}
  double gain = 0.01;
  int cueing_resets = 0;
  long diverge_at = -1, steps = 0;
  Vec6 reset_at = Vec6::Zero();

 private:
  Vec6 home_;
  double g_;
};

MotionSettings fast_settings(HostFormat format, HostMode mode) {
  MotionSettings s;
  s.format = format;
  s.mode = mode;
  s.sequencer.translation = {0.5, 2.0, 20.0};
  s.sequencer.rotation = {1.0, 4.0, 40.0};
  s.sequencer.fade_time = 0.1;
  s.sequencer.watchdog_time = 0.05;
  s.sequencer.engage_after = format == HostFormat::fgnetfdm ? 10 : 0;
  return s;
}

std::array<uint8_t, kFgNetFdmSize> fg_packet(double ax_ft, double k) {
  std::array<uint8_t, kFgNetFdmSize> p;
  encode_fgnetfdm(0.01 * std::sin(k), 0.02, 0.3, 0.0, 0.0, 0.001 * k, ax_ft, 0.0, -32.174, p);
  return p;
}

// The envelope checked independently: inverse kinematics closes, each crank angle lies between
// its stops and each crank rate below its maximum (from the command's own fields).
void expect_inside_limits(const Platform& p, const CommandRecord& c) {
  Configuration cfg;
  ASSERT_TRUE(inverse_kinematics(p, c.pose_command, cfg)) << c.seq;
  const Limits& L = p.limits();
  for (int n = 0; n < kLegs; ++n) {
    const double beta = std::atan2(cfg.legs[n].sb, cfg.legs[n].cb);
    EXPECT_NEAR(beta, c.crank_angle[n], 1e-12);
    EXPECT_GE(beta, L.crank_angle_min) << c.seq;
    EXPECT_LE(beta, L.crank_angle_max) << c.seq;
    EXPECT_LE(std::fabs(c.crank_rate[n]), L.crank_rate_max) << c.seq;
  }
  EXPECT_TRUE(c.crank_angle.allFinite() && c.pose.allFinite() && c.torque.allFinite());
}

struct Collect : EventSink {
  std::vector<EventRecord> events;
  void event(const EventRecord& e) override { events.push_back(e); }
  int count(EventKind k) const {
    int n = 0;
    for (const auto& e : events) n += e.kind == k;
    return n;
  }
};

TEST(MotionCore, SettledAtTheParkPoseUntilEngaged) {
  const Platform p;
  StandIn pipe(p);
  MotionCounters counters;
  MotionCore core(p, &pipe, nullptr, fast_settings(HostFormat::fgnetfdm, HostMode::mda), counters);
  CommandRecord c;
  for (int k = 0; k < 100; ++k) core.tick(false, c);
  EXPECT_EQ(c.state, MotionState::settled);
  EXPECT_NEAR((c.pose_command - p.park_pose()).norm(), 0.0, 1e-15);
  EXPECT_EQ(c.seq, 99u);
  EXPECT_DOUBLE_EQ(c.time, 0.099);
  expect_inside_limits(p, c);
}

TEST(MotionCore, FlightGearHostEngagesByItselfCuesAndTheWatchdogParks) {
  const Platform p;
  StandIn pipe(p);
  MotionCounters counters;
  Collect ev;
  const MotionSettings s = fast_settings(HostFormat::fgnetfdm, HostMode::mda);
  MotionCore core(p, &pipe, nullptr, s, counters, &ev);
  CommandRecord c;
  std::vector<MotionState> states;
  long engaged_at = -1, host_stop = 3000, parking_at = -1, settled_at = -1;
  for (long k = 0; k < 6000; ++k) {
    if (k < host_stop && k % 16 == 0) {
      const auto pkt = fg_packet(3.0, k);  // 3 ft/s^2 of surge
      EXPECT_EQ(core.receive(pkt.data(), pkt.size()), PacketReason::ok);
    }
    core.tick(false, c);
    expect_inside_limits(p, c);
    if (c.state == MotionState::engaged && engaged_at < 0) engaged_at = k;
    if (c.state == MotionState::parking && parking_at < 0 && k > host_stop - 100) parking_at = k;
    if (c.state == MotionState::settled && parking_at >= 0 && settled_at < 0) settled_at = k;
    if (k == 2500) {  // engaged and cueing: the stand-in's surge is the gain times the host's
      EXPECT_EQ(c.state, MotionState::engaged);
      EXPECT_NEAR(c.pose_command[0] - p.params().home_pose[0], pipe.gain * 3.0 * 0.3048, 1e-6);
      EXPECT_TRUE(c.flags & command_flag::host_fresh);
    }
  }
  // Engaging began at the 10th valid packet (tick 144), engaged after the profile.
  ASSERT_GT(engaged_at, 144);
  // The last packet came at tick 2992; the watchdog (0.05 s) parks at 2992 + 50.
  EXPECT_EQ(parking_at, 2992 + 50);
  ASSERT_GT(settled_at, parking_at);
  EXPECT_EQ(counters.accepted.load(), counters.received.load());
  EXPECT_EQ(ev.count(EventKind::host_lost), 1);
  EXPECT_GE(pipe.cueing_resets, 2);  // at construction and when cueing began
}

TEST(MotionCore, HostilePacketsAreCountedByReasonAndNeverMoveThePlatform) {
  const Platform p;
  StandIn pipe(p);
  MotionCounters counters;
  MotionSettings s = fast_settings(HostFormat::fgnetfdm, HostMode::mda);
  s.packet_rate = 1e4;  // three a tick here: not a flood
  MotionCore core(p, &pipe, nullptr, s, counters);
  std::mt19937 rng(4);
  std::uniform_int_distribution<int> byte(0, 255);
  CommandRecord c;
  std::vector<uint8_t> junk(600);
  for (long k = 0; k < 2000; ++k) {
    for (auto& b : junk) b = uint8_t(byte(rng));
    core.receive(junk.data(), 1 + k % 600);  // garbage of every length
    auto nan = fg_packet(1.0, k);
    std::memset(nan.data() + 100, 0xff, 4);  // A_X_pilot = NaN
    core.receive(nan.data(), nan.size());
    auto big = fg_packet(1e6, k);  // 1e6 ft/s^2
    core.receive(big.data(), big.size());
    core.tick(false, c);
    ASSERT_EQ(c.state, MotionState::settled);
    ASSERT_NEAR((c.pose_command - p.park_pose()).norm(), 0.0, 1e-15);
  }
  const auto rej = [&](PacketReason r) { return counters.rejected[static_cast<int>(r)].load(); };
  EXPECT_EQ(counters.received.load(), 6000u);
  EXPECT_EQ(counters.accepted.load(), 0u);
  EXPECT_EQ(rej(PacketReason::nonfinite), 2000u);
  EXPECT_EQ(rej(PacketReason::range), 2000u);
  // A random 408-byte datagram could only pass with version 24 in its first 4 bytes.
  EXPECT_EQ(rej(PacketReason::size) + rej(PacketReason::version) + rej(PacketReason::range) +
                rej(PacketReason::nonfinite),
            6000u);
}

TEST(MotionCore, AFloodIsDroppedAboveTheAcceptedRate) {
  const Platform p;
  StandIn pipe(p);
  MotionCounters counters;
  MotionSettings s = fast_settings(HostFormat::fgnetfdm, HostMode::mda);
  MotionCore core(p, &pipe, nullptr, s, counters);
  CommandRecord c;
  for (long k = 0; k < 1000; ++k) {  // 20 packets a tick: 20,000 a second for 1 s
    for (int i = 0; i < 20; ++i) {
      const auto pkt = fg_packet(1.0, k * 20 + i);
      core.receive(pkt.data(), pkt.size());
    }
    core.tick(false, c);
  }
  const uint64_t flood = counters.rejected[static_cast<int>(PacketReason::flood)].load();
  EXPECT_LE(counters.accepted.load(), static_cast<uint64_t>(s.packet_rate + s.packet_burst));
  EXPECT_EQ(counters.accepted.load() + flood, 20000u);
  EXPECT_EQ(counters.used.load(), 1000u);  // the newest of each tick
}

TEST(MotionCore, HexapilotHostCommandsAndSequenceNumbers) {
  const Platform p;
  StandIn pipe(p);
  MotionCounters counters;
  MotionCore core(p, &pipe, nullptr, fast_settings(HostFormat::hexapilot, HostMode::mda), counters);
  CommandRecord c;
  std::array<uint8_t, kHostPacketSize> pkt;
  uint32_t seq = 100;
  auto send = [&](uint32_t n, HostCommand cmd) {
    HostSample h;
    h.mode = HostMode::mda;
    h.command = cmd;
    h.seq = n;
    h.force = Vec3(0.5, 0.0, p.params().gravity);
    encode_host_packet(h, pkt);
    return core.receive(pkt.data(), pkt.size());
  };
  for (long k = 0; k < 200; ++k) {
    if (k % 10 == 0) EXPECT_EQ(send(seq++, HostCommand::none), PacketReason::ok);
    core.tick(false, c);
  }
  EXPECT_EQ(c.state, MotionState::settled);  // no automatic engage for hexapilot hosts
  EXPECT_EQ(send(seq - 1, HostCommand::none), PacketReason::duplicate);
  EXPECT_EQ(send(seq - 5, HostCommand::engage), PacketReason::sequence);  // refused: no engage
  core.tick(false, c);
  EXPECT_EQ(c.state, MotionState::settled);
  EXPECT_EQ(send(seq++, HostCommand::engage), PacketReason::ok);
  core.tick(false, c);
  EXPECT_EQ(c.state, MotionState::engaging);
  HostSample dof;
  dof.mode = HostMode::dof;
  dof.seq = seq++;
  encode_host_packet(dof, pkt);
  EXPECT_EQ(core.receive(pkt.data(), pkt.size()), PacketReason::mode);  // not this computer's mode
  for (long k = 0; k < 4000; ++k) {
    if (k % 10 == 0) send(seq++, k == 2000 ? HostCommand::park : HostCommand::none);
    core.tick(false, c);
    expect_inside_limits(p, c);
  }
  EXPECT_EQ(c.state, MotionState::settled);
}

TEST(MotionCore, TheEnvelopeLimitsACommandBeyondItTowardNeutral) {
  const Platform p;
  MotionCounters counters;
  SimulatedAdapter drive;
  MotionSettings s = fast_settings(HostFormat::hexapilot, HostMode::dof);
  Collect ev;
  MotionCore core(p, nullptr, &drive, s, counters, &ev);
  CommandRecord c;
  std::array<uint8_t, kHostPacketSize> pkt;
  uint32_t seq = 0;
  HostSample h;
  h.mode = HostMode::dof;
  h.command = HostCommand::engage;
  Vec6 last_beta = Vec6::Zero();
  for (long k = 0; k < 4000; ++k) {
    if (k % 10 == 0) {
      h.seq = seq++;
      h.pose.setZero();
      if (k > 2000) h.pose[2] = 0.5;  // half a metre of heave: far beyond the prototype's reach
      encode_host_packet(h, pkt);
      core.receive(pkt.data(), pkt.size());
      h.command = HostCommand::none;
    }
    core.tick(false, c);
    expect_inside_limits(p, c);
    // The margins of the command itself (leg_margins) stay within 1 - margin.
    LegMargins m;
    ASSERT_TRUE(leg_margins(p, c.pose_command, Vec6::Zero(), Vec6::Zero(), m));
    EXPECT_LE(m.crank_angle.maxCoeff(), 1.0 - s.envelope.margin + 1e-9);
    EXPECT_LE(std::fmax(m.rod_angle_crank.maxCoeff(), m.rod_angle_platform.maxCoeff()),
              1.0 - s.envelope.margin + 1e-9);
    // The command's crank steps from tick to tick (its real rate) stay within the rate limit.
    if (k > 0)
      EXPECT_LE((c.crank_angle - last_beta).cwiseAbs().maxCoeff() / core.dt(),
                (1.0 - s.envelope.margin) * p.limits().crank_rate_max * (1 + 1e-9));
    last_beta = c.crank_angle;
  }
  EXPECT_EQ(c.state, MotionState::engaged);
  EXPECT_TRUE(c.flags & command_flag::limited);
  EXPECT_NE(c.limit, 0);
  EXPECT_GT(c.pose_command[2], p.params().home_pose[2] + 0.01);  // as far up as it may go
  EXPECT_GT(counters.limited_ticks.load(), 1000u);
  EXPECT_EQ(ev.count(EventKind::limit_begin), 1);
  EXPECT_TRUE(c.flags & command_flag::measured);
}

TEST(MotionCore, ParkOnCommandFaultsLatchesAndResets) {
  const Platform p;
  MotionCounters counters;
  SimulatedAdapter drive;
  MotionSettings s = fast_settings(HostFormat::hexapilot, HostMode::dof);
  s.envelope.park_on_command = true;
  MotionCore core(p, nullptr, &drive, s, counters);
  CommandRecord c;
  std::array<uint8_t, kHostPacketSize> pkt;
  HostSample h;
  h.mode = HostMode::dof;
  for (long k = 0; k < 4000; ++k) {
    if (k % 10 == 0) {
      h.command = k == 0 ? HostCommand::engage : k == 3500 ? HostCommand::reset : HostCommand::none;
      h.pose[2] = k > 1500 ? 0.5 : 0.0;
      encode_host_packet(h, pkt);
      core.receive(pkt.data(), pkt.size());
      ++h.seq;
    }
    core.tick(false, c);
    expect_inside_limits(p, c);
    if (k == 3400) {
      EXPECT_EQ(c.state, MotionState::fault);
      EXPECT_EQ(c.fault, static_cast<uint8_t>(FaultCause::envelope));
      EXPECT_NEAR((c.pose_command - p.park_pose()).norm(), 0.0, 1e-12);
    }
  }
  EXPECT_EQ(c.state, MotionState::settled);  // reset at 3500
}

TEST(MotionCore, TheAdapterPathFollowsTheSimulatedDrive) {
  const Platform p;
  MotionCounters counters;
  SimulatedAdapterSettings ds;
  ds.delay = 0.004;
  ds.bandwidth = 30.0;
  SimulatedAdapter drive(ds);
  MotionCore core(p, nullptr, &drive, fast_settings(HostFormat::hexapilot, HostMode::dof), counters);
  CommandRecord c;
  core.request(HostCommand::engage);
  std::array<uint8_t, kHostPacketSize> pkt;
  HostSample h;
  h.mode = HostMode::dof;
  Vec6 last_cmd_beta = Vec6::Zero();
  for (long k = 0; k < 3000; ++k) {
    if (k % 10 == 0) {
      h.seq++;
      h.pose[0] = 0.01 * std::sin(0.002 * k);
      encode_host_packet(h, pkt);
      core.receive(pkt.data(), pkt.size());
    }
    core.tick(false, c);
    // The achieved pose's inverse kinematics gives the measured crank angles back.
    Configuration cfg;
    ASSERT_TRUE(inverse_kinematics(p, c.pose, cfg));
    for (int n = 0; n < kLegs; ++n)
      ASSERT_NEAR(std::atan2(cfg.legs[n].sb, cfg.legs[n].cb), c.crank_angle_measured[n],
                  1e-8);  // FK to 1e-10 m
    last_cmd_beta = c.crank_angle;
  }
  EXPECT_EQ(c.state, MotionState::engaged);
  EXPECT_NEAR((c.crank_angle_measured - last_cmd_beta).cwiseAbs().maxCoeff(), 0.0, 1e-3);  // tracking
}

TEST(MotionCore, AnAdapterErrorStopsAtOnceAndAResetParks) {
  const Platform p;
  MotionCounters counters;
  SimulatedAdapterSettings ds;
  ds.fail_after = 500;
  SimulatedAdapter drive(ds);
  MotionCore core(p, nullptr, &drive, fast_settings(HostFormat::hexapilot, HostMode::dof), counters);
  CommandRecord c;
  core.request(HostCommand::engage);
  std::array<uint8_t, kHostPacketSize> pkt;
  HostSample h;
  h.mode = HostMode::dof;
  Vec6 held = Vec6::Zero();
  for (long k = 0; k < 4000; ++k) {
    if (k % 10 == 0) {
      h.seq++;
      h.command = k == 2000 ? HostCommand::reset : HostCommand::none;
      encode_host_packet(h, pkt);
      core.receive(pkt.data(), pkt.size());
    }
    core.tick(false, c);
    if (k == 502) {
      EXPECT_EQ(c.state, MotionState::fault);
      EXPECT_EQ(c.fault, static_cast<uint8_t>(FaultCause::adapter));
      EXPECT_TRUE(drive.stopped());
      held = c.pose_command;
    }
    if (k > 502 && k < 2000) ASSERT_EQ(c.pose_command, held);  // stopped where it was
  }
  EXPECT_EQ(c.state, MotionState::settled);
  EXPECT_FALSE(drive.stopped());
}

TEST(MotionCore, AStreakOfDeadlineMissesParks) {
  const Platform p;
  StandIn pipe(p);
  MotionCounters counters;
  MotionSettings s = fast_settings(HostFormat::fgnetfdm, HostMode::mda);
  MotionCore core(p, &pipe, nullptr, s, counters);
  CommandRecord c;
  for (long k = 0; k < 3000; ++k) {
    if (k % 16 == 0) {
      const auto pkt = fg_packet(1.0, k);
      core.receive(pkt.data(), pkt.size());
    }
    core.tick(k >= 1500 && k < 1500 + s.sequencer.overrun_streak, c);
    if (k == 1499) ASSERT_EQ(c.state, MotionState::engaged);
    if (k == 1500 + s.sequencer.overrun_streak) {
      EXPECT_EQ(c.state, MotionState::parking);
      EXPECT_EQ(c.fault, static_cast<uint8_t>(FaultCause::overrun));
    }
  }
  EXPECT_EQ(c.state, MotionState::fault);
}

TEST(MotionCore, APlantThatDivergesStopsTheComputer) {
  const Platform p;
  StandIn pipe(p);
  pipe.diverge_at = 800;
  MotionCounters counters;
  MotionCore core(p, &pipe, nullptr, fast_settings(HostFormat::fgnetfdm, HostMode::mda), counters);
  CommandRecord c;
  for (long k = 0; k < 1000; ++k) {
    if (k % 16 == 0) {
      const auto pkt = fg_packet(1.0, k);
      core.receive(pkt.data(), pkt.size());
    }
    core.tick(false, c);
  }
  EXPECT_EQ(c.state, MotionState::fault);
  EXPECT_EQ(c.fault, static_cast<uint8_t>(FaultCause::diverged));
}

TEST(MotionCore, AReplayOfTheSameDatagramsGivesTheSameCommandsBitForBit) {
  const Platform p;
  std::mt19937 rng(9);
  std::bernoulli_distribution lose(0.3);
  struct In {
    long tick;
    std::array<uint8_t, kFgNetFdmSize> bytes;
  };
  std::vector<In> inputs;
  for (long k = 0; k < 3000; ++k)
    if (k % 16 == 0 && !lose(rng)) inputs.push_back({k, fg_packet(2.0 * std::sin(0.003 * k), k)});
  auto run = [&](std::vector<std::array<uint8_t, kCommandPacketSize>>& out) {
    StandIn pipe(p);
    MotionCounters counters;
    MotionSettings s = fast_settings(HostFormat::fgnetfdm, HostMode::mda);
    s.upsampling = Upsampling::linear;
    MotionCore core(p, &pipe, nullptr, s, counters);
    CommandRecord c;
    std::size_t i = 0;
    for (long k = 0; k < 3000; ++k) {
      while (i < inputs.size() && inputs[i].tick == k) {
        core.receive(inputs[i].bytes.data(), kFgNetFdmSize);
        ++i;
      }
      core.tick(false, c);
      out.emplace_back();
      encode_command(c, out.back().data());
    }
  };
  std::vector<std::array<uint8_t, kCommandPacketSize>> a, b;
  run(a);
  run(b);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) ASSERT_EQ(a[k], b[k]) << k;
}

// A session of the real pipeline whose washout fails on cue (FailingWashout): the cueing of a
// gentle, steady manoeuvre, the washout failing at its step `at` (or parking first at `park_at`).
struct FailureRun {
  std::vector<CommandRecord> c;
  Collect events;
  MotionCounters counters;
  bool profiles_within_bounds = true;
};
void failure_run(FailureRun& r, FailingWashout::Kind kind, int at, long park_at = -1) {
  const Platform p;
  const Controller ctrl(p, Gains());
  const double h = 1e-3;
  const ClassicalWashout classical(WashoutParams(), p.params().home_pose, p.params().gravity, h);
  MotionPipeline pipe(p, ctrl, FailingWashout(classical, kind, at), h);
  MotionSettings s = fast_settings(HostFormat::hexapilot, HostMode::mda);
  MotionCore core(p, &pipe, nullptr, s, r.counters, &r.events);
  std::array<uint8_t, kHostPacketSize> pkt;
  HostSample hs;
  hs.mode = HostMode::mda;
  CommandRecord c;
  for (long k = 0; k < 9000; ++k) {
    if (k % 10 == 0) {
      const double t = k * h;
      hs.command = k == 0 ? HostCommand::engage : k == park_at ? HostCommand::park : HostCommand::none;
      hs.force = Vec3(0.8 * std::sin(1.3 * t), 0.4 * std::sin(0.7 * t), p.params().gravity);
      hs.rate = Vec3(0.05 * std::sin(0.9 * t), 0.0, 0.03);
      encode_host_packet(hs, pkt);
      core.receive(pkt.data(), pkt.size());
      ++hs.seq;
    }
    core.tick(false, c);
    expect_inside_limits(p, c);
    if (c.state == MotionState::engaging || c.state == MotionState::parking)
      r.profiles_within_bounds &= core.sequencer().profile_within_bounds();
    r.c.push_back(c);
  }
}

// The first tick of a state after tick `from` (-1: none).
long first_in(const std::vector<CommandRecord>& c, MotionState st, long from) {
  for (long k = from; k < static_cast<long>(c.size()); ++k)
    if (c[k].state == st) return k;
  return -1;
}

TEST(MotionCore, AWashoutFailureHoldsTheLastReferenceThenReturnsToNeutralAndCuesAgain) {
  for (auto kind : {FailingWashout::Kind::failed, FailingWashout::Kind::nonfinite}) {
    FailureRun r;
    failure_run(r, kind, 1500);  // 1.5 s after the cueing began
    const Platform p;
    const double dt = 1e-3;
    const long engaged = first_in(r.c, MotionState::engaged, 0);
    ASSERT_GT(engaged, 0);
    const long fail = engaged + 1500 - 1;  // the washout's 1500th step since its reset
    const long back = first_in(r.c, MotionState::engaging, engaged);
    ASSERT_EQ(back, fail + 1);  // the tick after the failure: a profile to neutral
    EXPECT_EQ(r.c[fail].state, MotionState::engaged);
    // The failing tick continues the last good reference: the pose keeps its rate (a second
    // difference of the commanded poses as small as the washout's own).
    const Vec6 v0 = (r.c[fail - 1].pose_command - r.c[fail - 2].pose_command) / dt;
    const Vec6 v1 = (r.c[fail].pose_command - r.c[fail - 1].pose_command) / dt;
    EXPECT_LT((v1 - v0).cwiseAbs().maxCoeff(), 0.05 * dt * 1e3) << "a jump at the failure";
    EXPECT_TRUE(r.c[fail].pose_command.allFinite());
    // The profile ends at neutral at rest, within the sequencer's bounds, then cueing resumes.
    const long again = first_in(r.c, MotionState::engaged, back);
    ASSERT_GT(again, back);
    EXPECT_LT((r.c[again - 1].pose_command - p.params().home_pose).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_TRUE(r.profiles_within_bounds);
    const MotionSettings s = fast_settings(HostFormat::hexapilot, HostMode::mda);
    for (long k = back + 1; k < again; ++k) {  // finite differences of the commands themselves
      const Vec6 v = (r.c[k].pose_command - r.c[k - 1].pose_command) / dt;
      for (int i = 0; i < 6; ++i)
        EXPECT_LE(std::fabs(v[i]), 1.001 * (i < 3 ? s.sequencer.translation : s.sequencer.rotation).velocity)
            << k;
    }
    EXPECT_EQ(r.c.back().state, MotionState::engaged);  // the washout reset cues again
    EXPECT_GT((r.c.back().pose_command - p.params().home_pose).norm(), 1e-4);
    // Counted and recorded.
    const CueStatus why = kind == FailingWashout::Kind::failed ? CueStatus::failed : CueStatus::nonfinite;
    EXPECT_EQ(r.counters.washout_failures.load(), 1u);
    EXPECT_EQ(r.counters.washout_failed_by[static_cast<int>(why)].load(), 1u);
    ASSERT_EQ(r.events.count(EventKind::washout), 1);
    for (const auto& e : r.events.events)
      if (e.kind == EventKind::washout) {
        EXPECT_EQ(e.tick, static_cast<uint32_t>(fail));
        EXPECT_EQ(e.code, static_cast<uint8_t>(why));
      }
  }
}

TEST(MotionCore, AWashoutFailureWhileTheCuesFadeOutParksAtOnce) {
  const long park_at = 3000;
  FailureRun clean;  // no failure (step 10^6): where the cueing began and the fade-out
  failure_run(clean, FailingWashout::Kind::failed, 1000000, park_at);
  const long engaged = first_in(clean.c, MotionState::engaged, 0);
  const long parking = first_in(clean.c, MotionState::parking, engaged);
  ASSERT_GT(engaged, 0);
  ASSERT_GT(parking, engaged);
  const long fail = parking + 40;  // inside the 100-tick fade-out
  FailureRun r;
  failure_run(r, FailingWashout::Kind::failed, static_cast<int>(fail - engaged + 1), park_at);
  for (long k = 0; k < fail; ++k) ASSERT_EQ(r.c[k].pose_command, clean.c[k].pose_command) << k;
  // Without the failure the cues fade out for 100 ticks, then the profile lowers: with it the
  // profile starts at the next tick, straight to the park pose, and the computer settles.
  EXPECT_EQ(r.c[fail + 1].state, MotionState::parking);
  EXPECT_NE(r.c[fail + 1].pose_command, clean.c[fail + 1].pose_command);
  EXPECT_TRUE(r.profiles_within_bounds);
  EXPECT_EQ(r.c.back().state, MotionState::settled);
  EXPECT_EQ(r.counters.washout_failures.load(), 1u);
  EXPECT_LT(first_in(r.c, MotionState::settled, fail), first_in(clean.c, MotionState::settled, parking));
}

TEST(Upsampler, HoldAndLinearAgainstTheirDefinitions) {
  Upsampler hold(Upsampling::hold), lin(Upsampling::linear);
  hold.reset(Vec6::Zero());
  lin.reset(Vec6::Zero());
  const Vec6 a = Vec6::Constant(1.0), b = Vec6::Constant(3.0);
  hold.accept(a, 0);
  lin.accept(a, 0);
  EXPECT_EQ(hold.value(0), a);
  EXPECT_EQ(lin.value(0), a);  // the first sample: no ramp from nothing
  for (long k = 1; k < 10; ++k) {
    hold.value(k);
    lin.value(k);
  }
  hold.accept(b, 10);
  lin.accept(b, 10);  // the measured period: 10 ticks
  for (long k = 10; k < 25; ++k) {
    EXPECT_EQ(hold.value(k), b);
    const double s = std::fmin(1.0, (k - 10 + 1) / 10.0);
    EXPECT_NEAR(lin.value(k)[0], 1.0 + s * 2.0, 1e-15);
  }
}

TEST(DofFilter, EqualsTheCriticallyDampedStepResponse) {
  const double w = 50.0, dt = 1e-3;
  DofFilter f(w, dt);
  f.reset(Vec6::Zero());
  Desired d;
  for (int k = 1; k <= 200; ++k) {
    f.step(Vec6::Constant(0.1), d);
    const double t = k * dt;
    // x(t) = r (1 - (1 + w t) e^{-w t}), x'(t) = r w^2 t e^{-w t}.
    EXPECT_NEAR(d.u[0], 0.1 * (1 - (1 + w * t) * std::exp(-w * t)), 1e-14);
    EXPECT_NEAR(d.u_dot[0], 0.1 * w * w * t * std::exp(-w * t), 1e-12);
    EXPECT_NEAR(d.u_ddot[0], 0.1 * w * w * (1 - w * t) * std::exp(-w * t), 1e-10);
  }
}

}  // namespace
}  // namespace hexapilot::test
