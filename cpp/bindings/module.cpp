// The extension module hexapilot._core: only the module definition and the exception types.
#include "common.hpp"

#include <cmath>

namespace hexapilot::bindings {

Errors& errors() {
  static Errors e;
  return e;
}

void raise(const py::object& type, const std::string& message, double condition) {
  py::object exc = type(message);
  if (condition >= 0.0) exc.attr("condition") = condition;
  PyErr_SetObject(type.ptr(), exc.ptr());
  throw py::error_already_set();
}

void raise_parameter(const std::string& message, const std::string& parameter) {
  py::object exc = errors().parameter(message);
  exc.attr("parameter") = parameter;
  PyErr_SetObject(errors().parameter.ptr(), exc.ptr());
  throw py::error_already_set();
}

double as_number(const py::handle& v, const std::string& name) {
  if (py::isinstance<py::bool_>(v) || py::isinstance(v, py::module_::import("numpy").attr("bool_")) ||
      !PyNumber_Check(v.ptr()) || py::isinstance<py::str>(v))
    throw py::type_error(name + " must be a number, got " +
                         std::string(py::str(py::type::of(v).attr("__name__"))));
  // An array is not a number, not even one of one element (it would stand for any shape).
  if (py::isinstance<py::array>(v) && py::reinterpret_borrow<py::array>(v).ndim() > 0)
    throw py::type_error(name + " must be a number, got an array of shape " +
                         std::string(py::str(v.attr("shape"))));
  try {
    return py::cast<double>(v);
  } catch (const py::cast_error&) {
    throw py::type_error(name + " must be a real number, got " +
                         std::string(py::str(py::type::of(v).attr("__name__"))));
  }
}

std::string as_name(const py::handle& v, const std::string& name) {
  if (!py::isinstance<py::str>(v))
    throw py::type_error(name + " must be a str, got " +
                         std::string(py::str(py::type::of(v).attr("__name__"))));
  return py::cast<std::string>(v);
}

py::array_t<double> as_array_any(const py::handle& obj, const char* name) {
  py::array arr;
  try {
    arr = py::array::ensure(obj, py::array::forcecast);
  } catch (...) {}
  if (arr && arr.dtype().kind() == 'b')
    throw py::type_error(std::string(name) + " must be an array of numbers, got booleans");
  if (!arr || !(py::isinstance<py::array_t<double>>(arr) || arr.dtype().kind() == 'f' ||
                arr.dtype().kind() == 'i' || arr.dtype().kind() == 'u'))
    throw py::type_error(std::string(name) + " must be an array of numbers, got " +
                         std::string(py::str(py::type::of(obj).attr("__name__"))));
  return py::array_t<double, py::array::c_style | py::array::forcecast>(arr);
}

py::array_t<double> as_array(const py::handle& obj, const char* name,
                             std::initializer_list<py::ssize_t> shape) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a(as_array_any(obj, name));
  std::vector<py::ssize_t> want(shape);
  bool ok = a.ndim() == static_cast<py::ssize_t>(want.size());
  for (size_t i = 0; ok && i < want.size(); ++i) ok = a.shape(i) == want[i];
  if (!ok) {
    std::string w = "(", got = "(";
    for (size_t i = 0; i < want.size(); ++i)
      w += std::to_string(want[i]) + (i + 1 < want.size() ? ", " : want.size() == 1 ? ",)" : ")");
    for (py::ssize_t i = 0; i < a.ndim(); ++i)
      got += std::to_string(a.shape(i)) + (i + 1 < a.ndim() ? ", " : a.ndim() == 1 ? ",)" : ")");
    if (a.ndim() == 0) got = "()";
    throw py::value_error(std::string(name) + " must have shape " + w + ", got shape " + got);
  }
  const double* d = a.data();
  for (py::ssize_t i = 0; i < a.size(); ++i)
    if (!std::isfinite(d[i]))
      throw py::value_error(std::string(name) + " has a non-finite entry at flat index " + std::to_string(i));
  return a;
}

}  // namespace hexapilot::bindings

PYBIND11_MODULE(_core, m) {
  namespace py = pybind11;
  using namespace hexapilot::bindings;
  m.doc() = "hexapilot's C++ core: kinematics, reduced dynamics and the closed loop of a 6-RSU platform";
#ifdef HEXAPILOT_VERSION
  m.attr("__version__") = HEXAPILOT_VERSION;
#endif
  py::object value_error = py::reinterpret_borrow<py::object>(PyExc_ValueError);
  py::object type_ctor = py::reinterpret_borrow<py::object>(reinterpret_cast<PyObject*>(&PyType_Type));
  auto make = [&](const char* name, const char* doc) {
    py::dict ns;
    ns["__doc__"] = doc;
    ns["__module__"] = "hexapilot._core";  // re-exported by hexapilot
    py::object t = type_ctor(name, py::make_tuple(value_error), ns);
    m.attr(name) = t;
    return t;
  };
  errors().workspace = make(
      "WorkspaceError",
      "A pose outside the workspace: the message names the leg(s) and by how much the loop fails to close.");
  errors().singular =
      make("SingularConfigurationError",
           "A configuration where A_vn or Bbar is (nearly) singular; .condition holds the condition number.");
  errors().forward_kinematics =
      make("ForwardKinematicsError",
           "Forward kinematics did not converge (or converged to another assembly mode).");
  errors().parameter = make("ParameterError",
                            "A refused parameter set: the message says why; .parameter names the "
                            "parameter at fault (\"\" where no single one is).");
  init_platform(m);
  init_adaptive(m);
  init_loop(m);
  init_cueing(m);
  init_mpc(m);  // before the pipeline, whose constructor takes an MPCWashout
  init_preset(m);
  init_online(m);
  init_pipeline(m);
}
