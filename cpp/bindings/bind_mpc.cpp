// Python binding of the model-predictive washout (mpc.hpp): its validated parameters
// (MPCWashout), a stepping object (MPCStepper) and one run over a sampled aircraft motion
// (_mpc_washout, GIL released), plus the helpers the tests compare with Python.
#include <algorithm>
#include <stdexcept>
#include <string>

#include "common.hpp"
#include "hexapilot/mpc.hpp"
#include "hexapilot/trajectory.hpp"

namespace hexapilot::bindings {

// A refused parameter set: ParameterError with .parameter, the field the message names after "mpc.".
[[noreturn]] void refuse_mpc(const std::invalid_argument& e) {
  const std::string m = e.what();
  std::string field;
  if (m.rfind("mpc.", 0) == 0) {
    const auto end = m.find_first_of(" :(", 4);
    field = m.substr(4, end == std::string::npos ? std::string::npos : end - 4);
  }
  raise_parameter(m, field);
}

py::dict mpc_counters(const MpcCounters& c) {
  py::dict d;
  d["solves"] = c.solves, d["solver_failures"] = c.solver_failures,
  d["infeasible_starts"] = c.infeasible_starts;
  d["iterations"] = c.iterations, d["last_iterations"] = c.last_iterations;
  d["last_solver_status"] = c.last_solver_status;
  d["cold_restarts"] = c.cold_restarts;
  d["last_solve_time"] = c.last_solve_time, d["last_solve_cpu_time"] = c.last_solve_cpu_time;
  d["max_solve_time"] = c.max_solve_time;
  return d;
}

namespace {

void check(const MpcParams& p) {
  try {
    validate_mpc(p);
  } catch (const std::invalid_argument& e) {
    refuse_mpc(e);
  }
}

template <class M>
py::array rows(const M& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) a.mutable_at(i, j) = m(i, j);
  return a;
}

py::array vec(const Eigen::VectorXd& v) {
  py::array_t<double> a(v.size());
  std::copy(v.data(), v.data() + v.size(), a.mutable_data());
  return a;
}

py::dict size_dict(const MpcSize& s) {
  py::dict d;
  d["steps"] = s.steps, d["blocks"] = s.blocks, d["variables"] = s.variables,
  d["constraints"] = s.constraints;
  d["horizon"] = s.horizon;
  return d;
}

// (N, 3) float64 C-contiguous or an error naming `name`.
py::array_t<double, py::array::c_style | py::array::forcecast> rows3(const py::handle& obj,
                                                                     const char* name) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + " must be an (N, 3) array of numbers");
  return a;
}

// The fields in MpcParams' order, for the keyword constructor, the attributes and to_dict.
const char* const kFields[] = {
    "control_period",    "prediction_step",    "horizon_steps",         "block_steps",
    "perceived_weight",  "position_weight",    "velocity_weight",       "acceleration_weight",
    "jerk_weight",       "acceleration_limit", "workspace_constraints", "workspace_margin",
    "tilt_rate_limit",   "lookahead",          "max_iterations",        "tolerance",
    "fallback_frequency"};

const char* kDoc = R"doc(
The model-predictive washout's parameters, validated (mpc.hpp; docs/cueing.md, "Model-predictive
cueing"). Pass it to ``cue(motion, washout=MPCWashout(), platform=...)``.

Every parameter is a keyword argument and an attribute; the weights are (6,) arrays (a number sets
all six) over the perceived channels (x, y, z, roll, pitch, yaw) for ``perceived_weight`` and over
the pose axes (X, Y, Z, theta, phi, psi) for the others. A bad value raises ParameterError naming
the field, e.g. "mpc.jerk_weight_x must be >= 0, got -1". The defaults work on both presets.

Parameters
----------
control_period : float [s], > 0
    One QP per control period; a whole multiple of the loop's dt. Default 0.01 (100 Hz).
prediction_step : float [s], >= control_period
    The prediction's step after the first (which is one control period). Default 0.1.
horizon_steps : int, >= 1
    Steps of ``prediction_step``: the horizon is control_period + horizon_steps prediction_step.
    Default 15 (1.51 s).
block_steps : int, >= 1
    Move blocking: the inputs after the first block are held over this many steps. Default 1.
perceived_weight : (6,) [-], >= 0, some > 0
    Weight of the perceived error per channel, in thresholds squared per second. Default 1.
position_weight : (6,) [-], >= 0
    Return to neutral: (u - home) over the axis's pure-axis range, squared per second.
    Default 3, 3, 3, 0.3, 0.3, 1 (the tilt angles lightly: they give sustained forces).
velocity_weight : (6,) [-], >= 0
    The pose rate over the range (per second), squared per second. Default 0.1.
acceleration_weight : (6,) [-], >= 0
    The commanded acceleration over the force threshold (X, Y, Z) or the rotation threshold per
    second (angles), squared per second. Default 0.01.
jerk_weight : (6,) [-], >= 0
    The change of acceleration between input blocks (and from the last applied one) in the same
    units, squared. Default 0.01.
acceleration_limit : (6,) [m/s^2, rad/s^2], > 0
    Largest commanded acceleration per pose axis (inf for none): what the actuators are asked
    for, and a bound on the speed between the nodes where the workspace is checked.
    Default 5, 5, 5 m/s^2 and 3, 3, 3 rad/s^2.
workspace_constraints : bool
    Constrain every leg's reach ratio (the real workspace, linearised about the last plan; soft
    with an exact penalty, so that the QP is always feasible); False is an unbounded workspace.
    Default True.
workspace_margin : float [-], in (0, 1)
    The legs' reach ratio stays within +-(1 - margin) (1 is the workspace's edge). Default 0.05.
tilt_rate_limit : float [rad/s], > 0
    A pitch or roll rate the aircraft does not have stays below this. Default the classical washout's, 2 deg/s.
lookahead : bool
    False: the aircraft's current sample held over the horizon (what a real-time computer knows).
    True: the recorded future (an upper bound for recorded runs). Default False.
max_iterations : int, >= 1
    ProxQP's outer iterations (of at most 50 inner ones each). Default 100.
tolerance : float [-], > 0
    ProxQP's absolute tolerance. Default 1e-6.
fallback_frequency : float [rad/s], > 0
    The critically damped decay to neutral commanded after a solver failure or an infeasible
    start. Default 1.
)doc";

// Set one field from Python without validating (the caller validates the whole set).
void set_field(MpcParams& p, const std::string& name, const py::object& value) {
  // A number for all six, or six numbers (inf allowed: the validation judges every value).
  auto vec6 = [&](Vec6& dst) {
    try {
      dst = Vec6::Constant(py::cast<double>(value));
      return;
    } catch (const py::cast_error&) {}
    auto a = as_array_any(value, ("mpc." + name).c_str());
    if (a.ndim() != 1 || a.shape(0) != 6)
      throw py::value_error("mpc." + name + " must be a number or 6 numbers");
    for (int i = 0; i < 6; ++i) dst[i] = a.at(i);
  };
  if (name == "control_period")
    p.control_period = py::cast<double>(value);
  else if (name == "prediction_step")
    p.prediction_step = py::cast<double>(value);
  else if (name == "horizon_steps")
    p.horizon_steps = py::cast<int>(value);
  else if (name == "block_steps")
    p.block_steps = py::cast<int>(value);
  else if (name == "perceived_weight")
    vec6(p.perceived_weight);
  else if (name == "position_weight")
    vec6(p.position_weight);
  else if (name == "velocity_weight")
    vec6(p.velocity_weight);
  else if (name == "acceleration_weight")
    vec6(p.acceleration_weight);
  else if (name == "jerk_weight")
    vec6(p.jerk_weight);
  else if (name == "acceleration_limit")
    vec6(p.acceleration_limit);
  else if (name == "workspace_constraints")
    p.workspace_constraints = py::cast<bool>(value);
  else if (name == "workspace_margin")
    p.workspace_margin = py::cast<double>(value);
  else if (name == "tilt_rate_limit")
    p.tilt_rate_limit = py::cast<double>(value);
  else if (name == "lookahead")
    p.lookahead = py::cast<bool>(value);
  else if (name == "max_iterations")
    p.max_iterations = py::cast<int>(value);
  else if (name == "tolerance")
    p.tolerance = py::cast<double>(value);
  else if (name == "fallback_frequency")
    p.fallback_frequency = py::cast<double>(value);
  else
    throw py::type_error("MPCWashout got an unknown parameter '" + name + "'");
}

py::object get_field(const MpcParams& p, const std::string& name) {
  auto vec6 = [](const Vec6& v) {
    py::array_t<double> a(6);
    std::copy(v.data(), v.data() + 6, a.mutable_data());
    return py::object(a);
  };
  if (name == "control_period") return py::float_(p.control_period);
  if (name == "prediction_step") return py::float_(p.prediction_step);
  if (name == "horizon_steps") return py::int_(p.horizon_steps);
  if (name == "block_steps") return py::int_(p.block_steps);
  if (name == "perceived_weight") return vec6(p.perceived_weight);
  if (name == "position_weight") return vec6(p.position_weight);
  if (name == "velocity_weight") return vec6(p.velocity_weight);
  if (name == "acceleration_weight") return vec6(p.acceleration_weight);
  if (name == "jerk_weight") return vec6(p.jerk_weight);
  if (name == "acceleration_limit") return vec6(p.acceleration_limit);
  if (name == "workspace_constraints") return py::bool_(p.workspace_constraints);
  if (name == "workspace_margin") return py::float_(p.workspace_margin);
  if (name == "tilt_rate_limit") return py::float_(p.tilt_rate_limit);
  if (name == "lookahead") return py::bool_(p.lookahead);
  if (name == "max_iterations") return py::int_(p.max_iterations);
  if (name == "tolerance") return py::float_(p.tolerance);
  return py::float_(p.fallback_frequency);
}

}  // namespace

void init_mpc(py::module_& m) {
  auto cls = py::class_<MpcParams>(m, "MPCWashout", kDoc);
  cls.def(py::init([](const py::kwargs& kw) {
            MpcParams p;
            for (auto item : kw)
              set_field(p, py::cast<std::string>(item.first),
                        py::reinterpret_borrow<py::object>(item.second));
            check(p);
            return p;
          }),
          "MPCWashout(**parameters): defaults for anything not given; the set is validated once.");
  // Each attribute validates the whole set after assignment and restores the old set on error.
  for (const char* f : kFields) {
    const std::string name = f;
    cls.def_property(
        f, [name](const MpcParams& p) { return get_field(p, name); },
        [name](MpcParams& p, const py::object& value) {
          const MpcParams old = p;
          set_field(p, name, value);
          try {
            validate_mpc(p);
          } catch (const std::invalid_argument& e) {
            p = old;
            refuse_mpc(e);
          }
        });
  }

  cls.def_property_readonly_static(
         "parameter_names", [](py::object) { return mpc_parameter_names(); },
         "Names of the flat parameter vector, in order (per-axis weights expanded _x.._yaw or _x.._psi; "
         "integers and flags as numbers).")
      .def(
          "to_vector",
          [](const MpcParams& p) {
            py::array_t<double> a(kMpcParameters);
            mpc_to_vector(p, a.mutable_data());
            return a;
          },
          "The parameters as a flat vector in parameter_names order.")
      .def_static(
          "from_vector",
          [](const py::object& v) {
            auto a = as_array(v, "vector", {kMpcParameters});
            try {
              MpcParams p = mpc_from_vector(a.data());
              validate_mpc(p);
              return p;
            } catch (const std::invalid_argument& e) {
              refuse_mpc(e);
            }
          },
          py::arg("vector"), "MPCWashout from a flat vector in parameter_names order.");
  cls.def_property_readonly_static(
         "fields",
         [](py::object) { return std::vector<std::string>(std::begin(kFields), std::end(kFields)); },
         "The parameters' names, in order (the keyword arguments).")
      .def_property_readonly(
          "size", [](const MpcParams& p) { return size_dict(mpc_size(p)); },
          "The QP this set makes: steps, blocks, variables, constraints (rows), horizon [s].")
      .def(
          "to_dict",
          [](const MpcParams& p) {
            py::dict d;
            for (const char* f : kFields) {
              py::object v = get_field(p, f);
              d[f] = py::isinstance<py::array>(v) ? v.attr("tolist")() : v;
            }
            return d;
          },
          "The parameters as plain numbers and lists, by name (MPCWashout(**d) rebuilds it).")
      .def("copy", [](const MpcParams& p) { return MpcParams(p); })
      .def("__copy__", [](const MpcParams& p) { return MpcParams(p); })
      .def("__deepcopy__", [](const MpcParams& p, py::dict) { return MpcParams(p); })
      .def(py::pickle([](const py::object& self) { return py::dict(self.attr("to_dict")()); },
                      [](const py::dict& d) {
                        MpcParams p;
                        for (auto item : d)
                          set_field(p, py::cast<std::string>(item.first),
                                    py::reinterpret_borrow<py::object>(item.second));
                        check(p);
                        return p;
                      }))
      .def("__repr__", [](const MpcParams& p) {
        std::string s = "MPCWashout(";
        bool first = true;
        for (const char* f : kFields) {
          py::object v = get_field(p, f);
          if (py::isinstance<py::array>(v)) v = v.attr("tolist")();
          s += std::string(first ? "" : ", ") + f + "=" + py::repr(v).cast<std::string>();
          first = false;
        }
        return s + ")";
      });

  py::class_<MpcWashout>(m, "MPCStepper", R"doc(
The model-predictive washout stepped one sample at a time (mpc.hpp's MpcWashout).

Parameters
----------
mpc : MPCWashout
    The parameters.
platform : Platform
    The platform: its workspace (the legs' reach), ranges and gravity.
dt : float [s]
    The sample period of ``step``; ``mpc.control_period`` must be a whole multiple of it.
head : (3,) [m]
    The head point in the platform's frame.
)doc")
      .def(py::init([](const MpcParams& p, const Platform& platform, double dt, const py::object& head) {
             try {
               return std::make_unique<MpcWashout>(platform, p, dt, as_vector<3>(head, "head"));
             } catch (const std::invalid_argument& e) {
               refuse_mpc(e);
             }
           }),
           py::arg("mpc"), py::arg("platform"), py::arg("dt"), py::arg("head"))
      .def(
          "reset",
          [](MpcWashout& s, const py::object& force, const py::object& rate) {
            try {
              s.reset(as_vector<3>(force, "force"), as_vector<3>(rate, "rate"));
            } catch (const std::invalid_argument& e) {
              throw py::value_error(e.what());
            }
          },
          py::arg("force"), py::arg("rate"),
          "Reset to the aircraft's trim: force (3,) [m/s^2] and rate (3,) [rad/s], pilot's frame.")
      .def(
          "step",
          [](MpcWashout& s, const py::object& force, const py::object& rate, const py::object& future_force,
             const py::object& future_rate) {
            const Vec3 f = as_vector<3>(force, "force"), w = as_vector<3>(rate, "rate");
            MpcSample out;
            MpcStatus st;
            if (future_force.is_none() != future_rate.is_none())
              throw py::value_error("give future_force and future_rate together");
            if (future_force.is_none()) {
              st = s.step(f, w, out);
            } else {
              auto ff = rows3(future_force, "future_force");
              auto fw = rows3(future_rate, "future_rate");
              if (ff.shape(0) != fw.shape(0))
                throw py::value_error("future_force and future_rate must have as many rows");
              AircraftFuture fut{ff.data(), fw.data(), static_cast<int>(ff.shape(0))};
              st = s.step(f, w, fut, out);
            }
            Eigen::Matrix<double, 6, 1> a = out.u, b = out.u_dot, c = out.u_ddot;
            return py::make_tuple(vec(a), vec(b), vec(c), mpc_status_name(st));
          },
          py::arg("force"), py::arg("rate"), py::arg("future_force") = py::none(),
          py::arg("future_rate") = py::none(),
          "One sample: (u, u_dot, u_ddot, status), the reference at t_k and the acceleration held over the "
          "sample; future_force, future_rate (M, 3) from this sample on are used when mpc.lookahead.")
      .def_property_readonly(
          "counters", [](const MpcWashout& s) { return mpc_counters(s.counters()); },
          "solves, solver_failures, infeasible_starts, iterations, last_iterations, last_solve_time, "
          "max_solve_time [s].")
      .def_property_readonly(
          "size", [](const MpcWashout& s) { return size_dict(s.size()); }, "The QP's size (MPCWashout.size).")
      .def_property_readonly(
          "ranges", [](const MpcWashout& s) { return vec(s.ranges()); },
          "r_i of the cost: the smaller side of each pure-axis range (6,) [m, rad].")
      .def(
          "plan",
          [](const MpcWashout& s) {
            std::vector<double> t;
            RowsX6 u, ud;
            s.plan(t, u, ud);
            return py::make_tuple(
                vec(Eigen::Map<Eigen::VectorXd>(t.data(), static_cast<Eigen::Index>(t.size()))), rows(u),
                rows(ud));
          },
          "The last plan: node times (N + 1,) [s] from its solve, pose and rate (N + 1, 6) at the nodes.")
      .def(
          "last_qp",
          [](const MpcWashout& s) {
            const MpcWashout::Qp q = s.last_qp();
            py::dict d;
            d["H"] = rows(q.H), d["C"] = rows(q.C), d["g"] = vec(q.g), d["l"] = vec(q.l), d["u"] = vec(q.u);
            d["lb"] = vec(q.lb), d["ub"] = vec(q.ub);
            d["z"] = vec(q.z);
            return d;
          },
          "The last QP: minimise 1/2 z^T H z + g^T z subject to l <= C z <= u and lb <= z <= ub, and "
          "ProxQP's z "
          "(the block accelerations, then the legs' slacks).");

  m.def(
      "_mpc_washout",
      [](const MpcParams& p, const Platform& platform, double dt, const py::object& force,
         const py::object& rate, const py::object& head) {
        auto f = rows3(force, "specific_force");
        auto r = rows3(rate, "angular_velocity");
        if (f.shape(0) != r.shape(0))
          throw py::value_error("specific_force and angular_velocity must have as many rows");
        const Vec3 h = as_vector<3>(head, "head");
        MpcSeries s;
        std::string error;
        bool parameter = false;
        {
          py::gil_scoped_release release;
          try {
            run_mpc_washout(platform, p, dt, h, f.data(), r.data(), static_cast<int>(f.shape(0)), s);
          } catch (const std::invalid_argument& e) {
            error = e.what();
            parameter = error.rfind("mpc.", 0) == 0;
          }
        }
        if (parameter) refuse_mpc(std::invalid_argument(error));
        if (!error.empty()) throw py::value_error(error);
        py::dict d;
        d["trajectory"] = Trajectory::sampled(dt, s.u, s.u_dot, s.u_ddot);
        d["u"] = rows(s.u), d["u_dot"] = rows(s.u_dot), d["u_ddot"] = rows(s.u_ddot);
        d["tilt_target"] = rows(s.tilt_target);
        d["solve_times"] = vec(Eigen::Map<Eigen::VectorXd>(s.solve_times.data(), s.solve_times.size()));
        d["solve_cpu_times"] =
            vec(Eigen::Map<Eigen::VectorXd>(s.solve_cpu_times.data(), s.solve_cpu_times.size()));
        py::list st;
        for (int v : s.statuses) st.append(mpc_status_name(static_cast<MpcStatus>(v)));
        d["statuses"] = st;
        d["iterations"] = s.iterations;
        d["counters"] = mpc_counters(s.counters);
        return d;
      },
      py::arg("mpc"), py::arg("platform"), py::arg("dt"), py::arg("specific_force"),
      py::arg("angular_velocity"), py::arg("head"),
      "Run the MPC washout over samples at t_k = k dt (pilot's frame, (N, 3) each): a dict of the reference "
      "Trajectory (kind 'sampled'), u, u_dot, u_ddot (N, 6), tilt_target (N, 2), per solve solve_times [s], "
      "statuses and iterations, and the counters.");

  m.def(
      "leg_reach",
      [](const Platform& platform, const py::object& u) {
        Mat6 G;
        const Vec6 k = leg_reach(platform, as_vector<6>(u, "u"), &G);
        return py::make_tuple(vec(k), rows(G));
      },
      py::arg("platform"), py::arg("u"),
      "Each leg's reach ratio kappa (6,) at pose u and its gradient d kappa / d u (6, 6): the leg closes iff "
      "|kappa| <= 1 (mpc.hpp).");
  m.def(
      "crank_angles",
      [](const Platform& platform, const py::object& u) {
        Vec6 beta;
        Mat6 G;
        if (!crank_angles(platform, as_vector<6>(u, "u"), beta, &G))
          throw py::value_error("crank_angles: the pose u is outside the workspace (a leg cannot close)");
        return py::make_tuple(vec(beta), rows(G));
      },
      py::arg("platform"), py::arg("u"),
      "The crank angles beta (6,) [rad] at pose u and their gradient d beta / d u (6, 6) (mpc.hpp); "
      "ValueError where a leg cannot close.");
  m.def(
      "_head_motion_sample",
      [](const py::object& u, const py::object& ud, const py::object& udd, const py::object& head, double g) {
        Vec3 f, w;
        head_motion(as_vector<6>(u, "u"), as_vector<6>(ud, "u_dot"), as_vector<6>(udd, "u_ddot"),
                    as_vector<3>(head, "head"), g, f, w);
        return py::make_tuple(vec(f), vec(w));
      },
      py::arg("u"), py::arg("u_dot"), py::arg("u_ddot"), py::arg("head"), py::arg("gravity"),
      "The C++ head motion of one sample (mpc.hpp): (specific force (3,), angular velocity (3,)), pilot's "
      "frame.");
}

}  // namespace hexapilot::bindings
