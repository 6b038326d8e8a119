// The full chain on the emulated ADIS16350, run as processes exactly as the
// README's session describes: emulator -> adisd -> candump log -> mpcal fit ->
// calibration file -> adisd applying it (another seed) -> calibrated stream -> mpcal
// check. The fitted parameters must lie within the uncertainty mpcal reports of the
// emulated unit's truth, and the stream adisd calibrates with that file must have
// static norms equal to local gravity.
#include "calib_schema.hpp"
#include "run_command.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <unistd.h>

namespace
{

const std::string kScenario = std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/paper39.scn";
// The scenarios' site (Rende, the paper's university): local gravity differs from
// the data sheet's g by 6e-4, which a fit against 1 g would push into the scale factors.
const std::string kSite = " --latitude 39.36 --height 200";

// The exit status of a command whose output goes to a log file of its own.
int run(const std::string &cmd)
{
	return testcmd::run(cmd).code;
}

nlohmann::json load(const std::string &path)
{
	std::ifstream in(path);
	EXPECT_TRUE(in.good()) << path;
	return nlohmann::json::parse(in);
}

// A calibration file mpcal wrote: it conforms to the calibration grammar.
nlohmann::json load_calibration(const std::string &path)
{
	const testcmd::Result schema = testcmd::check_calibration_schema(path);
	EXPECT_EQ(schema.code, 0) << schema.out;
	return load(path);
}

// The nine eq. 10 numbers of a calibration file's triad or of the emulator truth's
// unit, in the file's parameter_order.
std::array<double, 9> params9(const nlohmann::json &t)
{
	return {t.at("bias")[0],
	        t.at("bias")[1],
	        t.at("bias")[2],
	        t.at("scale")[0],
	        t.at("scale")[1],
	        t.at("scale")[2],
	        t.at("misalignment").at("yz"),
	        t.at("misalignment").at("zx"),
	        t.at("misalignment").at("zy")};
}

// Every fitted parameter within 3 sigma of the truth. The sessions have bias
// instability (correlated within and between poses), so the honest figure is the
// larger of the formal and jackknife sigmas.
void expect_within_3_sigma(const nlohmann::json &fit, const std::array<double, 9> &truth)
{
	const auto fitted = params9(fit);
	for (int i = 0; i < 9; ++i) {
		const double sigma = std::max(fit.at("sigma")[i].get<double>(),
		                              fit.at("sigma_jackknife")[i].get<double>());
		EXPECT_GT(sigma, 0.0);
		EXPECT_LT(std::fabs(fitted[i] - truth[i]), 3.0 * sigma)
		    << fit.at("parameter_order")[i] << ": fitted " << fitted[i] << ", true "
		    << truth[i] << ", sigma " << sigma;
	}
}

class Chain : public ::testing::Test
{
      protected:
	static void SetUpTestSuite()
	{
		dir_ =
		    std::string(MPCAL_BINARY_DIR) + "/tests/chain/run_" + std::to_string(getpid());
		ASSERT_EQ(run("mkdir -p '" + dir_ + "'"), 0);
	}
	static std::string path(const std::string &name)
	{
		return dir_ + "/" + name;
	}
	static std::string log(const std::string &name)
	{
		return " >'" + path(name) + ".out' 2>&1";
	}
	static std::string dir_;
};
std::string Chain::dir_;

TEST_F(Chain, FitRecoversTheEmulatedUnitAndAdisdAppliesIt)
{
	// 1. acquisition: adisd on the emulator streams to a candump log
	ASSERT_EQ(run(std::string(ADISD_EXE) + " --sensor emu:" + kScenario +
	              " --seed 1 --can-log '" + path("session.candump") + "'" + log("adisd1")),
	          0)
	    << "see " << path("adisd1.out");
	ASSERT_EQ(run(std::string(ADIS_EMU_EXE) + " " + kScenario + " --seed 1 --truth '" +
	              path("truth.json") + "'" + log("truth")),
	          0);

	// 2. the fit, from the CAN log as a user would capture it
	ASSERT_EQ(run(std::string(MPCAL_EXE) + " fit '" + path("session.candump") + "'" + kSite +
	              " -o '" + path("calibration.json") + "'" + log("fit")),
	          0)
	    << "see " << path("fit.out");

	const auto cal = load_calibration(path("calibration.json"));
	const auto truth = load(path("truth.json"));
	ASSERT_EQ(cal.at("format"), "mpcal-calibration");
	ASSERT_EQ(cal.at("version"), 1);
	const auto &acc = cal.at("accelerometer");
	ASSERT_TRUE(acc.at("fit").at("converged").get<bool>());
	EXPECT_EQ(acc.at("fit").at("poses").get<int>(), 39);
	expect_within_3_sigma(acc, params9(truth.at("unit").at("accelerometer")));

	// 3. adisd applies the file to a new session (another noise seed)
	ASSERT_EQ(run(std::string(ADISD_EXE) + " --sensor emu:" + kScenario +
	              " --seed 2 --calib '" + path("calibration.json") + "' --can-log '" +
	              path("calibrated.candump") + "'" + log("adisd2")),
	          0)
	    << "see " << path("adisd2.out");

	// 4. its static norms equal local gravity within the noise
	EXPECT_EQ(run(std::string(MPCAL_EXE) + " check '" + path("calibration.json") + "' '" +
	              path("calibrated.candump") + "'" + kSite + log("check")),
	          0)
	    << "see " << path("check.out");
}

TEST_F(Chain, GyroOnTheRotationPlateFitsAndAdisdAppliesIt)
{
	// The gyro half: the pose session and the rotation-plate session (tilted mounts,
	// common/scenarios/rate_plate.scn) as CAN logs, the fit with --gyro, and adisd
	// taking the file with its "eq1" gyroscope.
	const std::string plate =
	    std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/rate_plate.scn";
	ASSERT_EQ(run(std::string(ADISD_EXE) + " --sensor emu:" + kScenario +
	              " --seed 3 --can-log '" + path("poses3.candump") + "'" + log("adisd_poses3")),
	          0);
	ASSERT_EQ(run(std::string(ADISD_EXE) + " --sensor emu:" + plate + " --seed 3 --can-log '" +
	              path("plate3.candump") + "'" + log("adisd_plate3")),
	          0);
	ASSERT_EQ(run(std::string(ADIS_EMU_EXE) + " " + plate + " --seed 3 --truth '" +
	              path("plate_truth.json") + "'" + log("plate_truth")),
	          0);
	ASSERT_EQ(run(std::string(MPCAL_EXE) + " fit '" + path("poses3.candump") + "' '" +
	              path("plate3.candump") + "'" + kSite + " --gyro --plate-rate 100,40 -o '" +
	              path("gyro_cal.json") + "'" + log("fit_gyro")),
	          0)
	    << "see " << path("fit_gyro.out");
	const auto cal = load_calibration(path("gyro_cal.json"));
	ASSERT_TRUE(cal.contains("gyroscope")) << "see " << path("fit_gyro.out");
	const auto &g = cal.at("gyroscope");
	const auto plate_truth = load(path("plate_truth.json"));
	const auto &tg = plate_truth.at("unit").at("gyroscope");
	EXPECT_EQ(g.at("input_unit"), "deg/s");
	ASSERT_TRUE(g.at("fit").at("converged").get<bool>());
	EXPECT_EQ(g.at("fit").at("poses").get<int>(), 14); // the plate segments
	expect_within_3_sigma(g, params9(tg));
	// adisd loads it (accelerometer and gyroscope) and streams calibrated values
	ASSERT_EQ(run(std::string(ADISD_EXE) + " --sensor emu:" + plate +
	              " --seed 4 --duration 20 --calib '" + path("gyro_cal.json") +
	              "' --can-log '" + path("plate4.candump") + "'" + log("adisd_plate4")),
	          0)
	    << "see " << path("adisd_plate4.out");
	const std::string text = testcmd::read_file(path("adisd_plate4.out"));
	EXPECT_NE(text.find("gyro calibrated too"), std::string::npos) << text;

	// The plate session alone has too few poses for the accelerometer: --gyro says so
	// and names --gyro-only, which writes the gyroscope alone, the same gyro fit
	// (the rests of inputs without plate segments are not used for the gyro anyway);
	// adisd takes that file.
	EXPECT_EQ(run(std::string(MPCAL_EXE) + " fit '" + path("plate3.candump") + "'" + kSite +
	              " --gyro --plate-rate 100,40 -o '" + path("plate_only.json") + "'" +
	              log("fit_plate_gyro")),
	          3);
	const std::string ftext = testcmd::read_file(path("fit_plate_gyro.out"));
	EXPECT_NE(ftext.find("--gyro-only"), std::string::npos) << ftext;
	ASSERT_EQ(run(std::string(MPCAL_EXE) + " fit '" + path("plate3.candump") + "'" + kSite +
	              " --gyro-only --plate-rate 100,40 -o '" + path("plate_only.json") + "'" +
	              log("fit_plate_only")),
	          0)
	    << "see " << path("fit_plate_only.out");
	const auto only = load_calibration(path("plate_only.json"));
	EXPECT_FALSE(only.contains("accelerometer"));
	ASSERT_TRUE(only.contains("gyroscope"));
	const auto alone = params9(only.at("gyroscope")), with_poses = params9(g);
	for (int k = 0; k < 9; ++k)
		EXPECT_NEAR(alone[k], with_poses[k], 1e-9) << k;
	EXPECT_EQ(run(std::string(ADISD_EXE) + " --sensor emu:" + plate +
	              " --seed 4 --duration 2 --calib '" + path("plate_only.json") +
	              "' --can-log '" + path("plate5.candump") + "'" + log("adisd_plate5")),
	          0)
	    << "see " << path("adisd_plate5.out");
}

TEST_F(Chain, SixFacesAloneAreRefusedWithTheObservabilityError)
{
	const std::string six =
	    std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/six_position.scn";
	ASSERT_EQ(run(std::string(ADISD_EXE) + " --sensor emu:" + six + " --can-log '" +
	              path("six.candump") + "'" + log("adisd_six")),
	          0);
	// exit 3: the fit cannot be trusted; no calibration file is written
	EXPECT_EQ(run(std::string(MPCAL_EXE) + " fit '" + path("six.candump") + "'" + kSite +
	              " -o '" + path("six.json") + "'" + log("fit_six")),
	          3);
	EXPECT_NE(access(path("six.json").c_str(), F_OK), 0);
	const std::string text = testcmd::read_file(path("fit_six.out"));
	EXPECT_NE(text.find("theta"), std::string::npos) << text;
}

// What the user sees along the way: the fit reports its poses, and mpcal check
// recognises a stream adisd calibrated and finds its norms consistent with the noise.
TEST_F(Chain, EmulatorAdisdCandumpFitCalibrateCheck)
{
	const std::string raw = "'" + path("chain_raw.candump") + "'",
	                  cal = "'" + path("chain.json") + "'",
	                  out = "'" + path("chain_cal.candump") + "'";
	testcmd::Result r = testcmd::run(std::string(ADISD_EXE) + " --sensor emu:" + kScenario +
	                                 " --seed 11 --can-log " + raw);
	ASSERT_EQ(r.code, 0) << r.out;
	r = testcmd::run(std::string(MPCAL_EXE) + " fit " + raw + kSite + " -o " + cal);
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_NE(r.out.find("39 poses"), std::string::npos) << r.out;
	r = testcmd::run(std::string(ADISD_EXE) + " --sensor emu:" + kScenario +
	                 " --seed 12 --calib " + cal + " --can-log " + out);
	ASSERT_EQ(r.code, 0) << r.out;
	r = testcmd::run(std::string(MPCAL_EXE) + " check " + cal + " " + out);
	EXPECT_EQ(r.code, 0) << r.out;
	EXPECT_NE(r.out.find("already calibrated by adisd"), std::string::npos) << r.out;
	EXPECT_NE(r.out.find("consistent with the noise"), std::string::npos) << r.out;
}

} // namespace
