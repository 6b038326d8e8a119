// The calibration report: one self-contained HTML file (no request to any server:
// its Content-Security-Policy is default-src 'none', scripts and styles inline) with
// the plots drawn by Chart.js, the Debian package libjs-chart.js's copy inlined.
// Sections: the Table-1 table of each sensor with the fit statistics and every
// warning; the poses on the sphere of gravity directions with the suggested next
// pose, and the gyro's plate segments; the residuals of each pose with their sigma;
// each parameter per iteration; the Allan deviation of the initial rest with its
// fitted noise terms; the temperature; the static Kalman filter's Figures 1-5; the
// drift budget of eq. 3. A section whose data are absent says so.
//
// The page checks itself: once its charts are drawn it writes a JSON status into the
// element #mpcal-status (each chart's canvas size and number of points, any script
// error, console error or blocked request), which the tests read from the DOM that
// headless Chromium dumps.
#pragma once

#include "core/detect.hpp"
#include "core/drift_budget.hpp"
#include "core/fit.hpp"
#include "core/gyro_motion.hpp"
#include "core/noise_fit.hpp"
#include "core/series.hpp"
#include "core/temperature.hpp"

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace mpcal
{

// One fitted triad.
struct ReportSensor {
	std::string name;  // "Accelerometer", "Gyroscope"
	std::string unit;  // of the biases and residuals: g, m/s2, deg/s, rad/s
	std::string title; // the table's caption, as mpcal fit prints it
	bool gyro = false; // observations are plate segments (their axis is drawn)
	const FitResult *fit = nullptr;
	const std::vector<Observation> *obs = nullptr;
};

// The series of the paper's Figures 1-5 for one static segment (SI units).
struct ReportKf {
	std::string what; // which segment, which gravity removed
	double dt = 0;
	size_t level_samples = 0;
	std::vector<Eigen::Vector3d> raw_acc, kf_acc, kf_vel, kf_pos, raw_vel, raw_pos;
};

struct ReportInput {
	std::vector<std::string> sources;
	std::string command;               // the command that made it ("mpcal fit")
	std::string text;                  // what mpcal printed (stdout)
	std::vector<std::string> warnings; // every warning it said, stdout and stderr
	std::vector<ReportSensor> sensors;
	// The first input's detection: its temperature's one-second means over the whole
	// session (null or empty: no temperature plot).
	const Detection *detection = nullptr;
	std::optional<NoiseMeasurement> rest_noise; // Allan deviation of the initial rest
	std::string rest_noise_what;                // where, or why there is none
	std::string temperature_model;              // the fitted model, or why none
	// The fitted temperature models (null: none), their biases in the sensors' units.
	const TempFitResult *accel_temperature = nullptr;
	const GyroTempResult *gyro_temperature = nullptr;
	// The gyro fit from the motions or turns: its scale coefficients, or why none.
	const MotionCalResult *gyro_motion = nullptr;
	std::string accel_unit, gyro_unit;
	std::optional<ReportKf> kf;
	std::string kf_absent; // why there is no Kalman filter section
	bool drift = false;
	DriftErrors drift_before, drift_after;
	double gravity_mps2 = 0;
};

// Where Chart.js is read from: $MPCAL_CHARTJS if set, else the path of Debian's
// libjs-chart.js (MPCAL_CHARTJS_PATH at build time, /usr/share/javascript/chart.js/
// chart.min.js). Throws Error (kExitNoInput) naming the path and the package.
std::string chartjs_path();
std::string read_chartjs();

// The whole page; chartjs is the library's source, inlined.
std::string render_html_report(const ReportInput &in, const std::string &chartjs);

// Renders and writes it (user path, whole file or an error naming it).
void write_html_report(const std::string &path, const ReportInput &in);

// The Lambert azimuthal equal-area projection of a unit vector onto the disk of its
// hemisphere (z >= 0 about +z, z < 0 about -z, seen from outside): radius sqrt(2) at
// the equator, the area of every patch kept.
Eigen::Vector2d equal_area(const Eigen::Vector3d &u);

} // namespace mpcal
