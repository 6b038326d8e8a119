// The temperature models carried into the detections that the later steps read: the
// accelerometer's folded into every pose mean and motion sample (the gyro fits' gravity
// directions, the drift budget), the gyro bias's taken out of the gyro's rest means and
// motion samples, so that the gyro fits see the parameters at the reference
// temperature. A motion's sample is taken at the temperature between its two rests',
// linearly in time (a motion lasts seconds; the rests' means are what was measured).
#pragma once

#include "core/calibrate.hpp"
#include "core/detect.hpp"
#include "core/temperature.hpp"

#include <Eigen/Core>
#include <optional>
#include <vector>

namespace mpcal
{

// Every pose mean and motion sample moved to what it would read at the reference
// temperature, l' = M0 f + b0 with f calibrated at its own temperature; acc's
// observations too, and its parameters, covariance and sigmas those at the reference.
// acc's bias wander becomes the one the temperature fit was made with (none when it had
// none): a wander the constant fit estimated from its residuals is mostly the
// temperature's drift, and would tilt the gyro fits' up directions by that much.
void fold_accel_temperature(std::vector<Detection> &dets, AccelCalResult &acc,
                            const TempFitResult &t, const std::optional<TriadNoise> &wander);

// The gyro bias's change from the reference taken out of the rests' means and the
// motions' samples.
void compensate_gyro_temperature(std::vector<Detection> &dets, const GyroTempResult &g);

// The gyro's static rests of the detections (session numbered by detection, the
// temperature of each), and the calibrated accelerometer's up direction of each in f
// (divided by the target norm g).
std::vector<Observation> gyro_rests(const std::vector<Detection> &dets, double g,
                                    std::vector<Eigen::Vector3d> &f);

} // namespace mpcal
