#include "hexapilot/motion_core.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "hexapilot/dynamics.hpp"
#include "hexapilot/preset.hpp"

namespace hexapilot {

namespace {

// Forward kinematics of the measured cranks: warm-started at the last pose, few iterations
// (it moves by a tick's travel), a tolerance far below any drive's resolution.
constexpr int kFkIterations = 8;
constexpr double kFkTolerance = 1e-10;  // [m]

}  // namespace

const char* cue_status_name(CueStatus s) {
  switch (s) {
    case CueStatus::ok:
      return "ok";
    case CueStatus::refused:
      return "refused";
    case CueStatus::failed:
      return "failed";
    case CueStatus::infeasible:
      return "infeasible";
    case CueStatus::nonfinite:
      return "nonfinite";
    case CueStatus::late:
      return "late";
    case CueStatus::count_:
      break;
  }
  return "unknown";
}

const char* host_format_name(HostFormat f) { return f == HostFormat::fgnetfdm ? "fgnetfdm" : "hexapilot"; }
const char* upsampling_name(Upsampling u) { return u == Upsampling::hold ? "hold" : "linear"; }

void Upsampler::reset(const Vec6& value) {
  value_ = from_ = to_ = value;
  accepted_tick_ = previous_tick_ = -1;
  period_ = 1;
}

void Upsampler::accept(const Vec6& sample, long tick) {
  if (accepted_tick_ >= 0)
    period_ = static_cast<int>(std::min<long>(max_period_, std::max<long>(1, tick - accepted_tick_)));
  previous_tick_ = accepted_tick_;
  accepted_tick_ = tick;
  from_ = value_;
  to_ = sample;
  if (kind_ == Upsampling::hold || previous_tick_ < 0)
    from_ = sample;  // the first sample: no ramp from nothing
}

const Vec6& Upsampler::value(long tick) {
  if (accepted_tick_ < 0) return value_;
  if (kind_ == Upsampling::hold) {
    value_ = to_;
  } else {
    const double s = std::fmin(1.0, static_cast<double>(tick - accepted_tick_ + 1) / period_);
    value_ = from_ + s * (to_ - from_);
  }
  return value_;
}

DofFilter::DofFilter(double frequency, double dt)
    : w_(frequency), dt_(dt), decay_(std::exp(-frequency * dt)) {}

void DofFilter::reset(const Vec6& pose) {
  x_ = pose;
  v_.setZero();
}

void DofFilter::step(const Vec6& target, Desired& out) {
  const Vec6 e0 = x_ - target;
  const Vec6 B = v_ + w_ * e0;
  x_ = target + (e0 + B * dt_) * decay_;
  v_ = (v_ - w_ * dt_ * B) * decay_;
  out.u = x_;
  out.u_dot = v_;
  out.u_ddot = -w_ * w_ * (x_ - target) - 2.0 * w_ * v_;
}

void validate(const MotionSettings& s) {
  if (!(std::isfinite(s.rate_hz) && s.rate_hz >= 50.0 && s.rate_hz <= 20000.0))
    throw std::invalid_argument("rate must be in 50..20000 Hz, got " + std::to_string(s.rate_hz));
  if (!(std::isfinite(s.dof_frequency) && s.dof_frequency > 0.0))
    throw std::invalid_argument("dof_frequency must be > 0 rad/s, got " + std::to_string(s.dof_frequency));
  if (s.format == HostFormat::fgnetfdm && s.mode != HostMode::mda)
    throw std::invalid_argument("FlightGear's packet carries the aircraft's motion: mode must be mda");
  if (s.mode == HostMode::none) throw std::invalid_argument("mode must be mda or dof");
  if (!(s.packet_rate > 0.0 && s.packet_burst >= 1.0))
    throw std::invalid_argument("packet_rate must be > 0 and packet_burst >= 1");
  if (s.max_reads_per_tick < 1) throw std::invalid_argument("max_reads_per_tick must be >= 1");
  validate(s.sequencer);
  validate(s.envelope);
}

MotionCore::MotionCore(const Platform& platform, TickPipeline* pipeline, HardwareAdapter* adapter,
                       const MotionSettings& settings, MotionCounters& counters, EventSink* events)
    : platform_(platform),
      pipeline_(pipeline),
      adapter_(adapter),
      s_(settings),
      counters_(counters),
      events_(events),
      dt_(1.0 / settings.rate_hz),
      park_(platform.park_pose()),
      neutral_(platform.params().home_pose),
      sequencer_((validate(settings), settings.sequencer), 1.0 / settings.rate_hz, platform.park_pose(),
                 platform.params().home_pose),
      envelope_(platform, settings.envelope, 1.0 / settings.rate_hz, platform.park_pose()),
      upsampler_(settings.upsampling),
      dof_(settings.dof_frequency, 1.0 / settings.rate_hz),
      limiter_(settings.packet_rate, settings.packet_burst, 1.0 / settings.rate_hz) {
  if (!pipeline_ && (s_.mode == HostMode::mda || !adapter_))
    throw std::invalid_argument(
        "the motion computer needs a cueing pipeline for MDA mode and for the simulated mechanism; "
        "without one only DOF mode with a hardware adapter runs");
  watchdog_ticks_ = std::max(1L, std::lround(s_.sequencer.watchdog_time * s_.rate_hz));
  last_ref_ = Desired{park_, Vec6::Zero(), Vec6::Zero()};
  state_.u = park_;
  last_pose_ = park_;
  Configuration c;
  inverse_kinematics(platform_, park_, c);
  state_.beta = coordinates(c).segment<6>(6);
  if (adapter_) adapter_->open(dt_, state_.beta);
  if (pipeline_) {
    pipeline_->reset_cueing();
    if (!adapter_) pipeline_->reset_plant(park_, Vec6::Zero());
  }
  dof_.reset(neutral_);
  Vec6 neutral_input = Vec6::Zero();  // MDA: f = g e_z, omega = 0; DOF: no offset
  if (s_.mode == HostMode::mda) neutral_input[2] = platform_.params().gravity;
  upsampler_.reset(neutral_input);
  emit(EventKind::state, static_cast<uint8_t>(MotionState::settled));
}

void MotionCore::emit(EventKind kind, uint8_t code, uint8_t code2, double a, double b, double c) {
  if (!events_) return;
  EventRecord e;
  e.tick = static_cast<uint32_t>(tick_);
  e.kind = kind;
  e.code = code;
  e.code2 = code2;
  e.value[0] = a;
  e.value[1] = b;
  e.value[2] = c;
  events_->event(e);
}

void MotionCore::request(HostCommand c) {
  if (c == HostCommand::engage) want_engage_ = true;
  if (c == HostCommand::park) want_park_ = true;
  if (c == HostCommand::reset) want_reset_ = true;
}

PacketReason MotionCore::receive(const uint8_t* data, std::size_t size) {
  MotionCounters::bump(counters_.received);
  PacketReason r = PacketReason::ok;
  HostSample sample;
  if (!limiter_.take()) {
    r = PacketReason::flood;
  } else if (s_.format == HostFormat::fgnetfdm) {
    r = parse_fgnetfdm(data, size, s_.packet_limits, sample);
    if (r == PacketReason::ok && have_fg_ && std::memcmp(data, last_fg_.data(), kFgNetFdmSize) == 0)
      r = PacketReason::duplicate;
    if (r == PacketReason::ok) {
      std::memcpy(last_fg_.data(), data, kFgNetFdmSize);
      have_fg_ = true;
    }
  } else {
    r = parse_host_packet(data, size, s_.packet_limits, sample);
    if (r == PacketReason::ok && sample.mode != HostMode::none && sample.mode != s_.mode)
      r = PacketReason::mode;
    if (r == PacketReason::ok) r = sequence_.check(sample.seq);
    if (r == PacketReason::ok) sequence_.accept(sample.seq);
  }
  if (r != PacketReason::ok) {
    MotionCounters::bump(counters_.rejected[static_cast<int>(r)]);
    if (r != PacketReason::flood && r != PacketReason::duplicate) valid_run_ = 0;
    return r;
  }
  MotionCounters::bump(counters_.accepted);
  request(sample.command);
  if (sample.mode != HostMode::none) {
    newest_ = sample;
    new_sample_ = true;
    ++accepted_;
    ++valid_run_;
  }
  return r;
}

void MotionCore::reference(const SequencerOutput& so, Desired& ref, CommandRecord& out) {
  const double g = platform_.params().gravity;
  used_host_ = false;
  switch (so.source) {
    case ReferenceSource::hold:
      ref = Desired{park_, Vec6::Zero(), Vec6::Zero()};
      break;
    case ReferenceSource::stopped:
      ref = Desired{last_ref_.u, Vec6::Zero(), Vec6::Zero()};
      break;
    case ReferenceSource::profile:
      sequencer_.profile_reference(ref);
      break;
    case ReferenceSource::cueing: {
      used_host_ = true;
      const Vec6& x = host_;
      if (s_.mode == HostMode::mda) {
        // The fade blends the host's cue with the neutral one: f = g e_z + fade (f_host - g e_z).
        const Vec3 gz(0.0, 0.0, g);
        for (int i = 0; i < 3; ++i) {
          out.cue_force[i] = gz[i] + so.fade * (x[i] - gz[i]);
          out.cue_rate[i] = so.fade * x[3 + i];
        }
        const CueStatus cs = pipeline_->cue(out.cue_force, out.cue_rate, ref);
        if (cs == CueStatus::refused) ref = last_ref_;
        if (cs != CueStatus::ok && cs != CueStatus::refused) washout_failed(cs, ref);
      } else {
        dof_.step(neutral_ + so.fade * x, ref);
      }
      break;
    }
  }
}

// A washout failure: this tick continues the last good reference (its acceleration held over the
// tick, as the washout's own samples are held), and the sequencer takes over at the next tick with
// a profile from there to neutral within its bounds (engaged: then engaged again, the washout reset
// in trim and the cues faded in; parking: straight on to the park pose). Counted and recorded.
void MotionCore::washout_failed(CueStatus why, Desired& ref) {
  const Desired& l = last_ref_;
  ref.u = l.u + l.u_dot * dt_ + 0.5 * l.u_ddot * dt_ * dt_;
  ref.u_dot = l.u_dot + l.u_ddot * dt_;
  ref.u_ddot = l.u_ddot;
  cueing_failed_ = true;
  MotionCounters::bump(counters_.washout_failures);
  MotionCounters::bump(counters_.washout_failed_by[static_cast<int>(why)]);
  emit(EventKind::washout, static_cast<uint8_t>(why), 0,
       static_cast<double>(counters_.washout_failures.load(std::memory_order_relaxed)));
}

PlantStatus MotionCore::plant(const Desired& ref, const Envelope& env, CommandRecord& out) {
  if (stopped_) return PlantStatus::ok;  // held where the stopping fault left it
  if (!adapter_) {
    AchievedState next = state_;
    const PlantStatus st = pipeline_->follow(ref, next);
    if (st == PlantStatus::ok) state_ = next;  // a diverged step leaves the last good state
    return st;
  }
  // The adapter: the crank command of the limited reference, its feed-forward torque (inverse
  // dynamics at the reference), then the measured angles and forward kinematics.
  CrankCommand cmd;
  cmd.time = tick_ * dt_;
  cmd.angle = env.crank_angle();
  cmd.rate = env.crank_rate();
  Configuration c;
  ReducedDynamics dyn;
  if (inverse_kinematics(platform_, ref.u, c) && reduced_dynamics(platform_, c, ref.u_dot, dyn)) {
    cmd.torque = inverse_dynamics(dyn, ref.u_ddot);
    const double tmax = platform_.limits().torque_max;
    if (cmd.torque.cwiseAbs().maxCoeff() > tmax) out.flags |= command_flag::saturated;
    cmd.torque = cmd.torque.cwiseMax(-tmax).cwiseMin(tmax);
  }
  CrankMeasurement m;
  if (adapter_->command(cmd) != AdapterStatus::ok || adapter_->measure(m) != AdapterStatus::ok) {
    emit(EventKind::adapter);
    return PlantStatus::singular;  // reported as an adapter fault by the caller
  }
  fk_ = forward_kinematics(platform_, m.angle, last_pose_, kFkIterations, kFkTolerance);
  if (!fk_.converged) return PlantStatus::workspace;
  state_.u_ddot = ((fk_.u - last_pose_) / dt_ - state_.u_dot) / dt_;
  state_.u_dot = (fk_.u - last_pose_) / dt_;
  state_.u = fk_.u;
  state_.beta = m.angle;
  state_.tau = cmd.torque;
  last_pose_ = fk_.u;
  out.flags |= command_flag::measured;
  return PlantStatus::ok;
}

void MotionCore::tick(bool missed, CommandRecord& out) {
  out = CommandRecord();
  // 1. The host: the newest sample of this tick, the watchdog on the tick count.
  if (new_sample_) {
    Vec6 x = newest_.pose;
    if (s_.mode == HostMode::mda)
      for (int i = 0; i < 3; ++i) x[i] = newest_.force[i], x[3 + i] = newest_.rate[i];
    upsampler_.accept(x, tick_);
    accepted_tick_ = tick_;
    any_sample_ = true;
    MotionCounters::bump(counters_.used);
  }
  host_ = upsampler_.value(tick_);
  if (s_.mode == HostMode::mda)
    for (int i = 0; i < 3; ++i) out.aircraft_force[i] = host_[i], out.aircraft_rate[i] = host_[3 + i];
  else
    out.aircraft_force[2] = platform_.params().gravity;  // DOF: no aircraft motion, the neutral cue
  const double age = any_sample_ ? (tick_ - accepted_tick_) * dt_ : INFINITY;
  const bool fresh = any_sample_ && tick_ - accepted_tick_ < watchdog_ticks_;  // on the tick count
  host_age_ = age;
  if (fresh != fresh_) {
    if (fresh)
      emit(EventKind::host_back);
    else if (any_sample_)
      emit(EventKind::host_lost, 0, 0, age);
  }
  fresh_ = fresh;
  if (!fresh) valid_run_ = 0;
  miss_streak_ = missed ? miss_streak_ + 1 : 0;
  if (miss_streak_ >= s_.sequencer.overrun_streak && pending_fault_ == FaultCause::none)
    pending_fault_ = FaultCause::overrun;

  // 2. The sequencer.
  SequencerInput in;
  in.engage = want_engage_;
  in.park = want_park_;
  in.reset = want_reset_;
  in.host_fresh = fresh;
  in.valid_run = valid_run_;
  in.fault = pending_fault_;
  in.cueing_failed = cueing_failed_;
  cueing_failed_ = false;
  want_engage_ = want_park_ = want_reset_ = false;
  const MotionState before = sequencer_.output().state;
  if (pending_fault_ != FaultCause::none && before != MotionState::fault)
    emit(EventKind::fault, static_cast<uint8_t>(pending_fault_), static_cast<uint8_t>(pending_breach_.limit),
         pending_breach_.leg, pending_breach_.worst);
  const SequencerOutput& so = sequencer_.step(in, last_ref_);
  pending_fault_ = FaultCause::none;
  pending_breach_ = EnvelopeVerdict();
  if (so.transition) emit(EventKind::state, static_cast<uint8_t>(so.state), static_cast<uint8_t>(so.fault));
  if (so.source == ReferenceSource::stopped && !stopped_) {
    stopped_ = true;
    if (adapter_) adapter_->stop();
  } else if (so.source != ReferenceSource::stopped && stopped_) {
    // A reset after a stop: the plant goes on from where it was held.
    stopped_ = false;
    if (!adapter_) pipeline_->reset_plant(state_.u, Vec6::Zero());
    if (adapter_) adapter_->resume();
  }
  if (so.start_cueing) {
    if (pipeline_) pipeline_->reset_cueing();
    dof_.reset(neutral_);
  }

  // 3-4. The reference, through the envelope.
  Desired ref;
  reference(so, ref, out);
  const EnvelopeVerdict v = envelope_.limit(ref);
  if (v.limit != EnvelopeLimit::none) {
    out.flags |= command_flag::limited;
    out.limit = static_cast<uint8_t>(v.limit);
    MotionCounters::bump(counters_.limited_ticks);
    MotionCounters::bump(counters_.limited_by[static_cast<int>(v.limit)]);
    if (limited_since_ < 0) {
      limited_since_ = tick_;
      emit(EventKind::limit_begin, static_cast<uint8_t>(v.limit), static_cast<uint8_t>(std::max(v.leg, 0)),
           v.scale, v.worst);
    }
    if (s_.envelope.park_on_command && pending_fault_ == FaultCause::none) {
      pending_fault_ = FaultCause::envelope;
      pending_breach_ = v;
    }
  } else if (limited_since_ >= 0) {
    emit(EventKind::limit_end, 0, 0, static_cast<double>(tick_ - limited_since_));
    limited_since_ = -1;
  }

  // 5-6. The plant, and the achieved state against the hard limits.
  const PlantStatus ps = plant(ref, envelope_, out);
  if (ps != PlantStatus::ok) {
    pending_fault_ = adapter_ ? FaultCause::adapter : FaultCause::diverged;
  } else if (!stopped_) {
    const EnvelopeVerdict a = envelope_.check_achieved(state_.u, state_.u_dot, state_.tau);
    if (a.limit != EnvelopeLimit::none && pending_fault_ == FaultCause::none) {
      pending_fault_ = FaultCause::envelope;
      pending_breach_ = a;
    }
  }
  if (!adapter_ && (state_.tau.cwiseAbs().maxCoeff() >= platform_.limits().torque_max)) {
    out.flags |= command_flag::saturated;
  }
  if (out.flags & command_flag::saturated) MotionCounters::bump(counters_.saturated_ticks);
  if (pipeline_) pipeline_->observe(state_, out.aircraft_force, out.aircraft_rate, out);

  // 7. The command.
  out.state = so.state;
  out.fault = static_cast<uint8_t>(so.fault);
  if (fresh) out.flags |= command_flag::host_fresh;
  if (s_.mode == HostMode::dof) out.flags |= command_flag::dof;
  out.seq = static_cast<uint32_t>(tick_);
  out.input_seq = accepted_;
  out.time = tick_ * dt_;
  out.crank_angle = envelope_.crank_angle();
  out.crank_rate = envelope_.crank_rate();
  out.torque = state_.tau;
  out.pose_command = ref.u;
  out.pose = state_.u;
  out.pose_rate = state_.u_dot;
  out.crank_angle_measured = state_.beta;
  MotionCounters::bump(counters_.ticks);

  last_ref_ = ref;
  new_sample_ = false;
  ++tick_;
  limiter_.tick();
}

}  // namespace hexapilot
