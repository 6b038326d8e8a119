// mpcal fit: read the inputs, detect their static poses, fit the accelerometer
// (eq. 10-11) and the gyroscope (eq. 12), print the Table 1 report and save the
// calibration. The numerics are in core/calibrate and core/fit, the file in
// core/calibration; this is the order of the steps and what the user sees.
#include "app/commands.hpp"

#include "core/calibrate.hpp"
#include "core/calibration.hpp"
#include "core/drift_budget.hpp"
#include "core/errors.hpp"
#include "core/gyro_motion.hpp"
#include "core/html_report.hpp"
#include "core/noise_fit.hpp"
#include "core/noise_source.hpp"
#include "core/quote.hpp"
#include "core/report.hpp"
#include "core/temperature.hpp"
#include "core/temperature_fold.hpp"
#include "core/user_file.hpp"
#include "kf_series.hpp"

extern "C" {
#include "mpcal/kf_defaults.h"
#include "mpcal/physics.h"
}

#include "mpcal/physics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

namespace mpcal
{

namespace
{

struct FitArgs {
	std::vector<std::string> inputs;
	InputArgs ia;
	DetectArgs da;
	std::string output, history, method = "eq10", loss = "l2", exclude, serial, gyro_history;
	std::string model = "eq10", outliers = "name", accel_unit_out, gyro_unit_out, sensor_model;
	std::string report;       // the HTML report to write (--report, or mpcal report -o)
	bool report_only = false; // mpcal report: no calibration file
	std::string command = "fit";
	std::string noise_model;
	double loss_scale = 0, max_sigma = 5e-3, outlier_sigma = 4.0;
	int max_iter = 50;
	size_t min_poses = 12;
	bool gauss_newton = false, no_jackknife = false, compare = false, gyro = false,
	     gyro_only = false, quiet = false, keep_warming = false;
	std::vector<double> plate_rates;
	std::string gyro_method, g_sensitivity = "auto";
	double turn_angle = 0;
	std::string turns_file; // --turns: the turns given by time
	std::string temperature_model = "auto";
	double max_tempco_sigma = 2e-4, max_gyro_tempco_sigma = 0.005;
	double max_gyro_scale_tempco_sigma = 1e-4;
};

// The temperature models of a fit: the accelerometer's joint fit and the gyro bias's
// from the rests (order 0: none).
struct TempModels {
	int order = 0;
	std::string why; // how the model was chosen
	std::optional<TempFitResult> accel;
	std::optional<GyroTempResult> gyro;
};

// The pose temperatures' standard deviation: --temperature-model auto fits the linear
// model when it is at least kTempAutoMinSpreadC.
constexpr double kTempAutoMinSpreadC = 2.0;

double temperature_spread(const std::vector<Observation> &obs, size_t &with_temp)
{
	double s = 0, s2 = 0;
	with_temp = 0;
	for (const Observation &o : obs)
		if (std::isfinite(o.temp)) {
			s += o.temp;
			s2 += o.temp * o.temp;
			++with_temp;
		}
	if (with_temp < 2)
		return 0;
	const double n = static_cast<double>(with_temp), m = s / n;
	return std::sqrt(std::max(0.0, s2 / n - m * m));
}

void print_temperature_fit(std::ostream &o, const TempFitResult &t, const std::string &unit)
{
	char b[400];
	std::snprintf(b, sizeof b,
	              "\nTemperature model (%s in the mean of the three gyro temperature sensors, "
	              "reference %.2f C; poses %.2f to %.2f C): chi2 %.1f for %d degrees of "
	              "freedom, %d iterations\n",
	              t.order == 2 ? "quadratic" : "linear", t.reference_c, t.tmin, t.tmax, t.chi2,
	              t.dof, t.iterations);
	o << b;
	static const char *const ax = "xyz";
	for (int k = 1; k <= t.order; ++k)
		for (int which = 0; which < 2; ++which) {
			const Eigen::Vector3d c = t.coefficient(which, k),
			                      s = t.coefficient_sigma(which, k, false),
			                      sj = t.coefficient_sigma(which, k, true);
			for (int i = 0; i < 3; ++i) {
				std::snprintf(
				    b, sizeof b,
				    "  %s_tempco%s %c: %+.4e %s/C%s  sigma %.2e  jackknife %.2e\n",
				    which ? "scale" : "bias", k == 2 ? "2" : "", ax[i], c[i],
				    which ? "1" : unit.c_str(), k == 2 ? "^2" : "", s[i], sj[i]);
				o << b;
			}
		}
}

// The gyro bias's temperature model taken out of the series' gyro samples too (the
// steps after the gyro fit read them).
void compensate_gyro_temperature(Loaded &L, const GyroTempResult &g)
{
	for (Series &s : L.series) {
		const bool temps = s.has_temp() && s.temp.size() == s.gyr.size();
		for (size_t k = 0; temps && k < s.gyr.size(); ++k)
			if (std::isfinite(s.temp[k]))
				s.gyr[k] -= g.at(s.temp[k]) - g.bias;
	}
	compensate_gyro_temperature(L.dets, g);
}

std::vector<size_t> parse_index_list(const std::string &s)
{
	std::vector<size_t> v;
	std::stringstream ss(s);
	std::string tok;
	while (std::getline(ss, tok, ',')) {
		if (tok.empty())
			continue;
		try {
			size_t pos = 0;
			const long x = std::stol(tok, &pos);
			if (pos != tok.size() || x < 1)
				throw std::invalid_argument(tok);
			v.push_back(static_cast<size_t>(x));
		} catch (const std::exception &) {
			throw UsageError("--exclude-pose expects pose numbers like 3,17 (got '" +
			                 quote(tok) + "')");
		}
	}
	return v;
}

AccelCalOptions accel_options(const FitArgs &a, double target)
{
	AccelCalOptions ao;
	ao.model = parse_accel_model(a.model);
	if (a.outliers == "drop")
		ao.drop_outliers = true;
	else if (a.outliers != "name")
		throw UsageError("--outliers must be name or drop");
	ao.min_poses = a.min_poses;
	ao.exclude = parse_index_list(a.exclude);
	ao.fit.levenberg = !a.gauss_newton;
	ao.fit.jackknife = !a.no_jackknife;
	ao.fit.max_iterations = a.max_iter;
	ao.fit.max_sigma = a.max_sigma;
	ao.fit.outlier_sigma = a.outlier_sigma;
	ao.fit.loss_scale = a.loss_scale;
	ao.fit.g_scale = target;
	if (a.loss == "l2")
		ao.fit.loss = Loss::L2;
	else if (a.loss == "huber")
		ao.fit.loss = Loss::Huber;
	else if (a.loss == "cauchy")
		ao.fit.loss = Loss::Cauchy;
	else
		throw UsageError("--loss must be l2, huber or cauchy");
	return ao;
}

void print_inputs(std::ostream &o, const Loaded &L)
{
	for (size_t i = 0; i < L.series.size(); ++i)
		o << L.series[i].source << ": " << L.dets[i].kept_static() << " static poses"
		  << (L.series[i].has_gyro()
		          ? ", " + std::to_string(L.dets[i].kept_rotation()) + " rotation segments"
		          : "")
		  << " (" << L.series[i].size() << " samples at " << time_summary(L.series[i])
		  << lost_summary(L.series[i]) << ")\n";
}

AccelCalResult fit_accelerometer(const FitArgs &a, const Loaded &L, const AccelCalOptions &ao,
                                 const std::string &unit)
{
	try {
		return calibrate_accelerometer(L.dets, L.target, unit.c_str(), ao);
	} catch (const FitError &e) {
		if (!a.gyro)
			throw;
		// a plate session alone rarely has the poses the accelerometer needs
		throw FitError(std::string(e.what()) +
		               "; to calibrate only the gyro from a rotation-plate session, use "
		               "--gyro-only");
	}
}

// The poses or plate segments --outliers drop removed, each with its residual.
void print_removed_outliers(std::ostream &o,
                            const std::vector<std::pair<std::string, double>> &dropped)
{
	for (const auto &[label, z] : dropped) {
		char b[64];
		std::snprintf(b, sizeof b, "%.1f", z);
		o << "  removed outlier: " << label << " (" << b
		  << " sigma, studentised; --outliers drop), the fit repeated without it\n";
	}
}

// What the table does not say: poses removed, how the jackknife ran, what an error
// in the gravity given does to the parameters.
void print_accel_notes(std::ostream &o, const AccelCalResult &acc, const Loaded &L,
                       const std::string &unit)
{
	print_removed_outliers(o, acc.dropped);
	if (!acc.jackknife_note.empty())
		o << "  jackknife: " << acc.jackknife_note << "\n";
	if (std::isfinite(acc.gravity_sensitivity[SX])) {
		char b[240];
		std::snprintf(b, sizeof b,
		              "  gravity: 0.01 m/s2 more in the gravity given moves sx, sy, sz by "
		              "%+.3e, %+.3e, %+.3e (%.1f, %.1f, %.1f sigma) and the biases by at "
		              "most %.2e %s\n",
		              acc.gravity_sensitivity[SX], acc.gravity_sensitivity[SY],
		              acc.gravity_sensitivity[SZ],
		              std::fabs(acc.gravity_sensitivity[SX]) / acc.fit.sigma[SX],
		              std::fabs(acc.gravity_sensitivity[SY]) / acc.fit.sigma[SY],
		              std::fabs(acc.gravity_sensitivity[SZ]) / acc.fit.sigma[SZ],
		              acc.gravity_sensitivity.head<3>().cwiseAbs().maxCoeff(),
		              unit.c_str());
		o << b;
	}
	if (L.gravity.assumed)
		o << "  warning: the gravity was guessed (standard gravity: no --gravity or "
		     "--latitude); local gravity differs from it by up to 0.03 m/s2, which moves "
		     "the scale factors by three times the figures above\n";
}

// Where the bias wander in sigma came from, for the report.
std::string wander_origin(const TriadWander &chosen, const TriadNoise &used,
                          const std::string &unit)
{
	return (chosen.wander ? chosen.origin : std::string("estimated from the pose residuals")) +
	       ": " + describe_wander(used, unit);
}

// One observation alone determining a direction is said on stderr too: the exit
// status stays 0 (the file is written), but not silently.
void warn_dominant(const FitResult &r, const char *what)
{
	for (const auto &d : r.dominant) {
		std::cerr << "mpcal: warning: " << what << ": " << d.label << " alone determines "
		          << kParamNames[static_cast<size_t>(d.parameter)];
		const double ratio = r.sigma_jackknife[d.parameter] / r.sigma[d.parameter];
		if (std::isfinite(ratio))
			std::cerr << " (its jackknife sigma is " << ratio
			          << " times the reported sigma)";
		std::cerr << "\n";
	}
}

void print_accelerometer(std::ostream &o, const FitArgs &a, const Loaded &L,
                         const AccelCalResult &acc, const std::string &unit,
                         const std::string &noise_what)
{
	std::ostringstream what;
	what.precision(7);
	what << L.gravity.source;
	if (!a.gyro_only) {
		const std::string title = acc.model == AccelModel::BiasScale
		                              ? "Accelerometer calibration, bias and scale (eq. 10 "
		                                "with the angles held at zero, "
		                              : "Accelerometer calibration, eq. 10 (";
		print_fit(o, title + std::to_string(acc.obs.size()) + " poses)", acc.fit, acc.obs,
		          unit, L.target, what.str(), noise_what);
		print_accel_notes(o, acc, L, unit);
	} else
		o << "\n(--gyro-only: no accelerometer fit; the file holds the gyroscope only)\n";
	if (a.compare) {
		try {
			print_six_position(o, six_position(acc.obs, L.target), unit);
		} catch (const FitError &e) {
			o << "\n(--compare: " << e.what() << ")\n";
		}
	}
}

GyroCalResult fit_gyroscope(const FitArgs &a, const Loaded &L, const FitOptions &fit,
                            const TriadWander &chosen, std::ostream &o)
{
	GyroCalOptions go;
	go.fit = fit;
	go.plate_rates = a.plate_rates;
	// the Earth rate's vertical component is in every segment and rest
	go.latitude_deg = a.ia.gravity_options().latitude_deg;
	go.unit = L.series[0].gyro_unit;
	go.drop_outliers = a.outliers == "drop";
	if (L.series[0].gyro_unit == GyroUnit::RADPS)
		for (auto &r : go.plate_rates)
			r *= M_PI / 180.0; // --plate-rate is always deg/s
	bool any_gyro = false;
	for (const auto &s : L.series)
		any_gyro |= s.has_gyro();
	if (!any_gyro)
		throw UsageError("--gyro: the inputs have no gyro columns");
	GyroCalResult gr = calibrate_gyroscope(L.dets, go);
	const std::string gu = unit_name(L.series[0].gyro_unit);
	for (const auto &r : gr.rejected)
		o << "  gyro: rejected " << r << "\n";
	o << "\n  gyro bias prior from " << gr.static_poses << " static poses: ("
	  << gr.static_bias[0] << ", " << gr.static_bias[1] << ", " << gr.static_bias[2] << ") "
	  << gu << "\n";
	if (gr.static_poses_other_inputs)
		o << "  gyro: " << gr.static_poses_other_inputs
		  << " static poses of inputs without plate segments not used for the gyro bias\n";
	if (go.latitude_deg)
		o << "  Earth rate, vertical component: " << gr.earth_rate_up << " " << gu
		  << " (latitude " << *go.latitude_deg << " deg), in every segment and rest\n";
	else
		o << "  Earth rate not modelled (no --latitude): up to 0.0042 deg/s in every "
		     "segment and rest\n";
	print_fit(o,
	          "Gyroscope calibration, eq. 1 in the eq. 10 form, eq. 12 (" +
	              std::to_string(gr.obs.size()) + " plate segments)",
	          gr.fit, gr.obs, gu, gr.obs.empty() ? 0 : gr.obs[0].target, "known plate rate",
	          wander_origin(chosen, gr.wander, gu));
	print_removed_outliers(o, gr.dropped);
	if (!a.gyro_history.empty())
		write_history_csv(a.gyro_history, gr.fit);
	return gr;
}

// Which gyro method runs: the one given, else the plate when the session has plate
// segments, else the motions between the poses.
GyroMethod choose_gyro_method(const FitArgs &a, const Loaded &L, std::string &why)
{
	if (!a.gyro_method.empty()) {
		why = "--gyro-method " + a.gyro_method;
		const GyroMethod m = parse_gyro_method(a.gyro_method);
		if (!a.turns_file.empty() && m != GyroMethod::Turns)
			throw UsageError("--turns is for --gyro-method turns");
		return m;
	}
	if (!a.turns_file.empty()) {
		why = "--turns";
		return GyroMethod::Turns;
	}
	size_t plate = 0;
	for (const auto &d : L.dets)
		plate += d.kept_rotation();
	if (plate || !a.plate_rates.empty()) {
		why = "the default: the session has " + std::to_string(plate) +
		      " rotation-plate segments" + (a.plate_rates.empty() ? "" : " (--plate-rate)");
		return GyroMethod::Plate;
	}
	why = "the default: the session has no rotation-plate segments";
	return GyroMethod::Poses;
}

MotionCalResult fit_gyro_motions(const FitArgs &a, const Loaded &L, const AccelCalResult &acc,
                                 GyroMethod method, const TriadWander &chosen,
                                 const GyroTempResult *gyro_temp, std::ostream &o)
{
	MotionCalOptions mo;
	mo.method = method;
	mo.turn_angle_deg = a.turn_angle;
	if (!a.turns_file.empty())
		mo.turn_intervals = parse_turn_intervals(
		    read_user_file(a.turns_file, size_t(1) << 20), a.turns_file, L.dets.size());
	mo.g_sensitivity = parse_g_sensitivity(a.g_sensitivity);
	mo.latitude_deg = a.ia.gravity_options().latitude_deg;
	mo.unit = L.series[0].gyro_unit;
	mo.max_iterations = a.max_iter;
	mo.jackknife = !a.no_jackknife;
	mo.max_sigma = a.max_sigma;
	mo.wander = chosen.wander;
	if (gyro_temp) {
		mo.temperature_order = gyro_temp->order;
		mo.reference_c = gyro_temp->reference_c;
		mo.max_scale_tempco_sigma = a.max_gyro_scale_tempco_sigma;
	}
	MotionCalResult r = calibrate_gyro_motions(L.dets, acc, mo);
	const std::string gu = unit_name(L.series[0].gyro_unit);
	for (const auto &n : r.not_used)
		o << "  gyro: not used: " << n << "\n";
	char b[400];
	std::snprintf(b, sizeof b,
	              "\nGyroscope calibration from %zu %s and %zu static rests (%s; full "
	              "misalignment to the accelerometer axes%s)\n",
	              r.used.size(),
	              method == GyroMethod::Turns ? "known-angle turns" : "motions between poses",
	              r.rests, gyro_method_name(method), r.g_fitted ? ", g-sensitivity" : "");
	o << b;
	o << "  g-sensitivity: " << r.g_note << "\n";
	o << "  parameter         value          sigma    sigma_white  sigma_jackknife\n";
	for (int k = 0; k < r.n; ++k) {
		const bool bias = k < 3, gs = k >= kMotionParams;
		std::snprintf(b, sizeof b, "  %-10s %14.7g %14.4g %14.4g %14.4g %s\n",
		              kMotionParamNames[static_cast<size_t>(k)], r.p[k], r.sigma[k],
		              r.sigma_white[k], r.sigma_jackknife[k],
		              bias ? gu.c_str()
		                   : (gs ? (gu + "/" + unit_name(L.series[0].accel_unit)).c_str()
		                         : (k < 6 ? "" : "rad")));
		o << b;
	}
	std::snprintf(b, sizeof b,
	              "  %s after %d iterations; chi2 %.1f for %d degrees of freedom; motion "
	              "residual RMS %.3g rad\n",
	              r.converged ? "converged" : "NOT converged", r.iterations, r.chi2, r.dof,
	              r.rms_rad);
	o << b;
	if (gyro_temp) {
		o << "  gyro scale_tempco: " << r.scale_tempco_note << "\n";
		for (int k = 1; k <= r.scale_tempco_order; ++k)
			for (int i = 0; i < 3; ++i) {
				std::snprintf(
				    b, sizeof b,
				    "  gyro scale_tempco%s %c: %+.4e 1/C%s  sigma %.2e  "
				    "sigma_white %.2e  jackknife %.2e (reference %.2f C)\n",
				    k == 2 ? "2" : "", "xyz"[i], r.ks(i, k - 1), k == 2 ? "^2" : "",
				    r.ks_sigma(i, k - 1), r.ks_sigma_white(i, k - 1),
				    r.ks_sigma_jackknife(i, k - 1), r.reference_c);
				o << b;
			}
	}
	o << "  sigma: the motions' and rests' noise (" +
	         (chosen.wander ? chosen.origin + ", bias wander in the weights"
	                        : std::string("white, measured on the rests")) +
	         ") and the accelerometer calibration's uncertainty\n";
	if (!a.gyro_history.empty()) {
		std::ofstream h(a.gyro_history);
		h << "iteration,cost,lambda";
		for (int k = 0; k < r.n; ++k)
			h << "," << kMotionParamNames[static_cast<size_t>(k)];
		h << "\n";
		h.precision(12);
		for (const auto &it : r.history) {
			h << it.iteration << "," << it.cost << "," << it.lambda;
			for (int k = 0; k < r.n; ++k)
				h << "," << it.p[k];
			h << "\n";
		}
		if (!h)
			throw Error(kExitCantCreate, "cannot write " + a.gyro_history);
	}
	return r;
}

// The first input's initial rest (core/input.hpp).
InitialRest initial_rest(const Loaded &L)
{
	return initial_rest(L.dets[0].intervals, L.heads[0]);
}

// The noise the calibration file records, measured on the initial rest, or none;
// the measurement itself (the Allan deviations) for the report.
struct RestNoise {
	std::optional<NoiseModel> model;
	std::optional<NoiseMeasurement> measurement;
	std::string what;
};
RestNoise initial_rest_noise(const Loaded &L, bool keep_measurement)
{
	RestNoise r;
	const InitialRest rest = initial_rest(L);
	if (!rest.absent.empty()) {
		r.what = rest.absent;
		return r;
	}
	const Series &s = L.heads[0];
	try {
		// begun while the session was read, on the rest the detector had closed then
		NoiseMeasurement m = L.rest_noise && L.rest_noise->begin() == rest.i0 &&
		                             L.rest_noise->end() == rest.i1
		                         ? L.rest_noise->result(s, s)
		                         : measure_noise(s, rest.i0, rest.i1);
		std::ostringstream o;
		o.precision(4);
		o << "measured on " << s.source << " " << s.t[rest.i0] << "-" << s.t[rest.i1 - 1]
		  << " s";
		r.what = "the initial rest, " + o.str().substr(std::string("measured on ").size());
		r.model = noise_model_of(m, o.str());
		if (keep_measurement)
			r.measurement = std::move(m);
	} catch (const InputError &e) {
		r.what = std::string("the initial rest is too short to measure: ") + e.what();
	}
	return r;
}

// What a stream writes also lands in a string (the report's copy of the output).
class TeeBuf : public std::streambuf
{
      public:
	TeeBuf(std::ostream &os, std::string &copy) : os_(os), target_(os.rdbuf()), copy_(copy)
	{
		os_.rdbuf(this);
	}
	~TeeBuf() override
	{
		os_.rdbuf(target_);
	}
	TeeBuf(const TeeBuf &) = delete;
	TeeBuf &operator=(const TeeBuf &) = delete;

      protected:
	int overflow(int c) override
	{
		if (c == traits_type::eof())
			return traits_type::not_eof(c);
		copy_.push_back(static_cast<char>(c));
		return target_->sputc(static_cast<char>(c));
	}
	std::streamsize xsputn(const char *s, std::streamsize n) override
	{
		copy_.append(s, static_cast<size_t>(n));
		return target_->sputn(s, n);
	}
	int sync() override
	{
		return target_->pubsync();
	}

      private:
	std::ostream &os_;
	std::streambuf *target_;
	std::string &copy_;
};

// The lines of mpcal's output that warn: every "warning", outlier, rejected segment
// and removed pose.
std::vector<std::string> warning_lines(const std::string &text)
{
	std::vector<std::string> w;
	std::istringstream in(text);
	std::string line;
	while (std::getline(in, line)) {
		const size_t b = line.find_first_not_of(' ');
		const std::string t = b == std::string::npos ? "" : line.substr(b);
		if (t.find("warning") != std::string::npos || t.rfind("outlier:", 0) == 0 ||
		    t.rfind("removed outlier:", 0) == 0 || t.rfind("gyro: rejected", 0) == 0)
			w.push_back(t);
	}
	return w;
}

double accel_to_mps2(AccelUnit u)
{
	return u == AccelUnit::G ? MPCAL_STANDARD_GRAVITY_MPS2 : 1.0;
}
double gyro_to_radps(GyroUnit u)
{
	return u == GyroUnit::DPS ? M_PI / 180.0 : 1.0;
}

double max_abs(const Vec9 &v, int first)
{
	return std::max({std::fabs(v[first]), std::fabs(v[first + 1]), std::fabs(v[first + 2])});
}

double max_white(const TriadNoise &t)
{
	double m = NAN;
	for (const auto &a : t.axis)
		if (a.has_white())
			m = std::isfinite(m) ? std::max(m, a.white) : a.white;
	return m;
}

// The gyro's raw bias on the initial rest (worst axis, gyro unit; the Earth rate,
// at most 0.0042 deg/s, is left in), NaN without gyro or rest.
double rest_gyro_bias(const Loaded &L)
{
	const InitialRest rest = initial_rest(L);
	const Series &s = L.heads[0];
	if (!rest.absent.empty() || !s.has_gyro())
		return NAN;
	Eigen::Vector3d m = Eigen::Vector3d::Zero();
	for (size_t i = rest.i0; i < rest.i1; ++i)
		m += s.gyr[i];
	m /= static_cast<double>(rest.i1 - rest.i0);
	return m.cwiseAbs().maxCoeff();
}

// The drift budget's errors: before the calibration the data sheet's raw errors when
// the input is known to be an ADIS16350 (adisd's raw streams; one adisd calibrated is
// no longer raw), else the raw errors this calibration measured (the fitted bias,
// scale error and angles, worst axis); after it their sigma with the white noise of
// the initial rest.
// The gyro fit behind the budget's gyro bias term: the plate's or the motions'.
struct GyroBiasFit {
	Eigen::Vector3d bias, sigma;
	const char *method;
};

std::optional<GyroBiasFit> gyro_bias_fit(const std::optional<GyroCalResult> &plate,
                                         const std::optional<MotionCalResult> &motion)
{
	if (plate)
		return GyroBiasFit{plate->fit.p.segment<3>(BX), plate->fit.sigma.segment<3>(BX),
		                   "the plate fit"};
	if (motion)
		return GyroBiasFit{motion->p.head<3>(), motion->sigma.head<3>(),
		                   motion->method == GyroMethod::Turns
		                       ? "the fit from the turns"
		                       : "the fit from the motions"};
	return std::nullopt;
}

void drift_errors(const Loaded &L, const AccelCalResult &acc,
                  const std::optional<GyroBiasFit> &gyro, const std::optional<NoiseModel> &noise,
                  DriftErrors &before, DriftErrors &after)
{
	const Series &s = L.series[0];
	const double ka = accel_to_mps2(s.accel_unit), kg = gyro_to_radps(s.gyro_unit);
	before.accel_bias_mps2 = max_abs(acc.fit.p, BX) * ka;
	before.accel_scale = max_abs(acc.fit.p, SX);
	before.misalignment_rad = max_abs(acc.fit.p, TYZ);
	after.accel_bias_mps2 = max_abs(acc.fit.sigma, BX) * ka;
	after.accel_scale = max_abs(acc.fit.sigma, SX);
	after.misalignment_rad = max_abs(acc.fit.sigma, TYZ);
	std::string gyro_what;
	if (gyro) {
		before.gyro_bias_radps = gyro->bias.cwiseAbs().maxCoeff() * kg;
		after.gyro_bias_radps = gyro->sigma.cwiseAbs().maxCoeff() * kg;
		gyro_what = std::string("gyro bias from ") + gyro->method;
	} else if (std::isfinite(rest_gyro_bias(L))) {
		before.gyro_bias_radps = after.gyro_bias_radps = rest_gyro_bias(L) * kg;
		gyro_what = "gyro bias as measured on the initial rest, not calibrated (no --gyro)";
	} else
		gyro_what = "no gyro bias term (no gyro data or no initial rest)";
	std::string noise_what = "no white-noise terms (no initial rest measured)";
	if (noise) {
		before.accel_white = after.accel_white = max_white(noise->accel) * ka;
		if (noise->has_gyro)
			before.gyro_white = after.gyro_white = max_white(noise->gyro) * kg;
		noise_what = "white noise " + noise->origin;
	}
	before.origin = "the raw errors this calibration measured (|fitted bias, scale error, "
	                "angle|, worst axis); " +
	                gyro_what + "; " + noise_what;
	const bool raw = std::none_of(L.series.begin(), L.series.end(),
	                              [](const Series &x) { return x.accel_calibrated; });
	if (series_from_adis16350(L.series) && raw)
		before = adis16350_datasheet_drift_errors();
	after.origin = "the calibration's sigma (worst axis); " + gyro_what + "; " + noise_what;
}

// The paper's Figures 1-5 on the initial rest of the first input (at most the paper's
// 9000 samples), the gravity of its first KF_GRAVITY_REST_DEFAULT_S seconds removed,
// r from the rest's measured white noise (else the ADIS16350 data sheet's).
std::optional<ReportKf> report_kf(const Loaded &L, const std::optional<NoiseModel> &noise,
                                  std::string &absent)
{
	const InitialRest rest = initial_rest(L);
	if (!rest.absent.empty()) {
		absent = rest.absent;
		return std::nullopt;
	}
	const Series &s = L.heads[0];
	const double dt = 1.0 / s.rate_hz, ka = accel_to_mps2(s.accel_unit);
	const auto level = static_cast<size_t>(std::llround(KF_GRAVITY_REST_DEFAULT_S / dt));
	const size_t n = std::min<size_t>(rest.i1 - rest.i0, 9000);
	if (n < 2 * level) {
		absent = "the initial rest is shorter than twice the gravity rest of " +
		         std::to_string(KF_GRAVITY_REST_DEFAULT_S) + " s";
		return std::nullopt;
	}
	std::vector<Eigen::Vector3d> a;
	a.reserve(n);
	for (size_t i = rest.i0; i < rest.i0 + n; ++i)
		a.push_back(s.acc[i] * ka);
	kf::KfConfig cfg = kf::datasheet_config(dt);
	std::string r_what = "r from the ADIS16350 data sheet";
	if (noise && std::isfinite(max_white(noise->accel))) {
		const double w =
		    max_white(noise->accel) * ka; // Allan convention: sigma^2 = w^2 / dt
		cfg.r = w * w / dt;
		r_what = "r from the white noise of the initial rest";
	}
	const kf::KfSeries ks = kf::run_kf_series(a, dt, cfg, kf::KfForm::Block3, level);
	ReportKf k;
	std::ostringstream o;
	o.precision(5);
	o << "The initial rest of " << s.source << ", " << n << " samples from " << s.t[rest.i0]
	  << " s; " << r_what << "; gravity (" << ks.gravity[0] << ", " << ks.gravity[1] << ", "
	  << ks.gravity[2] << ") m/s2, the mean of the first " << level
	  << " samples, removed before integrating (as adisd does), so velocity and position "
	     "are the drift.";
	k.what = o.str();
	k.dt = dt;
	k.level_samples = level;
	k.raw_acc = ks.raw_acc;
	k.kf_acc = ks.kf_acc;
	k.kf_vel = ks.kf_vel;
	k.kf_pos = ks.kf_pos;
	k.raw_vel = ks.raw_vel;
	k.raw_pos = ks.raw_pos;
	return k;
}

int run_fit(FitArgs &a)
{
	if (a.method != "eq10" && a.method != "six-position" && a.method != "linear")
		throw UsageError("--method must be eq10, six-position or linear");
	if (a.method != "eq10" && !a.output.empty())
		throw UsageError(
		    "-o writes the norm fit's calibration (--model eq10 or bias-scale); "
		    "--method " +
		    a.method +
		    " is for comparison and prints only (for bias and scale from six "
		    "faces, use --model bias-scale -o FILE)");
	parse_accel_model(a.model); // a bad name is a usage error before anything is read
	// the units out are usage errors before anything is read
	if (!a.accel_unit_out.empty())
		parse_accel_unit(a.accel_unit_out);
	if (!a.gyro_unit_out.empty())
		parse_gyro_unit(a.gyro_unit_out);
	if (a.method == "eq10" && a.output.empty() && !a.report_only)
		throw UsageError("give the calibration file to write with -o CALIB.json");
	if (a.report_only && a.report.empty())
		throw UsageError("give the report to write with -o REPORT.html");
	if (!a.report.empty() && a.method != "eq10")
		throw UsageError("the report is of the norm fit: --method " + a.method +
		                 " only prints");
	// The report holds what mpcal says: a copy of both streams from here on.
	std::string out_text, err_text, chartjs;
	std::optional<TeeBuf> tee_out, tee_err;
	if (!a.report.empty()) {
		chartjs = read_chartjs(); // before the fit: a missing library fails first
		tee_out.emplace(std::cout, out_text);
		tee_err.emplace(std::cerr, err_text);
	}
	// a bad noise file is refused before the inputs are read
	std::optional<NoiseModel> given;
	if (!a.noise_model.empty())
		given = read_noise_model(a.noise_model);
	if (a.gyro || a.gyro_only)
		a.da.d.keep_motions = true; // the gyro from the motions needs their samples
	const TempModel tmodel = parse_temperature_model(a.temperature_model);
	Loaded L = load_and_detect(a.inputs, a.ia, a.da, true);
	std::ostream &o = std::cout;
	const std::string unit = unit_name(L.series[0].accel_unit);
	if (L.gravity.assumed)
		std::cerr
		    << "mpcal: warning: no --gravity or --latitude given: the gravity is guessed "
		       "(standard gravity); local gravity differs by up to 0.3 %, which the scale "
		       "factors absorb\n";
	if (!a.quiet)
		print_inputs(o, L);
	// the temperature model, chosen before the fit: without one, the poses of the
	// warm-up are left out
	TempModels tm;
	if (tmodel != TempModel::None) {
		size_t with = 0;
		const double spread =
		    temperature_spread(static_observations(L.dets, L.target, nullptr), with);
		const size_t poses = static_observations(L.dets, L.target, nullptr).size();
		char b[300];
		if (tmodel == TempModel::Auto) {
			tm.order = spread >= kTempAutoMinSpreadC && with == poses ? 1 : 0;
			std::snprintf(b, sizeof b,
			              "--temperature-model auto: the poses' temperatures spread by "
			              "%.2f C (standard deviation), %s %.1f C: %s",
			              spread, tm.order ? "at least" : "less than",
			              kTempAutoMinSpreadC, tm.order ? "linear" : "none");
			tm.why = b;
		} else {
			tm.order = tmodel == TempModel::Quadratic ? 2 : 1;
			tm.why =
			    std::string("--temperature-model ") + temperature_model_name(tmodel);
		}
	} else
		tm.why = "--temperature-model none";
	for (size_t i = 0; i < L.series.size(); ++i) {
		o << "  " << L.series[i].source << ": " << describe_warmup(L.dets[i]) << "\n";
		if (tm.order == 0 && !a.keep_warming)
			if (const size_t n = leave_out_warming_poses(L.dets[i]))
				o << "  " << n
				  << " static pose(s) of the warm-up left out (no temperature "
				     "model; "
				     "--keep-warming-poses keeps them)\n";
	}
	o << "  temperature model: " << tm.why << "\n";
	if (const size_t left = print_left_out(o, L.series, L.dets, a.gyro))
		std::cerr
		    << "mpcal: warning: " << left
		    << " still interval(s) long enough for a pose left out of the fit (listed "
		       "with the reason)\n";
	AccelCalOptions ao = accel_options(a, L.target);
	// with a temperature model asked for, the constant fit is the joint fit's start:
	// its own sigma (the temperature's drift as noise) is not the one that counts
	if (tm.order && tmodel != TempModel::Auto)
		ao.fit.max_sigma = 1.0;
	ao.gravity_step = gravity_in_unit(0.01, L.series[0].accel_unit);
	// The bias wander in the reported sigma (core/noise_source.hpp): the noise model
	// given, else the initial rest's and the data sheet's (adisd's streams), else
	// estimated from the session's own pose residuals.
	const RestNoise rest = initial_rest_noise(L, !a.report.empty());
	timing_mark("noise");
	const FitWander chosen = choose_fit_wander(
	    given, rest.model, series_from_adis16350(L.series), median_pose_dwell_s(L.dets),
	    L.series[0].accel_unit, L.series[0].gyro_unit);
	ao.fit.wander = chosen.accel.wander;
	// the temperature model's: the noise model given, else the data sheet's; the initial
	// rest of a session that warms up measures the warm-up's drift
	const FitWander temp_wander = choose_fit_wander(
	    given, std::nullopt, series_from_adis16350(L.series), median_pose_dwell_s(L.dets),
	    L.series[0].accel_unit, L.series[0].gyro_unit);

	if (a.method != "eq10") {
		std::vector<Observation> obs = static_observations(L.dets, L.target, nullptr);
		print_six_position(o, six_position(obs, L.target), unit);
		return kExitOk;
	}
	if (a.gyro_only) {
		a.gyro = true;
		if (a.compare || !a.history.empty())
			throw UsageError(
			    "--gyro-only fits no accelerometer: --compare and --history are "
			    "for the accelerometer fit (--gyro-history is the gyro's)");
	}

	if (!a.gyro && !a.turns_file.empty())
		throw UsageError("--turns is for the gyro: add --gyro");

	AccelCalResult acc;
	if (!a.gyro_only)
		acc = fit_accelerometer(a, L, ao, unit);
	timing_mark("fit");
	print_accelerometer(o, a, L, acc, unit, wander_origin(chosen.accel, acc.wander, unit));
	warn_dominant(acc.fit, "accelerometer");
	if (tm.order) {
		std::vector<Eigen::Vector3d> rest_f;
		const std::vector<Observation> rests = gyro_rests(L.dets, L.target, rest_f);
		char b[300];
		try {
			if (tm.order && !a.gyro_only) {
				TempFitOptions to;
				to.order = tm.order;
				to.max_tempco_sigma = a.max_tempco_sigma;
				to.g_scale = L.target;
				to.fixed_angles = acc.model == AccelModel::BiasScale;
				to.jackknife = !a.no_jackknife;
				to.max_iterations = a.max_iter;
				// not the initial rest's: it holds the warm-up's drift
				to.wander = temp_wander.accel.wander;
				tm.accel = fit_temperature_model(acc.obs, to, acc.fit.p);
				print_temperature_fit(o, *tm.accel, unit);
				fold_accel_temperature(L.dets, acc, *tm.accel, to.wander);
			}
			if (tm.order && (a.gyro || a.gyro_only) && L.series[0].has_gyro()) {
				const double earth =
				    MPCAL_EARTH_RATE_RADPS *
				    (L.series[0].gyro_unit == GyroUnit::RADPS ? 1.0 : 180.0 / M_PI);
				const double gmax =
				    a.max_gyro_tempco_sigma *
				    (L.series[0].gyro_unit == GyroUnit::RADPS ? M_PI / 180.0 : 1.0);
				tm.gyro = fit_gyro_bias_temperature(
				    rests, tm.order, tm.accel ? tm.accel->reference_c : NAN,
				    temp_wander.gyro.wander, earth, gmax, &rest_f);
				const std::string gu = unit_name(L.series[0].gyro_unit);
				for (int k = 1; k <= tm.order; ++k)
					for (int i = 0; i < 3; ++i) {
						std::snprintf(
						    b, sizeof b,
						    "  gyro bias_tempco%s %c: %+.4e %s/C%s  sigma "
						    "%.2e  jackknife %.2e (%zu rests)\n",
						    k == 2 ? "2" : "", "xyz"[i],
						    tm.gyro->kb(i, k - 1), gu.c_str(),
						    k == 2 ? "^2" : "", tm.gyro->kb_sigma(i, k - 1),
						    tm.gyro->kb_sigma_jackknife(i, k - 1),
						    tm.gyro->rests);
						o << b;
					}
				compensate_gyro_temperature(L, *tm.gyro);
			}
		} catch (const FitError &e) {
			if (tmodel != TempModel::Auto || tm.accel)
				throw; // the accelerometer's model is in the data already
			o << "  temperature model: none (auto: " << e.what() << ")\n";
			tm = TempModels{};
		}
	}
	if (!a.history.empty())
		write_history_csv(a.history, acc.fit);
	std::optional<GyroCalResult> gyro;
	std::optional<MotionCalResult> gyro_motion;
	// The report, when asked for, also of a fit that did not converge.
	auto report = [&] {
		if (a.report.empty())
			return;
		tee_out.reset();
		tee_err.reset();
		ReportInput in;
		in.sources = a.inputs;
		in.command = a.command;
		in.text = out_text;
		in.warnings = warning_lines(err_text + "\n" + out_text);
		const std::string gu = unit_name(L.series[0].gyro_unit);
		if (!a.gyro_only)
			in.sensors.push_back(
			    {"Accelerometer", unit,
			     "Accelerometer (eq. 10), " + std::to_string(acc.obs.size()) + " poses",
			     false, &acc.fit, &acc.obs});
		if (gyro)
			in.sensors.push_back({"Gyroscope", gu,
			                      "Gyroscope (eq. 12), " +
			                          std::to_string(gyro->obs.size()) +
			                          " plate segments",
			                      true, &gyro->fit, &gyro->obs});
		in.detection = &L.dets[0];
		in.rest_noise = rest.measurement;
		in.rest_noise_what = rest.what;
		in.temperature_model = tm.order ? "Temperature model: " + tm.why + "."
		                                : "No temperature model in this calibration.";
		in.accel_temperature = tm.accel ? &*tm.accel : nullptr;
		in.gyro_temperature = tm.gyro ? &*tm.gyro : nullptr;
		in.gyro_motion = gyro_motion ? &*gyro_motion : nullptr;
		in.accel_unit = unit;
		in.gyro_unit = gu;
		in.kf = report_kf(L, rest.model, in.kf_absent);
		if (!a.gyro_only) {
			in.drift = true;
			drift_errors(L, acc, gyro_bias_fit(gyro, gyro_motion), rest.model,
			             in.drift_before, in.drift_after);
		}
		in.gravity_mps2 = L.gravity.mps2;
		write_user_file(a.report, render_html_report(in, chartjs));
		std::cout << "report: " << a.report << "\n";
		timing_mark("report");
	};
	if (!a.gyro_only && !acc.fit.converged) {
		std::cerr << "mpcal: the accelerometer fit did not converge in "
		          << acc.fit.iterations << " iterations: not writing "
		          << (a.report_only ? "a calibration" : a.output) << "\n";
		report();
		return kExitUntrusted;
	}

	std::string method_why;
	const GyroMethod method = a.gyro ? choose_gyro_method(a, L, method_why) : GyroMethod::Plate;
	if (a.gyro)
		o << "\n  gyro method: " << gyro_method_name(method) << " (" << method_why << ")\n";
	if (a.gyro && method != GyroMethod::Plate) {
		if (a.gyro_only)
			throw UsageError("--gyro-method " + std::string(gyro_method_name(method)) +
			                 " needs the accelerometer's gravity directions: drop "
			                 "--gyro-only");
		if (!a.plate_rates.empty())
			throw UsageError("--plate-rate is for --gyro-method plate");
		gyro_motion = fit_gyro_motions(a, L, acc, method, chosen.gyro,
		                               tm.gyro ? &*tm.gyro : nullptr, o);
		if (!gyro_motion->converged) {
			std::cerr << "mpcal: the gyro fit did not converge: not writing "
			          << (a.report_only ? "a calibration" : a.output) << "\n";
			report();
			return kExitUntrusted;
		}
	} else if (a.gyro) {
		if (a.turn_angle > 0)
			throw UsageError("--turn-angle is for --gyro-method turns");
		FitOptions gfit = ao.fit;
		gfit.wander = chosen.gyro.wander;
		gyro = fit_gyroscope(a, L, gfit, chosen.gyro, o);
		if (tm.gyro)
			o << "  gyro scale_tempco: not fitted (the plate's segments give constant "
			     "scales; --gyro-method poses or turns fit them from rotations spread "
			     "over "
			     "temperature)\n";
		warn_dominant(gyro->fit, "gyro");
		if (!gyro->fit.converged) {
			std::cerr << "mpcal: the gyro fit did not converge: not writing "
			          << (a.report_only ? "a calibration" : a.output) << "\n";
			report();
			return kExitUntrusted;
		}
	}
	if (!a.gyro_only) {
		DriftErrors before, after;
		drift_errors(L, acc, gyro_bias_fit(gyro, gyro_motion), rest.model, before, after);
		o << drift_table(before, after, L.gravity.mps2);
	}
	if (a.report_only) {
		report();
		return kExitOk;
	}

	FitSession session;
	session.sources = a.inputs;
	if (!a.ia.accel_file.empty()) {
		session.sources.push_back(a.ia.accel_file);
		session.sources.push_back(a.ia.gyro_file);
	}
	session.serial = a.serial;
	session.series = &L.series;
	session.detections = &L.dets;
	session.gravity_mps2 = L.gravity.mps2;
	session.sensor_model = a.sensor_model;
	Calibration cal = Calibration::from_fit(session, a.gyro_only ? nullptr : &acc,
	                                        gyro ? &*gyro : nullptr, a.plate_rates);
	if (gyro_motion)
		cal.set_gyro_motions(
		    *gyro_motion, unit_name(L.series[0].gyro_unit), L.gravity.mps2,
		    L.series[0].accel_unit == AccelUnit::G ? 1.0 : MPCAL_STANDARD_GRAVITY_MPS2);
	if (tm.accel && cal.accelerometer)
		set_temperature_model(*cal.accelerometer, *tm.accel);
	if (tm.gyro && cal.gyroscope) {
		set_temperature_model(*cal.gyroscope, *tm.gyro);
		if (gyro_motion)
			set_scale_temperature_terms(*cal.gyroscope, *gyro_motion);
	}
	cal = cal.in_units(
	    a.accel_unit_out.empty() ? L.series[0].accel_unit : parse_accel_unit(a.accel_unit_out),
	    a.gyro_unit_out.empty() ? L.series[0].gyro_unit : parse_gyro_unit(a.gyro_unit_out));
	// the file's noise section: the model given, else the initial rest's measurement
	if (const std::optional<NoiseModel> noise =
	        given ? noise_model_in_units(*given, L.series[0].accel_unit, L.series[0].gyro_unit)
	              : rest.model) {
		const Series &s = L.series[0];
		cal.noise = calibration_noise_section(*noise, s.accel_unit, s.gyro_unit, s.rate_hz);
		o << "\n  noise (" << noise->origin << "): white " << noise->accel.axis[0].white
		  << ", " << noise->accel.axis[1].white << ", " << noise->accel.axis[2].white << " "
		  << unit << "/sqrt(Hz), in the file's \"noise\""
		  << "\n";
	}
	cal.save(a.output);
	o << "\nwrote " << a.output;
	if (cal.accelerometer)
		o << " (accelerometer " << cal.accelerometer->model << " in "
		  << cal.accelerometer->input_unit;
	if (cal.gyroscope)
		o << (cal.accelerometer ? ", " : " (") << "gyroscope in "
		  << cal.gyroscope->input_unit;
	o << (cal.accelerometer || cal.gyroscope ? ")\n" : "\n");
	timing_mark("output");
	report();
	return kExitOk;
}

// The options fit and report share: the inputs, detection and the fit.
void add_fit_options(CLI::App *fit, const std::shared_ptr<FitArgs> &fa)
{
	const char *TG = "Temperature";
	fit->add_option("--temperature-model", fa->temperature_model,
	                "Bias and scale as a polynomial in the temperature: none, linear, "
	                "quadratic, or auto (linear when the poses' temperatures spread by at "
	                "least 2 C, standard deviation, and the coefficients are determined; "
	                "else none, said)")
	    ->group(TG)
	    ->capture_default_str();
	fit->add_option("--max-tempco-sigma", fa->max_tempco_sigma,
	                "Worst acceptable sigma of an accelerometer temperature coefficient, "
	                "per C, g-equivalent (bias/g and scale); else an observability error "
	                "that says how many C the poses must span")
	    ->group(TG)
	    ->capture_default_str();
	fit->add_flag("--keep-warming-poses", fa->keep_warming,
	              "Without a temperature model, keep the static poses taken before the "
	              "temperature settled (its rate below 0.02 C/s over 30 s), which are left "
	              "out by default")
	    ->group(TG);
	fit->add_option("--max-gyro-tempco-sigma", fa->max_gyro_tempco_sigma,
	                "Worst acceptable sigma of a gyro bias temperature coefficient, deg/s "
	                "per C")
	    ->group(TG)
	    ->capture_default_str();
	fit->add_option("--max-gyro-scale-tempco-sigma", fa->max_gyro_scale_tempco_sigma,
	                "Worst acceptable sigma of a gyro scale temperature coefficient, per C "
	                "(--gyro-method poses or turns); else the coefficients are not fitted "
	                "and the fit says how many C the rotations must span")
	    ->group(TG)
	    ->capture_default_str();
	fit->add_option("inputs", fa->inputs, "Session files");
	add_pair_options(fit, fa->ia);
	add_input_options(fit, fa->ia);
	add_gravity_options(fit, fa->ia);
	add_detect_options(fit, fa->da);
	const char *F = "Fit";
	fit->add_option(
	       "--method", fa->method,
	       "eq10 (the multi-position fit), six-position (eq. 4-5) or linear (eq. 6, 12 "
	       "parameters) on the six axis-aligned faces; the last two only print")
	    ->group(F)
	    ->capture_default_str();
	fit->add_option("--model", fa->model,
	                "Accelerometer model written to the file: eq10 (bias, scale, the three "
	                "angles: nine parameters, at least 12 well-spread poses) or bias-scale "
	                "(bias and scale, the angles held at zero: six parameters, which the six "
	                "faces determine)")
	    ->group(F)
	    ->capture_default_str();
	fit->add_option("--accel-unit-out", fa->accel_unit_out,
	                "Unit of the file's accelerometer triad: g or m/s2 (default: the input's)")
	    ->group(F);
	fit->add_option("--gyro-unit-out", fa->gyro_unit_out,
	                "Unit of the file's gyroscope triad: deg/s or rad/s (default: the input's)")
	    ->group(F);
	fit->add_option("--sensor-model", fa->sensor_model,
	                "Sensor model recorded in the file (default: ADIS16350 for adisd's "
	                "recordings and CAN logs, else unknown)")
	    ->group(F);
	fit->add_flag("--compare", fa->compare,
	              "Also print eq. 4-5 and eq. 6 on the axis-aligned poses")
	    ->group(F);
	fit->add_option("--loss", fa->loss, "l2, or a robust loss by IRLS: huber, cauchy")
	    ->group(F)
	    ->capture_default_str();
	fit->add_option("--loss-scale", fa->loss_scale,
	                "Robust loss scale in sigmas (default 1.345 Huber, 2.385 Cauchy)")
	    ->group(F);
	fit->add_flag("--gauss-newton", fa->gauss_newton,
	              "Plain Gauss-Newton steps instead of Levenberg-Marquardt")
	    ->group(F);
	fit->add_option("--max-iterations", fa->max_iter, "Iteration limit")
	    ->group(F)
	    ->capture_default_str();
	fit->add_option("--min-poses", fa->min_poses,
	                "Fewest static poses accepted by eq10 (at least 9)")
	    ->group(F)
	    ->capture_default_str()
	    ->check(CLI::Range(9, 100000));
	fit->add_option(
	       "--max-sigma", fa->max_sigma,
	       "Largest acceptable formal sigma in g-equivalent units (bias/g, scale, rad); a "
	       "parameter direction worse than this counts as not determined")
	    ->group(F)
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	fit->add_option("--outlier-sigma", fa->outlier_sigma,
	                "Name poses whose studentised residual exceeds this")
	    ->group(F)
	    ->capture_default_str();
	fit->add_option("--outliers", fa->outliers,
	                "What happens to the poses and rotation-plate segments named as outliers: "
	                "name (listed, kept in the fit) or drop (removed and the fit repeated "
	                "without them)")
	    ->group(F)
	    ->capture_default_str();
	fit->add_option("--exclude-pose", fa->exclude,
	                "Leave out poses by number, e.g. 3,17 (numbers as printed)")
	    ->group(F);
	fit->add_flag("--no-jackknife", fa->no_jackknife, "Skip the leave-one-pose-out refits")
	    ->group(F);
	fit->add_option("--history", fa->history,
	                "Write the parameters of every iteration as CSV (the paper's Fig. 7/8)")
	    ->group(F);
	if (!fa->report_only)
		fit->add_option("--report", fa->report,
		                "Also write the calibration report, one self-contained HTML file "
		                "(see mpcal report)")
		    ->group(F);
	fit->add_option("--noise-model", fa->noise_model,
	                "Noise model of the sensor (noise.json from mpcal noise, in any unit it "
	                "names): its bias instability and random walk enter the reported sigma "
	                "(default: the initial rest's, the data sheet's for adisd's streams, "
	                "else estimated from the pose residuals)")
	    ->group(F);
	fit->add_option("--serial", fa->serial, "Sensor serial number to record in the file")
	    ->group(F);
	fit->add_flag("-q,--quiet", fa->quiet, "Less output")->group(F);
	const char *Gy = "Gyroscope";
	fit->add_flag("--gyro", fa->gyro,
	              "Also fit the gyro (--gyro-method): bias from the static poses")
	    ->group(Gy);
	fit->add_option("--gyro-method", fa->gyro_method,
	                "plate (rotation-plate segments at a known rate, eq. 12), poses (the "
	                "motions between the static poses carry one pose's gravity direction "
	                "onto the next's) or turns (turns by --turn-angle about the vertical "
	                "between rests); default: plate when the session has plate segments, "
	                "else poses")
	    ->group(Gy);
	fit->add_option("--turn-angle", fa->turn_angle,
	                "The known angle of every turn in degrees (--gyro-method turns), e.g. 360")
	    ->group(Gy)
	    ->check(CLI::Range(1.0, 3600.0));
	fit->add_option("--turns", fa->turns_file,
	                "The turns given by time (--gyro-method turns, the default with it): a "
	                "file of one turn a line, START END in seconds on the input's time axis "
	                "(as mpcal detect prints it), or INPUT START END with several inputs "
	                "(INPUT 1 for the first); each a turn of --turn-angle between two rests, "
	                "its sense from the rates")
	    ->group(Gy);
	fit->add_option("--gyro-g-sensitivity", fa->g_sensitivity,
	                "Fit the gyro's g-sensitivity with poses or turns: auto (where the rests' "
	                "gravity directions span three axes), on, off")
	    ->group(Gy)
	    ->capture_default_str();
	fit->add_flag("--gyro-only", fa->gyro_only,
	              "Fit only the gyro (a rotation-plate session without enough poses for the "
	              "accelerometer); the file then holds the gyroscope alone")
	    ->group(Gy);
	fit->add_option(
	       "--plate-rate", fa->plate_rates,
	       "Known plate rate(s) in deg/s (comma-separated); each segment is matched to the "
	       "nearest")
	    ->group(Gy)
	    ->delimiter(',');
	fit->add_option("--gyro-history", fa->gyro_history,
	                "Iteration history of the gyro fit as CSV")
	    ->group(Gy);
}

void register_report(CLI::App &app, CommandSet &cmds)
{
	auto fa = std::make_shared<FitArgs>();
	fa->report_only = true;
	fa->command = "mpcal report";
	CLI::App *rep = app.add_subcommand(
	    "report", "Fit as mpcal fit does and write the calibration report as one HTML file");
	rep->description(
	    "Runs the fit of mpcal fit on every INPUT (the same options; no calibration file is\n"
	    "written) and writes one self-contained HTML file that opens offline: the Table-1\n"
	    "table of each sensor with the fit statistics and every warning, the poses on the\n"
	    "sphere of gravity directions with the next orientation to add, the gyro's plate\n"
	    "segments, the residuals with their sigma, each parameter per iteration, the Allan\n"
	    "deviation of the initial rest with its noise terms, the temperature, the static\n"
	    "Kalman filter's Figures 1-5 and the drift budget of eq. 3. Chart.js (Debian's\n"
	    "libjs-chart.js) is inlined from /usr/share/javascript/chart.js/chart.min.js, or\n"
	    "from the file $MPCAL_CHARTJS names.");
	if (!cmds.wants("report"))
		return;
	rep->add_option("-o,--output", fa->report, "Report to write (HTML)")->required();
	add_fit_options(rep, fa);
	rep->callback([fa, &cmds] { cmds.run = [fa] { return run_fit(*fa); }; });
}

} // namespace

void register_fit(CLI::App &app, CommandSet &cmds)
{
	auto fa = std::make_shared<FitArgs>();
	fa->command = "mpcal fit";
	CLI::App *fit = app.add_subcommand("fit", "Detect static poses and fit the eq. 10 "
	                                          "accelerometer model (and the gyro with --gyro)");
	fit->description(
	    "Detects the static poses of every INPUT (text/CSV, adisd recording or candump log),\n"
	    "checks the declared unit and the pose geometry, fits the 9 parameters of eq. 10\n"
	    "(6 with --model bias-scale) by\n"
	    "Levenberg-Marquardt on the pose means weighted by their standard errors, prints a\n"
	    "table like Table 1 of the paper (value, variance, sigma, jackknife sigma) with the "
	    "fit\n"
	    "statistics and the drift budget of eq. 3, and writes the calibration JSON file.");
	if (cmds.wants("fit")) {
		fit->add_option("-o,--output", fa->output, "Calibration file to write (JSON)");
		add_fit_options(fit, fa);
		fit->callback([fa, &cmds] { cmds.run = [fa] { return run_fit(*fa); }; });
	}
	register_report(app, cmds);
}

} // namespace mpcal
