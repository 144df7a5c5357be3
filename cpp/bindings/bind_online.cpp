// Bindings of the motion computer (motion_computer.hpp and friends): conversions only.
#include <memory>

#include "common.hpp"
#include "hexapilot/motion_computer.hpp"
#include "hexapilot/motion_pipeline.hpp"
#include "hexapilot/preset.hpp"

namespace hexapilot::bindings {

namespace {

template <class Enum>
py::tuple names(int count, const char* (*name)(Enum)) {
  py::tuple t(count);
  for (int i = 0; i < count; ++i) t[i] = name(static_cast<Enum>(i));
  return t;
}

py::dict sample_dict(const HostSample& s) {
  py::dict d;
  d["mode"] = s.mode == HostMode::mda ? "mda" : s.mode == HostMode::dof ? "dof" : "none";
  const char* commands[] = {"none", "engage", "park", "reset"};
  d["command"] = commands[static_cast<int>(s.command)];
  d["seq"] = s.seq;
  d["time"] = s.time;
  d["force"] = Vec3(s.force);
  d["rate"] = Vec3(s.rate);
  d["pose"] = Vec6(s.pose);
  d["pose_rate"] = Vec6(s.pose_rate);
  return d;
}

py::tuple parsed(PacketReason r, const HostSample& s) {
  return py::make_tuple(packet_reason_name(r),
                        r == PacketReason::ok ? py::object(sample_dict(s)) : py::none());
}

py::dict command_dict(const CommandRecord& c) {
  py::dict d;
  d["seq"] = c.seq;
  d["time"] = c.time;
  d["state"] = motion_state_name(c.state);
  d["fault"] = c.fault ? py::object(py::str(fault_cause_name(static_cast<FaultCause>(c.fault)))) : py::none();
  d["limit"] =
      c.limit ? py::object(py::str(envelope_limit_name(static_cast<EnvelopeLimit>(c.limit)))) : py::none();
  d["input_seq"] = c.input_seq;
  d["flags"] = c.flags;
  d["crank_angle"] = c.crank_angle;
  d["crank_rate"] = c.crank_rate;
  d["torque"] = c.torque;
  d["pose_command"] = c.pose_command;
  d["pose"] = c.pose;
  d["pose_rate"] = c.pose_rate;
  d["crank_angle_measured"] = c.crank_angle_measured;
  d["cue_force"] = c.cue_force;
  d["cue_rate"] = c.cue_rate;
  d["aircraft_force"] = c.aircraft_force;
  d["aircraft_rate"] = c.aircraft_rate;
  d["platform_force"] = c.platform_force;
  d["platform_rate"] = c.platform_rate;
  d["perceived_aircraft_force"] = c.perceived_aircraft_force;
  d["perceived_aircraft_rate"] = c.perceived_aircraft_rate;
  d["perceived_platform_force"] = c.perceived_platform_force;
  d["perceived_platform_rate"] = c.perceived_platform_rate;
  return d;
}

HostFormat format_of(const std::string& s) {
  if (s == "fgnetfdm") return HostFormat::fgnetfdm;
  if (s == "hexapilot") return HostFormat::hexapilot;
  throw py::value_error("format must be fgnetfdm or hexapilot, got '" + s + "'");
}
HostMode mode_of(const std::string& s) {
  if (s == "mda") return HostMode::mda;
  if (s == "dof") return HostMode::dof;
  throw py::value_error("mode must be mda or dof, got '" + s + "'");
}
Upsampling upsampling_of(const std::string& s) {
  if (s == "hold") return Upsampling::hold;
  if (s == "linear") return Upsampling::linear;
  throw py::value_error("upsampling must be hold or linear, got '" + s + "'");
}
HostCommand command_of(const std::string& s) {
  if (s == "engage") return HostCommand::engage;
  if (s == "park") return HostCommand::park;
  if (s == "reset") return HostCommand::reset;
  throw py::value_error("command must be engage, park or reset, got '" + s + "'");
}

// Settings from keyword arguments, each named as its C++ field; unknown keys are refused.
MotionSettings motion_settings(const py::dict& kw) {
  MotionSettings s;
  SequencerSettings& q = s.sequencer;
  for (auto item : kw) {
    const std::string k = py::str(item.first);
    const py::handle v = item.second;
    if (k == "rate")
      s.rate_hz = v.cast<double>();
    else if (k == "format")
      s.format = format_of(v.cast<std::string>());
    else if (k == "mode")
      s.mode = mode_of(v.cast<std::string>());
    else if (k == "upsampling")
      s.upsampling = upsampling_of(v.cast<std::string>());
    else if (k == "dof_frequency")
      s.dof_frequency = v.cast<double>();
    else if (k == "packet_rate")
      s.packet_rate = v.cast<double>();
    else if (k == "packet_burst")
      s.packet_burst = v.cast<double>();
    else if (k == "max_reads_per_tick")
      s.max_reads_per_tick = v.cast<int>();
    else if (k == "translation_bounds") {
      const Vec3 b = as_vector<3>(v, "translation_bounds");
      q.translation = {b[0], b[1], b[2]};
    } else if (k == "rotation_bounds") {
      const Vec3 b = as_vector<3>(v, "rotation_bounds");
      q.rotation = {b[0], b[1], b[2]};
    } else if (k == "fade_time")
      q.fade_time = v.cast<double>();
    else if (k == "watchdog_time")
      q.watchdog_time = v.cast<double>();
    else if (k == "engage_after")
      q.engage_after = v.cast<int>();
    else if (k == "overrun_streak")
      q.overrun_streak = v.cast<int>();
    else if (k == "envelope_margin")
      s.envelope.margin = v.cast<double>();
    else if (k == "breach_tolerance")
      s.envelope.breach_tolerance = v.cast<double>();
    else if (k == "park_on_command")
      s.envelope.park_on_command = v.cast<bool>();
    else
      throw py::type_error("unknown motion computer setting '" + k + "'");
  }
  return s;
}

// The defaults as a dict of the same names (one owner: the C++ structs).
py::dict default_settings() {
  const MotionSettings s;
  py::dict d;
  d["rate"] = s.rate_hz;
  d["format"] = host_format_name(s.format);
  d["mode"] = "mda";
  d["upsampling"] = upsampling_name(s.upsampling);
  d["dof_frequency"] = s.dof_frequency;
  d["packet_rate"] = s.packet_rate;
  d["packet_burst"] = s.packet_burst;
  d["max_reads_per_tick"] = s.max_reads_per_tick;
  d["translation_bounds"] = py::make_tuple(
      s.sequencer.translation.velocity, s.sequencer.translation.acceleration, s.sequencer.translation.jerk);
  d["rotation_bounds"] = py::make_tuple(s.sequencer.rotation.velocity, s.sequencer.rotation.acceleration,
                                        s.sequencer.rotation.jerk);
  d["fade_time"] = s.sequencer.fade_time;
  d["watchdog_time"] = s.sequencer.watchdog_time;
  d["engage_after"] = s.sequencer.engage_after;
  d["overrun_streak"] = s.sequencer.overrun_streak;
  d["envelope_margin"] = s.envelope.margin;
  d["breach_tolerance"] = s.envelope.breach_tolerance;
  d["park_on_command"] = s.envelope.park_on_command;
  return d;
}

// What a Python MotionComputer owns: the platform, the pipeline's stages (its washout among them),
// the adapter, the computer.
struct Server {
  Platform platform;
  std::unique_ptr<MotionPipeline> pipeline;
  std::unique_ptr<SimulatedAdapter> adapter;
  std::unique_ptr<MotionComputer> computer;
};

// The same, stepped by hand (a replay): no clock, no socket.
struct Replay {
  Platform platform;
  std::unique_ptr<MotionPipeline> pipeline;
  std::unique_ptr<SimulatedAdapter> adapter;
  MotionCounters counters;
  std::unique_ptr<MotionCore> core;
};

// Any washout of the pipeline, at the loop's dt: a ClassicalWashout (its parameters).
std::unique_ptr<Washout> washout_of(const py::object& w, const Platform& platform, double dt) {
  const Params& p = platform.params();
  if (py::isinstance<WashoutParams>(w))
    return std::make_unique<ClassicalWashout>(w.cast<const WashoutParams&>(), p.home_pose, p.gravity, dt);
  throw py::type_error("washout must be a ClassicalWashout, got " +
                       std::string(py::str(py::type::handle_of(w).attr("__name__"))));
}

// The test double of washout failures (motion_pipeline.hpp's FailingWashout) around `inner`, from
// a dict: kind ("failed" or "nonfinite"), at (the first failing step after a reset, >= 1), count
// (failing steps, default 1), every_reset (default False: only after the first reset).
std::unique_ptr<Washout> with_fault(std::unique_ptr<Washout> inner, const py::object& fault) {
  if (fault.is_none()) return inner;
  FailingWashout::Kind kind = FailingWashout::Kind::failed;
  int at = -1, count = 1;
  bool every = false;
  for (auto item : fault.cast<py::dict>()) {
    const std::string k = py::str(item.first);
    if (k == "kind") {
      const std::string v = py::str(item.second);
      if (v != "failed" && v != "nonfinite")
        throw py::value_error("washout_fault.kind must be 'failed' or 'nonfinite', got '" + v + "'");
      kind = v == "failed" ? FailingWashout::Kind::failed : FailingWashout::Kind::nonfinite;
    } else if (k == "at") {
      at = item.second.cast<int>();
    } else if (k == "count") {
      count = item.second.cast<int>();
    } else if (k == "every_reset") {
      every = item.second.cast<bool>();
    } else {
      throw py::type_error("unknown washout_fault setting '" + k + "' (kind, at, count, every_reset)");
    }
  }
  if (at < 1) throw py::value_error("washout_fault.at must be a step >= 1");
  if (count < 1) throw py::value_error("washout_fault.count must be >= 1");
  return std::make_unique<FailingWashout>(*inner, kind, at, count, every);
}

// The washout and the pipeline's stages (always: the head motion and perception run on any
// plant), and the simulated drive when `actuator` (a dict) is given.
template <class T>
void build_stages(T& t, const Controller& controller, const py::object& washout, const py::object& fault,
                  const py::object& actuator, double rate, const Vec3& head) {
  const double dt = 1.0 / rate;
  t.pipeline = std::make_unique<MotionPipeline>(
      t.platform, controller, with_fault(washout_of(washout, t.platform, dt), fault), dt, head);
  if (actuator.is_none()) return;
  SimulatedAdapterSettings s;
  for (auto item : actuator.cast<py::dict>()) {
    const std::string k = py::str(item.first);
    if (k == "delay")
      s.delay = item.second.cast<double>();
    else if (k == "bandwidth")
      s.bandwidth = item.second.cast<double>();
    else if (k == "fail_after")
      s.fail_after = item.second.cast<int>();
    else
      throw py::type_error("unknown actuator setting '" + k + "' (delay, bandwidth, fail_after)");
  }
  t.adapter = std::make_unique<SimulatedAdapter>(s);
}

}  // namespace

void init_online(py::module_& m) {
  m.attr("MOTION_STATES") = names<MotionState>(kMotionStates, motion_state_name);
  m.attr("FAULT_CAUSES") = names<FaultCause>(static_cast<int>(FaultCause::count_), fault_cause_name);
  m.attr("ENVELOPE_LIMITS") = names<EnvelopeLimit>(kEnvelopeLimits, envelope_limit_name);
  m.attr("PACKET_REASONS") = names<PacketReason>(kPacketReasons, packet_reason_name);
  m.attr("COMMAND_PACKET_SIZE") = kCommandPacketSize;
  m.attr("HOST_PACKET_SIZE") = kHostPacketSize;
  m.attr("FGNETFDM_SIZE") = kFgNetFdmSize;

  m.def(
      "parse_host_packet",
      [](const py::bytes& data) {
        const std::string b = data;
        HostSample s;
        const PacketReason r =
            parse_host_packet(reinterpret_cast<const uint8_t*>(b.data()), b.size(), PacketLimits(), s);
        return parsed(r, s);
      },
      py::arg("data"),
      "Parse a hexapilot input packet: (reason, sample dict or None); reason 'ok' or why it was refused.");
  m.def(
      "parse_fgnetfdm",
      [](const py::bytes& data) {
        const std::string b = data;
        HostSample s;
        const PacketReason r =
            parse_fgnetfdm(reinterpret_cast<const uint8_t*>(b.data()), b.size(), PacketLimits(), s);
        return parsed(r, s);
      },
      py::arg("data"),
      "Parse a FlightGear native FDM packet (v24) into an MDA sample at the pilot's head (pilot's frame, "
      "SI): "
      "(reason, sample dict or None).");
  m.def(
      "decode_command_packet",
      [](const py::bytes& data) -> py::object {
        const std::string b = data;
        CommandRecord c;
        if (!decode_command(reinterpret_cast<const uint8_t*>(b.data()), b.size(), c)) return py::none();
        return command_dict(c);
      },
      py::arg("data"),
      "The C++ decoder of a command packet (a dict), or None for a wrong size, magic or version.");
  m.def("motion_settings_defaults", &default_settings,
        "The motion computer's default settings, by the keyword names MotionComputer takes.");

  py::class_<Server>(m, "MotionComputer", R"doc(
The motion computer's loop thread (C++): MotionComputer(platform, controller, washout, listen, *,
send="", out="", duration=0, realtime=True, priority=80, head=(0, 0, 0.25), actuator=None,
washout_fault=None, settings_json="", platform_name="", **settings). ``washout``: a ClassicalWashout.
``actuator`` (a dict: delay [s], bandwidth [Hz], fail_after) runs the simulated drive instead of the
simulated mechanism. ``washout_fault`` (a dict: kind "failed" or "nonfinite", at, count, every_reset)
makes the washout fail on cue (a test double: docs/online.md, "Washout failures"). ``settings`` are
motion_settings_defaults()'s keys.)doc")
      .def(py::init([](const Platform& platform, const Controller& controller, const py::object& washout,
                       const std::string& listen, const std::string& send, const std::string& out,
                       double duration, bool realtime, int priority, const py::object& head,
                       const py::object& actuator, const py::object& washout_fault,
                       const std::string& settings_json, const std::string& platform_name,
                       const py::kwargs& kw) {
             auto s = std::make_unique<Server>(Server{platform, nullptr, nullptr, nullptr});
             ComputerSettings cs;
             cs.motion = motion_settings(kw);
             cs.listen = listen;
             cs.send = send;
             cs.out = out;
             cs.duration = duration;
             cs.realtime = realtime;
             cs.priority = priority;
             cs.settings_json = settings_json;
             cs.platform = platform_name;
             const Vec3 h = head.is_none() ? default_head() : as_vector<3>(head, "head");
             build_stages(*s, controller, washout, washout_fault, actuator, cs.motion.rate_hz, h);
             TickPipeline* pipe = s->pipeline.get();
             s->computer = std::make_unique<MotionComputer>(s->platform, pipe, s->adapter.get(), cs);
             return s;
           }),
           py::arg("platform"), py::arg("controller"), py::arg("washout"), py::arg("listen"), py::kw_only(),
           py::arg("send") = "", py::arg("out") = "", py::arg("duration") = 0.0, py::arg("realtime") = true,
           py::arg("priority") = 80, py::arg("head") = py::none(), py::arg("actuator") = py::none(),
           py::arg("washout_fault") = py::none(), py::arg("settings_json") = "",
           py::arg("platform_name") = "")
      .def("start", [](Server& s) { s.computer->start(); })
      .def(
          "request", [](Server& s, const std::string& c) { s.computer->request(command_of(c)); },
          py::arg("command"), "engage, park or reset, taken at the next tick.")
      .def("stop",
           [](Server& s) {
             py::gil_scoped_release release;
             s.computer->stop();
           })
      .def(
          "wait",
          [](Server& s, double timeout) {
            py::gil_scoped_release release;
            return s.computer->wait(timeout);
          },
          py::arg("timeout"), "Wait up to timeout seconds for the loop to end; True if it ended.")
      .def_property_readonly("running", [](const Server& s) { return s.computer->running(); })
      .def_property_readonly("state", [](const Server& s) { return motion_state_name(s.computer->state()); })
      .def_property_readonly("ticks", [](const Server& s) { return s.computer->ticks(); })
      .def_property_readonly("port", [](const Server& s) { return s.computer->port(); })
      .def_property_readonly("rate", [](const Server& s) { return s.computer->rate_hz(); })
      .def_property_readonly("host_age", [](const Server& s) { return s.computer->host_age(); })
      .def(
          "summary", [](const Server& s) { return s.computer->summary_json(); },
          "session.json's content, now.")
      .def(
          "latest",
          [](const Server& s) -> py::object {
            if (!s.computer->has_command()) return py::none();
            return command_dict(s.computer->latest_command());
          },
          "The newest command the recorder has drained (a dict, decode_command's fields), None before "
          "the first.");

  py::class_<Replay>(m, "MotionReplay", R"doc(
The motion computer's tick stepped by hand (no clock, no socket), for replaying a recorded session:
MotionReplay(platform, controller, washout, *, head=None, actuator=None, washout_fault=None, **settings)
as MotionComputer;
receive(data) per datagram of a tick, then tick(missed) -> the command packet (bytes).)doc")
      .def(py::init([](const Platform& platform, const Controller& controller, const py::object& washout,
                       const py::object& head, const py::object& actuator, const py::object& washout_fault,
                       const py::kwargs& kw) {
             auto r = std::make_unique<Replay>();
             r->platform = platform;
             const MotionSettings ms = motion_settings(kw);
             const Vec3 h = head.is_none() ? default_head() : as_vector<3>(head, "head");
             build_stages(*r, controller, washout, washout_fault, actuator, ms.rate_hz, h);
             r->core = std::make_unique<MotionCore>(r->platform, r->pipeline.get(), r->adapter.get(), ms,
                                                    r->counters);
             return r;
           }),
           py::arg("platform"), py::arg("controller"), py::arg("washout"), py::kw_only(),
           py::arg("head") = py::none(), py::arg("actuator") = py::none(),
           py::arg("washout_fault") = py::none())
      .def(
          "receive",
          [](Replay& r, const py::bytes& data) {
            const std::string b = data;
            return packet_reason_name(r.core->receive(reinterpret_cast<const uint8_t*>(b.data()), b.size()));
          },
          py::arg("data"))
      .def(
          "request", [](Replay& r, const std::string& c) { r.core->request(command_of(c)); },
          py::arg("command"))
      .def(
          "tick",
          [](Replay& r, bool missed) {
            CommandRecord c;
            r.core->tick(missed, c);
            std::string out(kCommandPacketSize, '\0');
            encode_command(c, reinterpret_cast<uint8_t*>(&out[0]));
            return py::bytes(out);
          },
          py::arg("missed") = false);
}

}  // namespace hexapilot::bindings
