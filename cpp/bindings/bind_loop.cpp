// Python binding of the closed loop: trajectories, the pilot, controllers, single and batch runs.
// The runs release the GIL (they touch no Python object).
#include <cstdio>
#include <memory>
#include <optional>
#include <utility>

#include "common.hpp"
#include "hexapilot/adaptive.hpp"
#include "hexapilot/batch.hpp"
#include "hexapilot/lanes.hpp"
#include "hexapilot/loop.hpp"
#include "hexapilot/preset.hpp"

namespace hexapilot::bindings {

namespace {

py::array rows6(const RowsX6& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(6)});
  std::copy(m.data(), m.data() + m.size(), a.mutable_data());
  return a;
}

py::array vec(const Vec6& v) {
  py::array_t<double> a(6);
  std::copy(v.data(), v.data() + 6, a.mutable_data());
  return a;
}

// LoopSettings from the keyword arguments shared by simulate and simulate_batch.
// A real number, or TypeError naming the argument (bool is not a number here).
double number(const py::handle& v, const char* name) { return as_number(v, name); }

LoopSettings settings_from(const Platform& plant, const Trajectory& traj, const py::object& t_span,
                           const py::object& dt, const py::object& pilot, const py::object& start, bool hold,
                           const py::object& torque_limit, const py::object& error_bound,
                           const py::object& weights) {
  LoopSettings s;
  s.t_span = t_span.is_none() ? traj.default_t_span() : number(t_span, "t_span");
  s.dt = number(dt, "dt");
  s.hold = hold;
  if (!pilot.is_none()) {
    if (!py::isinstance<Pilot>(pilot))
      throw py::type_error("pilot must be a Pilot (hexapilot.Pilot(delay, lag)) or None, got " +
                           std::string(py::str(py::type::of(pilot).attr("__name__"))));
    s.use_pilot = true;
    s.pilot = py::cast<Pilot>(pilot);
  }
  if (!start.is_none()) {
    if (!PySequence_Check(start.ptr()) || py::isinstance<py::str>(start))
      throw py::type_error("start must be a pair (u0, u0_dot), got " +
                           std::string(py::str(py::type::of(start).attr("__name__"))));
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(start);
    if (py::len(seq) != 2)
      throw py::value_error("start must be a pair (u0, u0_dot), got " + std::to_string(py::len(seq)) +
                            " items");
    s.use_start = true;
    s.start_u = as_vector<6>(seq[0], "start[0] (u0)");
    s.start_u_dot = as_vector<6>(seq[1], "start[1] (u0_dot)");
    Configuration c;
    WorkspaceFailure f;
    if (!inverse_kinematics(plant, s.start_u, c, &f))
      raise(errors().workspace, "start pose is outside the workspace: " + f.message());
  }
  if (!torque_limit.is_none()) {
    s.saturate = true;
    if (py::isinstance<py::float_>(torque_limit) || py::isinstance<py::int_>(torque_limit))
      s.torque_limit = Vec6::Constant(number(torque_limit, "torque_limit"));
    else
      s.torque_limit = as_vector<6>(torque_limit, "torque_limit");
  }
  s.error_bound = number(error_bound, "error_bound");
  if (!weights.is_none()) {
    s.use_weights = true;
    s.weights = as_vector<6>(weights, "weights");
  }
  try {
    validate_settings(s);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  return s;
}

py::dict metrics_dict(const Metrics& m) {
  py::dict d;
  d["cost"] = m.cost;
  d["max_error"] = vec(m.max_error);
  d["rms_error"] = vec(m.rms_error);
  d["torque_squared"] = vec(m.torque_squared);
  d["status"] = status_name(m.status);
  d["failure_time"] = m.status == RunStatus::ok ? NAN : m.failure_time;
  d["samples"] = m.samples;
  return d;
}

Gains make_gains(const std::string& kind, const py::object& kv, const py::object& kp, double alpha1,
                 double alpha2, double delta1, double delta2) {
  Gains g;
  try {
    g.kind = controller_kind(kind);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  g.kv = as_vector<6>(kv, "kv");
  g.kp = as_vector<6>(kp, "kp");
  g.alpha1 = alpha1, g.alpha2 = alpha2, g.delta1 = delta1, g.delta2 = delta2;
  return g;
}

}  // namespace

void init_loop(py::module_& m) {
  // The pilot block.
  py::class_<Pilot>(m, "Pilot", R"doc(
The pilot block H_e(s) = exp(-T s) / (t_lag s + 1) (Eq. 44) between the real error and the
error the controller sees. delay = T [s] (a whole number of steps of the run's dt), lag = t_lag [s].
Defaults T = 0.2 s, t_lag = 0.1 s (docs/mechanism.md). See docs/pilot.md for the discretisation.)doc")
      .def(py::init([](const NumberArg& delay, const NumberArg& lag) {
             const Pilot pilot{as_number(delay, "delay"), as_number(lag, "lag")};
             validate_pilot(pilot);  // std::invalid_argument -> ValueError
             return pilot;
           }),
           py::arg("delay") = Pilot{}.delay, py::arg("lag") = Pilot{}.lag)
      .def_readonly("delay", &Pilot::delay, "T: transport delay [s].")
      .def_readonly("lag", &Pilot::lag, "t_lag: first-order lag constant [s].")
      .def("__repr__", [](const Pilot& p) {
        char buf[80];
        std::snprintf(buf, sizeof buf, "Pilot(delay=%g, lag=%g)", p.delay, p.lag);
        return std::string(buf);
      });

  // Trajectories.
  py::class_<Trajectory>(m, "Trajectory", "A desired motion u_d(t) with analytic derivatives.")
      .def_static(
          "_piecewise_cubic",
          [](std::vector<double> breaks, std::vector<double> coefficients) {
            try {
              return Trajectory::piecewise_cubic(std::move(breaks), std::move(coefficients));
            } catch (const std::invalid_argument& e) {
              throw py::value_error(e.what());
            }
          },
          py::arg("breaks"), py::arg("coefficients"))
      .def(
          "evaluate",
          [](const Trajectory& t, const py::object& time) -> py::object {
            // Any real scalar (float, int, numpy scalar, 0-d array) or a 1-D array of times.
            if (py::isinstance<py::str>(time) || py::isinstance<py::bool_>(time))
              throw py::type_error("t must be a number or a 1-D array of times, got " +
                                   std::string(py::str(py::type::of(time).attr("__name__"))));
            const py::array arr = as_array_any(time, "t");
            auto ts = py::array_t<double, py::array::c_style | py::array::forcecast>(arr);
            Desired d;
            if (ts.ndim() == 0) {
              const double tt = *ts.data();
              if (!std::isfinite(tt)) throw py::value_error("t must be finite");
              t.evaluate(tt, d);
              return py::make_tuple(vec(d.u), vec(d.u_dot), vec(d.u_ddot));
            }
            if (ts.ndim() != 1) throw py::value_error("t must be a scalar or a 1-D array of times");
            RowsX6 a(ts.size(), 6), b(ts.size(), 6), c(ts.size(), 6);
            for (py::ssize_t i = 0; i < ts.size(); ++i) {
              if (!std::isfinite(ts.data()[i]))
                throw py::value_error("t has a non-finite entry at index " + std::to_string(i));
              t.evaluate(ts.data()[i], d);
              a.row(i) = d.u, b.row(i) = d.u_dot, c.row(i) = d.u_ddot;
            }
            return py::make_tuple(rows6(a), rows6(b), rows6(c));
          },
          py::arg("t"), "(u_d, u_d_dot, u_d_ddot) at time(s) t: (6,) each for a scalar, (n, 6) for an array.")
      .def_property_readonly("name", &Trajectory::name)
      .def_property_readonly("default_t_span", &Trajectory::default_t_span,
                             "4 s for the paths and the twist, 2 s for the step [s].")
      .def_property_readonly("amplitude", &Trajectory::amplitude, "[m or rad]")
      .def_property_readonly("frequency", &Trajectory::frequency, "[rad/s]")
      .def_property_readonly(
          "home", [](const Trajectory& t) { return vec(t.home()); }, "The pose the motion is about.")
      .def("__repr__", [](const Trajectory& t) { return "Trajectory('" + t.name() + "')"; });
  m.def(
      "trajectory",
      [](const NameArg& name_obj, const py::object& amplitude, const py::object& frequency,
         const py::object& home) {
        const std::string name = as_name(name_obj, "name");
        const Vec6 h = home.is_none() ? preset("prototype").params.home_pose : as_vector<6>(home, "home");
        std::optional<double> a, w;
        if (!amplitude.is_none()) a = number(amplitude, "amplitude");
        if (!frequency.is_none()) w = number(frequency, "frequency");
        try {
          return Trajectory::named(name, h, a, w);
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
      },
      py::arg("name"), py::arg("amplitude") = py::none(), py::arg("frequency") = py::none(),
      py::arg("home") = py::none(),
      R"doc(
A scenario of docs/mechanism.md: "path1" (z = z0 + 0.1 sin(pi t)), "path2" (x = 0.01 - 0.01 cos(pi t),
y = 0.01 sin(pi t)), "path3" (theta = pi/36 sin(pi t), phi = pi/36 sin(2 pi t)), "step" (z + 0.05 at
t = 0) or "twist" (psi = 0.2 sin(pi t)), about `home` (default u0). amplitude [m or rad] and
frequency [rad/s] override the scenario's.)doc");

  // Controllers.
  py::class_<Controller>(m, "Controller", "A computed-torque controller (CTC or NCT) with its own model.")
      .def(py::init([](const Platform& model, const std::string& kind, const py::object& kv,
                       const py::object& kp, double alpha1, double alpha2, double delta1, double delta2) {
             try {
               return Controller(model, make_gains(kind, kv, kp, alpha1, alpha2, delta1, delta2));
             } catch (const InvalidParameter& e) {
               throw py::value_error(e.what());
             }
           }),
           py::arg("model"), py::arg("kind"), py::arg("kv"), py::arg("kp"), py::arg("alpha1") = 1.0,
           py::arg("alpha2") = 1.0, py::arg("delta1") = 1.0, py::arg("delta2") = 1.0)
      .def(py::init([](const Platform& model, const std::string& kind, const py::object& kv,
                       const py::object& kp, double alpha1, double alpha2, double delta1, double delta2,
                       const Adaptation& adaptation) {
             try {
               return Controller(model, make_gains(kind, kv, kp, alpha1, alpha2, delta1, delta2), adaptation);
             } catch (const InvalidParameter& e) {
               throw py::value_error(e.what());
             }
           }),
           py::arg("model"), py::arg("kind"), py::arg("kv"), py::arg("kp"), py::arg("alpha1"),
           py::arg("alpha2"), py::arg("delta1"), py::arg("delta2"), py::arg("adaptation"),
           "With an augmentation for unknown payloads (docs/adaptive.md).")
      .def_property_readonly("kind",
                             [](const Controller& c) {
                               return controller_name({c.gains().kind, c.adaptation().kind});
                             })
      .def_property_readonly(
          "adaptation", [](const Controller& c) { return c.adaptation(); },
          "A copy of the augmentation's parameters (kind 'none' for CTC and NCT).")
      .def_property_readonly(
          "model", [](const Controller& c) { return Platform(c.model()); },
          "A copy of the controller's model.")
      .def_property_readonly("kv", [](const Controller& c) { return vec(c.gains().kv); })
      .def_property_readonly("kp", [](const Controller& c) { return vec(c.gains().kp); })
      .def_property_readonly("alpha1", [](const Controller& c) { return c.gains().alpha1; })
      .def_property_readonly("alpha2", [](const Controller& c) { return c.gains().alpha2; })
      .def_property_readonly("delta1", [](const Controller& c) { return c.gains().delta1; })
      .def_property_readonly("delta2", [](const Controller& c) { return c.gains().delta2; })
      .def_property_readonly(
          "genes",
          [](const Controller& c) {
            const int G0 = gene_count(c.gains().kind);
            py::array_t<double> a(G0 + adaptation_gene_count(c.adaptation().kind));
            genes_from_gains(c.gains(), a.mutable_data());
            genes_from_adaptation(c.adaptation(), a.mutable_data() + G0);
            return a;
          },
          "The gains in gene order (docs/mechanism.md): (12,) for CTC, (16,) for NCT, then an augmentation's "
          "genes.")
      .def(
          "torque",
          [](const Controller& c, const py::object& u, const py::object& u_dot, const py::object& u_d,
             const py::object& u_d_dot, const py::object& u_d_ddot) {
            const Desired desired{as_vector<6>(u_d, "u_d"), as_vector<6>(u_d_dot, "u_d_dot"),
                                  as_vector<6>(u_d_ddot, "u_d_ddot")};
            Vec6 tau;
            const ControlStatus st =
                c.torque(as_vector<6>(u, "u"), as_vector<6>(u_dot, "u_dot"), desired, tau);
            if (st == ControlStatus::workspace)
              raise(errors().workspace, "pose u is outside the controller model's workspace");
            if (st == ControlStatus::singular)
              raise(errors().singular, "the controller's model is singular at u");
            return vec(tau);
          },
          py::arg("u"), py::arg("u_dot"), py::arg("u_d"), py::arg("u_d_dot"), py::arg("u_d_ddot"),
          "One evaluation of the law (Eq. 27 or 32): crank torques (6,) [N m] at the measured state, with no "
          "pilot.");
  m.def(
      "gene_names",
      [](const std::string& kind) {
        ControllerSpec spec;
        try {
          spec = controller_spec(kind);
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
        std::vector<std::string> names;
        for (int i = 0; i < gene_count(spec.kind); ++i) names.push_back(gene_name(spec.kind, i));
        for (int i = 0; i < adaptation_gene_count(spec.augmentation); ++i)
          names.push_back(adaptation_gene_name(spec.augmentation, i));
        return names;
      },
      py::arg("kind"),
      "Names of the genes of 'ctc' (12), 'nct' (16) or an augmented controller (docs/adaptive.md), in "
      "order.");
  m.def(
      "cost_weights", [](const Platform& p) { return vec(cost_weights(p)); }, py::arg("platform"),
      "The weights w_n of Eq. 39: [1, 1, 1, r, r, r] with r the platform radius [m].");
  m.def(
      "loop_defaults",
      [] {
        const LoopSettings s;
        py::dict d;
        d["t_span"] = s.t_span;
        d["dt"] = s.dt;
        d["hold"] = s.hold;
        d["error_bound"] = s.error_bound;
        d["max_series_bytes"] = s.max_series_bytes;
        return d;
      },
      "The closed loop's defaults (LoopSettings): t_span [s], dt [s], hold, error_bound [m], "
      "max_series_bytes.");

  // Runs.
  m.def(
      "_simulate",
      [](const Platform& plant, const Controller& controller, const Trajectory& trajectory,
         const py::object& t_span, const py::object& dt, const py::object& pilot, const py::object& start,
         bool hold, const py::object& torque_limit, const py::object& error_bound, const py::object& weights,
         const py::object& max_series_bytes) {
        LoopSettings s = settings_from(plant, trajectory, t_span, dt, pilot, start, hold, torque_limit,
                                       error_bound, weights);
        if (!max_series_bytes.is_none()) s.max_series_bytes = number(max_series_bytes, "max_series_bytes");
        try {
          validate_series(s, estimate_count(controller.adaptation().kind));  // before allocating anything
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
        // The run works on a snapshot: another Python thread may change the objects meanwhile.
        const Platform plant_copy = plant;
        const Controller controller_copy = controller;
        const Trajectory trajectory_copy = trajectory;
        auto series = std::make_unique<Series>();
        std::string message;
        Metrics met;
        {
          py::gil_scoped_release release;
          met = simulate(plant_copy, controller_copy, trajectory_copy, s, series.get(), &message);
        }
        py::dict d = metrics_dict(met);
        d["message"] = message;
        // The arrays view the series in place (no second copy); the capsule owns it.
        Series* owned = series.release();
        const py::capsule owner(owned, [](void* p) { delete static_cast<Series*>(p); });
        d["t"] = py::array_t<double>({static_cast<py::ssize_t>(owned->t.size())}, owned->t.data(), owner);
        const std::pair<const char*, RowsX6*> columns[] = {{"u", &owned->u},
                                                           {"u_dot", &owned->u_dot},
                                                           {"u_ddot", &owned->u_ddot},
                                                           {"u_d", &owned->u_d},
                                                           {"u_d_dot", &owned->u_d_dot},
                                                           {"u_d_ddot", &owned->u_d_ddot},
                                                           {"e_pilot", &owned->e_pilot},
                                                           {"e_pilot_dot", &owned->e_pilot_dot},
                                                           {"tau", &owned->tau},
                                                           {"beta", &owned->beta}};
        for (const auto& [name, rows] : columns)
          d[name] = py::array_t<double>({static_cast<py::ssize_t>(rows->rows()), static_cast<py::ssize_t>(6)},
                                        rows->data(), owner);
        d["estimates"] = py::array_t<double>({static_cast<py::ssize_t>(owned->estimates.rows()),
                                              static_cast<py::ssize_t>(owned->estimates.cols())},
                                             owned->estimates.data(), owner);
        d["t_span"] = s.t_span;
        d["dt"] = s.dt;
        return d;
      },
      py::arg("plant"), py::arg("controller"), py::arg("trajectory"), py::arg("t_span"), py::arg("dt"),
      py::arg("pilot"), py::arg("start"), py::arg("hold"), py::arg("torque_limit"), py::arg("error_bound"),
      py::arg("weights"), py::arg("max_series_bytes") = py::none());

  m.def(
      "_simulate_batch",
      [](const Platform& plant, const Platform& model, const std::string& kind, const Trajectory& traj,
         const py::object& genes_obj, const py::object& t_span, const py::object& dt, const py::object& pilot,
         const py::object& start, bool hold, int threads, const py::object& torque_limit,
         const py::object& error_bound, const py::object& weights, const py::object& adaptation, int lanes) {
        ControllerSpec spec;
        try {
          spec = controller_spec(kind);
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
        const ControllerKind k = spec.kind;
        // The augmentation's non-gene parameters: the prototype's, else the core's defaults.
        Adaptation proto = adaptation.is_none() ? Adaptation() : py::cast<Adaptation>(adaptation);
        if (!adaptation.is_none() && proto.kind != spec.augmentation)
          throw py::value_error("adaptation.kind does not match controller '" + kind + "'");
        proto.kind = spec.augmentation;
        const int G = gene_count(k) + adaptation_gene_count(spec.augmentation);
        auto arr = py::array_t<double, py::array::c_style | py::array::forcecast>(genes_obj);
        if (arr.ndim() != 2 || arr.shape(1) != G)
          throw py::value_error("genes must have shape (N, " + std::to_string(G) + ") for '" + kind + "'");
        const LoopSettings s =
            settings_from(plant, traj, t_span, dt, pilot, start, hold, torque_limit, error_bound, weights);
        const int n = static_cast<int>(arr.shape(0));
        // The runs work on a snapshot: another Python thread may change the objects meanwhile.
        const Platform plant_copy = plant, model_copy = model;
        const Trajectory traj_copy = traj;
        const std::vector<double> genes(arr.data(), arr.data() + arr.size());
        BatchResult r;
        std::string error;
        {
          py::gil_scoped_release release;
          try {
            r = simulate_batch(plant_copy, model_copy, k, proto, traj_copy, genes.data(), n, s, threads,
                               lanes);
          } catch (const std::invalid_argument& e) {  // InvalidParameter, or a lane width this CPU lacks
            error = e.what();
          }
        }
        if (!error.empty()) throw py::value_error(error);
        py::array_t<double> cost(n), ft(n);
        py::array_t<double> maxe({n, 6}), rmse({n, 6}), tau2({n, 6});
        py::list status;
        for (int i = 0; i < n; ++i) {
          const Metrics& mm = r.runs[i];
          cost.mutable_at(i) = mm.cost;
          ft.mutable_at(i) = mm.status == RunStatus::ok ? NAN : mm.failure_time;
          for (int j = 0; j < 6; ++j) {
            maxe.mutable_at(i, j) = mm.max_error[j];
            rmse.mutable_at(i, j) = mm.rms_error[j];
            tau2.mutable_at(i, j) = mm.torque_squared[j];
          }
          status.append(status_name(mm.status));
        }
        py::dict d;
        d["cost"] = cost;
        d["max_error"] = maxe;
        d["rms_error"] = rmse;
        d["torque_squared"] = tau2;
        d["status"] = status;
        d["failure_time"] = ft;
        return d;
      },
      py::arg("plant"), py::arg("model"), py::arg("kind"), py::arg("trajectory"), py::arg("genes"),
      py::arg("t_span"), py::arg("dt"), py::arg("pilot"), py::arg("start"), py::arg("hold"),
      py::arg("threads"), py::arg("torque_limit"), py::arg("error_bound"), py::arg("weights"),
      py::arg("adaptation") = py::none(), py::arg("lanes") = kLanesBest);
  m.def(
      "simd_info",
      [] {
        py::dict d;
        py::list widths;
        for (int w : {2, 4, 8})
          if (lane_width_supported(w)) widths.append(w);
        d["lane_width"] = best_lane_width();
        d["lane_isa"] = lane_isa(best_lane_width());
        d["lane_widths"] = widths;
        d["build_isa"] = build_isa();
        return d;
      },
      "Which SIMD path simulate_batch takes on this CPU: lane_width (8, 4 or 2) and lane_isa\n"
      "('avx512f', 'avx2+fma', 'sse2') of the default lanes, every lane width this CPU runs\n"
      "(lane_widths; pass one as lanes= to _simulate_batch, or 0 for the scalar loop), and the\n"
      "instruction set the rest of the core was built for (build_isa; 'sse2' for a portable build).");
}

}  // namespace hexapilot::bindings
