// mpcal noise: the Allan deviation of a static recording and the noise terms fitted to
// it, as a report, noise.json, a CSV of the points and Kalibr's imu.yaml.
#include "app/commands.hpp"

#include "core/errors.hpp"
#include "core/noise_fit.hpp"
#include "core/user_file.hpp"

#include <iostream>
#include <memory>

namespace mpcal
{

namespace
{

struct NoiseCmdArgs {
	std::vector<std::string> inputs;
	InputArgs ia;
	std::string output, csv, kalibr, rostopic = "/imu0";
	bool keep_calibrated = false;
};

int run_noise(NoiseCmdArgs &a)
{
	InputOptions o = a.ia.resolved();
	o.keep_calibrated = a.keep_calibrated;
	const NoiseMeasurement m = measure_noise(a.inputs, o);
	timing_mark("measure");
	for (const std::string &w : m.warnings)
		std::cerr << "mpcal: warning: " << w << "\n";
	std::cout << noise_report(m);
	if (!a.output.empty()) {
		write_noise_json(a.output, m);
		std::cout << "wrote " << a.output << "\n";
	}
	if (!a.csv.empty()) {
		write_user_file(a.csv, allan_csv(m));
		std::cout << "wrote " << a.csv << "\n";
	}
	if (!a.kalibr.empty()) {
		write_user_file(a.kalibr, kalibr_yaml(m, a.rostopic));
		std::cout << "wrote " << a.kalibr << "\n";
	}
	timing_mark("output");
	return kExitOk;
}

} // namespace

void register_noise(CLI::App &app, CommandSet &cmds)
{
	auto na = std::make_shared<NoiseCmdArgs>();
	CLI::App *c = app.add_subcommand(
	    "noise", "Allan deviation of a static recording and its noise terms (white, bias "
	             "instability, random walk), for the fit and for Kalibr");
	if (!cmds.wants("noise"))
		return;
	c->add_option("inputs", na->inputs,
	              "Static recordings (several: one segment each, in the same units)")
	    ->required();
	c->add_option("-o,--output", na->output,
	              "noise.json to write: the terms and every Allan point (mpcal fit "
	              "--noise-model reads it)");
	c->add_option("--csv", na->csv, "CSV of the Allan deviation of every channel");
	c->add_option("--kalibr", na->kalibr, "Kalibr imu.yaml to write (SI units)");
	c->add_option("--rostopic", na->rostopic, "rostopic written to the Kalibr yaml")
	    ->capture_default_str();
	c->add_flag("--keep-calibrated", na->keep_calibrated,
	            "Recordings and CAN logs: measure the values adisd calibrated instead of "
	            "refusing them");
	add_input_options(c, na->ia);
	c->callback([na, &cmds] { cmds.run = [na] { return run_noise(*na); }; });
}

} // namespace mpcal
