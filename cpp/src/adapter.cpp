#include "hexapilot/adapter.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "hexapilot/params.hpp"

namespace hexapilot {

void validate(const SimulatedAdapterSettings& s) {
  if (!(std::isfinite(s.delay) && s.delay >= 0.0))
    throw std::invalid_argument("actuator delay must be >= 0 s and finite, got " + std::to_string(s.delay));
  if (!(std::isfinite(s.bandwidth) && s.bandwidth >= 0.0))
    throw std::invalid_argument("actuator bandwidth must be >= 0 Hz and finite (0: none), got " +
                                std::to_string(s.bandwidth));
}

SimulatedAdapter::SimulatedAdapter(const SimulatedAdapterSettings& settings) : s_(settings) { validate(s_); }

void SimulatedAdapter::open(double dt, const Vec6& resting_angles) {
  if (!(std::isfinite(dt) && dt > 0.0)) throw std::invalid_argument("the tick dt must be > 0");
  gain_ = s_.bandwidth > 0.0 ? 1.0 - std::exp(-2.0 * kPi * s_.bandwidth * dt) : 1.0;
  line_.assign(static_cast<std::size_t>(std::lround(s_.delay / dt)), resting_angles);
  head_ = 0;
  angle_ = resting_angles;
  ticks_ = 0;
  stopped_ = false;
  error_ = "";
}

AdapterStatus SimulatedAdapter::command(const CrankCommand& c) {
  if (ticks_++ == s_.fail_after) {
    error_ = "simulated drive error (fail_after reached)";
    return AdapterStatus::error;
  }
  if (stopped_) return AdapterStatus::ok;  // brakes on: the cranks hold
  // The command leaving the delay line this tick is the one given delay_ticks() ago.
  Vec6 target = c.angle;
  if (!line_.empty()) {
    target = line_[head_];
    line_[head_] = c.angle;
    head_ = (head_ + 1) % line_.size();
  }
  angle_ += gain_ * (target - angle_);
  return AdapterStatus::ok;
}

AdapterStatus SimulatedAdapter::measure(CrankMeasurement& out) {
  out.angle = angle_;
  return AdapterStatus::ok;
}

}  // namespace hexapilot
