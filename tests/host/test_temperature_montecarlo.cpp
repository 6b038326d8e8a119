// Monte Carlo of the temperature model over 1500 seeds of the ramp scenario
// (common/scenarios/ramp.scn: about 30 C of poses with the ADIS16350's temperature
// coefficients), generated in-process by the emulator's physics path, detected and
// fitted as mpcal fit does (the linear model, the bias wander of the scenario in the
// poses' covariance). The bound is computed here, independently of the fit: eq. 11's
// residual with the parameters at each pose's temperature re-implemented, its
// Jacobian by central differences at the truth, and the pose means' covariance from
// the emulator's configured noise (white density, the Gauss-Markov bias instability
// and the random walk, each integrated exactly over the poses' windows): the
// Cramer-Rao bound of generalised least squares. For every bias and scale parameter
// (the constants at the reference temperature and their temperature coefficients):
// the RMS error within 1.2 times the bound, and the fit's 95 % intervals cover the
// truth 93-97 % of the time, pooled and per parameter. At 1500 seeds a parameter that
// truly covers 95 % leaves 93-97 % with probability 0.03 %.
#include "core/calibrate.hpp"
#include "core/detect.hpp"
#include "core/temperature.hpp"
#include "emu_session.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <cstdlib>

using namespace mpcal;

namespace
{

const int kSeeds = std::getenv("MPCAL_MC_SEEDS") ? std::atoi(std::getenv("MPCAL_MC_SEEDS")) : 1500;
constexpr double kT0 = 30.0;

// The fitted model's truth (emu::temperature_truth) in the fit's layout.
Eigen::VectorXd model_truth(const adis_emu_scenario &sc)
{
	const emu::TemperatureTruth tt = emu::temperature_truth(sc, sc.accel, kT0);
	Eigen::VectorXd t(15);
	t << tt.p, tt.kb, tt.ks;
	return t;
}

// eq. 10 with the parameters at temperature T (linear model, p as the fit lays it out:
// b, s, angles, kb, ks), and eq. 11's residual |M(T)^-1 (l - b(T))| - g.
double residual_at(const Eigen::VectorXd &p, const Eigen::Vector3d &l, double dT, double g)
{
	Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
	for (int i = 0; i < 3; ++i)
		M(i, i) = 1.0 + p[3 + i] + p[12 + i] * dT;
	M(1, 0) = -p[6];
	M(2, 0) = p[7];
	M(2, 1) = -p[8];
	Eigen::Vector3d b;
	for (int i = 0; i < 3; ++i)
		b[i] = p[i] + p[9 + i] * dT;
	return M.triangularView<Eigen::Lower>().solve(l - b).norm() - g;
}

// The mean of a first-order Gauss-Markov process of unit variance and correlation time
// tau over [a, b] and over [c, d]: their covariance (the windows equal or disjoint).
double gm_mean_cov(double a, double b, double c, double d, double tau)
{
	if (a == c && b == d) {
		const double L = b - a;
		return 2.0 * tau * (L - tau * (1.0 - std::exp(-L / tau))) / (L * L);
	}
	if (c < a) {
		std::swap(a, c);
		std::swap(b, d);
	}
	const double e = tau * tau *
	                 (std::exp(-(c - b) / tau) - std::exp(-(d - b) / tau) -
	                  std::exp(-(c - a) / tau) + std::exp(-(d - a) / tau));
	return e / ((b - a) * (d - c));
}

// A random walk of unit density started at t = 0: the covariance of its means over
// [a, b] and [c, d] (equal or disjoint windows).
double rw_mean_cov(double a, double b, double c, double d)
{
	if (a == c && b == d)
		return a + (b - a) / 3.0;
	return b <= c ? 0.5 * (a + b) : 0.5 * (c + d);
}

// The Cramer-Rao bound of the 15 parameters for these poses (their windows,
// temperatures and, for the Jacobian's lever, their means) under the scenario's noise.
Eigen::MatrixXd crb(const std::vector<Observation> &obs, const Eigen::VectorXd &truth,
                    const adis_emu_noise &n, double g)
{
	const int N = static_cast<int>(obs.size()), P = static_cast<int>(truth.size());
	Eigen::MatrixXd J(N, P), W(N, 3);
	for (int i = 0; i < N; ++i) {
		const double dT = obs[i].temp - kT0;
		for (int k = 0; k < P; ++k) {
			const double h = 1e-6;
			Eigen::VectorXd up = truth, dn = truth;
			up[k] += h;
			dn[k] -= h;
			J(i, k) = (residual_at(up, obs[i].mean, dT, g) -
			           residual_at(dn, obs[i].mean, dT, g)) /
			          (2 * h);
		}
		for (int a = 0; a < 3; ++a) {
			const double h = 1e-6;
			Eigen::Vector3d up = obs[i].mean, dn = obs[i].mean;
			up[a] += h;
			dn[a] -= h;
			W(i, a) = (residual_at(truth, up, dT, g) - residual_at(truth, dn, dT, g)) /
			          (2 * h);
		}
	}
	// each axis' noise independent, the same process on the three axes
	Eigen::MatrixXd C(N, N);
	for (int i = 0; i < N; ++i)
		for (int j = 0; j < N; ++j) {
			const Observation &u = obs[i], &v = obs[j];
			double c =
			    n.bias_instability * n.bias_instability *
			        gm_mean_cov(u.t0, u.t1, v.t0, v.t1, n.bias_tau_s) +
			    n.random_walk * n.random_walk * rw_mean_cov(u.t0, u.t1, v.t0, v.t1);
			// a one-sided white density N gives a mean over T the variance N^2 / 2T
			if (i == j)
				c += n.density * n.density / (2.0 * (u.t1 - u.t0));
			C(i, j) = c * W.row(i).dot(W.row(j));
		}
	const Eigen::LLT<Eigen::MatrixXd> L(C);
	const Eigen::MatrixXd A = L.matrixL().solve(J);
	return (A.transpose() * A).inverse();
}

} // namespace

TEST(TemperatureMonteCarlo, RampCoefficientsHaveTheirSigma)
{
	const emu::Scenario sc =
	    emu::load(std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/ramp.scn");
	const Eigen::VectorXd truth = model_truth(*sc);
	const double g = sc->gravity_mps2 / 9.80665;
	const TriadNoise wander = emu::wander(sc->accel_noise);
	// bias and scale, their coefficients: not the angles
	const std::vector<int> params = {0, 1, 2, 3, 4, 5, 9, 10, 11, 12, 13, 14};
	const char *names[15] = {"bx", "by",  "bz",  "sx",  "sy",  "sz",  "",   "",
	                         "",   "kbx", "kby", "kbz", "ksx", "ksy", "ksz"};
	Eigen::VectorXd sq = Eigen::VectorXd::Zero(15), var = Eigen::VectorXd::Zero(15),
	                cover = Eigen::VectorXd::Zero(15);
	double span = 0;
	Eigen::MatrixXd bound_cov;
	for (int seed = 1; seed <= kSeeds; ++seed) {
		const Series s = emu::run(*sc, static_cast<uint64_t>(seed), true);
		const Detection d = detect(s, DetectOptions{});
		const std::vector<Observation> obs = static_observations({d}, g, nullptr);
		ASSERT_GE(obs.size(), 55u) << "seed " << seed;
		if (seed == 1)
			bound_cov = crb(obs, truth, sc->accel_noise, g);
		TempFitOptions o;
		o.reference_c = kT0;
		o.wander = wander;
		o.jackknife = false;
		o.g_scale = g;
		const TempFitResult r = fit_temperature_model(obs, o, Vec9::Zero());
		ASSERT_TRUE(r.converged) << "seed " << seed;
		span += (r.tmax - r.tmin) / kSeeds;
		for (int k : params) {
			const double e = r.p[k] - truth[k];
			sq[k] += e * e;
			var[k] += r.sigma[k] * r.sigma[k];
			cover[k] += std::fabs(e) <= 1.959964 * r.sigma[k];
		}
	}
	EXPECT_GE(span, 25.0);
	double pooled = 0;
	for (int k : params) {
		const double rms = std::sqrt(sq[k] / kSeeds), bound = std::sqrt(bound_cov(k, k)),
		             sigma = std::sqrt(var[k] / kSeeds), c = cover[k] / kSeeds;
		std::printf("%-4s RMS %.3e bound %.3e ratio %.3f  fit's sigma / bound %.3f  "
		            "coverage %.4f\n",
		            names[k], rms, bound, rms / bound, sigma / bound, c);
		pooled += c / static_cast<double>(params.size());
		if (kSeeds >= 200) {
			EXPECT_LE(rms, 1.2 * bound) << names[k];
			// the fit's own sigma is the bound's, not merely its coverage's
			EXPECT_NEAR(sigma / bound, 1.0, 0.1) << names[k];
		}
		if (kSeeds >= 1500) {
			EXPECT_GE(c, 0.93) << names[k];
			EXPECT_LE(c, 0.97) << names[k];
		} else if (kSeeds >= 200) {
			EXPECT_NEAR(c, 0.95, 3.0 * std::sqrt(0.95 * 0.05 / kSeeds)) << names[k];
		}
	}
	std::printf("%d seeds, poses spanning %.1f C: 95 %% coverage %.4f pooled over %zu "
	            "parameters\n",
	            kSeeds, span, pooled, params.size());
	if (kSeeds >= 200) {
		EXPECT_GE(pooled, 0.93);
		EXPECT_LE(pooled, 0.97);
	}
}
