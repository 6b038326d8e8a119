// Applying a calibration file to a session (mpcal apply) and checking a session
// against one (mpcal check).
#pragma once

#include "core/calib_file.hpp"
#include "core/detect.hpp"
#include "core/series.hpp"

#include <ostream>
#include <string>

namespace mpcal
{

// Refuses (InputError) when the session's declared units differ from the file's
// input units, or when the numbers are implausible for the declared unit.
void check_units(const CalibrationFile &c, const Series &s);

// f = M^-1 (l - b) for every sample of each triad the file calibrates, in place.
void apply_calibration(const CalibrationFile &c, Series &s);

// CSV: t,ax,ay,az[,gx,gy,gz][,temp] with a header line.
void write_series_csv(const std::string &path, const Series &s);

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
CheckResult check_session(const CalibrationFile &c, const Series &calibrated, const Detection &d,
                          double target, double bias_stability, std::ostream &o);

} // namespace mpcal
