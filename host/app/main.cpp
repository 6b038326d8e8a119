// mpcal: the host calibrator's command line. All logic lives in mpcal_core; this
// file maps options to it and errors to exit codes.
#include "app/commands.hpp"

#include "core/errors.hpp"
#include "core/quote.hpp"

#include <CLI/CLI.hpp>
#include <iostream>
#include <sstream>

int main(int argc, char **argv)
{
	mpcal::timing_mark("start");
	mpcal::CommandSet cmds;
	const std::unique_ptr<CLI::App> parser = mpcal::make_app(argc, argv, cmds);
	CLI::App &app = *parser;
	try {
		app.parse(argc, argv);
	} catch (const CLI::CallForHelp &e) {
		return app.exit(e);
	} catch (const CLI::CallForAllHelp &e) {
		return app.exit(e);
	} catch (const CLI::CallForVersion &e) {
		return app.exit(e);
	} catch (const CLI::ParseError &e) {
		// CLI11's messages echo the option values as given
		std::ostringstream out, err;
		app.exit(e, out, err);
		std::cout << out.str();
		std::cerr << mpcal::terminal_safe(err.str());
		return mpcal::kExitUsage;
	}
	mpcal::timing_mark("options");
	try {
		const int rc = cmds.run();
		mpcal::timing_mark("release");
		mpcal::timing_report();
		return rc;
	} catch (const mpcal::Error &e) {
		std::cerr << "mpcal: " << mpcal::terminal_safe(e.what()) << "\n";
		return e.code();
	} catch (const std::bad_alloc &) {
		std::cerr << "mpcal: out of memory\n";
		return mpcal::kExitSoftware;
	} catch (const std::exception &e) {
		std::cerr << "mpcal: internal error: " << mpcal::terminal_safe(e.what()) << "\n";
		return mpcal::kExitSoftware;
	}
}
