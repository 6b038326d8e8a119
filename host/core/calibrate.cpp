#include "core/calibrate.hpp"

#include "core/errors.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace mpcal
{

namespace
{

std::string describe_up(const Eigen::Vector3d &u)
{
	char b[96];
	std::snprintf(b, sizeof b, "up direction (%+.2f, %+.2f, %+.2f) in sensor axes", u[0], u[1],
	              u[2]);
	return b;
}

std::string label_of(const Interval &iv, size_t number, const char *what)
{
	std::ostringstream o;
	o.setf(std::ios::fixed);
	o.precision(1);
	o << what << " " << number << " (" << iv.t0 << "-" << iv.t1 << " s)";
	return o.str();
}

double median(std::vector<double> v)
{
	if (v.empty())
		return NAN;
	auto m = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
	std::nth_element(v.begin(), m, v.end());
	return *m;
}

} // namespace

std::vector<Observation> static_observations(const std::vector<Detection> &dets, double target,
                                             std::vector<PoseRef> *refs)
{
	std::vector<Observation> obs;
	size_t number = 0;
	for (size_t d = 0; d < dets.size(); ++d)
		for (size_t k = 0; k < dets[d].intervals.size(); ++k) {
			const Interval &iv = dets[d].intervals[k];
			if (!iv.kept || iv.kind != IntervalKind::Static)
				continue;
			++number;
			Observation o;
			o.mean = iv.acc_mean;
			o.cov = iv.acc_cov;
			o.target = target;
			o.t0 = iv.t0;
			o.t1 = iv.t1;
			o.label = label_of(iv, number, "pose");
			if (dets.size() > 1)
				o.label += " of input " + std::to_string(d + 1);
			obs.push_back(o);
			if (refs)
				refs->push_back({d, k});
		}
	return obs;
}

bool all_axis_aligned(const std::vector<Observation> &obs, double tol_deg)
{
	const double c = std::cos(tol_deg * M_PI / 180.0);
	for (const auto &o : obs)
		if (o.mean.cwiseAbs().maxCoeff() / o.mean.norm() < c)
			return false;
	return !obs.empty();
}

AccelCalResult calibrate_accelerometer(const std::vector<Detection> &dets, double target,
                                       const char *unit, const AccelCalOptions &o)
{
	AccelCalResult R;
	R.target = target;
	std::vector<PoseRef> refs;
	std::vector<Observation> all = static_observations(dets, target, &refs);
	for (size_t i = 0; i < all.size(); ++i) {
		if (std::find(o.exclude.begin(), o.exclude.end(), i + 1) != o.exclude.end())
			continue;
		R.obs.push_back(all[i]);
		R.refs.push_back(refs[i]);
		R.numbers.push_back(i + 1);
	}
	size_t rejected = 0;
	for (const auto &d : dets)
		for (const auto &iv : d.intervals)
			rejected += !iv.kept;
	const std::string see = rejected ? " (the detector rejected " + std::to_string(rejected) +
	                                       " intervals: run 'mpcal detect' to see why)"
	                                 : "";
	if (R.obs.empty())
		throw FitError(
		    "no static poses found" + see +
		    "; hold the IMU still in each orientation for at least the minimum dwell");

	// Units before anything else: a wrong declared unit shows as norms far from g.
	std::vector<double> norms;
	for (const auto &ob : R.obs)
		norms.push_back(ob.mean.norm());
	const double ratio = median(norms) / target;
	if (!(std::fabs(ratio - 1.0) <= o.unit_tolerance)) {
		std::ostringstream m;
		m.precision(4);
		m << "static pose norms are " << ratio << " times the expected gravity " << target
		  << " " << unit << " (median " << median(norms) << " " << unit << ")";
		if (std::fabs(ratio / 9.80665 - 1.0) < 0.05)
			m << ": the numbers look like m/s2, declare --accel-unit m/s2";
		else if (std::fabs(ratio * 9.80665 - 1.0) < 0.05)
			m << ": the numbers look like g, declare --accel-unit g";
		else if (ratio > 50)
			m << ": the numbers look like raw counts, declare --accel-unit counts with "
			     "--accel-lsb and --accel-offset";
		else
			m << ": check --accel-unit, --accel-lsb and --accel-offset";
		throw InputError(m.str());
	}

	// The six-face trap first: with only axis-aligned poses the count does not matter,
	// the norm cannot see the angles (rank 6 of 9), and the user must hear that.
	if (all_axis_aligned(R.obs, 10.0)) {
		const Observability O =
		    analyse_observability(information_matrix(R.obs, o.fit, Vec9::Zero()), o.fit);
		const NextPose np = suggest_next_pose(R.obs, o.fit, Vec9::Zero());
		std::ostringstream m;
		m.precision(3);
		m << "all " << R.obs.size()
		  << " poses are axis-aligned (one axis within 10 deg of vertical in each): a "
		     "norm-only fit cannot see the non-orthogonality angles theta_yz, theta_zx, "
		     "theta_zy there (information matrix rank "
		  << O.rank
		  << " of 9). Add poses with gravity between the axes, e.g. the 8 cube "
		     "corners (+-1,+-1,+-1)/sqrt(3); the single most useful one has the "
		  << describe_up(np.gravity_dir)
		  << ". For bias and scale only, use --method six-position (eq. 4-5).";
		throw FitError(m.str());
	}
	const size_t distinct = distinct_orientations(R.obs, o.distinct_tol_deg);
	if (R.obs.size() < o.min_poses || distinct < 9) {
		std::ostringstream m;
		m << R.obs.size() << " static poses";
		if (distinct < R.obs.size())
			m << " but only " << distinct << " distinct orientation"
			  << (distinct == 1 ? "" : "s") << " (within " << o.distinct_tol_deg
			  << " deg; a repeated pose adds no information on the angles)";
		m << ": the 9-parameter fit needs at least " << std::max<size_t>(o.min_poses, 9)
		  << " well-spread orientations (18-36 recommended: the six faces and the eight "
		     "cube "
		     "corners, then more in between)"
		  << see;
		throw FitError(m.str());
	}
	R.fit = fit_norm_model(R.obs, o.fit, Vec9::Zero());
	return R;
}

SixPositionResult six_position(const std::vector<Observation> &obs, double target, double tol_deg)
{
	SixPositionResult R;
	const double c = std::cos(tol_deg * M_PI / 180.0);
	static const char *face[6] = {"+x up", "-x up", "+y up", "-y up", "+z up", "-z up"};
	std::string missing;
	for (int f = 0; f < 6; ++f) {
		const int ax = f / 2;
		const double sgn = f % 2 ? -1.0 : 1.0;
		double best = c;
		size_t bi = obs.size();
		for (size_t i = 0; i < obs.size(); ++i) {
			const double v = sgn * obs[i].mean[ax] / obs[i].mean.norm();
			if (v > best) {
				best = v;
				bi = i;
			}
		}
		if (bi == obs.size())
			missing += std::string(missing.empty() ? "" : ", ") + face[f];
		R.pose[static_cast<size_t>(f)] = bi;
	}
	if (!missing.empty())
		throw FitError("the six-position method needs the six axis-aligned faces (within " +
		               std::to_string(static_cast<int>(tol_deg)) +
		               " deg); missing: " + missing);
	for (int ax = 0; ax < 3; ++ax) {
		const Eigen::Vector3d &up = obs[R.pose[static_cast<size_t>(2 * ax)]].mean;
		const Eigen::Vector3d &dn = obs[R.pose[static_cast<size_t>(2 * ax + 1)]].mean;
		R.bias[ax] = (up[ax] + dn[ax]) / 2.0; // eq. 4
		R.scale[ax] =
		    (up[ax] - dn[ax] - 2.0 * target) / (2.0 * target); // eq. 5 (see README)
	}
	// Eq. 6: l = M a + b with a = +-target along the face axis, 18 equations, 12 unknowns.
	Eigen::Matrix<double, 18, 12> A = Eigen::Matrix<double, 18, 12>::Zero();
	Eigen::Matrix<double, 18, 1> y;
	for (int f = 0; f < 6; ++f) {
		Eigen::Vector3d a = Eigen::Vector3d::Zero();
		a[f / 2] = (f % 2 ? -1.0 : 1.0) * target;
		const Eigen::Vector3d &l = obs[R.pose[static_cast<size_t>(f)]].mean;
		for (int row = 0; row < 3; ++row) {
			for (int col = 0; col < 3; ++col)
				A(3 * f + row, 3 * row + col) =
				    a[col]; // M(row, col), row-major unknowns
			A(3 * f + row, 9 + row) = 1.0;
			y[3 * f + row] = l[row];
		}
	}
	const Eigen::Matrix<double, 12, 1> x = A.colPivHouseholderQr().solve(y);
	for (int row = 0; row < 3; ++row)
		for (int col = 0; col < 3; ++col)
			R.M_linear(row, col) = x[3 * row + col];
	R.b_linear = x.tail<3>();
	R.rms_linear = std::sqrt((A * x - y).squaredNorm() / 18.0);
	return R;
}

GyroCalResult calibrate_gyroscope(const std::vector<Detection> &dets, const GyroCalOptions &o)
{
	GyroCalResult R;
	// Bias from the static poses: their spread includes the Earth-rate projection,
	// which the plate fit cannot separate, so the spread (not the noise) sets sigma.
	std::vector<Eigen::Vector3d> sm;
	Eigen::Matrix3d cov_sum = Eigen::Matrix3d::Zero();
	for (const auto &d : dets)
		for (const auto &iv : d.intervals)
			if (iv.kept && iv.kind == IntervalKind::Static) {
				sm.push_back(iv.gyr_mean);
				cov_sum += iv.gyr_cov;
			}
	R.static_poses = sm.size();
	if (!sm.empty()) {
		Eigen::Vector3d m = Eigen::Vector3d::Zero();
		for (const auto &v : sm)
			m += v;
		m /= static_cast<double>(sm.size());
		const double n = static_cast<double>(sm.size());
		Eigen::Matrix3d C = cov_sum / (n * n); // propagated noise of the average
		if (sm.size() >= 5) {
			Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
			for (const auto &v : sm)
				S += (v - m) * (v - m).transpose();
			S /= (n - 1.0) * n;
			for (int k = 0; k < 3; ++k)
				if (S(k, k) > C(k, k))
					C = S; // the empirical spread is larger: use it
		}
		R.static_bias = m;
		R.static_bias_cov = C;
	}
	size_t number = 0;
	for (size_t d = 0; d < dets.size(); ++d)
		for (size_t k = 0; k < dets[d].intervals.size(); ++k) {
			const Interval &iv = dets[d].intervals[k];
			if (!iv.kept || iv.kind != IntervalKind::Rotation)
				continue;
			++number;
			const double meas = (iv.gyr_mean - R.static_bias).norm();
			double best = NAN, err = INFINITY;
			for (double r : o.plate_rates) {
				const double e = std::fabs(meas / std::fabs(r) - 1.0);
				if (e < err) {
					err = e;
					best = std::fabs(r);
				}
			}
			const std::string lab = label_of(iv, number, "segment");
			if (!(err <= o.rate_tolerance)) {
				std::ostringstream m;
				m.precision(4);
				m << lab << ": measured rate " << meas
				  << " matches no --plate-rate within " << o.rate_tolerance * 100
				  << " %";
				R.rejected.push_back(m.str());
				continue;
			}
			Observation ob;
			ob.mean = iv.gyr_mean;
			ob.cov = iv.gyr_cov;
			ob.target = best;
			ob.t0 = iv.t0;
			ob.t1 = iv.t1;
			ob.label = lab;
			R.obs.push_back(ob);
			R.refs.push_back({d, k});
		}
	if (o.plate_rates.empty())
		throw UsageError(
		    "gyro calibration needs the known plate rate: --plate-rate DEG_PER_S");
	if (R.obs.size() < o.min_segments)
		throw FitError(
		    "gyro: " + std::to_string(R.obs.size()) +
		    " rotation-plate segments matched a known rate; the gyro fit needs at "
		    "least " +
		    std::to_string(o.min_segments) +
		    " segments about well-spread axes, in both directions");
	FitOptions fo = o.fit;
	std::vector<double> rates;
	for (const auto &ob : R.obs)
		rates.push_back(ob.target);
	fo.g_scale = median(rates);
	if (R.static_poses > 0) {
		// Whitened prior rows U (b - b0) with U^T U = C^-1.
		const Eigen::Matrix3d info = R.static_bias_cov.inverse();
		const Eigen::Matrix3d U = Eigen::LLT<Eigen::Matrix3d>(info).matrixU();
		fo.prior_rows = Eigen::MatrixXd::Zero(3, 9);
		fo.prior_rows.block<3, 3>(0, 0) = U;
		fo.prior_rhs = U * R.static_bias;
	}
	Vec9 start = Vec9::Zero();
	start.head<3>() = R.static_bias;
	R.fit = fit_norm_model(R.obs, fo, start);
	return R;
}

} // namespace mpcal
