#include "hexapilot/recorder.hpp"

#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "hexapilot/envelope.hpp"
#include "hexapilot/motion_core.hpp"
#include "hexapilot/sequencer.hpp"

namespace hexapilot {

namespace {

// Files' names inside a session folder (python/hexapilot/online/session.py reads the same).
constexpr const char* kCommandsFile = "commands.bin";
constexpr const char* kInputsFile = "inputs.bin";
constexpr const char* kTicksFile = "ticks.bin";
constexpr const char* kEventsFile = "events.jsonl";
constexpr const char* kSummaryFile = "session.json";
constexpr double kFlushInterval = 0.25;   // [s] write() what was drained at least this often
constexpr double kSummaryInterval = 1.0;  // [s] rewrite session.json
constexpr double kPollInterval = 0.02;    // [s] the writer's sleep between drains

std::string number(double x) {
  if (!std::isfinite(x)) return std::isnan(x) ? "null" : (x > 0 ? "\"inf\"" : "\"-inf\"");
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.9g", x);
  return buf;
}

std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
    } else {
      out += c;
    }
  }
  return out + "\"";
}

std::FILE* open_file(const std::string& folder, const char* name, const char* mode) {
  const std::string path = folder + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), mode);
  if (!f) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
  return f;
}

// The little-endian bytes of a record (the session's file format), written field by field.
template <class T>
void put(std::string& out, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out.append(reinterpret_cast<const char*>(b), sizeof(T));  // x86-64 and aarch64 are little-endian
}

double seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

static_assert(sizeof(TickRecord) == 24, "ticks.bin's record is 24 bytes");

int Histogram::bin(int64_t ns) {
  if (ns < 0) ns = 0;
  if (ns < 100000) return static_cast<int>(ns / 100);                              // 100 ns to 100 us
  if (ns < 10000000) return 1000 + static_cast<int>((ns - 100000) / 10000);        // 10 us to 10 ms
  if (ns < 1000000000) return 1990 + static_cast<int>((ns - 10000000) / 1000000);  // 1 ms to 1 s
  return kBins - 1;
}

int64_t Histogram::upper_edge(int b) {
  if (b < 1000) return int64_t(b + 1) * 100;
  if (b < 1990) return 100000 + int64_t(b - 1000 + 1) * 10000;
  if (b < 2980) return 10000000 + int64_t(b - 1990 + 1) * 1000000;
  return INT64_MAX;
}

void Histogram::add(int64_t ns) {
  ++bins_[bin(ns)];
  ++count_;
  if (ns > max_) max_ = ns;
}

double Histogram::percentile_us(double p) const {
  if (count_ == 0) return NAN;
  const double want = std::ceil(p / 100.0 * static_cast<double>(count_));
  uint64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += bins_[b];
    if (static_cast<double>(seen) >= want && seen > 0) return std::fmin(upper_edge(b), max_) * 1e-3;
  }
  return max_ * 1e-3;
}

SessionRecorder::SessionRecorder(const std::string& folder, const SessionInfo& info,
                                 const MotionCounters& counters, std::size_t ring_ticks,
                                 std::size_t ring_inputs)
    : folder_(folder),
      info_(info),
      counters_(counters),
      commands_(ring_ticks),
      ticks_(ring_ticks),
      inputs_(ring_inputs),
      events_(1024) {
  if (!folder_.empty()) {
    f_commands_ = open_file(folder_, kCommandsFile, "wb");
    f_ticks_ = open_file(folder_, kTicksFile, "wb");
    f_inputs_ = open_file(folder_, kInputsFile, "wb");
    f_events_ = open_file(folder_, kEventsFile, "w");
  }
  states_.reserve(64);
}

SessionRecorder::~SessionRecorder() {
  stop();
  for (std::FILE* f : {f_commands_, f_ticks_, f_inputs_, f_events_})
    if (f) std::fclose(f);
}

void SessionRecorder::set_washout_section(std::function<std::string()> f) {
  std::lock_guard<std::mutex> lock(mutex_);
  washout_section_ = std::move(f);
}

void SessionRecorder::set_telemetry(std::function<void(const CommandRecord&, const std::string&)> f,
                                    double interval) {
  std::lock_guard<std::mutex> lock(mutex_);
  telemetry_ = std::move(f);
  telemetry_interval_ = interval;
}

void SessionRecorder::set_realtime(bool sched_fifo, bool mlockall, const std::string& message) {
  std::lock_guard<std::mutex> lock(mutex_);
  info_.sched_fifo = sched_fifo;
  info_.mlockall = mlockall;
  info_.realtime_message = message;
}

void SessionRecorder::start() {
  if (started_) return;
  started_ = true;
  thread_ = std::thread([this] { run(); });
}

void SessionRecorder::stop() {
  if (stopped_) return;
  stopped_ = true;
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
  drain(true);
  complete_.store(true);
  write_summary(true);
}

void SessionRecorder::run() {
  double last_flush = seconds(), last_summary = last_flush, last_telemetry = 0.0;
  while (!stop_.load()) {
    std::this_thread::sleep_for(std::chrono::duration<double>(kPollInterval));
    drain(false);
    const double now = seconds();
    if (now - last_flush >= kFlushInterval) {
      for (std::FILE* f : {f_commands_, f_ticks_, f_inputs_, f_events_})
        if (f) std::fflush(f);
      last_flush = now;
    }
    if (now - last_summary >= kSummaryInterval) {
      write_summary(false);
      last_summary = now;
    }
    std::function<void(const CommandRecord&, const std::string&)> telemetry;
    CommandRecord latest;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (telemetry_ && now - last_telemetry >= telemetry_interval_) {
        telemetry = telemetry_;
        latest = latest_;
        last_telemetry = now;
      }
    }
    if (telemetry) telemetry(latest, summary_json());
  }
}

void SessionRecorder::drain(bool final) {
  std::lock_guard<std::mutex> lock(mutex_);
  uint8_t bytes[kCommandPacketSize];
  CommandRecord c;
  while (commands_.pop(c)) {
    latest_ = c;
    has_latest_ = true;
    if (f_commands_) {
      encode_command(c, bytes);
      std::fwrite(bytes, 1, sizeof bytes, f_commands_);
    }
  }
  TickRecord t;
  std::string buf;
  while (ticks_.pop(t)) {
    ++ticks_seen_;
    tick_.add(t.compute_ns);
    wake_.add(t.wake_late_ns);
    if (t.latency_ns >= 0) latency_.add(t.latency_ns);
    if (t.missed) {
      ++misses_seen_;
      max_streak_ = std::max(max_streak_, ++streak_);
    } else {
      streak_ = 0;
    }
    if (f_ticks_) {
      buf.clear();
      put(buf, t.seq);
      put(buf, t.reads);
      put(buf, t.missed);
      put(buf, t.state);
      put(buf, t.wake_late_ns);
      put(buf, t.compute_ns);
      put(buf, t.latency_ns);
      put(buf, t.skipped);
      std::fwrite(buf.data(), 1, buf.size(), f_ticks_);
    }
  }
  InputRecord r;
  while (inputs_.pop(r)) {
    if (!f_inputs_) continue;
    buf.clear();
    put(buf, r.tick);
    put(buf, r.reason);
    put(buf, r.format);
    put(buf, r.size);
    put(buf, r.arrival_ns);
    buf.append(reinterpret_cast<const char*>(r.data), InputRecord::kKept);
    std::fwrite(buf.data(), 1, buf.size(), f_inputs_);
  }
  EventRecord e;
  while (events_.pop(e)) {
    const double time = e.tick / info_.rate_hz;
    std::string line = "{\"tick\": " + std::to_string(e.tick) + ", \"time\": " + number(time);
    switch (e.kind) {
      case EventKind::state:
        states_.push_back({time, static_cast<MotionState>(e.code), e.code2});
        line += ", \"event\": \"state\", \"state\": " +
                quoted(motion_state_name(static_cast<MotionState>(e.code)));
        if (e.code2) line += ", \"fault\": " + quoted(fault_cause_name(static_cast<FaultCause>(e.code2)));
        break;
      case EventKind::fault:
        faults_.push_back(e);
        line +=
            ", \"event\": \"fault\", \"cause\": " + quoted(fault_cause_name(static_cast<FaultCause>(e.code)));
        if (e.code == static_cast<uint8_t>(FaultCause::envelope))
          line += ", \"limit\": " + quoted(envelope_limit_name(static_cast<EnvelopeLimit>(e.code2))) +
                  ", \"leg\": " + number(e.value[0] + 1) + ", \"margin\": " + number(e.value[1]);
        break;
      case EventKind::limit_begin:
        line += ", \"event\": \"limit_begin\", \"limit\": " +
                quoted(envelope_limit_name(static_cast<EnvelopeLimit>(e.code))) +
                ", \"leg\": " + std::to_string(e.code2 + 1) + ", \"margin\": " + number(e.value[1]) +
                ", \"scale\": " + number(e.value[0]);
        break;
      case EventKind::limit_end:
        line += ", \"event\": \"limit_end\", \"ticks\": " + number(e.value[0]);
        break;
      case EventKind::host_lost:
        line += ", \"event\": \"host_lost\", \"age_s\": " + number(e.value[0]);
        break;
      case EventKind::host_back:
        line += ", \"event\": \"host_back\"";
        break;
      case EventKind::realtime:
        line += std::string(", \"event\": \"realtime\", \"sched_fifo\": ") +
                ((e.code & 1) ? "true" : "false") + ", \"mlockall\": " + ((e.code & 2) ? "true" : "false");
        break;
      case EventKind::adapter:
        line += ", \"event\": \"adapter_error\"";
        break;
      case EventKind::washout:
        line += std::string(", \"event\": \"washout_failure\", \"reason\": ") +
                quoted(cue_status_name(static_cast<CueStatus>(e.code))) +
                ", \"failures\": " + number(e.value[0]);
        break;
      case EventKind::request: {
        const char* names[] = {"none", "engage", "park", "reset"};
        line += std::string(", \"event\": \"request\", \"command\": \"") + names[e.code & 3] + "\"";
        break;
      }
    }
    line += "}\n";
    if (f_events_) std::fputs(line.c_str(), f_events_);
  }
  if (final)
    for (std::FILE* f : {f_commands_, f_ticks_, f_inputs_, f_events_})
      if (f) std::fflush(f);
}

uint64_t SessionRecorder::dropped_records() const {
  return commands_.dropped() + ticks_.dropped() + inputs_.dropped() + events_.dropped();
}

CommandRecord SessionRecorder::latest_command() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

bool SessionRecorder::has_command() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return has_latest_;
}

std::string SessionRecorder::summary_json() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return summary_locked(complete_.load());
}

std::string SessionRecorder::summary_locked(bool complete) const {
  auto stats = [](const Histogram& h) {
    return "{\"p50\": " + number(h.percentile_us(50)) + ", \"p99\": " + number(h.percentile_us(99)) +
           ", \"max\": " + number(h.count() ? h.max() * 1e-3 : NAN) +
           ", \"count\": " + std::to_string(h.count()) + "}";
  };
  auto count = [](const std::atomic<uint64_t>& a) {
    return std::to_string(a.load(std::memory_order_relaxed));
  };
  std::string s = "{\n";
  s += "  \"complete\": " + std::string(complete ? "true" : "false") + ",\n";
  s += "  \"format\": " + quoted(info_.format) + ", \"mode\": " + quoted(info_.mode) +
       ", \"plant\": " + quoted(info_.plant) + ", \"upsampling\": " + quoted(info_.upsampling) + ",\n";
  s += "  \"listen\": " + quoted(info_.listen) + ", \"send\": " + quoted(info_.send) +
       ", \"platform\": " + quoted(info_.platform) + ", \"rate_hz\": " + number(info_.rate_hz) + ",\n";
  s += "  \"realtime\": {\"sched_fifo\": " + std::string(info_.sched_fifo ? "true" : "false") +
       ", \"mlockall\": " + (info_.mlockall ? "true" : "false") +
       ", \"message\": " + quoted(info_.realtime_message) + "},\n";
  s += "  \"ticks\": " + std::to_string(ticks_seen_) +
       ", \"deadline_misses\": " + std::to_string(misses_seen_) +
       ", \"max_miss_streak\": " + std::to_string(max_streak_) + ",\n";
  s += "  \"tick_us\": " + stats(tick_) + ",\n";
  s += "  \"wake_late_us\": " + stats(wake_) + ",\n";
  s += "  \"latency_us\": " + stats(latency_) + ",\n";
  s += "  \"packets\": {\"received\": " + count(counters_.received) +
       ", \"accepted\": " + count(counters_.accepted) + ", \"used\": " + count(counters_.used) +
       ", \"kernel_dropped\": " + count(counters_.kernel_dropped) + ", \"rejected\": {";
  for (int r = 1; r < kPacketReasons; ++r)
    s += std::string(r > 1 ? ", " : "") + quoted(packet_reason_name(static_cast<PacketReason>(r))) + ": " +
         count(counters_.rejected[r]);
  s += "}},\n";
  s += "  \"envelope\": {\"limited_ticks\": " + count(counters_.limited_ticks) +
       ", \"saturated_ticks\": " + count(counters_.saturated_ticks) + ", \"limited_by\": {";
  for (int l = 1; l < kEnvelopeLimits; ++l)
    s += std::string(l > 1 ? ", " : "") + quoted(envelope_limit_name(static_cast<EnvelopeLimit>(l))) + ": " +
         count(counters_.limited_by[l]);
  s += "}},\n";
  s += "  \"washout\": {\"failures\": " + count(counters_.washout_failures) + ", \"failed_by\": {";
  for (int c = 2; c < kCueStatuses; ++c)
    s += std::string(c > 2 ? ", " : "") + quoted(cue_status_name(static_cast<CueStatus>(c))) + ": " +
         count(counters_.washout_failed_by[c]);
  s += "}";
  if (washout_section_) s += ", \"solver\": " + washout_section_();
  s += "},\n";
  s += "  \"states\": [";
  for (std::size_t i = 0; i < states_.size(); ++i) {
    s += std::string(i ? ", " : "") + "{\"time\": " + number(states_[i].time) +
         ", \"state\": " + quoted(motion_state_name(states_[i].state));
    if (states_[i].fault)
      s += ", \"fault\": " + quoted(fault_cause_name(static_cast<FaultCause>(states_[i].fault)));
    s += "}";
  }
  s += "],\n  \"faults\": [";
  for (std::size_t i = 0; i < faults_.size(); ++i)
    s += std::string(i ? ", " : "") + "{\"time\": " + number(faults_[i].tick / info_.rate_hz) +
         ", \"cause\": " + quoted(fault_cause_name(static_cast<FaultCause>(faults_[i].code))) + "}";
  s += "],\n";
  s += "  \"commands_sent\": " + count(counters_.ticks) +
       ", \"sends_failed\": " + count(counters_.sends_failed) + ",\n";
  s += "  \"recorder\": {\"dropped\": " + std::to_string(dropped_records()) + "},\n";
  s += "  \"settings\": " + (info_.settings_json.empty() ? std::string("{}") : info_.settings_json) + "\n}\n";
  return s;
}

void SessionRecorder::write_summary(bool complete) {
  std::string text;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    text = summary_locked(complete);
  }
  if (folder_.empty()) return;
  const std::string tmp = folder_ + "/." + kSummaryFile + ".tmp", path = folder_ + "/" + kSummaryFile;
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) return;  // a full disk must not stop the computer; the streams say what they hold
  std::fputs(text.c_str(), f);
  std::fclose(f);
  std::rename(tmp.c_str(), path.c_str());
}

}  // namespace hexapilot
