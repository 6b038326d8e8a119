#include "app/commands.hpp"

#include "core/apply.hpp"
#include "core/calib_file.hpp"
#include "core/calibrate.hpp"
#include "core/detect.hpp"
#include "core/errors.hpp"
#include "core/input.hpp"
#include "core/report.hpp"
#include "core/units.hpp"

extern "C" {
#include "mpcal/adis16350_regs.h"
}

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <sstream>

namespace mpcal
{

namespace
{

struct Timing {
	const bool on = std::getenv("MPCAL_TIMING") != nullptr;
	std::vector<std::pair<const char *, std::chrono::steady_clock::time_point>> marks;
};

Timing &timing()
{
	static Timing t;
	return t;
}

} // namespace

void timing_mark(const char *phase)
{
	Timing &t = timing();
	if (t.on)
		t.marks.emplace_back(phase, std::chrono::steady_clock::now());
}

void timing_report()
{
	const Timing &t = timing();
	if (!t.on || t.marks.size() < 2)
		return;
	std::fprintf(stderr, "mpcal timing (ms):");
	for (size_t i = 1; i < t.marks.size(); ++i)
		std::fprintf(stderr, " %s %.3f", t.marks[i].first,
		             std::chrono::duration<double, std::milli>(t.marks[i].second -
		                                                       t.marks[i - 1].second)
		                 .count());
	std::fprintf(stderr, " total %.3f\n",
	             std::chrono::duration<double, std::milli>(t.marks.back().second -
	                                                       t.marks.front().second)
	                 .count());
}

std::string app_description()
{
	return "mpcal - multi-position calibration of the ADIS16350 MEMS IMU (Artese & Trecroci).\n"
	       "Finds the static poses of a session, fits bias, scale factor and the three\n"
	       "non-orthogonality angles of eq. 10 so that the calibrated specific force has the\n"
	       "norm of local gravity in every pose (eq. 11), gyros on a rotation plate of known\n"
	       "rate (eq. 12), with formal and jackknife uncertainties, and writes the "
	       "calibration\n"
	       "file adisd applies.\n\n"
	       "Exit status: 0 success; 3 the fit cannot be trusted (poses do not determine the\n"
	       "parameters, too few or repeated poses, no convergence, check failed); 64 usage\n"
	       "error; 65 bad input data (malformed lines, NaN, wrong declared unit, empty file,\n"
	       "bad calibration file, unit mismatch); 66 input file missing; 69 a facility is\n"
	       "unavailable (no SocketCAN, library not built); 73/74 output cannot be written.\n"
	       "Full documentation: host/README.md.";
}

namespace
{

struct InputArgs {
	InputOptions in;
	std::string format = "auto";
	std::string time_unit = "s";
	double accel_lsb = NAN, gyro_lsb = NAN;
	GravityOptions grav;
	double gravity = NAN, latitude = NAN;

	InputOptions resolved()
	{
		InputOptions o = in;
		o.format = parse_format(format);
		if (time_unit == "s")
			o.text.time_scale = 1.0;
		else if (time_unit == "ms")
			o.text.time_scale = 1e-3;
		else if (time_unit == "us")
			o.text.time_scale = 1e-6;
		else if (time_unit == "ns")
			o.text.time_scale = 1e-9;
		else
			throw UsageError("--time-unit must be s, ms, us or ns");
		if (std::isfinite(accel_lsb))
			o.units.accel_lsb = accel_lsb;
		if (std::isfinite(gyro_lsb))
			o.units.gyro_lsb = gyro_lsb;
		resolve_units(o.units); // validate early, before reading anything
		return o;
	}
	GravityOptions gravity_options() const
	{
		GravityOptions g = grav;
		if (std::isfinite(gravity))
			g.gravity_mps2 = gravity;
		if (std::isfinite(latitude))
			g.latitude_deg = latitude;
		return g;
	}
};

void add_input_options(CLI::App *c, InputArgs &a, bool gyro = true)
{
	const char *G = "Input";
	c->add_option("--format", a.format,
	              "Input format: auto (sniffed), text, candump, recording")
	    ->group(G)
	    ->capture_default_str();
	c->add_option(
	     "--columns", a.in.text.columns,
	     "Text columns, e.g. t,ax,ay,az,gx,gy,gz,temp ('_' skips a field). Default: from "
	     "a header line, else t,ax,ay,az (imu_tk's layout)")
	    ->group(G);
	c->add_option(
	     "--rate", a.in.text.rate_hz,
	     "Sample rate in Hz, for text without a time column (checked against it otherwise)")
	    ->group(G)
	    ->check(CLI::PositiveNumber);
	c->add_option("--time-unit", a.time_unit, "Unit of the text time column: s, ms, us, ns")
	    ->group(G)
	    ->capture_default_str();
	c->add_flag("--skip-bad-lines", a.in.text.skip_bad_lines,
	            "Drop malformed text lines (counted) instead of failing")
	    ->group(G);
	c->add_option("--can-node", a.in.can_node, "adisd CAN node id in a candump log (1..63)")
	    ->group(G)
	    ->capture_default_str()
	    ->check(CLI::Range(1, 63));
	const char *U = "Units";
	c->add_option("--accel-unit", a.in.units.accel_unit,
	              "Accelerometer numbers are in g, m/s2 or counts (raw ADC counts)")
	    ->group(U)
	    ->capture_default_str();
	c->add_option("--accel-lsb", a.accel_lsb,
	              "With counts: physical value of one count in --accel-lsb-unit (default: the "
	              "ADIS16350's 0.002522 g)")
	    ->group(U);
	c->add_option("--accel-lsb-unit", a.in.units.accel_lsb_unit,
	              "Unit of --accel-lsb: g or m/s2")
	    ->group(U)
	    ->capture_default_str();
	c->add_option("--accel-offset", a.in.units.accel_offset,
	              "With counts: count value of zero (e.g. 32768 for unsigned 16-bit data)")
	    ->group(U)
	    ->capture_default_str();
	if (gyro) {
		c->add_option("--gyro-unit", a.in.units.gyro_unit,
		              "Gyroscope numbers are in deg/s, rad/s or counts")
		    ->group(U)
		    ->capture_default_str();
		c->add_option(
		     "--gyro-lsb", a.gyro_lsb,
		     "With counts: value of one count (default: the ADIS16350's 0.07326 deg/s)")
		    ->group(U);
		c->add_option("--gyro-lsb-unit", a.in.units.gyro_lsb_unit,
		              "Unit of --gyro-lsb: deg/s or rad/s")
		    ->group(U)
		    ->capture_default_str();
		c->add_option("--gyro-offset", a.in.units.gyro_offset,
		              "With counts: count value of zero rate")
		    ->group(U)
		    ->capture_default_str();
	}
}

void add_gravity_options(CLI::App *c, InputArgs &a)
{
	const char *G = "Gravity";
	c->add_option("--gravity", a.gravity, "Local gravity in m/s2 (measured or from a survey)")
	    ->group(G);
	c->add_option(
	     "--latitude", a.latitude,
	     "Geodetic latitude in degrees: local gravity from the WGS 84 normal-gravity formula")
	    ->group(G);
	c->add_option("--height", a.grav.height_m, "Ellipsoidal height in m, with --latitude")
	    ->group(G)
	    ->capture_default_str();
}

struct DetectArgs {
	DetectOptions d;
	std::string noise = "datasheet";
	DetectOptions resolved() const
	{
		DetectOptions o = d;
		if (noise == "datasheet")
			o.noise = NoiseReference::Datasheet;
		else if (noise == "rest")
			o.noise = NoiseReference::Rest;
		else
			throw UsageError("--noise must be datasheet or rest");
		return o;
	}
};

void add_detect_options(CLI::App *c, DetectArgs &a)
{
	const char *G = "Static-pose detector (all times in seconds)";
	c->add_option("--noise", a.noise,
	              "Noise anchor of the thresholds: datasheet (noise density from the ADIS16350 "
	              "data sheet) or rest (measured over the initial rest, see --rest)")
	    ->group(G)
	    ->capture_default_str();
	c->add_option("--rest", a.d.rest_s, "Length of the initial rest used by --noise rest")
	    ->group(G)
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	c->add_option("--window", a.d.window_s, "Moving-variance window")
	    ->group(G)
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	c->add_option("--static-factor", a.d.factor,
	              "Still when every axis' window standard deviation is at most this many times "
	              "the reference noise")
	    ->group(G)
	    ->capture_default_str();
	c->add_option("--min-dwell", a.d.min_dwell_s,
	              "Shortest pose kept, after trimming the edges")
	    ->group(G)
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	c->add_option("--edge", a.d.edge_s, "Trimmed from both ends of each still run (settling)")
	    ->group(G)
	    ->capture_default_str()
	    ->check(CLI::NonNegativeNumber);
	c->add_option("--drift-sigma", a.d.drift_sigma,
	              "Reject a pose whose first and last thirds differ by more sigmas")
	    ->group(G)
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	c->add_option(
	     "--rotation-threshold", a.d.rotation_dps,
	     "A still run whose mean gyro rate exceeds this (deg/s) is a rotation-plate segment")
	    ->group(G)
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
}

struct Loaded {
	std::vector<Series> series;
	std::vector<Detection> dets;
	Gravity gravity;
	double target = 0;
};

Loaded load_and_detect(const std::vector<std::string> &inputs, InputArgs &ia, const DetectArgs &da)
{
	Loaded L;
	const InputOptions io = ia.resolved();
	const DetectOptions dopt = da.resolved();
	L.gravity = resolve_gravity(ia.gravity_options());
	for (const auto &p : inputs) {
		L.series.push_back(read_input(p, io));
		timing_mark("read");
		L.dets.push_back(detect(L.series.back(), dopt));
		timing_mark("detect");
	}
	for (size_t i = 1; i < L.series.size(); ++i)
		if (L.series[i].accel_unit != L.series[0].accel_unit)
			throw UsageError(
			    "all inputs of one fit must have the same accelerometer unit");
	L.target = gravity_in_unit(L.gravity.mps2, L.series[0].accel_unit);
	return L;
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
			                 tok + "')");
		}
	}
	return v;
}

TriadCalibration triad_from_fit(const FitResult &f, const char *model, const char *unit, size_t n,
                                double gravity)
{
	TriadCalibration t;
	t.model = model;
	t.input_unit = t.output_unit = unit;
	t.p = f.p;
	t.cov = f.cov;
	t.sigma = f.sigma;
	t.sigma_jackknife = f.sigma_jackknife;
	t.poses = static_cast<int>(n);
	t.iterations = f.iterations;
	t.rms_residual = f.rms_residual;
	t.gravity = gravity;
	t.converged = f.converged;
	return t;
}

// ---- mpcal fit

struct FitArgs {
	std::vector<std::string> inputs;
	InputArgs ia;
	DetectArgs da;
	std::string output, history, method = "eq10", loss = "l2", exclude, serial, gyro_history;
	double loss_scale = 0, max_sigma = 5e-3, outlier_sigma = 4.0;
	int max_iter = 50;
	size_t min_poses = 12;
	bool gauss_newton = false, no_jackknife = false, compare = false, gyro = false,
	     gyro_only = false, quiet = false;
	std::vector<double> plate_rates;
};

int run_fit(FitArgs &a)
{
	if (a.method != "eq10" && a.method != "six-position" && a.method != "linear")
		throw UsageError("--method must be eq10, six-position or linear");
	if (a.method != "eq10" && !a.output.empty())
		throw UsageError("-o writes an eq10 calibration; --method " + a.method +
		                 " is for comparison and prints only");
	if (a.method == "eq10" && a.output.empty())
		throw UsageError("give the calibration file to write with -o CALIB.json");
	Loaded L = load_and_detect(a.inputs, a.ia, a.da);
	std::ostream &o = std::cout;
	const std::string unit = unit_name(L.series[0].accel_unit);
	if (L.gravity.assumed)
		std::cerr
		    << "mpcal: warning: no --gravity or --latitude given: using standard gravity; "
		       "local gravity differs by up to 0.3 %, which the scale factors absorb\n";
	if (!a.quiet)
		for (size_t i = 0; i < L.series.size(); ++i)
			o << L.series[i].source << ": " << L.dets[i].kept_static()
			  << " static poses"
			  << (L.series[i].has_gyro()
			          ? ", " + std::to_string(L.dets[i].kept_rotation()) +
			                " rotation segments"
			          : "")
			  << " (" << L.series[i].size() << " samples at " << L.series[i].rate_hz
			  << " Hz)\n";

	AccelCalOptions ao;
	ao.min_poses = a.min_poses;
	ao.exclude = parse_index_list(a.exclude);
	ao.fit.levenberg = !a.gauss_newton;
	ao.fit.jackknife = !a.no_jackknife;
	ao.fit.max_iterations = a.max_iter;
	ao.fit.max_sigma = a.max_sigma;
	ao.fit.outlier_sigma = a.outlier_sigma;
	ao.fit.loss_scale = a.loss_scale;
	ao.fit.g_scale = L.target;
	if (a.loss == "l2")
		ao.fit.loss = Loss::L2;
	else if (a.loss == "huber")
		ao.fit.loss = Loss::Huber;
	else if (a.loss == "cauchy")
		ao.fit.loss = Loss::Cauchy;
	else
		throw UsageError("--loss must be l2, huber or cauchy");

	if (a.method != "eq10") {
		std::vector<Observation> obs = static_observations(L.dets, L.target, nullptr);
		const SixPositionResult sp = six_position(obs, L.target);
		print_six_position(o, sp, unit);
		return kExitOk;
	}

	if (a.gyro_only) {
		a.gyro = true;
		if (a.compare || !a.history.empty())
			throw UsageError(
			    "--gyro-only fits no accelerometer: --compare and --history are "
			    "for the accelerometer fit (--gyro-history is the gyro's)");
	}
	AccelCalResult acc;
	if (!a.gyro_only) {
		try {
			acc = calibrate_accelerometer(L.dets, L.target, unit.c_str(), ao);
		} catch (const FitError &e) {
			if (!a.gyro)
				throw;
			// a plate session alone rarely has the poses the accelerometer needs
			throw FitError(
			    std::string(e.what()) +
			    "; to calibrate only the gyro from a rotation-plate session, use "
			    "--gyro-only");
		}
	}
	timing_mark("fit");
	std::ostringstream what;
	what.precision(7);
	what << L.gravity.source;
	if (!a.gyro_only)
		print_fit(o,
		          "Accelerometer calibration, eq. 10 (" + std::to_string(acc.obs.size()) +
		              " poses)",
		          acc.fit, acc.obs, unit, L.target, what.str());
	else
		o << "\n(--gyro-only: no accelerometer fit; the file holds the gyroscope only)\n";
	if (a.compare) {
		try {
			print_six_position(o, six_position(acc.obs, L.target), unit);
		} catch (const FitError &e) {
			o << "\n(--compare: " << e.what() << ")\n";
		}
	}
	if (!a.history.empty())
		write_history_csv(a.history, acc.fit);

	CalibrationFile cf;
	cf.created = iso8601_now();
	cf.sensor = {{"model", "ADIS16350"}};
	if (!a.serial.empty())
		cf.sensor["serial"] = a.serial;
	cf.sensor["sources"] = a.inputs;
	cf.sensor["sample_rate_hz"] = L.series[0].rate_hz;
	if (L.series[0].accel_counts.active)
		cf.sensor["accel_counts"] = {{"lsb", L.series[0].accel_counts.lsb},
		                             {"offset", L.series[0].accel_counts.offset},
		                             {"unit", unit}};
	double tmin = INFINITY, tmax = -INFINITY;
	for (size_t i = 0; i < acc.obs.size(); ++i) {
		const Interval &iv = L.dets[acc.refs[i].input].intervals[acc.refs[i].interval];
		if (std::isfinite(iv.temp_mean)) {
			tmin = std::min(tmin, iv.temp_mean);
			tmax = std::max(tmax, iv.temp_mean);
		}
	}
	if (std::isfinite(tmin))
		cf.sensor["temperature_c"] = {{"min", tmin}, {"max", tmax}};
	if (!a.gyro_only)
		cf.accelerometer =
		    triad_from_fit(acc.fit, "eq10", unit.c_str(), acc.obs.size(), L.gravity.mps2);

	int rc = kExitOk;
	if (!a.gyro_only && !acc.fit.converged) {
		std::cerr << "mpcal: the accelerometer fit did not converge in "
		          << acc.fit.iterations << " iterations: not writing " << a.output << "\n";
		return kExitUntrusted;
	}
	if (a.gyro) {
		GyroCalOptions go;
		go.fit = ao.fit;
		go.plate_rates = a.plate_rates;
		// the Earth rate's vertical component is in every segment and rest
		go.latitude_deg = a.ia.gravity_options().latitude_deg;
		go.unit = L.series[0].gyro_unit;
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
		  << gr.static_bias[0] << ", " << gr.static_bias[1] << ", " << gr.static_bias[2]
		  << ") " << gu << "\n";
		if (gr.static_poses_other_inputs)
			o << "  gyro: " << gr.static_poses_other_inputs
			  << " static poses of inputs without plate segments not used for the gyro "
			     "bias\n";
		if (go.latitude_deg)
			o << "  Earth rate, vertical component: " << gr.earth_rate_up << " " << gu
			  << " (latitude " << *go.latitude_deg
			  << " deg), in every segment and rest\n";
		else
			o << "  Earth rate not modelled (no --latitude): up to 0.0042 deg/s in "
			     "every "
			     "segment and rest\n";
		print_fit(o,
		          "Gyroscope calibration, eq. 1 in the eq. 10 form, eq. 12 (" +
		              std::to_string(gr.obs.size()) + " plate segments)",
		          gr.fit, gr.obs, gu, gr.obs.empty() ? 0 : gr.obs[0].target,
		          "known plate rate");
		if (!a.gyro_history.empty())
			write_history_csv(a.gyro_history, gr.fit);
		if (!gr.fit.converged) {
			std::cerr << "mpcal: the gyro fit did not converge: not writing "
			          << a.output << "\n";
			return kExitUntrusted;
		}
		cf.gyroscope =
		    triad_from_fit(gr.fit, "eq1", gu.c_str(), gr.obs.size(), L.gravity.mps2);
		cf.sensor["gyro_plate_rates_dps"] = a.plate_rates;
		cf.sensor["gyro_static_poses"] = gr.static_poses;
	}
	write_calibration(a.output, cf);
	o << "\nwrote " << a.output << "\n";
	timing_mark("output");
	return rc;
}

// ---- mpcal detect

struct DetectCmdArgs {
	std::string input;
	InputArgs ia;
	DetectArgs da;
};

int run_detect(DetectCmdArgs &a)
{
	Loaded L = load_and_detect({a.input}, a.ia, a.da);
	print_detection(std::cout, L.series[0], L.dets[0], L.target);
	return kExitOk;
}

// ---- mpcal apply

struct ApplyArgs {
	std::string calib, input, output;
	InputArgs ia;
};

int run_apply(ApplyArgs &a)
{
	const CalibrationFile c = read_calibration(a.calib);
	Series s = read_input(a.input, a.ia.resolved());
	check_units(c, s);
	apply_calibration(c, s);
	write_series_csv(a.output, s);
	if (a.output != "-")
		std::cerr << "mpcal: calibrated " << s.size() << " samples -> " << a.output << "\n";
	return kExitOk;
}

// ---- mpcal check

struct CheckArgs {
	double bias_stability = NAN;
	std::string calib, input;
	InputArgs ia;
	DetectArgs da;
};

int run_check(CheckArgs &a)
{
	const CalibrationFile c = read_calibration(a.calib);
	if (!c.accelerometer)
		throw InputError(a.calib + ": has no accelerometer calibration to check");
	InputOptions io = a.ia.resolved();
	io.keep_calibrated = true; // a stream adisd calibrated is checked as it is
	Series s = read_input(a.input, io);
	check_units(c, s);
	if (s.accel_calibrated)
		std::cout << a.input << ": already calibrated by adisd; checking it as recorded\n";
	else
		apply_calibration(c, s);
	GravityOptions go = a.ia.gravity_options();
	Gravity g =
	    (go.gravity_mps2 || go.latitude_deg)
	        ? resolve_gravity(go)
	        : Gravity{c.accelerometer->gravity, "the calibration file's gravity", false};
	const double target = gravity_in_unit(g.mps2, s.accel_unit);
	const Detection d = detect(s, a.da.resolved());
	std::cout << a.input << " calibrated with " << a.calib << ": static-pose norms against "
	          << target << " " << unit_name(s.accel_unit) << " (" << g.source << ")\n";
	const double bs =
	    std::isfinite(a.bias_stability)
	        ? a.bias_stability
	        : ADIS_ACCEL_BIAS_STABILITY_G * (s.accel_unit == AccelUnit::G ? 1.0 : 9.80665);
	const CheckResult r = check_session(c, s, d, target, bs, std::cout);
	std::cout << "  " << r.poses << " poses: mean |f|-g " << r.mean_error << ", RMS "
	          << r.rms_error << " " << unit_name(s.accel_unit) << "; expected from noise "
	          << r.expected_rms << "; chi2/pose " << r.chi2_per_pose << " -> "
	          << (r.consistent ? "consistent with the noise" : "NOT consistent with the noise")
	          << "\n";
	return r.consistent ? kExitOk : kExitUntrusted;
}

} // namespace

void register_commands(CLI::App &app, CommandSet &cmds)
{
	app.require_subcommand(1);
	app.set_version_flag("--version", "mpcal 0.1.0");
	app.footer("Run 'mpcal COMMAND --help' for the options of each command.");

	auto fa = std::make_shared<FitArgs>();
	CLI::App *fit = app.add_subcommand("fit", "Detect static poses and fit the eq. 10 "
	                                          "accelerometer model (and the gyro with --gyro)");
	fit->description(
	    "Detects the static poses of every INPUT (text/CSV, adisd recording or candump log),\n"
	    "checks the declared unit and the pose geometry, fits the 9 parameters of eq. 10 by\n"
	    "Levenberg-Marquardt on the pose means weighted by their standard errors, prints a\n"
	    "table like Table 1 of the paper (value, variance, sigma, jackknife sigma) with the "
	    "fit\n"
	    "statistics, and writes the calibration JSON file.");
	fit->add_option("inputs", fa->inputs, "Session files")->required();
	fit->add_option("-o,--output", fa->output, "Calibration file to write (JSON)");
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
	fit->add_option("--min-poses", fa->min_poses, "Fewest static poses accepted (at least 9)")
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
	fit->add_option("--exclude-pose", fa->exclude,
	                "Leave out poses by number, e.g. 3,17 (numbers as printed)")
	    ->group(F);
	fit->add_flag("--no-jackknife", fa->no_jackknife, "Skip the leave-one-pose-out refits")
	    ->group(F);
	fit->add_option("--history", fa->history,
	                "Write the parameters of every iteration as CSV (the paper's Fig. 7/8)")
	    ->group(F);
	fit->add_option("--serial", fa->serial, "Sensor serial number to record in the file")
	    ->group(F);
	fit->add_flag("-q,--quiet", fa->quiet, "Less output")->group(F);
	const char *Gy = "Gyroscope (rotation plate, eq. 12)";
	fit->add_flag("--gyro", fa->gyro,
	              "Also fit the gyro: rotation-plate segments at a known rate, bias from the "
	              "static poses")
	    ->group(Gy);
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
	fit->callback([fa, &cmds] { cmds.run = [fa] { return run_fit(*fa); }; });

	auto da = std::make_shared<DetectCmdArgs>();
	CLI::App *det = app.add_subcommand(
	    "detect", "List every still interval found, kept or rejected, with the reason");
	det->add_option("input", da->input, "Session file")->required();
	add_input_options(det, da->ia);
	add_gravity_options(det, da->ia);
	add_detect_options(det, da->da);
	det->callback([da, &cmds] { cmds.run = [da] { return run_detect(*da); }; });

	auto aa = std::make_shared<ApplyArgs>();
	CLI::App *ap = app.add_subcommand(
	    "apply", "Calibrate a session with a calibration file, f = M^-1 (l - b)");
	ap->description(
	    "Reads CALIB (mpcal-calibration version 1), checks that INPUT is declared in the\n"
	    "file's input units and plausible for them, and writes the calibrated samples\n"
	    "as CSV (t,ax,ay,az[,gx,gy,gz][,temp]) to OUTPUT ('-' for stdout).");
	ap->add_option("calib", aa->calib, "Calibration JSON")->required();
	ap->add_option("input", aa->input, "Session file")->required();
	ap->add_option("-o,--output", aa->output, "Output CSV ('-' = stdout)")->required();
	add_input_options(ap, aa->ia);
	ap->callback([aa, &cmds] { cmds.run = [aa] { return run_apply(*aa); }; });

	auto ca = std::make_shared<CheckArgs>();
	CLI::App *ck = app.add_subcommand(
	    "check", "Check a session's static norms against gravity after calibration");
	ck->add_option("calib", ca->calib, "Calibration JSON")->required();
	ck->add_option("input", ca->input, "Session file")->required();
	add_input_options(ck, ca->ia);
	add_gravity_options(ck, ca->ia);
	add_detect_options(ck, ca->da);
	ck->add_option(
	    "--bias-stability", ca->bias_stability,
	    "In-run bias stability per axis in the input unit, added to each pose's expected "
	    "spread (default: the data sheet's 0.7 mg)");
	ck->callback([ca, &cmds] { cmds.run = [ca] { return run_check(*ca); }; });

	register_capture(app, cmds);
	register_kf(app, cmds);
}

} // namespace mpcal
