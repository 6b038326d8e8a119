// The gyro without a rotation plate through the whole chain: the paper's 39-position
// session alone, run by adisd, fitted by `mpcal fit --gyro` (the accelerometer and the
// gyro from the motions between the poses), the file applied by adisd to a fresh
// hand-held session; that session's attitude, integrated from adisd's calibrated gyro
// across every motion, carries each pose's calibrated gravity direction onto the
// next's within the noise. And imu_tk's two-file layout in raw counts at 100 Hz.
#include "core/detect.hpp"
#include "core/input.hpp"
#include "emu_session.hpp"
#include "run_command.hpp"
#include "synth.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <unistd.h>

using namespace mpcal;

namespace
{

const std::string kScn = std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/";

std::string dir()
{
	static const std::string d =
	    std::string(MPCAL_BINARY_DIR) + "/tests/chain/gyro_chain_" + std::to_string(getpid());
	static const bool made = testcmd::run("mkdir -p '" + d + "'").code == 0;
	EXPECT_TRUE(made);
	return d;
}

std::string path(const std::string &f)
{
	return dir() + "/" + f;
}

nlohmann::json load_json(const std::string &p)
{
	std::ifstream in(p);
	return nlohmann::json::parse(in);
}

// Mean over the motions of the squared angle between the up direction carried across
// each motion by the gyro (minus bias, when given) and the measured one, in units of
// its expected variance: the two poses' direction noise, the gyro's white noise over
// the motion (the rests' measured noise) and the bias instability over it.
double motion_chi2(const Series &s, const Eigen::Vector3d &bias, double instability_dps)
{
	DetectOptions d;
	d.keep_motions = true;
	const Detection det = detect(s, d);
	double sum = 0;
	int n = 0;
	for (const Motion &m : det.motions) {
		if (!m.unusable.empty())
			continue;
		const Interval &A = det.intervals[m.from], &B = det.intervals[m.to];
		std::vector<double> t;
		std::vector<Eigen::Vector3d> w;
		for (const MotionSample &x : m.samples) {
			t.push_back(x.t);
			w.push_back((Eigen::Vector3d(x.gyr[0], x.gyr[1], x.gyr[2]) - bias) * M_PI /
			            180);
		}
		Eigen::Matrix3d C = Eigen::Matrix3d::Identity();
		for (size_t i = 0; i + 1 < t.size(); ++i) {
			const Eigen::Vector3d th = 0.5 * (w[i] + w[i + 1]) * (t[i + 1] - t[i]);
			if (th.norm() > 0)
				C = C * Eigen::AngleAxisd(th.norm(), th.normalized())
				            .toRotationMatrix();
		}
		const Eigen::Vector3d ua = A.acc_mean.normalized(), ub = B.acc_mean.normalized();
		const double e2 = (C.transpose() * ua - ub).squaredNorm();
		const double T = t.back() - t.front();
		const double q = 0.5 *
		                 (A.gyr_cov.trace() / 3 * (A.t1 - A.t0) +
		                  B.gyr_cov.trace() / 3 * (B.t1 - B.t0)) *
		                 T * std::pow(M_PI / 180, 2);
		const double wander = std::pow(instability_dps * M_PI / 180 * T, 2);
		const double dir = A.acc_cov.trace() + B.acc_cov.trace(); // g^2, |f| ~ 1 g
		sum += e2 / (2 * (q + wander) + dir);
		++n;
	}
	EXPECT_GE(n, 35);
	return n ? sum / n : NAN;
}

} // namespace

TEST(GyroChain, Paper39AloneCalibratesBothAndAdisdAppliesTheGyroFromTheMotions)
{
	ASSERT_EQ(testcmd::run(std::string(ADISD_EXE) + " --sensor emu:" + kScn +
	                       "paper39.scn --seed 1 --can-log '" + path("p39.log") +
	                       "' >/dev/null 2>&1")
	              .code,
	          0);
	const testcmd::Result fit =
	    testcmd::run(std::string(MPCAL_EXE) + " fit '" + path("p39.log") +
	                 "' --latitude 39.36 --height 200 --gyro -o '" + path("cal.json") + "'");
	ASSERT_EQ(fit.code, 0) << fit.out;
	EXPECT_NE(fit.out.find("gyro method: poses (the default: the session has no "
	                       "rotation-plate segments)"),
	          std::string::npos)
	    << fit.out;
	EXPECT_NE(fit.out.find("Gyroscope calibration from"), std::string::npos) << fit.out;
	// the drift budget's gyro bias is this fit's, not the initial rest's
	EXPECT_NE(fit.out.find("gyro bias from the fit from the motions"), std::string::npos)
	    << fit.out;
	const nlohmann::json cal = load_json(path("cal.json"));
	EXPECT_EQ(cal["version"], 2);
	ASSERT_TRUE(cal["gyroscope"].contains("cross_axis"));
	EXPECT_EQ(cal["gyroscope"]["cross_axis"]["method"], "poses");
	ASSERT_TRUE(cal["gyroscope"].contains("g_sensitivity"));
	EXPECT_TRUE(cal.contains("accelerometer"));

	// a fresh session, calibrated by adisd with that file
	ASSERT_EQ(testcmd::run(std::string(ADISD_EXE) + " --sensor emu:" + kScn +
	                       "handheld.scn --seed 7 --calib '" + path("cal.json") +
	                       "' --can-log '" + path("fresh.log") + "' >/dev/null 2>&1")
	              .code,
	          0);
	InputOptions io;
	io.keep_calibrated = true;
	const Series calibrated = read_input(path("fresh.log"), io);
	const emu::Scenario sc = emu::load(kScn + "handheld.scn");
	const double chi2 =
	    motion_chi2(calibrated, Eigen::Vector3d::Zero(), sc->gyro_noise.bias_instability);
	// about 1 from the noise alone; the calibration's own uncertainty (its scale sigma
	// of 2.5e-4 over turns of 1-2 rad) adds about half of that
	EXPECT_LT(chi2, 3.0) << "calibrated";
	// the same motions (the same seed) with the nominal gyro less its bias: far
	// outside the noise
	ASSERT_EQ(testcmd::run(std::string(ADISD_EXE) + " --sensor emu:" + kScn +
	                       "handheld.scn --seed 7 --can-log '" + path("nominal.log") +
	                       "' >/dev/null 2>&1")
	              .code,
	          0);
	const Series nominal = read_input(path("nominal.log"), {});
	const Detection dn = detect(nominal, DetectOptions{});
	const double nominal_chi2 =
	    motion_chi2(nominal, dn.gyro_bias, sc->gyro_noise.bias_instability);
	EXPECT_GT(nominal_chi2, 5.0 * chi2) << "nominal";
	std::printf("motion chi2 per motion: calibrated %.2f, nominal %.2f\n", chi2, nominal_chi2);
}

// imu_tk's layout: one file of accelerometer samples and one of gyro samples, the same
// time stamps, `t x y z`, raw unsigned counts, at 102.4 Hz (the emulator's 204.8 Hz
// session decimated by two, as a 100 Hz logger sees it).
TEST(GyroChain, ImuTkTwoFilesInCountsAt100HzRecoverTheTruth)
{
	const std::string scn_white = path("handheld_white.scn");
	{
		std::ifstream in(kScn + "handheld.scn");
		std::ofstream out(scn_white);
		out << in.rdbuf() << "gyro bias_instability 0 100\naccel bias_instability 0 100\n";
	}
	const emu::Scenario scw = emu::load(scn_white);
	const Series s = emu::run(*scw, 21);
	std::ofstream fa(path("acc.txt")), fg(path("gyr.txt"));
	char b[160];
	for (size_t i = 0; i < s.size(); i += 2) {
		const double t = s.t[i];
		std::snprintf(b, sizeof b, "%.6f %.0f %.0f %.0f\n", t,
		              s.acc[i][0] / ADIS_ACCEL_G_PER_LSB + 32768,
		              s.acc[i][1] / ADIS_ACCEL_G_PER_LSB + 32768,
		              s.acc[i][2] / ADIS_ACCEL_G_PER_LSB + 32768);
		fa << b;
		std::snprintf(b, sizeof b, "%.6f %.0f %.0f %.0f\n", t,
		              s.gyr[i][0] / ADIS_GYRO_DPS_PER_LSB_300 + 32768,
		              s.gyr[i][1] / ADIS_GYRO_DPS_PER_LSB_300 + 32768,
		              s.gyr[i][2] / ADIS_GYRO_DPS_PER_LSB_300 + 32768);
		fg << b;
	}
	fa.close();
	fg.close();
	char lsb[200];
	std::snprintf(
	    lsb, sizeof lsb,
	    " --accel-unit counts --accel-offset 32768 --accel-lsb %.9g --gyro-unit counts "
	    "--gyro-offset 32768 --gyro-lsb %.9g",
	    ADIS_ACCEL_G_PER_LSB, ADIS_GYRO_DPS_PER_LSB_300);
	const testcmd::Result fit =
	    testcmd::run(std::string(MPCAL_EXE) + " fit --accel-file '" + path("acc.txt") +
	                 "' --gyro-file '" + path("gyr.txt") + "'" + lsb +
	                 " --latitude 39.36 --height 200 --gyro -o '" + path("imutk.json") + "'");
	ASSERT_EQ(fit.code, 0) << fit.out;
	const nlohmann::json g = load_json(path("imutk.json"))["gyroscope"];
	const mpcal::Vec9 truth = emu::gyro_truth(*scw);
	const char *keys[3] = {"yz", "zx", "zy"}, *upper[3] = {"xy", "xz", "yz"};
	for (int k = 0; k < 3; ++k) {
		EXPECT_LT(std::fabs(g["bias"][k].get<double>() - truth[k]),
		          3 * g["sigma"][k].get<double>())
		    << "b" << k;
		EXPECT_LT(std::fabs(g["scale"][k].get<double>() - truth[3 + k]),
		          3 * g["sigma"][3 + k].get<double>())
		    << "s" << k;
		EXPECT_LT(std::fabs(g["misalignment"][keys[k]].get<double>() - truth[6 + k]),
		          3 * g["sigma"][6 + k].get<double>())
		    << keys[k];
		// the emulated gyro triad has no upper triangle
		EXPECT_LT(std::fabs(g["cross_axis"][upper[k]].get<double>()),
		          3 * g["cross_axis"]["sigma"][k].get<double>())
		    << "u" << k;
	}
}

namespace
{

// The turns of a session as `mpcal fit --turns` takes them, from the motions mpcal's
// detector finds in the input as mpcal reads it: turns.scn's turns last 4 s, its moves
// from one pose to the next 3 s, so a gap between two poses of more than 4.2 s is a
// turn; each given 0.1 s inside the gap.
std::string turn_lines(const std::string &input, int number)
{
	DetectOptions d;
	d.keep_motions = true;
	const Detection det = detect(read_input(input, {}), d);
	std::string lines;
	int turns = 0;
	char b[80];
	for (const Motion &m : det.motions) {
		const double t0 = det.intervals[m.from].t1, t1 = det.intervals[m.to].t0;
		if (t1 - t0 < 4.2)
			continue;
		std::snprintf(b, sizeof b, "%d %.3f %.3f  # a turn\n", number, t0 + 0.1, t1 - 0.1);
		lines += b;
		++turns;
	}
	EXPECT_EQ(turns, 12) << input;
	return lines;
}

} // namespace

TEST(GyroChain, TurnsGivenByTimeInAnAdisdLogAndATextFile)
{
	const std::string scn = path("turns_white.scn");
	{
		std::ifstream in(kScn + "turns.scn");
		std::ofstream out(scn);
		out << in.rdbuf() << "gyro bias_instability 0 100\naccel bias_instability 0 100\n";
	}
	ASSERT_EQ(testcmd::run(std::string(ADISD_EXE) + " --sensor emu:" + scn +
	                       " --seed 3 --can-log '" + path("turns.log") + "' >/dev/null 2>&1")
	              .code,
	          0);
	const emu::Scenario sc = emu::load(scn);
	synth::write_text(path("turns.csv"), emu::run(*sc, 4));
	std::ofstream(path("turns.txt"))
	    << "# input start end (s)\n"
	    << turn_lines(path("turns.log"), 1) << turn_lines(path("turns.csv"), 2);
	const std::string fit = std::string(MPCAL_EXE) + " fit '" + path("turns.log") + "' '" +
	                        path("turns.csv") +
	                        "' --latitude 39.36 --height 200 --gyro --turn-angle 360 -o '" +
	                        path("turns.json") + "' --turns ";
	testcmd::Result r = testcmd::run(fit + "'" + path("turns.txt") + "'");
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_NE(r.out.find("gyro method: turns (--turns)"), std::string::npos) << r.out;
	EXPECT_NE(r.out.find("from 24 known-angle turns"), std::string::npos) << r.out;
	const nlohmann::json g = load_json(path("turns.json"))["gyroscope"];
	EXPECT_EQ(g["cross_axis"]["method"], "turns");
	const mpcal::Vec9 truth = emu::gyro_truth(*sc);
	for (int k = 0; k < 3; ++k)
		EXPECT_LT(std::fabs(g["scale"][k].get<double>() - truth[3 + k]),
		          4 * g["sigma"][3 + k].get<double>())
		    << "s" << k;

	// a turns file the fit refuses with exit 64 and the message
	const auto refused = [&](const std::string &name, const std::string &lines,
	                         const std::string &message) {
		std::ofstream(path(name)) << lines;
		const testcmd::Result e = testcmd::run(fit + "'" + path(name) + "'");
		EXPECT_EQ(e.code, 64) << name << ": " << e.out;
		EXPECT_NE(e.out.find(message), std::string::npos) << name << ": " << e.out;
	};
	// with two inputs every line names its input
	refused("turns_bare.txt", "140.5 144.5\n",
	        "turns_bare.txt:1: with 2 inputs a turn is INPUT START END");
	// a turn over a pose
	refused("turns_pose.txt", "2 10 20\n",
	        "--turns: the turn input 2 10.00-20.00 s overlaps the pose at");
	// not a number
	refused("turns_text.txt", "1 140 14x\n", "turns_text.txt:1: not a number: '14x'");
	// the turns are for the turns method
	r = testcmd::run(fit + "'" + path("turns.txt") + "' --gyro-method poses");
	EXPECT_EQ(r.code, 64) << r.out;
	EXPECT_NE(r.out.find("--turns is for --gyro-method turns"), std::string::npos) << r.out;
}
