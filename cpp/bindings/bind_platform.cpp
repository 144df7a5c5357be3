// Python binding of Platform: parameters as validated attributes, kinematics and dynamics.
#include <cstdio>
#include <functional>
#include <map>
#include <type_traits>

#include "common.hpp"
#include "hexapilot/dynamics.hpp"
#include "hexapilot/kinematics.hpp"
#include "hexapilot/preset.hpp"

namespace hexapilot::bindings {

namespace {

// numpy arrays handed out for parameters are read-only: writing into a copy would change nothing.
py::array frozen(py::array a) {
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

py::array legs3(const std::array<Vec3, kLegs>& v) {
  py::array_t<double> a({kLegs, 3});
  auto r = a.mutable_unchecked<2>();
  for (int n = 0; n < kLegs; ++n)
    for (int i = 0; i < 3; ++i) r(n, i) = v[n][i];
  return frozen(a);
}

template <typename Derived>
py::array matrix(const Eigen::MatrixBase<Derived>& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto r = a.mutable_unchecked<2>();
  for (int i = 0; i < m.rows(); ++i)
    for (int j = 0; j < m.cols(); ++j) r(i, j) = m(i, j);
  return a;
}

template <typename Derived>
py::array vector(const Eigen::MatrixBase<Derived>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  auto r = a.mutable_unchecked<1>();
  for (int i = 0; i < v.size(); ++i) r(i) = v[i];
  return a;
}

// A whole parameter set (with limits, in a preset's family) made into a Platform, or
// ParameterError naming the field at fault.
Platform validated(const Preset& preset, const Params& q, const Limits& limits) {
  try {
    return Platform(preset, q, limits);
  } catch (const InvalidParameter& e) {
    raise_parameter(e.what(), e.parameter());
  }
}
Platform validated(const Platform& base, const Params& q) {
  return validated(base.preset(), q, base.limits());
}

const Preset& preset_or_raise(const std::string& name) {
  try {
    return preset(name);
  } catch (const InvalidParameter& e) {
    raise_parameter(e.what(), e.parameter());
  }
}

// Limits' fields by name, for the dict and TOML readers and the Limits attributes.
double& limit_field(Limits& l, const std::string& name) {
  if (name == "crank_angle_min") return l.crank_angle_min;
  if (name == "crank_angle_max") return l.crank_angle_max;
  if (name == "crank_rate_max") return l.crank_rate_max;
  if (name == "torque_max") return l.torque_max;
  if (name == "rod_angle_max") return l.rod_angle_max;
  if (name == "park_margin") return l.park_margin;
  std::string known;
  for (const std::string& n : limit_names()) known += (known.empty() ? "" : ", ") + n;
  raise_parameter("unknown platform limit 'limits." + name + "'; known: " + known, "limits." + name);
}
double limit_value(const Limits& l, const std::string& name) {
  return limit_field(const_cast<Limits&>(l), name);
}

// A platform's limits as Python sees them: the six settable numbers and the park pose they give.
struct LimitsView {
  Limits limits;
  Vec6 park_pose;
};

// `values` (a Limits or a mapping of limit names to numbers) overlaid on `base`.
Limits limits_from(const Limits& base, const py::handle& values) {
  if (py::isinstance<LimitsView>(values)) return py::cast<const LimitsView&>(values).limits;
  if (!py::isinstance(values, py::module_::import("collections.abc").attr("Mapping")))
    throw py::type_error("limits must be a Limits or a mapping of limit names to numbers, got " +
                         std::string(py::str(py::type::of(values).attr("__name__"))));
  Limits l = base;
  for (const auto& [key, value] : py::dict(py::reinterpret_borrow<py::object>(values))) {
    if (!py::isinstance<py::str>(key)) throw py::type_error("limit names must be strings");
    const std::string name = py::cast<std::string>(key);
    double& field = limit_field(l, name);
    try {
      field = as_number(value, "limits." + name);
    } catch (const py::type_error& e) {
      raise_parameter(std::string("platform limit ") + e.what(), "limits." + name);
    }
  }
  return l;
}

// Every parameter's conversion to and from Python, registered with its attribute; the dict and
// TOML readers go through the same setters.
struct Field {
  std::function<py::object(const Params&)> get;
  std::function<void(Params&, const py::object&, const char*)> set;
};
std::map<std::string, Field>& fields() {
  static std::map<std::string, Field> f;
  return f;
}

// Convert one value into q, or ParameterError "platform parameter 'name': ..." naming it.
void set_field(Params& q, const std::string& name, const py::handle& value) {
  const auto it = fields().find(name);
  if (it == fields().end()) {
    std::string known;
    for (const std::string& n : parameter_names()) known += (known.empty() ? "" : ", ") + n;
    raise_parameter("unknown platform parameter '" + name + "'; known: " + known, name);
  }
  try {
    it->second.set(q, py::reinterpret_borrow<py::object>(value), name.c_str());
  } catch (const py::error_already_set& e) {
    if (!e.matches(PyExc_TypeError) && !e.matches(PyExc_ValueError)) throw;
    raise_parameter("platform parameter '" + name + "': " + std::string(py::str(e.value())), name);
  } catch (const py::builtin_exception& e) {
    raise_parameter("platform parameter '" + name + "': " + e.what(), name);
  }
}

// base's parameters with `values` (a mapping of parameter names, "preset" and "limits")
// overlaid, validated once. A "preset" key must name base's preset (a platform's family does not
// change); from_dict starts from the named preset instead when no base is given.
Platform merged(const Platform& base, const py::handle& values) {
  if (!py::isinstance(values, py::module_::import("collections.abc").attr("Mapping")))
    throw py::type_error("values must be a mapping of parameter names to values, got " +
                         std::string(py::str(py::type::of(values).attr("__name__"))));
  Params q = base.params();
  Limits limits = base.limits();
  const py::dict d = py::dict(py::reinterpret_borrow<py::object>(values));
  for (const auto& [key, value] : d) {
    if (!py::isinstance<py::str>(key)) throw py::type_error("parameter names must be strings");
    const std::string name = py::cast<std::string>(key);
    if (name == "preset") {
      if (!py::isinstance<py::str>(value) || py::cast<std::string>(value) != base.preset_name())
        raise_parameter("platform parameter 'preset' is " + std::string(py::repr(value)) +
                            " but the platform is of preset '" + base.preset_name() +
                            "': make it with Platform.preset(name) or from_dict without base",
                        "preset");
    } else if (name == "limits") {
      limits = limits_from(limits, value);
    } else {
      set_field(q, name, value);
    }
  }
  return validated(base.preset(), q, limits);
}

// The Platform a dict describes: its "preset" (default "prototype") with the values overlaid.
Platform from_values(const py::handle& values, const py::object& base) {
  if (!base.is_none()) return merged(py::cast<const Platform&>(base), values);
  std::string name = "prototype";
  if (py::isinstance(values, py::module_::import("collections.abc").attr("Mapping")) &&
      py::reinterpret_borrow<py::object>(values).contains("preset")) {
    const py::object v = py::reinterpret_borrow<py::object>(values)["preset"];
    if (!py::isinstance<py::str>(v))
      raise_parameter(
          "platform parameter 'preset' must be a preset's name (a string), got " + std::string(py::repr(v)),
          "preset");
    name = py::cast<std::string>(v);
  }
  return merged(Platform(preset_or_raise(name)), values);
}

// All parameters as plain Python values (floats and nested lists): "preset", then
// parameter_names() in order, then "limits" ({name: float} in limit_names() order).
py::dict to_dict(const Platform& p) {
  py::dict out;
  out["preset"] = p.preset_name();
  for (const std::string& name : parameter_names()) {
    const py::object v = fields().at(name).get(p.params());
    out[name.c_str()] = py::isinstance<py::array>(v) ? v.attr("tolist")() : py::float_(v);
  }
  py::dict limits;
  for (const std::string& name : limit_names()) limits[name.c_str()] = limit_value(p.limits(), name);
  out["limits"] = limits;
  return out;
}

double as_scalar(const py::handle& v, const char* name) {
  const double x = as_number(v, name);
  if (!std::isfinite(x)) throw py::value_error(std::string(name) + " must be finite");
  return x;
}

Configuration ik_or_raise(const Platform& p, const py::handle& pose, const char* name = "u") {
  const Vec6 u = as_vector<6>(pose, name);
  Configuration c;
  WorkspaceFailure f;
  if (!inverse_kinematics(p, u, c, &f))
    raise(errors().workspace, "pose " + std::string(name) + " is outside the workspace: " + f.message());
  return c;
}

Configuration config_from_q(const Platform& p, const py::handle& q_obj) {
  const Vec24 q = as_vector<24>(q_obj, "q");
  Configuration c;
  configuration_from_coordinates(p, q, c);
  return c;
}

// The reduced model at (u, u_dot), the core's failure turned into the matching Python exception.
ReducedDynamics dynamics_or_raise(const Platform& p, const py::handle& u, const Vec6& u_dot) {
  StateDynamics s;
  const DynamicsStatus st = dynamics_at(p, as_vector<6>(u, "u"), u_dot, s);
  if (st == DynamicsStatus::workspace) raise(errors().workspace, "pose u is " + s.message());
  if (st != DynamicsStatus::ok) raise(errors().singular, s.message(), s.condition);
  return s.dyn;
}

// Register a parameter as a validated attribute (and in fields() for the dict and TOML readers).
template <typename Get, typename Set>
void param(py::class_<Platform>& cls, const char* name, Get get, Set set, const char* doc) {
  fields()[name] = Field{[get](const Params& q) -> py::object {
                           auto v = get(q);
                           if constexpr (std::is_base_of_v<py::handle, decltype(v)>)
                             return std::move(v);
                           else
                             return py::float_(v);
                         },
                         set};
  cls.def_property(
      name, [get](const Platform& p) { return get(p.params()); },
      [set, name](Platform& p, const py::object& v) {
        Params q = p.params();
        set(q, v, name);  // TypeError / ValueError naming the attribute
        p = validated(p, q);
      },
      doc);
}

void set_legs3(std::array<Vec3, kLegs>& dst, const py::handle& v, const char* name) {
  auto a = as_array(v, name, {kLegs, 3}).unchecked<2>();
  for (int n = 0; n < kLegs; ++n) dst[n] = Vec3(a(n, 0), a(n, 1), a(n, 2));
}

}  // namespace

void init_platform(py::module_& m) {
  py::class_<LimitsView>(m, "Limits", R"doc(
A platform's operating limits (docs/mechanism.md, "Limits"), read-only: change them with
``platform.limits = {"torque_max": 3.0}`` (a mapping overlaid on the current limits, or another
platform's ``Limits``), validated against the mechanism like every parameter.

Attributes
----------
crank_angle_min, crank_angle_max : float [rad]
    The crank angle beta_n's stops (+beta turns the crank tip down; the lower stop is the max).
crank_rate_max : float [rad/s]
    Largest |beta_dot_n|.
torque_max : float [N m]
    Largest |tau_n|.
rod_angle_max : float [rad]
    Largest misalignment of either rod end from its direction at home_pose, measured in the body
    the joint is fixed to (the crank below, the platform above).
park_margin : float [rad]
    The park pose has every crank this far above the lower stop.
park_pose : ndarray (6,) [m, rad]
    Derived: forward kinematics with every beta_n = crank_angle_max - park_margin.)doc")
      .def_property_readonly_static(
          "names", [](py::object) { return limit_names(); }, "Names of the settable limits, in order.")
      .def_property_readonly("crank_angle_min", [](const LimitsView& v) { return v.limits.crank_angle_min; })
      .def_property_readonly("crank_angle_max", [](const LimitsView& v) { return v.limits.crank_angle_max; })
      .def_property_readonly("crank_rate_max", [](const LimitsView& v) { return v.limits.crank_rate_max; })
      .def_property_readonly("torque_max", [](const LimitsView& v) { return v.limits.torque_max; })
      .def_property_readonly("rod_angle_max", [](const LimitsView& v) { return v.limits.rod_angle_max; })
      .def_property_readonly("park_margin", [](const LimitsView& v) { return v.limits.park_margin; })
      .def_property_readonly("park_pose", [](const LimitsView& v) { return frozen(vector(v.park_pose)); })
      .def(
          "to_dict",
          [](const LimitsView& v) {
            py::dict d;
            for (const std::string& name : limit_names()) d[name.c_str()] = limit_value(v.limits, name);
            return d;
          },
          "The settable limits as {name: float} (SI units), in the order of ``Limits.names``.")
      .def("__repr__", [](const LimitsView& v) {
        std::string s = "Limits(";
        for (const std::string& name : limit_names())
          s += (s.size() > 7 ? ", " : "") + name + "=" +
               std::string(py::str(py::float_(limit_value(v.limits, name))));
        return s + ")";
      });

  py::class_<LegMargins>(m, "LegMargins", R"doc(
Each leg's use of its limits at one state (``Platform.leg_margins``): (6,) arrays over the legs
of fractions of the limit, 0 at home at rest and 1 at the limit.

Attributes
----------
crank_angle : ndarray (6,)
    The share of the travel from the home crank angle to the stop on the side the crank moved to.
crank_rate : ndarray (6,)
    |beta_dot| / crank_rate_max.
rod_angle_crank, rod_angle_platform : ndarray (6,)
    The lower (crank) and upper (platform) rod end's misalignment / rod_angle_max.
torque : ndarray (6,)
    |tau| / torque_max.
worst : ndarray (6,)
    Per leg, the largest of the five.)doc")
      .def_property_readonly("crank_angle", [](const LegMargins& g) { return vector(g.crank_angle); })
      .def_property_readonly("crank_rate", [](const LegMargins& g) { return vector(g.crank_rate); })
      .def_property_readonly("rod_angle_crank", [](const LegMargins& g) { return vector(g.rod_angle_crank); })
      .def_property_readonly("rod_angle_platform",
                             [](const LegMargins& g) { return vector(g.rod_angle_platform); })
      .def_property_readonly("torque", [](const LegMargins& g) { return vector(g.torque); })
      .def_property_readonly("worst", [](const LegMargins& g) { return vector(g.worst()); })
      .def("__repr__", [](const LegMargins& g) {
        char buf[120];
        std::snprintf(buf, sizeof buf, "LegMargins(worst=%.3g on leg %d)", g.worst().maxCoeff(), [&] {
          int i;
          g.worst().maxCoeff(&i);
          return i + 1;
        }());
        return std::string(buf);
      });

  py::class_<Platform> cls(m, "Platform", R"doc(
The 6-RSU platform: parameters, limits, kinematics and reduced Lagrangian dynamics.

``Platform()`` is the "prototype" preset; ``Platform.preset(name)`` makes any preset
(docs/mechanism.md). A platform keeps its preset's name (``preset_name``) whatever parameter
is changed, through copies, dicts and TOML: the preset's washout and controller defaults go
with it. Every parameter is an attribute; assigning one validates the whole mechanism (with
its limits) first and leaves the Platform unchanged if the new value is rejected
(ParameterError, a ValueError naming the field). Array attributes are returned read-only:
assign a whole new array to change them. Units are SI (m, kg, s, rad).)doc");
  cls.def(py::init<>(), "The \"prototype\" preset.")
      .def_static(
          "preset", [](const NameArg& name) { return Platform(preset_or_raise(as_name(name, "name"))); },
          py::arg("name"),
          R"doc(
A named platform (docs/mechanism.md, "Presets").

Parameters
----------
name : str
    One of ``Platform.preset_names``: ``"prototype"`` (the paper's reduced-scale mechanism,
    also ``Platform()``) or ``"full_scale"`` (a rotary 6-RSU sized to carry a cockpit and a
    pilot: every length x4, a 750 kg payload).

Returns
-------
Platform

Raises
------
ParameterError
    (a ValueError) for an unknown name; the message names it and lists the known ones.)doc")
      .def_property_readonly_static(
          "preset_names", [](py::object) { return preset_names(); },
          "Names of the presets accepted by :meth:`preset`.")
      .def_property_readonly("preset_name", &Platform::preset_name,
                             "The preset this platform was made from (kept when a parameter changes).")
      .def_property(
          "limits",
          [](const Platform& p) {
            return LimitsView{p.limits(), p.park_pose()};
          },
          [](Platform& p, const py::object& v) {
            p = validated(p.preset(), p.params(), limits_from(p.limits(), v));
          },
          "The operating limits (:class:`Limits`); assign a mapping of limit names or a Limits to change "
          "them.")
      .def(
          "leg_margins",
          [](const Platform& p, const py::object& u, const py::object& tau, const py::object& u_dot) {
            const Vec6 pose = as_vector<6>(u, "u"), torque = as_vector<6>(tau, "tau");
            const Vec6 rate = u_dot.is_none() ? Vec6::Zero() : as_vector<6>(u_dot, "u_dot");
            LegMargins g;
            WorkspaceFailure f;
            if (!leg_margins(p, pose, rate, torque, g, &f))
              raise(errors().workspace, "pose u is outside the workspace: " + f.message());
            return g;
          },
          py::arg("u"), py::arg("tau"), py::arg("u_dot") = py::none(), R"doc(
Each leg's use of its limits at pose u (6,) [m, rad] with crank torques tau (6,) [N m] and
velocity u_dot (6,) [m/s, rad/s] (default at rest): a :class:`LegMargins` of fractions of
``limits`` (1 = at the limit). Raises WorkspaceError outside the workspace.)doc")
      .def(
          "copy", [](const Platform& p) { return Platform(p); }, "An independent copy.")
      .def("__copy__", [](const Platform& p) { return Platform(p); })
      .def("__deepcopy__", [](const Platform& p, py::dict) { return Platform(p); })
      .def_property_readonly_static(
          "parameter_names", [](py::object) { return parameter_names(); },
          "Names of all parameters, in declaration order.")
      .def_property_readonly(
          "radius", &Platform::radius,
          "Mean radius of the platform joints [m]: the length that turns angles into metres.");

  param(
      cls, "base_joints", [](const Params& q) { return legs3(q.base_joints); },
      [](Params& q, const py::object& v, const char* n) { set_legs3(q.base_joints, v, n); },
      "(6, 3) base revolute joints b_n, inertial frame [m].");
  param(
      cls, "crank_axis_angles",
      [](const Params& q) { return frozen(vector(Eigen::Map<const Vec6>(q.crank_axis_angles.data()))); },
      [](Params& q, const py::object& v, const char* n) {
        const Vec6 a = as_vector<6>(v, n);
        for (int i = 0; i < kLegs; ++i) q.crank_axis_angles[i] = a[i];
      },
      "(6,) alpha_n: polar angle of each crank's vertical swing plane (Eq. 11) [rad].");
  param(
      cls, "platform_joints", [](const Params& q) { return legs3(q.platform_joints); },
      [](Params& q, const py::object& v, const char* n) { set_legs3(q.platform_joints, v, n); },
      "(6, 3) platform joints p_n, body frame [m].");
#define HEXAPILOT_SCALAR(field, doc)                        \
  param(                                                    \
      cls, #field, [](const Params& q) { return q.field; }, \
      [](Params& q, const py::object& v, const char* n) { q.field = as_scalar(v, n); }, doc)
#define HEXAPILOT_VECTOR(field, N, doc)                                     \
  param(                                                                    \
      cls, #field, [](const Params& q) { return frozen(vector(q.field)); }, \
      [](Params& q, const py::object& v, const char* n) { q.field = as_vector<N>(v, n); }, doc)
  HEXAPILOT_SCALAR(crank_length, "l: crank (bottom link) length [m].");
  HEXAPILOT_SCALAR(crank_mass, "m: crank mass [kg].");
  HEXAPILOT_SCALAR(crank_com, "Crank centre of mass, distance from its joint along the link [m].");
  HEXAPILOT_VECTOR(crank_inertia, 3, "(3,) crank principal inertia about its COM, link frame [kg m^2].");
  HEXAPILOT_SCALAR(rod_length, "l': rod (upper link) length [m].");
  HEXAPILOT_SCALAR(rod_mass, "m': rod mass [kg].");
  HEXAPILOT_SCALAR(rod_com, "Rod centre of mass, distance from the crank tip along the rod [m].");
  HEXAPILOT_VECTOR(rod_inertia, 3, "(3,) rod principal inertia about its COM, link frame [kg m^2].");
  HEXAPILOT_SCALAR(platform_mass, "m_p: platform mass [kg].");
  HEXAPILOT_VECTOR(platform_com, 3, "(3,) platform centre of mass, body frame [m].");
  HEXAPILOT_SCALAR(gravity, "g: gravity along -Z [m/s^2].");
  HEXAPILOT_VECTOR(home_pose, 6, "(6,) home pose u0 [m, rad].");
  HEXAPILOT_SCALAR(condition_limit, "Condition number above which A_vn or scaled Bbar counts as singular.");
#undef HEXAPILOT_SCALAR
#undef HEXAPILOT_VECTOR
  param(
      cls, "platform_inertia", [](const Params& q) { return frozen(matrix(q.platform_inertia)); },
      [](Params& q, const py::object& v, const char* n) {
        auto a = as_array(v, n, {3, 3}).unchecked<2>();
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) q.platform_inertia(i, j) = a(i, j);
      },
      "(3, 3) platform inertia about its COM, body frame (Eq. A6) [kg m^2].");

  // Every field registered, and no other: parameter_names() is the one list.
  for (const std::string& name : parameter_names())
    if (!fields().count(name)) throw std::logic_error("parameter " + name + " has no binding");
  if (fields().size() != parameter_names().size()) throw std::logic_error("a bound parameter is unnamed");

  // Whole parameter sets: dicts and TOML files.
  cls.def_static(
      "from_dict", [](const py::object& values, const py::object& base) { return from_values(values, base); },
      py::arg("values"), py::arg("base") = py::none(), R"doc(
A Platform: ``base`` (default the preset ``values["preset"]`` names, else "prototype") with
``values`` overlaid.

Parameters
----------
values : Mapping[str, object]
    Parameter names (``Platform.parameter_names``) to values, SI units and shapes of the
    attributes; ``"preset"``: a preset's name (with ``base``, it must be base's);
    ``"limits"``: a mapping of limit names (``Limits.names``) to numbers. Coupled values
    (every length and the home height, say) are validated together.
base : Platform, optional
    The parameters, limits and preset not in ``values``; it is not changed.

Returns
-------
Platform
    A new Platform; the merged set is validated once, as a whole.

Raises
------
ParameterError
    (a ValueError) for an unknown name, a value of the wrong type or shape, or a set that
    cannot describe a working mechanism; ``.parameter`` names the one at fault.)doc");
  cls.def(
      "update", [](Platform& p, const py::object& values) { p = merged(p, values); }, py::arg("values"),
      R"doc(
Overlay ``values`` (a mapping of parameter names, as in :meth:`from_dict`) on this Platform.

The merged set is validated once, as a whole; on ParameterError the Platform is unchanged.)doc");
  cls.def("to_dict", &to_dict, R"doc(
Everything as plain Python values, SI units: ``"preset"`` (its name), every parameter
(float or nested list, in the order of ``Platform.parameter_names``), then ``"limits"``
({name: float}, ``Limits.names``). ``Platform.from_dict(p.to_dict())`` equals ``p``.)doc");
  cls.def(
      "to_toml",
      [](const Platform& p, const py::object& path) {
        // TOML is text at the edge: Python's tomli_w writes it, the core never sees it.
        const py::object pathlib_path = py::module_::import("pathlib").attr("Path")(path);
        py::dict doc;
        doc["platform"] = to_dict(p);
        pathlib_path.attr("write_text")(py::module_::import("tomli_w").attr("dumps")(doc));
        return pathlib_path;
      },
      py::arg("path"), R"doc(
Write the platform to a TOML file as one ``[platform]`` table (:meth:`to_dict`: its preset's
name, every parameter and a ``[platform.limits]`` table; SI units).

Parameters
----------
path : str or os.PathLike
    The file to write (overwritten).

Returns
-------
pathlib.Path
    ``path``.)doc");
  cls.def_static(
      "from_toml",
      [](const py::object& path) {
        // Python's tomllib parses the text at the edge; the values go through from_dict.
        const py::object pathlib_path = py::module_::import("pathlib").attr("Path")(path);
        const py::object data =
            py::module_::import("tomllib").attr("loads")(pathlib_path.attr("read_text")());
        const py::list keys = py::list(data);
        if (py::len(keys) != 1 || !data.contains("platform"))
          throw py::value_error(std::string(py::str(path)) + ": expected a single [platform] table, got " +
                                std::string(py::str(py::module_::import("builtins").attr("sorted")(keys))));
        return from_values(data["platform"], py::none());
      },
      py::arg("path"), R"doc(
A Platform from a TOML file written by :meth:`to_toml` (or any subset of its keys): the
preset its ``preset`` key names (default "prototype") with the file's ``[platform]`` table
overlaid and validated as a whole, as :meth:`from_dict` without ``base``.

Parameters
----------
path : str or os.PathLike

Returns
-------
Platform

Raises
------
ValueError
    When the file holds anything but one ``[platform]`` table; ParameterError (a ValueError)
    for an unknown or invalid parameter, as :meth:`from_dict`.)doc");

  // Kinematics.
  cls.def(
      "inverse_kinematics",
      [](const Platform& p, const py::object& u) { return vector(coordinates(ik_or_raise(p, u))); },
      py::arg("u"), R"doc(
Closed-form inverse kinematics (Eqs. 10-17).

Parameters: u (6,) pose [X, Y, Z (m), theta, phi, psi (rad)].
Returns q (24,): [u | beta_1..6 | gamma_1..6 | lambda_1..6] (Eq. 9).
Raises WorkspaceError naming the leg(s) that cannot close and by how much.)doc");
  cls.def(
      "loop_closure",
      [](const Platform& p, const py::object& q) { return vector(loop_closure(p, config_from_q(p, q))); },
      py::arg("q"), "f(q) (18,): the loop closures of Eq. 8, 3 per leg, zero on the manifold [m].");
  cls.def(
      "constraint_jacobian",
      [](const Platform& p, const py::object& q) { return matrix(constraint_jacobian(config_from_q(p, q))); },
      py::arg("q"), "A = df/dq (18, 24), Eq. 18, analytic; columns in the order of q.");
  cls.def(
      "forward_kinematics",
      [](const Platform& p, const py::object& beta, const py::object& guess, int max_iterations,
         double tolerance) {
        const Vec6 b = as_vector<6>(beta, "beta");
        const Vec6 g = guess.is_none() ? p.params().home_pose : as_vector<6>(guess, "guess");
        const ForwardKinematicsResult r = forward_kinematics(p, b, g, max_iterations, tolerance);
        if (!r.converged) raise(errors().forward_kinematics, r.message);
        return vector(r.u);
      },
      py::arg("beta"), py::arg("guess") = py::none(), py::arg("max_iterations") = 50,
      py::arg("tolerance") = 1e-13,
      R"doc(
Forward kinematics: the pose u (6,) whose crank angles are beta (6,) [rad].

Newton-Raphson on the 18 loop closures in (u, gamma, lambda) with Jacobian [A_u A_v2]
(Eq. 19), warm-started at `guess` (default: the home pose). Raises ForwardKinematicsError
when it does not converge to `tolerance` [m] in `max_iterations`, or lands on another branch.)doc");
  cls.def(
      "crank_jacobian",
      [](const Platform& p, const py::object& u) {
        return matrix(crank_jacobian(dynamics_or_raise(p, u, Vec6::Zero())));
      },
      py::arg("u"), "J_beta = d beta / d u (6, 6) at pose u; Bbar is its transpose.");
  cls.def(
      "dependent_rates",
      [](const Platform& p, const py::object& u, const py::object& u_dot) {
        return vector(dependent_rates(dynamics_or_raise(p, u, as_vector<6>(u_dot, "u_dot"))));
      },
      py::arg("u"), py::arg("u_dot"),
      "V_dot = -A_v^-1 A_u u_dot (18,), Eq. 20: [beta_dot 1..6 | gamma_dot 1..6 | lambda_dot 1..6] [rad/s].");
  cls.def(
      "condition_numbers",
      [](const Platform& p, const py::object& u) {
        const Configuration c = ik_or_raise(p, u);
        ReducedDynamics d;
        reduced_dynamics(p, c, Vec6::Zero(), d);
        return py::make_tuple(vector(leg_conditions(d)), bbar_condition(p, d.Bbar));
      },
      py::arg("u"),
      "(leg_conditions (6,), bbar_condition): Frobenius condition of each A_vn, and the 2-norm condition of "
      "Bbar with its angle rows scaled by the platform radius. Does not raise on singularity.");

  // Dynamics.
  cls.def(
      "reduced_dynamics",
      [](const Platform& p, const py::object& u, const py::object& u_dot) {
        const ReducedDynamics d = dynamics_or_raise(p, u, as_vector<6>(u_dot, "u_dot"));
        return py::make_tuple(matrix(d.Mbar), vector(d.hbar), matrix(d.Bbar));
      },
      py::arg("u"), py::arg("u_dot"), R"doc(
The reduced model Mbar u_ddot + hbar = Bbar tau (Eq. 24) at state (u, u_dot).

Returns (Mbar (6, 6) symmetric positive definite, hbar (6,), Bbar (6, 6) = (d beta/d u)^T).
Raises WorkspaceError outside the workspace, SingularConfigurationError (with .condition)
where A_vn or Bbar is nearly singular (condition above `condition_limit`).)doc");
  cls.def(
      "inverse_dynamics",
      [](const Platform& p, const py::object& u, const py::object& u_dot, const py::object& u_ddot) {
        const ReducedDynamics d = dynamics_or_raise(p, u, as_vector<6>(u_dot, "u_dot"));
        return vector(inverse_dynamics(d, as_vector<6>(u_ddot, "u_ddot")));
      },
      py::arg("u"), py::arg("u_dot"), py::arg("u_ddot"),
      "Crank torques tau (6,) [N m] that produce u_ddot at (u, u_dot): Bbar^-1 (Mbar u_ddot + hbar).");
  cls.def(
      "forward_dynamics",
      [](const Platform& p, const py::object& u, const py::object& u_dot, const py::object& tau) {
        const ReducedDynamics d = dynamics_or_raise(p, u, as_vector<6>(u_dot, "u_dot"));
        return vector(forward_dynamics(d, as_vector<6>(tau, "tau")));
      },
      py::arg("u"), py::arg("u_dot"), py::arg("tau"),
      "Task acceleration u_ddot (6,) produced by crank torques tau (6,): Mbar^-1 (Bbar tau - hbar).");
  cls.def(
      "energy",
      [](const Platform& p, const py::object& u, const py::object& u_dot) {
        const Energy e = energy(p, ik_or_raise(p, u), as_vector<6>(u_dot, "u_dot"));
        return py::make_tuple(e.kinetic, e.potential);
      },
      py::arg("u"), py::arg("u_dot"),
      "(T, U) [J]: kinetic energy of all 13 bodies and potential g sum(m z_com), zero at Z = 0 (Eq. 26).");
  cls.def(
      "full_dynamics",
      [](const Platform& p, const py::object& q, const py::object& q_dot) {
        FullDynamics f;
        full_dynamics(p, config_from_q(p, q), as_vector<24>(q_dot, "q_dot"), f);
        return py::make_tuple(matrix(f.M), vector(f.h), matrix(f.B), vector(f.A_dot_q_dot));
      },
      py::arg("q"), py::arg("q_dot"), R"doc(
The unreduced model of Eq. 21 in all 24 coordinates: (M (24, 24), h (24,), B (24, 6),
A_dot q_dot (18,)), so that M q_ddot + h = B tau + A^T rho. For checks and inspection.)doc");
  cls.def("__repr__", [](const Platform& p) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "Platform(preset='%s', platform_mass=%g, crank_length=%g, rod_length=%g, radius=%g)",
                  p.preset_name().c_str(), p.params().platform_mass, p.params().crank_length,
                  p.params().rod_length, p.radius());
    return std::string(buf);
  });
}

// After init_cueing: the record's washout is a ClassicalWashout.
void init_preset(py::module_& m) {
  py::class_<Preset>(m, "Preset", R"doc(
A preset's record (docs/mechanism.md, "Presets"): the defaults that go with a named platform.
``Preset(platform.preset_name)`` looks them up; ``Platform.preset(name)`` makes the platform.

Parameters
----------
name : str
    One of ``Platform.preset_names``.

Attributes
----------
name : str
washout : ClassicalWashout
    The washout's defaults for this platform (a copy; docs/cueing.md, "Defaults per platform").
controller : str
    The kind of the cueing's controller, "ctc" or "nct".
controller_genes : ndarray (12,) or (16,)
    Its gains as genes (``hexapilot.gene_names(controller)``); the controller's model is the plant.

Raises
------
ParameterError
    For an unknown name (``.parameter`` is "preset").)doc")
      .def(py::init([](const NameArg& name) { return preset_or_raise(as_name(name, "name")); }),
           py::arg("name"))
      .def_readonly("name", &Preset::name)
      .def_property_readonly("washout", [](const Preset& r) { return WashoutParams(r.washout); })
      .def_property_readonly(
          "controller", [](const Preset& r) { return r.gains.kind == ControllerKind::ctc ? "ctc" : "nct"; })
      .def_property_readonly("controller_genes",
                             [](const Preset& r) {
                               Eigen::VectorXd g(gene_count(r.gains.kind));
                               genes_from_gains(r.gains, g.data());
                               return vector(g);
                             })
      .def("__repr__", [](const Preset& r) { return "Preset('" + r.name + "')"; });
}

}  // namespace hexapilot::bindings
