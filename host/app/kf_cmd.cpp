// mpcal kf: the double-precision reference of the paper's static Kalman filter
// (host/kalman, eq. 13-15) run offline over a session; writes the series behind
// the paper's Figures 1-5 as CSV.
#include "app/commands.hpp"
#include "core/errors.hpp"
#include "core/input.hpp"
#include "core/user_file.hpp"
#include "kf_series.hpp"

extern "C" {
#include "mpcal/kf_defaults.h"
#include "mpcal/physics.h"
}

#include <cerrno>
#include <cmath>
#include <cstring>
#include <iostream>
#include <memory>
#include <sstream>

namespace mpcal
{

namespace
{

struct KfArgs {
	std::string input, output;
	InputOptions in;
	std::string format = "auto";
	double start_s = 0.0;
	size_t samples = 0;
	double bandwidth = 350.0, tau = 100.0;
	double r = NAN, q = NAN;
	double gravity_rest_s = KF_GRAVITY_REST_DEFAULT_S;
};

int run_kf(KfArgs &a)
{
	InputOptions o = a.in;
	o.format = parse_format(a.format);
	const Series s = read_session(a.input, o);
	const double to_mps2 = s.accel_unit == AccelUnit::G ? MPCAL_STANDARD_GRAVITY_MPS2 : 1.0;
	std::vector<Eigen::Vector3d> acc;
	for (size_t i = 0; i < s.size(); ++i) {
		if (s.t[i] - s.t[0] < a.start_s)
			continue;
		if (a.samples && acc.size() >= a.samples)
			break;
		acc.push_back(s.acc[i] * to_mps2);
	}
	if (acc.empty())
		throw InputError(a.input + ": no samples after --start " +
		                 std::to_string(a.start_s) + " s");
	const double dt = 1.0 / s.rate_hz;
	kf::KfConfig cfg = kf::datasheet_config(dt, a.bandwidth, a.tau);
	if (std::isfinite(a.r))
		cfg.r = a.r;
	if (std::isfinite(a.q))
		cfg.q = a.q;
	const auto level = static_cast<size_t>(std::llround(a.gravity_rest_s / dt));
	if (level >= acc.size())
		throw InputError(a.input + ": --gravity-rest " + std::to_string(a.gravity_rest_s) +
		                 " s is not shorter than the " + std::to_string(acc.size()) +
		                 " samples filtered");
	kf::KfSeries series;
	try {
		series = kf::run_kf_series(acc, dt, cfg, kf::KfForm::Full9, level);
	} catch (const std::invalid_argument &e) {
		throw UsageError(std::string("kf: ") + e.what());
	}
	if (a.output == "-") {
		kf::write_kf_series_csv(std::cout, series);
		std::cout.flush();
		if (!std::cout)
			throw Error(kExitIoErr, "stdout: write failed");
	} else {
		UniqueFile out = fopen_user_output(a.output);
		std::ostringstream text;
		kf::write_kf_series_csv(text, series);
		const std::string t = text.str();
		const bool ok = std::fwrite(t.data(), 1, t.size(), out.get()) == t.size();
		if (std::fclose(out.release()) != 0 || !ok)
			throw Error(kExitIoErr, a.output + ": write failed");
	}
	if (a.output != "-")
		std::cerr << "mpcal: kf over " << acc.size() << " samples (dt " << dt << " s, r "
		          << cfg.r << " (m/s2)^2, q " << cfg.q << " (m/s2)^2, gravity ("
		          << series.gravity[0] << ", " << series.gravity[1] << ", "
		          << series.gravity[2] << ") m/s2 removed after " << level
		          << " samples of rest) -> " << a.output << "\n";
	return kExitOk;
}

} // namespace

void register_kf(CLI::App &app, CommandSet &cmds)
{
	auto a = std::make_shared<KfArgs>();
	CLI::App *c = app.add_subcommand(
	    "kf",
	    "Run the paper's static Kalman filter (eq. 13-15, double reference) on a session");
	c->description(
	    "Filters the accelerometer samples of INPUT with the constant-acceleration\n"
	    "model of eq. 13-15 and writes raw and filtered acceleration, velocity and\n"
	    "position with the filter, and velocity and position without it (the paper's\n"
	    "Figures 1-5) as CSV in m/s2, m/s and m. Noise from the data sheet unless --r/--q.\n"
	    "As adisd does, the mean of the first --gravity-rest seconds (the initial rest) is\n"
	    "removed before integrating: velocity and position are the drift of a still unit.");
	if (!cmds.wants("kf"))
		return;
	c->add_option("input", a->input, "Session file (text, recording or candump log)")
	    ->required();
	c->add_option("-o,--output", a->output, "Output CSV ('-' = stdout)")->required();
	c->add_option("--format", a->format, "auto, text, candump, recording")
	    ->capture_default_str();
	add_strict_option(c, a->in);
	c->add_option("--columns", a->in.text.columns, "Text columns (see mpcal fit --help)");
	c->add_option("--rate", a->in.text.rate_hz, "Sample rate for text without a time column");
	c->add_option("--accel-unit", a->in.units.accel_unit, "g, m/s2 or counts")
	    ->capture_default_str();
	c->add_option("--accel-offset", a->in.units.accel_offset, "With counts: zero count");
	c->add_option("--start", a->start_s, "Skip the first S seconds")
	    ->check(CLI::NonNegativeNumber);
	c->add_option("--samples", a->samples,
	              "Filter at most N samples (the paper: 9000 and 500)");
	c->add_option("--bandwidth", a->bandwidth,
	              "Noise bandwidth for r = density^2 * bandwidth, Hz")
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	c->add_option("--tau", a->tau, "Bias-instability time for q, s")
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	c->add_option("--gravity-rest", a->gravity_rest_s,
	              "Seconds of initial rest whose mean (gravity) is removed before integrating "
	              "(0: integrate gravity too)")
	    ->capture_default_str()
	    ->check(CLI::NonNegativeNumber);
	c->add_option("--r", a->r, "Measurement noise variance per sample, (m/s2)^2");
	c->add_option("--q", a->q, "Acceleration random-walk variance per step, (m/s2)^2");
	c->callback([a, &cmds] { cmds.run = [a] { return run_kf(*a); }; });
}

} // namespace mpcal
