// Python binding of the classical washout (washout.hpp): its validated parameters and one run over
// a sampled aircraft motion. The run releases the GIL.
#include <algorithm>
#include <iterator>
#include <stdexcept>

#include "common.hpp"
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

}  // namespace

void init_cueing(py::module_& m) {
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
}

}  // namespace hexapilot::bindings
