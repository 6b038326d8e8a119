// The calibration: what a fit produced, as mpcal writes it and adisd loads it. One
// type is made from the fits, checks that a session is in its units, applies itself
// to samples, and saves and loads the file (JSON, "format": "mpcal-calibration",
// "version": 1; its shape is a contract with adisd and with users, host/README.md).
#pragma once

#include "core/calibrate.hpp"
#include "core/gyro_motion.hpp"
#include "core/model.hpp"
#include "core/series.hpp"
#include "core/temperature.hpp"

#include "mpcal/calib_grammar.h"

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mpcal
{

// The gyroscope's terms beyond eq. 1 that the fits from the motions or turns
// determine (core/gyro_motion.hpp): the upper triangle of K, so that K is the full
// misalignment to the accelerometer's axes, and the g-sensitivity G (the gyro's
// input unit per g of calibrated specific force). Written as "cross_axis" and
// "g_sensitivity" in the gyroscope block (file version 2).
struct GyroFrameTerms {
	std::string method;                              // "poses" or "turns"
	Eigen::Vector3d cross = Eigen::Vector3d::Zero(); // u_xy, u_xz, u_yz
	Eigen::Vector3d cross_sigma = Eigen::Vector3d::Constant(NAN);
	Eigen::Vector3d cross_sigma_jackknife = Eigen::Vector3d::Constant(NAN);
	bool has_g = false;
	Eigen::Matrix3d g = Eigen::Matrix3d::Zero(); // per g
	Eigen::Matrix3d g_sigma = Eigen::Matrix3d::Constant(NAN);
	// K^-1 and G: w = K^-1 (l - b - G f), f the calibrated specific force in g
	Eigen::Matrix3d k_matrix(const Vec9 &p) const;
};

// A triad's temperature model (core/temperature.hpp), the triad's "temperature"
// block: b(T) = b + kb dT + kb2 dT^2, s(T) = s + ks dT + ks2 dT^2, dT = T - T0, T the
// mean of the three gyro temperature sensors ("sensor": "mean") or, in a file that
// says "axis" or nothing, each axis' own sensor. Outside range_c widened by margin_c
// the calibration does not apply (mpcal apply and check refuse, adisd flags).
struct TemperatureTerms {
	int order = 1;               // 1 "linear", 2 "quadratic"
	std::string sensor = "mean"; // "mean" or "axis"
	double reference_c = 0;
	Eigen::Vector3d kb = Eigen::Vector3d::Zero(), ks = Eigen::Vector3d::Zero();
	Eigen::Vector3d kb2 = Eigen::Vector3d::Zero(), ks2 = Eigen::Vector3d::Zero();
	// sigmas of kb, ks, kb2, ks2 (NaN: not determined, written as null)
	Eigen::Matrix<double, 3, 4> sigma = Eigen::Matrix<double, 3, 4>::Constant(NAN);
	Eigen::Matrix<double, 3, 4> sigma_jackknife = Eigen::Matrix<double, 3, 4>::Constant(NAN);
	double range_min = NAN, range_max = NAN; // NaN: no range recorded
	double margin_c = MPCAL_CALIB_DEFAULT_MARGIN_C;
	std::vector<double> pose_temperatures_c; // may be empty
	bool has_range() const
	{
		return std::isfinite(range_min) && std::isfinite(range_max);
	}
	// eq. 10's parameters at T from the constant ones
	Vec9 at(const Vec9 &p, double T) const;
	// the member names of the four coefficient vectors
	static const char *const kNames[4];
};

struct TriadCalibration {
	std::string model;       // "eq10" or "bias-scale" (accelerometer), "eq1" (gyroscope)
	std::string input_unit;  // g | m/s2 | deg/s | rad/s
	std::string output_unit; // same as input_unit
	Vec9 p = Vec9::Zero();
	Mat9 cov = Mat9::Zero();
	Vec9 sigma = Vec9::Zero();
	Vec9 sigma_jackknife = Vec9::Constant(NAN); // NaN is written as null
	// White noise alone (sigma holds the bias wander too); optional on reading
	Vec9 sigma_white = Vec9::Constant(NAN);
	int poses = 0;
	int iterations = 0;
	double rms_residual = 0;
	double gravity = 0; // m/s2, local gravity used for the session
	bool converged = false;
	// The poses' scatter about the fit beyond their noise (input unit; NaN: unknown):
	// written as fit.bias_stability, which mpcal check takes as the in-run bias
	// stability. Read when it is a number >= 0, else ignored (an unknown key to adisd).
	double bias_stability = NAN;
	// Gyroscope only: the terms beyond eq. 1 (absent: K is eq. 1's lower triangle).
	std::optional<GyroFrameTerms> frame;
	std::optional<TemperatureTerms> temperature;

	// The fit's parameters and statistics; observations: poses or plate segments.
	static TriadCalibration from_fit(const FitResult &f, const char *model, const char *unit,
	                                 size_t observations, double gravity_mps2);

	// The same calibration in another of the grammar's units for this triad (g or
	// m/s2; deg/s or rad/s): the biases, their covariance and sigmas and the residual
	// RMS converted with the grammar's factors (mpcal/calib_grammar.h), as adisd
	// converts on load. UsageError for a unit the grammar does not name.
	TriadCalibration in_unit(bool gyro, const std::string &unit) const;
};

// The session a fit came from, as the file records it beside the parameters.
struct FitSession {
	std::vector<std::string> sources;                   // the input files, in order
	std::string serial;                                 // empty: not recorded
	const std::vector<Series> *series = nullptr;        // read from sources; [0] sets the units
	const std::vector<Detection> *detections = nullptr; // of series, for the temperature
	double gravity_mps2 = 0;                            // local gravity used
	// sensor.model; empty: ADIS16350 for adisd's streams (candump, recording), else
	// "unknown"
	std::string sensor_model;
};

struct Calibration {
	std::string created; // ISO-8601 UTC
	nlohmann::ordered_json sensor = nlohmann::ordered_json::object();
	std::optional<TriadCalibration> accelerometer, gyroscope;
	// The sensor's noise (common/formats/README.md, "noise"): null when no noise model
	// is known; made by calibration_noise_section (core/noise_fit.hpp).
	nlohmann::ordered_json noise = nullptr;

	// accel or gyro may be null (a gyro-only or an accelerometer-only fit);
	// plate_rates_dps are the known plate rates as given, in deg/s.
	static Calibration from_fit(const FitSession &session, const AccelCalResult *accel,
	                            const GyroCalResult *gyro,
	                            const std::vector<double> &plate_rates_dps);
	// The gyroscope from the motions or turns (gyro_motion.hpp) in place of the
	// plate's: accel_g is one g in the accelerometer's unit (G is written per g).
	void set_gyro_motions(const MotionCalResult &m, const char *gyro_unit, double gravity_mps2,
	                      double accel_g);
	// The file's version: 2 when it holds a block version 1 does not have.
	int version() const;

	// The calibration grammar (common/formats/README.md, "Calibration file"), as
	// adisd reads it: every required key, the sizes, the ranges of
	// mpcal/calib_grammar.h. Throw InputError naming the file and what is wrong, and
	// nothing else but std::bad_alloc; load: Error(kExitNoInput) for a file that cannot
	// be opened. from_json checks the fields of a document already read; parse and
	// load read the text first (parse_calibration_json: its structure).
	static Calibration from_json(const nlohmann::ordered_json &j, const std::string &name);
	static Calibration parse(std::string_view text, const std::string &name);
	static Calibration load(const std::string &path);

	nlohmann::ordered_json to_json() const;
	// Written to path.tmp and renamed: adisd, which reloads on SIGHUP, never reads half
	// a file.
	void save(const std::string &path) const;

	// Both triads in the given units (apply and check use the session's).
	Calibration in_units(AccelUnit accel, GyroUnit gyro) const;

	// Refuses (InputError) a session whose declared units differ from the file's input
	// units (convert with in_units first), or whose numbers are implausible for the
	// declared unit.
	void check_units(const Series &s) const;
	// f = M^-1 (l - b) for every sample of each triad the calibration holds, in place,
	// with the parameters at the sample's temperature where a triad has a temperature
	// model. InputError for a session without a temperature, or with a sample outside
	// the model's range widened by its margin (it is not extrapolated).
	void apply(Series &s) const;
	// The same refusal alone (mpcal check of a stream adisd calibrated).
	void check_temperature_range(const Series &s) const;
};

// The accelerometer's joint temperature fit in place of its constant one: the
// constant parameters at the reference temperature, their covariance, and the terms.
void set_temperature_model(TriadCalibration &t, const TempFitResult &r);
// The gyro bias's temperature model from the rests (the gyro fit ran on samples
// compensated with it: its bias is the one at the reference temperature). The scale's
// coefficients are not determined at rest: zero, their sigma null.
void set_temperature_model(TriadCalibration &t, const GyroTempResult &g);
// The scale's coefficients the rotations determined (m.scale_tempco_order > 0) into the
// gyro's temperature block set from the rests; nothing when they were not fitted.
void set_scale_temperature_terms(TriadCalibration &t, const MotionCalResult &m);

std::string iso8601_now();

} // namespace mpcal
