// Shared helpers of the bindings: argument conversion with errors that name the argument, and
// the Python exception types. pybind11 appears only in cpp/bindings/.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>

#include "hexapilot/types.hpp"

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

// A float64 numpy array (C order, any shape) from any array-like of numbers, or TypeError naming `name`.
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

void init_platform(py::module_& m);
void init_loop(py::module_& m);
void init_cueing(py::module_& m);
void init_mpc(py::module_& m);
void init_adaptive(py::module_& m);

}  // namespace hexapilot::bindings
