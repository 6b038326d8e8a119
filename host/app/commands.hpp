// The subcommands of mpcal and their options.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace mpcal
{

struct CommandSet {
	std::function<int()> run = [] { return 0; };
};

std::string app_description();
void register_commands(CLI::App &app, CommandSet &cmds);

// With MPCAL_TIMING set in the environment, the wall time of each phase goes to stderr
// when the command ends (the benchmark breakdown of host/README.md, Performance).
void timing_mark(const char *phase); // the phase that ends now
void timing_report();

// Optional commands provided by other translation units when their libraries are built.
void register_capture(CLI::App &app, CommandSet &cmds);
void register_kf(CLI::App &app, CommandSet &cmds);

} // namespace mpcal
