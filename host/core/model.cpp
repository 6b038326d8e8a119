#include "core/model.hpp"

#include "mpcal/calib_model.h"

#include <Eigen/Dense>
#include <cmath>

namespace mpcal
{

const std::array<const char *, 9> kParamNames = {"bx", "by",       "bz",       "sx",      "sy",
                                                 "sz", "theta_yz", "theta_zx", "theta_zy"};

Eigen::Matrix3d model_matrix(const Vec9 &p)
{
	// Column k is M e_k: the matrix of the shared model, not a second copy of it.
	const double diag[3] = {1.0 + p[SX], 1.0 + p[SY], 1.0 + p[SZ]};
	Eigen::Matrix3d M;
	for (int k = 0; k < 3; ++k) {
		const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
		mpcal_eq10_times_m(diag, p.data() + TYZ, e.data(), M.col(k).data());
	}
	return M;
}

Eigen::Vector3d model_bias(const Vec9 &p)
{
	return p.head<3>();
}

Eigen::Vector3d calibrate(const Vec9 &p, const Eigen::Vector3d &l)
{
	Eigen::Vector3d f;
	mpcal_eq10_inverse(p.data() + BX, p.data() + SX, p.data() + TYZ, l.data(), f.data());
	return f;
}

Eigen::Vector3d forward(const Vec9 &p, const Eigen::Vector3d &f)
{
	Eigen::Vector3d l;
	mpcal_eq10_forward(p.data() + BX, p.data() + SX, p.data() + TYZ, f.data(), l.data());
	return l;
}

Eigen::Vector3d residual_sensitivity(const Vec9 &p, const Eigen::Vector3d &l)
{
	const Eigen::Vector3d f = calibrate(p, l);
	const Eigen::Vector3d u = f / f.norm();
	// w = M^-T u: back substitution with the upper-triangular M^T.
	const Eigen::Matrix3d M = model_matrix(p);
	return M.transpose().triangularView<Eigen::Upper>().solve(u);
}

double norm_residual(const Vec9 &p, const Eigen::Vector3d &l, double target, Row9 *J)
{
	const Eigen::Vector3d f = calibrate(p, l);
	const double nf = f.norm();
	if (J) {
		// d|f| = u^T df, df = -M^-1 (dM f + db)  =>  d|f|/db = -w, d|f|/dM_ij = -w_i f_j
		const Eigen::Matrix3d M = model_matrix(p);
		const Eigen::Vector3d w =
		    M.transpose().triangularView<Eigen::Upper>().solve(f / nf);
		(*J)[BX] = -w[0];
		(*J)[BY] = -w[1];
		(*J)[BZ] = -w[2];
		(*J)[SX] = -w[0] * f[0];
		(*J)[SY] = -w[1] * f[1];
		(*J)[SZ] = -w[2] * f[2];
		(*J)[TYZ] = w[1] * f[0];  // M_10 = -theta_yz
		(*J)[TZX] = -w[2] * f[0]; // M_20 = +theta_zx
		(*J)[TZY] = w[2] * f[1];  // M_21 = -theta_zy
	}
	return nf - target;
}

} // namespace mpcal
