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
#include <iostream>
#include <memory>

namespace mpcal
{

namespace
{

struct ApplyArgs {
	std::string calib, input, output;
	InputArgs ia;
};

int run_apply(ApplyArgs &a)
{
	const Calibration c = Calibration::load(a.calib);
	Series s = read_session(a.input, a.ia.resolved());
	c.check_units(s);
	c.apply(s);
	write_series_csv(a.output, s);
	if (a.output != "-")
		std::cerr << "mpcal: calibrated " << s.size() << " samples -> " << a.output << "\n";
	return kExitOk;
}

struct CheckArgs {
	double bias_stability = NAN;
	std::string calib, input;
	InputArgs ia;
	DetectArgs da;
};

int run_check(CheckArgs &a)
{
	const Calibration c = Calibration::load(a.calib);
	if (!c.accelerometer)
		throw InputError(a.calib + ": has no accelerometer calibration to check");
	InputOptions io = a.ia.resolved();
	io.keep_calibrated = true; // a stream adisd calibrated is checked as it is
	Series s = read_session(a.input, io);
	c.check_units(s);
	if (s.accel_calibrated)
		std::cout << a.input << ": already calibrated by adisd; checking it as recorded\n";
	else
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
	const double bs =
	    std::isfinite(a.bias_stability)
	        ? a.bias_stability
	        : ADIS_ACCEL_BIAS_STABILITY_G *
	              (s.accel_unit == AccelUnit::G ? 1.0 : MPCAL_STANDARD_GRAVITY_MPS2);
	const CheckResult r = check_session(c, s, d, target, bs, std::cout);
	std::cout << "  " << r.poses << " poses: mean |f|-g " << r.mean_error << ", RMS "
	          << r.rms_error << " " << unit_name(s.accel_unit) << "; expected from noise "
	          << r.expected_rms << "; chi2/pose " << r.chi2_per_pose << " -> "
	          << (r.consistent ? "consistent with the noise" : "NOT consistent with the noise")
	          << "\n";
	return r.consistent ? kExitOk : kExitUntrusted;
}

} // namespace

void register_apply(CLI::App &app, CommandSet &cmds)
{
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
}

void register_check(CLI::App &app, CommandSet &cmds)
{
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
}

} // namespace mpcal
