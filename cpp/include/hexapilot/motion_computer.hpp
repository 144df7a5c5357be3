// The motion computer (docs/online.md): a loop thread of its own that runs MotionCore
// (motion_core.hpp) against the clock, reads the host's datagrams (udp.hpp), sends a command
// packet per tick and hands every record to the SessionRecorder (recorder.hpp).
//
// The loop: absolute deadlines d_k = d_0 + k T on CLOCK_MONOTONIC (clock_nanosleep with
// TIMER_ABSTIME, never a relative sleep); a tick that ends after d_{k+1} is a deadline miss, and
// the loop then sleeps to the first deadline after its end (it skips ahead rather than running
// a burst; the skipped deadlines are counted; the core's time runs on its own ticks). Before the
// first tick it asks for SCHED_FIFO (priority `priority`) and mlockall(MCL_CURRENT | MCL_FUTURE)
// and prefaults its stack; where the process may not (EPERM), it says so once (stderr and
// session.json) and runs anyway. Nothing in a tick allocates, locks or touches Python: other
// threads talk to it through atomics only (requests, the state, the stop flag).
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "hexapilot/motion_core.hpp"
#include "hexapilot/udp.hpp"

namespace hexapilot {

struct ComputerSettings {
  MotionSettings motion;
  std::string listen = "127.0.0.1:5500";  // the host's datagrams
  std::string send;                       // the command stream's destination ("" none)
  std::string out;                        // the session folder ("" no recording); must exist
  double duration = 0.0;                  // stop by itself after this long [s]; 0: until stop()
  bool realtime = true;                   // ask for SCHED_FIFO and mlockall
  int priority = 80;                      // SCHED_FIFO priority, 1..99
  std::string platform;                   // the platform's name, for session.json
  std::string settings_json;              // the settings as JSON, for session.json
};

class MotionComputer : private EventSink {
 public:
  // Opens the sockets (throws std::runtime_error naming an address that cannot be used) and the
  // session's files; the loop starts with start(). pipeline and adapter as MotionCore's.
  MotionComputer(const Platform& platform, TickPipeline* pipeline, HardwareAdapter* adapter,
                 const ComputerSettings& settings);
  ~MotionComputer() override;
  MotionComputer(const MotionComputer&) = delete;
  MotionComputer& operator=(const MotionComputer&) = delete;

  void start();
  // Any thread: an operator's engage, park or reset, taken at the next tick.
  void request(HostCommand c);
  // Any thread: ends the loop at its next tick (it does not park: request park first and wait
  // for settled), then stops the recorder (session.json complete).
  void stop();
  // Waits up to `timeout` seconds for the loop to end (duration reached or stop()); true if ended.
  bool wait(double timeout);
  bool running() const { return running_.load(); }
  MotionState state() const { return static_cast<MotionState>(state_.load()); }
  uint64_t ticks() const { return counters_.ticks.load(std::memory_order_relaxed); }
  uint16_t port() const { return receiver_->port(); }
  double rate_hz() const { return settings_.motion.rate_hz; }
  std::string summary_json() const { return recorder_->summary_json(); }
  CommandRecord latest_command() const { return recorder_->latest_command(); }
  // Whether the recorder has drained a command yet (latest_command() is a default record before).
  bool has_command() const { return recorder_->has_command(); }
  const MotionCounters& counters() const { return counters_; }
  const ComputerSettings& settings() const { return settings_; }
  // The host watchdog's age of the newest sample at the last tick [s] (inf before any).
  double host_age() const { return host_age_.load(std::memory_order_relaxed); }
  // session.json's washout.solver section (SessionRecorder::set_washout_section).
  void set_washout_section(std::function<std::string()> f) { recorder_->set_washout_section(std::move(f)); }
  // The recorder's writer thread runs f(newest command, summary JSON) every `interval` s.
  void set_telemetry(std::function<void(const CommandRecord&, const std::string&)> f, double interval) {
    recorder_->set_telemetry(std::move(f), interval);
  }

 private:
  void event(const EventRecord& e) override { recorder_->push_event(e); }
  void loop();
  void ask_realtime();

  const Platform& platform_;
  ComputerSettings settings_;
  MotionCounters counters_;
  std::unique_ptr<UdpReceiver> receiver_;
  std::unique_ptr<UdpSender> sender_;
  std::unique_ptr<SessionRecorder> recorder_;
  std::unique_ptr<MotionCore> core_;
  std::unique_ptr<Datagram> datagram_;
  std::unique_ptr<InputRecord> input_;
  std::thread thread_;
  std::atomic<bool> stop_{false}, running_{false};
  std::atomic<int> state_{0};
  std::atomic<int> requests_{0};  // bits: 1 engage, 2 park, 4 reset
  std::atomic<double> host_age_{INFINITY};
  std::mutex done_mutex_;
  std::condition_variable done_;
  bool started_ = false;
};

}  // namespace hexapilot
