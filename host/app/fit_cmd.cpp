// mpcal fit: read the inputs, detect their static poses, fit the accelerometer
// (eq. 10-11) and the gyroscope (eq. 12), print the Table 1 report and save the
// calibration. The numerics are in core/calibrate and core/fit, the file in
// core/calibration; this is the order of the steps and what the user sees.
#include "app/commands.hpp"

#include "core/calibrate.hpp"
#include "core/calibration.hpp"
#include "core/errors.hpp"
#include "core/quote.hpp"
#include "core/report.hpp"

#include <cmath>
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
	double loss_scale = 0, max_sigma = 5e-3, outlier_sigma = 4.0;
	int max_iter = 50;
	size_t min_poses = 12;
	bool gauss_newton = false, no_jackknife = false, compare = false, gyro = false,
	     gyro_only = false, quiet = false;
	std::vector<double> plate_rates;
};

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
		  << " (" << L.series[i].size() << " samples at " << L.series[i].rate_hz << " Hz"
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

void print_accelerometer(std::ostream &o, const FitArgs &a, const Loaded &L,
                         const AccelCalResult &acc, const std::string &unit)
{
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
}

GyroCalResult fit_gyroscope(const FitArgs &a, const Loaded &L, const FitOptions &fit,
                            std::ostream &o)
{
	GyroCalOptions go;
	go.fit = fit;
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
	          gr.fit, gr.obs, gu, gr.obs.empty() ? 0 : gr.obs[0].target, "known plate rate");
	if (!a.gyro_history.empty())
		write_history_csv(a.gyro_history, gr.fit);
	return gr;
}

int run_fit(FitArgs &a)
{
	if (a.method != "eq10" && a.method != "six-position" && a.method != "linear")
		throw UsageError("--method must be eq10, six-position or linear");
	if (a.method != "eq10" && !a.output.empty())
		throw UsageError("-o writes an eq10 calibration; --method " + a.method +
		                 " is for comparison and prints only");
	if (a.method == "eq10" && a.output.empty())
		throw UsageError("give the calibration file to write with -o CALIB.json");
	const Loaded L = load_and_detect(a.inputs, a.ia, a.da);
	std::ostream &o = std::cout;
	const std::string unit = unit_name(L.series[0].accel_unit);
	if (L.gravity.assumed)
		std::cerr
		    << "mpcal: warning: no --gravity or --latitude given: using standard gravity; "
		       "local gravity differs by up to 0.3 %, which the scale factors absorb\n";
	if (!a.quiet)
		print_inputs(o, L);
	const AccelCalOptions ao = accel_options(a, L.target);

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

	AccelCalResult acc;
	if (!a.gyro_only)
		acc = fit_accelerometer(a, L, ao, unit);
	timing_mark("fit");
	print_accelerometer(o, a, L, acc, unit);
	if (!a.history.empty())
		write_history_csv(a.history, acc.fit);
	if (!a.gyro_only && !acc.fit.converged) {
		std::cerr << "mpcal: the accelerometer fit did not converge in "
		          << acc.fit.iterations << " iterations: not writing " << a.output << "\n";
		return kExitUntrusted;
	}

	std::optional<GyroCalResult> gyro;
	if (a.gyro) {
		gyro = fit_gyroscope(a, L, ao.fit, o);
		if (!gyro->fit.converged) {
			std::cerr << "mpcal: the gyro fit did not converge: not writing "
			          << a.output << "\n";
			return kExitUntrusted;
		}
	}

	FitSession session;
	session.sources = a.inputs;
	session.serial = a.serial;
	session.series = &L.series;
	session.detections = &L.dets;
	session.gravity_mps2 = L.gravity.mps2;
	const Calibration cal = Calibration::from_fit(session, a.gyro_only ? nullptr : &acc,
	                                              gyro ? &*gyro : nullptr, a.plate_rates);
	cal.save(a.output);
	o << "\nwrote " << a.output << "\n";
	timing_mark("output");
	return kExitOk;
}

} // namespace

void register_fit(CLI::App &app, CommandSet &cmds)
{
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
}

} // namespace mpcal
