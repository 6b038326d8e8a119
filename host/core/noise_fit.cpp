#include "core/noise_fit.hpp"

#include "core/parallel.hpp"

#include "core/errors.hpp"
#include "core/quote.hpp"
#include "core/sample_collector.hpp"
#include "core/units.hpp"
#include "core/user_file.hpp"

extern "C" {
#include "mpcal/physics.h"
}

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>
#include <sstream>

namespace mpcal
{

double gauss_markov_avar(double x)
{
	if (x < 1e-3)
		return 2.0 * x / 3.0 - x * x / 2.0;
	return 2.0 / x * (1.0 - (3.0 - 4.0 * std::exp(-x) + std::exp(-2.0 * x)) / (2.0 * x));
}

namespace
{

// Flicker floor of the Allan deviation: sigma_min = sqrt(2 ln 2 / pi) B = 0.664 B
// (IEEE Std 952-1997, C.4).
const double kFlickerFactor = std::sqrt(2.0 * std::log(2.0) / M_PI);

// The parameters' covariance from the points' degrees of freedom treats the points as
// independent; the octaves of one record share its samples, which makes the
// uncertainties of the terms larger than that: on 120 synthetic series of white,
// Gauss-Markov and random-walk noise the errors ran 1.5 to 1.7 times the independent
// points' sigma. This factor makes the reported sigma cover the truth (checked on other
// series: tests/host/test_noise.cpp, NoiseFit.UncertaintyCoversTruth).
constexpr double kOctaveCorrelationFactor = 1.7;

// q / tau^2, of either sign, is what a finite filter does to white noise beyond its
// length (negative: the filter's memory lowers the short cluster times) and what
// quantisation adds (positive, white phase noise): only the other terms are reported.
struct Model {
	double a = 0, s2 = 0, c = 0, q = 0, T = 1; // N^2, sigma_b^2, K^2/3, -, tau_b
	double at(double tau) const
	{
		return a / tau + s2 * gauss_markov_avar(tau / T) + c * tau + q / (tau * tau);
	}
};

struct Fitted {
	Model m;
	double cost = INFINITY;
	bool active[4] = {false, false, false, false};
};

// The least squares on one subset of the terms (bit j: term j), feasible or not.
// The terms in the order of LinearFit's QR (the bias, the only column that depends on
// T, last): a subset's columns in this order make R's columns of a leading subset
// already triangular.
constexpr int kTermsInQrOrder[4] = {0, 2, 3, 1};

// Set only when solve_subsets solves it (which it records).
struct Subset {
	bool feasible;
	double cost;
	int cols[4], nc;
	double xs[4];
};

// min |Rs x - c| for the k x nc matrix Rs of columns of unit norm (those of R, by
// term, in the QR's order): a Householder QR of Rs and c together and back substitution. A column
// that is nearly a combination of the ones before it is left to a pivoted QR, which tells the rank.
void solve_small(const double (&R)[4][4], const double (&c)[4], size_t k, Subset &S)
{
	const size_t nc = static_cast<size_t>(S.nc);
	double M[5][4]; // M[column][row], the right side last
	for (size_t j = 0; j < nc; ++j)
		for (size_t r = 0; r < k; ++r)
			M[j][r] = R[S.cols[j]][r];
	for (size_t r = 0; r < k; ++r)
		M[nc][r] = c[r];
	constexpr double kDependent = 1e-8;
	bool dependent = false;
	for (size_t j = 0; j < nc && !dependent; ++j) {
		double tail = 0;
		for (size_t r = j + 1; r < k; ++r)
			tail += M[j][r] * M[j][r];
		const double c0 = M[j][j];
		if (!(tail > std::numeric_limits<double>::min())) {
			dependent = !(std::fabs(c0) > kDependent);
			continue;
		}
		double beta = std::sqrt(c0 * c0 + tail);
		if (c0 >= 0)
			beta = -beta;
		dependent = !(std::fabs(beta) > kDependent);
		const double inv = 1.0 / (c0 - beta), t = (beta - c0) / beta;
		for (size_t r = j + 1; r < k; ++r)
			M[j][r] *= inv;
		M[j][j] = beta;
		for (size_t l = j + 1; l <= nc; ++l) {
			double d = M[l][j];
			for (size_t r = j + 1; r < k; ++r)
				d += M[j][r] * M[l][r];
			d *= t;
			M[l][j] -= d;
			for (size_t r = j + 1; r < k; ++r)
				M[l][r] -= d * M[j][r];
		}
	}
	if (dependent) {
		using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 4, 4>;
		using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 4, 1>;
		const auto rows = static_cast<Eigen::Index>(k);
		Small Rs(rows, S.nc);
		SmallVector cs(rows);
		for (Eigen::Index r = 0; r < rows; ++r) {
			cs[r] = c[r];
			for (int j = 0; j < S.nc; ++j)
				Rs(r, j) = R[S.cols[j]][r];
		}
		const SmallVector x = Eigen::ColPivHouseholderQR<Small>(Rs).solve(cs);
		for (int j = 0; j < S.nc; ++j)
			S.xs[j] = x[j];
		return;
	}
	for (size_t j = nc; j-- > 0;) {
		double s = M[nc][j];
		for (size_t l = j + 1; l < nc; ++l)
			s -= M[l][j] * S.xs[l];
		S.xs[j] = s / M[j][j];
	}
}

Fitted solve_subsets(const double (&R)[4][4], const double (&c)[4], size_t k, size_t n,
                     double c_norm2, double outside, const double (&scale)[4], double T,
                     int allowed, double beat)
{
	Subset sub[16];
	int solved[16], n_solved = 0; // the masks solved, in order
	bool is_solved[16] = {};
	const auto solve = [&](int mask) {
		Subset &S = sub[mask];
		S.nc = 0;
		for (const int j : kTermsInQrOrder)
			if (mask & (1 << j))
				S.cols[S.nc++] = j;
		if (static_cast<size_t>(S.nc) > n)
			return;
		for (int j = 0; j < S.nc; ++j)
			if (!(scale[S.cols[j]] > 0))
				return;
		solve_small(R, c, k, S);
		S.feasible = true; // q may have either sign
		for (int j = 0; j < S.nc; ++j)
			S.feasible &= S.cols[j] == 3 || S.xs[j] >= 0;
		double cost = outside;
		for (size_t r = 0; r < k; ++r) {
			double e = -c[r];
			for (int j = 0; j < S.nc; ++j)
				e += R[S.cols[j]][r] * S.xs[j];
			cost += e * e;
		}
		S.cost = cost;
		is_solved[mask] = true;
		solved[n_solved++] = mask;
	};
	// The allowed set first: when its solution is feasible no subset can cost less (a
	// subset is the same least squares with terms held at zero). Otherwise the feasible
	// subset of least cost, the first in the order of the masks among equal costs. A
	// subset costs at least what any of its supersets' least squares costs, feasible or
	// not, so one whose superset already costs more than a feasible subset found (by
	// more than the rounding of the costs) cannot be the one, and is not solved; the
	// larger subsets are solved first for that. Against beat the same: a subset whose
	// superset costs more than beat cannot be wanted, and when the allowed set itself
	// does, none is.
	solve(allowed);
	const double margin = 1e-12 * (c_norm2 + outside);
	const auto above = [&](double cost, double than) {
		return cost > than + 1e-9 * than + margin;
	};
	if (!(is_solved[allowed] && sub[allowed].feasible)) {
		if (is_solved[allowed] && above(sub[allowed].cost, beat))
			return Fitted{};
		double found = beat;
		// the subsets of three terms, then of two, then one, each in increasing order
		static constexpr int kByTerms[] = {7, 11, 13, 14, 3, 5, 6, 9, 10, 12, 1, 2, 4, 8};
		for (const int mask : kByTerms) {
			if ((mask & ~allowed) || mask == allowed)
				continue;
			double bound = 0;
			for (int i = 0; i < n_solved; ++i)
				if ((solved[i] & mask) == mask)
					bound = std::max(bound, sub[solved[i]].cost);
			if (above(bound, found))
				continue;
			solve(mask);
			if (is_solved[mask] && sub[mask].feasible)
				found = std::min(found, sub[mask].cost);
		}
	}
	Fitted best;
	for (int kk = 0; kk < 16; ++kk) {
		const int mask = kk == 0 ? allowed : kk;
		if ((mask & ~allowed) || (kk > 0 && mask == allowed))
			continue;
		const Subset &S = sub[mask];
		if (!is_solved[mask] || !S.feasible)
			continue;
		if (S.cost < best.cost) {
			best.cost = S.cost;
			best.m = Model{};
			best.m.T = T;
			double *dst[4] = {&best.m.a, &best.m.s2, &best.m.c, &best.m.q};
			for (int j = 0; j < 4; ++j)
				best.active[j] = false;
			for (int j = 0; j < S.nc; ++j) {
				*dst[S.cols[j]] = S.xs[j] / scale[S.cols[j]];
				best.active[S.cols[j]] = true;
			}
		}
		if (kk == 0 && best.cost < INFINITY)
			break; // the allowed set is feasible
	}
	return best;
}

// Weighted non-negative least squares of (a, s2, c, q) at a fixed T over the terms in
// allowed (bit j: term j): the feasible unconstrained solution of least cost over the
// subsets of active terms (q may have either sign). Only a fit that costs less than
// beat is wanted (the best of a search so far): when none can, the cost returned is
// infinite or at least beat, and the subsets that cannot are not solved.
//
// Of the four columns only the bias's depends on T. The weighted points are reduced
// once per set of weights: a Householder QR of the white, random-walk and q columns
// (scaled to unit norm: the terms differ by many orders of magnitude), applied to the
// values too. Each T then costs its bias column, three reflections of it and one more
// reflection of it and of the values' rest: a QR of all four columns (in the order
// white, random walk, q, bias), A S = Q R. For any subset of the terms the least
// squares is then the small one on R's columns, min |R_s x - Q^T y|^2 plus the part of
// y outside the columns' span (the same solution and cost as a QR of the subset's own
// columns, without a pass over the points per subset).
// At most one point per octave of the accumulator: the arrays live in the object (the
// fit solves thousands of these small systems per channel).
class LinearFit
{
      public:
	static constexpr size_t kMaxPoints = 64;

	LinearFit(const std::vector<AllanPoint> &p, size_t k0, const std::vector<double> &w)
	    : n_(p.size() - k0)
	{
		if (n_ > kMaxPoints)
			throw std::logic_error("LinearFit: more points than octaves");
		for (size_t i = 0; i < n_; ++i) {
			const AllanPoint &q = p[k0 + i];
			const double sw = std::sqrt(w[k0 + i]);
			tau_[i] = q.tau_s;
			sw_[i] = sw;
			fixed_[0][i] = sw / q.tau_s;
			fixed_[1][i] = sw * q.tau_s;
			fixed_[2][i] = sw / (q.tau_s * q.tau_s);
			qty_[i] = sw * q.avar;
		}
		for (int j = 0; j < 3; ++j) {
			scale_[kFixedTerm[j]] = norm(fixed_[j], 0);
			if (scale_[kFixedTerm[j]] > 0)
				for (size_t i = 0; i < n_; ++i)
					fixed_[j][i] /= scale_[kFixedTerm[j]];
		}
		fixed_steps_ = std::min<size_t>(n_, 3);
		for (size_t j = 0; j < fixed_steps_; ++j) {
			reflector_[j] = make_reflector(fixed_[j], j, beta_[j]);
			for (size_t l = j + 1; l < 3; ++l)
				reflect(fixed_[j], j, reflector_[j], fixed_[l]);
			reflect(fixed_[j], j, reflector_[j], qty_);
		}
	}

	// unit_bias: the bias term's unit Allan variance at each point's tau / T when the
	// caller has it (the grid's, the same for every set of weights), else nullptr.
	Fitted at(double T, const double *unit_bias, int allowed, double beat = INFINITY) const;

      private:
	// The terms of the reduced columns, in their order in the QR; the bias last.
	static constexpr int kFixedTerm[3] = {0, 2, 3};
	static constexpr int kBiasTerm = 1;

	double norm(const double *x, size_t from) const
	{
		double s = 0;
		for (size_t i = from; i < n_; ++i)
			s += x[i] * x[i];
		return std::sqrt(s);
	}

	// The Householder reflection H = I - t v v^T (v[j] = 1, its rest stored in x below
	// row j) that takes x's rows j.. to beta e_j; returns t.
	double make_reflector(double *x, size_t j, double &beta) const
	{
		double tail = 0;
		for (size_t i = j + 1; i < n_; ++i)
			tail += x[i] * x[i];
		const double c0 = x[j];
		if (tail <= std::numeric_limits<double>::min()) {
			beta = c0;
			for (size_t i = j + 1; i < n_; ++i)
				x[i] = 0;
			return 0;
		}
		beta = std::sqrt(c0 * c0 + tail);
		if (c0 >= 0)
			beta = -beta;
		const double inv = 1.0 / (c0 - beta);
		for (size_t i = j + 1; i < n_; ++i)
			x[i] *= inv;
		return (beta - c0) / beta;
	}

	// y <- H y for the reflection of column v at row j.
	void reflect(const double *v, size_t j, double t, double *y) const
	{
		if (t == 0)
			return;
		double d = y[j];
		for (size_t i = j + 1; i < n_; ++i)
			d += v[i] * y[i];
		d *= t;
		y[j] -= d;
		for (size_t i = j + 1; i < n_; ++i)
			y[i] -= d * v[i];
	}

	size_t n_, fixed_steps_ = 0;
	double tau_[kMaxPoints], sw_[kMaxPoints];
	double fixed_[3][kMaxPoints]; // R's rows above the diagonal, the reflectors below
	double qty_[kMaxPoints];      // Q^T y after the three reflections
	double reflector_[3] = {0, 0, 0}, beta_[3] = {0, 0, 0};
	double scale_[4] = {0, 0, 0, 0};
};

Fitted LinearFit::at(double T, const double *unit_bias, int allowed, double beat) const
{
	const size_t n = n_;
	double bias[kMaxPoints], z[kMaxPoints];
	for (size_t i = 0; i < n; ++i)
		bias[i] = sw_[i] * (unit_bias ? unit_bias[i] : gauss_markov_avar(tau_[i] / T));
	double scale[4] = {scale_[0], 0, scale_[2], scale_[3]};
	scale[kBiasTerm] = norm(bias, 0);
	if (scale[kBiasTerm] > 0)
		for (size_t i = 0; i < n; ++i)
			bias[i] /= scale[kBiasTerm];
	for (size_t j = 0; j < fixed_steps_; ++j)
		reflect(fixed_[j], j, reflector_[j], bias);
	std::copy(qty_, qty_ + n, z);
	double bias_beta = 0;
	if (n > 3) {
		const double t = make_reflector(bias, 3, bias_beta);
		reflect(bias, 3, t, z);
	}
	// R (k x 4, upper triangular in the QR's order) by term, and c = the head of Q^T y.
	const size_t k = std::min<size_t>(n, 4);
	double R[4][4] = {}; // R[term][row]
	for (int j = 0; j < 3; ++j)
		for (size_t r = 0; r < k && r <= static_cast<size_t>(j); ++r)
			R[kFixedTerm[j]][r] = r == static_cast<size_t>(j) ? beta_[j] : fixed_[j][r];
	for (size_t r = 0; r < k; ++r)
		R[kBiasTerm][r] = r == 3 ? bias_beta : bias[r];
	double c[4] = {0, 0, 0, 0}, c_norm2 = 0;
	for (size_t r = 0; r < k; ++r) {
		c[r] = z[r];
		c_norm2 += z[r] * z[r];
	}
	double outside = 0;
	for (size_t i = k; i < n; ++i)
		outside += z[i] * z[i];
	return solve_subsets(R, c, k, n, c_norm2, outside, scale, T, allowed, beat);
}

// The noise type of a point from the model's local slope d ln sigma^2 / d ln tau.
AllanNoiseType type_from_slope(double mu)
{
	if (mu < -0.5)
		return AllanNoiseType::WhiteFM;
	if (mu > 0.5)
		return AllanNoiseType::RandomWalkFM;
	return AllanNoiseType::FlickerFM;
}

// The first point beyond the memory of the sensor's own filtering (and of an output
// resampler): there sigma^2 tau rises by less than 5 % (or the point's noise) per
// octave, about five filter lengths; the rest of the filter's deficit, exactly q/tau^2
// beyond its length, is the model's q term.
size_t first_white_point(const std::vector<AllanPoint> &p)
{
	size_t flattest = 0;
	double rmin = INFINITY;
	for (size_t k = 0; k + 1 < p.size(); ++k) {
		const double r = p[k + 1].avar * p[k + 1].tau_s / (p[k].avar * p[k].tau_s);
		const double noise = std::sqrt(2.0 / std::max(p[k + 1].edf, 1.0));
		if (r < 1.0 + std::max(0.05, 3.0 * noise))
			return k;
		if (r < rmin) {
			rmin = r;
			flattest = k;
		}
	}
	return flattest; // no white stretch: from where the curve is flattest
}

// Points [from, to): the noise type from the measured slope between the neighbours.
void set_types_from_data(std::vector<AllanPoint> &p, size_t from, size_t to,
                         const AllanAccumulator &acc)
{
	for (size_t k = from; k < to && k < p.size(); ++k) {
		const size_t a = k ? k - 1 : k, b = k + 1 < p.size() ? k + 1 : k;
		if (a == b || !(p[a].avar > 0) || !(p[b].avar > 0))
			continue;
		const double mu =
		    std::log(p[b].avar / p[a].avar) / std::log(p[b].tau_s / p[a].tau_s);
		acc.set_noise_type(p[k], type_from_slope(mu));
	}
}

std::string fmt(double v, int prec = 3)
{
	char b[64];
	std::snprintf(b, sizeof b, "%.*g", prec, v);
	return b;
}

// One model fitted: its terms, their reported sigmas (a, s2, c, q, ln T), the cost.
struct Candidate {
	Model m;
	bool active[4] = {false, false, false, false};
	bool allowed_gm = false, allowed_rw = false;
	Eigen::VectorXd sd = Eigen::VectorXd::Constant(5, NAN);
	double cost = INFINITY, chi2_dof = NAN;
};

// The fit of white + q and, when allowed, the bias and the random walk: the grid of
// correlation times, the weights iterated from the model (var(sigma^2) = 2 sigma^4 /
// edf, the edf for the noise type the model's slope gives, set on the points), then
// the covariance of the terms with the octaves' correlation factor.
Candidate fit_model(std::vector<AllanPoint> &p, size_t k0, bool gm, bool rw,
                    const AllanAccumulator &acc)
{
	Candidate out;
	out.allowed_gm = gm;
	out.allowed_rw = rw;
	const int allowed = 1 | (gm ? 2 : 0) | (rw ? 4 : 0) | 8;
	std::vector<double> w(p.size());
	std::vector<double> grid;
	if (gm)
		for (double T = p[k0].tau_s / 4.0; T < p.back().tau_s * 4.0;
		     T *= std::pow(2.0, 0.125))
			grid.push_back(T);
	else
		grid.push_back(1.0); // no bias term: T unused
	// The bias term's shape at the grid's correlation times, for all rounds of weights.
	const size_t n_fit = p.size() - k0;
	std::vector<double> grid_bias(grid.size() * n_fit);
	for (size_t i = 0; i < grid.size(); ++i)
		for (size_t r = 0; r < n_fit; ++r)
			grid_bias[i * n_fit + r] = gauss_markov_avar(p[k0 + r].tau_s / grid[i]);
	for (size_t k = 0; k < p.size(); ++k) {
		acc.set_noise_type(p[k], AllanNoiseType::WhiteFM);
		w[k] = p[k].edf / (2.0 * p[k].avar * p[k].avar);
	}
	Fitted best;
	size_t last_at = 0;
	for (int iter = 0; iter < 4; ++iter) {
		best = Fitted{};
		size_t at = 0;
		const LinearFit fit(p, k0, w);
		// The grid's least cost, the first point among equal ones. The last round's
		// best first: its cost, near the least, lets the fits that cannot beat it stop
		// early; the order of the others then makes no difference.
		const auto consider = [&](size_t i) {
			Fitted f =
			    fit.at(grid[i], grid_bias.data() + i * n_fit, allowed, best.cost);
			if (f.cost < best.cost || (f.cost == best.cost && i < at)) {
				best = f;
				at = i;
			}
		};
		consider(last_at);
		for (size_t i = 0; i < grid.size(); ++i)
			if (i != last_at)
				consider(i);
		last_at = at;
		// Between the grid's neighbours of the best: golden-section search in ln T, so
		// that the estimate is not held to the grid's 9 % steps. Each step keeps one of
		// its two inner points, and its cost, as an inner point of the next.
		if (gm && at > 0 && at + 1 < grid.size()) {
			const double r = (std::sqrt(5.0) - 1.0) / 2.0;
			double lo = std::log(grid[at - 1]), hi = std::log(grid[at + 1]);
			const auto cost_at = [&](double x) {
				return fit.at(std::exp(x), nullptr, allowed).cost;
			};
			double x1 = hi - r * (hi - lo), x2 = lo + r * (hi - lo);
			double c1 = cost_at(x1), c2 = cost_at(x2);
			for (int i = 0;; ++i) { // 30 steps
				const bool left = c1 < c2;
				if (left) {
					hi = x2;
					x2 = x1;
					c2 = c1;
					x1 = hi - r * (hi - lo);
				} else {
					lo = x1;
					x1 = x2;
					c1 = c2;
					x2 = lo + r * (hi - lo);
				}
				if (i == 29)
					break;
				if (left)
					c1 = cost_at(x1);
				else
					c2 = cost_at(x2);
			}
			Fitted f = fit.at(std::exp(0.5 * (lo + hi)), nullptr, allowed, best.cost);
			if (f.cost < best.cost)
				best = f;
		}
		for (size_t k = k0; k < p.size(); ++k) {
			const double tau = p[k].tau_s, mod = best.m.at(tau);
			const double mu =
			    (std::log(best.m.at(tau * 1.01)) - std::log(best.m.at(tau / 1.01))) /
			    (2.0 * std::log(1.01));
			acc.set_noise_type(p[k], type_from_slope(mu));
			w[k] = p[k].edf / (2.0 * mod * mod);
		}
	}
	out.m = best.m;
	for (int j = 0; j < 4; ++j)
		out.active[j] = best.active[j];
	const Model &m = best.m;
	// The terms of the model, the inactive ones at zero too: their sigma bounds them.
	std::vector<int> idx = {0, 3};
	if (gm)
		idx.push_back(1);
	if (rw)
		idx.push_back(2);
	if (gm && best.active[1])
		idx.push_back(4);
	const size_t n = p.size() - k0;
	Eigen::MatrixXd J(n, idx.size());
	double chi2 = 0;
	for (size_t i = 0; i < n; ++i) {
		const AllanPoint &q = p[k0 + i];
		const double sw = std::sqrt(w[k0 + i]), tau = q.tau_s;
		chi2 += w[k0 + i] * std::pow(q.avar - m.at(tau), 2);
		for (size_t j = 0; j < idx.size(); ++j) {
			double d = 0;
			switch (idx[j]) {
			case 0:
				d = 1.0 / tau;
				break;
			case 1:
				d = gauss_markov_avar(tau / m.T);
				break;
			case 2:
				d = tau;
				break;
			case 3:
				d = 1.0 / (tau * tau);
				break;
			case 4: { // d/d ln T
				const double h = 1e-4;
				d = m.s2 *
				    (gauss_markov_avar(tau / (m.T * std::exp(h))) -
				     gauss_markov_avar(tau / (m.T * std::exp(-h)))) /
				    (2 * h);
				break;
			}
			}
			J(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = sw * d;
		}
	}
	out.cost = chi2;
	out.chi2_dof = n > idx.size() ? chi2 / static_cast<double>(n - idx.size()) : NAN;
	// A model that misses the points by more than their noise says so in its sigmas.
	const double birge =
	    std::isfinite(out.chi2_dof) ? std::sqrt(std::max(1.0, out.chi2_dof)) : 1.0;
	if (n >= idx.size()) {
		// Columns scaled to unit norm: the terms differ by many orders of magnitude.
		const Eigen::VectorXd scale = J.colwise().norm().transpose().cwiseMax(1e-300);
		const Eigen::MatrixXd Js = J * scale.cwiseInverse().asDiagonal();
		const Eigen::MatrixXd cov =
		    (Js.transpose() * Js).completeOrthogonalDecomposition().pseudoInverse();
		for (size_t j = 0; j < idx.size(); ++j) {
			const auto e = static_cast<Eigen::Index>(j);
			out.sd[idx[j]] = kOctaveCorrelationFactor * birge *
			                 std::sqrt(std::max(0.0, cov(e, e))) / scale[e];
		}
	}
	return out;
}

// The four models of an axis's backward elimination (below), each fitted on a copy of
// the points: a fit leaves its noise types and intervals on the points and depends on
// nothing else they carry, so the fits are independent and the chosen model's copy is
// the points as that fit left them.
struct AxisCandidates {
	static constexpr bool kBias[4] = {true, true, false, false};
	static constexpr bool kRandomWalk[4] = {true, false, true, false};
	bool enough = false;
	size_t k0 = 0;
	Candidate fit[4];
	std::vector<AllanPoint> points[4];
};

AxisNoiseFit choose_axis_noise(std::vector<AllanPoint> &p, const AxisCandidates &f,
                               const AllanAccumulator &acc)
{
	AxisNoiseFit out;
	if (!f.enough) {
		out.white_reason = out.bias_reason = out.random_walk_reason = out.flicker_reason =
		    "fewer than 4 octaves of cluster times: the record is too short";
		return out;
	}
	const size_t k0 = f.k0;
	out.fit_tau_min_s = p[k0].tau_s;
	out.fit_tau_max_s = p.back().tau_s;
	// Backward elimination from the model with both the bias and the random walk: a
	// term stays when leaving it out raises chi2 by more than 4 (two sigma), in the
	// octaves' effective units (chi2 over the correlation factor squared). A term the
	// data cannot tell from another (a short correlation time looks white, a long one
	// like a random walk) is tested alone against white noise.
	const Candidate &full = f.fit[0], &no_rw = f.fit[1], &no_gm = f.fit[2], &white = f.fit[3];
	auto gm_in_range = [&](const Candidate &c) {
		return c.active[1] && c.m.T > out.fit_tau_min_s / 2 &&
		       c.m.T < out.fit_tau_max_s / 2;
	};
	auto gain = [](const Candidate &small, const Candidate &big) {
		return (small.cost - big.cost) /
		       (kOctaveCorrelationFactor * kOctaveCorrelationFactor);
	};
	const double kKeep = 4.0;
	const bool keep_gm = gm_in_range(full) && gain(no_gm, full) > kKeep;
	const bool keep_rw = full.active[2] && gain(no_rw, full) > kKeep;
	const double gm_alone = gm_in_range(no_rw) ? gain(white, no_rw) : 0.0;
	const double rw_alone = no_gm.active[2] ? gain(white, no_gm) : 0.0;
	const Candidate *best = &white;
	if (keep_gm && keep_rw)
		best = &full;
	else if (keep_gm)
		best = gm_alone > kKeep ? &no_rw : &white;
	else if (keep_rw)
		best = rw_alone > kKeep ? &no_gm : &white;
	else if (std::max(gm_alone, rw_alone) > kKeep)
		best = gm_alone >= rw_alone ? &no_rw : &no_gm;
	// The noise types and intervals of the chosen model stay on the points.
	const Candidate chosen = *best;
	p = f.points[best - f.fit];
	set_types_from_data(p, 0, k0, acc); // not fitted: the model says nothing there
	const Model &m = chosen.m;
	const Eigen::VectorXd &sd = chosen.sd;
	out.chi2_dof = chosen.chi2_dof;
	AxisNoise &r = out.noise;
	const std::string range =
	    "cluster times " + fmt(out.fit_tau_min_s) + " to " + fmt(out.fit_tau_max_s) + " s";
	// White noise: N = sqrt(a).
	if (chosen.active[0] && m.a > 2.0 * sd[0]) {
		r.white = std::sqrt(m.a);
		r.white_sigma = sd[0] / (2.0 * r.white);
	} else {
		out.white_reason = "no white noise seen at " + range;
	}
	// Gauss-Markov bias and random walk, as the chosen model has them; a term it left
	// out is bounded by the model that has it.
	if (chosen.allowed_gm) {
		r.bias_sigma = std::sqrt(m.s2);
		r.bias_sigma_sigma = sd[1] / (2.0 * r.bias_sigma);
		r.bias_tau_s = m.T;
		r.bias_tau_s_sigma = m.T * sd[4];
	} else {
		const Candidate &with = chosen.allowed_rw ? full : no_rw;
		if (with.active[1] && with.m.s2 > 2.0 * with.sd[1])
			out.bias_reason = "a correlated bias is seen but its correlation time (" +
			                  fmt(with.m.T) + " s) is not resolved at " + range;
		else
			out.bias_reason =
			    "no bias instability resolved beside the other terms at " + range;
		out.bias_sigma_upper = std::sqrt(with.m.s2 + 2.0 * with.sd[1]);
	}
	if (chosen.allowed_rw) {
		r.random_walk = std::sqrt(3.0 * m.c);
		r.random_walk_sigma = 3.0 * sd[2] / (2.0 * r.random_walk);
	} else {
		const Candidate &with = chosen.allowed_gm ? full : no_gm;
		out.random_walk_reason =
		    "no rise of the Allan deviation above the other terms up to "
		    "the longest cluster time (" +
		    fmt(out.fit_tau_max_s) +
		    " s): a longer record is needed to resolve a random walk";
		out.random_walk_upper = std::sqrt(3.0 * (with.m.c + 2.0 * with.sd[2]));
	}
	// Flicker floor: the minimum of the deviation, resolved when the curve rises again.
	size_t kmin = k0;
	for (size_t k = k0; k < p.size(); ++k)
		if (p[k].avar < p[kmin].avar)
			kmin = k;
	const double dmin = p[kmin].adev();
	if (kmin + 1 < p.size()) {
		r.flicker = dmin / kFlickerFactor;
		r.flicker_tau_s = p[kmin].tau_s;
		r.flicker_sigma = (p[kmin].adev_hi - p[kmin].adev_lo) / 2.0 / kFlickerFactor;
	} else {
		out.flicker_reason =
		    "the Allan deviation still falls at the longest cluster time (" +
		    fmt(p[kmin].tau_s) + " s): the floor is below " + fmt(dmin / kFlickerFactor) +
		    " (as B)";
		out.flicker_upper = dmin / kFlickerFactor;
	}
	return out;
}

} // namespace

struct AxesNoiseFit::State {
	std::vector<std::vector<AllanPoint> *> axes;
	const AllanAccumulator &acc;
	std::vector<AxisCandidates> f;
};

AxesNoiseFit::AxesNoiseFit(const std::vector<std::vector<AllanPoint> *> &axes,
                           const AllanAccumulator &acc)
    : s_(new State{axes, acc, std::vector<AxisCandidates>(axes.size())})
{
	for (size_t a = 0; a < axes.size(); ++a) {
		s_->f[a].enough = axes[a]->size() >= 4;
		if (s_->f[a].enough)
			s_->f[a].k0 = first_white_point(*axes[a]);
	}
}

AxesNoiseFit::~AxesNoiseFit() = default;

size_t AxesNoiseFit::tasks() const
{
	return 4 * s_->axes.size();
}

void AxesNoiseFit::run(size_t i)
{
	// The models with the bias first: their grid of correlation times makes them the
	// longest, so that two threads taking the tasks in turn end together.
	const size_t n = s_->axes.size(), a = i % n, j = i / n;
	AxisCandidates &f = s_->f[a];
	if (!f.enough)
		return;
	f.points[j] = *s_->axes[a];
	f.fit[j] = fit_model(f.points[j], f.k0, AxisCandidates::kBias[j],
	                     AxisCandidates::kRandomWalk[j], s_->acc);
}

std::vector<AxisNoiseFit> AxesNoiseFit::result()
{
	std::vector<AxisNoiseFit> out(s_->axes.size());
	for (size_t a = 0; a < out.size(); ++a)
		out[a] = choose_axis_noise(*s_->axes[a], s_->f[a], s_->acc);
	return out;
}

std::vector<AxisNoiseFit> fit_axes_noise(const std::vector<std::vector<AllanPoint> *> &axes,
                                         const AllanAccumulator &acc)
{
	AxesNoiseFit fit(axes, acc);
	run_tasks(fit.tasks(), [&](size_t i) { fit.run(i); });
	return fit.result();
}

AxisNoiseFit fit_axis_noise(std::vector<AllanPoint> &p, const AllanAccumulator &acc)
{
	return fit_axes_noise({&p}, acc)[0];
}

// ---- measuring: samples in, Allan points and fits out

namespace
{

constexpr size_t kMinSamples = 1000;
constexpr size_t kProbe = 401; // samples whose median step gives the period

class NoiseStream
{
      public:
	explicit NoiseStream(NoiseMeasurement &m) : m_(m)
	{
	}

	// One sample: t in seconds (its own time base per input), the values (gyro and
	// temperatures NaN when absent).
	void sample(double t, const double acc[3], const double gyr[3], const double temp[3])
	{
		if (!acc_) {
			Pending p{t, {}, new_input_};
			new_input_ = false;
			std::copy(acc, acc + 3, p.v);
			std::copy(gyr, gyr + 3, p.v + 3);
			std::copy(temp, temp + 3, p.v + 6);
			probe_.push_back(p);
			if (probe_.size() == kProbe)
				start();
			return;
		}
		feed(t, acc, gyr, temp);
	}
	// The next input: its time base is its own, and it follows no sample of the last.
	void next_input()
	{
		if (acc_)
			acc_->reset();
		new_input_ = true;
	}
	// Samples the sequence numbers show lost: the next sample starts a segment (the
	// time step shows the same before the period is known).
	void lost(size_t n)
	{
		m_.lost_samples += n;
		if (acc_)
			acc_->reset();
	}
	void finish(const std::string &what);
	// finish in parts: the channels' points and the axes whose models are fitted, then,
	// with those fits, the rest.
	std::vector<std::vector<AllanPoint> *> finish_points(const std::string &what);
	const AllanAccumulator &accumulator() const
	{
		return *acc_;
	}
	void finish_with(const std::vector<AxisNoiseFit> &fits, const std::string &what);

      private:
	struct Pending {
		double t;
		double v[9];
		bool starts_input;
	};
	void start();
	void feed(double t, const double acc[3], const double gyr[3], const double temp[3]);

	NoiseMeasurement &m_;
	std::vector<Pending> probe_;
	bool new_input_ = true;
	std::unique_ptr<AllanAccumulator> acc_;
	bool gyro_ = false, temps_ = false;
	double period_ = 0, last_t_ = 0, hold_temp_[3] = {NAN, NAN, NAN};
	std::vector<double> x_;
	// 1-s block means, for the check that the sensor did not move.
	size_t block_n_ = 0, block_len_ = 1;
	double block_sum_[6] = {0, 0, 0, 0, 0, 0};
	double block_min_[6], block_max_[6];
	bool any_block_ = false;
};

void NoiseStream::start()
{
	std::vector<double> steps;
	for (size_t i = 1; i < probe_.size(); ++i)
		if (!probe_[i].starts_input)
			steps.push_back(probe_[i].t - probe_[i - 1].t);
	if (steps.empty())
		throw InputError(m_.sources.back() + ": inputs of a sample each: no sample period");
	std::nth_element(steps.begin(), steps.begin() + steps.size() / 2, steps.end());
	period_ = steps[steps.size() / 2];
	if (!(period_ > 0))
		throw InputError(m_.sources.back() +
		                 ": time does not advance in the first samples");
	m_.rate_hz = 1.0 / period_;
	gyro_ = std::isfinite(probe_[0].v[3]);
	temps_ = std::isfinite(probe_[0].v[6]) || std::isfinite(probe_[0].v[7]);
	const size_t C = 3 + (gyro_ ? 3 : 0) + (temps_ ? 3 : 0);
	acc_ = std::make_unique<AllanAccumulator>(C);
	x_.resize(C);
	m_.has_gyro = gyro_;
	block_len_ = std::max<size_t>(1, static_cast<size_t>(std::lround(m_.rate_hz)));
	std::fill(block_min_, block_min_ + 6, INFINITY);
	std::fill(block_max_, block_max_ + 6, -INFINITY);
	std::vector<Pending> p;
	p.swap(probe_);
	for (const Pending &q : p) {
		if (q.starts_input) {
			acc_->reset();
			new_input_ = true;
		}
		feed(q.t, q.v, q.v + 3, q.v + 6);
	}
}

void NoiseStream::feed(double t, const double acc[3], const double gyr[3], const double temp[3])
{
	if (!new_input_) {
		const double dt = t - last_t_;
		if (!(dt > 0))
			throw InputError(m_.sources.back() + ": time does not advance at " +
			                 fmt(t, 12) + " s");
		if (dt > 1.5 * period_) {
			++m_.gaps;
			acc_->reset();
		}
	}
	new_input_ = false;
	last_t_ = t;
	size_t c = 0;
	for (int k = 0; k < 3; ++k)
		x_[c++] = acc[k];
	if (gyro_) {
		if (!std::isfinite(gyr[0])) { // a sample without gyro values: not usable
			++m_.lost_samples;
			acc_->reset();
			return;
		}
		for (int k = 0; k < 3; ++k)
			x_[c++] = gyr[k];
	}
	if (temps_)
		for (int k = 0; k < 3; ++k) {
			// temperature words may come less often than samples: hold the last
			if (std::isfinite(temp[k]))
				hold_temp_[k] = temp[k];
			x_[c++] = std::isfinite(hold_temp_[k]) ? hold_temp_[k] : 0.0;
		}
	acc_->add(x_.data());
	const int nb = gyro_ ? 6 : 3;
	for (int k = 0; k < nb; ++k)
		block_sum_[k] += x_[static_cast<size_t>(k)];
	if (++block_n_ == block_len_) {
		for (int k = 0; k < nb; ++k) {
			const double mean = block_sum_[k] / static_cast<double>(block_len_);
			block_min_[k] = std::min(block_min_[k], mean);
			block_max_[k] = std::max(block_max_[k], mean);
			block_sum_[k] = 0;
		}
		block_n_ = 0;
		any_block_ = true;
	}
}

const char *const kAxis = "xyz";

std::vector<std::vector<AllanPoint> *> NoiseStream::finish_points(const std::string &what)
{
	if (!acc_ || acc_->samples() < kMinSamples) {
		const size_t n = acc_ ? acc_->samples() : probe_.size();
		throw InputError(what + ": " + std::to_string(n) +
		                 " samples: too short a record for an Allan deviation (at least " +
		                 std::to_string(kMinSamples) +
		                 "; the cluster times reach a tenth of the record, so a static "
		                 "recording of hours resolves the bias terms)");
	}
	m_.samples = acc_->samples();
	m_.segments = acc_->segments();
	m_.longest_segment = acc_->longest_segment();
	m_.duration_s = static_cast<double>(m_.samples) / m_.rate_hz;
	const std::string au = unit_name(m_.accel_unit), gu = unit_name(m_.gyro_unit);
	size_t c = 0;
	for (int k = 0; k < 3; ++k)
		m_.channels.push_back(
		    {std::string("a") + kAxis[k], au, acc_->points(c++, m_.rate_hz)});
	if (gyro_)
		for (int k = 0; k < 3; ++k)
			m_.channels.push_back(
			    {std::string("g") + kAxis[k], gu, acc_->points(c++, m_.rate_hz)});
	if (temps_)
		for (int k = 0; k < 3; ++k)
			m_.channels.push_back(
			    {std::string("temp_") + kAxis[k], "C", acc_->points(c++, m_.rate_hz)});
	std::vector<std::vector<AllanPoint> *> axes;
	for (size_t k = 0; k < (gyro_ ? 6u : 3u); ++k)
		axes.push_back(&m_.channels[k].points);
	return axes;
}

void NoiseStream::finish_with(const std::vector<AxisNoiseFit> &fits, const std::string &what)
{
	for (size_t k = 0; k < 3; ++k) {
		m_.accel[k] = fits[k];
		if (gyro_)
			m_.gyro[k] = fits[3 + k];
	}
	// Temperatures get no model: the noise type of each point from the measured slope.
	for (ChannelAllan &ch : m_.channels)
		if (ch.unit == "C")
			set_types_from_data(ch.points, 0, ch.points.size(), *acc_);
	if (any_block_) {
		// The 1-s means of a static sensor move by its bias drift, a few mg or a few
		// tenths of a degree per second over hours; a pose change moves them by more.
		const double alim = 0.05 / to_si(m_.accel_unit) * MPCAL_STANDARD_GRAVITY_MPS2;
		const double glim = 2.0 * MPCAL_DEG2RAD / to_si(m_.gyro_unit);
		for (int k = 0; k < (gyro_ ? 6 : 3); ++k) {
			const double span = block_max_[k] - block_min_[k];
			if (span > (k < 3 ? alim : glim))
				m_.warnings.push_back(
				    what + ": not a static recording? the 1-s means of " +
				    m_.channels[static_cast<size_t>(k)].name + " span " +
				    fmt(span) + " " + m_.channels[static_cast<size_t>(k)].unit +
				    " (more than a resting sensor drifts): the Allan deviation of "
				    "a "
				    "moving sensor measures the motion, not the noise");
		}
	}
	if (m_.lost_samples || m_.gaps)
		m_.warnings.push_back(what + ": " + std::to_string(m_.lost_samples) +
		                      " samples lost and " + std::to_string(m_.gaps) +
		                      " gaps in time: the record was split into " +
		                      std::to_string(m_.segments) +
		                      " segments, and only clusters within one are differenced");
}

void NoiseStream::finish(const std::string &what)
{
	const std::vector<std::vector<AllanPoint> *> axes = finish_points(what);
	finish_with(fit_axes_noise(axes, *acc_), what);
}

// A recording's samples into the stream.
class RecordingSink : public RawSampleSink
{
      public:
	RecordingSink(NoiseStream &s, bool keep_calibrated) : s_(s), keep_(keep_calibrated)
	{
	}
	void add(const mpcal_sample &x) override
	{
		SampleValues v;
		switch (sample_values(x, keep_, v)) {
		case SampleUse::Use:
			break;
		case SampleUse::CalibratedRefused:
			++refused_;
			return;
		case SampleUse::Incomplete:
			s_.lost(1);
			return;
		case SampleUse::NoAccel:
			return;
		}
		if (first_) {
			t0_ = x.t_ns;
			first_ = false;
		}
		const double a[3] = {v.acc[0], v.acc[1], v.acc[2]};
		const double g[3] = {v.gyr[0], v.gyr[1], v.gyr[2]};
		s_.sample(static_cast<double>(x.t_ns - t0_) * 1e-9, a, g, v.temp);
	}
	void add_gap(uint32_t, uint32_t count) override
	{
		s_.lost(count);
	}
	size_t refused() const
	{
		return refused_;
	}

      private:
	NoiseStream &s_;
	bool keep_;
	bool first_ = true;
	uint64_t t0_ = 0;
	size_t refused_ = 0;
};

std::string joined(const std::vector<std::string> &v)
{
	std::string s;
	for (const auto &x : v)
		s += (s.empty() ? "" : ", ") + x;
	return s;
}

} // namespace

NoiseMeasurement measure_noise(const std::vector<std::string> &inputs, const InputOptions &o)
{
	NoiseMeasurement m;
	NoiseStream st(m);
	bool first = true;
	for (const std::string &path : inputs) {
		m.sources.push_back(path);
		const InputFormat f = o.format == InputFormat::Auto ? sniff_format(path) : o.format;
		const char *fname = f == InputFormat::Recording ? "recording"
		                    : f == InputFormat::Candump ? "candump"
		                                                : "text";
		if (!first && m.format != fname)
			m.format = "mixed";
		else
			m.format = fname;
		st.next_input();
		if (f == InputFormat::Recording) {
			// The recording is never held: samples go to the accumulator as read.
			RecordingSink sink(st, o.keep_calibrated);
			const RecordingScan scan = scan_recording(path, o, sink);
			m.damaged_parts += scan.damage.damaged_parts;
			if (sink.refused())
				throw InputError(
				    path + ": " + std::to_string(sink.refused()) +
				    " samples carry only calibrated accelerometer values "
				    "(adisd applied a calibration): record with the "
				    "calibration off, or measure the calibrated output "
				    "with --keep-calibrated");
			if (first) {
				m.accel_unit = AccelUnit::G;
				m.gyro_unit = GyroUnit::DPS;
			} else if (m.accel_unit != AccelUnit::G || m.gyro_unit != GyroUnit::DPS) {
				throw InputError(path +
				                 ": its units differ from the first input's");
			}
		} else {
			const Series s = read_input(path, o);
			if (!first && (s.accel_unit != m.accel_unit || s.gyro_unit != m.gyro_unit))
				throw InputError(path + ": its units (" + unit_name(s.accel_unit) +
				                 ", " + unit_name(s.gyro_unit) +
				                 ") differ from the first input's");
			m.accel_unit = s.accel_unit;
			m.gyro_unit = s.gyro_unit;
			m.damaged_parts += s.damaged_parts;
			m.lost_samples += s.lost_samples;
			const double nan3[3] = {NAN, NAN, NAN};
			for (size_t i = 0; i < s.size(); ++i) {
				const double a[3] = {s.acc[i][0], s.acc[i][1], s.acc[i][2]};
				double g[3] = {NAN, NAN, NAN}, tp[3] = {NAN, NAN, NAN};
				if (s.has_gyro())
					for (int k = 0; k < 3; ++k)
						g[k] = s.gyr[i][k];
				if (s.has_temp())
					tp[0] = tp[1] = tp[2] = s.temp[i];
				st.sample(s.t[i], a, s.has_gyro() ? g : nan3,
				          s.has_temp() ? tp : nan3);
			}
		}
		first = false;
	}
	st.finish(joined(inputs));
	// One temperature column (text, CAN) gives three identical channels: keep one.
	if (m.format != "recording") {
		auto it = std::find_if(m.channels.begin(), m.channels.end(),
		                       [](const ChannelAllan &c) { return c.name == "temp_x"; });
		if (it != m.channels.end()) {
			it->name = "temp";
			m.channels.erase(it + 1, std::min(it + 3, m.channels.end()));
		}
	}
	return m;
}

struct StagedNoiseMeasurement::State {
	State(size_t b, size_t e) : begin(b), end(e), next(b)
	{
	}
	size_t begin, end;
	NoiseMeasurement m;
	NoiseStream st{m};
	bool meta = false;
	size_t next; // the next sample to feed
	enum class Stage { Feed, Points, Fits, Fitted, Failed } stage = Stage::Feed;
	std::unique_ptr<AxesNoiseFit> fit;
	size_t next_task = 0;
	std::exception_ptr error;

	std::string what(const Series &meta_of) const
	{
		return meta_of.source + " samples " + std::to_string(begin) + "-" +
		       std::to_string(end);
	}
	void take_meta(const Series &s)
	{
		if (meta)
			return;
		m.sources.push_back(s.source);
		m.format = s.format;
		m.accel_unit = s.accel_unit;
		m.gyro_unit = s.gyro_unit;
		meta = true;
	}
	// Up to n more samples into the stream; true when all are in.
	bool feed(const Series &s, size_t n)
	{
		const double nan3[3] = {NAN, NAN, NAN};
		const size_t stop = std::min(end, s.size());
		for (; next < stop && n > 0; ++next, --n) {
			const double a[3] = {s.acc[next][0], s.acc[next][1], s.acc[next][2]};
			double g[3] = {NAN, NAN, NAN};
			if (s.has_gyro())
				for (int k = 0; k < 3; ++k)
					g[k] = s.gyr[next][k];
			st.sample(s.t[next], a, g, nan3);
		}
		return next >= stop;
	}
	// The samples all in: the channels' points, and the candidate models to fit.
	void begin_fits(const Series &meta_of)
	{
		fit = std::make_unique<AxesNoiseFit>(st.finish_points(what(meta_of)),
		                                     st.accumulator());
		stage = Stage::Fits;
	}
};

StagedNoiseMeasurement::StagedNoiseMeasurement(size_t begin, size_t end)
    : s_(std::make_unique<State>(begin, end))
{
}

StagedNoiseMeasurement::~StagedNoiseMeasurement() = default;

size_t StagedNoiseMeasurement::begin() const
{
	return s_->begin;
}

size_t StagedNoiseMeasurement::end() const
{
	return s_->end;
}

bool StagedNoiseMeasurement::step(const Series &meta, const Series &samples)
{
	using Stage = State::Stage;
	State &z = *s_;
	try {
		z.take_meta(meta);
		switch (z.stage) {
		case Stage::Feed:
			// a few hundred samples: about 0.05 ms of Allan sums
			if (z.feed(samples, 256))
				z.stage = Stage::Points;
			return true;
		case Stage::Points:
			z.begin_fits(meta);
			return true;
		case Stage::Fits:
			if (z.next_task < z.fit->tasks()) {
				z.fit->run(z.next_task++);
				return true;
			}
			z.stage = Stage::Fitted;
			return false;
		case Stage::Fitted:
		case Stage::Failed:
			return false;
		}
	} catch (...) {
		// measure_noise would have thrown the same: result() does
		z.error = std::current_exception();
		z.stage = Stage::Failed;
	}
	return false;
}

NoiseMeasurement StagedNoiseMeasurement::result(const Series &meta, const Series &samples)
{
	using Stage = State::Stage;
	State &z = *s_;
	if (z.error)
		std::rethrow_exception(z.error);
	z.take_meta(meta);
	if (z.stage == Stage::Feed) {
		z.feed(samples, SIZE_MAX);
		z.stage = Stage::Points;
	}
	if (z.stage == Stage::Points)
		z.begin_fits(meta);
	const size_t done = z.next_task;
	run_tasks(z.fit->tasks() - done, [&](size_t i) { z.fit->run(done + i); });
	z.next_task = z.fit->tasks();
	z.st.finish_with(z.fit->result(), z.what(meta));
	z.stage = Stage::Fitted;
	return std::move(z.m);
}

NoiseMeasurement measure_noise(const Series &s, size_t begin, size_t end)
{
	return StagedNoiseMeasurement(begin, end).result(s, s);
}

NoiseModel noise_model_of(const NoiseMeasurement &m, const std::string &origin)
{
	NoiseModel n;
	for (int k = 0; k < 3; ++k) {
		n.accel.axis[k] = m.accel[k].noise;
		n.gyro.axis[k] = m.gyro[k].noise;
	}
	n.has_gyro = m.has_gyro;
	n.source = NoiseSource::Measured;
	n.origin = origin;
	return n;
}

NoiseModel estimate_noise_model(const Series &s, size_t begin, size_t end)
{
	const NoiseMeasurement m = measure_noise(s, begin, end);
	std::ostringstream o;
	o.precision(4);
	o << "measured on " << s.source << " " << s.t[begin] << "-"
	  << s.t[std::min(end, s.size()) - 1] << " s";
	return noise_model_of(m, o.str());
}

// ---- noise.json

namespace
{

using json = nlohmann::ordered_json;

json num(double v)
{
	return std::isfinite(v) ? json(v) : json(nullptr);
}

json axis_json(const AxisNoiseFit &f)
{
	const AxisNoise &n = f.noise;
	json j;
	j["white"] = num(n.white);
	j["white_sigma"] = num(n.white_sigma);
	j["bias_sigma"] = num(n.bias_sigma);
	j["bias_sigma_sigma"] = num(n.bias_sigma_sigma);
	j["bias_tau_s"] = num(n.bias_tau_s);
	j["bias_tau_s_sigma"] = num(n.bias_tau_s_sigma);
	j["random_walk"] = num(n.random_walk);
	j["random_walk_sigma"] = num(n.random_walk_sigma);
	j["flicker"] = num(n.flicker);
	j["flicker_sigma"] = num(n.flicker_sigma);
	j["flicker_tau_s"] = num(n.flicker_tau_s);
	json un = json::object();
	auto say = [&](const char *k, const std::string &why, double upper) {
		if (why.empty())
			return;
		un[k] = {{"reason", why}, {"upper_bound", num(upper)}};
	};
	say("white", f.white_reason, NAN);
	say("bias", f.bias_reason, f.bias_sigma_upper);
	say("random_walk", f.random_walk_reason, f.random_walk_upper);
	say("flicker", f.flicker_reason, f.flicker_upper);
	j["unresolved"] = un;
	j["fit_tau_s"] = {num(f.fit_tau_min_s), num(f.fit_tau_max_s)};
	j["fit_chi2_dof"] = num(f.chi2_dof);
	return j;
}

AxisNoise axis_from_json(const json &j, const std::string &where)
{
	if (!j.is_object())
		throw InputError(where + ": not an object");
	AxisNoise n;
	auto get = [&](const char *k, double &dst) {
		if (!j.contains(k) || j[k].is_null())
			return;
		if (!j[k].is_number() || !std::isfinite(j[k].get<double>()) ||
		    j[k].get<double>() < 0)
			throw InputError(where + "." + k + ": not a non-negative number or null");
		dst = j[k].get<double>();
	};
	get("white", n.white);
	get("white_sigma", n.white_sigma);
	get("bias_sigma", n.bias_sigma);
	get("bias_sigma_sigma", n.bias_sigma_sigma);
	get("bias_tau_s", n.bias_tau_s);
	get("bias_tau_s_sigma", n.bias_tau_s_sigma);
	get("random_walk", n.random_walk);
	get("random_walk_sigma", n.random_walk_sigma);
	get("flicker", n.flicker);
	get("flicker_sigma", n.flicker_sigma);
	get("flicker_tau_s", n.flicker_tau_s);
	if (std::isfinite(n.bias_sigma) != std::isfinite(n.bias_tau_s))
		throw InputError(where +
		                 ": bias_sigma and bias_tau_s come together (both or neither)");
	if (std::isfinite(n.bias_tau_s) && !(n.bias_tau_s > 0))
		throw InputError(where + ".bias_tau_s: must be positive");
	if (!n.has_white())
		throw InputError(where + ".white: missing or zero (every model has white noise)");
	return n;
}

json triad_json(const AxisNoiseFit f[3])
{
	json j;
	for (int k = 0; k < 3; ++k)
		j[std::string(1, kAxis[k])] = axis_json(f[k]);
	return j;
}

json points_json(const ChannelAllan &c)
{
	json j;
	j["unit"] = c.unit;
	json tau = json::array(), adev = json::array(), lo = json::array(), hi = json::array(),
	     edf = json::array(), type = json::array();
	for (const AllanPoint &p : c.points) {
		tau.push_back(p.tau_s);
		adev.push_back(p.adev());
		lo.push_back(num(p.adev_lo));
		hi.push_back(num(p.adev_hi));
		edf.push_back(p.edf);
		type.push_back(allan_noise_name(p.noise_type));
	}
	j["tau_s"] = tau;
	j["adev"] = adev;
	j["adev_lo"] = lo;
	j["adev_hi"] = hi;
	j["edf"] = edf;
	j["noise_type"] = type;
	return j;
}

} // namespace

json noise_json(const NoiseMeasurement &m)
{
	json j;
	j["format"] = "mpcal-noise";
	j["version"] = 1;
	j["sources"] = m.sources;
	j["input_format"] = m.format;
	j["rate_hz"] = m.rate_hz;
	j["samples"] = m.samples;
	j["duration_s"] = m.duration_s;
	j["segments"] = m.segments;
	j["lost_samples"] = m.lost_samples;
	j["accel_unit"] = unit_name(m.accel_unit);
	j["gyro_unit"] = unit_name(m.gyro_unit);
	j["white_convention"] =
	    "Allan: sigma_Allan(tau) = white / sqrt(tau); a one-sided density over the "
	    "Nyquist band is sqrt(2) times larger";
	j["accelerometer"] = triad_json(m.accel);
	if (m.has_gyro)
		j["gyroscope"] = triad_json(m.gyro);
	j["confidence"] = "adev_lo/adev_hi: 68.3 % chi-squared interval, degrees of freedom of "
	                  "NIST SP 1065 Table 5 for the noise type";
	json ch;
	for (const ChannelAllan &c : m.channels)
		ch[c.name] = points_json(c);
	j["allan"] = ch;
	j["warnings"] = m.warnings;
	return j;
}

void write_noise_json(const std::string &path, const NoiseMeasurement &m)
{
	write_user_file(path, noise_json(m).dump(2) + "\n");
}

NoiseModel noise_model_from_json(const nlohmann::json &j, const std::string &name)
{
	if (!j.is_object() || !j.contains("format") || j["format"] != "mpcal-noise")
		throw InputError(name + ": not an mpcal noise file (\"format\": \"mpcal-noise\")");
	if (!j.contains("version") || j["version"] != 1)
		throw InputError(name + ": unknown noise file version (this mpcal reads 1)");
	if (!j.contains("accelerometer"))
		throw InputError(name + ": no \"accelerometer\" section");
	NoiseModel n;
	auto triad = [&](const char *key, TriadNoise &t) {
		const auto &s = j[key];
		for (int k = 0; k < 3; ++k) {
			const std::string a(1, kAxis[k]);
			if (!s.is_object() || !s.contains(a))
				throw InputError(name + ": " + key + "." + a + " missing");
			t.axis[k] = axis_from_json(s[a], name + ": " + key + "." + a);
		}
	};
	triad("accelerometer", n.accel);
	if (j.contains("gyroscope")) {
		triad("gyroscope", n.gyro);
		n.has_gyro = true;
	}
	// the units the values are in: a model in g is not one in m/s2
	auto unit = [&](const char *key, bool needed, auto parse) {
		if (!needed)
			return std::string();
		if (!j.contains(key) || !j[key].is_string())
			throw InputError(name + ": no \"" + key + "\" (the unit of the values)");
		const std::string u = j[key].get<std::string>();
		try {
			parse(u);
		} catch (const UsageError &) {
			throw InputError(name + ": " + key + " \"" + quote(u) +
			                 "\" is not a unit mpcal knows");
		}
		return u;
	};
	n.accel_unit = unit("accel_unit", true, parse_accel_unit);
	n.gyro_unit = unit("gyro_unit", n.has_gyro, parse_gyro_unit);
	n.source = NoiseSource::Given;
	n.origin = name;
	return n;
}

NoiseModel read_noise_model(const std::string &path)
{
	const std::string text = read_user_file(path, 64u << 20);
	nlohmann::json j;
	try {
		j = nlohmann::json::parse(text);
	} catch (const nlohmann::json::parse_error &e) {
		throw InputError(path + ": not valid JSON (byte " + std::to_string(e.byte) + ")");
	}
	return noise_model_from_json(j, path);
}

// ---- the calibration file's section, Kalibr, CSV, report

namespace
{

// The largest of the three axes' values of a term (NaN when any is unresolved).
double worst(const TriadNoise &t, double AxisNoise::*f)
{
	double v = 0;
	for (const AxisNoise &a : t.axis) {
		if (!std::isfinite(a.*f))
			return NAN;
		v = std::max(v, a.*f);
	}
	return v;
}

} // namespace

json calibration_noise_section(const NoiseModel &n, AccelUnit au, GyroUnit gu, double rate_hz)
{
	json j;
	j["origin"] = n.origin;
	j["update_rate_hz"] = rate_hz;
	const double as = to_si(au), gs = to_si(gu);
	j["accelerometer_noise_density"] = num(worst(n.accel, &AxisNoise::white) * as);
	j["accelerometer_random_walk"] = num(worst(n.accel, &AxisNoise::random_walk) * as);
	if (n.has_gyro) {
		j["gyroscope_noise_density"] = num(worst(n.gyro, &AxisNoise::white) * gs);
		j["gyroscope_random_walk"] = num(worst(n.gyro, &AxisNoise::random_walk) * gs);
	}
	auto triad = [](const TriadNoise &t, const char *unit) {
		json o;
		o["unit"] = unit;
		for (int k = 0; k < 3; ++k) {
			const AxisNoise &a = t.axis[k];
			o[std::string(1, kAxis[k])] = {{"white", num(a.white)},
			                               {"bias_sigma", num(a.bias_sigma)},
			                               {"bias_tau_s", num(a.bias_tau_s)},
			                               {"random_walk", num(a.random_walk)}};
		}
		return o;
	};
	j["accelerometer"] = triad(n.accel, unit_name(au));
	if (n.has_gyro)
		j["gyroscope"] = triad(n.gyro, unit_name(gu));
	return j;
}

namespace
{

// A Kalibr figure: the worst axis in SI, or for an unresolved random walk its upper
// bound with the reason (Kalibr needs a number; an upper bound keeps a filter from
// trusting the IMU more than the data allow).
std::string kalibr_line(const char *key, const AxisNoiseFit f[3], bool rw, double si,
                        const char *unit)
{
	double v = 0;
	bool bound = false;
	for (int k = 0; k < 3; ++k) {
		double x = rw ? f[k].noise.random_walk : f[k].noise.white;
		if (!std::isfinite(x) && rw && std::isfinite(f[k].random_walk_upper)) {
			x = f[k].random_walk_upper;
			bound = true;
		}
		if (!std::isfinite(x))
			return std::string("# ") + key + ": not resolved by the record\n";
		v = std::max(v, x);
	}
	char b[256];
	std::snprintf(b, sizeof b, "%s: %.6e   # %s%s\n", key, v * si, unit,
	              bound ? "; an upper bound: the record does not resolve it" : "");
	return b;
}

} // namespace

std::string kalibr_yaml(const NoiseMeasurement &m, const std::string &rostopic)
{
	std::ostringstream o;
	o << "# IMU noise for Kalibr (continuous-time densities, Kalibr's IMU Noise Model),\n"
	  << "# measured by mpcal noise on " << joined(m.sources) << " (" << fmt(m.duration_s, 6)
	  << " s): the largest of the three axes.\n";
	const double as = to_si(m.accel_unit), gs = to_si(m.gyro_unit);
	o << kalibr_line("accelerometer_noise_density", m.accel, false, as, "m/s^2/sqrt(Hz)");
	o << kalibr_line("accelerometer_random_walk", m.accel, true, as, "m/s^3/sqrt(Hz)");
	if (m.has_gyro) {
		o << kalibr_line("gyroscope_noise_density", m.gyro, false, gs, "rad/s/sqrt(Hz)");
		o << kalibr_line("gyroscope_random_walk", m.gyro, true, gs, "rad/s^2/sqrt(Hz)");
	}
	o << "rostopic: " << rostopic << "\n";
	char b[64];
	std::snprintf(b, sizeof b, "%.6g", m.rate_hz);
	o << "update_rate: " << b << "   # Hz\n";
	return o.str();
}

std::string allan_csv(const NoiseMeasurement &m)
{
	std::ostringstream o;
	o.precision(9);
	o << "channel,unit,tau_s,m,adev,adev_lo,adev_hi,edf,noise_type,terms\n";
	for (const ChannelAllan &c : m.channels)
		for (const AllanPoint &p : c.points)
			o << c.name << ',' << c.unit << ',' << p.tau_s << ',' << p.m << ','
			  << p.adev() << ',' << p.adev_lo << ',' << p.adev_hi << ',' << p.edf << ','
			  << allan_noise_name(p.noise_type) << ',' << p.terms << '\n';
	return o.str();
}

namespace
{

std::string term(double v, double sd, const std::string &why, double upper, const char *unit)
{
	if (std::isfinite(v))
		return fmt(v, 4) + " +- " + fmt(sd, 2) + " " + unit;
	std::string s = "unresolved";
	if (std::isfinite(upper))
		s += " (below " + fmt(upper, 3) + " " + unit + ")";
	return s + ": " + why;
}

} // namespace

std::string noise_report(const NoiseMeasurement &m)
{
	std::ostringstream o;
	o << "Noise of " << joined(m.sources) << " (" << m.format << "): " << m.samples
	  << " samples at " << fmt(m.rate_hz, 6) << " Hz, " << fmt(m.duration_s / 3600.0, 4)
	  << " h";
	if (m.segments > 1)
		o << ", " << m.segments << " segments";
	o << "\n";
	auto triad = [&](const char *what, const AxisNoiseFit *f, const std::string &u, double si,
	                 const char *rw_name, const char *rw_unit) {
		o << what << " (Allan convention; sigma_Allan(tau) = white/sqrt(tau)):\n";
		const std::string du = u + "/sqrt(Hz)", ku = u + "/sqrt(s)";
		for (int k = 0; k < 3; ++k) {
			const AxisNoiseFit &a = f[k];
			const AxisNoise &n = a.noise;
			o << "  " << kAxis[k] << ": white "
			  << term(n.white, n.white_sigma, a.white_reason, NAN, du.c_str());
			if (std::isfinite(n.white))
				o << " (" << rw_name << " " << fmt(n.white * si * 60.0, 4) << " "
				  << rw_unit << ")";
			o << "\n     bias instability (flicker floor B) "
			  << term(n.flicker, n.flicker_sigma, a.flicker_reason, a.flicker_upper,
			          u.c_str());
			if (std::isfinite(n.flicker_tau_s))
				o << " at tau " << fmt(n.flicker_tau_s, 4) << " s";
			o << "\n     Gauss-Markov bias sigma "
			  << term(n.bias_sigma, n.bias_sigma_sigma, a.bias_reason,
			          a.bias_sigma_upper, u.c_str());
			if (std::isfinite(n.bias_tau_s))
				o << ", tau " << fmt(n.bias_tau_s, 4) << " +- "
				  << fmt(n.bias_tau_s_sigma, 2) << " s";
			o << "\n     random walk "
			  << term(n.random_walk, n.random_walk_sigma, a.random_walk_reason,
			          a.random_walk_upper, ku.c_str())
			  << "\n     fitted at tau " << fmt(a.fit_tau_min_s) << " to "
			  << fmt(a.fit_tau_max_s) << " s, chi2/dof " << fmt(a.chi2_dof) << "\n";
		}
	};
	triad("Accelerometer", m.accel, unit_name(m.accel_unit), to_si(m.accel_unit),
	      "velocity random walk", "m/s/sqrt(h)");
	if (m.has_gyro) {
		const double to_deg = m.gyro_unit == GyroUnit::DPS ? 1.0 : 1.0 / MPCAL_DEG2RAD;
		triad("Gyroscope", m.gyro, unit_name(m.gyro_unit), to_deg, "angle random walk",
		      "deg/sqrt(h)");
	}
	return o.str();
}

} // namespace mpcal
