// The full chain: emulator -> adisd -> candump log -> mpcal fit -> calibration file
// -> adisd applying it (another seed) -> calibrated stream whose static norms equal
// local gravity within the noise (mpcal check).
#include "run_command.hpp"

#include <gtest/gtest.h>
#include <string>

namespace
{

int sh(const std::string &cmd, std::string *out = nullptr)
{
	const testcmd::Result r = testcmd::run(cmd);
	if (out)
		*out = r.out;
	return r.code;
}

} // namespace

TEST(Chain, EmulatorAdisdCandumpFitCalibrateCheck)
{
	const std::string dir = testing::TempDir();
	const std::string scn = std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/paper39.scn";
	const std::string raw = dir + "/chain_raw.candump", cal = dir + "/chain.json",
	                  out = dir + "/chain_cal.candump";
	std::string o;
	ASSERT_EQ(
	    sh(std::string(ADISD_EXE) + " --sensor emu:" + scn + " --seed 11 --can-log " + raw, &o),
	    0)
	    << o;
	ASSERT_EQ(
	    sh(std::string(MPCAL_EXE) + " fit " + raw + " --latitude 39.36 --height 200 -o " + cal,
	       &o),
	    0)
	    << o;
	EXPECT_NE(o.find("39 poses"), std::string::npos) << o;
	ASSERT_EQ(sh(std::string(ADISD_EXE) + " --sensor emu:" + scn + " --seed 12 --calib " + cal +
	                 " --can-log " + out,
	             &o),
	          0)
	    << o;
	const int rc = sh(std::string(MPCAL_EXE) + " check " + cal + " " + out, &o);
	EXPECT_EQ(rc, 0) << o;
	EXPECT_NE(o.find("already calibrated by adisd"), std::string::npos) << o;
	EXPECT_NE(o.find("consistent with the noise"), std::string::npos) << o;
}
