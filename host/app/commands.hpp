// The subcommands of mpcal: each command's options and run function live in its own
// file (fit_cmd.cpp, detect_cmd.cpp, apply_cmd.cpp for apply and check, capture.cpp,
// kf_cmd.cpp, noise_cmd.cpp); commands.cpp holds the options several commands share.
#pragma once

#include "core/detect.hpp"
#include "core/input.hpp"
#include "core/series.hpp"
#include "core/units.hpp"

#include <CLI/CLI.hpp>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace mpcal
{

struct CommandSet {
	std::function<int()> run = [] { return 0; };
	// The command named on the command line: only its options are registered (CLI11
	// checks each new option against all before it, a millisecond for all commands);
	// empty: every command's.
	std::string only;
	bool wants(const char *command) const
	{
		return only.empty() || only == command;
	}
};

std::string app_description();
void register_commands(CLI::App &app, CommandSet &cmds);
// The command line's parser: every command, and the options of the command argv names
// (of all when it names none: the help and the errors are the same either way).
std::unique_ptr<CLI::App> make_app(int argc, char **argv, CommandSet &cmds);

// With MPCAL_TIMING set in the environment, the wall time and the minor page faults of each phase
// go to stderr when the command ends (the breakdown in host/README.md, Performance).
void timing_mark(const char *phase); // the phase that ends now
void timing_report();

// The input, unit and gravity options as given on the command line.
struct InputArgs {
	InputOptions in;
	std::string format = "auto";
	std::string time_unit = "auto";
	// imu_tk's two-file layout (--accel-file, --gyro-file): one more input
	std::string accel_file, gyro_file;
	double accel_lsb = NAN, gyro_lsb = NAN;
	GravityOptions grav;
	double gravity = NAN, latitude = NAN;

	InputOptions resolved(); // UsageError for a bad value, before anything is read
	GravityOptions gravity_options() const;
};
void add_input_options(CLI::App *c, InputArgs &a, bool gyro = true);
// --strict: a damaged recording or candump log is refused (InputOptions::strict).
void add_strict_option(CLI::App *c, InputOptions &o);
// read_input, with what a reader skipped as damaged and the samples lost on stderr.
Series read_session(const std::string &path, const InputOptions &o);
void add_gravity_options(CLI::App *c, InputArgs &a);

// --accel-file and --gyro-file (fit and detect).
void add_pair_options(CLI::App *c, InputArgs &a);

struct DetectArgs {
	DetectOptions d;
	std::string noise = "auto";
	DetectOptions resolved() const;
};
void add_detect_options(CLI::App *c, DetectArgs &a);

// Every input read and its static poses detected, with the local gravity.
struct Loaded {
	std::vector<Series> series;
	std::vector<Detection> dets;
	std::vector<Series> heads; // each input's first samples (DetectedInput::head)
	// the first input's initial rest measured while it was read (DetectedInput::rest_noise)
	std::shared_ptr<StagedNoiseMeasurement> rest_noise;
	Gravity gravity;
	double target = 0; // gravity in the inputs' accelerometer unit
};
// measure_rest_noise: begin the first input's initial rest's noise measurement while
// it is read (InputOptions::measure_rest_noise).
Loaded load_and_detect(const std::vector<std::string> &inputs, InputArgs &ia, const DetectArgs &da,
                       bool measure_rest_noise = false);

void register_fit(CLI::App &app, CommandSet &cmds);
void register_detect(CLI::App &app, CommandSet &cmds);
void register_apply(CLI::App &app, CommandSet &cmds);
void register_check(CLI::App &app, CommandSet &cmds);
void register_capture(CLI::App &app, CommandSet &cmds);
void register_kf(CLI::App &app, CommandSet &cmds);
void register_noise(CLI::App &app, CommandSet &cmds);

} // namespace mpcal
