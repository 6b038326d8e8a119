// Statistical tests of the emulator's physics: noise density and Allan
// deviation against the configured noise model, pose means against eq. 10,
// the rotation plate, the warm-up curve and local gravity. Each bound is the
// sampling error of the estimate (analytic, or the spread over seeds).
#include "emu_test_util.hpp"

extern "C" {
#include "mpcal/physics.h"
}

using namespace emutest;

namespace
{

struct Series {
	std::vector<double> ch[6]; // gyro x y z (deg/s), accel x y z (g)
	std::vector<double> temp[3];
	std::vector<uint64_t> t;
	std::vector<adis_emu_sample> raw;
};

double gyro_lsb(uint16_t sens)
{
	const unsigned r = (sens & ADIS_SENS_RANGE_MASK) >> ADIS_SENS_RANGE_SHIFT;
	return r & ADIS_SENS_RANGE_300   ? ADIS_GYRO_DPS_PER_LSB_300
	       : r & ADIS_SENS_RANGE_150 ? ADIS_GYRO_DPS_PER_LSB_300 / 2
	                                 : ADIS_GYRO_DPS_PER_LSB_300 / 4;
}

Series run(const adis_emu_scenario *sc, uint64_t seed, bool keep_raw = false)
{
	Series s;
	EmuPtr e(adis_emu_create(sc, seed));
	const double gl = gyro_lsb(sc->flash[ADIS_REG_SENS_AVG / 2]);
	adis_emu_sample x;
	while (adis_emu_next_sample(e.get(), &x) == 1) {
		for (int k = 0; k < 3; k++) {
			s.ch[k].push_back(mpcal_raw14(x.out[ADIS_EMU_OUT_XGYRO + k]) * gl);
			s.ch[3 + k].push_back(mpcal_raw14(x.out[ADIS_EMU_OUT_XACCL + k]) *
			                      ADIS_ACCEL_G_PER_LSB);
			s.temp[k].push_back(ADIS_TEMP_C_AT_ZERO +
			                    mpcal_raw12s(x.out[ADIS_EMU_OUT_XTEMP + k]) *
			                        ADIS_TEMP_C_PER_LSB);
		}
		s.t.push_back(x.t_ns);
		if (keep_raw)
			s.raw.push_back(x);
	}
	return s;
}

// Non-overlapping Allan variance at m samples per cluster.
double avar(const std::vector<double> &y, size_t m)
{
	const size_t k = y.size() / m;
	std::vector<double> means(k);
	for (size_t i = 0; i < k; i++) {
		double s = 0;
		for (size_t j = 0; j < m; j++)
			s += y[i * m + j];
		means[i] = s / (double)m;
	}
	double a = 0;
	for (size_t i = 1; i < k; i++)
		a += (means[i] - means[i - 1]) * (means[i] - means[i - 1]);
	return a / (2.0 * (double)(k - 1));
}

// Allan variance of a first-order Gauss-Markov process (sigma, correlation time T).
double avar_gm(double sigma, double T, double tau)
{
	const double x = tau / T;
	return 2 * sigma * sigma * T / tau *
	       (1 - T / (2 * tau) * (3 - 4 * std::exp(-x) + std::exp(-2 * x)));
}

// Allan variance at m samples of white noise (variance s2 per sample) after the
// Bartlett filter with N taps: sum of squares of the filtered Haar wavelet.
double avar_white_filtered(double s2, size_t m, unsigned n)
{
	std::vector<double> h(2 * n - 1, 0.0);
	for (unsigned i = 0; i < n; i++)
		for (unsigned j = 0; j < n; j++)
			h[i + j] += 1.0 / (n * n);
	std::vector<double> haar(2 * m, 0.0);
	for (size_t i = 0; i < m; i++) {
		haar[i] = -1.0 / (double)m;
		haar[m + i] = 1.0 / (double)m;
	}
	double ss = 0;
	for (size_t j = 0; j < 2 * m + h.size() - 1; j++) {
		double c = 0;
		for (size_t i = 0; i < h.size(); i++)
			if (j >= i && j - i < 2 * m)
				c += h[i] * haar[j - i];
		ss += c * c;
	}
	return s2 * ss / 2.0;
}

const std::string kQuietTemp = "temperature noise 0\n";

// White noise at the configured one-sided density D: per-sample variance
// D^2 fs / 2 (+ LSB^2/12) with the filter off. [DS Table 1] densities.
TEST(Physics, WhiteNoiseDensity)
{
	auto sc = parse(static_scenario(200, kQuietTemp + "register SMPL_PRD 0x07\n"
	                                                  "register SENS_AVG 0x0400\n"
	                                                  "accel bias_instability 0 1\n"
	                                                  "gyro bias_instability 0 1\n"));
	Series s = run(sc.get(), 11);
	const double fs = 1.0 / (ADIS_TB_FAST_S * 8);
	const size_t n = s.ch[0].size();
	ASSERT_GT(n, 40000u);
	for (int c = 0; c < 6; c++) {
		const double d =
		    c < 3 ? ADIS_GYRO_NOISE_DENSITY_DPS_RTHZ : ADIS_ACCEL_NOISE_DENSITY_G_RTHZ;
		const double q = c < 3 ? ADIS_GYRO_DPS_PER_LSB_300 : ADIS_ACCEL_G_PER_LSB;
		const double var = stddev(s.ch[c]) * stddev(s.ch[c]);
		const double dhat = std::sqrt((var - q * q / 12) * 2 / fs);
		// relative error of a variance from n samples: sqrt(2/n); of its root: half
		const double rel = std::sqrt(2.0 / (double)n) / 2;
		EXPECT_NEAR(dhat / d, 1.0, 4 * rel) << "channel " << c;
	}
}

// Allan deviation at 1 s with the default unit (white + bias instability,
// 4-tap filter): the mean over seeds is the model within its standard error.
TEST(Physics, AllanDeviationOneSecond)
{
	auto sc = parse(static_scenario(300, kQuietTemp + "register SMPL_PRD 0x07\n"));
	const double fs = 1.0 / (ADIS_TB_FAST_S * 8);
	const size_t m = 205; // ~1.001 s
	const double tau = (double)m / fs;
	const int seeds = 6;
	std::vector<double> est[6];
	for (int sd = 0; sd < seeds; sd++) {
		Series s = run(sc.get(), 100 + (uint64_t)sd);
		for (int c = 0; c < 6; c++)
			est[c].push_back(avar(s.ch[c], m));
	}
	for (int c = 0; c < 6; c++) {
		const adis_emu_noise &nz = c < 3 ? sc->gyro_noise : sc->accel_noise;
		const double q = c < 3 ? ADIS_GYRO_DPS_PER_LSB_300 : ADIS_ACCEL_G_PER_LSB;
		const double s2 = nz.density * nz.density * fs / 2;
		const double model = avar_white_filtered(s2, m, 4) + q * q / 12 / (double)m +
		                     avar_gm(nz.bias_instability, nz.bias_tau_s, tau);
		const double se = stddev(est[c]) / std::sqrt((double)seeds);
		EXPECT_NEAR(mean(est[c]), model, 4 * se) << "channel " << c;
		// and the analytic sampling error agrees in size: sqrt(2/(K-1)) per run
		const double k = 300.0 / tau;
		EXPECT_LT(se / model, 3 * std::sqrt(2 / (k - 1)) / std::sqrt((double)seeds));
		// white dominates at 1 s: ADEV ~ D / sqrt(2 tau)
		EXPECT_NEAR(std::sqrt(model), nz.density / std::sqrt(2 * tau),
		            0.03 * std::sqrt(model));
	}
}

// Bias instability (Gauss-Markov) and random walk at long averaging times.
TEST(Physics, AllanDeviationLongTerm)
{
	auto sc = parse(static_scenario(600, kQuietTemp + "register SMPL_PRD 0x07\n"
	                                                  "register SENS_AVG 0x0400\n"
	                                                  "accel density 2e-4\n"
	                                                  "accel bias_instability 1e-3 30\n"
	                                                  "accel random_walk 2e-5\n"
	                                                  "gyro density 0.005\n"
	                                                  "gyro bias_instability 0.02 30\n"
	                                                  "gyro random_walk 0\n"));
	const double fs = 1.0 / (ADIS_TB_FAST_S * 8);
	const int seeds = 8;
	const size_t ms[2] = {2048, 10240}; // 10 s, 50 s
	std::vector<double> est[2][6];
	for (int sd = 0; sd < seeds; sd++) {
		Series s = run(sc.get(), 500 + (uint64_t)sd);
		for (int j = 0; j < 2; j++)
			for (int c = 0; c < 6; c++)
				est[j][c].push_back(avar(s.ch[c], ms[j]));
	}
	for (int j = 0; j < 2; j++) {
		const double tau = (double)ms[j] / fs;
		for (int c = 0; c < 6; c++) {
			const adis_emu_noise &nz = c < 3 ? sc->gyro_noise : sc->accel_noise;
			const double q = c < 3 ? ADIS_GYRO_DPS_PER_LSB_300 : ADIS_ACCEL_G_PER_LSB;
			const double model = nz.density * nz.density / (2 * tau) +
			                     q * q / 12 / (double)ms[j] +
			                     avar_gm(nz.bias_instability, nz.bias_tau_s, tau) +
			                     nz.random_walk * nz.random_walk * tau / 3;
			const double se = stddev(est[j][c]) / std::sqrt((double)seeds);
			EXPECT_NEAR(mean(est[j][c]), model, 4 * se + 0.02 * model)
			    << "channel " << c << " tau " << tau;
		}
	}
}

// Eq. 10: in each static pose the mean specific force equals M f + b within its
// standard error D / sqrt(2 T). The paper's 39 positions, Table 1 unit.
TEST(Physics, PoseMeansFollowEq10)
{
	auto sc = load("paper39.scn");
	sc->accel_noise.bias_instability = sc->gyro_noise.bias_instability = 0;
	for (int k = 0; k < 3; k++)
		ASSERT_EQ(sc->accel.bias_tempco[k], 0.0)
		    << "the shipped paper39 unit has no tempco";
	Series s = run(sc.get(), 3, true);
	const int np = adis_emu_scenario_pose_count(sc.get());
	ASSERT_EQ(np, 41);
	const double g_loc = mpcal_normal_gravity(39.36, 200) / MPCAL_STANDARD_GRAVITY_MPS2;
	int checked = 0;
	for (int p = 0; p < np; p++) {
		uint64_t t0, t1;
		ASSERT_EQ(adis_emu_scenario_pose_interval(sc.get(), p, &t0, &t1), 0);
		t0 += 100000000; // the filter's settling after the move
		double sum[3] = {0, 0, 0}, f[3] = {0, 0, 0};
		size_t n = 0;
		for (size_t i = 0; i < s.t.size(); i++)
			if (s.t[i] >= t0 && s.t[i] < t1) {
				for (int k = 0; k < 3; k++) {
					sum[k] += s.ch[3 + k][i];
					f[k] = s.raw[i].true_f_g[k];
				}
				n++;
			}
		ASSERT_GT(n, 1000u);
		double expect[3];
		adis_emu_accel_model(sc.get(), f, 25.0, expect);
		const double T = (double)(t1 - t0) * 1e-9;
		const double se = sc->accel_noise.density / std::sqrt(2 * T);
		for (int k = 0; k < 3; k++)
			EXPECT_NEAR(sum[k] / (double)n, expect[k], 4.5 * se)
			    << "pose " << p << " axis " << k;
		EXPECT_NEAR(std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]), g_loc, 1e-12)
		    << "static: |f| is local gravity";
		checked++;
	}
	EXPECT_EQ(checked, 41);
}

// Local gravity from latitude and height (WGS 84 normal gravity), z up.
TEST(Physics, LocalGravityStatic)
{
	auto sc = load("static9000.scn");
	sc->accel_noise.bias_instability = 0;
	Series s = run(sc.get(), 4);
	const double g_loc = mpcal_normal_gravity(39.36, 200) / MPCAL_STANDARD_GRAVITY_MPS2;
	EXPECT_NEAR(sc->gravity_mps2, mpcal_normal_gravity(39.36, 200), 1e-12);
	const double want = (1 + sc->accel.scale[2]) * g_loc + sc->accel.bias[2];
	std::vector<double> z(s.ch[5].begin() + 100, s.ch[5].end());
	const double T = (double)z.size() / 204.8;
	EXPECT_NEAR(mean(z), want, 4.5 * sc->accel_noise.density / std::sqrt(2 * T));
	EXPECT_GE(s.t.size(), 9216u) << "46 s at 204.8 SPS";
}

// The rotation plate: the gyros see the plate rate (plus Earth rate) through
// eq. 1; the accelerometers see the centripetal term of the lever arm.
TEST(Physics, GyroSeesPlateRate)
{
	auto sc = load("rate_plate.scn");
	sc->accel_noise.bias_instability = sc->gyro_noise.bias_instability = 0;
	Series s = run(sc.get(), 5, true);
	const int np = adis_emu_scenario_plate_count(sc.get());
	ASSERT_EQ(np, 14);
	for (int p = 0; p < np; p++) {
		uint64_t t0, t1;
		double axis[3], rate;
		ASSERT_EQ(adis_emu_scenario_plate_interval(sc.get(), p, &t0, &t1, axis, &rate), 0);
		t0 += 50000000;
		double out[6] = {0}, w[3] = {0}, f[3] = {0};
		size_t n = 0;
		for (size_t i = 0; i < s.t.size(); i++)
			if (s.t[i] >= t0 && s.t[i] < t1) {
				for (int k = 0; k < 3; k++) {
					out[k] += s.ch[k][i];
					out[3 + k] += s.ch[3 + k][i];
					w[k] += s.raw[i].true_w_dps[k];
					f[k] += s.raw[i].true_f_g[k];
				}
				n++;
			}
		ASSERT_GT(n, 3000u);
		for (int k = 0; k < 6; k++)
			out[k] /= (double)n;
		for (int k = 0; k < 3; k++) {
			w[k] /= (double)n;
			f[k] /= (double)n;
		}
		// the true rate is the plate rate up to the Earth rate
		const double wn = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
		EXPECT_NEAR(wn, std::fabs(rate), MPCAL_EARTH_RATE_RADPS / MPCAL_DEG2RAD + 1e-9);
		double eg[3], ea[3];
		adis_emu_gyro_model(sc.get(), w, f, 0, 25.0, eg);
		adis_emu_accel_model(sc.get(), f, 25.0, ea);
		const double T = (double)(t1 - t0) * 1e-9;
		for (int k = 0; k < 3; k++) {
			EXPECT_NEAR(out[k], eg[k], 4.5 * sc->gyro_noise.density / std::sqrt(2 * T))
			    << "plate " << p << " gyro axis " << k;
			EXPECT_NEAR(out[3 + k], ea[k],
			            4.5 * sc->accel_noise.density / std::sqrt(2 * T))
			    << "plate " << p << " accel axis " << k;
		}
		// centripetal: |w x (w x r)| = w^2 |r_perp|; r = 4 cm along body x
		const double wr = rate * MPCAL_DEG2RAD;
		const double fn = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
		const double g_loc = sc->gravity_mps2 / MPCAL_STANDARD_GRAVITY_MPS2;
		const double cen = wr * wr * 0.04 / MPCAL_STANDARD_GRAVITY_MPS2;
		const bool x_on_axis = std::fabs(std::fabs(w[0]) - std::fabs(rate)) < 0.01;
		EXPECT_NEAR(fn, std::sqrt(g_loc * g_loc + (x_on_axis ? 0 : cen * cen)), 1e-6)
		    << "plate " << p;
	}
}

// A move between poses is a smooth rotation: the true rates integrate to the
// orientation change, and the tangential/centripetal terms appear and vanish.
TEST(Physics, MovesIntegrateToTheNextPose)
{
	auto sc = parse("mpcal-scenario 1\nlever_arm 0.05 0 0\nrest 1\npose 0 0 90 2 move=2\n");
	adis_emu_truth a, mid, b;
	adis_emu_scenario_truth_at(sc.get(), 1000000000ull - 1, &a);
	adis_emu_scenario_truth_at(sc.get(), 2000000000ull, &mid);
	adis_emu_scenario_truth_at(sc.get(), 3000000000ull + 1, &b);
	EXPECT_EQ(mid.kind, ADIS_EMU_SEG_MOVE);
	EXPECT_EQ(b.pose, 1);
	// integrate the z rate over the move (Earth rate excluded): 90 degrees
	double ang = 0;
	const int n = 20000;
	for (int i = 0; i < n; i++) {
		adis_emu_truth t;
		adis_emu_scenario_truth_at(sc.get(),
		                           1000000000ull + (uint64_t)((i + 0.5) * 1e9 * 2 / n), &t);
		ang += (t.w_dps[2] - a.w_dps[2]) * 2.0 / n;
	}
	EXPECT_NEAR(ang, 90.0, 1e-3);
	// peak rate of the minimum-jerk profile: 1.875 * 90 / 2 deg/s at the middle
	EXPECT_NEAR(mid.w_dps[2] - a.w_dps[2], 1.875 * 45, 1e-6);
	// centripetal at mid-move: -w^2 r along x (tangential is zero at the peak)
	const double w = 1.875 * 45 * MPCAL_DEG2RAD;
	EXPECT_NEAR(mid.f_g[0], -w * w * 0.05 / MPCAL_STANDARD_GRAVITY_MPS2, 1e-6);
	// the orientation turned by 90 deg about z
	EXPECT_NEAR(b.r_nb[1][0], 1.0, 1e-12);
	EXPECT_NEAR(b.r_nb[0][1], -1.0, 1e-12);
}

// The warm-up (paper Fig. 8): T_i = ambient + offset_i + rise (1 - exp(-t/tau));
// the temperature outputs follow it; it settles in about two minutes; the
// accel bias follows its temperature coefficient.
TEST(Physics, WarmupCurveMatchesModel)
{
	auto sc = load("warmup.scn");
	sc->accel_noise.bias_instability = sc->gyro_noise.bias_instability = 0;
	Series s = run(sc.get(), 6);
	const double win = 10.0;
	for (double w0 = 0.2; w0 + win <= 600; w0 += 20) {
		double sum[3] = {0, 0, 0}, mod[3] = {0, 0, 0};
		size_t n = 0;
		for (size_t i = 0; i < s.t.size(); i++) {
			const double t = (double)s.t[i] * 1e-9;
			if (t >= w0 && t < w0 + win) {
				for (int k = 0; k < 3; k++) {
					sum[k] += s.temp[k][i];
					mod[k] += 22.0 + sc->temp_axis_offset_c[k] +
					          9.0 * (1 - std::exp(-t / 30.0));
				}
				n++;
			}
		}
		for (int k = 0; k < 3; k++)
			EXPECT_NEAR(sum[k] / (double)n, mod[k] / (double)n, 0.03)
			    << "window " << w0 << " axis " << k;
	}
	// settled after ~2 minutes: within 0.2 C of the final value
	EXPECT_LT(9.0 * std::exp(-120.0 / 30.0), 0.2);
	// 1-2 C between the axes
	const size_t last = s.t.size() - 1;
	EXPECT_NEAR(s.temp[2][last] - s.temp[0][last], 2.0, 0.4);
	EXPECT_NEAR(s.temp[1][last] - s.temp[0][last], 1.2, 0.4);
	// accel x bias: 4 mg/C over the 9 C rise, seen between the first and last 10 s
	double early = 0, late = 0;
	size_t ne = 0, nl = 0;
	double te = 0, tl = 0;
	for (size_t i = 0; i < s.t.size(); i++) {
		const double t = (double)s.t[i] * 1e-9;
		if (t < 10.2 && t > 0.2) {
			early += s.ch[3][i];
			te += 22.0 + 9.0 * (1 - std::exp(-t / 30.0));
			ne++;
		}
		if (t > 590) {
			late += s.ch[3][i];
			tl += 22.0 + 9.0 * (1 - std::exp(-t / 30.0));
			nl++;
		}
	}
	const double d_t = tl / (double)nl - te / (double)ne;
	const double se = sc->accel_noise.density / std::sqrt(2 * 10.0) * std::sqrt(2.0);
	EXPECT_NEAR(late / (double)nl - early / (double)ne, sc->accel.bias_tempco[0] * d_t,
	            4.5 * se);
}

} // namespace
