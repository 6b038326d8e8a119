// From detected intervals to calibrations: the policy checks a user needs (units,
// pose count, distinct orientations, the six-face trap) around the norm fit, the
// classic six-position (eq. 4-5) and linear (eq. 6) methods, and the gyro fit on
// rotation-plate segments (eq. 12) with the bias from the static poses.
#pragma once

#include "core/detect.hpp"
#include "core/fit.hpp"

#include <array>
#include <optional>
#include <vector>

namespace mpcal
{

struct PoseRef {
	size_t input;    // index of the input file
	size_t interval; // index into that input's Detection::intervals
};

struct AccelCalOptions {
	FitOptions fit;
	size_t min_poses = 12;
	double distinct_tol_deg = 3.0;
	double unit_tolerance = 0.1; // pose norms must be within 10 % of gravity, median
	std::vector<size_t> exclude; // 1-based pose numbers left out (--exclude-pose)
};

struct AccelCalResult {
	FitResult fit;
	std::vector<Observation> obs;
	std::vector<PoseRef> refs;   // where each observation came from
	std::vector<size_t> numbers; // 1-based pose numbers of the observations
	double target = 0;           // gravity in the input unit
};

// Collects static poses of the given detections as observations with the target norm.
std::vector<Observation> static_observations(const std::vector<Detection> &dets, double target,
                                             std::vector<PoseRef> *refs);

// Throws InputError (unit implausible) or FitError (poses insufficient / degenerate).
AccelCalResult calibrate_accelerometer(const std::vector<Detection> &dets, double target,
                                       const char *unit, const AccelCalOptions &o);

// True when every observation has one axis within tol_deg of the vertical.
bool all_axis_aligned(const std::vector<Observation> &obs, double tol_deg);

// Eq. 4-5: bias and scale from the six axis-aligned faces; and the 12-parameter
// linear least-squares fit of eq. 6 on the same faces.
struct SixPositionResult {
	std::array<size_t, 6> pose;  // observation index of +x, -x, +y, -y, +z, -z
	Eigen::Vector3d bias, scale; // eq. 4-5
	Eigen::Matrix3d M_linear;    // eq. 6: l = M a + b
	Eigen::Vector3d b_linear;
	double rms_linear = 0; // residual of the 18 equations
};
SixPositionResult six_position(const std::vector<Observation> &obs, double target,
                               double tol_deg = 15.0);

struct GyroCalOptions {
	FitOptions fit;
	std::vector<double> plate_rates; // known rates (gyro unit), matched by norm
	double rate_tolerance = 0.05;    // relative mismatch allowed when matching
	size_t min_segments = 6;
	// Site latitude: the Earth rate's vertical component Omega sin(latitude) adds to
	// the rate of a plate turning about the vertical (with the sign of its sense) and
	// is what a static rest measures along the vertical. Without it the Earth rate is
	// taken as zero, an error of up to 0.0042 deg/s in every segment and rest.
	std::optional<double> latitude_deg;
	GyroUnit unit = GyroUnit::DPS; // the gyro numbers' unit, for the Earth rate
};

struct GyroCalResult {
	FitResult fit;
	std::vector<Observation> obs;
	std::vector<PoseRef> refs;
	// The static rests' own estimate of the bias (least squares of their vertical
	// components, see calibrate_gyroscope), for the report; the fit uses the rows.
	Eigen::Vector3d static_bias = Eigen::Vector3d::Zero();
	Eigen::Matrix3d static_bias_cov = Eigen::Matrix3d::Zero();
	bool static_bias_full = false;        // the rests' up directions determine all three axes
	size_t static_poses = 0;              // rests used: those of inputs with plate segments
	size_t static_poses_other_inputs = 0; // rests of inputs without plate segments, unused
	double earth_rate_up = 0.0; // Omega sin(latitude) in the gyro unit (0 without latitude)
	std::vector<std::string> rejected; // segments whose rate matched no plate rate
};

GyroCalResult calibrate_gyroscope(const std::vector<Detection> &dets, const GyroCalOptions &o);

} // namespace mpcal
