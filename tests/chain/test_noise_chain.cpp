// mpcal noise as a user runs it on an adisd recording: the emulator's six-hour static
// scenario through adisd (200 Hz resampled, native recording), then mpcal noise with
// noise.json and Kalibr's imu.yaml. The terms recovered match the scenario's noise
// configuration within the reported uncertainties, and the yaml, read by a YAML
// parser, holds the four figures in Kalibr's units.
#include "run_command.hpp"
#include "temp_path.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

namespace
{

std::string tmp(const std::string &name)
{
	return per_process_temp_path("noise_chain_" + name);
}

// static6h.scn: the data sheet's densities (one-sided: Allan's N is sqrt(2) smaller),
// bias instability 0.7 mg and 0.015 deg/s over 20 s, random walks 2e-5 g/sqrt(s) and
// 4e-4 deg/s/sqrt(s).
constexpr double kG0 = 9.80665, kDeg = M_PI / 180;
const double kAccelN = 1.85e-3 / std::sqrt(2.0), kGyroN = 0.05 / std::sqrt(2.0);

void expect_axis(const nlohmann::json &a, double white, double sigma, double tau, double rw,
                 const std::string &what)
{
	for (const char *k : {"white", "bias_sigma", "bias_tau_s", "random_walk"})
		ASSERT_TRUE(a[k].is_number()) << what << " " << k << " unresolved: " << a.dump();
	auto near = [&](const char *k, double truth) {
		const double v = a[k].get<double>(), s = a[std::string(k) + "_sigma"].get<double>();
		EXPECT_LT(std::fabs(v - truth), 3 * s)
		    << what << " " << k << " " << v << " +- " << s;
	};
	near("white", white);
	near("bias_sigma", sigma);
	near("bias_tau_s", tau);
	near("random_walk", rw);
}

} // namespace

TEST(NoiseChain, SixHourRecordingThroughAdisdGivesTheConfiguredNoiseAndAKalibrYaml)
{
	const std::string rec = tmp("static6h.rec"), js = tmp("noise.json"), yml = tmp("imu.yaml");
	testcmd::Result r =
	    testcmd::run(std::string(ADISD_EXE) + " --sensor emu:" + MPCAL_SOURCE_DIR +
	                 "/common/scenarios/static6h.scn" + " --duration 21600 --log " + rec);
	ASSERT_EQ(r.code, 0) << r.out;
	r = testcmd::run(std::string(MPCAL_EXE) + " noise " + rec + " -o " + js + " --kalibr " +
	                 yml);
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_EQ(r.out.find("warning"), std::string::npos) << r.out;
	const nlohmann::json j = nlohmann::json::parse(testcmd::read_file(js));
	EXPECT_EQ(j["input_format"], "recording");
	EXPECT_NEAR(j["rate_hz"].get<double>(), 200.0, 1e-9);
	EXPECT_EQ(j["segments"], 1);
	for (const char *k : {"x", "y", "z"}) {
		expect_axis(j["accelerometer"][k], kAccelN, 0.7e-3, 20, 2e-5, std::string("a") + k);
		expect_axis(j["gyroscope"][k], kGyroN, 0.015, 20, 4e-4, std::string("g") + k);
	}
	std::remove(rec.c_str());

	// Kalibr's figures: the largest axis of each, in SI units, within the uncertainty of
	// that axis of the configured value
	const std::string yj = tmp("imu.json");
	r = testcmd::run(
	    "python3 -c 'import json, sys, yaml; "
	    "json.dump(yaml.safe_load(open(sys.argv[1])), open(sys.argv[2], \"w\"))' " +
	    yml + " " + yj);
	ASSERT_EQ(r.code, 0) << r.out;
	const nlohmann::json y = nlohmann::json::parse(testcmd::read_file(yj));
	struct Figure {
		const char *key, *triad, *term;
		double truth, si;
	} figs[] = {{"accelerometer_noise_density", "accelerometer", "white", kAccelN, kG0},
	            {"accelerometer_random_walk", "accelerometer", "random_walk", 2e-5, kG0},
	            {"gyroscope_noise_density", "gyroscope", "white", kGyroN, kDeg},
	            {"gyroscope_random_walk", "gyroscope", "random_walk", 4e-4, kDeg}};
	for (const Figure &f : figs) {
		ASSERT_TRUE(y[f.key].is_number()) << f.key;
		double sigma = 0;
		for (const char *k : {"x", "y", "z"})
			sigma = std::max(
			    sigma, j[f.triad][k][std::string(f.term) + "_sigma"].get<double>());
		EXPECT_LT(std::fabs(y[f.key].get<double>() / f.si - f.truth), 3 * sigma)
		    << f.key << " " << y[f.key];
	}
	EXPECT_EQ(y["update_rate"], 200);
	EXPECT_EQ(y["rostopic"], "/imu0");
}
