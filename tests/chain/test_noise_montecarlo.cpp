// Monte Carlo of the reported sigma when the bias is not white: the shipped
// paper39.scn (accelerometer) and rate_plate.scn (gyro), with the emulated unit's
// bias instability on, through adisd as a process (its CAN log), read, detected and
// fitted by mpcal's library exactly as `mpcal fit` does for an adisd stream (the data
// sheet's noise model). Over 1500 seeds the 95 % interval from the reported sigma must
// cover the truth in 93-97 % of the sessions for every one of the nine parameters, and
// the RMS error must stay within 1.2 times the bound for the same poses under the same
// coloured noise:
//
//   the Cramer-Rao bound of generalised least squares, (J^T C^-1 J)^-1, J the
//   residuals' Jacobian at the truth, C = D + sum_a P_a K_a P_a^T the residuals'
//   covariance under the emulator's configured noise (D: its white density at each
//   dwell, D^2 / (2 T) per axis plus the quantisation; K_a: the covariance of the
//   axis' Gauss-Markov bias between the dwell means, noise_model.hpp; P_a: each
//   residual's sensitivity to the measured axis), built densely here, independently
//   of the fit's linear-time recursion.
//
// And a session whose bias drifts linearly by 1 mg per axis over the session (a
// bias temperature coefficient on a 1 C ambient ramp, no warm-up), which no noise
// model term has: coverage >= 90 % pooled, per parameter within two binomial
// standard deviations (3.1 %) of that (200 seeds).
//
// Why 1500 seeds: the coverage of one parameter over n seeds has the binomial
// standard deviation sqrt(0.0475 / n) about its true 95 %: 1.1 % at 400 seeds, where
// a parameter falls outside 93-97 % with probability 5 % and one of nine with up to
// 45 % (paper39's seeds 1-400 put by at 92.2 % and sy at 97.8 %, which 2000 seeds
// show to be that spread: 94.2 % and 96.0 %). At 1500 seeds (0.56 %) one parameter
// falls outside with probability 0.035 %, so an estimator whose intervals cover 95 %
// passes all nine with probability at least 99.68 % (the union bound; 94.7 % if every
// parameter's true coverage were 94.5 %).
//
// Long (labels montecarlo, long): about 0.33 s of CPU per seed on paper39 and 0.28 s
// on rate_plate.scn (user + system, adisd included), 500 s and 420 s for 1500 seeds.
#include "adisd_monte_carlo.hpp"
#include "core/calibrate.hpp"
#include "core/detect.hpp"
#include "core/input.hpp"
#include "core/noise_source.hpp"
#include "emu_session.hpp"
#include "run_command.hpp"

extern "C" {
#include "mpcal/adis16350_regs.h"
}

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

using namespace mpcal;

namespace
{

const std::string kScn = std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/";
// 1500 seeds for the 93-97 % cases, 200 for the drift; MPCAL_MC_SEEDS in the
// environment sets another count for both (the coverage limits are for these), and
// MPCAL_MC_FIRST_SEED the first seed (1), so that runs over disjoint seeds can be
// pooled.
int seeds(int fallback)
{
	return std::getenv("MPCAL_MC_SEEDS") ? std::atoi(std::getenv("MPCAL_MC_SEEDS")) : fallback;
}
int first_seed()
{
	return std::getenv("MPCAL_MC_FIRST_SEED") ? std::atoi(std::getenv("MPCAL_MC_FIRST_SEED"))
	                                          : 1;
}
constexpr int kSeedsCoverage = 1500, kSeedsDrift = 200;

// MPCAL_MC_LOG=PREFIX writes each case's seeds to PREFIX_<case>.txt, one line a seed:
// the seed, the number of poses fitted, the nine errors (fit - truth), the nine
// reported sigmas and the 81 elements of the bound's covariance (row-major), for the
// distribution of the errors beyond what the test checks.
class SeedLog
{
      public:
	explicit SeedLog(const std::string &name)
	{
		if (const char *prefix = std::getenv("MPCAL_MC_LOG")) {
			const std::string path = std::string(prefix) + "_" + name + ".txt";
			file_ = std::fopen(path.c_str(), "w");
			EXPECT_NE(file_, nullptr) << path;
		}
	}
	~SeedLog()
	{
		if (file_)
			std::fclose(file_);
	}
	SeedLog(const SeedLog &) = delete;
	SeedLog &operator=(const SeedLog &) = delete;
	void write(int seed, size_t poses, const FitResult &f, const Vec9 &truth, const Mat9 &bound)
	{
		if (!file_)
			return;
		std::fprintf(file_, "%d %zu", seed, poses);
		const Vec9 e = f.p - truth;
		for (int k = 0; k < 9; ++k)
			std::fprintf(file_, " %.9g", e[k]);
		for (int k = 0; k < 9; ++k)
			std::fprintf(file_, " %.9g", f.sigma[k]);
		for (int k = 0; k < 81; ++k)
			std::fprintf(file_, " %.9g", bound(k / 9, k % 9));
		std::fputc('\n', file_);
		std::fflush(file_);
	}

      private:
	std::FILE *file_ = nullptr;
};
constexpr double kLatitude = 39.36, kHeight = 200; // the scenarios' site

std::string work_dir()
{
	return testmc::scratch_dir("noise_mc");
}

Series through_adisd(const std::string &scenario, int seed)
{
	return testmc::through_adisd(work_dir(), scenario, seed);
}

// Covariance of two dwell means of one axis under the configured noise, [a0, a1]
// before or equal to [b0, b1].
double dwell_cov(const AxisNoise &n, double a0, double a1, double b0, double b1)
{
	if (a0 == b0)
		return dwell_mean_variance(n, a0, a1);
	return a0 < b0 ? dwell_mean_covariance(n, a0, a1, b0, b1)
	               : dwell_mean_covariance(n, b0, b1, a0, a1);
}

// One residual of the bound: its Jacobian row, its sensitivity to the bias wander,
// its dwell and white variance.
struct BoundRow {
	Row9 J;
	Eigen::Vector3d s;
	double t0, t1, white;
};

Mat9 gls_bound(const std::vector<BoundRow> &rows, const AxisNoise &wander)
{
	const Eigen::Index n = static_cast<Eigen::Index>(rows.size());
	Eigen::MatrixXd C = Eigen::MatrixXd::Zero(n, n), J(n, 9);
	AxisNoise coloured = wander;
	coloured.white = NAN;
	for (Eigen::Index i = 0; i < n; ++i) {
		const BoundRow &a = rows[static_cast<size_t>(i)];
		J.row(i) = a.J;
		C(i, i) += a.white;
		for (Eigen::Index j = 0; j < n; ++j) {
			const BoundRow &b = rows[static_cast<size_t>(j)];
			C(i, j) += a.s.dot(b.s) * dwell_cov(coloured, a.t0, a.t1, b.t0, b.t1);
		}
	}
	const Eigen::MatrixXd info = J.transpose() * C.ldlt().solve(J);
	return Mat9(info).inverse();
}

struct Tally {
	Vec9 sq = Vec9::Zero(), bound = Vec9::Zero(), reported = Vec9::Zero();
	Vec9 covered = Vec9::Zero(), covered_white = Vec9::Zero(), covered_jack = Vec9::Zero();
	// the errors' second moments and the bound's, element by element, and the sum of
	// each seed's e^T bound^-1 e (chi-square with 9 degrees of freedom under the model)
	Mat9 errors_cov = Mat9::Zero(), bound_cov = Mat9::Zero();
	double mahalanobis = 0;
	int n = 0;
	void add(const FitResult &f, const Vec9 &truth, const Mat9 &crb)
	{
		const Vec9 e = f.p - truth;
		errors_cov += e * e.transpose();
		bound_cov += crb;
		mahalanobis += e.dot(crb.ldlt().solve(e));
		sq += e.cwiseAbs2();
		bound += crb.diagonal();
		reported += f.sigma.cwiseAbs2();
		for (int k = 0; k < 9; ++k) {
			covered[k] += std::fabs(e[k]) <= 1.959964 * f.sigma[k];
			covered_white[k] += std::fabs(e[k]) <= 1.959964 * f.sigma_white[k];
			covered_jack[k] += std::fabs(e[k]) <= 1.959964 * f.sigma_jackknife[k];
		}
		++n;
	}
	// The nine pooled inside [min_cov, max_cov]; each parameter within tolerance_sd
	// binomial standard deviations of its estimate from n seeds of that.
	void check(double min_cov, double max_cov, double tolerance_sd, bool rms_to_bound) const
	{
		std::printf(
		    "  parameter  rms/bound  rms/sigma  coverage: reported  white  jackknife\n");
		const double sd = tolerance_sd * std::sqrt(0.95 * 0.05 / n);
		double pooled = 0;
		for (int k = 0; k < 9; ++k) {
			const double ratio = std::sqrt(sq[k] / bound[k]);
			const double c = covered[k] / n;
			pooled += c / 9.0;
			std::printf("  %-9s  %9.3f  %9.3f            %6.3f  %5.3f  %9.3f\n",
			            kParamNames[k], ratio, std::sqrt(sq[k] / reported[k]), c,
			            covered_white[k] / n, covered_jack[k] / n);
			EXPECT_GE(c, min_cov - sd) << kParamNames[k];
			EXPECT_LE(c, max_cov + sd) << kParamNames[k];
			if (rms_to_bound) {
				EXPECT_LE(ratio, 1.2) << kParamNames[k];
			}
		}
		std::printf("  pooled coverage %.4f over %d seeds\n", pooled, n);
		// The errors' covariance against the bound's: its diagonal is rms/bound
		// squared; off it, the correlations of the errors against those of the bound
		// (standard error about 1/sqrt(n) for weak correlations).
		const Vec9 e_sd = errors_cov.diagonal().cwiseSqrt(),
		           b_sd = bound_cov.diagonal().cwiseSqrt();
		const Mat9 e_corr = e_sd.cwiseInverse().asDiagonal() * errors_cov *
		                    e_sd.cwiseInverse().asDiagonal();
		const Mat9 b_corr =
		    b_sd.cwiseInverse().asDiagonal() * bound_cov * b_sd.cwiseInverse().asDiagonal();
		Eigen::Index worst_i = 0, worst_j = 0;
		const double worst = (e_corr - b_corr).cwiseAbs().maxCoeff(&worst_i, &worst_j);
		std::printf("  correlation of the errors vs the bound's: largest difference %.3f "
		            "(%s-%s: %.3f vs %.3f, standard error %.3f)\n",
		            worst, kParamNames[static_cast<size_t>(worst_i)],
		            kParamNames[static_cast<size_t>(worst_j)], e_corr(worst_i, worst_j),
		            b_corr(worst_i, worst_j), 1.0 / std::sqrt(n));
		std::printf("  mean e^T bound^-1 e %.3f (9 under the model, standard error %.3f)\n",
		            mahalanobis / n, std::sqrt(18.0 / n));
		EXPECT_GE(pooled, min_cov);
		EXPECT_LE(pooled, max_cov);
	}
};

double local_gravity_g()
{
	GravityOptions go;
	go.latitude_deg = kLatitude;
	go.height_m = kHeight;
	return gravity_in_unit(resolve_gravity(go).mps2, AccelUnit::G);
}

// The duration the mean of an interval is taken over (its edges trimmed).
double dwell_of(const Series &s, const Interval &iv)
{
	return static_cast<double>(iv.i1 - iv.i0) / s.rate_hz;
}

// White variance of a dwell mean per axis: the density before the unity-DC-gain
// filter over the dwell, plus the output quantisation over its raw samples.
double white_of_dwell(double density, double lsb, double T)
{
	const double fs = 1.0 / (ADIS_TB_FAST_S * (ADIS_SMPL_PRD_200HZ + 1));
	return density * density / (2.0 * T) + lsb * lsb / 12.0 / (T * fs);
}

void accelerometer_monte_carlo(const std::string &scenario, const std::string &name, int n_seeds,
                               double min_cov, double max_cov, double tolerance_sd,
                               bool rms_to_bound)
{
	auto sc = emu::load(scenario);
	const Vec9 truth = emu::accel_truth(*sc);
	const double g = local_gravity_g();
	AxisNoise model;
	model.bias_sigma = sc->accel_noise.bias_instability;
	model.bias_tau_s = sc->accel_noise.bias_tau_s;
	model.random_walk = sc->accel_noise.random_walk;
	Tally tally;
	SeedLog log(name);
	for (int seed = first_seed(), end = seed + n_seeds; seed < end; ++seed) {
		const Series s = through_adisd(scenario, seed);
		const Detection d = detect(s, DetectOptions{});
		AccelCalOptions o;
		o.fit.g_scale = g;
		o.fit.wander = adis16350_datasheet_noise(AccelUnit::G, GyroUnit::DPS).accel;
		const AccelCalResult r = calibrate_accelerometer({d}, g, "g", o);
		ASSERT_TRUE(r.fit.converged) << "seed " << seed;
		// the detector may refuse a pose whose mean the wander shifts within its
		// dwell (its drift test): the bound is for the poses the fit used
		ASSERT_GE(r.obs.size(), 36u) << "seed " << seed;
		std::vector<BoundRow> rows;
		for (size_t i = 0; i < r.obs.size(); ++i) {
			const Observation &ob = r.obs[i];
			const double T = dwell_of(s, d.intervals[r.refs[i].interval]);
			BoundRow b;
			// at the truth, for the measured direction (J moves by 1e-3 of itself)
			const Eigen::Vector3d l =
			    forward(truth, g * calibrate(truth, ob.mean).normalized());
			norm_residual(truth, l, g, &b.J);
			b.s = residual_sensitivity(truth, l);
			b.t0 = ob.t0;
			b.t1 = ob.t1;
			b.white = b.s.squaredNorm() *
			          white_of_dwell(sc->accel_noise.density, ADIS_ACCEL_G_PER_LSB, T);
			rows.push_back(b);
		}
		const Mat9 bound = gls_bound(rows, model);
		tally.add(r.fit, truth, bound);
		log.write(seed, r.obs.size(), r.fit, truth, bound);
	}
	tally.check(min_cov, max_cov, tolerance_sd, rms_to_bound);
}

} // namespace

TEST(NoiseMonteCarlo, AccelerometerOnPaper39ThroughAdisdCoversAndReachesTheColouredBound)
{
	accelerometer_monte_carlo(kScn + "paper39.scn", "paper39", seeds(kSeedsCoverage), 0.93,
	                          0.97, 0.0, true);
}

// paper39.scn with a linear bias drift of 1 mg per axis across the session, centred
// on the configured bias (the bias at 25 C): a bias temperature coefficient of
// 1 mg/C on an ambient ramp from 24.5 to 25.5 C, no warm-up, no axis offsets.
TEST(NoiseMonteCarlo, AccelerometerWithALinearBiasDriftStillCovers)
{
	std::ifstream in(kScn + "paper39.scn");
	std::stringstream text;
	text << in.rdbuf();
	const std::string path = work_dir() + "/paper39_drift.scn";
	std::ofstream out(path);
	out << text.str() << "accel bias_tempco 0.001 0.001 0.001\n"
	    << "temperature axis_offset 0 0 0\ntemperature warmup 0 30\n"
	    << "temperature ambient_at 0 24.5\ntemperature ambient_at 579 25.5\n";
	out.close();
	accelerometer_monte_carlo(path, "paper39_drift", seeds(kSeedsDrift), 0.90, 1.0, 2.0, false);
}

TEST(NoiseMonteCarlo, GyroOnTheRotationPlateThroughAdisdCoversAndReachesTheColouredBound)
{
	const std::string scenario = kScn + "rate_plate.scn";
	auto sc = emu::load(scenario);
	const Vec9 truth = emu::gyro_truth(*sc);
	AxisNoise model;
	model.bias_sigma = sc->gyro_noise.bias_instability;
	model.bias_tau_s = sc->gyro_noise.bias_tau_s;
	model.random_walk = sc->gyro_noise.random_walk;
	GyroCalOptions go;
	go.plate_rates = {100.0, 40.0};
	go.latitude_deg = kLatitude;
	go.fit.wander = adis16350_datasheet_noise(AccelUnit::G, GyroUnit::DPS).gyro;
	const double lsb = ADIS_GYRO_DPS_PER_LSB_300;
	Tally tally;
	SeedLog log("rate_plate");
	for (int seed = first_seed(), end = seed + seeds(kSeedsCoverage); seed < end; ++seed) {
		const Series s = through_adisd(scenario, seed);
		const Detection d = detect(s, DetectOptions{});
		const GyroCalResult r = calibrate_gyroscope({d}, go);
		ASSERT_TRUE(r.fit.converged) << "seed " << seed;
		ASSERT_GE(r.obs.size(), 12u) << "seed " << seed;
		ASSERT_GE(r.static_poses, 6u) << "seed " << seed;
		std::vector<BoundRow> rows;
		for (size_t i = 0; i < r.obs.size(); ++i) {
			const Observation &ob = r.obs[i];
			const double T = dwell_of(s, d.intervals[r.refs[i].interval]);
			BoundRow b;
			const Eigen::Vector3d w = calibrate(truth, ob.mean);
			const Eigen::Vector3d l = forward(truth, ob.target * w.normalized());
			norm_residual(truth, l, ob.target, &b.J);
			b.s = residual_sensitivity(truth, l);
			b.t0 = ob.t0;
			b.t1 = ob.t1;
			b.white =
			    b.s.squaredNorm() * white_of_dwell(sc->gyro_noise.density, lsb, T);
			rows.push_back(b);
		}
		// each rest: its vertical component u^T b, moved by -u^T of the wander
		for (const auto &iv : d.intervals) {
			if (!iv.kept || iv.kind != IntervalKind::Static)
				continue;
			BoundRow b;
			const Eigen::Vector3d u = iv.acc_mean.normalized();
			b.J = Row9::Zero();
			b.J.head<3>() = u.transpose();
			b.s = -u;
			b.t0 = iv.t0;
			b.t1 = iv.t1;
			b.white = white_of_dwell(sc->gyro_noise.density, lsb, dwell_of(s, iv));
			rows.push_back(b);
		}
		const Mat9 bound = gls_bound(rows, model);
		tally.add(r.fit, truth, bound);
		log.write(seed, r.obs.size(), r.fit, truth, bound);
	}
	tally.check(0.93, 0.97, 0.0, true);
}
