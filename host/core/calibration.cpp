#include "core/calibration.hpp"

#include "core/errors.hpp"
#include "core/units.hpp"
#include "core/user_file.hpp"

#include "mpcal/physics.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <sstream>

namespace mpcal
{

using json = nlohmann::ordered_json;

std::string iso8601_now()
{
	std::time_t t = std::time(nullptr);
	std::tm tm{};
	gmtime_r(&t, &tm);
	char b[32];
	std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
	return b;
}

namespace
{

json num_or_null(double v)
{
	return std::isfinite(v) ? json(v) : json(nullptr);
}

json triad_json(const TriadCalibration &t)
{
	json j;
	j["model"] = t.model;
	j["input_unit"] = t.input_unit;
	j["output_unit"] = t.output_unit;
	j["bias"] = {t.p[BX], t.p[BY], t.p[BZ]};
	j["scale"] = {t.p[SX], t.p[SY], t.p[SZ]};
	j["misalignment"] = {{"yz", t.p[TYZ]}, {"zx", t.p[TZX]}, {"zy", t.p[TZY]}};
	j["parameter_order"] = json::array();
	for (const char *n : kParamNames)
		j["parameter_order"].push_back(n);
	json cov = json::array();
	for (int r = 0; r < 9; ++r) {
		json row = json::array();
		for (int c = 0; c < 9; ++c)
			row.push_back(num_or_null(t.cov(r, c)));
		cov.push_back(row);
	}
	j["covariance"] = cov;
	j["sigma"] = json::array();
	j["sigma_jackknife"] = json::array();
	for (int k = 0; k < 9; ++k) {
		j["sigma"].push_back(num_or_null(t.sigma[k]));
		j["sigma_jackknife"].push_back(num_or_null(t.sigma_jackknife[k]));
	}
	j["fit"] = {{"poses", t.poses},
	            {"iterations", t.iterations},
	            {"rms_residual", t.rms_residual},
	            {"gravity", t.gravity},
	            {"converged", t.converged}};
	return j;
}

[[noreturn]] void bad(const std::string &name, const std::string &what)
{
	throw InputError(name + ": not a valid mpcal calibration file: " + what);
}

double get_num(const json &j, const std::string &name, const std::string &path, bool allow_null)
{
	if (allow_null && j.is_null())
		return NAN;
	if (!j.is_number())
		bad(name, path + " must be a number");
	const double v = j.get<double>();
	if (!std::isfinite(v))
		bad(name, path + " must be finite");
	return v;
}

const json &req(const json &j, const char *key, const std::string &name, const std::string &path)
{
	if (!j.is_object() || !j.contains(key))
		bad(name, "missing " + path + key);
	return j.at(key);
}

TriadCalibration triad_from(const json &j, const std::string &name, const std::string &which,
                            const char *expect_model)
{
	TriadCalibration t;
	const std::string P = which + ".";
	const json &m = req(j, "model", name, P);
	// the gyroscope's eq. 1 has the eq. 10 form: adisd takes either name for it
	const bool gyro_alias =
	    std::string(expect_model) == "eq1" && m.is_string() && m.get<std::string>() == "eq10";
	if (!m.is_string() || (m.get<std::string>() != expect_model && !gyro_alias))
		bad(name, P + "model must be \"" + std::string(expect_model) + "\"" +
		              (std::string(expect_model) == "eq1" ? " (or \"eq10\")" : ""));
	t.model = m.get<std::string>();
	const json &iu = req(j, "input_unit", name, P), &ou = req(j, "output_unit", name, P);
	if (!iu.is_string() || !ou.is_string())
		bad(name, P + "input_unit/output_unit must be strings");
	t.input_unit = iu.get<std::string>();
	t.output_unit = ou.get<std::string>();
	const bool accel = which == "accelerometer";
	const bool ok_unit = accel ? (t.input_unit == "g" || t.input_unit == "m/s2")
	                           : (t.input_unit == "deg/s" || t.input_unit == "rad/s");
	if (!ok_unit || t.output_unit != t.input_unit)
		bad(name, P + "unknown unit '" + t.input_unit + "' or output_unit differs");
	auto vec3 = [&](const char *key) {
		const json &a = req(j, key, name, P);
		if (!a.is_array() || a.size() != 3)
			bad(name, P + key + " must be an array of 3 numbers");
		return Eigen::Vector3d(get_num(a[0], name, P + key, false),
		                       get_num(a[1], name, P + key, false),
		                       get_num(a[2], name, P + key, false));
	};
	t.p.head<3>() = vec3("bias");
	t.p.segment<3>(3) = vec3("scale");
	const json &mis = req(j, "misalignment", name, P);
	t.p[TYZ] =
	    get_num(req(mis, "yz", name, P + "misalignment."), name, P + "misalignment.yz", false);
	t.p[TZX] =
	    get_num(req(mis, "zx", name, P + "misalignment."), name, P + "misalignment.zx", false);
	t.p[TZY] =
	    get_num(req(mis, "zy", name, P + "misalignment."), name, P + "misalignment.zy", false);
	const json &po = req(j, "parameter_order", name, P);
	if (!po.is_array() || po.size() != 9)
		bad(name, P + "parameter_order must list 9 names");
	for (size_t k = 0; k < 9; ++k)
		if (!po[k].is_string() || po[k].get<std::string>() != kParamNames[k])
			bad(name, P + "parameter_order must be "
			              "bx,by,bz,sx,sy,sz,theta_yz,theta_zx,theta_zy");
	const json &cov = req(j, "covariance", name, P);
	if (!cov.is_array() || cov.size() != 9)
		bad(name, P + "covariance must be 9x9");
	for (size_t r = 0; r < 9; ++r) {
		if (!cov[r].is_array() || cov[r].size() != 9)
			bad(name, P + "covariance must be 9x9");
		for (size_t c = 0; c < 9; ++c)
			t.cov(static_cast<int>(r), static_cast<int>(c)) =
			    get_num(cov[r][c], name, P + "covariance", true);
	}
	const json &s = req(j, "sigma", name, P), &sj = req(j, "sigma_jackknife", name, P);
	if (!s.is_array() || s.size() != 9 || !sj.is_array() || sj.size() != 9)
		bad(name, P + "sigma and sigma_jackknife must have 9 entries");
	for (size_t k = 0; k < 9; ++k) {
		t.sigma[static_cast<int>(k)] = get_num(s[k], name, P + "sigma", true);
		t.sigma_jackknife[static_cast<int>(k)] =
		    get_num(sj[k], name, P + "sigma_jackknife", true);
	}
	const json &f = req(j, "fit", name, P);
	const json &poses = req(f, "poses", name, P + "fit."),
	           &it = req(f, "iterations", name, P + "fit.");
	if (!poses.is_number_integer() || !it.is_number_integer())
		bad(name, P + "fit.poses and fit.iterations must be integers");
	t.poses = poses.get<int>();
	t.iterations = it.get<int>();
	t.rms_residual =
	    get_num(req(f, "rms_residual", name, P + "fit."), name, P + "fit.rms_residual", false);
	t.gravity = get_num(req(f, "gravity", name, P + "fit."), name, P + "fit.gravity", false);
	const json &cv = req(f, "converged", name, P + "fit.");
	if (!cv.is_boolean())
		bad(name, P + "fit.converged must be true or false");
	t.converged = cv.get<bool>();
	// The model must be invertible to be applied.
	for (int k = SX; k <= SZ; ++k)
		if (!(std::fabs(t.p[k]) < 0.5))
			bad(name, P + "scale entries must be small corrections (|s| < 0.5); "
			              "diagonal of M is 1 + s");
	return t;
}

} // namespace

TriadCalibration TriadCalibration::from_fit(const FitResult &f, const char *model, const char *unit,
                                            size_t observations, double gravity_mps2)
{
	TriadCalibration t;
	t.model = model;
	t.input_unit = t.output_unit = unit;
	t.p = f.p;
	t.cov = f.cov;
	t.sigma = f.sigma;
	t.sigma_jackknife = f.sigma_jackknife;
	t.poses = static_cast<int>(observations);
	t.iterations = f.iterations;
	t.rms_residual = f.rms_residual;
	t.gravity = gravity_mps2;
	t.converged = f.converged;
	return t;
}

Calibration Calibration::from_fit(const FitSession &session, const AccelCalResult *accel,
                                  const GyroCalResult *gyro,
                                  const std::vector<double> &plate_rates_dps)
{
	const Series &first = session.series->front();
	const std::string unit = unit_name(first.accel_unit);
	Calibration c;
	c.created = iso8601_now();
	c.sensor = {{"model", "ADIS16350"}};
	if (!session.serial.empty())
		c.sensor["serial"] = session.serial;
	c.sensor["sources"] = session.sources;
	c.sensor["sample_rate_hz"] = first.rate_hz;
	if (first.accel_counts.active)
		c.sensor["accel_counts"] = {{"lsb", first.accel_counts.lsb},
		                            {"offset", first.accel_counts.offset},
		                            {"unit", unit}};
	if (accel) {
		// The temperature range of the poses the accelerometer was fitted on.
		double tmin = INFINITY, tmax = -INFINITY;
		for (size_t i = 0; i < accel->obs.size(); ++i) {
			const PoseRef &r = accel->refs[i];
			const Interval &iv = (*session.detections)[r.input].intervals[r.interval];
			if (std::isfinite(iv.temp_mean)) {
				tmin = std::min(tmin, iv.temp_mean);
				tmax = std::max(tmax, iv.temp_mean);
			}
		}
		if (std::isfinite(tmin))
			c.sensor["temperature_c"] = {{"min", tmin}, {"max", tmax}};
		c.accelerometer = TriadCalibration::from_fit(
		    accel->fit, "eq10", unit.c_str(), accel->obs.size(), session.gravity_mps2);
	}
	if (gyro) {
		c.gyroscope =
		    TriadCalibration::from_fit(gyro->fit, "eq1", unit_name(first.gyro_unit),
		                               gyro->obs.size(), session.gravity_mps2);
		c.sensor["gyro_plate_rates_dps"] = plate_rates_dps;
		c.sensor["gyro_static_poses"] = gyro->static_poses;
	}
	return c;
}

json Calibration::to_json() const
{
	json j;
	j["format"] = "mpcal-calibration";
	j["version"] = 1;
	j["created"] = created;
	j["sensor"] = sensor;
	if (accelerometer)
		j["accelerometer"] = triad_json(*accelerometer);
	if (gyroscope)
		j["gyroscope"] = triad_json(*gyroscope);
	return j;
}

Calibration Calibration::from_json(const json &j, const std::string &name)
{
	Calibration c;
	if (!j.is_object())
		bad(name, "top level must be a JSON object");
	const json &f = req(j, "format", name, "");
	if (!f.is_string() || f.get<std::string>() != "mpcal-calibration")
		bad(name, "\"format\" must be \"mpcal-calibration\"");
	const json &v = req(j, "version", name, "");
	if (!v.is_number_integer())
		bad(name, "\"version\" must be an integer");
	if (v.get<int>() != 1)
		throw InputError(name + ": calibration file version " +
		                 std::to_string(v.get<int>()) +
		                 " is not supported by this mpcal (it reads version 1)");
	const json &cr = req(j, "created", name, "");
	if (!cr.is_string())
		bad(name, "\"created\" must be an ISO-8601 string");
	c.created = cr.get<std::string>();
	c.sensor = req(j, "sensor", name, "");
	if (!c.sensor.is_object())
		bad(name, "\"sensor\" must be an object");
	if (j.contains("accelerometer"))
		c.accelerometer = triad_from(j["accelerometer"], name, "accelerometer", "eq10");
	if (j.contains("gyroscope"))
		c.gyroscope = triad_from(j["gyroscope"], name, "gyroscope", "eq1");
	if (!c.accelerometer && !c.gyroscope)
		bad(name, "neither \"accelerometer\" nor \"gyroscope\" present");
	return c;
}

void Calibration::save(const std::string &path) const
{
	replace_user_file(path, to_json().dump(2) + "\n"); // never half a file, never blocks
}

Calibration Calibration::load(const std::string &path)
{
	std::stringstream ss(read_user_file(path)); // a regular file, opened without blocking
	json j;
	try {
		j = json::parse(ss.str());
	} catch (const json::parse_error &e) {
		throw InputError(path + ": not JSON: " + e.what());
	}
	return from_json(j, path);
}

namespace
{

double median_norm(const std::vector<Eigen::Vector3d> &x)
{
	std::vector<double> n;
	const size_t step = std::max<size_t>(1, x.size() / 4096);
	for (size_t i = 0; i < x.size(); i += step)
		n.push_back(x[i].norm());
	auto m = n.begin() + static_cast<std::ptrdiff_t>(n.size() / 2);
	std::nth_element(n.begin(), m, n.end());
	return *m;
}

} // namespace

void Calibration::check_units(const Series &s) const
{
	if (accelerometer) {
		const std::string want = accelerometer->input_unit, have = unit_name(s.accel_unit);
		if (want != have)
			throw InputError(
			    s.source + ": the calibration's accelerometer input unit is " + want +
			    " but the session is declared in " + have +
			    " (--accel-unit); calibrating across units would be wrong");
		// The median norm of a calibration or check session is about 1 g whatever it
		// does; a factor of several means the declared unit is not the real one.
		const double g =
		    gravity_in_unit(accelerometer->gravity > 0 ? accelerometer->gravity
		                                               : MPCAL_STANDARD_GRAVITY_MPS2,
		                    s.accel_unit);
		const double r = median_norm(s.acc) / g;
		if (!(r > 0.5 && r < 2.0)) {
			char b[200];
			std::snprintf(
			    b, sizeof b,
			    ": the accelerometer numbers have a median norm of %.4g %s, %.3g times "
			    "gravity: they are not in %s",
			    r * g, have.c_str(), r, have.c_str());
			throw InputError(s.source + b);
		}
	}
	if (gyroscope) {
		if (!s.has_gyro())
			return; // nothing to apply it to; the accelerometer part may still apply
		const std::string want = gyroscope->input_unit, have = unit_name(s.gyro_unit);
		if (want != have)
			throw InputError(s.source + ": the calibration's gyroscope input unit is " +
			                 want + " but the session is declared in " + have +
			                 " (--gyro-unit)");
	}
}

void Calibration::apply(Series &s) const
{
	if (accelerometer)
		for (auto &a : s.acc)
			a = calibrate(accelerometer->p, a);
	if (gyroscope && s.has_gyro())
		for (auto &g : s.gyr)
			g = calibrate(gyroscope->p, g);
}

} // namespace mpcal
