// A session on a temperature ramp taken through the steps of `mpcal fit --gyro
// --temperature-model linear|quadratic` (host/app/fit_cmd.cpp) in-process: detection
// with the motions kept, the accelerometer's constant fit and its temperature model,
// the accelerometer's poses and motion samples folded to the reference temperature, the
// gyro bias's model from the rests, the gyro's rest means and motion samples compensated
// with it, then the gyro fit from the motions with the scale's coefficients.
#pragma once

#include "core/calibrate.hpp"
#include "core/detect.hpp"
#include "core/gyro_motion.hpp"
#include "core/model.hpp"
#include "core/temperature.hpp"
#include "emu_session.hpp"

#include "mpcal/physics.h"

#include <cmath>
#include <vector>

namespace tempsession
{

struct Result {
	mpcal::Series s;
	mpcal::Detection raw; // as detected, before the temperature models were folded in
	mpcal::Detection det; // as the gyro fit saw it
	mpcal::AccelCalResult acc;
	mpcal::TempFitResult accel_temp;
	mpcal::GyroTempResult gyro_temp;
	mpcal::MotionCalResult gyro;
};

// The temperature a motion's sample is taken at: between its two rests', linearly in
// time, as mpcal fit takes it.
template <class F> void for_motion_samples(mpcal::Detection &det, F &&f)
{
	for (mpcal::Motion &m : det.motions) {
		const double t0 = det.intervals[m.from].temp_mean,
		             t1 = det.intervals[m.to].temp_mean;
		if (!std::isfinite(t0) || !std::isfinite(t1) || m.samples.empty())
			continue;
		const double a = m.samples.front().t, e = m.samples.back().t;
		for (mpcal::MotionSample &x : m.samples)
			f(x, t0 + (e > a ? (x.t - a) / (e - a) : 0.0) * (t1 - t0));
	}
}

inline Result run(const adis_emu_scenario &sc, uint64_t seed, int order,
                  const mpcal::MotionCalOptions &motion_options)
{
	using namespace mpcal;
	Result r;
	r.s = emu::run(sc, seed, true);
	DetectOptions d;
	d.keep_motions = true;
	r.det = detect(r.s, d);
	r.raw = r.det;
	const double g = sc.gravity_mps2 / MPCAL_STANDARD_GRAVITY_MPS2;
	AccelCalOptions ao;
	ao.fit.jackknife = false;
	ao.fit.g_scale = g;
	ao.fit.max_sigma = 1.0; // the temperature model determines the constants
	r.acc = calibrate_accelerometer({r.det}, g, "g", ao);

	TempFitOptions to;
	to.order = order;
	to.g_scale = g;
	to.jackknife = motion_options.jackknife;
	r.accel_temp = fit_temperature_model(r.acc.obs, to, r.acc.fit.p);
	const Vec9 p0 = r.accel_temp.constant();
	const auto fold = [&](const Eigen::Vector3d &l, double T) {
		return std::isfinite(T)
		           ? Eigen::Vector3d(forward(p0, calibrate(r.accel_temp.at(T), l)))
		           : l;
	};
	for (Interval &iv : r.det.intervals)
		iv.acc_mean = fold(iv.acc_mean, iv.temp_mean);
	for_motion_samples(r.det, [&](MotionSample &x, double T) {
		const Eigen::Vector3d v = fold(Eigen::Vector3d(x.acc[0], x.acc[1], x.acc[2]), T);
		for (int i = 0; i < 3; ++i)
			x.acc[i] = static_cast<float>(v[i]);
	});
	for (Observation &o : r.acc.obs)
		o.mean = fold(o.mean, o.temp);
	r.acc.fit.p = p0;
	r.acc.fit.cov = r.accel_temp.cov.topLeftCorner<9, 9>();
	r.acc.fit.sigma = r.accel_temp.sigma.head<9>();

	std::vector<Observation> rests;
	std::vector<Eigen::Vector3d> rest_f;
	for (const Interval &iv : r.det.intervals) {
		if (!iv.kept || iv.kind != IntervalKind::Static)
			continue;
		Observation o;
		o.mean = iv.gyr_mean;
		o.cov = iv.gyr_cov;
		o.t0 = iv.t0;
		o.t1 = iv.t1;
		o.temp = iv.temp_mean;
		rests.push_back(o);
		rest_f.push_back(iv.acc_mean / g);
	}
	const double earth_dps = MPCAL_EARTH_RATE_RADPS * 180.0 / M_PI;
	r.gyro_temp = fit_gyro_bias_temperature(rests, order, r.accel_temp.reference_c,
	                                        std::nullopt, earth_dps, 0, &rest_f);
	const auto bias_change = [&](double T) {
		return Eigen::Vector3d(r.gyro_temp.at(T) - r.gyro_temp.bias);
	};
	for (Interval &iv : r.det.intervals)
		if (std::isfinite(iv.temp_mean))
			iv.gyr_mean -= bias_change(iv.temp_mean);
	for_motion_samples(r.det, [&](MotionSample &x, double T) {
		const Eigen::Vector3d c = bias_change(T);
		for (int i = 0; i < 3; ++i)
			x.gyr[i] = static_cast<float>(x.gyr[i] - c[i]);
	});

	MotionCalOptions mo = motion_options;
	mo.temperature_order = order;
	mo.reference_c = r.gyro_temp.reference_c;
	mo.latitude_deg = sc.latitude_deg;
	r.gyro = calibrate_gyro_motions({r.det}, r.acc, mo);
	return r;
}

} // namespace tempsession
