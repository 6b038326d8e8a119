// Monte Carlo of the gyro fits without a rotation plate, through adisd: the shipped
// handheld.scn (motions between 40 poses, --gyro-method poses) and turns.scn
// (360-degree turns about the vertical on six faces, --gyro-method turns), each seed
// run by adisd as a process, its CAN log read, detected and fitted by mpcal's library
// as `mpcal fit --gyro` does.
//
// The bound is computed here, not taken from the fit: the residuals are
// re-implemented in this file (the accelerometer's norm residual of every rest, the
// rest's gyro mean against b + G f + K times the Earth rate, each motion's or turn's
// attitude or integrated rate, the horizontal Earth rate an unknown vector per chain of
// linked rests), their Jacobians by central differences at the truth in the parameters
// (the gyro's 21, the Earth rate's two, the accelerometer's nine) and in every noise
// source (each rest's accelerometer and gyro means, each motion's integrated white gyro
// noise and, with the bias instability, each motion's mean gyro bias wander), the
// sources' covariance the emulator's configured noise: the white densities over the
// rests' and motions' durations, and its first-order Gauss-Markov biases (sigma, tau)
// correlating the means of the rests and motions over the session, the accelerometer's
// over the rests (it tilts their up directions), the gyro's over the rests and motions.
// The residuals' covariance is the noise's carried through that Jacobian, with every
// correlation (a rest's direction in both of its motions and in the accelerometer's
// fit). mpcal fits in two steps, the accelerometer
// and then the gyro with its result, so the bound checked is that of the best two-step
// estimator: each step weighted by its rows' exact covariance, its error linear in the
// noise sources, the accelerometer's error carried into the gyro's; the joint problem's
// Cramer-Rao bound (the inverse Fisher information of all rows and parameters) is
// printed beside it (the gyro's angles reach about 1.1 times it on handheld.scn: the
// motions would also refine the accelerometer's angles). Both are averaged over the
// seeds.
//
// Over 200 seeds, each scenario with the emulated unit's bias instability off and on
// (the emulator's default, the data sheet's: the fits then weight with the data sheet's
// noise model, as for adisd's streams): every parameter's RMS error within 1.2 times its
// bound; the 95 % interval from the fit's reported sigma covers the truth in 93-97 % of
// the cases pooled over the parameters, and per parameter in 177-199 of 200 seeds
// (coverage_band). MPCAL_MC_SEEDS sets fewer seeds (no checks then), MPCAL_MC_FIRST_SEED
// the first (1).
//
// Long (labels montecarlo, long): 0.5 s (turns.scn) to 1 s (handheld.scn) per seed,
// adisd and the bound.
#include "adisd_monte_carlo.hpp"
#include "core/calibrate.hpp"
#include "core/detect.hpp"
#include "core/gyro_motion.hpp"
#include "core/input.hpp"
#include "core/model.hpp"
#include "core/noise_model.hpp"
#include "core/noise_source.hpp"
#include "emu_session.hpp"
#include "rotation_math.hpp"
#include "run_command.hpp"

#include "mpcal/physics.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

using namespace mpcal;
using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace
{

const std::string kScn = std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/";
const int kSeeds = std::getenv("MPCAL_MC_SEEDS") ? std::atoi(std::getenv("MPCAL_MC_SEEDS")) : 200;
const int kFirstSeed =
    std::getenv("MPCAL_MC_FIRST_SEED") ? std::atoi(std::getenv("MPCAL_MC_FIRST_SEED")) : 1;

std::string work_dir()
{
	return testmc::scratch_dir("gyro_mc");
}

// The shipped scenario, with its bias instability (the data sheet's, the emulator's
// default) or with it off.
std::string scenario_copy(const std::string &name, bool wander)
{
	std::ifstream in(kScn + name);
	std::stringstream text;
	text << in.rdbuf();
	const std::string path = work_dir() + (wander ? "/mc_wander_" : "/mc_") + name;
	std::ofstream out(path);
	out << text.str();
	if (!wander)
		out << "gyro bias_instability 0 100\naccel bias_instability 0 100\n";
	return path;
}

Series through_adisd(const std::string &scenario, int seed)
{
	return testmc::through_adisd(work_dir(), scenario, seed);
}

using testmc::across;
using testmc::rotation;
using testmc::skew;

// K of eq. 1's lower triangle and the upper one, as gyro_motion.hpp writes it.
Matrix3d gyro_k(const VectorXd &p)
{
	Matrix3d K;
	K << 1 + p[3], p[9], p[10], -p[6], 1 + p[4], p[11], p[7], -p[8], 1 + p[5];
	return K;
}

// The bound's model of one session, re-implemented: its rests, motions and turns.
struct BoundModel {
	struct Rest {
		Vector3d acc, gyr;     // means, series unit
		double t0 = 0, t1 = 0; // s
		Matrix3d C0 = Matrix3d::Identity();
	};
	struct Move {
		const Motion *m = nullptr;
		size_t a = 0, b = 0;
		double sign = 0; // turns: the sense about the vertical; 0 for a move
	};
	bool turns = false;
	double g = 1, turn = 2 * M_PI, earth_up = 0; // g, rad, deg/s
	double gyro_density = 0, accel_density = 0;  // deg/s/sqrt(Hz), g/sqrt(Hz)
	// the emulator's first-order Gauss-Markov biases: sigma (deg/s, g), tau (s)
	double gyro_wander = 0, accel_wander = 0, gyro_tau = 1, accel_tau = 1;
	std::vector<Rest> rests;
	std::vector<Move> moves; // the residuals' motions or turns
	std::vector<Move> links; // every motion: the chain's attitudes
	static constexpr int kGyro = kMotionParamsG, kEarth = 2, kAccel = 9;
	static constexpr int kTheta = kGyro + kEarth + kAccel;

	struct Integral {
		Matrix3d C, Mh;
		Vector3d phi;
		double T;
	};
	Integral integrate(const Move &mv, const VectorXd &th) const
	{
		const Matrix3d Ki = gyro_k(th).inverse();
		Matrix3d G;
		for (int k = 0; k < 9; ++k)
			G(k / 3, k % 3) = th[kMotionParams + k];
		const Vec9 pa = th.segment<9>(kGyro + kEarth);
		const auto rate = [&](const MotionSample &s) {
			const Vector3d l(s.gyr[0], s.gyr[1], s.gyr[2]);
			const Vector3d f = calibrate(pa, Vector3d(s.acc[0], s.acc[1], s.acc[2]));
			return Vector3d(Ki * (l - th.head<3>() - G * f) * MPCAL_DEG2RAD);
		};
		Integral I{Matrix3d::Identity(), Matrix3d::Zero(), Vector3d::Zero(), 0};
		const auto &s = mv.m->samples;
		Vector3d w0 = rate(s[0]);
		for (size_t i = 0; i + 1 < s.size(); ++i) {
			const Vector3d w1 = rate(s[i + 1]);
			const double dt = s[i + 1].t - s[i].t;
			const Vector3d d = 0.5 * (w0 + w1) * dt;
			I.Mh += 0.5 * dt * I.C.transpose();
			I.C = I.C * rotation(d);
			I.Mh += 0.5 * dt * I.C.transpose();
			I.phi += d;
			w0 = w1;
		}
		I.T = s.back().t - s.front().t;
		return I;
	}

	// The noise sources: per rest its accelerometer and gyro means, per motion its
	// integrated white gyro noise (rad, an isotropic rotation of the start frame), then
	// with the gyro's wander, per motion its mean over the motion (deg/s, in the body
	// frame).
	int sources() const
	{
		return 6 * static_cast<int>(rests.size()) +
		       (gyro_wander > 0 ? 6 : 3) * static_cast<int>(moves.size());
	}
	int wander_source(size_t move) const
	{
		return 6 * static_cast<int>(rests.size()) + 3 * static_cast<int>(moves.size()) +
		       3 * static_cast<int>(move);
	}
	static std::pair<double, double> span(const Move &mv)
	{
		return {mv.m->samples.front().t, mv.m->samples.back().t};
	}
	// The covariance of a Gauss-Markov process's (sigma, tau) means over two disjoint
	// spans or one: (1 / T1 T2) int int sigma^2 exp(-|s - t| / tau) ds dt.
	static double gauss_markov_means(double sigma, double tau, std::pair<double, double> x,
	                                 std::pair<double, double> y)
	{
		if (!(sigma > 0))
			return 0;
		const double tx = x.second - x.first, ty = y.second - y.first;
		if (x == y) {
			const double a = tx / tau;
			return sigma * sigma * 2 / (a * a) * (a - 1 + std::exp(-a));
		}
		if (y.first < x.first)
			std::swap(x, y);
		const double gap = std::max(0.0, y.first - x.second);
		return sigma * sigma * tau * tau / (tx * ty) * std::exp(-gap / tau) *
		       (1 - std::exp(-tx / tau)) * (1 - std::exp(-ty / tau));
	}
	MatrixXd source_covariance() const
	{
		const int ns = sources();
		MatrixXd c = MatrixXd::Zero(ns, ns);
		int k = 0;
		for (const Rest &R : rests) {
			// a white density N (one-sided) gives a mean over T the variance N^2 / 2T
			const double T = R.t1 - R.t0;
			c.diagonal().segment<3>(k).setConstant(accel_density * accel_density /
			                                       (2 * T));
			c.diagonal().segment<3>(k + 3).setConstant(gyro_density * gyro_density /
			                                           (2 * T));
			k += 6;
		}
		for (const Move &mv : moves) {
			const double T = mv.m->samples.back().t - mv.m->samples.front().t;
			c.diagonal().segment<3>(k).setConstant(
			    std::pow(gyro_density * MPCAL_DEG2RAD, 2) * T / 2);
			k += 3;
		}
		// the wander: the accelerometer's over the rests, the gyro's over the rests
		// and the motions, each axis its own process
		std::vector<std::pair<int, std::pair<double, double>>> gyro_sites, accel_sites;
		for (size_t r = 0; r < rests.size(); ++r) {
			accel_sites.push_back(
			    {6 * static_cast<int>(r), {rests[r].t0, rests[r].t1}});
			gyro_sites.push_back(
			    {6 * static_cast<int>(r) + 3, {rests[r].t0, rests[r].t1}});
		}
		if (gyro_wander > 0)
			for (size_t j = 0; j < moves.size(); ++j)
				gyro_sites.push_back({wander_source(j), span(moves[j])});
		const auto add = [&](const auto &sites, double sigma, double tau) {
			for (const auto &[i, x] : sites)
				for (const auto &[j, y] : sites)
					for (int a = 0; a < 3; ++a)
						c(i + a, j + a) +=
						    gauss_markov_means(sigma, tau, x, y);
		};
		add(accel_sites, accel_wander, accel_tau);
		add(gyro_sites, gyro_wander, gyro_tau);
		return c;
	}

	// The residuals at the parameters th with the noise sources moved by e (the motion
	// integrals computed at th once: I).
	VectorXd residuals(const VectorXd &th, const std::vector<Integral> &I,
	                   const VectorXd &e) const
	{
		const size_t nr = rests.size();
		const int rows =
		    4 * static_cast<int>(nr) + (turns ? 3 : 2) * static_cast<int>(moves.size());
		VectorXd r(rows);
		const Matrix3d K = gyro_k(th);
		Matrix3d G;
		for (int k = 0; k < 9; ++k)
			G(k / 3, k % 3) = th[kMotionParams + k];
		const Vec9 pa = th.segment<9>(kGyro + kEarth);
		const Eigen::Vector2d h = th.segment<2>(kGyro);
		std::vector<Vector3d> f(nr), u(nr);
		for (size_t k = 0; k < nr; ++k) {
			f[k] = calibrate(pa, rests[k].acc + e.segment<3>(6 * static_cast<int>(k)));
			u[k] = f[k].normalized();
		}
		const Eigen::Matrix<double, 3, 2> E0 = across(rests[0].acc.normalized());
		int row = 0;
		for (size_t k = 0; k < nr; ++k) {
			r[row++] = f[k].norm() - g;
			const Vector3d earth = earth_up * u[k] + rests[k].C0.transpose() * E0 * h;
			r.segment<3>(row) = rests[k].gyr +
			                    e.segment<3>(6 * static_cast<int>(k) + 3) -
			                    th.head<3>() - G * f[k] - K * earth;
			row += 3;
		}
		for (size_t j = 0; j < moves.size(); ++j) {
			const Move &mv = moves[j];
			const Vector3d d =
			    e.segment<3>(6 * static_cast<int>(nr) + 3 * static_cast<int>(j));
			// the wander's bias over the motion, rad/s in the body frame
			const Vector3d w =
			    gyro_wander > 0
			        ? Vector3d(K.inverse() * e.segment<3>(wander_source(j)) *
			                   MPCAL_DEG2RAD)
			        : Vector3d::Zero();
			if (turns) {
				const Vector3d earth =
				    MPCAL_DEG2RAD * (earth_up * I[j].T * u[mv.a] +
				                     I[j].Mh * rests[mv.a].C0.transpose() * E0 * h);
				r.segment<3>(row) =
				    I[j].phi + d + w * I[j].T - turn * mv.sign * u[mv.a] - earth;
				row += 3;
			} else {
				// a rate fixed in the body turns the start frame by Mh^T times it
				const Vector3d v =
				    (rotation(d + I[j].Mh.transpose() * w) * I[j].C).transpose() *
				    u[mv.a];
				r.segment<2>(row) =
				    across(rests[mv.b].acc.normalized()).transpose() *
				    (v - u[mv.b]);
				row += 2;
			}
		}
		return r;
	}

	// The covariance of the gyro's 21 parameters as the two-step fit (the
	// accelerometer, then the gyro with it) attains it at best, at the parameters th;
	// joint: the Cramer-Rao bound of the joint problem.
	MatrixXd bound(VectorXd th, MatrixXd &joint)
	{
		// the chains' attitudes at the truth
		for (const Move &l : links)
			rests[l.b].C0 = rests[l.a].C0 * integrate(l, th).C;
		const auto integrals = [&](const VectorXd &t) {
			std::vector<Integral> I;
			for (const Move &mv : moves)
				I.push_back(integrate(mv, t));
			return I;
		};
		const std::vector<Integral> I0 = integrals(th);
		const VectorXd e0 = VectorXd::Zero(sources());
		const int rows = static_cast<int>(residuals(th, I0, e0).size());
		MatrixXd J(rows, kTheta), D(rows, sources());
		VectorXd step(kTheta);
		step.head<3>().setConstant(1e-3);                 // deg/s
		step.segment<9>(3).setConstant(1e-5);             // scales, rad
		step.segment<9>(kMotionParams).setConstant(1e-3); // deg/s/g
		step.segment<2>(kGyro).setConstant(1e-3);         // deg/s
		step.segment<9>(kGyro + kEarth).setConstant(1e-5);
		for (int k = 0; k < kTheta; ++k) {
			VectorXd tp = th, tm = th;
			tp[k] += step[k];
			tm[k] -= step[k];
			J.col(k) =
			    (residuals(tp, integrals(tp), e0) - residuals(tm, integrals(tm), e0)) /
			    (2 * step[k]);
		}
		const MatrixXd var = source_covariance();
		for (int k = 0; k < sources(); ++k) {
			VectorXd ep = e0, em = e0;
			const double s = std::sqrt(var(k, k));
			ep[k] = s;
			em[k] = -s;
			D.col(k) = (residuals(th, I0, ep) - residuals(th, I0, em)) / (2 * s);
		}
		const MatrixXd cov_r = D * var * D.transpose();
		const Eigen::LLT<MatrixXd> llt(cov_r);
		const MatrixXd W = llt.matrixL().solve(J);
		const MatrixXd F = W.transpose() * W;
		joint =
		    F.ldlt().solve(MatrixXd::Identity(kTheta, kTheta)).topLeftCorner(kGyro, kGyro);

		// the two steps: the accelerometer from its rows, then the gyro (and the Earth
		// rate) from the others with the accelerometer's result, each weighted by its
		// rows' exact covariance; both errors linear in the same noise sources
		std::vector<int> ra, rg;
		for (int i = 0; i < rows; ++i)
			(i < 4 * static_cast<int>(rests.size()) && i % 4 == 0 ? ra : rg)
			    .push_back(i);
		const auto pick = [](const MatrixXd &X, const std::vector<int> &idx) {
			MatrixXd Y(static_cast<int>(idx.size()), X.cols());
			for (size_t i = 0; i < idx.size(); ++i)
				Y.row(static_cast<int>(i)) = X.row(idx[i]);
			return Y;
		};
		const MatrixXd Sd = Eigen::LLT<MatrixXd>(var).matrixL();
		const MatrixXd Da = pick(D, ra) * Sd, Dg = pick(D, rg) * Sd; // unit noise
		const MatrixXd Jaa = pick(J, ra).rightCols(kAccel);
		const MatrixXd Jgg = pick(J, rg).leftCols(kGyro + kEarth),
		               Jga = pick(J, rg).rightCols(kAccel);
		const Eigen::LLT<MatrixXd> la(Da * Da.transpose()), lg(Dg * Dg.transpose());
		const MatrixXd Wa = la.matrixL().solve(Jaa), Wg = lg.matrixL().solve(Jgg);
		const MatrixXd Pa =
		    -(Wa.transpose() * Wa).ldlt().solve(Wa.transpose() * la.matrixL().solve(Da));
		const MatrixXd Pg = -(Wg.transpose() * Wg)
		                         .ldlt()
		                         .solve(Wg.transpose() * lg.matrixL().solve(Dg + Jga * Pa));
		return (Pg * Pg.transpose()).topLeftCorner(kGyro, kGyro);
	}
};

BoundModel bound_model(const Detection &det, const emu::Scenario &sc, GyroMethod method)
{
	BoundModel M;
	M.turns = method == GyroMethod::Turns;
	M.g = sc->gravity_mps2 / MPCAL_STANDARD_GRAVITY_MPS2;
	M.earth_up =
	    MPCAL_EARTH_RATE_RADPS * std::sin(sc->latitude_deg * MPCAL_DEG2RAD) / MPCAL_DEG2RAD;
	M.gyro_density = sc->gyro_noise.density;
	M.accel_density = sc->accel_noise.density;
	M.gyro_wander = sc->gyro_noise.bias_instability;
	M.gyro_tau = sc->gyro_noise.bias_tau_s;
	M.accel_wander = sc->accel_noise.bias_instability;
	M.accel_tau = sc->accel_noise.bias_tau_s;
	std::vector<long> rest_of(det.intervals.size(), -1);
	for (size_t i = 0; i < det.intervals.size(); ++i) {
		const Interval &iv = det.intervals[i];
		if (!iv.kept || iv.kind != IntervalKind::Static)
			continue;
		rest_of[i] = static_cast<long>(M.rests.size());
		M.rests.push_back({iv.acc_mean, iv.gyr_mean, iv.t0, iv.t1, Matrix3d::Identity()});
	}
	Vector3d b0 = Vector3d::Zero();
	for (const auto &R : M.rests)
		b0 += R.gyr / static_cast<double>(M.rests.size());
	for (const Motion &m : det.motions) {
		const long a = rest_of[m.from], b = rest_of[m.to];
		if (!m.unusable.empty() || a < 0 || b < 0 || m.samples.size() < 2)
			continue;
		BoundModel::Move mv{&m, static_cast<size_t>(a), static_cast<size_t>(b), 0};
		M.links.push_back(mv);
		if (M.turns) {
			// a turn: a whole turn about the vertical (the moves between the faces
			// are a quarter or half of one)
			Vector3d phi = Vector3d::Zero();
			for (size_t i = 0; i + 1 < m.samples.size(); ++i)
				for (int k = 0; k < 3; ++k)
					phi[k] +=
					    (0.5 * (m.samples[i].gyr[k] + m.samples[i + 1].gyr[k]) -
					     b0[k]) *
					    MPCAL_DEG2RAD * (m.samples[i + 1].t - m.samples[i].t);
			const Vector3d u = M.rests[mv.a].acc.normalized();
			if (std::fabs(phi.norm() - M.turn) > 0.15 * M.turn ||
			    std::fabs(phi.dot(u)) < 0.9 * phi.norm())
				continue;
			mv.sign = phi.dot(u) > 0 ? 1 : -1;
		}
		M.moves.push_back(mv);
	}
	return M;
}

// What `mpcal fit` gives the fits for an ADIS16350 stream when the bias instability is
// on: the data sheet's bias wander.
std::optional<NoiseModel> data_sheet_noise(bool wander)
{
	if (!wander)
		return std::nullopt;
	return adis16350_datasheet_noise(AccelUnit::G, GyroUnit::DPS);
}

// The counts of seeds inside a true 95 % interval that all 42 parameters' checks (two
// scenarios) leave together with probability 0.99: each count is binomial (seeds,
// 0.95), each tail 0.01 / 84 (Bonferroni). For 200 seeds 177 to 199 (0.885-0.995): the
// 93-97 % of the pooled check is only 1.3 of a single parameter's standard deviations
// (0.015) wide.
std::pair<int, int> coverage_band(int seeds)
{
	const double tail = 0.01 / 84;
	std::vector<double> pmf(static_cast<size_t>(seeds) + 1);
	for (int k = 0; k <= seeds; ++k)
		pmf[static_cast<size_t>(k)] = std::exp(
		    std::lgamma(seeds + 1.0) - std::lgamma(k + 1.0) - std::lgamma(seeds - k + 1.0) +
		    k * std::log(0.95) + (seeds - k) * std::log(0.05));
	// lo: the fewest inside that a tail of at most `tail` lies below; hi likewise
	int lo = 0, hi = seeds;
	for (double c = 0; lo < seeds && c + pmf[static_cast<size_t>(lo)] <= tail;)
		c += pmf[static_cast<size_t>(lo++)];
	for (double c = 0; hi > 0 && c + pmf[static_cast<size_t>(hi)] <= tail;)
		c += pmf[static_cast<size_t>(hi--)];
	return {lo, hi};
}

void gyro_monte_carlo(const std::string &name, GyroMethod method, size_t min_used, bool wander)
{
	const std::string scenario = scenario_copy(name, wander);
	const emu::Scenario sc = emu::load(scenario);
	// the bound models the white noise and the Gauss-Markov bias, no random walk
	ASSERT_EQ(sc->gyro_noise.random_walk, 0.0);
	ASSERT_EQ(sc->accel_noise.random_walk, 0.0);
	VectorXd truth = VectorXd::Zero(BoundModel::kTheta);
	truth.head<9>() = emu::gyro_truth(*sc);
	for (int k = 0; k < 9; ++k)
		truth[kMotionParams + k] = sc->gyro_g_sens[k / 3][k % 3];
	// the horizontal Earth rate's direction in the first rest's frame hardly moves the
	// Jacobians (it enters them times the scale and misalignment): its magnitude along
	// one of the two directions across the vertical
	truth[BoundModel::kGyro] =
	    MPCAL_EARTH_RATE_RADPS * std::cos(sc->latitude_deg * MPCAL_DEG2RAD) / MPCAL_DEG2RAD;
	truth.segment<9>(BoundModel::kGyro + BoundModel::kEarth) = emu::accel_truth(*sc);
	const double g = sc->gravity_mps2 / MPCAL_STANDARD_GRAVITY_MPS2;
	const int n = kMotionParamsG;
	VectorXd sq = VectorXd::Zero(n), crb = VectorXd::Zero(n), crb_joint = VectorXd::Zero(n),
	         mean = VectorXd::Zero(n), reported = VectorXd::Zero(n);
	std::vector<int> inside(n, 0);
	const std::optional<NoiseModel> sheet = data_sheet_noise(wander);
	for (int seed = kFirstSeed; seed < kFirstSeed + kSeeds; ++seed) {
		const Series s = through_adisd(scenario, seed);
		DetectOptions d;
		d.keep_motions = true;
		const Detection det = detect(s, d);
		AccelCalOptions ao;
		ao.fit.jackknife = false;
		ao.fit.g_scale = g;
		if (sheet)
			ao.fit.wander = sheet->accel;
		const AccelCalResult acc = calibrate_accelerometer({det}, g, "g", ao);
		MotionCalOptions o;
		o.method = method;
		o.turn_angle_deg = 360;
		o.latitude_deg = sc->latitude_deg;
		o.jackknife = false;
		if (sheet)
			o.wander = sheet->gyro;
		const MotionCalResult r = calibrate_gyro_motions({det}, acc, o);
		ASSERT_TRUE(r.converged) << "seed " << seed;
		ASSERT_TRUE(r.g_fitted) << "seed " << seed;
		ASSERT_GE(r.used.size(), min_used) << "seed " << seed;
		BoundModel M = bound_model(det, sc, method);
		ASSERT_EQ(M.moves.size(), r.used.size()) << "seed " << seed;
		MatrixXd joint;
		const MatrixXd B = M.bound(truth, joint);
		for (int k = 0; k < n; ++k) {
			const double e = r.p[k] - truth[k];
			sq[k] += e * e;
			mean[k] += e;
			crb[k] += B(k, k);
			crb_joint[k] += joint(k, k);
			reported[k] += r.sigma[k] * r.sigma[k];
			inside[static_cast<size_t>(k)] += std::fabs(e) <= 1.959964 * r.sigma[k];
			if (std::fabs(e) > 3.5 * r.sigma[k]) // 1 in 2000 for a normal error
				std::printf("  seed %d: %s off by %.1f sigma\n", seed,
				            kMotionParamNames[static_cast<size_t>(k)],
				            e / r.sigma[k]);
		}
	}
	int pooled = 0;
	for (int c : inside)
		pooled += c;
	const double coverage = static_cast<double>(pooled) / (static_cast<double>(n) * kSeeds);
	std::printf("%s, %d seeds from %d%s: 95 %% coverage %.4f pooled over %d parameters\n",
	            name.c_str(), kSeeds, kFirstSeed, wander ? ", bias instability on" : "",
	            coverage, n);
	const std::pair<int, int> band = coverage_band(kSeeds);
	std::printf("  per parameter: %d to %d of %d seeds inside\n", band.first, band.second,
	            kSeeds);
	// sigma/bound: the fit's reported sigma (RMS over the seeds) against the bound, so
	// that an estimator worse than the bound and a sigma too small tell apart
	std::printf("  parameter    RMS error       bound   ratio  mean/bound  coverage  "
	            "sigma/bound  joint CRB ratio\n");
	for (int k = 0; k < n; ++k) {
		const double rms = std::sqrt(sq[k] / kSeeds), bound = std::sqrt(crb[k] / kSeeds);
		const double cov_k = static_cast<double>(inside[static_cast<size_t>(k)]) / kSeeds;
		const char *pname = kMotionParamNames[static_cast<size_t>(k)];
		const double joint_bound = std::sqrt(crb_joint[k] / kSeeds);
		std::printf("  %-10s %11.4g %11.4g %7.3f %+10.3f %9.3f %12.3f %11.4g %5.3f\n",
		            pname, rms, bound, rms / bound, mean[k] / kSeeds / bound, cov_k,
		            std::sqrt(reported[k] / kSeeds) / bound, joint_bound,
		            rms / joint_bound);
		if (kSeeds >= 200) {
			EXPECT_LE(rms, 1.2 * bound) << pname;
			EXPECT_GE(inside[static_cast<size_t>(k)], band.first) << pname;
			EXPECT_LE(inside[static_cast<size_t>(k)], band.second) << pname;
		}
	}
	if (kSeeds >= 200) {
		EXPECT_GE(coverage, 0.93);
		EXPECT_LE(coverage, 0.97);
	}
}

} // namespace

TEST(GyroMonteCarlo, HandHeldMotionsThroughAdisdCoverAndReachTheBound)
{
	gyro_monte_carlo("handheld.scn", GyroMethod::Poses, 38, false);
}

TEST(GyroMonteCarlo, KnownAngleTurnsThroughAdisdCoverAndReachTheBound)
{
	gyro_monte_carlo("turns.scn", GyroMethod::Turns, 12, false);
}

TEST(GyroMonteCarlo, HandHeldMotionsUnderBiasInstabilityCoverAndReachTheBound)
{
	gyro_monte_carlo("handheld.scn", GyroMethod::Poses, 38, true);
}

TEST(GyroMonteCarlo, KnownAngleTurnsUnderBiasInstabilityCoverAndReachTheBound)
{
	gyro_monte_carlo("turns.scn", GyroMethod::Turns, 12, true);
}
