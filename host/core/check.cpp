#include "core/check.hpp"

#include "core/errors.hpp"
#include "core/model.hpp"
#include "core/units.hpp"

#include <cmath>
#include <cstdio>

namespace mpcal
{

CheckResult check_session(const Calibration &c, const Series &cal, const Detection &d,
                          double target, double bias_stability, std::ostream &o)
{
	Mat9 C = Mat9::Zero();
	if (c.accelerometer) {
		Vec9 k = Vec9::Ones();
		for (int j = 0; j < 9; ++j) {
			const double s = c.accelerometer->sigma[j],
			             sj = c.accelerometer->sigma_jackknife[j];
			if (std::isfinite(sj) && s > 0 && sj > s)
				k[j] = sj / s;
		}
		C = k.asDiagonal() * c.accelerometer->cov * k.asDiagonal();
		for (int j = 0; j < 9; ++j)
			for (int i = 0; i < 9; ++i)
				if (!std::isfinite(C(i, j)))
					C(i, j) = 0;
	}
	CheckResult R;
	double se = 0, sq = 0, chi = 0, exp2 = 0;
	size_t num = 0;
	char b[200];
	o << "  pose   t0 [s]   t1 [s]     |f| [" << unit_name(cal.accel_unit)
	  << "]      |f|-g     sigma     z\n";
	for (const auto &iv : d.intervals) {
		if (!iv.kept || iv.kind != IntervalKind::Static)
			continue;
		++num;
		const double n = iv.acc_mean.norm();
		const Eigen::Vector3d u = iv.acc_mean / n;
		// The calibrated f depends on the parameters through f = M^-1 (l - b): its
		// norm's sensitivity is J of eq. 11 evaluated on the raw pose, approximated on the
		// calibrated one (M near identity).
		Row9 J;
		const Vec9 zero = Vec9::Zero();
		norm_residual(zero, iv.acc_mean, target, &J);
		const double var_cal = (J * C * J.transpose())(0, 0);
		const double sig =
		    std::sqrt(u.dot(iv.acc_cov * u) + var_cal + bias_stability * bias_stability);
		const double e = n - target;
		se += e;
		sq += e * e;
		chi += (e / sig) * (e / sig);
		exp2 += sig * sig;
		std::snprintf(b, sizeof b, "  %4zu %8.2f %8.2f %14.7f %10.3e %9.2e %5.1f\n", num,
		              iv.t0, iv.t1, n, e, sig, e / sig);
		o << b;
	}
	R.poses = num;
	if (num == 0)
		throw FitError(cal.source + ": no static poses to check");
	R.mean_error = se / static_cast<double>(num);
	R.rms_error = std::sqrt(sq / static_cast<double>(num));
	R.expected_rms = std::sqrt(exp2 / static_cast<double>(num));
	R.chi2_per_pose = chi / static_cast<double>(num);
	// chi2 of num independent N(0,1): flag above mean + 4 sd.
	R.consistent =
	    chi <= static_cast<double>(num) + 4.0 * std::sqrt(2.0 * static_cast<double>(num));
	return R;
}

} // namespace mpcal
