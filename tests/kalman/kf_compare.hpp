// Step-by-step comparison of the fixed-point filter with the double reference
// (block form, which test_kf_reference checks against the full 9-state form).
#ifndef MPCAL_TESTS_KF_COMPARE_HPP
#define MPCAL_TESTS_KF_COMPARE_HPP

#include "kf_reference.hpp"
#include "kf_test_common.hpp"

#include <algorithm>
#include <cstdio>
#include <functional>

namespace kft
{

// The reference with exactly the fixed filter's (quantised) parameters.
inline mpcal::kf::KfConfig ref_config(const struct kf_params &p, double dt)
{
	const double u = kUg, ud = kUg * dt, ud2 = kUg * dt * dt;
	mpcal::kf::KfConfig c;
	c.r = cov_si(static_cast<double>(p.r), u * u);
	c.q = cov_si(static_cast<double>(p.q), u * u);
	c.p0_acc = cov_si(static_cast<double>(p.p0_aa), u * u);
	c.p0_vel = cov_si(static_cast<double>(p.p0_vv), ud * ud);
	c.p0_pos = cov_si(static_cast<double>(p.p0_pp), ud2 * ud2);
	return c;
}

// Documented bounds (firmware/kalman/README.md, "Agreement with the reference").
struct Bounds {
	double acc_si = 0.5 * kLsbSi; // 0.5 LSB = 1.261 mg
	double gain_rel = 1e-4;
	double vel_rel = 1e-4, pos_rel = 1e-4;
	// Absolute floors where the state is small: four quanta of the state's
	// format plus the rounding random walk (README: per step about 1e-9 m/s and
	// 2.4e-8 m rms at 200 Hz) at 4 sigma, which grows as sqrt(steps).
	double vel_quanta = 4, pos_quanta = 4;
	double vel_floor_si = 1e-8; // m/s * sqrt(step)
	double pos_floor_si = 1e-7; // m * sqrt(step)
};

struct Stats {
	uint64_t n = 0;
	double max_acc_err = 0, max_gain_rel[3] = {0, 0, 0};
	double max_vel_excess = 0, max_pos_excess = 0; // max of err / allowed
	uint64_t at_vel_excess = 0, at_pos_excess = 0;
	double max_vel_err = 0, max_pos_err = 0;
	double sum_acc_err = 0, sum_acc_err2 = 0;
	double sum_vel_err = 0, sum_pos_rel_err = 0;
	uint64_t violations = 0, not_pd = 0;
	uint64_t first_violation = UINT64_MAX;
	double mean_acc_err() const
	{
		return sum_acc_err / static_cast<double>(n * 3);
	}
	double rms_acc_err() const
	{
		return std::sqrt(sum_acc_err2 / static_cast<double>(n * 3));
	}
	void print(const char *name) const
	{
		std::printf(
		    "[%s] n=%llu max|da|=%.3g m/s2 (%.3g LSB) mean da=%.3g m/s2 rms da=%.3g\n"
		    "   gain rel: Kp %.3g Kv %.3g Ka %.3g; max|dv| %.3g m/s (%.3g of bound), "
		    "max|dp| %.3g m (%.3g of bound, step %llu); violations %llu, not PD %llu\n",
		    name, static_cast<unsigned long long>(n), max_acc_err, max_acc_err / kLsbSi,
		    mean_acc_err(), rms_acc_err(), max_gain_rel[0], max_gain_rel[1],
		    max_gain_rel[2], max_vel_err, max_vel_excess, max_pos_err, max_pos_excess,
		    static_cast<unsigned long long>(at_pos_excess),
		    static_cast<unsigned long long>(violations),
		    static_cast<unsigned long long>(not_pd));
	}
	// Every step within the bounds of the reference and every tested fixed
	// covariance positive definite.
	void expect_follows_reference() const
	{
		EXPECT_EQ(violations, 0u) << "first at step " << first_violation;
		EXPECT_EQ(not_pd, 0u);
	}
};

// Runs both filters over n samples from `input` (micro-g per axis) and checks
// every step. `pd_every`: how often the fixed covariance is Cholesky-tested.
inline Stats compare_fixed_with_reference(const struct kf_params &par, double dt, uint64_t n,
                                          const std::function<std::array<int32_t, 3>()> &input,
                                          const Bounds &b = Bounds(), uint64_t pd_every = 1)
{
	struct kf_fixed kf;
	if (kf_fixed_init(&kf, &par) != 0)
		throw std::runtime_error("kf_fixed_init failed");
	mpcal::kf::KfAxisReference ref(ref_config(par, dt), dt);
	Stats s;
	for (uint64_t t = 0; t < n; t++) {
		const std::array<int32_t, 3> z = input();
		struct kf_fixed_out out;
		kf_fixed_update(&kf, z.data(), &out);
		ref.step(Eigen::Vector3d(z[0] * kUg, z[1] * kUg, z[2] * kUg));
		bool bad = false;
		const auto k = fixed_gain_si(kf, dt);
		for (int j = 0; j < 3; j++) {
			const double kr = ref.K()(j);
			const double rel =
			    kr != 0 ? std::fabs(k[j] - kr) / std::fabs(kr) : std::fabs(k[j]);
			s.max_gain_rel[j] = std::max(s.max_gain_rel[j], rel);
			bad |= rel > b.gain_rel;
		}
		for (int i = 0; i < 3; i++) {
			const double da = acc_si(out.acc[i]) - ref.x()(2, i);
			const double dv = vel_si(out.vel[i], dt) - ref.x()(1, i);
			const double dp = pos_si(out.pos[i], dt) - ref.x()(0, i);
			const double sq = std::sqrt(static_cast<double>(t + 1));
			const double av =
			    std::max(b.vel_rel * std::fabs(ref.x()(1, i)),
			             b.vel_quanta * vel_si(1, dt) + b.vel_floor_si * sq);
			const double ap =
			    std::max(b.pos_rel * std::fabs(ref.x()(0, i)),
			             b.pos_quanta * pos_si(1, dt) + b.pos_floor_si * sq);
			s.max_acc_err = std::max(s.max_acc_err, std::fabs(da));
			s.max_vel_err = std::max(s.max_vel_err, std::fabs(dv));
			s.max_pos_err = std::max(s.max_pos_err, std::fabs(dp));
			if (std::fabs(dv) / av > s.max_vel_excess) {
				s.max_vel_excess = std::fabs(dv) / av;
				s.at_vel_excess = t;
			}
			if (std::fabs(dp) / ap > s.max_pos_excess) {
				s.max_pos_excess = std::fabs(dp) / ap;
				s.at_pos_excess = t;
			}
			s.sum_acc_err += da;
			s.sum_acc_err2 += da * da;
			s.sum_vel_err += dv;
			bad |= std::fabs(da) > b.acc_si || std::fabs(dv) > av || std::fabs(dp) > ap;
		}
		if (pd_every && t % pd_every == 0 && !chol3_pd(fixed_cov_si(kf, dt)))
			s.not_pd++;
		if (bad) {
			s.violations++;
			s.first_violation = std::min(s.first_violation, t);
		}
		s.n++;
	}
	if (kf.flags != 0)
		s.violations++; // no saturation is expected in these runs
	return s;
}

} // namespace kft

#endif
