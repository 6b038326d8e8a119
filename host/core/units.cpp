#include "core/units.hpp"

#include "core/errors.hpp"

extern "C" {
#include "mpcal/adis16350_regs.h"
#include "mpcal/physics.h"
}

#include <cmath>
#include <sstream>

namespace mpcal
{

const char *unit_name(AccelUnit u)
{
	return u == AccelUnit::G ? "g" : "m/s2";
}
const char *unit_name(GyroUnit u)
{
	return u == GyroUnit::DPS ? "deg/s" : "rad/s";
}
double to_si(AccelUnit u)
{
	return u == AccelUnit::G ? MPCAL_STANDARD_GRAVITY_MPS2 : 1.0;
}
double to_si(GyroUnit u)
{
	return u == GyroUnit::DPS ? MPCAL_DEG2RAD : 1.0;
}

AccelUnit parse_accel_unit(const std::string &s)
{
	if (s == "g")
		return AccelUnit::G;
	if (s == "m/s2" || s == "m/s^2" || s == "mps2")
		return AccelUnit::MPS2;
	throw UsageError("unknown accelerometer unit '" + s + "' (expected g, m/s2 or counts)");
}

GyroUnit parse_gyro_unit(const std::string &s)
{
	if (s == "deg/s" || s == "dps")
		return GyroUnit::DPS;
	if (s == "rad/s" || s == "rps")
		return GyroUnit::RADPS;
	throw UsageError("unknown gyroscope unit '" + s + "' (expected deg/s, rad/s or counts)");
}

ResolvedUnits resolve_units(const UnitOptions &o)
{
	ResolvedUnits r;
	if (o.accel_unit == "counts") {
		r.accel = parse_accel_unit(o.accel_lsb_unit);
		r.accel_counts.active = true;
		// Without --accel-lsb the sensor this tool is made for is assumed.
		r.accel_counts.lsb =
		    o.accel_lsb ? *o.accel_lsb
		                : (r.accel == AccelUnit::G
		                       ? ADIS_ACCEL_G_PER_LSB
		                       : ADIS_ACCEL_G_PER_LSB * MPCAL_STANDARD_GRAVITY_MPS2);
		r.accel_counts.offset = o.accel_offset;
		if (!(r.accel_counts.lsb > 0.0) || !std::isfinite(r.accel_counts.lsb))
			throw UsageError("--accel-lsb must be a positive number");
	} else {
		if (o.accel_lsb)
			throw UsageError("--accel-lsb is only meaningful with --accel-unit counts");
		r.accel = parse_accel_unit(o.accel_unit);
	}
	if (o.gyro_unit == "counts") {
		r.gyro = parse_gyro_unit(o.gyro_lsb_unit);
		r.gyro_counts.active = true;
		r.gyro_counts.lsb = o.gyro_lsb ? *o.gyro_lsb
		                               : (r.gyro == GyroUnit::DPS
		                                      ? ADIS_GYRO_DPS_PER_LSB_300
		                                      : ADIS_GYRO_DPS_PER_LSB_300 * MPCAL_DEG2RAD);
		r.gyro_counts.offset = o.gyro_offset;
		if (!(r.gyro_counts.lsb > 0.0) || !std::isfinite(r.gyro_counts.lsb))
			throw UsageError("--gyro-lsb must be a positive number");
	} else {
		if (o.gyro_lsb)
			throw UsageError("--gyro-lsb is only meaningful with --gyro-unit counts");
		r.gyro = parse_gyro_unit(o.gyro_unit);
	}
	return r;
}

Gravity resolve_gravity(const GravityOptions &o)
{
	if (o.gravity_mps2 && o.latitude_deg)
		throw UsageError("give either --gravity or --latitude/--height, not both");
	if (o.gravity_mps2) {
		const double g = *o.gravity_mps2;
		// Anything outside 9.76..9.84 m/s2 is not the Earth's surface: likely a unit slip.
		if (!(g > 9.7 && g < 9.9))
			throw UsageError("--gravity " + std::to_string(g) +
			                 " m/s2 is not a local gravity on Earth (9.78..9.84 m/s2)");
		std::ostringstream s;
		s.precision(7);
		s << "--gravity " << g << " m/s2";
		return {g, s.str(), false};
	}
	if (o.latitude_deg) {
		const double lat = *o.latitude_deg;
		if (!(lat >= -90.0 && lat <= 90.0))
			throw UsageError("--latitude must be within -90..90 degrees");
		if (!(o.height_m > -500.0 && o.height_m < 10000.0))
			throw UsageError("--height must be within -500..10000 m");
		const double g = mpcal_normal_gravity(lat, o.height_m);
		std::ostringstream s;
		s.precision(7);
		s << "WGS 84 normal gravity at latitude " << lat << " deg, height " << o.height_m
		  << " m";
		return {g, s.str(), false};
	}
	return {MPCAL_STANDARD_GRAVITY_MPS2,
	        "standard gravity 9.80665 m/s2 (assumed: give --gravity or --latitude)", true};
}

double gravity_in_unit(double local_mps2, AccelUnit u)
{
	return local_mps2 / to_si(u);
}

} // namespace mpcal
