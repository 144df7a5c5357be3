// Python binding of the classical washout (washout.hpp): its validated parameters and one run over
// a sampled aircraft motion; and the cueing stages after the platform (cueing.hpp, vestibular.hpp)
// over whole series. The runs release the GIL.
#include <algorithm>
#include <iterator>
#include <stdexcept>

#include "common.hpp"
#include "cueing_common.hpp"
#include "hexapilot/vestibular.hpp"
#include "hexapilot/washout.hpp"

namespace hexapilot::bindings {

namespace {

template <int C>
py::array rows(const Eigen::Matrix<double, Eigen::Dynamic, C, Eigen::RowMajor>& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(C)});
  std::copy(m.data(), m.data() + m.size(), a.mutable_data());
  return a;
}

py::array vec3(const Vec3& v) {
  py::array_t<double> a(3);
  std::copy(v.data(), v.data() + 3, a.mutable_data());
  return a;
}

void check(const WashoutParams& w) {
  try {
    validate_washout(w);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
}

// (N, 3) float64 C-contiguous, finite, or an error naming `name`.
py::array_t<double, py::array::c_style | py::array::forcecast> rows3(const py::handle& obj,
                                                                     const char* name) {
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(1) != 3)
    throw py::value_error(std::string(name) + " must be an (N, 3) array of numbers");
  return a;
}

template <int N>
py::tuple state_space(const vestibular::StateSpace<N>& s) {
  py::array_t<double> A({N, N}), B({N, 1}), C({1, N});
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) A.mutable_at(i, j) = s.A(i, j);
    B.mutable_at(i, 0) = s.B[i];
    C.mutable_at(0, i) = s.C[i];
  }
  return py::make_tuple(A, B, C, s.D);
}

// The vestibular models' constants and state-space realisations (vestibular.hpp).
void init_vestibular(py::module_& m) {
  const auto& o = vestibular::kOtolith;
  const auto& c = vestibular::kCanal;
  py::dict oto;
  oto["K"] = o.K, oto["tau_a"] = o.tau_a, oto["tau_L"] = o.tau_L, oto["tau_S"] = o.tau_S;
  m.attr("OTOLITH") = oto;
  py::dict canal;
  canal["T_L"] = py::make_tuple(c.T_L[0], c.T_L[1], c.T_L[2]), canal["T_S"] = c.T_S, canal["T_a"] = c.T_a;
  m.attr("CANAL") = canal;
  py::tuple names(vestibular::kChannels), thresholds(vestibular::kChannels);
  for (int i = 0; i < vestibular::kChannels; ++i)
    names[i] = vestibular::kChannelNames[i], thresholds[i] = vestibular::kThresholds[i];
  m.attr("CHANNELS") = names;
  m.attr("THRESHOLDS") = thresholds;
  m.def(
      "otolith_state_space", [] { return state_space(vestibular::otolith_model()); },
      "The otolith model K (1 + tau_a s) / ((1 + tau_L s)(1 + tau_S s)) as (A (2, 2), B (2, 1), C (1, 2), "
      "D): "
      "x' = A x + B f, perceived = C x + D f (vestibular.hpp).");
  m.def(
      "canal_state_space",
      [](int axis) {
        if (axis < 0 || axis > 2) throw py::value_error("axis must be 0 (roll), 1 (pitch) or 2 (yaw)");
        return state_space(vestibular::canal_model(axis));
      },
      py::arg("axis"),
      "The canal model T_L T_a s^2 / ((1 + T_L s)(1 + T_S s)(1 + T_a s)) of axis 0 (roll), 1 (pitch) or 2 "
      "(yaw) "
      "as (A (3, 3), B (3, 1), C (1, 3), D) (vestibular.hpp).");
}

}  // namespace

void init_cueing(py::module_& m) {
  init_vestibular(m);
  auto cls = py::class_<WashoutParams>(m, "ClassicalWashout", R"doc(
The classical washout's parameters (Reid and Nahon), validated; see docs/cueing.md.

Every parameter is a keyword argument and an attribute; per-axis ones are (3,) arrays over
(x, y, z) for the translational channel and (roll, pitch, yaw) for the rotational one, in the
pilot's frame (x forward, y left, z up). A bad value raises ValueError naming the field, e.g.
"washout.hp_frequency_x must be > 0 rad/s, got -1".

Parameters
----------
force_scale : (3,) [-], >= 0
    Gain on the specific force's deviation from trim, f - g e_z.
force_limit : (3,) [m/s^2], > 0
    Limit of the scaled deviation.
hp_frequency, hp_damping : (3,) [rad/s], [-], > 0
    w_n and zeta of the translational second-order high-pass s^2 / (s^2 + 2 zeta w_n s + w_n^2).
hp_break : (3,) [rad/s], > 0
    w_b of the first-order high-pass s / (s + w_b) that makes the channel third order.
tilt_frequency, tilt_damping : float [rad/s], [-], > 0
    The tilt-coordination low-pass w^2 / (s^2 + 2 zeta w s + w^2) of f_x, f_y.
tilt_limit : float [rad], in (0, pi/2)
    Largest tilt.
tilt_rate_limit : float [rad/s], > 0
    Largest tilt rate (keep it below the roll and pitch thresholds, about 2 deg/s).
tilt_servo_time : float [s], > 0 and >= dt
    Time constant 1/k_r of the critically damped servo that follows the tilt target.
rate_scale : (3,) [-], >= 0; rate_limit : (3,) [rad/s], > 0
    Gain and limit on the angular velocity (roll, pitch, yaw).
rot_frequency, rot_damping : (3,) [rad/s], [-], > 0
    The rotational second-order high-pass of the Euler-angle rates.
)doc");
  cls.def(py::init([](const py::kwargs& kw) {
            WashoutParams w;
            for (auto item : kw) {
              const std::string key = py::cast<std::string>(item.first);
              static const char* const fields[] = {
                  "force_scale",    "force_limit",  "hp_frequency",  "hp_damping",      "hp_break",
                  "tilt_frequency", "tilt_damping", "tilt_limit",    "tilt_rate_limit", "tilt_servo_time",
                  "rate_scale",     "rate_limit",   "rot_frequency", "rot_damping"};
              if (std::find(std::begin(fields), std::end(fields), key) == std::end(fields))
                throw py::type_error("ClassicalWashout got an unknown parameter '" + key + "'");
              py::object self = py::cast(&w, py::return_value_policy::reference);
              self.attr(key.c_str()) = item.second;
            }
            check(w);
            return w;
          }),
          "ClassicalWashout(**parameters): defaults for anything not given.");
  // Each attribute validates the whole set after assignment and restores the old value on error.
  auto vec_field = [&cls](const char* name, Vec3 WashoutParams::*member) {
    cls.def_property(
        name, [member](const WashoutParams& w) { return vec3(w.*member); },
        [member, name](WashoutParams& w, const py::object& value) {
          const Vec3 old = w.*member;
          const std::string field = std::string("washout.") + name;
          // A number stands for the three axes; anything else must be three numbers.
          const bool number =
              PyNumber_Check(value.ptr()) && !py::isinstance<py::str>(value) &&
              !(py::isinstance<py::array>(value) && py::reinterpret_borrow<py::array>(value).ndim() > 0);
          const Vec3 v =
              number ? Vec3::Constant(as_number(value, field)) : as_vector<3>(value, field.c_str());
          w.*member = v;
          try {
            validate_washout(w);
          } catch (const std::invalid_argument& e) {
            w.*member = old;
            throw py::value_error(e.what());
          }
        });
  };
  auto scalar_field = [&cls](const char* name, double WashoutParams::*member) {
    cls.def_property(
        name, [member](const WashoutParams& w) { return w.*member; },
        [member, name](WashoutParams& w, const NumberArg& v) {
          const double value = as_number(v, std::string("washout.") + name);
          const double old = w.*member;
          w.*member = value;
          try {
            validate_washout(w);
          } catch (const std::invalid_argument& e) {
            w.*member = old;
            throw py::value_error(e.what());
          }
        });
  };
  vec_field("force_scale", &WashoutParams::force_scale);
  vec_field("force_limit", &WashoutParams::force_limit);
  vec_field("hp_frequency", &WashoutParams::hp_frequency);
  vec_field("hp_damping", &WashoutParams::hp_damping);
  vec_field("hp_break", &WashoutParams::hp_break);
  scalar_field("tilt_frequency", &WashoutParams::tilt_frequency);
  scalar_field("tilt_damping", &WashoutParams::tilt_damping);
  scalar_field("tilt_limit", &WashoutParams::tilt_limit);
  scalar_field("tilt_rate_limit", &WashoutParams::tilt_rate_limit);
  scalar_field("tilt_servo_time", &WashoutParams::tilt_servo_time);
  vec_field("rate_scale", &WashoutParams::rate_scale);
  vec_field("rate_limit", &WashoutParams::rate_limit);
  vec_field("rot_frequency", &WashoutParams::rot_frequency);
  vec_field("rot_damping", &WashoutParams::rot_damping);

  cls.def_property_readonly_static(
         "parameter_names",
         [](py::object) {
           std::vector<std::string> v(washout_parameter_names().begin(), washout_parameter_names().end());
           return v;
         },
         "Names of the flat parameter vector (32), in order (per-axis fields expanded _x/_y/_z or "
         "_roll/_pitch/_yaw).")
      .def_property_readonly_static(
          "bounds",
          [](py::object) {
            py::array_t<double> b({kWashoutParameters, 2});
            for (int i = 0; i < kWashoutParameters; ++i) {
              double lo, hi;
              bool incl;
              washout_parameter_bounds(i, lo, hi, incl);
              b.mutable_at(i, 0) = lo, b.mutable_at(i, 1) = hi;
            }
            return b;
          },
          "(32, 2) [lower, upper] validity bounds of the flat vector (lower exclusive except for the "
          "scales).")
      .def(
          "to_vector",
          [](const WashoutParams& w) {
            py::array_t<double> a(kWashoutParameters);
            washout_to_vector(w, a.mutable_data());
            return a;
          },
          "The parameters as a flat (32,) vector in parameter_names order.")
      .def_static(
          "from_vector",
          [](const py::object& v) {
            auto a = as_array(v, "vector", {kWashoutParameters});
            WashoutParams w = washout_from_vector(a.data());
            check(w);
            return w;
          },
          py::arg("vector"), "ClassicalWashout from a flat (32,) vector in parameter_names order.")
      .def("copy", [](const WashoutParams& w) { return WashoutParams(w); })
      .def("__copy__", [](const WashoutParams& w) { return WashoutParams(w); })
      .def("__deepcopy__", [](const WashoutParams& w, py::dict) { return WashoutParams(w); })
      .def(py::pickle(
          [](const WashoutParams& w) {
            std::vector<double> v(kWashoutParameters);
            washout_to_vector(w, v.data());
            return py::make_tuple(v);
          },
          [](const py::tuple& t) {
            // A pickle is input like any other: its length and every value are checked.
            if (t.size() != 1)
              throw py::value_error(
                  "ClassicalWashout state: expected a 1-tuple (the parameter vector), got " +
                  std::to_string(t.size()) + " items");
            auto a = as_array(t[0], "ClassicalWashout state", {kWashoutParameters});
            WashoutParams w = washout_from_vector(a.data());
            check(w);
            return w;
          }))
      .def("__repr__", [](const WashoutParams& w) {
        double v[kWashoutParameters];
        washout_to_vector(w, v);
        std::string s = "ClassicalWashout(";
        for (int i = 0; i < kWashoutParameters; ++i)
          s += std::string(i ? ", " : "") + washout_parameter_names()[i] + "=" +
               py::str(py::float_(v[i])).cast<std::string>();
        return s + ")";
      });

  m.def(
      "_washout",
      [](const WashoutParams& washout, const py::object& home, double gravity, double dt,
         const py::object& force, const py::object& rate) {
        const WashoutParams w = washout;  // a snapshot: the run reads it without the GIL
        const Vec6 h = as_vector<6>(home, "home");
        auto f = rows3(force, "specific_force");
        auto r = rows3(rate, "angular_velocity");
        if (f.shape(0) != r.shape(0))
          throw py::value_error("specific_force and angular_velocity must have as many rows");
        WashoutSeries s;
        std::string error;
        {
          py::gil_scoped_release release;
          try {
            run_washout(w, h, gravity, dt, f.data(), r.data(), static_cast<int>(f.shape(0)), s);
          } catch (const std::invalid_argument& e) {
            error = e.what();
          }
        }
        if (!error.empty()) throw py::value_error(error);
        py::dict d;
        d["trajectory"] = washout_trajectory(s, dt);
        d["u"] = rows<6>(s.u);
        d["u_dot"] = rows<6>(s.u_dot);
        d["u_ddot"] = rows<6>(s.u_ddot);
        d["force_scaled"] = rows<3>(s.force_scaled);
        d["tilt_target"] = rows<2>(s.tilt_target);
        d["tilt"] = rows<2>(s.tilt);
        d["tilt_rate"] = rows<2>(s.tilt_rate);
        return d;
      },
      py::arg("washout"), py::arg("home"), py::arg("gravity"), py::arg("dt"), py::arg("specific_force"),
      py::arg("angular_velocity"),
      "Run the washout over samples at t_k = k dt (pilot's frame, (N, 3) each): a dict of the reference "
      "Trajectory "
      "(kind 'sampled'), u, u_dot, u_ddot (N, 6), force_scaled (N, 3), tilt_target, tilt, tilt_rate (N, 2) "
      "as "
      "(pitch theta, roll phi).");
  m.def(
      "_sampled_trajectory",
      [](double dt, const py::object& u, const py::object& u_dot, const py::object& u_ddot) {
        auto conv = [](const py::object& o, const char* name) {
          auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(o);
          if (!a || a.ndim() != 2 || a.shape(1) != 6)
            throw py::value_error(std::string(name) + " must be (N, 6)");
          RowsX6 m(a.shape(0), 6);
          std::copy(a.data(), a.data() + a.size(), m.data());
          return m;
        };
        try {
          return Trajectory::sampled(dt, conv(u, "u"), conv(u_dot, "u_dot"), conv(u_ddot, "u_ddot"));
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
      },
      py::arg("dt"), py::arg("u"), py::arg("u_dot"), py::arg("u_ddot"),
      "A Trajectory of kind 'sampled' (held acceleration between samples t_k = k dt).");

  // The stages after the platform (cueing.hpp, vestibular.hpp), over whole series.
  {
    py::tuple names(kPoseAxes);
    for (int i = 0; i < kPoseAxes; ++i) names[i] = pose_axis_names()[i];
    m.attr("POSE_AXES") = names;
  }
  m.def(
      "workspace_ranges",
      [](const Platform& p, double tolerance) {
        AxisRanges r;
        try {
          r = workspace_ranges(p, tolerance);
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
        return array_of(r);
      },
      py::arg("platform"), py::arg("tolerance") = 1e-4,
      "Pure-axis ranges about home, (6, 2) [lower < 0, upper > 0] per pose axis [m, rad]: bisection on\n"
      "inverse kinematics along each axis of u alone, up to 1 m or 1 rad, to `tolerance`.");
  m.def(
      "head_motion",
      [](const py::object& u, const py::object& u_dot, const py::object& u_ddot, const py::object& head,
         double gravity) {
        auto a = rows_of(u, "u", 6);
        auto b = rows_of(u_dot, "u_dot", 6, a.shape(0));
        auto c = rows_of(u_ddot, "u_ddot", 6, a.shape(0));
        const Vec3 h = as_vector<3>(head, "head");
        std::unique_ptr<HeadMotion> hm;
        try {
          hm = std::make_unique<HeadMotion>(h, gravity);
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
        const py::ssize_t n = a.shape(0);
        py::array_t<double> f({n, py::ssize_t(3)}), w({n, py::ssize_t(3)});
        const double *pa = a.data(), *pb = b.data(), *pc = c.data();
        double *pf = f.mutable_data(), *pw = w.mutable_data();
        {
          py::gil_scoped_release release;
          for (py::ssize_t k = 0; k < n; ++k) {
            Vec6 x, y, z;
            for (int i = 0; i < 6; ++i) x[i] = pa[6 * k + i], y[i] = pb[6 * k + i], z[i] = pc[6 * k + i];
            Vec3 fo, wo;
            hm->evaluate(x, y, z, fo, wo);
            for (int i = 0; i < 3; ++i) pf[3 * k + i] = fo[i], pw[3 * k + i] = wo[i];
          }
        }
        return py::make_tuple(f, w);
      },
      py::arg("u"), py::arg("u_dot"), py::arg("u_ddot"), py::arg("head"), py::arg("gravity"),
      "Specific force and angular velocity at the head, pilot's frame: (N, 3) each (cueing.hpp's "
      "HeadMotion).");
  m.def(
      "perceive",
      [](double dt, const py::object& force, const py::object& rate) {
        auto f = rows_of(force, "specific_force", 3);
        auto r = rows_of(rate, "angular_velocity", 3, f.shape(0));
        std::unique_ptr<vestibular::Perception> per;
        try {
          per = std::make_unique<vestibular::Perception>(dt);
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
        const py::ssize_t n = f.shape(0);
        py::array_t<double> pf({n, py::ssize_t(3)}), pw({n, py::ssize_t(3)});
        const double *a = f.data(), *b = r.data();
        double *x = pf.mutable_data(), *y = pw.mutable_data();
        {
          py::gil_scoped_release release;
          for (py::ssize_t k = 0; k < n; ++k) {
            const Vec3 fk(a[3 * k], a[3 * k + 1], a[3 * k + 2]), wk(b[3 * k], b[3 * k + 1], b[3 * k + 2]);
            if (k == 0) per->reset(fk, wk);
            Vec3 po, qo;
            per->step(fk, wk, po, qo);
            for (int i = 0; i < 3; ++i) x[3 * k + i] = po[i], y[3 * k + i] = qo[i];
          }
        }
        return py::make_tuple(pf, pw);
      },
      py::arg("dt"), py::arg("specific_force"), py::arg("angular_velocity"),
      "The otolith and canal models on (N, 3) series at step dt, from steady state for the first sample\n"
      "(vestibular.hpp's Perception): (perceived_force, perceived_rate), (N, 3) each.");
  m.def(
      "cueing_metrics",
      [](double dt, const py::object& pa, const py::object& ps, const py::object& u, const py::object& home,
         const py::object& ranges, const py::object& tau, bool ok) {
        auto a = rows_of(pa, "perceived_aircraft", 6);
        const py::ssize_t n = a.shape(0);
        auto s = rows_of(ps, "perceived_platform", 6, n);
        auto q = rows_of(u, "u", 6, n);
        auto t = rows_of(tau, "tau", 6, n);
        std::unique_ptr<CueingScore> score;
        try {
          score = std::make_unique<CueingScore>(as_vector<6>(home, "home"), ranges_of(ranges), dt);
        } catch (const std::invalid_argument& e) {
          throw py::value_error(e.what());
        }
        for (py::ssize_t k = 0; k < n; ++k) {
          Vec6 x, y, z, w;
          for (int i = 0; i < 6; ++i)
            x[i] = a.at(k, i), y[i] = s.at(k, i), z[i] = q.at(k, i), w[i] = t.at(k, i);
          score->add(x, y, z, w);
        }
        return metrics_dict(score->result(ok));
      },
      py::arg("dt"), py::arg("perceived_aircraft"), py::arg("perceived_platform"), py::arg("u"),
      py::arg("home"), py::arg("ranges"), py::arg("tau"), py::arg("ok"),
      "The metrics of a run (cueing.hpp's CueingScore) over (N, 6) series at step dt: a dict of rms_error,\n"
      "false_cue_time, correlation, workspace_used, peak_torque (6,), duration, cost, samples.");
}

}  // namespace hexapilot::bindings
