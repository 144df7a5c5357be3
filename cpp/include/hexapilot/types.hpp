// Fixed-size Eigen types used throughout the core (no heap allocation).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace hexapilot {

constexpr int kLegs = 6;  // six RSU legs

using Vec3 = Eigen::Vector3d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec18 = Eigen::Matrix<double, 18, 1>;
using Vec24 = Eigen::Matrix<double, 24, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat36 = Eigen::Matrix<double, 3, 6>;
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Mat18x24 = Eigen::Matrix<double, 18, 24, Eigen::RowMajor>;
using Mat24 = Eigen::Matrix<double, 24, 24, Eigen::RowMajor>;

// Row-major (N, 6) arrays: time or sample axis first, so numpy arrays pass without a copy.
using RowsX6 = Eigen::Matrix<double, Eigen::Dynamic, 6, Eigen::RowMajor>;

// Skew-symmetric matrix [v]x such that [v]x w = v x w.
inline Mat3 skew(const Vec3& v) {
  Mat3 S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

}  // namespace hexapilot
