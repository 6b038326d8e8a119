// The calibration: what a fit produced, as mpcal writes it and adisd loads it. One
// type is made from the fits, checks that a session is in its units, applies itself
// to samples, and saves and loads the file (JSON, "format": "mpcal-calibration",
// "version": 1; its shape is a contract with adisd and with users, host/README.md).
#pragma once

#include "core/calibrate.hpp"
#include "core/model.hpp"
#include "core/series.hpp"

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace mpcal
{

struct TriadCalibration {
	std::string model;       // "eq10" (accelerometer) or "eq1" (gyroscope)
	std::string input_unit;  // g | m/s2 | deg/s | rad/s
	std::string output_unit; // same as input_unit
	Vec9 p = Vec9::Zero();
	Mat9 cov = Mat9::Zero();
	Vec9 sigma = Vec9::Zero();
	Vec9 sigma_jackknife = Vec9::Constant(NAN); // NaN is written as null
	int poses = 0;
	int iterations = 0;
	double rms_residual = 0;
	double gravity = 0; // m/s2, local gravity used for the session
	bool converged = false;

	// The fit's parameters and statistics; observations: poses or plate segments.
	static TriadCalibration from_fit(const FitResult &f, const char *model, const char *unit,
	                                 size_t observations, double gravity_mps2);
};

// The session a fit came from, as the file records it beside the parameters.
struct FitSession {
	std::vector<std::string> sources;                   // the input files, in order
	std::string serial;                                 // empty: not recorded
	const std::vector<Series> *series = nullptr;        // read from sources; [0] sets the units
	const std::vector<Detection> *detections = nullptr; // of series, for the temperature
	double gravity_mps2 = 0;                            // local gravity used
};

struct Calibration {
	std::string created; // ISO-8601 UTC
	nlohmann::ordered_json sensor = nlohmann::ordered_json::object();
	std::optional<TriadCalibration> accelerometer, gyroscope;

	// accel or gyro may be null (a gyro-only or an accelerometer-only fit);
	// plate_rates_dps are the known plate rates as given, in deg/s.
	static Calibration from_fit(const FitSession &session, const AccelCalResult *accel,
	                            const GyroCalResult *gyro,
	                            const std::vector<double> &plate_rates_dps);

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

	// Refuses (InputError) a session whose declared units differ from the file's input
	// units, or whose numbers are implausible for the declared unit.
	void check_units(const Series &s) const;
	// f = M^-1 (l - b) for every sample of each triad the calibration holds, in place.
	void apply(Series &s) const;
};

std::string iso8601_now();

} // namespace mpcal
