// The calibration file: JSON, "format": "mpcal-calibration", "version": 1. The shape
// is a contract with adisd (which loads it) and with users; see host/README.md.
#pragma once

#include "core/model.hpp"

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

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
};

struct CalibrationFile {
	std::string created; // ISO-8601 UTC
	nlohmann::ordered_json sensor = nlohmann::ordered_json::object();
	std::optional<TriadCalibration> accelerometer, gyroscope;
};

std::string iso8601_now();
nlohmann::ordered_json to_json(const CalibrationFile &c);
// Strict: every required key, the right sizes and finite numbers. Throws InputError.
CalibrationFile calibration_from_json(const nlohmann::ordered_json &j, const std::string &name);
void write_calibration(const std::string &path, const CalibrationFile &c);
CalibrationFile read_calibration(const std::string &path);

} // namespace mpcal
