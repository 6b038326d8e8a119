// The gyro calibrated without a rotation plate: from the motions between the static
// poses (the attitude integrated across each motion carries the calibrated gravity
// direction of one pose onto the next's), or from turns by a known angle about the
// vertical between rests (the integrated rate equals the angle times the vertical).
//
// Gyro model, in the frame of the calibrated accelerometer (f its output):
//   l = K w + b + G f,  K = [[1+sx, u_xy, u_xz], [-theta_yz, 1+sy, u_yz],
//                            [theta_zx, -theta_zy, 1+sz]]
// the lower triangle is eq. 1's (the plate's three non-orthogonality angles), the
// upper one the rest of the triad's misalignment to the accelerometer's axes; G (3x3,
// gyro unit per accelerometer unit) is the g-sensitivity, fitted where the rests'
// gravity directions determine it. The static rests give the bias (and G) rows; the
// motions or turns the rest.
#pragma once

#include "core/calibrate.hpp"
#include "core/detect.hpp"
#include "core/noise_model.hpp"

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace mpcal
{

enum class GyroMethod { Plate, Poses, Turns };
const char *gyro_method_name(GyroMethod m);         // "plate", "poses", "turns"
GyroMethod parse_gyro_method(const std::string &s); // UsageError for another name

enum class GSensitivity { Auto, On, Off };
GSensitivity parse_g_sensitivity(const std::string &s); // auto|on|off, UsageError

// bx by bz sx sy sz theta_yz theta_zx theta_zy u_xy u_xz u_yz, then G row-major
// (g_xx .. g_zz) when it is fitted.
constexpr int kMotionParams = 12, kMotionParamsG = 21;
extern const std::array<const char *, kMotionParamsG> kMotionParamNames;

// K of the parameters (the first twelve of p).
Eigen::Matrix3d motion_gyro_matrix(const Eigen::VectorXd &p);

// The covariance of a triad's bias wander means over two spans of time [first, second]
// (seconds, disjoint or the same), per axis, as the fit's weights take it: the
// Gauss-Markov bias correlated as it is; of the random walk only its part within a
// span, on the diagonal (what it accumulated before is common to the neighbouring
// spans, as the bias is). The gyro's enters the rests' and the motions' rows, the
// accelerometer's the rests' up directions.
Eigen::Vector3d wander_mean_covariance(const TriadNoise &t, const std::pair<double, double> &x,
                                       const std::pair<double, double> &y);

// A turn given by time: [t0, t1] seconds on the time axis of input number input
// (0-based in the detections), lying between two rests.
struct TurnInterval {
	size_t input = 0;
	double t0 = 0, t1 = 0;
};

struct MotionCalOptions {
	GyroMethod method = GyroMethod::Poses;
	double turn_angle_deg = 0;    // Turns: the known angle of every turn
	double turn_tolerance = 0.15; // relative: turns farther from it are not used
	// Turns: the turns given by time; empty: every motion between two rests whose
	// angle is within turn_tolerance of turn_angle_deg about the vertical.
	std::vector<TurnInterval> turn_intervals;
	GSensitivity g_sensitivity = GSensitivity::Auto;
	std::optional<double> latitude_deg; // the Earth rate's vertical part at the rests
	GyroUnit unit = GyroUnit::DPS;
	size_t min_motions = 9;
	int max_iterations = 50;
	bool jackknife = true;
	// The gyro's bias wander (unset: white noise only): its dwell variance enters
	// the rests' and the motions' weights.
	std::optional<TriadNoise> wander;
	// Largest acceptable formal sigma of the scales and angles (rad), and of the
	// bias times one second (rad), before a direction counts as undetermined.
	double max_sigma = 5e-3;
	// The scale's temperature coefficients (1: ks, 2: ks and ks2; 0: none): K's diagonal
	// 1 + s + ks dT + ks2 dT^2, dT a motion's (turn's) temperature, the mean of its two
	// rests', minus reference_c (NaN: the rests' mean, rounded to 0.1 C). Fitted only
	// when the rotations span enough temperature for every coefficient's formal sigma
	// to be at most max_scale_tempco_sigma (per C; per C^2 for ks2), else left out
	// with the span needed said (MotionCalResult::scale_tempco_note).
	int temperature_order = 0;
	double reference_c = NAN;
	double max_scale_tempco_sigma = 1e-4;
};

struct MotionIteration {
	int iteration;
	Eigen::VectorXd p;
	double cost, lambda;
};

struct MotionCalResult {
	GyroMethod method = GyroMethod::Poses;
	bool g_fitted = false;
	int n = kMotionParams; // parameters fitted
	Eigen::VectorXd p, sigma, sigma_white, sigma_jackknife;
	Eigen::MatrixXd cov;       // the noise of the motions and rests and the accelerometer's
	Eigen::MatrixXd cov_white; // the gyro's and the poses' noise alone
	int iterations = 0;
	bool converged = false;
	double chi2 = 0;
	int dof = 0;
	double rms_rad = 0;                  // motion residuals, rad
	size_t rests = 0;                    // static rests used (bias rows)
	std::vector<std::string> used;       // the motions or turns used, labelled
	std::vector<std::string> not_used;   // the others, with the reason
	std::vector<double> residual_sigmas; // |normalised residual| per motion (rms of its rows)
	std::vector<MotionIteration> history;
	std::string g_note; // why G was or was not fitted
	// The scale's temperature coefficients: column k-1 holds ks (k = 1) or ks2 (k = 2)
	// of x, y, z; sigma of the fit (noise of the motions and rests, the accelerometer
	// calibration's), of the gyro's noise alone and of the jackknife over the motions.
	int scale_tempco_order = 0; // 0: not fitted (scale_tempco_note says why)
	double reference_c = NAN;
	double rotation_tmin = NAN, rotation_tmax = NAN; // the used rotations' temperatures
	Eigen::Matrix<double, 3, 2> ks = Eigen::Matrix<double, 3, 2>::Zero();
	Eigen::Matrix<double, 3, 2> ks_sigma = Eigen::Matrix<double, 3, 2>::Constant(NAN);
	Eigen::Matrix<double, 3, 2> ks_sigma_white = Eigen::Matrix<double, 3, 2>::Constant(NAN);
	Eigen::Matrix<double, 3, 2> ks_sigma_jackknife = Eigen::Matrix<double, 3, 2>::Constant(NAN);
	std::string scale_tempco_note; // fitted, or why not and the span needed
	// The file's eq. 1 parameters (b, s, lower angles) and the upper terms.
	Vec9 eq1() const;
	Mat9 eq1_cov() const;
	Eigen::Vector3d upper() const; // u_xy, u_xz, u_yz
	Eigen::Vector3d upper_sigma() const;
	Eigen::Vector3d upper_sigma_jackknife() const;
	Eigen::Matrix3d g_matrix() const; // zero when not fitted
};

// The turns file of `mpcal fit --turns`: one turn a line, `START END` (seconds on the
// input's time axis, as mpcal detect prints it) or `INPUT START END` (INPUT the input's
// number, 1 for the first; needed when there are several); `#` starts a comment.
// Throws UsageError naming source and line.
std::vector<TurnInterval> parse_turn_intervals(const std::string &text, const std::string &source,
                                               size_t inputs);

// Needs the accelerometer's calibration (the gravity directions and their
// covariance). Throws FitError naming what to add (motions, rotation axes, rests)
// when the data do not determine the gyro.
MotionCalResult calibrate_gyro_motions(const std::vector<Detection> &dets,
                                       const AccelCalResult &accel, const MotionCalOptions &o);

// The attitude across one motion from calibrated rates (rad/s) at their sample times:
// the rotation from the frame at the end to the frame at the start (exact
// exponential map of the trapezoidal rate on every interval).
Eigen::Matrix3d integrate_attitude(const std::vector<double> &t,
                                   const std::vector<Eigen::Vector3d> &w_radps);

} // namespace mpcal
