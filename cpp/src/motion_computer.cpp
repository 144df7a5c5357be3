#include "hexapilot/motion_computer.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace hexapilot {

namespace {

timespec to_timespec(int64_t ns) {
  timespec ts;
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  return ts;
}

// Touch this much stack before the loop so that no page fault comes in a tick.
constexpr std::size_t kPrefaultStack = 256 * 1024;

void prefault_stack() {
  unsigned char buf[kPrefaultStack];
  std::memset(buf, 0, sizeof buf);
  asm volatile("" : : "r"(buf) : "memory");  // keep the writes
}

SessionInfo session_info(const ComputerSettings& s) {
  SessionInfo info;
  info.format = host_format_name(s.motion.format);
  info.mode = s.motion.mode == HostMode::dof ? "dof" : "mda";
  info.upsampling = upsampling_name(s.motion.upsampling);
  info.listen = s.listen;
  info.send = s.send;
  info.platform = s.platform;
  info.rate_hz = s.motion.rate_hz;
  info.settings_json = s.settings_json;
  return info;
}

}  // namespace

MotionComputer::MotionComputer(const Platform& platform, TickPipeline* pipeline, HardwareAdapter* adapter,
                               const ComputerSettings& settings)
    : platform_(platform), settings_(settings) {
  if (settings_.priority < 1 || settings_.priority > 99)
    throw std::invalid_argument("priority must be in 1..99, got " + std::to_string(settings_.priority));
  if (!(std::isfinite(settings_.duration) && settings_.duration >= 0.0))
    throw std::invalid_argument("duration must be >= 0 s, got " + std::to_string(settings_.duration));
  validate(settings_.motion);
  receiver_ = std::make_unique<UdpReceiver>(UdpAddress::parse(settings_.listen));
  if (!settings_.send.empty()) sender_ = std::make_unique<UdpSender>(UdpAddress::parse(settings_.send));
  SessionInfo info = session_info(settings_);
  info.plant = adapter ? adapter->name() : "model";
  recorder_ = std::make_unique<SessionRecorder>(settings_.out, info, counters_);
  EventSink* sink = this;  // the private base, converted here where it is accessible
  core_ = std::make_unique<MotionCore>(platform_, pipeline, adapter, settings_.motion, counters_, sink);
  datagram_ = std::make_unique<Datagram>();
  input_ = std::make_unique<InputRecord>();
}

MotionComputer::~MotionComputer() { stop(); }

void MotionComputer::start() {
  if (started_) return;
  started_ = true;
  recorder_->start();
  running_.store(true);
  thread_ = std::thread([this] { loop(); });
}

void MotionComputer::request(HostCommand c) {
  const int bit = c == HostCommand::engage ? 1 : c == HostCommand::park ? 2 : c == HostCommand::reset ? 4 : 0;
  requests_.fetch_or(bit);
}

void MotionComputer::stop() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  running_.store(false);
  if (recorder_) recorder_->stop();
}

bool MotionComputer::wait(double timeout) {
  std::unique_lock<std::mutex> lock(done_mutex_);
  return done_.wait_for(lock, std::chrono::duration<double>(timeout), [this] { return !running_.load(); });
}

void MotionComputer::ask_realtime() {
  std::string refused;
  bool fifo = false, locked = false;
  if (settings_.realtime) {
    sched_param sp{};
    sp.sched_priority = settings_.priority;
    const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    fifo = e == 0;
    if (!fifo) refused += std::string("SCHED_FIFO refused (") + std::strerror(e) + ")";
    locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
    if (!locked)
      refused += std::string(refused.empty() ? "" : "; ") + "mlockall refused (" + std::strerror(errno) + ")";
    if (!refused.empty())
      std::fprintf(stderr, "hexapilot: %s: the loop runs without them (deadlines may be missed under load)\n",
                   refused.c_str());
  } else {
    refused = "not asked for (realtime off)";
  }
  prefault_stack();
  recorder_->set_realtime(fifo, locked, refused);
  EventRecord e;
  e.kind = EventKind::realtime;
  e.code = static_cast<uint8_t>((fifo ? 1 : 0) | (locked ? 2 : 0));
  recorder_->push_event(e);
}

void MotionComputer::loop() {
  ask_realtime();
  const int64_t period = std::llround(1e9 / settings_.motion.rate_hz);
  const long duration_ticks =
      settings_.duration > 0.0 ? std::lround(settings_.duration * settings_.motion.rate_hz) : -1;
  const int max_reads = settings_.motion.max_reads_per_tick;
  Datagram& dg = *datagram_;
  InputRecord& ir = *input_;
  CommandRecord cmd;
  uint8_t packet[kCommandPacketSize];
  const int64_t start = monotonic_ns() + period;
  int64_t next = start;
  bool missed = false;
  uint32_t seq = 0;
  while (!stop_.load(std::memory_order_relaxed)) {
    const timespec ts = to_timespec(next);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {}
    const int64_t wake = monotonic_ns();

    // The host: everything queued, up to max_reads datagrams, each recorded as received.
    int reads = 0;
    int64_t newest_arrival = 0;
    while (reads < max_reads && receiver_->receive(dg) == UdpStatus::ok) {
      ++reads;
      const PacketReason r = core_->receive(dg.data, dg.size);
      if (r == PacketReason::ok && dg.arrival_ns) newest_arrival = dg.arrival_ns;
      ir.tick = seq;
      ir.reason = static_cast<uint8_t>(r);
      ir.format = static_cast<uint8_t>(settings_.motion.format);
      ir.size = static_cast<uint16_t>(std::min<std::size_t>(dg.size, 65535));
      ir.arrival_ns = dg.arrival_ns;
      std::memcpy(ir.data, dg.data, std::min(dg.size, InputRecord::kKept));
      if (dg.size < InputRecord::kKept) std::memset(ir.data + dg.size, 0, InputRecord::kKept - dg.size);
      recorder_->push_input(ir);
    }
    counters_.kernel_dropped.store(receiver_->kernel_dropped(), std::memory_order_relaxed);
    // The operator's requests, recorded so that a replay applies them at the same tick.
    const int req = requests_.exchange(0);
    for (HostCommand c : {HostCommand::engage, HostCommand::park, HostCommand::reset}) {
      const int bit = c == HostCommand::engage ? 1 : c == HostCommand::park ? 2 : 4;
      if (!(req & bit)) continue;
      core_->request(c);
      EventRecord e;
      e.tick = seq;
      e.kind = EventKind::request;
      e.code = static_cast<uint8_t>(c);
      recorder_->push_event(e);
    }
    const bool new_sample = core_->new_sample();

    // The tick, and the command out.
    core_->tick(missed, cmd);
    encode_command(cmd, packet);
    if (sender_ && !sender_->send(packet, sizeof packet)) MotionCounters::bump(counters_.sends_failed);
    const int64_t sent = realtime_ns();
    const int64_t end = monotonic_ns();
    state_.store(static_cast<int>(cmd.state), std::memory_order_relaxed);
    host_age_.store(core_->host_age(), std::memory_order_relaxed);

    TickRecord tr;
    tr.seq = seq;
    tr.reads = static_cast<uint16_t>(reads);
    tr.state = static_cast<uint8_t>(cmd.state);
    tr.wake_late_ns = static_cast<int32_t>(std::min<int64_t>(wake - next, INT32_MAX));
    tr.compute_ns = static_cast<int32_t>(std::min<int64_t>(end - wake, INT32_MAX));
    tr.latency_ns =
        new_sample && core_->used_host() && newest_arrival
            ? static_cast<int32_t>(std::min<int64_t>(std::max<int64_t>(sent - newest_arrival, 0), INT32_MAX))
            : -1;
    // The deadline of this tick's end is next + period; after it, skip to the first one ahead.
    missed = end > next + period;
    if (missed) {
      MotionCounters::bump(counters_.deadline_misses);
      const int64_t behind = (end - next) / period;  // >= 1
      tr.missed = 1;
      tr.skipped = static_cast<uint32_t>(behind - 1);
      next += (behind + 1) * period;
    } else {
      next += period;
    }
    recorder_->push_tick(tr);
    recorder_->push_command(cmd);
    ++seq;
    if (duration_ticks > 0 && seq >= duration_ticks) break;
  }
  {
    std::lock_guard<std::mutex> lock(done_mutex_);
    running_.store(false);
  }
  done_.notify_all();
}

}  // namespace hexapilot
