// Shared by the Kalman tests and benchmarks: deterministic synthetic sensor
// input and the unit conversions between the fixed-point filter and SI.
// No Eigen here: the fixed-point-only tests run in the firmware cross builds.
#ifndef MPCAL_TESTS_KF_TEST_COMMON_HPP
#define MPCAL_TESTS_KF_TEST_COMMON_HPP

#include "mpcal/adis16350_regs.h"
#include "mpcal/kf_fixed.h"
#include "mpcal/physics.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <random>

namespace kft
{

constexpr double kGridDt = 1.0 / 200.0; // adisd's output grid, 5 ms

// The filter's parameters from the data-sheet design at the sample interval dt,
// as adisd derives them at start-up; the derivation must succeed.
inline struct kf_params default_params(double dt = kGridDt)
{
	struct kf_design d;
	kf_design_default(&d, dt);
	struct kf_params p;
	EXPECT_EQ(kf_params_from_design(&p, &d), 0);
	return p;
}

constexpr double kUg = MPCAL_STANDARD_GRAVITY_MPS2 * 1e-6; // m/s^2 per micro-g
constexpr double kLsbUg = ADIS_ACCEL_G_PER_LSB * 1e6;      // 2522 micro-g per LSB
constexpr double kLsbSi = ADIS_ACCEL_G_PER_LSB * MPCAL_STANDARD_GRAVITY_MPS2;

// A static sensor: a constant specific force (a tilted gravity vector) plus
// white noise at the data-sheet density over the noise bandwidth (1.85 mg/rtHz
// * sqrt(350 Hz) = 34.6 mg rms per sample, the sensor's unfiltered output noise),
// quantised to 2.522 mg LSBs, delivered in micro-g as adisd does for a
// datasheet-nominal sample (raw count * 2522).
class StaticSensor
{
      public:
	explicit StaticSensor(uint64_t seed, std::array<double, 3> f_g = {0.0523, -0.0871, 0.9948},
	                      double sigma_g = ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * std::sqrt(350.0))
	    : rng_(seed), f_(f_g), sigma_(sigma_g)
	{
	}
	void set_force(std::array<double, 3> f_g)
	{
		f_ = f_g;
	}
	std::array<int32_t, 3> next()
	{
		std::array<int32_t, 3> out{};
		for (int i = 0; i < 3; i++) {
			const double g = f_[i] + (sigma_ > 0 ? sigma_ * nd_(rng_) : 0.0);
			const double raw = std::nearbyint(g / ADIS_ACCEL_G_PER_LSB);
			const double clamped =
			    std::fmax(-8192.0, std::fmin(8191.0, raw)); // 14 bits
			out[i] = static_cast<int32_t>(clamped) * static_cast<int32_t>(kLsbUg);
		}
		return out;
	}

      private:
	std::mt19937_64 rng_;
	std::normal_distribution<double> nd_{0.0, 1.0};
	std::array<double, 3> f_;
	double sigma_;
};

// Fixed-point state -> SI.
inline double acc_si(int64_t a_q4)
{
	return std::ldexp(static_cast<double>(a_q4), -KF_ACC_FRAC) * kUg;
}
inline double acc_state_si(int64_t a_q24)
{
	return std::ldexp(static_cast<double>(a_q24), -KF_STATE_A_FRAC) * kUg;
}
inline double vel_si(int64_t v_q4, double dt)
{
	return std::ldexp(static_cast<double>(v_q4), -KF_ACC_FRAC) * kUg * dt;
}
inline double pos_si(int64_t p, double dt)
{
	return std::ldexp(static_cast<double>(p), KF_POS_UNIT_SHIFT) * kUg * dt * dt;
}
inline double cov_si(double v_q12, double unit)
{
	return std::ldexp(v_q12, -KF_COV_FRAC) * unit;
}

// The fixed filter's shared covariance in SI, row-major [p v a] x [p v a].
inline std::array<double, 9> fixed_cov_si(const struct kf_fixed &kf, double dt)
{
	const double u = kUg, ud = kUg * dt, ud2 = kUg * dt * dt;
	const double paa = cov_si(static_cast<double>(kf.paa), u * u);
	const double pva = cov_si(static_cast<double>(kf.pva), u * ud);
	const double ppa = cov_si(static_cast<double>(kf.ppa), u * ud2);
	const double pvv = cov_si(mpcal_i128_to_double(kf.pvv), ud * ud);
	const double ppv = cov_si(mpcal_i128_to_double(kf.ppv), ud * ud2);
	const double ppp = cov_si(mpcal_i128_to_double(kf.ppp), ud2 * ud2);
	return {ppp, ppv, ppa, ppv, pvv, pva, ppa, pva, paa};
}

// Gains K_p (s^2), K_v (s), K_a (1) in SI.
inline std::array<double, 3> fixed_gain_si(const struct kf_fixed &kf, double dt)
{
	return {std::ldexp(static_cast<double>(kf_fixed_gain(&kf, 0)), -KF_GAIN_FRAC) * dt * dt,
	        std::ldexp(static_cast<double>(kf_fixed_gain(&kf, 1)), -KF_GAIN_FRAC) * dt,
	        std::ldexp(static_cast<double>(kf_fixed_gain(&kf, 2)), -KF_GAIN_A_FRAC)};
}

// Cholesky of a symmetric 3x3 after scaling to unit diagonal (so the test
// does not depend on the wildly different units): true if positive definite.
inline bool chol3_pd(const std::array<double, 9> &P)
{
	double d[3];
	for (int i = 0; i < 3; i++) {
		if (!(P[4 * i] > 0.0))
			return false;
		d[i] = 1.0 / std::sqrt(P[4 * i]);
	}
	double C[3][3];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			C[i][j] = P[3 * i + j] * d[i] * d[j];
	double L[3][3] = {};
	for (int j = 0; j < 3; j++) {
		double s = C[j][j];
		for (int k = 0; k < j; k++)
			s -= L[j][k] * L[j][k];
		if (!(s > 0.0))
			return false;
		L[j][j] = std::sqrt(s);
		for (int i = j + 1; i < 3; i++) {
			double t = C[i][j];
			for (int k = 0; k < j; k++)
				t -= L[i][k] * L[j][k];
			L[i][j] = t / L[j][j];
		}
	}
	return true;
}

} // namespace kft

#endif
