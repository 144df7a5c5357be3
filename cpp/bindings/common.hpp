// Shared helpers of the bindings: argument conversion with errors that name the argument, and
// the Python exception types. pybind11 appears only in cpp/bindings/.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/typing.h>

#include <stdexcept>
#include <string>

#include "hexapilot/types.hpp"

namespace hexapilot {
struct MpcCounters;
}

namespace hexapilot::bindings {

namespace py = pybind11;

// Exception types created in module.cpp (subclasses of ValueError).
struct Errors {
  py::object workspace;           // WorkspaceError: a pose no leg layout can reach
  py::object singular;            // SingularConfigurationError: .condition holds the number
  py::object forward_kinematics;  // ForwardKinematicsError
  py::object parameter;           // ParameterError: .parameter names the one at fault
};
Errors& errors();

[[noreturn]] void raise(const py::object& type, const std::string& message, double condition = -1.0);
// ParameterError for a refused parameter set, with .parameter (may be "").
[[noreturn]] void raise_parameter(const std::string& message, const std::string& parameter);

// Arguments that any object passes into, for as_number and as_name to check and name (pybind11's
// own conversion answers "incompatible function arguments"); the stub still types them.
using NumberArg = py::typing::Union<double>;
using NameArg = py::typing::Union<std::string>;

// A real number (int or float, never a bool or a string), or TypeError naming `name`.
double as_number(const py::handle& v, const std::string& name);

// A preset's name (a str), or TypeError naming `name`.
std::string as_name(const py::handle& v, const std::string& name);

// A float64 numpy array (C order, any shape) from any array-like of numbers (booleans refused),
// or TypeError naming `name`.
py::array_t<double> as_array_any(const py::handle& obj, const char* name);

// A float64 numpy array of the given shape from any array-like, or TypeError / ValueError that
// names `name`. Non-finite entries are rejected.
py::array_t<double> as_array(const py::handle& obj, const char* name,
                             std::initializer_list<py::ssize_t> shape);

template <int N>
Eigen::Matrix<double, N, 1> as_vector(const py::handle& obj, const char* name) {
  auto a = as_array(obj, name, {N});
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = a.at(i);
  return v;
}

// The model-predictive washout's (bind_mpc.cpp): a refused MPCWashout as ParameterError naming the
// field after "mpc.", and its solve counters as a dict.
[[noreturn]] void refuse_mpc(const std::invalid_argument& e);
py::dict mpc_counters(const MpcCounters& c);

void init_platform(py::module_& m);
void init_loop(py::module_& m);
void init_cueing(py::module_& m);
void init_mpc(py::module_& m);
void init_adaptive(py::module_& m);
void init_preset(py::module_& m);
void init_online(py::module_& m);
void init_pipeline(py::module_& m);

}  // namespace hexapilot::bindings
