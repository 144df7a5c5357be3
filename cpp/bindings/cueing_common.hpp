// Conversions shared by the cueing bindings (bind_cueing.cpp, bind_pipeline.cpp): arrays of rows,
// the workspace ranges, the metrics as a dict. pybind11 only.
#pragma once

#include <algorithm>
#include <string>

#include "common.hpp"
#include "hexapilot/cueing.hpp"

namespace hexapilot::bindings {

using RowsArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// (N, C) float64, C-contiguous, or ValueError naming `name` (rows may be given as `rows`).
inline RowsArray rows_of(const py::handle& obj, const char* name, py::ssize_t cols, py::ssize_t rows = -1) {
  auto a = RowsArray::ensure(obj);
  if (!a || a.ndim() != 2 || a.shape(1) != cols || (rows >= 0 && a.shape(0) != rows))
    throw py::value_error(std::string(name) + " must be an (" + (rows >= 0 ? std::to_string(rows) : "N") +
                          ", " + std::to_string(cols) + ") array of numbers");
  return a;
}

template <class M>
inline py::array array_of(const M& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) a.mutable_at(i, j) = m(i, j);
  return a;
}

template <int N>
inline py::array vec(const Eigen::Matrix<double, N, 1>& v) {
  py::array_t<double> a(N);
  std::copy(v.data(), v.data() + N, a.mutable_data());
  return a;
}

inline py::array pair(const double (&x)[2]) {
  py::array_t<double> a(2);
  a.mutable_at(0) = x[0], a.mutable_at(1) = x[1];
  return a;
}

inline AxisRanges ranges_of(const py::object& obj) {
  auto a = rows_of(obj, "ranges", 2, 6);
  AxisRanges r;
  for (int i = 0; i < 6; ++i) r(i, 0) = a.at(i, 0), r(i, 1) = a.at(i, 1);
  try {
    validate_ranges(r);
  } catch (const std::invalid_argument& e) {
    throw py::value_error(e.what());
  }
  return r;
}

inline py::dict metrics_dict(const CueingMetrics& m) {
  py::dict d;
  d["rms_error"] = vec<6>(m.rms_error);
  d["false_cue_time"] = vec<6>(m.false_cue_time);
  d["correlation"] = vec<6>(m.correlation);
  d["workspace_used"] = vec<6>(m.workspace_used);
  d["peak_torque"] = vec<6>(m.peak_torque);
  d["duration"] = m.duration;
  d["cost"] = m.cost;
  d["samples"] = m.samples;
  return d;
}

}  // namespace hexapilot::bindings
