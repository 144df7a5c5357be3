// The recorder: the ring's order and its counted drops, the histogram's percentiles against a
// sorted sample (within one bin), and a session folder written by the writer thread read back
// byte for byte (the files' layouts are docs/online.md's; Python reads them in
// tests/python/test_online_session.py).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "hexapilot/recorder.hpp"

namespace hexapilot::test {
namespace {

TEST(SpscRing, KeepsOrderAcrossThreadsAndCountsWhatItDrops) {
  SpscRing<int> ring(1000);
  EXPECT_EQ(ring.capacity(), 1024u);
  const int n = 200000;
  std::vector<int> got;
  got.reserve(n);
  std::thread consumer([&] {
    int v;
    while (static_cast<int>(got.size()) < n) {
      if (ring.pop(v)) got.push_back(v);
    }
  });
  for (int i = 0; i < n; ++i)
    while (!ring.push(i)) {}
  consumer.join();
  for (int i = 0; i < n; ++i) ASSERT_EQ(got[i], i);
  SpscRing<int> small(4);
  for (int i = 0; i < 10; ++i) small.push(i);
  EXPECT_EQ(small.dropped(), 6u);
  int v;
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(small.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(small.pop(v));
}

TEST(Histogram, PercentilesWithinOneBinOfTheSortedSample) {
  std::mt19937 rng(1);
  std::lognormal_distribution<double> L(std::log(20000.0), 0.6);  // around 20 us
  Histogram h;
  std::vector<int64_t> x;
  for (int i = 0; i < 100000; ++i) {
    const int64_t ns = static_cast<int64_t>(L(rng));
    x.push_back(ns);
    h.add(ns);
  }
  std::sort(x.begin(), x.end());
  for (double p : {50.0, 99.0, 99.9}) {
    const double exact = x[static_cast<std::size_t>(std::ceil(p / 100 * x.size())) - 1] * 1e-3;
    const double bin = exact < 100 ? 0.1 : exact < 10000 ? 10.0 : 1000.0;  // [us]
    EXPECT_GE(h.percentile_us(p), exact - 1e-9) << p;
    EXPECT_LE(h.percentile_us(p), exact + bin + 1e-9) << p;
  }
  EXPECT_EQ(h.max(), x.back());
  EXPECT_DOUBLE_EQ(h.percentile_us(100), x.back() * 1e-3);
}

std::string read(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(SessionRecorder, WritesTheStreamsAndTheSummary) {
  // A fresh folder in the system's temporary directory (TMPDIR, else the platform's).
  std::string pattern = (std::filesystem::temp_directory_path() / "hexapilot_recorder_XXXXXX").string();
  const std::string dir = mkdtemp(pattern.data());
  MotionCounters counters;
  SessionInfo info;
  info.format = "fgnetfdm";
  info.rate_hz = 1000.0;
  {
    SessionRecorder rec(dir, info, counters);
    rec.start();
    for (uint32_t k = 0; k < 3000; ++k) {
      CommandRecord c;
      c.seq = k;
      c.time = k * 1e-3;
      c.state = k < 1000 ? MotionState::settled : MotionState::engaging;
      c.pose[2] = 0.3 + 1e-6 * k;
      rec.push_command(c);
      TickRecord t;
      t.seq = k;
      t.compute_ns = 10000 + static_cast<int32_t>(k % 100);  // 10.0 .. 10.099 us
      t.latency_ns = k % 16 == 0 ? 500000 : -1;
      t.missed = k == 2000;
      rec.push_tick(t);
      if (k == 1000) {
        EventRecord e;
        e.tick = k;
        e.kind = EventKind::state;
        e.code = static_cast<uint8_t>(MotionState::engaging);
        rec.push_event(e);
      }
      MotionCounters::bump(counters.ticks);
      if (k % 300 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    rec.stop();
    const std::string summary = rec.summary_json();
    EXPECT_NE(summary.find("\"complete\": true"), std::string::npos);
    EXPECT_NE(summary.find("\"ticks\": 3000"), std::string::npos);
    EXPECT_NE(summary.find("\"deadline_misses\": 1"), std::string::npos);
    EXPECT_NE(summary.find("{\"time\": 1, \"state\": \"engaging\"}"), std::string::npos);
    EXPECT_EQ(rec.dropped_records(), 0u);
  }
  const std::string commands = read(dir + "/commands.bin");
  ASSERT_EQ(commands.size(), 3000 * kCommandPacketSize);
  CommandRecord c;
  ASSERT_TRUE(decode_command(reinterpret_cast<const uint8_t*>(commands.data()) + 2999 * kCommandPacketSize,
                             kCommandPacketSize, c));
  EXPECT_EQ(c.seq, 2999u);
  EXPECT_EQ(c.pose[2], 0.3 + 1e-6 * 2999);
  EXPECT_EQ(read(dir + "/ticks.bin").size(), 3000 * sizeof(TickRecord));
  const std::string events = read(dir + "/events.jsonl");
  EXPECT_NE(events.find("\"event\": \"state\", \"state\": \"engaging\""), std::string::npos);
  const std::string summary = read(dir + "/session.json");
  EXPECT_NE(summary.find("\"tick_us\": {\"p50\": 10.0"), std::string::npos);  // 10.000 .. 10.099 us
  EXPECT_NE(summary.find("\"latency_us\": {\"p50\": 500"), std::string::npos);
  for (const char* f : {"commands.bin", "ticks.bin", "inputs.bin", "events.jsonl", "session.json"})
    std::remove((dir + "/" + f).c_str());
  std::remove(dir.c_str());
}

}  // namespace
}  // namespace hexapilot::test
