#include "core/calibration.hpp"

#include "core/calibration_json.hpp"
#include "core/errors.hpp"
#include "core/units.hpp"
#include "core/user_file.hpp"

#include "mpcal/calib_grammar.h"
#include "mpcal/physics.h"

#include <Eigen/LU>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>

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

json vec_json(const Eigen::Vector3d &v)
{
	return json::array({num_or_null(v[0]), num_or_null(v[1]), num_or_null(v[2])});
}

json temperature_json(const TemperatureTerms &T)
{
	json j;
	j["model"] = T.order == 2 ? "quadratic" : "linear";
	j["sensor"] = T.sensor;
	j["reference_c"] = T.reference_c;
	j["bias_tempco"] = vec_json(T.kb);
	j["scale_tempco"] = vec_json(T.ks);
	if (T.order == 2) {
		j["bias_tempco2"] = vec_json(T.kb2);
		j["scale_tempco2"] = vec_json(T.ks2);
	}
	if (T.has_range())
		j["range_c"] = {T.range_min, T.range_max};
	j["margin_c"] = T.margin_c;
	if (!T.pose_temperatures_c.empty()) {
		json a = json::array();
		for (double x : T.pose_temperatures_c)
			a.push_back(std::round(x * 1000.0) / 1000.0);
		j["pose_temperatures_c"] = a;
	}
	json s = json::object(), sj = json::object();
	for (int k = 0; k < 2 * T.order; ++k) {
		s[TemperatureTerms::kNames[k]] = vec_json(T.sigma.col(k));
		sj[TemperatureTerms::kNames[k]] = vec_json(T.sigma_jackknife.col(k));
	}
	j["sigma"] = s;
	j["sigma_jackknife"] = sj;
	return j;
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
	j["sigma_white"] = json::array();
	for (int k = 0; k < 9; ++k)
		j["sigma_white"].push_back(num_or_null(t.sigma_white[k]));
	j["fit"] = {{"poses", t.poses},
	            {"iterations", t.iterations},
	            {"rms_residual", t.rms_residual},
	            {"gravity", t.gravity},
	            {"converged", t.converged}};
	if (!t.model.empty() && t.model != "eq1") // the accelerometer's fits estimate it
		j["fit"]["bias_stability"] = num_or_null(t.bias_stability);
	if (t.frame) {
		const GyroFrameTerms &f = *t.frame;
		j["cross_axis"] = {{"xy", f.cross[0]},
		                   {"xz", f.cross[1]},
		                   {"yz", f.cross[2]},
		                   {"sigma", json::array()},
		                   {"sigma_jackknife", json::array()},
		                   {"method", f.method}};
		for (int k = 0; k < 3; ++k) {
			j["cross_axis"]["sigma"].push_back(num_or_null(f.cross_sigma[k]));
			j["cross_axis"]["sigma_jackknife"].push_back(
			    num_or_null(f.cross_sigma_jackknife[k]));
		}
		if (f.has_g) {
			json m = json::array(), sg = json::array();
			for (int r = 0; r < 3; ++r) {
				m.push_back({f.g(r, 0), f.g(r, 1), f.g(r, 2)});
				sg.push_back({num_or_null(f.g_sigma(r, 0)),
				              num_or_null(f.g_sigma(r, 1)),
				              num_or_null(f.g_sigma(r, 2))});
			}
			j["g_sensitivity"] = {{"per_g", m}, {"sigma", sg}};
		}
	}
	if (t.temperature)
		j["temperature"] = temperature_json(*t.temperature);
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
		bad(name, path + (allow_null ? " must be a number or null" : " must be a number"));
	return j.get<double>(); // finite: the grammar refuses a number beyond a double
}

const json &req(const json &j, const char *key, const std::string &name, const std::string &path)
{
	if (!j.is_object() || !j.contains(key))
		bad(name, "missing " + path + key);
	return j.at(key);
}

Eigen::Vector3d vec3(const json &j, const char *key, const std::string &name, const std::string &P)
{
	const json &a = req(j, key, name, P);
	if (!a.is_array() || a.size() != 3)
		bad(name, P + key + " must be an array of 3 numbers");
	return Eigen::Vector3d(get_num(a[0], name, P + key, false),
	                       get_num(a[1], name, P + key, false),
	                       get_num(a[2], name, P + key, false));
}

// n numbers or nulls (a 9-vector of the uncertainties, or a covariance row)
void numbers_or_null(const json &a, size_t n, const std::string &name, const std::string &what,
                     const std::function<void(size_t, double)> &put)
{
	if (!a.is_array() || a.size() != n)
		bad(name, what);
	for (size_t k = 0; k < n; ++k) {
		if (!a[k].is_number() && !a[k].is_null())
			bad(name, what);
		put(k, get_num(a[k], name, what, true));
	}
}

// fit.poses and fit.iterations: whole numbers >= 0 (39.0 is one), kept as an int
int whole_count(const json &j, const std::string &name, const std::string &path)
{
	const double v = get_num(j, name, path, false);
	if (!(v == std::floor(v) && v >= 0))
		bad(name, path + " must be a whole number >= 0");
	return v >= static_cast<double>(INT_MAX) ? INT_MAX : static_cast<int>(v);
}

void check_range(int rc, const char *msg, const std::string &name)
{
	if (rc)
		bad(name, msg);
}

TemperatureTerms temperature_from(const json &tc, const std::string &name, const std::string &P,
                                  bool gyro, int unit, const std::string &which)
{
	const std::string T = P + "temperature.";
	if (!tc.is_object())
		bad(name, P + "temperature must be an object");
	TemperatureTerms R;
	R.reference_c = get_num(req(tc, "reference_c", name, T), name, T + "reference_c", false);
	R.kb = vec3(tc, "bias_tempco", name, T);
	R.ks = vec3(tc, "scale_tempco", name, T);
	char msg[200];
	check_range(mpcal_calib_check_temperature(gyro, unit, R.reference_c, R.kb.data(),
	                                          R.ks.data(), which.c_str(), msg, sizeof msg),
	            msg, name);
	R.sensor = "axis"; // a file that does not say: each axis its own sensor
	if (tc.contains("sensor")) {
		const json &s = tc["sensor"];
		if (!s.is_string() ||
		    (s.get<std::string>() != "mean" && s.get<std::string>() != "axis"))
			bad(name, T + "sensor must be \"mean\" or \"axis\"");
		R.sensor = s.get<std::string>();
	}
	if (tc.contains("model")) {
		const json &m = tc["model"];
		if (!m.is_string() ||
		    (m.get<std::string>() != "linear" && m.get<std::string>() != "quadratic"))
			bad(name, T + "model must be \"linear\" or \"quadratic\"");
		R.order = m.get<std::string>() == "quadratic" ? 2 : 1;
	}
	if (R.order == 2) {
		R.kb2 = vec3(tc, "bias_tempco2", name, T);
		R.ks2 = vec3(tc, "scale_tempco2", name, T);
	}
	double range[2] = {0, 0};
	if (tc.contains("range_c")) {
		const json &r = tc["range_c"];
		if (!r.is_array() || r.size() != 2 || !r[0].is_number() || !r[1].is_number())
			bad(name, T + "range_c: [min, max] (2 numbers) required");
		range[0] = R.range_min = get_num(r[0], name, T + "range_c", false);
		range[1] = R.range_max = get_num(r[1], name, T + "range_c", false);
	}
	if (tc.contains("margin_c"))
		R.margin_c = get_num(tc["margin_c"], name, T + "margin_c", false);
	check_range(mpcal_calib_check_temperature2(gyro, unit,
	                                           R.order == 2 ? R.kb2.data() : nullptr,
	                                           R.ks2.data(), R.has_range() ? range : nullptr,
	                                           R.margin_c, which.c_str(), msg, sizeof msg),
	            msg, name);
	if (tc.contains("pose_temperatures_c") && tc["pose_temperatures_c"].is_array())
		for (const json &x : tc["pose_temperatures_c"])
			if (x.is_number())
				R.pose_temperatures_c.push_back(x.get<double>());
	for (const char *key : {"sigma", "sigma_jackknife"}) {
		if (!tc.contains(key) || !tc[key].is_object())
			continue;
		auto &dst = std::string(key) == "sigma" ? R.sigma : R.sigma_jackknife;
		for (int k = 0; k < 4; ++k)
			if (tc[key].contains(TemperatureTerms::kNames[k]))
				numbers_or_null(
				    tc[key][TemperatureTerms::kNames[k]], 3, name,
				    T + key + "." + TemperatureTerms::kNames[k] +
				        " must be 3 numbers (or null)",
				    [&](size_t i, double v) { dst(static_cast<int>(i), k) = v; });
	}
	return R;
}

// The gyroscope's optional version-2 blocks: cross_axis and g_sensitivity.
void frame_from(const json &j, const std::string &name, const std::string &P, TriadCalibration &t)
{
	if (!j.contains("cross_axis") && !j.contains("g_sensitivity"))
		return;
	GyroFrameTerms f;
	if (j.contains("cross_axis")) {
		const json &c = j["cross_axis"];
		const std::string C = P + "cross_axis.";
		if (!c.is_object())
			bad(name, P + "cross_axis must be an object {xy, xz, yz}");
		f.cross[0] = get_num(req(c, "xy", name, C), name, C + "xy", false);
		f.cross[1] = get_num(req(c, "xz", name, C), name, C + "xz", false);
		f.cross[2] = get_num(req(c, "yz", name, C), name, C + "yz", false);
		for (int k = 0; k < 3; ++k)
			if (!(std::fabs(f.cross[k]) <= MPCAL_CALIB_MAX_ABS_ANGLE))
				bad(name, C + "xy, xz, yz must be within the angle limit of the "
				              "misalignment");
		if (c.contains("sigma"))
			numbers_or_null(
			    c["sigma"], 3, name, C + "sigma must be 3 numbers (or null)",
			    [&](size_t k, double v) { f.cross_sigma[static_cast<int>(k)] = v; });
		if (c.contains("sigma_jackknife"))
			numbers_or_null(c["sigma_jackknife"], 3, name,
			                C + "sigma_jackknife must be 3 numbers (or null)",
			                [&](size_t k, double v) {
				                f.cross_sigma_jackknife[static_cast<int>(k)] = v;
			                });
		if (c.contains("method") && c["method"].is_string())
			f.method = c["method"].get<std::string>();
	}
	if (j.contains("g_sensitivity")) {
		const json &g = j["g_sensitivity"];
		const std::string G = P + "g_sensitivity.";
		const std::string what = G + "per_g must be 3 rows of 3 numbers";
		if (!g.is_object() || !g.contains("per_g") || !g["per_g"].is_array() ||
		    g["per_g"].size() != 3)
			bad(name, what);
		for (size_t r = 0; r < 3; ++r) {
			const json &row = g["per_g"][r];
			if (!row.is_array() || row.size() != 3)
				bad(name, what);
			for (size_t c = 0; c < 3; ++c) {
				const double v = get_num(row[c], name, what, false);
				if (!(std::fabs(v) <=
				      MPCAL_CALIB_MAX_ABS_G_SENS_DPS_PER_G *
				          (t.input_unit == "rad/s" ? MPCAL_DEG2RAD : 1.0)))
					bad(name, G + "per_g: an entry beyond the plausible "
					              "g-sensitivity");
				f.g(static_cast<int>(r), static_cast<int>(c)) = v;
			}
		}
		f.has_g = true;
	}
	// adisd keeps K^-1 in Q30: the same limits here
	const Eigen::Matrix3d K = f.k_matrix(t.p);
	if (!(std::fabs(K.determinant()) > 0.05) || !(K.inverse().cwiseAbs().maxCoeff() < 2.0))
		bad(name, P + "K with cross_axis is near singular (|det K| <= 0.05 or an entry of "
		              "K^-1 beyond 2)");
	t.frame = f;
}

TriadCalibration triad_from(const json &j, const std::string &name, const std::string &which,
                            bool gyro)
{
	TriadCalibration t;
	const std::string P = which + ".";
	if (!j.is_object())
		bad(name, which + " must be an object");
	const json &m = req(j, "model", name, P);
	// the gyroscope's eq. 1 has the eq. 10 form: adisd takes either name for it;
	// "bias-scale" is eq. 10 with the angles zero
	const std::string model = m.is_string() ? m.get<std::string>() : "";
	if (!(model == "eq10" || model == "bias-scale" || (gyro && model == "eq1")))
		bad(name, P + (gyro ? "model must be \"eq1\", \"eq10\" or \"bias-scale\""
		                    : "model must be \"eq10\" or \"bias-scale\""));
	t.model = model;
	const json &iu = req(j, "input_unit", name, P), &ou = req(j, "output_unit", name, P);
	int unit = -1;
	for (int k = 0; mpcal_calib_unit_name(gyro, k); ++k)
		if (iu.is_string() && iu.get<std::string>() == mpcal_calib_unit_name(gyro, k))
			unit = k;
	if (unit < 0)
		bad(name, P + "input_unit must be \"" + mpcal_calib_unit_name(gyro, 0) +
		              "\" or \"" + mpcal_calib_unit_name(gyro, 1) + "\"");
	t.input_unit = mpcal_calib_unit_name(gyro, unit);
	if (!ou.is_string() || ou.get<std::string>() != t.input_unit)
		bad(name, P + "output_unit must be input_unit (\"" + t.input_unit + "\")");
	t.output_unit = t.input_unit;
	t.p.head<3>() = vec3(j, "bias", name, P);
	t.p.segment<3>(3) = vec3(j, "scale", name, P);
	const json &mis = req(j, "misalignment", name, P);
	const std::string M = P + "misalignment.";
	t.p[TYZ] = get_num(req(mis, "yz", name, M), name, M + "yz", false);
	t.p[TZX] = get_num(req(mis, "zx", name, M), name, M + "zx", false);
	t.p[TZY] = get_num(req(mis, "zy", name, M), name, M + "zy", false);
	if (model == "bias-scale" && (t.p[TYZ] != 0 || t.p[TZX] != 0 || t.p[TZY] != 0))
		bad(name, M + "yz, zx, zy must be 0 for the bias-scale model");
	const json &po = req(j, "parameter_order", name, P);
	bool order_ok = po.is_array() && po.size() == 9;
	for (size_t k = 0; order_ok && k < 9; ++k)
		order_ok = po[k].is_string() && po[k].get<std::string>() == kParamNames[k];
	if (!order_ok)
		bad(name,
		    P + "parameter_order must be bx,by,bz,sx,sy,sz,theta_yz,theta_zx,theta_zy");
	const json &cov = req(j, "covariance", name, P);
	const std::string cov_what = P + "covariance must be 9 rows of 9 numbers (or null)";
	if (!cov.is_array() || cov.size() != 9)
		bad(name, cov_what);
	for (size_t r = 0; r < 9; ++r)
		numbers_or_null(cov[r], 9, name, cov_what, [&](size_t c, double v) {
			t.cov(static_cast<int>(r), static_cast<int>(c)) = v;
		});
	const std::string sig_what =
	    P + "sigma and sigma_jackknife must be 9 numbers (or null) each";
	numbers_or_null(req(j, "sigma", name, P), 9, name, sig_what,
	                [&](size_t k, double v) { t.sigma[static_cast<int>(k)] = v; });
	numbers_or_null(req(j, "sigma_jackknife", name, P), 9, name, sig_what,
	                [&](size_t k, double v) { t.sigma_jackknife[static_cast<int>(k)] = v; });
	if (j.contains("sigma_white"))
		numbers_or_null(
		    j.at("sigma_white"), 9, name, P + "sigma_white must be 9 numbers (or null)",
		    [&](size_t k, double v) { t.sigma_white[static_cast<int>(k)] = v; });
	const json &f = req(j, "fit", name, P);
	const std::string F = P + "fit.";
	if (!f.is_object())
		bad(name, P + "fit must be an object");
	t.poses = whole_count(req(f, "poses", name, F), name, F + "poses");
	t.iterations = whole_count(req(f, "iterations", name, F), name, F + "iterations");
	t.rms_residual = get_num(req(f, "rms_residual", name, F), name, F + "rms_residual", false);
	t.gravity = get_num(req(f, "gravity", name, F), name, F + "gravity", false);
	const json &cv = req(f, "converged", name, F);
	if (!cv.is_boolean() || !cv.get<bool>())
		bad(name, F + "converged is not true: refusing an unconverged fit");
	t.converged = true;
	if (f.contains("bias_stability") && f["bias_stability"].is_number() &&
	    f["bias_stability"].get<double>() >= 0)
		t.bias_stability = f["bias_stability"].get<double>();
	if (gyro)
		frame_from(j, name, P, t);
	char msg[200];
	const double b[3] = {t.p[BX], t.p[BY], t.p[BZ]}, sc[3] = {t.p[SX], t.p[SY], t.p[SZ]},
	             th[3] = {t.p[TYZ], t.p[TZX], t.p[TZY]};
	check_range(mpcal_calib_check_triad(gyro, unit, b, sc, th, which.c_str(), msg, sizeof msg),
	            msg, name);
	// the temperature terms as adisd reads and checks them
	if (j.contains("temperature"))
		t.temperature = temperature_from(j["temperature"], name, P, gyro, unit, which);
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
	t.sigma_white = f.sigma_white;
	t.poses = static_cast<int>(observations);
	t.iterations = f.iterations;
	t.rms_residual = f.rms_residual;
	t.gravity = gravity_mps2;
	t.converged = f.converged;
	return t;
}

TriadCalibration TriadCalibration::in_unit(bool gyro, const std::string &unit) const
{
	int from = -1, to = -1;
	for (int k = 0; mpcal_calib_unit_name(gyro, k); ++k) {
		if (input_unit == mpcal_calib_unit_name(gyro, k))
			from = k;
		if (unit == mpcal_calib_unit_name(gyro, k))
			to = k;
	}
	if (to < 0)
		throw UsageError(
		    "'" + unit + "' is not a unit of the " +
		    (gyro ? "gyroscope (deg/s or rad/s)" : "accelerometer (g or m/s2)"));
	if (from < 0)
		throw InputError("calibration: " + input_unit + " is not a unit of the " +
		                 (gyro ? "gyroscope" : "accelerometer"));
	if (from == to)
		return *this;
	const double f =
	    mpcal_calib_unit_to_base(gyro, from) * mpcal_calib_unit_from_base(gyro, to);
	TriadCalibration t = *this;
	t.input_unit = t.output_unit = mpcal_calib_unit_name(gyro, to);
	Vec9 k = Vec9::Ones();
	k.head<3>().setConstant(f);
	t.p = p.cwiseProduct(k);
	t.cov = k.asDiagonal() * cov * k.asDiagonal();
	t.sigma = sigma.cwiseProduct(k);
	t.sigma_jackknife = sigma_jackknife.cwiseProduct(k);
	t.rms_residual = rms_residual * f;
	t.bias_stability = bias_stability * f;
	if (t.frame)
		t.frame->g *= f, t.frame->g_sigma *= f; // per g: the gyro unit only
	if (t.temperature) {
		TemperatureTerms &T = *t.temperature;
		T.kb *= f, T.kb2 *= f;
		for (int col : {0, 2})
			T.sigma.col(col) *= f, T.sigma_jackknife.col(col) *= f;
	}
	return t;
}

Eigen::Matrix3d GyroFrameTerms::k_matrix(const Vec9 &p) const
{
	Eigen::Matrix3d K = model_matrix(p);
	K(0, 1) += cross[0];
	K(0, 2) += cross[1];
	K(1, 2) += cross[2];
	return K;
}

void Calibration::set_gyro_motions(const MotionCalResult &m, const char *gyro_unit,
                                   double gravity_mps2, double accel_g)
{
	TriadCalibration t;
	t.model = "eq1";
	t.input_unit = t.output_unit = gyro_unit;
	t.p = m.eq1();
	t.cov = m.eq1_cov();
	t.sigma = m.sigma.head<9>();
	t.sigma_jackknife = m.sigma_jackknife.head<9>();
	t.sigma_white = m.sigma_white.head<9>();
	t.poses = static_cast<int>(m.used.size());
	t.iterations = m.iterations;
	t.rms_residual = m.rms_rad;
	t.gravity = gravity_mps2;
	t.converged = m.converged;
	GyroFrameTerms f;
	f.method = gyro_method_name(m.method);
	f.cross = m.upper();
	f.cross_sigma = m.upper_sigma();
	f.cross_sigma_jackknife = m.upper_sigma_jackknife();
	if (m.g_fitted) {
		f.has_g = true;
		f.g = m.g_matrix() * accel_g;
		for (int k = 0; k < 9; ++k)
			f.g_sigma(k / 3, k % 3) = m.sigma[kMotionParams + k] * accel_g;
	}
	t.frame = f;
	gyroscope = t;
	sensor["gyro_method"] = f.method;
	sensor["gyro_static_poses"] = m.rests;
}

const char *const TemperatureTerms::kNames[4] = {"bias_tempco", "scale_tempco", "bias_tempco2",
                                                 "scale_tempco2"};

Vec9 TemperatureTerms::at(const Vec9 &p, double T) const
{
	const double d = T - reference_c;
	Vec9 q = p;
	q.head<3>() += kb * d + kb2 * d * d;
	q.segment<3>(3) += ks * d + ks2 * d * d;
	return q;
}

void set_temperature_model(TriadCalibration &t, const TempFitResult &r)
{
	t.p = r.constant();
	t.cov = r.cov.topLeftCorner<9, 9>();
	t.sigma = r.sigma.head<9>();
	t.sigma_jackknife = r.sigma_jackknife.head<9>();
	t.sigma_white = Vec9::Constant(NAN); // the temperature fit's sigma is its own
	t.iterations = r.iterations;
	t.rms_residual = r.rms_residual;
	t.converged = r.converged;
	TemperatureTerms T;
	T.order = r.order;
	T.sensor = "mean";
	T.reference_c = r.reference_c;
	for (int k = 1; k <= r.order; ++k)
		for (int which = 0; which < 2; ++which) {
			const int col = 2 * (k - 1) + which;
			const Eigen::Vector3d c = r.coefficient(which, k);
			(which ? (k == 1 ? T.ks : T.ks2) : (k == 1 ? T.kb : T.kb2)) = c;
			T.sigma.col(col) = r.coefficient_sigma(which, k, false);
			T.sigma_jackknife.col(col) = r.coefficient_sigma(which, k, true);
		}
	T.range_min = r.tmin;
	T.range_max = r.tmax;
	T.pose_temperatures_c = r.pose_temps;
	t.temperature = T;
}

void set_temperature_model(TriadCalibration &t, const GyroTempResult &g)
{
	TemperatureTerms T;
	T.order = g.order;
	T.sensor = "mean";
	T.reference_c = g.reference_c;
	T.kb = g.kb.col(0);
	T.sigma.col(0) = g.kb_sigma.col(0);
	T.sigma_jackknife.col(0) = g.kb_sigma_jackknife.col(0);
	if (g.order == 2) {
		T.kb2 = g.kb.col(1);
		T.sigma.col(2) = g.kb_sigma.col(1);
		T.sigma_jackknife.col(2) = g.kb_sigma_jackknife.col(1);
	}
	T.range_min = g.tmin;
	T.range_max = g.tmax;
	t.temperature = T;
}

void set_scale_temperature_terms(TriadCalibration &t, const MotionCalResult &m)
{
	if (!t.temperature || m.scale_tempco_order <= 0)
		return;
	TemperatureTerms &T = *t.temperature;
	// the rests' reference, which the motion fit was given
	T.ks = m.ks.col(0);
	T.sigma.col(1) = m.ks_sigma.col(0);
	T.sigma_jackknife.col(1) = m.ks_sigma_jackknife.col(0);
	if (m.scale_tempco_order == 2 && T.order == 2) {
		T.ks2 = m.ks.col(1);
		T.sigma.col(3) = m.ks_sigma.col(1);
		T.sigma_jackknife.col(3) = m.ks_sigma_jackknife.col(1);
	}
}

int Calibration::version() const
{
	// the temperature block's members beyond reference_c and the two tempcos
	const bool t2 =
	    (accelerometer && accelerometer->temperature) || (gyroscope && gyroscope->temperature);
	return (gyroscope && gyroscope->frame) || t2 ? 2 : 1;
}

Calibration Calibration::in_units(AccelUnit accel, GyroUnit gyro) const
{
	Calibration c = *this;
	if (c.accelerometer)
		c.accelerometer = c.accelerometer->in_unit(false, unit_name(accel));
	if (c.gyroscope)
		c.gyroscope = c.gyroscope->in_unit(true, unit_name(gyro));
	return c;
}

Calibration Calibration::from_fit(const FitSession &session, const AccelCalResult *accel,
                                  const GyroCalResult *gyro,
                                  const std::vector<double> &plate_rates_dps)
{
	const Series &first = session.series->front();
	const std::string unit = unit_name(first.accel_unit);
	Calibration c;
	c.created = iso8601_now();
	// adisd's streams come from an ADIS16350; a text file says nothing of its sensor
	const bool adisd_stream = first.format == "candump" || first.format == "recording";
	c.sensor = {{"model", !session.sensor_model.empty()
	                          ? session.sensor_model
	                          : std::string(adisd_stream ? "ADIS16350" : "unknown")}};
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
		c.accelerometer =
		    TriadCalibration::from_fit(accel->fit, model_name(accel->model), unit.c_str(),
		                               accel->obs.size(), session.gravity_mps2);
		c.accelerometer->bias_stability = accel->bias_stability;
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
	j["version"] = version();
	j["created"] = created;
	j["sensor"] = sensor;
	if (accelerometer)
		j["accelerometer"] = triad_json(*accelerometer);
	if (gyroscope)
		j["gyroscope"] = triad_json(*gyroscope);
	if (!noise.is_null())
		j["noise"] = noise;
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
	if (!v.is_number())
		bad(name, "\"version\" must be the number 1 or 2");
	// 1.0 is 1: the grammar compares numbers as numbers
	if (v.get<double>() != 1.0 && v.get<double>() != 2.0) {
		char b[40];
		std::snprintf(b, sizeof b, "%.17g", v.get<double>());
		throw InputError(name + ": calibration file version " + b +
		                 " is not supported by this mpcal (it reads versions 1 and 2)");
	}
	if (!j.contains("accelerometer") && !j.contains("gyroscope"))
		bad(name, "neither \"accelerometer\" nor \"gyroscope\" present");
	const json &cr = req(j, "created", name, "");
	if (!cr.is_string())
		bad(name, "\"created\" must be an ISO-8601 string");
	c.created = cr.get<std::string>();
	c.sensor = req(j, "sensor", name, "");
	if (!c.sensor.is_object())
		bad(name, "\"sensor\" must be an object");
	if (j.contains("accelerometer"))
		c.accelerometer = triad_from(j["accelerometer"], name, "accelerometer", false);
	if (j.contains("gyroscope"))
		c.gyroscope = triad_from(j["gyroscope"], name, "gyroscope", true);
	if (j.contains("noise")) {
		const json &n = j["noise"];
		if (!n.is_object())
			bad(name, "\"noise\" must be an object");
		for (int i = 0; mpcal_calib_noise_key(i); ++i) {
			const char *k = mpcal_calib_noise_key(i);
			if (n.contains(k) && !n[k].is_null() &&
			    !(n[k].is_number() && n[k].get<double>() >= 0))
				bad(name, std::string("noise.") + k +
				              ": a non-negative number or null is required");
		}
		c.noise = n;
	}
	return c;
}

Calibration Calibration::parse(std::string_view text, const std::string &name)
{
	try {
		return from_json(parse_calibration_json(text, name), name);
	} catch (const Error &) {
		throw;
	} catch (const std::bad_alloc &) {
		throw;
	} catch (const std::exception &e) {
		// a json type or range error the checks above did not foresee: still the file's
		throw InputError(name + ": not a valid mpcal calibration file: " + e.what());
	}
}

void Calibration::save(const std::string &path) const
{
	replace_user_file(path, to_json().dump(2) + "\n"); // never half a file, never blocks
}

Calibration Calibration::load(const std::string &path)
{
	// a regular file, opened without blocking; at most the grammar's limit is read
	// (a file must be shorter: parse refuses one that fills it)
	std::string text = read_user_file(path, static_cast<size_t>(MPCAL_CALIB_MAX_FILE_BYTES));
	if (text.empty())
		bad(path, "the file is empty");
	return parse(text, path);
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

namespace
{

// The session's temperature per sample, refused where a triad's model does not apply.
void check_triad_temperature(const TriadCalibration &t, const char *which, const Series &s)
{
	if (!t.temperature)
		return;
	const TemperatureTerms &T = *t.temperature;
	if (!s.has_temp() || s.temp.size() != s.size())
		throw InputError(
		    s.source + ": the calibration's " + which +
		    " has a temperature model, but the session records no temperature");
	if (!T.has_range())
		return;
	const double lo = T.range_min - T.margin_c, hi = T.range_max + T.margin_c;
	for (size_t k = 0; k < s.temp.size(); ++k) {
		const double x = s.temp[k];
		if (std::isfinite(x) && x >= lo && x <= hi)
			continue;
		char b[400];
		std::snprintf(
		    b, sizeof b,
		    ": at t = %.3f s the temperature is %.2f C, outside the %s "
		    "calibration's range %.2f to %.2f C by more than its margin of %.1f C: "
		    "the temperature model is not extrapolated (calibrate over a range "
		    "that covers this session)",
		    s.t.empty() ? 0.0 : s.t[k], x, which, T.range_min, T.range_max, T.margin_c);
		throw InputError(s.source + b);
	}
}

// The parameters at a sample's temperature (the constant ones without a model).
Vec9 params_at(const TriadCalibration &t, const Series &s, size_t k)
{
	return t.temperature ? t.temperature->at(t.p, s.temp[k]) : t.p;
}

} // namespace

void Calibration::check_temperature_range(const Series &s) const
{
	if (accelerometer)
		check_triad_temperature(*accelerometer, "accelerometer", s);
	if (gyroscope && s.has_gyro())
		check_triad_temperature(*gyroscope, "gyroscope", s);
}

void Calibration::apply(Series &s) const
{
	check_temperature_range(s);
	if (accelerometer)
		for (size_t k = 0; k < s.acc.size(); ++k)
			s.acc[k] = calibrate(params_at(*accelerometer, s, k), s.acc[k]);
	if (gyroscope && s.has_gyro() && gyroscope->frame) {
		// the full K and G: w = K^-1 (l - b - G f), f the (calibrated) specific force
		const GyroFrameTerms &f = *gyroscope->frame;
		const Eigen::Matrix3d Ki = f.k_matrix(gyroscope->p).inverse();
		const double to_g =
		    s.accel_unit == AccelUnit::G ? 1.0 : 1.0 / MPCAL_STANDARD_GRAVITY_MPS2;
		for (size_t k = 0; k < s.gyr.size(); ++k) {
			const Vec9 q = params_at(*gyroscope, s, k);
			const Eigen::Matrix3d Kt =
			    gyroscope->temperature ? Eigen::Matrix3d(f.k_matrix(q).inverse()) : Ki;
			s.gyr[k] = Kt * (s.gyr[k] - q.head<3>() -
			                 (f.has_g ? Eigen::Vector3d(f.g * s.acc[k] * to_g)
			                          : Eigen::Vector3d::Zero()));
		}
	} else if (gyroscope && s.has_gyro())
		for (size_t k = 0; k < s.gyr.size(); ++k)
			s.gyr[k] = calibrate(params_at(*gyroscope, s, k), s.gyr[k]);
}

} // namespace mpcal
