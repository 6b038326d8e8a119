// Checking a calibrated session against gravity (mpcal check): the static poses'
// norms against their expected spread.
#pragma once

#include "core/calibration.hpp"
#include "core/detect.hpp"
#include "core/series.hpp"

#include <ostream>

namespace mpcal
{

struct CheckResult {
	size_t poses = 0;
	double mean_error = 0, rms_error = 0; // |f| - g over the static poses, input unit
	double expected_rms = 0;              // from the poses' standard errors
	double chi2_per_pose = 0;
	bool consistent = false;
};
// Each pose's expected spread combines its noise, the calibration's own uncertainty
// (covariance scaled up to the jackknife sigma where that is larger) and the sensor's
// in-run bias stability (per axis, input unit).
CheckResult check_session(const Calibration &c, const Series &calibrated, const Detection &d,
                          double target, double bias_stability, std::ostream &o);

} // namespace mpcal
