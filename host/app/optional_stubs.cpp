// Linked when the SocketCAN capture or the Kalman reference is not part of the
// build: the commands still exist and say why they cannot run.
#include "app/commands.hpp"
#include "core/errors.hpp"

namespace mpcal
{

#ifndef MPCAL_HAVE_CAPTURE
void register_capture(CLI::App &app, CommandSet &cmds)
{
	CLI::App *c =
	    app.add_subcommand("capture", "Capture adisd's CAN stream (not in this build)");
	c->allow_extras();
	c->callback([&cmds] {
		cmds.run = []() -> int {
			throw Error(kExitUnavailable,
			            "capture: this mpcal was built without the formats "
			            "library (CAN decoding)");
		};
	});
}
#endif

#ifndef MPCAL_HAVE_KF
void register_kf(CLI::App &app, CommandSet &cmds)
{
	CLI::App *c =
	    app.add_subcommand("kf", "Run the reference Kalman filter offline (not in this build)");
	c->allow_extras();
	c->callback([&cmds] {
		cmds.run = []() -> int {
			throw Error(kExitUnavailable,
			            "kf: this mpcal was built without the Kalman reference "
			            "(host/kalman)");
		};
	});
}
#endif

} // namespace mpcal
