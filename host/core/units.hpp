// Declared input units, the nominal count conversion, and local gravity expressed
// in the input's unit.
#pragma once

#include "core/series.hpp"

#include <optional>
#include <string>

namespace mpcal
{

// What the user declared on the command line (or the defaults).
struct UnitOptions {
	std::string accel_unit = "g";     // g | m/s2 | counts
	std::optional<double> accel_lsb;  // physical units per count, when counts
	double accel_offset = 0.0;        // counts
	std::string accel_lsb_unit = "g"; // unit of accel_lsb: g | m/s2
	std::string gyro_unit = "deg/s";  // deg/s | rad/s | counts
	std::optional<double> gyro_lsb;
	double gyro_offset = 0.0;
	std::string gyro_lsb_unit = "deg/s"; // deg/s | rad/s
};

// Resolved form: the unit the numbers are in after conversion, and the conversion.
struct ResolvedUnits {
	AccelUnit accel = AccelUnit::G;
	GyroUnit gyro = GyroUnit::DPS;
	CountConversion accel_counts, gyro_counts;
};

// Throws UsageError on an unknown unit or a bad LSB.
ResolvedUnits resolve_units(const UnitOptions &o);

AccelUnit parse_accel_unit(const std::string &s); // "g" | "m/s2"; throws UsageError
GyroUnit parse_gyro_unit(const std::string &s);   // "deg/s" | "rad/s"; throws UsageError

// Local gravity: --gravity (m/s2) or --latitude/--height (WGS 84 normal gravity).
struct GravityOptions {
	std::optional<double> gravity_mps2;
	std::optional<double> latitude_deg;
	double height_m = 0.0;
};
struct Gravity {
	double mps2;        // local gravity magnitude
	std::string source; // how it was obtained, for the report
	bool assumed;       // true when nothing was given and standard gravity is used
};
Gravity resolve_gravity(const GravityOptions &o);

// The norm calibrated specific force must have in a static pose, in the input unit.
// 1 g of the data sheet is standard gravity (9.80665 m/s2); local gravity is not 1 g.
double gravity_in_unit(double local_mps2, AccelUnit u);

} // namespace mpcal
