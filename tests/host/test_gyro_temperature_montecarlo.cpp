// Monte Carlo of the gyro's temperature coefficients over 200 seeds of the ramp scenario
// (common/scenarios/ramp.scn: 60 poses over about 30 C with 3 s motions between them,
// the gyro's bias tempco 0.1, -0.07, 0.04 deg/s/C and scale tempco 600, -400, 300
// ppm/C), generated in-process by the emulator's physics path, and taken through mpcal
// fit's steps (temperature_session.hpp, the linear model): the bias coefficients kb
// from the rests, the scale coefficients ks from the motions.
//
// The bound is computed here, not taken from the fit: the rests' and motions'
// residuals are re-implemented (each rest's gyro mean against b + kb dT + G f + K(T)
// times the Earth rate, each motion's attitude carrying one rest's up direction onto
// the next's, K(T)'s diagonal 1 + s + ks dT, the horizontal Earth rate an unknown
// vector), their Jacobians by central differences at the truth in the parameters (the
// gyro's 21, ks, kb, the Earth rate's two) and in every noise source (each rest's
// accelerometer and gyro means, each motion's integrated white gyro noise), the
// sources' variances the emulator's configured noise densities over the rests' and
// motions' durations. The bound is the inverse Fisher information of those rows with
// the residuals' full covariance (a rest's direction in both of its motions), averaged
// over the seeds; the accelerometer calibration's own error is left out of it (it adds
// about 2 % to the scale coefficients' sigma on this scenario).
//
// Two cases of 200 seeds. The emulator's bias instability off: every coefficient's RMS
// error within 1.2 times its bound; the 95 % interval from the fit's reported sigma
// covers the truth in 93-97 % of the cases pooled over the six coefficients. The bias
// instability on (0.7 mg and 0.015 deg/s, 100 s) and the fits told of it, as mpcal fit
// tells them the data sheet's for an adisd stream: the bound above is the white
// noise's, so the reported sigma is checked, the same coverage and every RMS error
// within 1.2 times the reported sigma's RMS. MPCAL_MC_SEEDS sets fewer seeds (no checks
// then).
//
// Long (labels montecarlo, long): about 1 s per seed and case.
#include "rotation_math.hpp"
#include "temperature_session.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

using namespace mpcal;
using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

namespace
{

const int kSeeds = std::getenv("MPCAL_MC_SEEDS") ? std::atoi(std::getenv("MPCAL_MC_SEEDS")) : 200;

using testmc::across;
using testmc::rotation;
using testmc::skew;

// The parameters: the gyro's 21 (gyro_motion.hpp's order), ks, kb, the Earth rate's
// horizontal part (deg/s, across the first rest's up direction).
constexpr int kKs = kMotionParamsG, kKb = kKs + 3, kEarth = kKb + 3, kTheta = kEarth + 2;

Matrix3d gyro_k(const VectorXd &p, double dT)
{
	Matrix3d K;
	K << 1 + p[3], p[9], p[10], -p[6], 1 + p[4], p[11], p[7], -p[8], 1 + p[5];
	for (int i = 0; i < 3; ++i)
		K(i, i) += p[kKs + i] * dT;
	return K;
}

Matrix3d gyro_g(const VectorXd &p)
{
	Matrix3d G;
	for (int k = 0; k < 9; ++k)
		G(k / 3, k % 3) = p[kMotionParams + k];
	return G;
}

struct BoundModel {
	struct Rest {
		Vector3d acc,
		    gyr; // the accelerometer's mean folded to the reference, the gyro's raw
		double T = 0, dT = 0;
		Matrix3d C0 = Matrix3d::Identity();
	};
	struct Move {
		const Motion *raw = nullptr, *folded = nullptr;
		size_t a = 0, b = 0;
		double dT = 0;
	};
	Vec9 pa;       // the accelerometer at the reference temperature
	double t0 = 0; // the reference temperature, C
	double earth_up = 0;
	double gyro_density = 0, accel_density = 0;
	std::vector<Rest> rests;
	std::vector<Move> moves;

	// The motion's rotation (end frame to start frame) with the parameters th: the raw
	// rates less the bias at each sample's temperature (between its rests', as the fit
	// takes it) and G f, through K at the motion's temperature.
	Matrix3d integrate(const Move &mv, const VectorXd &th) const
	{
		const Matrix3d Ki = gyro_k(th, mv.dT).inverse(), G = gyro_g(th);
		const auto &s = mv.raw->samples;
		const auto &f = mv.folded->samples;
		const double Ta = rests[mv.a].dT, Tb = rests[mv.b].dT;
		const double t_a = s.front().t, t_e = s.back().t;
		const auto rate = [&](size_t i) {
			const double dT =
			    Ta + (t_e > t_a ? (s[i].t - t_a) / (t_e - t_a) : 0.0) * (Tb - Ta);
			const Vector3d l(s[i].gyr[0], s[i].gyr[1], s[i].gyr[2]);
			const Vector3d fc =
			    calibrate(pa, Vector3d(f[i].acc[0], f[i].acc[1], f[i].acc[2]));
			return Vector3d(Ki * (l - th.head<3>() - th.segment<3>(kKb) * dT - G * fc) *
			                MPCAL_DEG2RAD);
		};
		Matrix3d C = Matrix3d::Identity();
		Vector3d w0 = rate(0);
		for (size_t i = 0; i + 1 < s.size(); ++i) {
			const Vector3d w1 = rate(i + 1);
			C = C * rotation(0.5 * (w0 + w1) * (s[i + 1].t - s[i].t));
			w0 = w1;
		}
		return C;
	}

	int sources() const
	{
		return 6 * static_cast<int>(rests.size()) + 3 * static_cast<int>(moves.size());
	}
	VectorXd source_variances() const
	{
		VectorXd v(sources());
		int k = 0;
		for (size_t j = 0; j < rests.size(); ++j) {
			// a white density N (one-sided) gives a mean over T the variance N^2 / 2T
			v.segment<3>(k).setConstant(accel_density * accel_density /
			                            (2 * rests[j].T));
			v.segment<3>(k + 3).setConstant(gyro_density * gyro_density /
			                                (2 * rests[j].T));
			k += 6;
		}
		for (const Move &mv : moves) {
			const double T = mv.raw->samples.back().t - mv.raw->samples.front().t;
			v.segment<3>(k).setConstant(std::pow(gyro_density * MPCAL_DEG2RAD, 2) * T /
			                            2);
			k += 3;
		}
		return v;
	}

	VectorXd residuals(const VectorXd &th, const std::vector<Matrix3d> &C,
	                   const VectorXd &e) const
	{
		const size_t nr = rests.size();
		VectorXd r(3 * static_cast<int>(nr) + 2 * static_cast<int>(moves.size()));
		const Matrix3d G = gyro_g(th);
		std::vector<Vector3d> f(nr), u(nr);
		for (size_t k = 0; k < nr; ++k) {
			f[k] = calibrate(pa, rests[k].acc + e.segment<3>(6 * static_cast<int>(k)));
			u[k] = f[k].normalized();
		}
		const Eigen::Matrix<double, 3, 2> E0 = across(rests[0].acc.normalized());
		int row = 0;
		for (size_t k = 0; k < nr; ++k) {
			const Vector3d earth =
			    earth_up * u[k] + rests[k].C0.transpose() * E0 * th.segment<2>(kEarth);
			r.segment<3>(row) = rests[k].gyr +
			                    e.segment<3>(6 * static_cast<int>(k) + 3) -
			                    th.head<3>() - th.segment<3>(kKb) * rests[k].dT -
			                    G * f[k] - gyro_k(th, rests[k].dT) * earth;
			row += 3;
		}
		for (size_t j = 0; j < moves.size(); ++j) {
			const Move &mv = moves[j];
			const Vector3d d =
			    e.segment<3>(6 * static_cast<int>(nr) + 3 * static_cast<int>(j));
			const Vector3d v = (rotation(d) * C[j]).transpose() * u[mv.a];
			r.segment<2>(row) =
			    across(rests[mv.b].acc.normalized()).transpose() * (v - u[mv.b]);
			row += 2;
		}
		return r;
	}

	// The inverse Fisher information of the rows at the parameters th.
	MatrixXd bound(const VectorXd &th)
	{
		// one chain: every motion links its rests' headings
		for (const Move &mv : moves)
			rests[mv.b].C0 = rests[mv.a].C0 * integrate(mv, th);
		const auto integrals = [&](const VectorXd &t) {
			std::vector<Matrix3d> C;
			for (const Move &mv : moves)
				C.push_back(integrate(mv, t));
			return C;
		};
		const std::vector<Matrix3d> C0 = integrals(th);
		const VectorXd e0 = VectorXd::Zero(sources());
		const int rows = static_cast<int>(residuals(th, C0, e0).size());
		MatrixXd J(rows, kTheta), D(rows, sources());
		VectorXd step(kTheta);
		step.head<3>().setConstant(1e-3);                 // deg/s
		step.segment<9>(3).setConstant(1e-5);             // scales, rad
		step.segment<9>(kMotionParams).setConstant(1e-3); // deg/s/g
		step.segment<3>(kKs).setConstant(1e-7);           // per C
		step.segment<3>(kKb).setConstant(1e-4);           // deg/s/C
		step.segment<2>(kEarth).setConstant(1e-3);        // deg/s
		for (int k = 0; k < kTheta; ++k) {
			VectorXd tp = th, tm = th;
			tp[k] += step[k];
			tm[k] -= step[k];
			const bool moves_change = k < kEarth; // the Earth rate is in the rests only
			J.col(k) = (residuals(tp, moves_change ? integrals(tp) : C0, e0) -
			            residuals(tm, moves_change ? integrals(tm) : C0, e0)) /
			           (2 * step[k]);
		}
		const VectorXd var = source_variances();
		for (int k = 0; k < sources(); ++k) {
			VectorXd ep = e0, em = e0;
			const double s = std::sqrt(var[k]);
			ep[k] = s;
			em[k] = -s;
			D.col(k) = (residuals(th, C0, ep) - residuals(th, C0, em)) / (2 * s);
		}
		const Eigen::LLT<MatrixXd> llt(D * var.asDiagonal() * D.transpose());
		const MatrixXd W = llt.matrixL().solve(J);
		return (W.transpose() * W).ldlt().solve(MatrixXd::Identity(kTheta, kTheta));
	}
};

BoundModel bound_model(const tempsession::Result &r, const adis_emu_scenario &sc)
{
	BoundModel M;
	M.pa = r.acc.fit.p;
	M.t0 = r.gyro_temp.reference_c;
	M.earth_up =
	    MPCAL_EARTH_RATE_RADPS * std::sin(sc.latitude_deg * MPCAL_DEG2RAD) / MPCAL_DEG2RAD;
	M.gyro_density = sc.gyro_noise.density;
	M.accel_density = sc.accel_noise.density;
	std::vector<long> rest_of(r.det.intervals.size(), -1);
	for (size_t i = 0; i < r.det.intervals.size(); ++i) {
		const Interval &iv = r.det.intervals[i];
		if (!iv.kept || iv.kind != IntervalKind::Static)
			continue;
		rest_of[i] = static_cast<long>(M.rests.size());
		M.rests.push_back({iv.acc_mean, r.raw.intervals[i].gyr_mean, iv.t1 - iv.t0,
		                   iv.temp_mean - M.t0, Matrix3d::Identity()});
	}
	for (size_t j = 0; j < r.det.motions.size(); ++j) {
		const Motion &m = r.det.motions[j];
		const long a = rest_of[m.from], b = rest_of[m.to];
		if (!m.unusable.empty() || a < 0 || b < 0 || m.samples.size() < 2)
			continue;
		const size_t ia = static_cast<size_t>(a), ib = static_cast<size_t>(b);
		M.moves.push_back(
		    {&r.raw.motions[j], &m, ia, ib, 0.5 * (M.rests[ia].dT + M.rests[ib].dT)});
	}
	return M;
}

// The truth at the reference temperature t0 (emu::temperature_truth).
VectorXd truth_at(const adis_emu_scenario &sc, double t0)
{
	const emu::TemperatureTruth tt = emu::temperature_truth(sc, sc.gyro, t0);
	VectorXd th = VectorXd::Zero(kTheta);
	th.head<9>() = tt.p;
	for (int k = 0; k < 9; ++k)
		th[kMotionParams + k] = sc.gyro_g_sens[k / 3][k % 3];
	th.segment<3>(kKs) = tt.ks;
	th.segment<3>(kKb) = tt.kb;
	// the horizontal Earth rate's direction hardly moves the Jacobians (it enters them
	// times the scales): its magnitude along one of the two directions
	th[kEarth] =
	    MPCAL_EARTH_RATE_RADPS * std::cos(sc.latitude_deg * MPCAL_DEG2RAD) / MPCAL_DEG2RAD;
	return th;
}

// wander: the emulator's bias instability on and the fits told of it; the bound is
// the white noise's, so only the reported sigma is checked (its coverage, and the
// RMS error against the RMS of the reported sigma).
void run_case(bool wander)
{
	emu::Scenario sc = emu::load(std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/ramp.scn");
	tempsession::Wander told;
	if (wander) {
		told.accel = emu::wander(sc->accel_noise);
		told.gyro = emu::wander(sc->gyro_noise);
	} else {
		sc->gyro_noise.bias_instability = 0;
		sc->accel_noise.bias_instability = 0;
	}
	const char *names[6] = {"ks_x", "ks_y", "ks_z", "kb_x", "kb_y", "kb_z"};
	VectorXd sq = VectorXd::Zero(6), crb = VectorXd::Zero(6), mean = VectorXd::Zero(6),
	         reported = VectorXd::Zero(6);
	std::vector<int> inside(6, 0);
	double span = 0;
	for (int seed = 1; seed <= kSeeds; ++seed) {
		MotionCalOptions mo;
		mo.jackknife = false;
		const tempsession::Result r =
		    tempsession::run(*sc, static_cast<uint64_t>(seed), 1, mo, told);
		ASSERT_TRUE(r.gyro.converged) << "seed " << seed;
		ASSERT_EQ(r.gyro.scale_tempco_order, 1)
		    << "seed " << seed << ": " << r.gyro.scale_tempco_note;
		BoundModel M = bound_model(r, *sc);
		ASSERT_EQ(M.moves.size(), r.gyro.used.size()) << "seed " << seed;
		const VectorXd th = truth_at(*sc, r.gyro_temp.reference_c);
		const MatrixXd B = M.bound(th);
		span += (r.gyro.rotation_tmax - r.gyro.rotation_tmin) / kSeeds;
		for (int k = 0; k < 6; ++k) {
			const int i = k % 3;
			const bool ks = k < 3;
			const double est = ks ? r.gyro.ks(i, 0) : r.gyro_temp.kb(i, 0);
			const double sigma =
			    ks ? r.gyro.ks_sigma(i, 0) : r.gyro_temp.kb_sigma(i, 0);
			const int col = (ks ? kKs : kKb) + i;
			const double e = est - th[col];
			sq[k] += e * e;
			mean[k] += e;
			crb[k] += B(col, col);
			reported[k] += sigma * sigma;
			inside[static_cast<size_t>(k)] += std::fabs(e) <= 1.959964 * sigma;
		}
	}
	int pooled = 0;
	for (int c : inside)
		pooled += c;
	const double coverage = static_cast<double>(pooled) / (6.0 * kSeeds);
	std::printf("ramp.scn, %d seeds, bias instability %s, rotations spanning %.1f C: 95 %% "
	            "coverage %.4f pooled over 6 coefficients\n",
	            kSeeds, wander ? "on" : "off", span, coverage);
	std::printf("  coefficient   RMS error  white bound  ratio  mean/bound  sigma/RMS  "
	            "coverage\n");
	for (int k = 0; k < 6; ++k) {
		const double rms = std::sqrt(sq[k] / kSeeds), bound = std::sqrt(crb[k] / kSeeds),
		             sigma = std::sqrt(reported[k] / kSeeds);
		std::printf("  %-10s %11.4g %11.4g %7.3f %+10.3f %9.3f %9.3f\n", names[k], rms,
		            bound, rms / bound, mean[k] / kSeeds / bound, sigma / rms,
		            static_cast<double>(inside[static_cast<size_t>(k)]) / kSeeds);
		if (kSeeds >= 200) {
			if (wander) {
				EXPECT_LE(rms, 1.2 * sigma) << names[k];
			} else {
				EXPECT_LE(rms, 1.2 * bound) << names[k];
			}
		}
	}
	if (kSeeds >= 200) {
		EXPECT_GE(coverage, 0.93);
		EXPECT_LE(coverage, 0.97);
	}
}

} // namespace

TEST(GyroTemperatureMonteCarlo, RampCoefficientsReachTheBoundAndCover)
{
	run_case(false);
}

TEST(GyroTemperatureMonteCarlo, UnderTheBiasInstabilityTheReportedSigmaCovers)
{
	run_case(true);
}
