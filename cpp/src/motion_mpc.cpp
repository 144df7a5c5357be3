#include "hexapilot/motion_mpc.hpp"

#include <pthread.h>
#include <sched.h>

#include <cerrno>
#include <cmath>
#include <cstdio>

namespace hexapilot {

namespace {

int bin_of(double seconds) {
  const double b = seconds * 1e5;  // 10 us bins
  if (!(b >= 0.0)) return 0;
  return b >= MpcSolveStats::kBins ? MpcSolveStats::kBins : static_cast<int>(b);
}

void bump(std::atomic<uint64_t>& c, uint64_t by = 1) {
  c.store(c.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
}

void raise_max(std::atomic<int64_t>& m, int64_t v) {
  if (v > m.load(std::memory_order_relaxed)) m.store(v, std::memory_order_relaxed);
}

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

void MpcSolveStats::add(double wall_s, double cpu_s, int iterations_, bool failed) {
  bump(solves);
  if (failed) bump(failures);
  bump(iterations, static_cast<uint64_t>(iterations_));
  bump(bins[bin_of(wall_s)]);
  bump(cpu_bins[bin_of(cpu_s)]);
  raise_max(max_ns, static_cast<int64_t>(wall_s * 1e9));
  raise_max(max_cpu_ns, static_cast<int64_t>(cpu_s * 1e9));
}

// A bin's upper edge (at most one bin, 10 us, above the true value), the maximum when lower.
double MpcSolveStats::percentile_us(double p, bool cpu) const {
  const std::atomic<uint64_t>* b = cpu ? cpu_bins : bins;
  uint64_t n = 0;
  for (int i = 0; i <= kBins; ++i) n += b[i].load(std::memory_order_relaxed);
  const double max_us =
      1e-3 * static_cast<double>((cpu ? max_cpu_ns : max_ns).load(std::memory_order_relaxed));
  if (n == 0) return NAN;
  const double want = p / 100.0 * static_cast<double>(n);
  uint64_t seen = 0;
  for (int i = 0; i <= kBins; ++i) {
    seen += b[i].load(std::memory_order_relaxed);
    if (static_cast<double>(seen) >= want && seen > 0)
      return i == kBins ? max_us : std::fmin(10.0 * (i + 1), max_us);
  }
  return max_us;
}

ThreadedMpcWashout::ThreadedMpcWashout(const Platform& platform, const MpcParams& params, double dt,
                                       const Vec3& head, bool threaded, int priority)
    : platform_(platform),
      params_(params),
      dt_(dt),
      head_(head),
      threaded_(threaded),
      priority_(priority),
      tick_(platform, params, dt, head),
      solver_(platform, params, dt, head),
      per_solve_(tick_.samples_per_solve()) {
  tick_.set_external_plans(true);
  sem_init(&wake_, 0, 0);
  if (threaded_) thread_ = std::thread([this] { run(); });
}

ThreadedMpcWashout::~ThreadedMpcWashout() {
  if (thread_.joinable()) {
    stop_.store(true);
    sem_post(&wake_);
    thread_.join();
  }
  sem_destroy(&wake_);
}

std::unique_ptr<Washout> ThreadedMpcWashout::clone() const {
  return std::make_unique<ThreadedMpcWashout>(platform_, params_, dt_, head_, false, 0);
}

StageStatus ThreadedMpcWashout::reset(const AircraftSample& first) {
  const StageStatus st = tick_.reset(first);
  if (st != StageStatus::ok) return st;
  ++generation_;
  trim_ = first;          // the solver resets to it with the next request
  MpcWashout::Plan hold;  // the first period holds the trim while the first solve runs
  tick_.give_plan(hold);
  awaiting_ = false;
  return st;
}

StageStatus ThreadedMpcWashout::step(const AircraftSample& next, Desired& out) {
  const bool solve_sample = tick_.emitted() % per_solve_ == 0;
  if (solve_sample && awaiting_) {
    awaiting_ = false;
    if (result_seq_.load(std::memory_order_acquire) == seq_) {
      tick_.give_plan(result_.plan);
    } else {
      bump(stats_.late);  // no plan: the tick's MPC applies its safe command and says late
    }
  }
  const StageStatus st = tick_.step(next, out);
  if (st == StageStatus::ok && solve_sample) {
    Request r;
    r.seq = ++seq_;
    r.generation = generation_;
    r.trim = trim_;
    tick_.predicted_start(per_solve_ - 1, next.force, next.rate, r.start);
    post(r);
    awaiting_ = true;
  }
  return st;
}

void ThreadedMpcWashout::post(const Request& r) {
  if (!threaded_) {  // at once, in this thread
    solve(r, result_);
    result_seq_.store(r.seq, std::memory_order_release);
    return;
  }
  const uint64_t v = request_version_.load(std::memory_order_relaxed);
  request_version_.store(v + 1, std::memory_order_relaxed);  // odd: being written
  std::atomic_thread_fence(std::memory_order_release);
  request_ = r;
  request_version_.store(v + 2, std::memory_order_release);
  sem_post(&wake_);
}

void ThreadedMpcWashout::solve(const Request& r, Result& out) {
  if (r.generation != solver_generation_) {  // cueing restarted in trim: so does the solver
    solver_.reset(r.trim);
    solver_generation_ = r.generation;
  }
  out.seq = r.seq;
  solver_.solve_from(r.start, out.plan);
  stats_.add(out.plan.solve_time, out.plan.solve_cpu_time, out.plan.iterations,
             out.plan.status != MpcStatus::ok);
}

void ThreadedMpcWashout::run() {
  if (priority_ > 0) {
    sched_param sp{};
    sp.sched_priority = priority_;
    realtime_.store(pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) == 0);
  }
  Request r;
  Result res;
  while (!stop_.load()) {
    while (sem_wait(&wake_) != 0 && errno == EINTR) {}
    if (stop_.load()) break;
    // The newest request (a sequence lock: copy, then check that no write began meanwhile).
    for (;;) {
      const uint64_t v0 = request_version_.load(std::memory_order_acquire);
      if (v0 & 1) continue;
      r = request_;
      std::atomic_thread_fence(std::memory_order_acquire);
      if (request_version_.load(std::memory_order_relaxed) == v0) break;
    }
    if (r.seq == done_seq_) continue;  // already solved (a wake-up for a superseded request)
    done_seq_ = r.seq;
    solve(r, res);
    result_ = res;
    result_seq_.store(res.seq, std::memory_order_release);
  }
}

std::string ThreadedMpcWashout::stats_json() const {
  auto count = [](const std::atomic<uint64_t>& a) {
    return std::to_string(a.load(std::memory_order_relaxed));
  };
  auto pct = [&](bool cpu) {
    const double mx = 1e-3 * static_cast<double>((cpu ? stats_.max_cpu_ns : stats_.max_ns).load());
    return "{\"p50\": " + number(stats_.percentile_us(50, cpu)) +
           ", \"p99\": " + number(stats_.percentile_us(99, cpu)) + ", \"max\": " + number(mx) + "}";
  };
  return std::string("{\"kind\": \"mpc\", \"threaded\": ") + (threaded_ ? "true" : "false") +
         ", \"solver_realtime\": " + (realtime_.load() ? "true" : "false") +
         ", \"control_period_s\": " + number(params_.control_period) +
         ", \"solves\": " + count(stats_.solves) + ", \"late\": " + count(stats_.late) +
         ", \"failures\": " + count(stats_.failures) + ", \"iterations\": " + count(stats_.iterations) +
         ", \"solve_us\": " + pct(false) + ", \"solve_cpu_us\": " + pct(true) + "}";
}

}  // namespace hexapilot
