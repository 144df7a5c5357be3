// No heap allocation in the motion computer's tick (whole sessions through it, on the pipeline
// and on the simulated drive) nor in the recorder's rings: every malloc of the process is
// counted as in test_alloc.cpp (the link wraps malloc, calloc, realloc; operator new is
// replaced), and the count must not move across the ticks.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <vector>

#include "hexapilot/motion_core.hpp"
#include "hexapilot/motion_pipeline.hpp"
#include "hexapilot/recorder.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

extern "C" {
void* __real_malloc(size_t);
void* __real_calloc(size_t, size_t);
void* __real_realloc(void*, size_t);
void* __wrap_malloc(size_t n) {
  ++g_allocations;
  return __real_malloc(n);
}
void* __wrap_calloc(size_t a, size_t b) {
  ++g_allocations;
  return __real_calloc(a, b);
}
void* __wrap_realloc(void* p, size_t n) {
  ++g_allocations;
  return __real_realloc(p, n);
}
}

void* operator new(size_t n) {
  ++g_allocations;
  if (void* p = __real_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return operator new(n); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }

namespace hexapilot::test {
namespace {

TEST(NoAllocationOnline, CounterSeesAllocations) {
  const long before = g_allocations;
  static void* volatile sink;
  std::vector<double>* v = new std::vector<double>(100);
  sink = v->data();
  delete v;
  EXPECT_GE(g_allocations - before, 2);  // the check itself can fail
}

// The motion computer's tick, with the datagrams of each tick: a FlightGear host at 60 Hz with
// garbage, NaN packets and a flood beside it, through the whole sequence (settled, engaging,
// engaged, parking), on the real pipeline (washout, closed loop, head motion, perception) and on
// the simulated drive (DOF, forward kinematics); and the recorder's rings.
std::array<uint8_t, kFgNetFdmSize> fg_packet(long k) {
  std::array<uint8_t, kFgNetFdmSize> pkt;
  encode_fgnetfdm(0.02, 0.03, 0.1, 0.01, 0.0, 0.02, 2.0 * std::sin(0.01 * k), 0.5, -32.2, pkt);
  return pkt;
}

long motion_ticks(MotionCore& core, long ticks, HostFormat format) {
  CommandRecord c;
  std::array<uint8_t, kHostPacketSize> hx;
  HostSample h;
  h.mode = HostMode::dof;
  const uint8_t junk[50] = {1, 2, 3};
  const long before = g_allocations;
  for (long k = 0; k < ticks; ++k) {
    if (k % 16 == 0) {
      if (format == HostFormat::fgnetfdm) {
        const auto pkt = fg_packet(k);
        core.receive(pkt.data(), pkt.size());
      } else {
        h.seq = static_cast<uint32_t>(k);
        h.command = k == 0                          ? HostCommand::engage
                    : k / 16 == (ticks - 1500) / 16 ? HostCommand::park
                                                    : HostCommand::none;
        h.pose[0] = 0.01 * std::sin(0.003 * k);
        encode_host_packet(h, hx);
        core.receive(hx.data(), hx.size());
      }
      core.receive(junk, sizeof junk);
    }
    if (format == HostFormat::fgnetfdm && k == ticks - 1500) core.request(HostCommand::park);
    core.tick(false, c);
  }
  return g_allocations - before;
}

MotionSettings quick(HostFormat f, HostMode m) {
  MotionSettings s;
  s.format = f;
  s.mode = m;
  s.sequencer.translation = {0.5, 2.0, 20.0};
  s.sequencer.rotation = {1.0, 4.0, 40.0};
  s.sequencer.fade_time = 0.05;
  s.sequencer.engage_after = f == HostFormat::fgnetfdm ? 5 : 0;
  return s;
}

TEST(NoAllocationOnline, MotionComputerTicksOnThePipeline) {
  const Platform p;
  const Controller ctrl(p, Gains());
  const ClassicalWashout washout(WashoutParams(), p.params().home_pose, p.params().gravity, 1e-3);
  MotionPipeline pipe(p, ctrl, washout, 1e-3);
  MotionCounters counters;
  MotionCore core(p, &pipe, nullptr, quick(HostFormat::fgnetfdm, HostMode::mda), counters);
  // An engage request: the junk datagram beside each host packet resets the host's valid run,
  // so the automatic engage alone would never fire and the cueing would not run.
  core.request(HostCommand::engage);
  EXPECT_EQ(motion_ticks(core, 4000, HostFormat::fgnetfdm), 0);
  EXPECT_EQ(core.state(), MotionState::settled);  // the whole sequence ran
  EXPECT_GT(counters.accepted.load(), 100u);
}

TEST(NoAllocationOnline, MotionComputerTicksThroughWashoutFailuresAndTheirFallback) {
  // The washout fails (failed, then a non-finite reference after the next reset): the
  // continuation, the counters, the event, the profile to neutral and the restart in trim.
  const Platform p;
  const Controller ctrl(p, Gains());
  const ClassicalWashout classical(WashoutParams(), p.params().home_pose, p.params().gravity, 1e-3);
  const FailingWashout failing(FailingWashout(classical, FailingWashout::Kind::nonfinite, 400, 1, true),
                               FailingWashout::Kind::failed, 200);
  MotionPipeline pipe(p, ctrl, failing, 1e-3);
  MotionCounters counters;
  struct Sink : EventSink {
    long washout = 0;
    void event(const EventRecord& e) override { washout += e.kind == EventKind::washout; }
  } sink;
  MotionCore core(p, &pipe, nullptr, quick(HostFormat::fgnetfdm, HostMode::mda), counters, &sink);
  core.request(HostCommand::engage);  // the junk beside the host keeps its valid run short
  EXPECT_EQ(motion_ticks(core, 6000, HostFormat::fgnetfdm), 0);
  EXPECT_GE(counters.washout_failures.load(), 2u);
  EXPECT_EQ(sink.washout, static_cast<long>(counters.washout_failures.load()));
  EXPECT_EQ(core.state(), MotionState::settled);
}

TEST(NoAllocationOnline, MotionComputerTicksOnTheSimulatedDrive) {
  const Platform p;
  SimulatedAdapterSettings ds;
  ds.delay = 0.003;
  ds.bandwidth = 20.0;
  SimulatedAdapter drive(ds);
  MotionCounters counters;
  MotionCore core(p, nullptr, &drive, quick(HostFormat::hexapilot, HostMode::dof), counters);
  EXPECT_EQ(motion_ticks(core, 4000, HostFormat::hexapilot), 0);
  EXPECT_EQ(core.state(), MotionState::settled);
}

TEST(NoAllocationOnline, RecorderRingsPushWithoutAllocating) {
  MotionCounters counters;
  SessionRecorder rec("", SessionInfo(), counters, 1 << 10, 1 << 8);
  const long before = g_allocations;
  CommandRecord c;
  TickRecord t;
  InputRecord r;
  EventRecord e;
  for (int i = 0; i < 5000; ++i) {  // beyond the rings' capacity: the drops are counted, not grown
    rec.push_command(c);
    rec.push_tick(t);
    rec.push_input(r);
    rec.push_event(e);
  }
  EXPECT_EQ(g_allocations - before, 0);
  EXPECT_GT(rec.dropped_records(), 0u);
}

}  // namespace
}  // namespace hexapilot::test
