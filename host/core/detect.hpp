// Static-pose and rotation-plate segment detection, in seconds and anchored to an
// absolute noise level.
#pragma once

#include "core/series.hpp"

#include <Eigen/Core>
#include <string>
#include <vector>

namespace mpcal
{

enum class NoiseReference { Datasheet, Rest };

struct DetectOptions {
	NoiseReference noise = NoiseReference::Datasheet;
	double window_s = 1.0;     // moving-variance window
	double factor = 3.0;       // static if window std <= factor * reference std, per axis
	double min_dwell_s = 2.0;  // shortest interval kept, after trimming
	double edge_s = 0.5;       // trimmed from each end of a still run (settling)
	double rest_s = 10.0;      // initial rest used by NoiseReference::Rest
	double drift_sigma = 6.0;  // reject when the first and last thirds differ by more
	double rotation_dps = 5.0; // |mean gyro| above this makes a still run a rotation segment
	// Datasheet noise densities, in the series' units per sqrt(Hz); zero = from
	// adis16350_regs.h converted to the series' unit.
	double accel_density = 0.0;
	double gyro_density = 0.0;
};

enum class IntervalKind { Static, Rotation };

struct Interval {
	size_t i0 = 0, i1 = 0; // sample range [i0, i1)
	double t0 = 0, t1 = 0; // seconds
	bool kept = false;
	IntervalKind kind = IntervalKind::Static;
	std::string reason; // why rejected (empty when kept)
	Eigen::Vector3d acc_mean = Eigen::Vector3d::Zero();
	Eigen::Matrix3d acc_cov = Eigen::Matrix3d::Zero(); // covariance of the mean
	Eigen::Vector3d acc_std = Eigen::Vector3d::Zero(); // per-sample standard deviation
	Eigen::Vector3d gyr_mean = Eigen::Vector3d::Zero();
	Eigen::Matrix3d gyr_cov = Eigen::Matrix3d::Zero();
	double temp_mean = NAN;
	size_t n = 0;
};

struct Detection {
	std::vector<Interval> intervals; // all candidates in time order, kept and rejected
	Eigen::Vector3d accel_ref_std;   // per-sample reference noise (series unit)
	Eigen::Vector3d gyro_ref_std;
	double accel_tau = 1.0; // integrated autocorrelation time, samples
	double gyro_tau = 1.0;
	std::string reference; // text description of the noise anchor
	size_t window = 0;     // samples
	size_t kept_static() const;
	size_t kept_rotation() const;
};

// Throws InputError when the rest reference is chosen but the start is not still.
Detection detect(const Series &s, const DetectOptions &o);

// Mean and covariance-of-the-mean over [i0, i1) with the session's correlation time.
void interval_stats(const Series &s, Interval &iv, double acc_tau, double gyr_tau);

} // namespace mpcal
