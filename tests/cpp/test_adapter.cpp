// The simulated adapter against the closed form of a delayed first-order lag, its stop and its
// injected error; the UDP link on loopback: arrival timestamps, truncation, the kernel's drops.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "hexapilot/adapter.hpp"
#include "hexapilot/params.hpp"
#include "hexapilot/udp.hpp"

namespace hexapilot::test {
namespace {

TEST(SimulatedAdapter, DelayedLagEqualsTheClosedForm) {
  SimulatedAdapterSettings s;
  s.delay = 0.010;
  s.bandwidth = 5.0;
  SimulatedAdapter a(s);
  const double dt = 1e-3;
  a.open(dt, Vec6::Zero());
  EXPECT_EQ(a.delay_ticks(), 10);
  CrankCommand c;
  c.angle = Vec6::Constant(0.2);  // a step at tick 0
  CrankMeasurement m;
  for (int k = 0; k < 400; ++k) {
    ASSERT_EQ(a.command(c), AdapterStatus::ok);
    ASSERT_EQ(a.measure(m), AdapterStatus::ok);
    // After command k the lag has integrated the step for (k + 1 - n_d) ticks.
    const int held = k + 1 - 10;
    const double want = held > 0 ? 0.2 * (1.0 - std::exp(-2.0 * kPi * 5.0 * dt * held)) : 0.0;
    ASSERT_NEAR(m.angle[3], want, 1e-14) << k;
  }
}

TEST(SimulatedAdapter, WithoutDelayOrLagFollowsAtOnce) {
  SimulatedAdapter a;
  a.open(1e-3, Vec6::Zero());
  CrankCommand c;
  c.angle << 0.1, 0.2, 0.3, 0.4, 0.5, 0.6;
  CrankMeasurement m;
  a.command(c);
  a.measure(m);
  EXPECT_EQ(m.angle, c.angle);
}

TEST(SimulatedAdapter, StopHoldsAndTheInjectedErrorComesOnce) {
  SimulatedAdapterSettings s;
  s.fail_after = 3;
  SimulatedAdapter a(s);
  a.open(1e-3, Vec6::Zero());
  CrankCommand c;
  c.angle = Vec6::Constant(0.1);
  CrankMeasurement m;
  for (int k = 0; k < 3; ++k) EXPECT_EQ(a.command(c), AdapterStatus::ok);
  EXPECT_EQ(a.command(c), AdapterStatus::error);
  EXPECT_STRNE(a.error(), "");
  a.stop();
  c.angle = Vec6::Constant(0.3);
  EXPECT_EQ(a.command(c), AdapterStatus::ok);
  a.measure(m);
  EXPECT_EQ(m.angle, Vec6::Constant(0.1));  // braked
  a.resume();
  a.command(c);
  a.measure(m);
  EXPECT_EQ(m.angle, Vec6::Constant(0.3));
}

TEST(SimulatedAdapter, RefusesBadSettings) {
  SimulatedAdapterSettings s;
  s.delay = -1;
  EXPECT_THROW(SimulatedAdapter{s}, std::invalid_argument);
  s = SimulatedAdapterSettings();
  s.bandwidth = NAN;
  EXPECT_THROW(SimulatedAdapter{s}, std::invalid_argument);
}

TEST(Udp, AddressesAreParsedOrRefusedByName) {
  const UdpAddress a = UdpAddress::parse("127.0.0.1:5500");
  EXPECT_EQ(a.port, 5500);
  EXPECT_EQ(a.str(), "127.0.0.1:5500");
  EXPECT_EQ(UdpAddress::parse("localhost:0").str(), "127.0.0.1:0");
  for (const char* bad : {"127.0.0.1", "127.0.0.1:", "127.0.0.1:70000", "nowhere:5", "1.2.3:4", ":5"})
    EXPECT_THROW(UdpAddress::parse(bad), std::invalid_argument) << bad;
}

TEST(Udp, LoopbackDatagramsCarryTheirArrivalTimes) {
  UdpReceiver rx(UdpAddress::parse("127.0.0.1:0"));
  ASSERT_GT(rx.port(), 0);
  UdpSender tx(UdpAddress::parse("127.0.0.1:" + std::to_string(rx.port())));
  Datagram d;
  EXPECT_EQ(rx.receive(d), UdpStatus::empty);
  const uint8_t msg[5] = {1, 2, 3, 4, 5};
  const int64_t before = realtime_ns();
  ASSERT_TRUE(tx.send(msg, sizeof msg));
  UdpStatus st = UdpStatus::empty;
  for (int i = 0; i < 1000 && st == UdpStatus::empty; ++i) {
    st = rx.receive(d);
    if (st == UdpStatus::empty) std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  ASSERT_EQ(st, UdpStatus::ok);
  EXPECT_EQ(d.size, 5u);
  EXPECT_EQ(d.data[4], 5);
  EXPECT_GE(d.arrival_ns, before - 1000000);  // the kernel's clock, within a millisecond
  EXPECT_LE(d.arrival_ns, realtime_ns());
  // An oversized datagram reports its real length (and is then refused by size).
  std::vector<uint8_t> big(3000, 7);
  ASSERT_TRUE(tx.send(big.data(), big.size()));
  for (int i = 0; i < 1000 && (st = rx.receive(d)) == UdpStatus::empty; ++i)
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  EXPECT_EQ(d.size, 3000u);
}

TEST(Udp, TheKernelsDropsOnAFullQueueAreCounted) {
  UdpReceiver rx(UdpAddress::parse("127.0.0.1:0"), 4096);  // a tiny queue
  UdpSender tx(UdpAddress::parse("127.0.0.1:" + std::to_string(rx.port())));
  const uint8_t msg[400] = {0};
  for (int i = 0; i < 500; ++i) tx.send(msg, sizeof msg);
  Datagram d;
  int got = 0;
  while (rx.receive(d) == UdpStatus::ok) ++got;
  EXPECT_LT(got, 500);
  // The count rides on the next datagram queued (SO_RXQ_OVFL is stamped at enqueue).
  tx.send(msg, sizeof msg);
  while (rx.receive(d) != UdpStatus::ok) std::this_thread::sleep_for(std::chrono::microseconds(100));
  EXPECT_EQ(rx.kernel_dropped(), static_cast<uint32_t>(500 - got));
}

TEST(Udp, APortInUseIsANamedError) {
  UdpReceiver a(UdpAddress::parse("127.0.0.1:0"));
  try {
    UdpReceiver b(UdpAddress::parse("127.0.0.1:" + std::to_string(a.port())));
    FAIL() << "bound twice";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(a.port())), std::string::npos);
  }
}

}  // namespace
}  // namespace hexapilot::test
