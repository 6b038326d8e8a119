// mpcal detect: every still interval of a session, kept or rejected, and why.
#include "app/commands.hpp"

#include "core/errors.hpp"
#include "core/report.hpp"
#include "core/temperature.hpp"

#include <iostream>
#include <memory>

namespace mpcal
{

namespace
{

struct DetectCmdArgs {
	std::string input;
	InputArgs ia;
	DetectArgs da;
};

int run_detect(DetectCmdArgs &a)
{
	Loaded L = load_and_detect(a.input.empty() ? std::vector<std::string>{}
	                                           : std::vector<std::string>{a.input},
	                           a.ia, a.da);
	print_detection(std::cout, L.series[0], L.dets[0], L.target);
	std::cout << describe_warmup(L.dets[0]) << "\n";
	return kExitOk;
}

} // namespace

void register_detect(CLI::App &app, CommandSet &cmds)
{
	auto da = std::make_shared<DetectCmdArgs>();
	CLI::App *det = app.add_subcommand(
	    "detect", "List every still interval found, kept or rejected, with the reason");
	if (!cmds.wants("detect"))
		return;
	det->add_option("input", da->input, "Session file");
	add_pair_options(det, da->ia);
	add_input_options(det, da->ia);
	add_gravity_options(det, da->ia);
	add_detect_options(det, da->da);
	det->callback([da, &cmds] { cmds.run = [da] { return run_detect(*da); }; });
}

} // namespace mpcal
