// The error model of eq. 10 of Artese & Trecroci, used for the accelerometer and (as
// eq. 1 with the same lower-triangular non-orthogonality) for the gyroscope:
//   l = M f + b,   M = [[1+sx, 0, 0], [-theta_yz, 1+sy, 0], [theta_zx, -theta_zy, 1+sz]]
// calibrated f = M^-1 (l - b); the residual of a pose is |f| - g (eq. 11/12).
// The forward and inverse model are those of common/include/mpcal/calib_model.h, which
// the emulator and adisd use too; this adds the fit's side: the residual and its
// derivatives. The parameter vector is laid out as that header's three arrays.
#pragma once

#include <Eigen/Core>
#include <array>

namespace mpcal
{

using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;
using Row9 = Eigen::Matrix<double, 1, 9>;

enum Param { BX, BY, BZ, SX, SY, SZ, TYZ, TZX, TZY };
extern const std::array<const char *, 9> kParamNames; // "bx" .. "theta_zy"

Eigen::Matrix3d model_matrix(const Vec9 &p);
Eigen::Vector3d model_bias(const Vec9 &p);

// f = M^-1 (l - b), forward substitution
Eigen::Vector3d calibrate(const Vec9 &p, const Eigen::Vector3d &l);
// l = M f + b
Eigen::Vector3d forward(const Vec9 &p, const Eigen::Vector3d &f);

// |M^-1 (l - b)| - target, and (if J) its analytic gradient with respect to p.
double norm_residual(const Vec9 &p, const Eigen::Vector3d &l, double target, Row9 *J);

// Gradient of |f| with respect to the measurement l: w = M^-T f/|f|. The residual's
// standard deviation for a measurement covariance C is sqrt(w^T C w).
Eigen::Vector3d residual_sensitivity(const Vec9 &p, const Eigen::Vector3d &l);

} // namespace mpcal
