#include "app/commands.hpp"

#include "core/errors.hpp"
#include "core/report.hpp"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <sys/resource.h>

namespace mpcal
{

namespace
{

struct Timing {
	const bool on = std::getenv("MPCAL_TIMING") != nullptr;
	struct Mark {
		const char *phase;
		std::chrono::steady_clock::time_point at;
		long minor_faults; // the kernel's time in a short run is mostly these
	};
	std::vector<Mark> marks;
};

long minor_faults()
{
	rusage u{};
	getrusage(RUSAGE_SELF, &u);
	return u.ru_minflt;
}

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
		t.marks.push_back({phase, std::chrono::steady_clock::now(), minor_faults()});
}

void timing_report()
{
	const Timing &t = timing();
	if (!t.on || t.marks.size() < 2)
		return;
	std::fprintf(stderr, "mpcal timing (ms, page faults):");
	for (size_t i = 1; i < t.marks.size(); ++i)
		std::fprintf(
		    stderr, " %s %.3f %ld", t.marks[i].phase,
		    std::chrono::duration<double, std::milli>(t.marks[i].at - t.marks[i - 1].at)
		        .count(),
		    t.marks[i].minor_faults - t.marks[i - 1].minor_faults);
	std::fprintf(
	    stderr, " total %.3f %ld (%ld before the first phase)\n",
	    std::chrono::duration<double, std::milli>(t.marks.back().at - t.marks.front().at)
	        .count(),
	    t.marks.back().minor_faults - t.marks.front().minor_faults,
	    t.marks.front().minor_faults);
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

InputOptions InputArgs::resolved()
{
	InputOptions o = in;
	o.format = parse_format(format);
	o.text.time_unit_given = time_unit != "auto";
	if (time_unit == "auto" || time_unit == "s")
		o.text.time_scale = 1.0;
	else if (time_unit == "ms")
		o.text.time_scale = 1e-3;
	else if (time_unit == "us")
		o.text.time_scale = 1e-6;
	else if (time_unit == "ns")
		o.text.time_scale = 1e-9;
	else
		throw UsageError("--time-unit must be auto, s, ms, us or ns");
	if (std::isfinite(accel_lsb))
		o.units.accel_lsb = accel_lsb;
	if (std::isfinite(gyro_lsb))
		o.units.gyro_lsb = gyro_lsb;
	resolve_units(o.units); // validate early, before reading anything
	return o;
}

GravityOptions InputArgs::gravity_options() const
{
	GravityOptions g = grav;
	if (std::isfinite(gravity))
		g.gravity_mps2 = gravity;
	if (std::isfinite(latitude))
		g.latitude_deg = latitude;
	return g;
}

void add_input_options(CLI::App *c, InputArgs &a, bool gyro)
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
	c->add_option(
	     "--time-unit", a.time_unit,
	     "Unit of the text time column: s, ms, us, ns, or auto (the unit the header "
	     "names: ROS's ns, Xsens' SampleTimeFine ticks of 100 us, 'time_ms'...; else s)")
	    ->group(G)
	    ->capture_default_str();
	c->add_flag("--skip-bad-lines", a.in.text.skip_bad_lines,
	            "Drop malformed text lines (counted) instead of failing")
	    ->group(G);
	add_strict_option(c, a.in);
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

void add_strict_option(CLI::App *c, InputOptions &o)
{
	c->add_flag("--strict", o.strict,
	            "Refuse a recording or candump log at its first damage (a torn or cut line, "
	            "a record whose checksum fails, a sample with a frame lost) instead of "
	            "skipping it and reporting what was lost")
	    ->group("Input");
}

Series read_session(const std::string &path, const InputOptions &o)
{
	Series s = read_input(path, o);
	print_damage(std::cerr, s);
	return s;
}

void add_pair_options(CLI::App *c, InputArgs &a)
{
	c->add_option("--accel-file", a.accel_file,
	              "imu_tk's two-file layout: the accelerometer's 't ax ay az' file (with "
	              "--gyro-file, the gyroscope's 't gx gy gz' of the same samples)")
	    ->group("Input");
	c->add_option("--gyro-file", a.gyro_file,
	              "imu_tk's two-file layout: the gyroscope's file (with --accel-file)")
	    ->group("Input");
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

DetectOptions DetectArgs::resolved() const
{
	DetectOptions o = d;
	if (noise == "auto")
		o.noise = NoiseReference::Auto;
	else if (noise == "datasheet")
		o.noise = NoiseReference::Datasheet;
	else if (noise == "rest")
		o.noise = NoiseReference::Rest;
	else
		throw UsageError("--noise must be auto, datasheet or rest");
	return o;
}

void add_detect_options(CLI::App *c, DetectArgs &a)
{
	const char *G = "Static-pose detector (all times in seconds)";
	c->add_option("--noise", a.noise,
	              "Noise anchor of the thresholds: auto (the densities given, else the "
	              "ADIS16350 data sheet for adisd's streams and recordings, else measured on "
	              "the initial rest when it is still, else on the quietest fifth of the first "
	              "20 s), datasheet (the ADIS16350's) or rest (the initial rest, see --rest)")
	    ->group(G)
	    ->capture_default_str();
	c->add_option(
	     "--accel-noise-density", a.d.accel_density,
	     "Accelerometer noise density in the input unit per sqrt(Hz) (e.g. g/sqrt(Hz)): "
	     "the anchor of the thresholds")
	    ->group(G)
	    ->check(CLI::PositiveNumber);
	c->add_option("--gyro-noise-density", a.d.gyro_density,
	              "Gyro noise density in the input unit per sqrt(Hz) (e.g. deg/s/sqrt(Hz))")
	    ->group(G)
	    ->check(CLI::PositiveNumber);
	c->add_option("--rest", a.d.rest_s,
	              "Length of the initial rest measured by --noise auto and rest")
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
	c->add_option("--rotation-threshold", a.d.rotation_dps,
	              "A still run whose mean gyro rate, less the gyro bias of the rests, exceeds "
	              "this (deg/s) is a rotation-plate segment")
	    ->group(G)
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
}

Loaded load_and_detect(const std::vector<std::string> &inputs, InputArgs &ia, const DetectArgs &da,
                       bool measure_rest_noise)
{
	Loaded L;
	InputOptions io = ia.resolved();
	io.measure_rest_noise = measure_rest_noise;
	const DetectOptions dopt = da.resolved();
	L.gravity = resolve_gravity(ia.gravity_options());
	if (ia.accel_file.empty() != ia.gyro_file.empty())
		throw UsageError("--accel-file and --gyro-file go together (imu_tk's two files)");
	if (inputs.empty() && ia.accel_file.empty())
		throw UsageError("give the session file(s), or --accel-file and --gyro-file");
	// Read and detected in one pass each: no input's samples are kept.
	auto add = [&](DetectedInput r) {
		print_damage(std::cerr, r.series);
		if (L.series.empty())
			L.rest_noise = std::move(r.rest_noise);
		io.measure_rest_noise = false; // the first input's rest only
		L.series.push_back(std::move(r.series));
		L.dets.push_back(std::move(r.detection));
		L.heads.push_back(std::move(r.head));
		timing_mark("read+detect");
	};
	for (const auto &p : inputs)
		add(detect_input(p, io, dopt));
	if (!ia.accel_file.empty())
		add(detect_input_pair(ia.accel_file, ia.gyro_file, io, dopt));
	for (size_t i = 1; i < L.series.size(); ++i)
		if (L.series[i].accel_unit != L.series[0].accel_unit)
			throw UsageError(
			    "all inputs of one fit must have the same accelerometer unit");
	L.target = gravity_in_unit(L.gravity.mps2, L.series[0].accel_unit);
	return L;
}

void register_commands(CLI::App &app, CommandSet &cmds)
{
	app.require_subcommand(1);
	app.set_version_flag("--version", "mpcal 0.1.0");
	app.footer("Run 'mpcal COMMAND --help' for the options of each command.");

	register_fit(app, cmds);
	register_detect(app, cmds);
	register_apply(app, cmds);
	register_check(app, cmds);
	register_capture(app, cmds);
	register_kf(app, cmds);
	register_noise(app, cmds);
}

std::unique_ptr<CLI::App> make_app(int argc, char **argv, CommandSet &cmds)
{
	const auto build = [&] {
		auto app = std::make_unique<CLI::App>(app_description(), "mpcal");
		register_commands(*app, cmds);
		return app;
	};
	// The command is the first word that is no option: mpcal's own options are flags.
	for (int i = 1; i < argc; ++i)
		if (argv[i][0] != '-') {
			cmds.only = argv[i];
			break;
		}
	std::unique_ptr<CLI::App> app = build();
	if (!cmds.only.empty()) {
		bool named = false;
		for (const CLI::App *c : app->get_subcommands([](CLI::App *) { return true; }))
			named = named || c->check_name(cmds.only);
		if (!named) { // not a command: CLI11 says so with everything registered
			cmds.only.clear();
			app = build();
		}
	}
	return app;
}

} // namespace mpcal
