#include "core/calibrate.hpp"

#include "core/errors.hpp"
#include "core/noise_source.hpp"

extern "C" {
#include "mpcal/physics.h"
}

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

std::string fmt_seconds(double t)
{
	char b[32];
	std::snprintf(b, sizeof b, "%.1f", t);
	return b;
}

double median(std::vector<double> v)
{
	if (v.empty())
		return NAN;
	auto m = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
	std::nth_element(v.begin(), m, v.end());
	return *m;
}

// Named outliers removed and the fit repeated while it names more: at most a quarter of
// the observations first fitted (as the naming itself), never fewer than min_left kept;
// each removed one listed with its studentized residual. refit() fits R.obs again into
// R.fit; the vectors in `parallel` are kept in step with R.obs.
template <class Result, class Refit, class... Parallel>
void drop_named_outliers(Result &R, size_t min_left, Refit refit, Parallel &...parallel)
{
	const size_t first_count = R.obs.size();
	while (!R.fit.outliers.empty() &&
	       R.dropped.size() + R.fit.outliers.size() <= first_count / 4 &&
	       R.obs.size() - R.fit.outliers.size() >= min_left) {
		std::vector<size_t> out = R.fit.outliers;
		std::sort(out.rbegin(), out.rend());
		for (size_t i : out) {
			R.dropped.emplace_back(R.obs[i].label, R.fit.studentized[i]);
			const auto at = static_cast<std::ptrdiff_t>(i);
			R.obs.erase(R.obs.begin() + at);
			(parallel.erase(parallel.begin() + at), ...);
		}
		refit();
	}
}

} // namespace

void add_session_wander(FitResult &fit, const std::vector<Observation> &obs, const FitOptions &opt,
                        TriadNoise &wander)
{
	wander = wander_from_residuals(obs, fit);
	FitOptions o = opt;
	o.wander = wander;
	o.wander_in_weights = false; // the fit is done: its weights stay white
	add_wander_covariance(fit, obs, o);
}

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
			o.session = static_cast<int>(d);
			o.temp = iv.temp_mean;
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

const char *model_name(AccelModel m)
{
	return m == AccelModel::BiasScale ? "bias-scale" : "eq10";
}

AccelModel parse_accel_model(const std::string &s)
{
	if (s == "eq10")
		return AccelModel::Eq10;
	if (s == "bias-scale")
		return AccelModel::BiasScale;
	throw UsageError("--model must be eq10 or bias-scale");
}

namespace
{

size_t free_parameters(const FitOptions &f)
{
	size_t n = 0;
	for (bool x : f.fixed)
		n += !x;
	return n;
}

// True when the observations without each one in turn still determine the free
// parameters: leave-one-pose-out then has a solution for every pose.
bool every_leave_one_out_determined(const std::vector<Observation> &obs, const FitOptions &f,
                                    const Vec9 &p)
{
	if (obs.size() <= free_parameters(f))
		return false;
	const Mat9 full = information_matrix(obs, f, p);
	for (size_t i = 0; i < obs.size(); ++i) {
		const Mat9 one = information_matrix({obs[i]}, f, p) -
		                 (f.has_prior() ? Mat9(f.prior_rows.transpose() * f.prior_rows)
		                                : Mat9(Mat9::Zero()));
		if (!analyse_observability(full - one, f).ok)
			return false;
	}
	return true;
}

// The delete-a-block jackknife of the bias-scale model: every pose is cut into blocks
// of about block_s (at least two), and each replicate is the fit with one block of one
// pose left out, that pose's mean taken over its other blocks. The variance is the
// stratified one, sum over poses of (k - 1)/k sum_j (p_j - p_mean)^2: for a linear
// function of the pose means it is exactly its variance from the blocks' scatter. It
// sees the noise within the poses (white and correlated), not a bias that moves
// between them.
Vec9 block_jackknife(const std::vector<Detection> &dets, const AccelCalResult &R,
                     const FitOptions &f, double block_s)
{
	Vec9 v = Vec9::Zero();
	std::vector<Observation> obs = R.obs;
	for (size_t i = 0; i < R.obs.size(); ++i) {
		const Interval &iv = dets[R.refs[i].input].intervals[R.refs[i].interval];
		const std::vector<Interval::PartSum> &parts = iv.acc_parts;
		const size_t k =
		    std::min(parts.size(),
		             std::max<size_t>(2, static_cast<size_t>((iv.t1 - iv.t0) /
		                                                     std::max(block_s, 1e-3))));
		if (k < 2)
			return Vec9::Constant(NAN);
		size_t n = 0;
		Eigen::Vector3d total = Eigen::Vector3d::Zero();
		for (const auto &part : parts) {
			n += part.n;
			total += part.sum;
		}
		std::vector<Vec9> ps;
		for (size_t b = 0; b < k; ++b) {
			size_t left_n = 0;
			Eigen::Vector3d left = Eigen::Vector3d::Zero();
			for (size_t j = parts.size() * b / k; j < parts.size() * (b + 1) / k; ++j) {
				left_n += parts[j].n;
				left += parts[j].sum;
			}
			const double kept = static_cast<double>(n - left_n);
			obs[i].mean = (total - left) / kept;
			obs[i].cov = R.obs[i].cov * (static_cast<double>(n) / kept);
			ps.push_back(solve_norm_model(obs, f, R.fit.p, false).p);
		}
		obs[i] = R.obs[i];
		Vec9 mean = Vec9::Zero();
		for (const Vec9 &q : ps)
			mean += q;
		mean /= static_cast<double>(k);
		for (const Vec9 &q : ps)
			v += (q - mean).cwiseAbs2() *
			     (static_cast<double>(k - 1) / static_cast<double>(k));
	}
	Vec9 sd = v.cwiseSqrt();
	for (int j = 0; j < 9; ++j)
		if (f.fixed[j])
			sd[j] = 0.0;
	return sd;
}

} // namespace

AccelCalResult calibrate_accelerometer(const std::vector<Detection> &dets, double target,
                                       const char *unit, const AccelCalOptions &o)
{
	AccelCalResult R;
	R.target = target;
	R.model = o.model;
	FitOptions fo = o.fit;
	if (o.model == AccelModel::BiasScale)
		fo.fixed[TYZ] = fo.fixed[TZX] = fo.fixed[TZY] = true;
	const size_t nf = free_parameters(fo);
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

	const std::string needs =
	    o.model == AccelModel::Eq10
	        ? "the 9-parameter fit (eq. 10) needs at least " +
	              std::to_string(std::max<size_t>(o.min_poses, 9)) +
	              " well-spread orientations (18-36 recommended: the six faces and the "
	              "eight cube corners, then more in between)"
	        : "the 6-parameter bias-scale fit needs the six faces (each axis up and down)";
	// Fewer poses than the six faces first: whatever their orientation, they cannot
	// determine either model, and a rank would only confuse.
	if (R.obs.size() < std::min<size_t>(nf, 6))
		throw FitError("too few poses: " + std::to_string(R.obs.size()) + " static pose" +
		               (R.obs.size() == 1 ? "" : "s") + "; " + needs + see);

	// The six-face trap of eq. 10: with only axis-aligned poses the count does not
	// matter, the norm cannot see the angles (rank 6 of 9), and the user must hear that.
	if (o.model == AccelModel::Eq10 && all_axis_aligned(R.obs, 10.0)) {
		const Observability O =
		    analyse_observability(information_matrix(R.obs, fo, Vec9::Zero()), fo);
		const NextPose np = suggest_next_pose(R.obs, fo, Vec9::Zero());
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
		  << ". For bias and scale only, use --model bias-scale (six parameters, "
		     "written to the file; --method six-position prints eq. 4-5).";
		throw FitError(m.str());
	}
	const size_t distinct = distinct_orientations(R.obs, o.distinct_tol_deg);
	const size_t need_poses = o.model == AccelModel::Eq10 ? o.min_poses : nf;
	if (R.obs.size() < need_poses || distinct < nf) {
		std::ostringstream m;
		m << R.obs.size() << " static poses";
		if (distinct < R.obs.size())
			m << " but only " << distinct << " distinct orientation"
			  << (distinct == 1 ? "" : "s") << " (within " << o.distinct_tol_deg
			  << " deg; a repeated pose adds no information"
			  << (o.model == AccelModel::Eq10 ? " on the angles" : "") << ")";
		m << ": " << needs << see;
		throw FitError(m.str());
	}

	// The jackknife of the bias-scale model: leave-one-pose-out when every subset still
	// determines the six, else by blocks within the poses (a face seen once).
	auto fit_once = [&]() {
		FitOptions f = fo;
		bool by_pose = f.jackknife;
		if (f.jackknife && o.model == AccelModel::BiasScale)
			by_pose = every_leave_one_out_determined(R.obs, f, Vec9::Zero());
		f.jackknife = by_pose;
		R.fit = fit_norm_model(R.obs, f, Vec9::Zero());
		if (!fo.wander && o.wander_from_residuals)
			add_session_wander(R.fit, R.obs, fo, R.wander);
		else if (fo.wander)
			R.wander = *fo.wander;
		R.jackknife_note.clear();
		if (fo.jackknife && !by_pose) {
			R.fit.sigma_jackknife = block_jackknife(dets, R, fo, o.jackknife_block_s);
			R.jackknife_note =
			    std::isfinite(R.fit.sigma_jackknife[0])
			        ? "leaving out one pose would leave a face without a pose: the "
			          "jackknife leaves out blocks within the poses, which see the "
			          "noise "
			          "within each pose but not a bias that moves between poses"
			        : "leaving out one pose would leave a face without a pose, and the "
			          "poses hold too few parts for a jackknife within them";
		}
	};
	fit_once();
	if (o.drop_outliers)
		drop_named_outliers(R, nf + 1, fit_once, R.refs, R.numbers);
	if (R.fit.dof > 0) {
		double ss = 0, sig2 = 0;
		for (size_t i = 0; i < R.obs.size(); ++i) {
			ss += R.fit.residual[i] * R.fit.residual[i];
			sig2 += R.fit.residual_sigma[i] * R.fit.residual_sigma[i];
		}
		R.bias_stability = std::sqrt(
		    std::max(0.0, ss / R.fit.dof - sig2 / static_cast<double>(R.obs.size())));
	}
	if (o.gravity_step != 0) {
		std::vector<Observation> moved = R.obs;
		for (auto &ob : moved)
			ob.target += o.gravity_step;
		FitOptions f = fo;
		f.jackknife = false;
		R.gravity_sensitivity = solve_norm_model(moved, f, R.fit.p, false).p - R.fit.p;
	}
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
	const Eigen::Matrix<double, 18, 1> e = A * x - y;
	R.rms_linear = std::sqrt(e.squaredNorm() / 18.0);
	R.chi2_linear = 0;
	for (int f = 0; f < 6; ++f)
		for (int row = 0; row < 3; ++row) {
			const double v = obs[R.pose[static_cast<size_t>(f)]].cov(row, row);
			R.chi2_linear += v > 0 ? e[3 * f + row] * e[3 * f + row] / v : INFINITY;
		}
	// chi2 with 6 degrees of freedom: mean 6, standard deviation sqrt(12)
	R.faces_misaligned = R.chi2_linear > 6.0 + 4.0 * std::sqrt(12.0);
	return R;
}

GyroCalResult calibrate_gyroscope(const std::vector<Detection> &dets, const GyroCalOptions &o)
{
	GyroCalResult R;
	const double earth = o.unit == GyroUnit::DPS ? MPCAL_EARTH_RATE_RADPS * 180.0 / M_PI
	                                             : MPCAL_EARTH_RATE_RADPS;
	R.earth_rate_up = o.latitude_deg ? earth * std::sin(*o.latitude_deg * M_PI / 180.0) : 0.0;

	// Static rests. A rest measures b + M w_e, the Earth rate in sensor axes. Its
	// vertical component, Omega sin(latitude) along the up direction u that the
	// accelerometer gives, is known; the horizontal one, Omega cos(latitude) towards
	// north, points wherever the unknown heading puts it. With that part free, all a
	// rest tells about the bias is its vertical component: one row
	// u^T b = u^T l - Omega sin(latitude), weighted by u^T C u. (M u differs from u by
	// the scale factors and angles, 1e-2 of an Earth rate that is itself below the
	// noise of a rest.) Averaging whole rests instead would put the horizontal Earth
	// rate, up to 0.0032 deg/s at 39 deg N, into the bias as a systematic error. A
	// rest without accelerometer data (no up direction) gives the three rows b = l.
	// Only the rests of inputs that hold plate segments count: the bias of another
	// recording (another power-up, another day) differs by the run-to-run repeatability,
	// which the in-run noise model does not cover.
	std::vector<Eigen::RowVector3d> rows;
	std::vector<double> rhs;
	std::vector<PriorRowInfo> rest_info;
	int rest = 0;
	Eigen::Vector3d plain = Eigen::Vector3d::Zero();
	Eigen::Matrix3d plain_cov = Eigen::Matrix3d::Zero();
	for (size_t di = 0; di < dets.size(); ++di) {
		const Detection &d = dets[di];
		if (d.kept_rotation() == 0) {
			R.static_poses_other_inputs += d.kept_static();
			continue;
		}
		for (const auto &iv : d.intervals) {
			if (!iv.kept || iv.kind != IntervalKind::Static)
				continue;
			++R.static_poses;
			const PriorRowInfo where{iv.t0, iv.t1, static_cast<int>(di), rest++};
			const double an = iv.acc_mean.norm();
			Eigen::Vector3d l = iv.gyr_mean;
			if (an > 0 && std::isfinite(an)) {
				const Eigen::Vector3d u = iv.acc_mean / an;
				const double v = u.dot(iv.gyr_cov * u);
				if (!(v > 0) || !std::isfinite(v))
					throw InputError("gyro: a static pose at " +
					                 fmt_seconds(iv.t0) +
					                 " s has no gyro noise (constant output): "
					                 "the gyro channel is stuck or missing");
				// with a bias wander, the rest's variance holds its dwell's share
				const double tot =
				    v +
				    (o.fit.wander_weights()
				         ? wander_dwell_variance(*o.fit.wander, u, iv.t1 - iv.t0)
				         : 0.0);
				const double sd = std::sqrt(tot);
				rows.push_back(u.transpose() / sd);
				rhs.push_back((u.dot(l) - R.earth_rate_up) / sd);
				PriorRowInfo pi = where;
				pi.white_fraction = v / tot;
				rest_info.push_back(pi);
				l -= R.earth_rate_up * u;
			} else {
				Eigen::Matrix3d C = iv.gyr_cov;
				if (o.fit.wander_weights())
					for (int k = 0; k < 3; ++k)
						C(k, k) += wander_dwell_variance(
						    *o.fit.wander, Eigen::Vector3d::Unit(k),
						    iv.t1 - iv.t0);
				const Eigen::LLT<Eigen::Matrix3d> llt(C);
				if (llt.info() != Eigen::Success)
					throw InputError("gyro: a static pose at " +
					                 fmt_seconds(iv.t0) +
					                 " s has a singular gyro covariance");
				// Whitened rows W b = W l with W^T W = C^-1, W = L^-1.
				const Eigen::Matrix3d W =
				    llt.matrixL().solve(Eigen::Matrix3d::Identity());
				const Eigen::Vector3d wl = W * l;
				for (int k = 0; k < 3; ++k) {
					rows.push_back(W.row(k));
					rhs.push_back(wl[k]);
					PriorRowInfo pi = where;
					pi.white_fraction = iv.gyr_cov.trace() / C.trace();
					rest_info.push_back(pi);
				}
			}
			plain += l;
			plain_cov += iv.gyr_cov;
		}
	}
	if (!rows.empty()) {
		Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
		Eigen::Vector3d y = Eigen::Vector3d::Zero();
		for (size_t i = 0; i < rows.size(); ++i) {
			info += rows[i].transpose() * rows[i];
			y += rows[i].transpose() * rhs[i];
		}
		const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(info);
		R.static_bias_full = es.eigenvalues()[0] > 1e-6 * es.eigenvalues()[2];
		if (R.static_bias_full) {
			R.static_bias = info.ldlt().solve(y);
			R.static_bias_cov = info.inverse();
		} else {
			// The rests' up directions lie in a plane or on a line: only for matching
			// the plate rates, their plain mean (Earth rate's vertical part removed).
			const double n = static_cast<double>(R.static_poses);
			R.static_bias = plain / n;
			R.static_bias_cov = plain_cov / (n * n);
		}
	}
	size_t number = 0;
	for (size_t d = 0; d < dets.size(); ++d)
		for (size_t k = 0; k < dets[d].intervals.size(); ++k) {
			const Interval &iv = dets[d].intervals[k];
			if (!iv.kept || iv.kind != IntervalKind::Rotation)
				continue;
			++number;
			const Eigen::Vector3d w = iv.gyr_mean - R.static_bias;
			const double meas = w.norm();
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
			// The plate rate is relative to the Earth, so the sensor turns at the
			// plate rate plus the Earth rate. To first order the norm grows by the
			// Earth rate's component along the rotation; its vertical part is
			// Omega sin(latitude) times the cosine between the rotation and the up
			// direction (+-1 for a plate turning about the vertical: the sign is the
			// sense). The horizontal part lies across a vertical plate axis and turns
			// with the plate: it enters only squared (below 2e-7 deg/s at 40 deg/s).
			ob.target = best;
			const double an = iv.acc_mean.norm();
			if (an > 0 && meas > 0)
				ob.target += R.earth_rate_up * w.dot(iv.acc_mean) / (meas * an);
			ob.t0 = iv.t0;
			ob.t1 = iv.t1;
			ob.label = lab;
			ob.session = static_cast<int>(d);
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
	// The rests enter the same least squares as whitened prior rows on the bias, so
	// the reported covariance holds their information and its correlations.
	fo.prior_rows = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), 9);
	fo.prior_rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(rows.size()));
	for (size_t i = 0; i < rows.size(); ++i) {
		const auto r = static_cast<Eigen::Index>(i);
		fo.prior_rows.block<1, 3>(r, 0) = rows[i];
		fo.prior_rhs[r] = rhs[i];
	}
	fo.prior_info = rest_info;
	Vec9 start = Vec9::Zero();
	start.head<3>() = R.static_bias;
	// The six-face trap of the plate: turning only about the sensor axes, the norm
	// never sees two axes at once, so the angles stay free (rank 6 of 9).
	if (all_axis_aligned(R.obs, 10.0)) {
		const Observability O =
		    analyse_observability(information_matrix(R.obs, fo, start), fo);
		const NextPose np = suggest_next_pose(R.obs, fo, start);
		std::ostringstream m;
		m.precision(3);
		m << "gyro: all " << R.obs.size()
		  << " plate segments turn about a sensor axis (one axis within 10 deg of the "
		     "plate axis in each): a norm-only fit cannot see the gyro non-orthogonality "
		     "angles theta_yz, theta_zx, theta_zy there (information matrix rank "
		  << O.rank
		  << " of 9). Tilt the unit on the plate so that the plate axis lies between the "
		     "sensor axes, e.g. along the cube corners (+-1,+-1,+-1)/sqrt(3), in both "
		     "directions; the single most useful plate axis is ("
		  << std::showpos << std::fixed << np.gravity_dir[0] << ", " << np.gravity_dir[1]
		  << ", " << np.gravity_dir[2] << ") in sensor axes.";
		throw FitError(m.str());
	}
	const auto fit_once = [&]() {
		R.fit = fit_norm_model(R.obs, fo, start);
		if (!fo.wander && o.wander_from_residuals)
			add_session_wander(R.fit, R.obs, fo, R.wander);
		else if (fo.wander)
			R.wander = *fo.wander;
	};
	fit_once();
	if (o.drop_outliers)
		drop_named_outliers(R, o.min_segments, fit_once, R.refs);
	return R;
}

} // namespace mpcal
