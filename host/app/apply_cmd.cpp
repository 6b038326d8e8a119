// mpcal apply and mpcal check: a calibration file used on a session, to write the
// calibrated samples or to compare its static norms with gravity.
#include "app/commands.hpp"

#include "core/calibration.hpp"
#include "core/check.hpp"
#include "core/errors.hpp"
#include "core/report.hpp"

#include "mpcal/adis16350_regs.h"
#include "mpcal/physics.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <utility>

namespace mpcal
{

namespace
{

struct ApplyArgs {
	std::string calib, input, output;
	InputArgs ia;
};

// The file's triads in the session's units: any unit of the grammar applies to a
// session in any other (as adisd converts the file to its own on load).
Calibration in_session_units(const Calibration &file, const Series &s, const std::string &name)
{
	const Calibration c = file.in_units(s.accel_unit, s.gyro_unit);
	if (file.accelerometer && file.accelerometer->input_unit != c.accelerometer->input_unit)
		std::cerr << "mpcal: " << name << ": accelerometer in "
		          << file.accelerometer->input_unit << ", converted to "
		          << c.accelerometer->input_unit << " (the session's unit)\n";
	if (file.gyroscope && s.has_gyro() && file.gyroscope->input_unit != c.gyroscope->input_unit)
		std::cerr << "mpcal: " << name << ": gyroscope in " << file.gyroscope->input_unit
		          << ", converted to " << c.gyroscope->input_unit
		          << " (the session's unit)\n";
	return c;
}

// mpcal check's in-run bias stability (input unit) and where it came from: the option;
// else the data sheet's when the file says the sensor is an ADIS16350 (its bias also
// moves between sessions, which a fit's scatter does not show); else the
// calibration's own figure, its poses' scatter beyond their noise; else none.
std::pair<double, std::string> bias_stability(double given, const Calibration &c, AccelUnit u)
{
	char b[200];
	if (std::isfinite(given)) {
		std::snprintf(b, sizeof b, "--bias-stability %.3g %s", given, unit_name(u));
		return {given, b};
	}
	const bool adis = c.sensor.contains("model") && c.sensor["model"].is_string() &&
	                  c.sensor["model"].get<std::string>() == "ADIS16350";
	if (adis) {
		const double v = ADIS_ACCEL_BIAS_STABILITY_G *
		                 (u == AccelUnit::G ? 1.0 : MPCAL_STANDARD_GRAVITY_MPS2);
		std::snprintf(b, sizeof b, "%.3g %s, the ADIS16350 data sheet's (sensor.model)", v,
		              unit_name(u));
		return {v, b};
	}
	const double fig = c.accelerometer->bias_stability;
	if (std::isfinite(fig)) {
		std::snprintf(
		    b, sizeof b,
		    "%.3g %s, the calibration's fit.bias_stability (its poses' scatter "
		    "beyond their noise; a bias that moved between the sessions is not in "
		    "it: give --bias-stability)",
		    fig, unit_name(u));
		return {fig, b};
	}
	return {0.0, "none: the file has no fit.bias_stability and names no sensor with a data "
	             "sheet figure (give --bias-stability)"};
}

int run_apply(ApplyArgs &a)
{
	const Calibration file = Calibration::load(a.calib);
	Series s = read_session(a.input, a.ia.resolved());
	const Calibration c = in_session_units(file, s, a.calib);
	c.check_units(s);
	c.apply(s);
	write_series_csv(a.output, s);
	if (a.output != "-")
		std::cerr << "mpcal: calibrated " << s.size() << " samples -> " << a.output << "\n";
	return kExitOk;
}

struct CheckArgs {
	double bias_stability = NAN;
	bool gyro = false;
	std::string calib, input;
	InputArgs ia;
	DetectArgs da;
};

int run_check(CheckArgs &a)
{
	const Calibration file = Calibration::load(a.calib);
	if (!file.accelerometer)
		throw InputError(a.calib + ": has no accelerometer calibration to check");
	InputOptions io = a.ia.resolved();
	io.keep_calibrated = true; // a stream adisd calibrated is checked as it is
	Series s = read_session(a.input, io);
	const Calibration c = in_session_units(file, s, a.calib);
	c.check_units(s);
	if (s.accel_calibrated) {
		std::cout << a.input << ": already calibrated by adisd; checking it as recorded\n";
		c.check_temperature_range(s); // adisd flags these samples; the check refuses
	} else
		c.apply(s);
	GravityOptions go = a.ia.gravity_options();
	Gravity g =
	    (go.gravity_mps2 || go.latitude_deg)
	        ? resolve_gravity(go)
	        : Gravity{c.accelerometer->gravity, "the calibration file's gravity", false};
	const double target = gravity_in_unit(g.mps2, s.accel_unit);
	const Detection d = detect(s, a.da.resolved());
	std::cout << a.input << " calibrated with " << a.calib << ": static-pose norms against "
	          << target << " " << unit_name(s.accel_unit) << " (" << g.source << ")\n";
	const auto [bs, bs_source] = bias_stability(a.bias_stability, c, s.accel_unit);
	std::cout << "  in-run bias stability: " << bs_source << "\n";
	const CheckResult r = check_session(c, s, d, target, bs, std::cout);
	std::cout << "  " << r.poses << " poses: mean |f|-g " << r.mean_error << ", RMS "
	          << r.rms_error << " " << unit_name(s.accel_unit) << "; expected from noise "
	          << r.expected_rms << "; chi2/pose " << r.chi2_per_pose << " -> "
	          << (r.consistent ? "consistent with the noise" : "NOT consistent with the noise")
	          << "\n";
	bool gyro_ok = true;
	if (a.gyro && !(c.gyroscope && s.has_gyro()))
		throw UsageError("--gyro: the calibration has no gyroscope or the session no gyro "
		                 "columns");
	if (a.gyro) {
		const bool adis = c.sensor.contains("model") && c.sensor["model"].is_string() &&
		                  c.sensor["model"].get<std::string>() == "ADIS16350";
		const double to_unit = s.gyro_unit == GyroUnit::RADPS ? M_PI / 180.0 : 1.0;
		const double gbs = adis ? ADIS_GYRO_BIAS_STABILITY_DPS * to_unit : 0.0;
		const double earth = MPCAL_EARTH_RATE_RADPS * 180.0 / M_PI * to_unit;
		const CheckResult gr = check_gyro_rest(c, s, d, gbs, earth, std::cout);
		if (gr.poses) {
			gyro_ok = gr.consistent;
			std::cout << "  gyro at rest, " << gr.poses << " poses: mean "
			          << gr.mean_error << ", RMS " << gr.rms_error << " "
			          << unit_name(s.gyro_unit) << "; expected " << gr.expected_rms
			          << (adis ? " (with the ADIS16350's bias stability"
			                   : " (no bias stability: the sensor is not an ADIS16350")
			          << " and the Earth rate); chi2/pose " << gr.chi2_per_pose
			          << " -> "
			          << (gr.consistent ? "consistent with the noise"
			                            : "NOT consistent with the noise")
			          << "\n";
		}
	}
	return r.consistent && gyro_ok ? kExitOk : kExitUntrusted;
}

} // namespace

void register_apply(CLI::App &app, CommandSet &cmds)
{
	auto aa = std::make_shared<ApplyArgs>();
	CLI::App *ap = app.add_subcommand(
	    "apply", "Calibrate a session with a calibration file, f = M^-1 (l - b)");
	ap->description(
	    "Reads CALIB (mpcal-calibration version 1), converts it to the units INPUT is\n"
	    "declared in (g or m/s2, deg/s or rad/s), checks that INPUT is plausible for\n"
	    "them, and writes the calibrated samples in those units as CSV\n"
	    "(t,ax,ay,az[,gx,gy,gz][,temp]) to OUTPUT ('-' for stdout).");
	if (!cmds.wants("apply"))
		return;
	ap->add_option("calib", aa->calib, "Calibration JSON")->required();
	ap->add_option("input", aa->input, "Session file")->required();
	ap->add_option("-o,--output", aa->output, "Output CSV ('-' = stdout)")->required();
	add_input_options(ap, aa->ia);
	ap->callback([aa, &cmds] { cmds.run = [aa] { return run_apply(*aa); }; });
}

void register_check(CLI::App &app, CommandSet &cmds)
{
	auto ca = std::make_shared<CheckArgs>();
	CLI::App *ck = app.add_subcommand(
	    "check", "Check a session's static norms against gravity after calibration");
	if (!cmds.wants("check"))
		return;
	ck->add_option("calib", ca->calib, "Calibration JSON")->required();
	ck->add_option("input", ca->input, "Session file")->required();
	add_input_options(ck, ca->ia);
	add_gravity_options(ck, ca->ia);
	add_detect_options(ck, ca->da);
	ck->add_option(
	    "--bias-stability", ca->bias_stability,
	    "In-run bias stability per axis in the input unit, added to each pose's expected "
	    "spread (default: the ADIS16350 data sheet's 0.7 mg when the file's sensor.model "
	    "is ADIS16350, else the calibration's fit.bias_stability, else none)");
	ck->add_flag("--gyro", ca->gyro,
	             "Also check the calibrated gyro at rest: every static pose's mean rate "
	             "against zero within its noise, the gyro bias stability (the data sheet's "
	             "for an ADIS16350), the Earth rate and the calibration's bias uncertainty");
	ck->callback([ca, &cmds] { cmds.run = [ca] { return run_check(*ca); }; });
}

} // namespace mpcal
