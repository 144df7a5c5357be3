// The session's recorder (docs/online.md, "The recorded session"): the loop thread hands each
// tick's records to lock-free single-producer single-consumer rings (a push never blocks nor
// allocates; a full ring drops the record and counts it), and a writer thread of its own drains
// them into the session folder, computes the timing statistics and writes session.json.
//
// Files (all little-endian; python/hexapilot/online/session.py reads them):
//   commands.bin  one command packet (packets.hpp, 464 bytes) per tick
//   inputs.bin    one InputRecord (424 bytes) per datagram read, as received
//   ticks.bin     one TickRecord (24 bytes) per tick: timing, misses, latency
//   events.jsonl  state transitions, faults, envelope limiting, the watchdog, one JSON a line
//   session.json  the summary (ticks, deadline_misses, tick_us, latency_us, packets, states...),
//                 rewritten atomically every second and at the end ("complete": true)
// The writer write()s what it drained at least every flush_interval (0.25 s): the kernel keeps
// what was written when the process is killed (SIGKILL), so a kill loses at most the records
// of the last flush interval and what the rings held (both well under a second).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "hexapilot/packets.hpp"

namespace hexapilot {

// A bounded lock-free ring for one producer thread and one consumer thread. The capacity is
// rounded up to a power of two and allocated at construction; push and pop never allocate.
template <class T>
class SpscRing {
 public:
  explicit SpscRing(std::size_t capacity) {
    std::size_t n = 1;
    while (n < capacity) n <<= 1;
    buf_.reset(new T[n]);
    mask_ = n - 1;
  }
  bool push(const T& v) {
    const std::size_t h = head_.load(std::memory_order_relaxed);
    if (h - tail_.load(std::memory_order_acquire) > mask_) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    buf_[h & mask_] = v;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }
  bool pop(T& v) {
    const std::size_t t = tail_.load(std::memory_order_relaxed);
    if (t == head_.load(std::memory_order_acquire)) return false;
    v = buf_[t & mask_];
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }
  uint64_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::size_t capacity() const { return mask_ + 1; }

 private:
  std::unique_ptr<T[]> buf_;
  std::size_t mask_ = 0;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  std::atomic<uint64_t> dropped_{0};
};

// One tick's timing (ticks.bin, 24 bytes).
struct TickRecord {
  uint32_t seq = 0;
  uint16_t reads = 0;        // datagrams read this tick
  uint8_t missed = 0;        // 1: the tick ended after the next deadline
  uint8_t state = 0;         // MotionState
  int32_t wake_late_ns = 0;  // how late the thread woke after its deadline
  int32_t compute_ns = 0;    // from waking to the command sent
  int32_t latency_ns = -1;   // from the newest sample's arrival to this command (-1: no new sample)
  uint32_t skipped = 0;      // deadlines skipped after a miss
};

// One datagram as received (inputs.bin, 424 bytes; data beyond 408 bytes is not kept).
struct InputRecord {
  static constexpr std::size_t kKept = 408;
  uint32_t tick = 0;       // the tick that read it
  uint8_t reason = 0;      // PacketReason
  uint8_t format = 0;      // 0 FlightGear, 1 hexapilot
  uint16_t size = 0;       // the datagram's length (saturated at 65535)
  int64_t arrival_ns = 0;  // SO_TIMESTAMPNS, CLOCK_REALTIME [ns]
  uint8_t data[kKept];
};

// Something that happened (events.jsonl).
enum class EventKind : uint8_t {
  state = 0,        // code: the new MotionState; code2: the latched FaultCause
  fault = 1,        // code: FaultCause; value[0..2]: detail (leg, margin, ...)
  limit_begin = 2,  // code: EnvelopeLimit; code2: leg; value[0]: the scale kept
  limit_end = 3,    // value[0]: ticks limited
  host_lost = 4,    // the watchdog: no fresh host sample; value[0]: age [s]
  host_back = 5,
  realtime = 6,  // code: bit 0 SCHED_FIFO granted, bit 1 mlockall granted
  adapter = 7,   // the adapter's error
  request = 8,   // an operator's request taken at this tick; code: HostCommand
  washout = 9,   // a washout failure (motion_core.hpp's CueStatus in code); value[0]: failures so far
};
struct EventRecord {
  uint32_t tick = 0;
  EventKind kind = EventKind::state;
  uint8_t code = 0, code2 = 0, pad = 0;
  double value[3] = {0.0, 0.0, 0.0};
};

// Log-linear histogram of durations in nanoseconds: 100 ns bins to 100 us, 10 us bins to
// 10 ms, 1 ms bins to 1 s, then one overflow bin; the maximum is kept exactly. A percentile is
// its bin's upper edge (so at most one bin above the true value), the maximum when it is lower.
class Histogram {
 public:
  void add(int64_t ns);
  uint64_t count() const { return count_; }
  int64_t max() const { return max_; }
  double percentile_us(double p) const;  // p in [0, 100]
 private:
  static constexpr int kBins = 1000 + 990 + 990 + 1;
  static int bin(int64_t ns);
  static int64_t upper_edge(int b);
  uint64_t bins_[kBins] = {};
  uint64_t count_ = 0;
  int64_t max_ = 0;
};

// The counters of a session, written by the loop thread and read by any other (relaxed atomics:
// each is exact, a snapshot of several may straddle a tick).
struct MotionCounters {
  std::atomic<uint64_t> ticks{0}, deadline_misses{0}, received{0}, accepted{0}, used{0};
  std::atomic<uint64_t> rejected[kPacketReasons] = {};
  std::atomic<uint64_t> kernel_dropped{0}, limited_ticks{0}, saturated_ticks{0}, sends_failed{0};
  std::atomic<uint64_t> limited_by[8] = {};  // by EnvelopeLimit
  std::atomic<uint64_t> washout_failures{0};
  std::atomic<uint64_t> washout_failed_by[8] = {};  // by CueStatus (motion_core.hpp)
  static void bump(std::atomic<uint64_t>& c, uint64_t by = 1) {
    c.store(c.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
  }
};

// What session.json says about the session's set-up (filled once before the loop starts).
struct SessionInfo {
  std::string format, mode, plant, upsampling, listen, send, platform;
  double rate_hz = 1000.0;
  bool sched_fifo = false, mlockall = false;
  std::string realtime_message;  // what was refused, said once
  std::string settings_json;     // the full settings as a JSON object (written verbatim)
};

class SessionRecorder {
 public:
  // folder empty: nothing is written, the statistics are still kept. The folder must exist.
  SessionRecorder(const std::string& folder, const SessionInfo& info, const MotionCounters& counters,
                  std::size_t ring_ticks = 1 << 14, std::size_t ring_inputs = 1 << 13);
  ~SessionRecorder();
  SessionRecorder(const SessionRecorder&) = delete;
  SessionRecorder& operator=(const SessionRecorder&) = delete;

  void start();  // the writer thread
  // What the loop thread was granted (SCHED_FIFO, mlockall) and what was refused, for session.json.
  void set_realtime(bool sched_fifo, bool mlockall, const std::string& message);
  // The loop thread's side: never blocks, never allocates.
  void push_command(const CommandRecord& c) { commands_.push(c); }
  void push_tick(const TickRecord& t) { ticks_.push(t); }
  void push_input(const InputRecord& r) { inputs_.push(r); }
  void push_event(const EventRecord& e) { events_.push(e); }
  // Stops the writer after draining everything, writes session.json with complete = true.
  void stop();

  // The summary as JSON, as session.json holds it (any thread; consistent at the last drain).
  std::string summary_json() const;
  // The newest command drained (for telemetry and the Python side); a default record until
  // has_command().
  CommandRecord latest_command() const;
  // Whether a command has been drained yet.
  bool has_command() const;
  uint64_t dropped_records() const;
  // A telemetry callback run by the writer thread at most every `interval` seconds with the
  // newest command (outside the loop thread; the viewer's stream).
  void set_telemetry(std::function<void(const CommandRecord&, const std::string& summary)> f,
                     double interval);
  // The washout's own section of session.json's "washout" (its "solver": e.g. the MPC's solve
  // statistics): f returns a JSON object; run by the writer thread and summary_json() (never the
  // loop thread), so it may read only what is safe to read from any thread (atomics).
  void set_washout_section(std::function<std::string()> f);

 private:
  void run();
  void drain(bool final);
  void write_summary(bool complete);
  std::string summary_locked(bool complete) const;

  std::string folder_;
  SessionInfo info_;
  const MotionCounters& counters_;
  SpscRing<CommandRecord> commands_;
  SpscRing<TickRecord> ticks_;
  SpscRing<InputRecord> inputs_;
  SpscRing<EventRecord> events_;
  std::FILE *f_commands_ = nullptr, *f_ticks_ = nullptr, *f_inputs_ = nullptr, *f_events_ = nullptr;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  bool started_ = false, stopped_ = false;
  std::atomic<bool> complete_{false};

  mutable std::mutex mutex_;  // the writer thread and readers of the summary (never the loop thread)
  Histogram tick_, wake_, latency_;
  uint64_t ticks_seen_ = 0, misses_seen_ = 0;
  int max_streak_ = 0, streak_ = 0;
  CommandRecord latest_;
  bool has_latest_ = false;
  struct StateAt {
    double time;
    MotionState state;
    uint8_t fault;  // FaultCause
  };
  std::vector<StateAt> states_;
  std::vector<EventRecord> faults_;
  std::function<void(const CommandRecord&, const std::string&)> telemetry_;
  double telemetry_interval_ = 0.05;
  std::function<std::string()> washout_section_;
};

}  // namespace hexapilot
