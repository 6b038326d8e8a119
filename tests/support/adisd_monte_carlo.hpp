// What the Monte Carlo programs that run adisd per seed share: a scratch folder of
// their own under the build tree (removed when the program ends: thousands of seeds
// must not leave their logs behind), and one seed of an emulated session through adisd
// as a process, its CAN log read back as `mpcal fit` reads it.
#pragma once

#include "core/input.hpp"
#include "run_command.hpp"

#include <gtest/gtest.h>

#include <string>
#include <unistd.h>

namespace testmc
{

// stem: the folder's name before the process id. Needs MPCAL_BINARY_DIR.
inline const std::string &scratch_dir(const std::string &stem)
{
	struct Dir {
		std::string path;
		explicit Dir(const std::string &p) : path(p)
		{
			EXPECT_EQ(testcmd::run("mkdir -p '" + path + "'").code, 0) << path;
		}
		~Dir()
		{
			testcmd::run("rm -rf '" + path + "'");
		}
	};
	static const Dir d(std::string(MPCAL_BINARY_DIR) + "/tests/chain/" + stem + "_" +
	                   std::to_string(getpid()));
	return d.path;
}

// adisd (ADISD_EXE) on the emulated unit of `scenario` with `seed`; its CAN log in dir.
inline mpcal::Series through_adisd(const std::string &dir, const std::string &scenario, int seed)
{
	const std::string log = dir + "/s.log";
	const testcmd::Result r =
	    testcmd::run(std::string(ADISD_EXE) + " --sensor emu:" + scenario + " --seed " +
	                 std::to_string(seed) + " --can-log '" + log + "' >/dev/null 2>&1");
	EXPECT_EQ(r.code, 0) << "adisd seed " << seed;
	return mpcal::read_input(log, {});
}

} // namespace testmc
