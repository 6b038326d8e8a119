// The temperature model through the whole chain: adisd records the ramp scenario
// (about 30 C of poses), mpcal fit writes the calibration with and without the
// temperature model; adisd applies each file to sessions at 15 C and 35 C ambient
// (inside the ramp's range): mpcal check passes with the model, for the static norms
// and the gyro at rest, and fails without it. A session hotter than the range is
// flagged and counted by adisd, and refused by mpcal apply. The gyro's scale
// coefficients, fitted from the ramp's motions between the poses, recover the
// scenario's and adisd applies them: the attitude integrated across the motions of a
// session at another ambient carries the up direction closer to the next pose's with
// them than without.
#include "core/detect.hpp"
#include "core/gyro_motion.hpp"
#include "core/input.hpp"
#include "run_command.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

namespace
{

const std::string kScn = std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/";
const std::string kSite = " --latitude 39.36 --height 200";

std::string dir()
{
	static const std::string d = std::string(MPCAL_BINARY_DIR) +
	                             "/tests/chain/temperature_chain_" + std::to_string(getpid());
	static const bool made = testcmd::run("mkdir -p '" + d + "'").code == 0;
	EXPECT_TRUE(made);
	return d;
}

std::string path(const std::string &f)
{
	return dir() + "/" + f;
}

testcmd::Result adisd(const std::string &scenario, const std::string &calib, const std::string &log)
{
	return testcmd::run(std::string(ADISD_EXE) + " --sensor emu:" + scenario + " --seed 3" +
	                    (calib.empty() ? "" : " --calib '" + path(calib) + "'") +
	                    " --can-log '" + path(log) + "' 2>&1");
}

testcmd::Result check(const std::string &calib, const std::string &log)
{
	return testcmd::run(std::string(MPCAL_EXE) + " check '" + path(calib) + "' '" + path(log) +
	                    "'" + kSite + " --gyro 2>&1");
}

// The ramp, fitted once with and once without the temperature model.
class TemperatureChain : public ::testing::Test
{
      protected:
	static void SetUpTestSuite()
	{
		ASSERT_EQ(adisd(kScn + "ramp.scn", "", "ramp.log").code, 0);
		for (const char *m : {"linear", "none"}) {
			const testcmd::Result r =
			    testcmd::run(std::string(MPCAL_EXE) + " fit '" + path("ramp.log") +
			                 "'" + kSite + " --gyro --temperature-model " + m +
			                 // the ramp never settles: without the model every pose is
			                 // of the warm-up
			                 (std::string(m) == "none" ? " --keep-warming-poses" : "") +
			                 " -o '" + path(std::string(m) + ".json") + "' 2>&1");
			ASSERT_EQ(r.code, 0) << r.out;
			if (std::string(m) == "linear")
				fit_out() = r.out;
		}
	}
	static std::string &fit_out()
	{
		static std::string s;
		return s;
	}
};

// The RMS angle (rad) between the up direction the calibrated gyro carries across each
// motion of a stream adisd calibrated and the next pose's measured one.
double motion_rms_angle(const std::string &log)
{
	mpcal::InputOptions io;
	io.keep_calibrated = true;
	const mpcal::Series s = mpcal::read_input(log, io);
	mpcal::DetectOptions d;
	d.keep_motions = true;
	const mpcal::Detection det = mpcal::detect(s, d);
	double ss = 0;
	int n = 0;
	for (const mpcal::Motion &m : det.motions) {
		if (!m.unusable.empty() || m.samples.size() < 2)
			continue;
		std::vector<double> t;
		std::vector<Eigen::Vector3d> w;
		for (const mpcal::MotionSample &x : m.samples) {
			t.push_back(x.t);
			w.push_back(Eigen::Vector3d(x.gyr[0], x.gyr[1], x.gyr[2]) * M_PI / 180);
		}
		const Eigen::Matrix3d C = mpcal::integrate_attitude(t, w);
		const Eigen::Vector3d a = det.intervals[m.from].acc_mean.normalized(),
		                      b = det.intervals[m.to].acc_mean.normalized();
		ss += std::pow(std::asin(std::min(1.0, (C.transpose() * a).cross(b).norm())), 2);
		++n;
	}
	EXPECT_GE(n, 20) << log;
	return n ? std::sqrt(ss / n) : INFINITY;
}

} // namespace

TEST_F(TemperatureChain, TheRampsMotionsGiveTheGyroScaleCoefficients)
{
	// the ramp's gyro is fitted from the motions (it has no plate segments)
	EXPECT_NE(fit_out().find("gyro method: poses"), std::string::npos) << fit_out();
	EXPECT_NE(fit_out().find("gyro scale_tempco: fitted"), std::string::npos) << fit_out();
	std::ifstream in(path("linear.json"));
	const nlohmann::json j = nlohmann::json::parse(in);
	const auto &T = j["gyroscope"]["temperature"];
	const double truth[3] = {600e-6, -400e-6, 300e-6}; // ramp.scn
	for (int i = 0; i < 3; ++i) {
		ASSERT_TRUE(T["sigma"]["scale_tempco"][i].is_number()) << T.dump();
		ASSERT_TRUE(T["sigma_jackknife"]["scale_tempco"][i].is_number()) << T.dump();
		const double ks = T["scale_tempco"][i], sigma = T["sigma"]["scale_tempco"][i];
		std::printf("gyro scale_tempco %c: %+.4e (truth %+.4e) sigma %.2e jackknife %.2e\n",
		            "xyz"[i], ks, truth[i], sigma,
		            T["sigma_jackknife"]["scale_tempco"][i].get<double>());
		EXPECT_GT(sigma, 0);
		EXPECT_LT(sigma, 1e-4);
		EXPECT_NEAR(ks, truth[i], 3 * sigma) << "xyz"[i];
	}
}

TEST_F(TemperatureChain, AdisdAppliesTheGyroScaleCoefficients)
{
	// the same file with the scale's coefficients zeroed
	nlohmann::json j;
	{
		std::ifstream in(path("linear.json"));
		j = nlohmann::json::parse(in);
	}
	j["gyroscope"]["temperature"]["scale_tempco"] = {0.0, 0.0, 0.0};
	std::ofstream(path("no_scale_tempco.json")) << j.dump(1);
	// ambient15: the poses about 8 C below the ramp's reference temperature, a scale
	// error of 0.5 % on x without the coefficients
	ASSERT_EQ(adisd(kScn + "ambient15.scn", "linear.json", "a15_ks.log").code, 0);
	ASSERT_EQ(adisd(kScn + "ambient15.scn", "no_scale_tempco.json", "a15_no_ks.log").code, 0);
	const double with = motion_rms_angle(path("a15_ks.log")),
	             without = motion_rms_angle(path("a15_no_ks.log"));
	std::printf("ambient15: motion RMS angle %.3g rad with the scale coefficients, %.3g "
	            "without\n",
	            with, without);
	EXPECT_LT(with, 0.7 * without);
}

TEST_F(TemperatureChain, TheFileCarriesTheModelOfBothTriads)
{
	EXPECT_NE(fit_out().find("Temperature model (linear"), std::string::npos) << fit_out();
	std::ifstream in(path("linear.json"));
	const nlohmann::json j = nlohmann::json::parse(in);
	EXPECT_EQ(j["version"], 2);
	for (const char *t : {"accelerometer", "gyroscope"}) {
		ASSERT_TRUE(j[t].contains("temperature")) << t;
		const auto &T = j[t]["temperature"];
		EXPECT_EQ(T["model"], "linear");
		EXPECT_EQ(T["sensor"], "mean");
		const double lo = T["range_c"][0], hi = T["range_c"][1];
		EXPECT_GE(hi - lo, 25.0) << t;
	}
	// the data sheet's magnitudes, recovered: 4 mg/C and 0.1 deg/s/C on x
	EXPECT_NEAR(j["accelerometer"]["temperature"]["bias_tempco"][0].get<double>(), 0.004, 4e-4);
	EXPECT_NEAR(j["gyroscope"]["temperature"]["bias_tempco"][0].get<double>(), 0.1, 0.01);
	std::ifstream in0(path("none.json"));
	const nlohmann::json j0 = nlohmann::json::parse(in0);
	EXPECT_FALSE(j0["accelerometer"].contains("temperature"));
}

TEST_F(TemperatureChain, AnotherAmbientPassesTheCheckWithTheModelAndFailsWithout)
{
	for (const char *amb : {"ambient15", "ambient35"}) {
		const std::string a = amb;
		for (const char *m : {"linear", "none"}) {
			const std::string log = a + "_" + m + ".log";
			const testcmd::Result run =
			    adisd(kScn + a + ".scn", std::string(m) + ".json", log);
			ASSERT_EQ(run.code, 0) << run.out;
			const testcmd::Result c = check(std::string(m) + ".json", log);
			if (std::string(m) == "linear") {
				EXPECT_EQ(c.code, 0) << a << "\n" << c.out;
				EXPECT_NE(c.out.find("-> consistent with the noise"),
				          std::string::npos)
				    << c.out;
				EXPECT_EQ(c.out.find("NOT consistent"), std::string::npos) << c.out;
			} else {
				EXPECT_EQ(c.code, 3) << a << "\n" << c.out;
				// both the norms and the gyro at rest fail without the model
				const size_t first = c.out.find("NOT consistent");
				ASSERT_NE(first, std::string::npos) << c.out;
				EXPECT_NE(c.out.find("NOT consistent", first + 1),
				          std::string::npos)
				    << c.out;
			}
		}
	}
}

TEST_F(TemperatureChain, OutsideTheRangeAdisdFlagsAndMpcalRefuses)
{
	// the 35 C session 15 C hotter: beyond the ramp's range and margin
	std::ifstream in(kScn + "ambient35.scn");
	std::stringstream text;
	text << in.rdbuf();
	std::string s = text.str();
	s.replace(s.find("temperature ambient 35"), 22, "temperature ambient 50");
	std::ofstream(path("hot.scn")) << s;
	const testcmd::Result run = adisd(path("hot.scn"), "linear.json", "hot.log");
	ASSERT_EQ(run.code, 0) << run.out;
	EXPECT_NE(run.out.find("temperature outside the calibration's range"), std::string::npos)
	    << run.out;
	const size_t at = run.out.find("temp_out_of_range");
	ASSERT_NE(at, std::string::npos) << run.out;
	EXPECT_EQ(run.out.find("temp_out_of_range 0"), std::string::npos) << run.out;
	// the uncalibrated recording of that session, through mpcal apply
	ASSERT_EQ(adisd(path("hot.scn"), "", "hot_raw.log").code, 0);
	const testcmd::Result ap =
	    testcmd::run(std::string(MPCAL_EXE) + " apply '" + path("linear.json") + "' '" +
	                 path("hot_raw.log") + "' -o '" + path("hot.csv") + "' 2>&1");
	EXPECT_EQ(ap.code, 65) << ap.out;
	EXPECT_NE(ap.out.find("outside the accelerometer calibration's range"), std::string::npos)
	    << ap.out;
	// and mpcal check of adisd's flagged stream
	const testcmd::Result c = check("linear.json", "hot.log");
	EXPECT_EQ(c.code, 65) << c.out;
}
