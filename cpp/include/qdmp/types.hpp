// The Eigen types every part of qdmp shares, and the constants of the maths.
#pragma once

#include <Eigen/Core>

namespace qdmp {

using Quat = Eigen::Matrix<double, 4, 1>;  // [w, x, y, z], scalar first (not Eigen::Quaterniond's coeffs() order)
using Vec3 = Eigen::Matrix<double, 3, 1>;
using Mat3 = Eigen::Matrix<double, 3, 3>;
using Mat43 = Eigen::Matrix<double, 4, 3>;
using Mat34 = Eigen::Matrix<double, 3, 4>;
using QuatStack = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;  // one [w, x, y, z] a row
using Vec3Stack = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;  // one sample a row

constexpr double kPi = 3.14159265358979323846;

}  // namespace qdmp
