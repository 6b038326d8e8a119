// The rotation algebra the Monte Carlo programs' bounds are computed with, written here
// apart from host/core so that a bound does not share the fit's code.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace testmc
{

// [v]x, the cross-product matrix
inline Eigen::Matrix3d skew(const Eigen::Vector3d &v)
{
	Eigen::Matrix3d m;
	m << 0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0;
	return m;
}

// exp([th]x), first order below 1e-12 rad
inline Eigen::Matrix3d rotation(const Eigen::Vector3d &th)
{
	const double a = th.norm();
	if (a < 1e-12)
		return Eigen::Matrix3d::Identity() + skew(th);
	return Eigen::AngleAxisd(a, th / a).toRotationMatrix();
}

// Two unit vectors across the unit vector u, completing a right-handed frame with it.
inline Eigen::Matrix<double, 3, 2> across(const Eigen::Vector3d &u)
{
	const Eigen::Vector3d a =
	    std::fabs(u[0]) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
	Eigen::Matrix<double, 3, 2> E;
	E.col(0) = (a - u * u.dot(a)).normalized();
	E.col(1) = u.cross(E.col(0));
	return E;
}

} // namespace testmc
