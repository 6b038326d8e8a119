#include "core/fit.hpp"

#include "core/errors.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

namespace mpcal
{

namespace
{

// Normal equations accumulated row by row in fixed-size 9x9 form: fixed parameters
// get a zero row/column and a unit diagonal, so their step is exactly zero.
struct Normal {
	Mat9 A;
	Vec9 g;
	double cost;
};

struct Problem {
	const std::vector<Observation> &obs;
	const FitOptions &opt;
	std::vector<double> sigma; // residual standard deviation per observation
	std::vector<double> omega; // IRLS weights
	Vec9 freeMask;
	// Generalised least squares (FitOptions::wander in the weights): each residual's
	// white variance and sensitivity to the wander, and the time order of the
	// observations (k < n) and timed prior rows (n + row).
	bool gls = false;
	std::vector<double> white;
	std::vector<Eigen::Vector3d> sens;
	std::vector<size_t> order;

	Problem(const std::vector<Observation> &o, const FitOptions &op) : obs(o), opt(op)
	{
		sigma.assign(obs.size(), 1.0);
		omega.assign(obs.size(), 1.0);
		for (int j = 0; j < 9; ++j)
			freeMask[j] = opt.fixed[j] ? 0.0 : 1.0;
		gls = opt.wander_weights();
		if (!gls)
			return;
		white.assign(obs.size(), 1.0);
		sens.assign(obs.size(), Eigen::Vector3d::Zero());
		const size_t m = timed_prior() ? static_cast<size_t>(opt.prior_rows.rows()) : 0;
		order.resize(obs.size() + m);
		std::iota(order.begin(), order.end(), size_t{0});
		auto key = [&](size_t k) {
			if (k < obs.size())
				return std::make_pair(obs[k].session, obs[k].t0);
			const PriorRowInfo &pi = opt.prior_info[k - obs.size()];
			return std::make_pair(pi.session, pi.t0);
		};
		std::stable_sort(order.begin(), order.end(),
		                 [&](size_t a, size_t b) { return key(a) < key(b); });
	}
	bool timed_prior() const
	{
		return opt.has_prior() &&
		       opt.prior_info.size() == static_cast<size_t>(opt.prior_rows.rows());
	}
	// GLS: the prior rows go through the whitening with the observations
	bool prior_in_rows() const
	{
		return gls && timed_prior();
	}
	int nf() const
	{
		return static_cast<int>(freeMask.sum());
	}

	void update_sigma(const Vec9 &p)
	{
		for (size_t i = 0; i < obs.size(); ++i) {
			const Eigen::Vector3d w = residual_sensitivity(p, obs[i].mean);
			double v = w.dot(obs[i].cov * w);
			if (gls) {
				white[i] = v > 0 ? v : 1e-300;
				sens[i] = w;
			}
			if (v > 0 && gls)
				v += wander_dwell_variance(*opt.wander, w, obs[i].t1 - obs[i].t0);
			sigma[i] = v > 0 ? std::sqrt(v) : 1e-300;
		}
	}

	double cost(const Vec9 &p) const
	{
		if (gls)
			return normal(p).cost;
		double c = 0;
		for (size_t i = 0; i < obs.size(); ++i) {
			const double r =
			    norm_residual(p, obs[i].mean, obs[i].target, nullptr) / sigma[i];
			c += omega[i] * r * r;
		}
		if (opt.has_prior())
			c += (opt.prior_rows * p - opt.prior_rhs).squaredNorm();
		return 0.5 * c;
	}

	Normal normal(const Vec9 &p) const
	{
		return normal_without(p, obs.size());
	}

	// One observation's row J, residual r and weight w into the normal equations;
	// N.cost holds the plain weighted sum until finish().
	static void add_row(Normal &N, double w, const Row9 &J, double r)
	{
		N.A.noalias() += (w * J.transpose()) * J;
		N.g += J.transpose() * (w * r);
		N.cost += w * r * r;
	}

	// The prior's rows, the fixed parameters and the cost's factor 1/2, after the rows.
	void finish(Normal &N, const Vec9 &p) const
	{
		if (opt.has_prior() && !prior_in_rows()) {
			const Eigen::VectorXd e = opt.prior_rows * p - opt.prior_rhs;
			N.A += opt.prior_rows.transpose() * opt.prior_rows;
			N.g += opt.prior_rows.transpose() * e;
			N.cost += e.squaredNorm();
		}
		for (int j = 0; j < 9; ++j)
			if (opt.fixed[j]) {
				N.A.row(j).setZero();
				N.A.col(j).setZero();
				N.A(j, j) = 1.0;
				N.g[j] = 0.0;
			}
		N.cost *= 0.5;
	}

	static Normal empty_normal()
	{
		Normal N;
		N.A.setZero();
		N.g.setZero();
		N.cost = 0;
		return N;
	}

	// The normal equations without observation `skip` (none if skip >= size).
	Normal normal_without(const Vec9 &p, size_t skip) const
	{
		if (gls)
			return gls_normal_without(p, skip);
		Normal N = empty_normal();
		Row9 J;
		for (size_t i = 0; i < obs.size(); ++i) {
			if (i == skip)
				continue;
			const double r = norm_residual(p, obs[i].mean, obs[i].target, &J);
			add_row(N, omega[i] / (sigma[i] * sigma[i]), J, r);
		}
		finish(N, p);
		return N;
	}

	Normal gls_normal_without(const Vec9 &p, size_t skip) const
	{
		std::vector<WhitenRow> rows = gls_rows(p, skip);
		Normal N = empty_normal();
		gls_normal(rows, *opt.wander, N.A, N.g, N.cost);
		finish(N, p);
		return N;
	}

	// The residual rows for the whitening, in time order, without observation `skip`.
	std::vector<WhitenRow> gls_rows(const Vec9 &p, size_t skip) const
	{
		std::vector<WhitenRow> rows;
		rows.reserve(order.size());
		Eigen::VectorXd e;
		if (prior_in_rows())
			e = opt.prior_rows * p - opt.prior_rhs;
		for (size_t k : order) {
			if (k == skip)
				continue;
			WhitenRow w;
			if (k < obs.size()) {
				w.t0 = obs[k].t0;
				w.t1 = obs[k].t1;
				w.session = obs[k].session;
				w.s = sens[k];
				w.white = white[k] / omega[k];
				w.r = norm_residual(p, obs[k].mean, obs[k].target, &w.J);
			} else {
				// whitened by its white noise: unit variance, the wander against it
				const auto row = static_cast<Eigen::Index>(k - obs.size());
				const PriorRowInfo &pi = opt.prior_info[k - obs.size()];
				w.t0 = pi.t0;
				w.t1 = pi.t1;
				w.session = pi.session;
				w.s = -opt.prior_rows.block<1, 3>(row, 0).transpose();
				w.white = pi.white_fraction;
				w.J = opt.prior_rows.row(row);
				w.r = e[row];
			}
			rows.push_back(w);
		}
		return rows;
	}

	double robust_weight(double z) const
	{
		const double az = std::fabs(z);
		switch (opt.loss) {
		case Loss::L2:
			return 1.0;
		case Loss::Huber: {
			const double k = opt.loss_scale > 0 ? opt.loss_scale : 1.345;
			return az <= k ? 1.0 : k / az;
		}
		case Loss::Cauchy: {
			const double k = opt.loss_scale > 0 ? opt.loss_scale : 2.385;
			return 1.0 / (1.0 + (z / k) * (z / k));
		}
		}
		return 1.0;
	}
};

// Leverage above which one observation alone determines a direction: leaving it out
// then multiplies that direction's variance by 1/(1 - h), a hundred times at 0.99.
constexpr double kDominantLeverage = 0.99;
// A jackknife sigma this many times the formal one names the unit that moves it.
constexpr double kDominantJackknife = 10.0;

// The units the jackknife leaves out: every observation, then every rest (a group
// of prior rows) when the prior rows say where they were measured.
std::vector<std::vector<Eigen::Index>> rest_groups(const FitOptions &opt)
{
	std::vector<std::vector<Eigen::Index>> groups;
	if (opt.prior_info.size() != static_cast<size_t>(opt.prior_rows.rows()))
		return groups;
	for (Eigen::Index r = 0; r < opt.prior_rows.rows(); ++r) {
		const int g = opt.prior_info[static_cast<size_t>(r)].group;
		if (groups.empty() ||
		    opt.prior_info[static_cast<size_t>(groups.back()[0])].group != g)
			groups.emplace_back();
		groups.back().push_back(r);
	}
	return groups;
}

// How a rest is named in the warnings: by its time in the session.
std::string rest_label(const PriorRowInfo &pi)
{
	char b[64];
	std::snprintf(b, sizeof b, "rest (%.1f-%.1f s)", pi.t0, pi.t1);
	return b;
}

Vec9 g_equiv_units(const FitOptions &opt)
{
	Vec9 u = Vec9::Ones();
	u.head<3>().setConstant(opt.g_scale);
	return u;
}

} // namespace

namespace
{

Vec9 standard_deviations(const Mat9 &C)
{
	Vec9 s = C.diagonal().cwiseMax(0.0).cwiseSqrt();
	for (int j = 0; j < 9; ++j)
		if (std::isnan(C(j, j)))
			s[j] = NAN;
	return s;
}

} // namespace

void add_wander_covariance(FitResult &r, const std::vector<Observation> &obs, const FitOptions &opt)
{
	const CovarianceParts c = covariance_parts(obs, opt, r.p, r.robust_weight);
	auto inverse = [&](const Mat9 &M) {
		Eigen::FullPivLU<Mat9> lu(M);
		Mat9 inv = lu.isInvertible() ? Mat9(lu.inverse()) : Mat9(Mat9::Constant(NAN));
		for (int j = 0; j < 9; ++j)
			if (opt.fixed[j]) {
				inv.row(j).setZero();
				inv.col(j).setZero();
			}
		return inv;
	};
	const Mat9 Ainv = inverse(c.A);
	r.cov = Ainv * c.B * Ainv;
	r.cov = 0.5 * (r.cov + r.cov.transpose()).eval();
	r.cov_white = inverse(c.white_information);
	r.wander_modelled = opt.wander && opt.wander->wanders();
	r.sigma = standard_deviations(r.cov);
	r.sigma_white = standard_deviations(r.cov_white);
	double chi2 = 0;
	for (size_t i = 0; i < obs.size() && i < r.residual.size(); ++i) {
		const Eigen::Vector3d w = residual_sensitivity(r.p, obs[i].mean);
		const double v = w.dot(obs[i].cov * w);
		if (v > 0)
			chi2 += r.residual[i] * r.residual[i] / v;
	}
	if (opt.has_prior()) {
		const Eigen::VectorXd e = opt.prior_rows * r.p - opt.prior_rhs;
		for (Eigen::Index k = 0; k < e.size(); ++k)
			chi2 += e[k] * e[k] /
			        (opt.prior_info.size() == static_cast<size_t>(e.size())
			             ? opt.prior_info[static_cast<size_t>(k)].white_fraction
			             : 1.0);
	}
	r.chi2_white = chi2;
}

Vec9 scaled_sigma(const FitResult &r)
{
	const double f = r.dof > 0 ? std::sqrt(r.chi2_white / r.dof) : NAN;
	return r.sigma_white * f;
}

Mat9 information_matrix(const std::vector<Observation> &obs, const FitOptions &opt, const Vec9 &p)
{
	Mat9 F = Mat9::Zero();
	if (opt.has_prior())
		F += opt.prior_rows.transpose() * opt.prior_rows;
	Row9 g;
	for (const auto &o : obs) {
		norm_residual(p, o.mean, o.target, &g);
		const Eigen::Vector3d w = residual_sensitivity(p, o.mean);
		const double v = w.dot(o.cov * w);
		if (v > 0)
			F += g.transpose() * g / v;
	}
	return F;
}

Observability analyse_observability(const Mat9 &info, const FitOptions &opt)
{
	Observability O;
	std::vector<int> fr;
	for (int j = 0; j < 9; ++j)
		if (!opt.fixed[j])
			fr.push_back(j);
	const int nf = static_cast<int>(fr.size());
	O.free = nf;
	const Vec9 u = g_equiv_units(opt);
	Eigen::MatrixXd Fq(nf, nf);
	for (int a = 0; a < nf; ++a)
		for (int b = 0; b < nf; ++b)
			Fq(a, b) = info(fr[static_cast<size_t>(a)], fr[static_cast<size_t>(b)]) *
			           u[fr[static_cast<size_t>(a)]] * u[fr[static_cast<size_t>(b)]];
	Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Fq);
	const Eigen::VectorXd lam = es.eigenvalues();
	const double lmax = std::max(lam.maxCoeff(), 1e-300);
	const double lmin = lam.minCoeff();
	O.condition = lmin > 0 ? lmax / lmin : INFINITY;
	const double need = 1.0 / (opt.max_sigma * opt.max_sigma);
	Eigen::VectorXd weight = Eigen::VectorXd::Zero(nf);
	O.rank = 0;
	for (int k = 0; k < nf; ++k) {
		if (lam[k] >= need && lam[k] > 1e-13 * lmax)
			++O.rank;
		else
			weight += es.eigenvectors().col(k).cwiseAbs2();
	}
	O.sigma_equiv.setConstant(0.0);
	for (int a = 0; a < nf; ++a) {
		double v = 0;
		for (int k = 0; k < nf; ++k)
			v += es.eigenvectors()(a, k) * es.eigenvectors()(a, k) /
			     std::max(lam[k], 1e-300);
		O.sigma_equiv[fr[static_cast<size_t>(a)]] = std::sqrt(v);
	}
	for (int a = 0; a < nf; ++a)
		if (weight[a] > 0.2)
			O.undetermined.push_back(fr[static_cast<size_t>(a)]);
	O.ok = O.rank == nf && O.condition <= opt.max_condition;
	// A weak direction spread over many parameters (or only ill-conditioned) still has
	// the parameters it moves most: name those, so a message never names none.
	if (!O.ok && O.undetermined.empty() && nf > 0) {
		if (O.rank == nf)
			weight = es.eigenvectors().col(0).cwiseAbs2();
		const double top = weight.maxCoeff();
		for (int a = 0; a < nf; ++a)
			if (weight[a] >= 0.5 * top)
				O.undetermined.push_back(fr[static_cast<size_t>(a)]);
	}
	return O;
}

size_t distinct_orientations(const std::vector<Observation> &obs, double tol_deg)
{
	const double c = std::cos(tol_deg * M_PI / 180.0);
	std::vector<Eigen::Vector3d> reps;
	for (const auto &o : obs) {
		const double n = o.mean.norm();
		if (!(n > 0))
			continue;
		const Eigen::Vector3d d = o.mean / n;
		bool found = false;
		for (const auto &r : reps)
			if (r.dot(d) > c) {
				found = true;
				break;
			}
		if (!found)
			reps.push_back(d);
	}
	return reps.size();
}

NextPose suggest_next_pose(const std::vector<Observation> &obs, const FitOptions &opt,
                           const Vec9 &p)
{
	const Vec9 u = g_equiv_units(opt);
	Vec9 free_mask;
	for (int j = 0; j < 9; ++j)
		free_mask[j] = opt.fixed[j] ? 0.0 : 1.0;
	const Mat9 F = information_matrix(obs, opt, p);
	// In g-equivalent units; a weak prior (sigma 1, i.e. 100 %) keeps P finite when
	// the poses leave some direction undetermined, so the search still ranks. A
	// fixed parameter keeps only its prior: decoupled, it never enters a gain.
	Mat9 Fq = Mat9::Identity();
	for (int a = 0; a < 9; ++a)
		for (int b = 0; b < 9; ++b)
			if (!opt.fixed[a] && !opt.fixed[b])
				Fq(a, b) += F(a, b) * u[a] * u[b];
	const Mat9 P = Fq.ldlt().solve(Mat9::Identity());
	int worst = -1;
	for (int a = 0; a < 9; ++a)
		if (!opt.fixed[a] && (worst < 0 || P(a, a) > P(worst, worst)))
			worst = a;
	if (worst < 0)
		worst = 0;
	std::vector<double> s;
	s.reserve(obs.size());
	double target = 0;
	for (const auto &o : obs) {
		const Eigen::Vector3d w = residual_sensitivity(p, o.mean);
		s.push_back(std::sqrt(std::max(w.dot(o.cov * w), 1e-300)));
		target += o.target;
	}
	target = obs.empty() ? 1.0 : target / static_cast<double>(obs.size());
	double sig = 1e-3 * target;
	if (!s.empty()) {
		std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(s.size() / 2),
		                 s.end());
		sig = s[s.size() / 2];
	}
	// Fibonacci lattice: near-uniform directions on the sphere. Fixed-size
	// arithmetic only: 2000 candidates without an allocation.
	const int N = 2000;
	const double ga = M_PI * (3.0 - std::sqrt(5.0));
	const Vec9 scale = u.cwiseProduct(free_mask);
	double best_gain = -1;
	Eigen::Vector3d best_dir(0, 0, 1);
	Row9 g;
	for (int i = 0; i < N; ++i) {
		const double z = 1.0 - (2.0 * i + 1.0) / N;
		const double r = std::sqrt(1.0 - z * z);
		const Eigen::Vector3d c(r * std::cos(ga * i), r * std::sin(ga * i), z);
		const Eigen::Vector3d l = forward(p, target * c);
		norm_residual(p, l, target, &g);
		const Vec9 jq = g.transpose().cwiseProduct(scale);
		const Vec9 Pj = P * jq;
		const double gain = Pj[worst] * Pj[worst] / (sig * sig + jq.dot(Pj));
		if (gain > best_gain) {
			best_gain = gain;
			best_dir = c;
		}
	}
	NextPose np;
	np.gravity_dir = best_dir;
	np.parameter = worst;
	const double uu = u[np.parameter];
	np.sigma_before = std::sqrt(P(worst, worst)) * uu;
	np.sigma_after = std::sqrt(std::max(P(worst, worst) - best_gain, 0.0)) * uu;
	return np;
}

FitResult solve_norm_model(const std::vector<Observation> &obs, const FitOptions &opt,
                           const Vec9 &start, bool keep_history)
{
	Problem pb(obs, opt);
	FitResult R;
	Vec9 p = start;
	pb.update_sigma(p);
	if (keep_history)
		R.history.push_back({0, p, pb.cost(p), 0.0});
	bool converged = false;
	const int max_rounds = opt.loss == Loss::L2 ? 4 : 60;
	int total_it = 0;
	for (int round = 0; round < max_rounds; ++round) {
		Normal N = pb.normal(p);
		double lambda = opt.levenberg ? 1e-4 : 0.0;
		bool inner_conv = false;
		for (int it = 0; it < opt.max_iterations; ++it) {
			const Vec9 Ainv_diag = N.A.ldlt().solve(Mat9::Identity()).diagonal();
			Vec9 delta, pn;
			double cn = 0;
			bool accepted = false;
			for (int tries = 0; tries < 40; ++tries) {
				Mat9 Al = N.A;
				Al.diagonal() += lambda * N.A.diagonal();
				delta = Al.ldlt().solve(-N.g).cwiseProduct(pb.freeMask);
				pn = p + delta;
				cn = pb.cost(pn);
				if (!opt.levenberg || cn <= N.cost) {
					accepted = true;
					break;
				}
				lambda = std::max(lambda * 10.0, 1e-9);
			}
			// Step size relative to each parameter's formal sigma: meaningful in
			// every unit whatever the parameter's magnitude.
			double rel = 0;
			for (int k = 0; k < 9; ++k)
				if (!opt.fixed[k])
					rel = std::max(
					    rel, std::fabs(delta[k]) /
					             std::sqrt(std::max(Ainv_diag[k], 1e-300)));
			if (!accepted) {
				inner_conv =
				    rel < 1e-6; // cannot decrease further: at the rounding floor
				break;
			}
			const double drop = N.cost - cn;
			p = pn;
			++total_it;
			// Large steps move the residuals' sensitivities (the 1 + s of M):
			// re-derive the pose weights while far from the solution, so the final
			// round needs no second solve.
			if (rel > 1e-3)
				pb.update_sigma(p);
			N = pb.normal(p);
			if (keep_history)
				R.history.push_back({total_it, p, N.cost, lambda});
			lambda = opt.levenberg ? lambda * 0.1 : 0.0;
			if (!std::isfinite(N.cost))
				break;
			// Converged when the step is 1e-9 of a sigma (far below any statistical
			// meaning, near the rounding of the parameters), or when the cost no
			// longer changes in its leading 15 digits.
			if (rel < 1e-9 || (rel < 1e-6 && drop <= 1e-15 * N.cost)) {
				inner_conv = true;
				break;
			}
		}
		// Re-derive the weights at the new estimate; stop when they no longer move.
		const std::vector<double> old_s = pb.sigma, old_w = pb.omega;
		pb.update_sigma(p);
		for (size_t i = 0; i < obs.size(); ++i)
			pb.omega[i] = pb.robust_weight(
			    norm_residual(p, obs[i].mean, obs[i].target, nullptr) / pb.sigma[i]);
		double change = 0;
		for (size_t i = 0; i < obs.size(); ++i) {
			const double a = old_w[i] / (old_s[i] * old_s[i]);
			const double b = pb.omega[i] / (pb.sigma[i] * pb.sigma[i]);
			change = std::max(change, std::fabs(a - b) / std::max(a, b));
		}
		converged = inner_conv;
		if (change < 1e-6)
			break;
		if (round + 1 == max_rounds)
			converged = false;
	}
	R.p = p;
	R.iterations = total_it;
	R.converged = converged;
	const Normal N = pb.normal(p);
	Eigen::FullPivLU<Mat9> lu(N.A);
	Mat9 Ainv = lu.isInvertible() ? Mat9(lu.inverse()) : Mat9(Mat9::Constant(NAN));
	// The parameter a dominant observation's gain moves most, in white sigmas.
	const auto largest_in_sigmas = [&R](const Vec9 &gain) {
		int par = 0;
		double best = -1;
		for (int k = 0; k < 9; ++k) {
			const double x =
			    R.sigma_white[k] > 0 ? std::fabs(gain[k]) / R.sigma_white[k] : 0.0;
			if (x > best) {
				best = x;
				par = k;
			}
		}
		return par;
	};
	for (int j = 0; j < 9; ++j)
		if (opt.fixed[j]) {
			Ainv.row(j).setZero();
			Ainv.col(j).setZero();
		}
	R.cov = R.cov_white = Ainv;
	R.sigma = R.sigma_white = standard_deviations(Ainv);
	R.robust_weight = pb.omega;
	const size_t n = obs.size();
	R.residual.resize(n);
	R.residual_sigma = pb.sigma;
	R.studentized.resize(n);
	double ss = 0;
	R.chi2 = 0;
	Row9 J;
	for (size_t i = 0; i < n; ++i) {
		R.residual[i] = norm_residual(p, obs[i].mean, obs[i].target, &J);
		ss += R.residual[i] * R.residual[i];
		const double z = R.residual[i] / pb.sigma[i];
		R.chi2 += z * z;
		// Leverage of pose i; with known sigma the internally studentised residual
		// is also the deleted (leave-one-out) one.
		const double h =
		    pb.omega[i] * (J * Ainv * J.transpose())(0, 0) / (pb.sigma[i] * pb.sigma[i]);
		R.studentized[i] = (h < 1.0 && std::isfinite(h)) ? z / std::sqrt(1.0 - h) : z;
		if (h > kDominantLeverage && std::isfinite(h)) {
			// the direction it determines: its gain A^-1 J^T, in sigmas
			const Vec9 gain = Ainv * J.transpose();
			const int par = largest_in_sigmas(gain);
			R.dominant.push_back({i, obs[i].label, par, h});
		}
	}
	// The same for a rest (the gyro's prior rows, whitened: unit variance): one rest
	// alone fixing a bias, e.g. when no segment pair in opposite directions does.
	const auto groups = rest_groups(opt);
	for (size_t gi = 0; gi < groups.size(); ++gi) {
		for (Eigen::Index row : groups[gi]) {
			const Row9 Jr =
			    Row9(opt.prior_rows.row(row)).cwiseProduct(pb.freeMask.transpose());
			const double h = (Jr * Ainv * Jr.transpose())(0, 0);
			if (!(h > kDominantLeverage && std::isfinite(h)))
				continue;
			const Vec9 gain = Ainv * Jr.transpose();
			const int par = largest_in_sigmas(gain);
			const PriorRowInfo &pi = opt.prior_info[static_cast<size_t>(groups[gi][0])];
			R.dominant.push_back({n + gi, rest_label(pi), par, h});
			break; // one warning per rest
		}
	}
	R.rms_residual = n ? std::sqrt(ss / static_cast<double>(n)) : 0.0;
	// The prior's rows are measurements too (the gyro's static rests): dof counts them,
	// so chi2 must hold their squared residuals, or chi2/dof reads low.
	if (opt.has_prior())
		R.chi2 += (opt.prior_rows * p - opt.prior_rhs).squaredNorm();
	R.dof = static_cast<int>(n) + static_cast<int>(opt.prior_rows.rows()) - pb.nf();
	R.chi2_white = R.chi2;
	if (pb.gls) {
		// the GLS covariance is the reported one; chi2 is the whitened residuals'
		R.wander_modelled = true;
		R.chi2 = 2.0 * N.cost;
		// exact under the wander model: the whitening's autoregression approximates
		// the dwell means' covariance, the sandwich holds the exact one
		if (lu.isInvertible()) {
			std::vector<WhitenRow> rows = pb.gls_rows(p, n);
			std::vector<Vec9> G;
			Mat9 A0 = Mat9::Zero();
			Vec9 g0 = Vec9::Zero();
			double c0 = 0;
			gls_normal(rows, *opt.wander, A0, g0, c0, &G);
			Mat9 B = gls_sandwich_middle(rows, G, *opt.wander);
			if (opt.has_prior() && !pb.prior_in_rows()) // untimed: white rows
				B += opt.prior_rows.transpose() * opt.prior_rows;
			R.cov = Ainv * B * Ainv;
			R.cov = 0.5 * (R.cov + R.cov.transpose()).eval();
			R.sigma = standard_deviations(R.cov);
		}
		R.chi2_white = 0;
		for (size_t i = 0; i < n; ++i)
			R.chi2_white += R.residual[i] * R.residual[i] / pb.white[i];
		if (opt.has_prior()) {
			const Eigen::VectorXd e = opt.prior_rows * p - opt.prior_rhs;
			for (Eigen::Index k = 0; k < e.size(); ++k)
				R.chi2_white +=
				    e[k] * e[k] /
				    (pb.timed_prior()
				         ? opt.prior_info[static_cast<size_t>(k)].white_fraction
				         : 1.0);
		}
		const CovarianceParts c = covariance_parts(obs, opt, p, pb.omega);
		Eigen::FullPivLU<Mat9> wl(c.white_information);
		R.cov_white = wl.isInvertible() ? Mat9(wl.inverse()) : Mat9(Mat9::Constant(NAN));
		for (int j = 0; j < 9; ++j)
			if (opt.fixed[j]) {
				R.cov_white.row(j).setZero();
				R.cov_white.col(j).setZero();
			}
		R.sigma_white = standard_deviations(R.cov_white);
	} else if (opt.wander) {
		add_wander_covariance(R, obs, opt);
	}
	return R;
}

namespace
{

std::string join_names(const std::vector<int> &ix)
{
	std::string s;
	for (size_t i = 0; i < ix.size(); ++i) {
		if (i)
			s += i + 1 == ix.size() ? " and " : ", ";
		s += kParamNames[static_cast<size_t>(ix[i])];
	}
	return s;
}

} // namespace

namespace
{

// Leave-one-out solutions for the jackknife. Removing one of n units moves the
// solution by a fraction of a sigma, so each one starts from the full solution p
// with the full fit's weights and takes one Gauss-Newton step, where the normal
// equations without the unit are the full ones minus its rows: a rank-one (a rest:
// rank up to three) downdate, no pass over the other observations, so the whole
// jackknife is linear in their number. What more steps would add is of second order
// in the removed unit's pull, a few 1e-4 of the jackknife sigmas (test_model.cpp:
// against refits by the full solver, within 1e-3 of themselves), where the
// jackknife's own statistical spread is about 10 %.
void jackknife_estimates(const std::vector<Observation> &obs, const FitOptions &opt, const Vec9 &p,
                         std::vector<Vec9> &out)
{
	const size_t n = obs.size();
	Problem pb(obs, opt);
	pb.update_sigma(p);
	// one pass: each observation's row, kept for its downdate, its weight at p, and
	// the full normal equations from the rows
	std::vector<Row9> J(n);
	std::vector<double> r(n), w(n);
	Normal full = Problem::empty_normal();
	for (size_t i = 0; i < n; ++i) {
		r[i] = norm_residual(p, obs[i].mean, obs[i].target, &J[i]);
		pb.omega[i] = pb.robust_weight(r[i] / pb.sigma[i]);
		w[i] = pb.omega[i] / (pb.sigma[i] * pb.sigma[i]);
		Problem::add_row(full, w[i], J[i], r[i]);
	}
	pb.finish(full, p);
	for (size_t i = 0; i < n; ++i) {
		Mat9 A = full.A;
		Vec9 g = full.g;
		// fixed parameters: their rows and columns of A stay the identity
		const Row9 Ji = J[i].cwiseProduct(pb.freeMask.transpose());
		A.noalias() -= (w[i] * Ji.transpose()) * Ji;
		g -= Ji.transpose() * (w[i] * r[i]);
		out.push_back(p + A.ldlt().solve(-g).cwiseProduct(pb.freeMask));
	}
	if (!opt.has_prior())
		return;
	const Eigen::VectorXd e = opt.prior_rows * p - opt.prior_rhs;
	for (const auto &grp : rest_groups(opt)) {
		Mat9 A = full.A;
		Vec9 g = full.g;
		for (Eigen::Index row : grp) {
			const Row9 Jr =
			    Row9(opt.prior_rows.row(row)).cwiseProduct(pb.freeMask.transpose());
			A.noalias() -= Jr.transpose() * Jr;
			g -= Jr.transpose() * e[row];
		}
		out.push_back(p + A.ldlt().solve(-g).cwiseProduct(pb.freeMask));
	}
}

// The same by refitting every subset with the full solver.
void jackknife_refits(const std::vector<Observation> &obs, const FitOptions &opt, const Vec9 &p,
                      std::vector<Vec9> &out)
{
	const size_t n = obs.size();
	std::vector<Observation> sub;
	sub.reserve(n);
	for (size_t i = 0; i < n; ++i) {
		sub.clear();
		for (size_t k = 0; k < n; ++k)
			if (k != i)
				sub.push_back(obs[k]);
		out.push_back(solve_norm_model(sub, opt, p, false).p);
	}
	for (const auto &grp : rest_groups(opt)) {
		FitOptions o = opt;
		const Eigen::Index m =
		    opt.prior_rows.rows() - static_cast<Eigen::Index>(grp.size());
		o.prior_rows.resize(m, 9);
		o.prior_rhs.resize(m);
		o.prior_info.clear();
		Eigen::Index k = 0;
		for (Eigen::Index row = 0; row < opt.prior_rows.rows(); ++row) {
			if (std::find(grp.begin(), grp.end(), row) != grp.end())
				continue;
			o.prior_rows.row(k) = opt.prior_rows.row(row);
			o.prior_rhs[k] = opt.prior_rhs[row];
			++k;
		}
		out.push_back(solve_norm_model(obs, o, p, false).p);
	}
}

} // namespace

FitResult fit_norm_model(const std::vector<Observation> &obs, const FitOptions &opt,
                         const Vec9 &start)
{
	int nf = 0;
	for (bool f : opt.fixed)
		nf += !f;
	const int eff = static_cast<int>(obs.size()) + static_cast<int>(opt.prior_rows.rows());
	const Mat9 F0 = information_matrix(obs, opt, start);
	const Observability O0 = analyse_observability(F0, opt);
	if (!O0.ok) {
		const NextPose np = suggest_next_pose(obs, opt, start);
		std::ostringstream m;
		m.precision(3);
		m << "the observations do not determine " << join_names(O0.undetermined)
		  << " (information matrix rank " << O0.rank << " of " << O0.free
		  << " at the required sigma " << opt.max_sigma
		  << " g-equivalent; condition number " << O0.condition << ")";
		m << "; the orientation that would most reduce the worst uncertainty ("
		  << kParamNames[static_cast<size_t>(np.parameter)]
		  << ") has the measurement direction (" << std::showpos << std::fixed
		  << np.gravity_dir[0] << ", " << np.gravity_dir[1] << ", " << np.gravity_dir[2]
		  << std::noshowpos
		  << ") in sensor axes (accelerometer: the up direction; gyro: the plate axis)";
		throw FitError(m.str());
	}
	if (eff < nf) // unreachable with a full-rank information matrix; kept as a guard
		throw FitError("too few observations: " + std::to_string(obs.size()) + " for " +
		               std::to_string(nf) + " parameters");
	FitResult R = solve_norm_model(obs, opt, start, true);
	R.obs = analyse_observability(information_matrix(obs, opt, R.p), opt);
	R.next = suggest_next_pose(obs, opt, R.p);
	// Outliers by backward deletion: name the pose with the largest studentised
	// residual beyond the threshold, refit without it, repeat. One bad pose in an
	// L2 fit drags its neighbours' residuals up; deleting one at a time keeps them
	// from being named too.
	{
		std::vector<size_t> idx(obs.size());
		std::iota(idx.begin(), idx.end(), size_t{0});
		FitResult cur = R;
		while (idx.size() > static_cast<size_t>(nf) + 2 &&
		       R.outliers.size() < obs.size() / 4) {
			size_t worst = 0;
			for (size_t k = 1; k < idx.size(); ++k)
				if (std::fabs(cur.studentized[k]) >
				    std::fabs(cur.studentized[worst]))
					worst = k;
			if (!(std::fabs(cur.studentized[worst]) > opt.outlier_sigma))
				break;
			R.outliers.push_back(idx[worst]);
			idx.erase(idx.begin() + static_cast<std::ptrdiff_t>(worst));
			std::vector<Observation> sub;
			for (size_t k : idx)
				sub.push_back(obs[k]);
			cur = solve_norm_model(sub, opt, R.p, false);
		}
		std::sort(R.outliers.begin(), R.outliers.end());
	}
	if (opt.jackknife && eff - 1 >= nf && obs.size() >= 3) {
		std::vector<Vec9> ps;
		ps.reserve(obs.size() + static_cast<size_t>(opt.prior_rows.rows()));
		if (opt.jackknife_full_refits)
			jackknife_refits(obs, opt, R.p, ps);
		else
			jackknife_estimates(obs, opt, R.p, ps);
		const size_t n = ps.size();
		Vec9 mean = Vec9::Zero();
		for (const auto &q : ps)
			mean += q;
		mean /= static_cast<double>(n);
		Vec9 v = Vec9::Zero();
		for (const auto &q : ps)
			v += (q - mean).cwiseAbs2();
		R.sigma_jackknife =
		    (v * (static_cast<double>(n - 1) / static_cast<double>(n))).cwiseSqrt();
		for (int j = 0; j < 9; ++j)
			if (opt.fixed[j])
				R.sigma_jackknife[j] = 0.0;
		// A jackknife far above the formal sigma: one unit moves the parameter alone.
		const auto groups = rest_groups(opt);
		for (int j = 0; j < 9; ++j) {
			if (opt.fixed[j] ||
			    !(R.sigma_jackknife[j] > kDominantJackknife * R.sigma[j]))
				continue;
			size_t worst = 0;
			for (size_t u = 1; u < n; ++u)
				if (std::fabs(ps[u][j] - mean[j]) >
				    std::fabs(ps[worst][j] - mean[j]))
					worst = u;
			const bool known = std::any_of(
			    R.dominant.begin(), R.dominant.end(),
			    [&](const DominantObservation &d) { return d.index == worst; });
			if (known)
				continue;
			std::string label;
			if (worst < obs.size()) {
				label = obs[worst].label;
			} else {
				label = rest_label(opt.prior_info[static_cast<size_t>(
				    groups[worst - obs.size()][0])]);
			}
			R.dominant.push_back({worst, label, j, NAN});
		}
	}
	return R;
}

} // namespace mpcal
