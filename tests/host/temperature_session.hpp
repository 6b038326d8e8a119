// A session on a temperature ramp taken through the steps of `mpcal fit --gyro
// --temperature-model linear|quadratic` (host/app/fit_cmd.cpp) in-process: detection
// with the motions kept, the accelerometer's constant fit and its temperature model,
// folded into the detection (core/temperature_fold), the gyro bias's model from the
// rests taken out of it, then the gyro fit from the motions with the scale's
// coefficients.
#pragma once

#include "core/calibrate.hpp"
#include "core/detect.hpp"
#include "core/gyro_motion.hpp"
#include "core/model.hpp"
#include "core/temperature.hpp"
#include "core/temperature_fold.hpp"
#include "emu_session.hpp"

#include "mpcal/physics.h"

#include <cmath>
#include <optional>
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

// The bias wander the fits are told of, as mpcal fit tells them the data sheet's for
// an adisd stream (unset: white noise only).
struct Wander {
	std::optional<mpcal::TriadNoise> accel, gyro;
};

inline Result run(const adis_emu_scenario &sc, uint64_t seed, int order,
                  const mpcal::MotionCalOptions &motion_options, const Wander &wander = {})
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
	ao.fit.wander = wander.accel;
	r.acc = calibrate_accelerometer({r.det}, g, "g", ao);

	TempFitOptions to;
	to.order = order;
	to.g_scale = g;
	to.jackknife = motion_options.jackknife;
	to.wander = wander.accel;
	r.accel_temp = fit_temperature_model(r.acc.obs, to, r.acc.fit.p);
	std::vector<Detection> dets{r.det};
	fold_accel_temperature(dets, r.acc, r.accel_temp, to.wander);
	std::vector<Eigen::Vector3d> rest_f;
	const std::vector<Observation> rests = gyro_rests(dets, g, rest_f);
	const double earth_dps = MPCAL_EARTH_RATE_RADPS * 180.0 / M_PI;
	r.gyro_temp = fit_gyro_bias_temperature(rests, order, r.accel_temp.reference_c, wander.gyro,
	                                        earth_dps, 0, &rest_f);
	compensate_gyro_temperature(dets, r.gyro_temp);
	r.det = std::move(dets[0]);

	MotionCalOptions mo = motion_options;
	mo.temperature_order = order;
	mo.reference_c = r.gyro_temp.reference_c;
	mo.latitude_deg = sc.latitude_deg;
	if (wander.gyro)
		mo.wander = wander.gyro;
	r.gyro = calibrate_gyro_motions({r.det}, r.acc, mo);
	return r;
}

} // namespace tempsession
