// Scenario format: the shipped files load, bad input gets "file:line: reason",
// the eq. 10 model has the paper's signs, the truth file is written.
#include "emu_test_util.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

extern "C" {
#include "mpcal/physics.h"
}

using namespace emutest;

namespace
{

TEST(Scenario, ShippedScenariosLoad)
{
	struct {
		const char *file;
		double min_s, max_s;
		int poses, plates;
	} cases[] = {
	    {"paper39.scn", 540, 660, 41, 0},    {"six_position.scn", 200, 400, 8, 0},
	    {"rate_plate.scn", 300, 900, 8, 14}, {"static9000.scn", 45, 47, 1, 0},
	    {"warmup.scn", 300, 900, 1, 0},      {"faults.scn", 20, 60, 1, 0},
	};
	for (auto &c : cases) {
		auto sc = load(c.file);
		ASSERT_TRUE(sc) << c.file;
		const double d = (double)adis_emu_scenario_duration_ns(sc.get()) * 1e-9;
		EXPECT_GE(d, c.min_s) << c.file;
		EXPECT_LE(d, c.max_s) << c.file;
		EXPECT_EQ(adis_emu_scenario_pose_count(sc.get()), c.poses) << c.file;
		EXPECT_EQ(adis_emu_scenario_plate_count(sc.get()), c.plates) << c.file;
	}
	// the paper's 39 positions: successive gravity directions about 45 degrees apart
	// (about 45) and spread over the sphere (every octant of gravity directions)
	auto sc = load("paper39.scn");
	int octants[8] = {0};
	double prev[3] = {0, 0, 0};
	for (int p = 1; p <= 39; p++) {
		uint64_t t0, t1;
		ASSERT_EQ(adis_emu_scenario_pose_interval(sc.get(), p, &t0, &t1), 0);
		EXPECT_GE((double)(t1 - t0) * 1e-9, 5.0) << "dwell of several seconds";
		adis_emu_truth tr;
		adis_emu_scenario_truth_at(sc.get(), (t0 + t1) / 2, &tr);
		const double n = std::sqrt(tr.f_g[0] * tr.f_g[0] + tr.f_g[1] * tr.f_g[1] +
		                           tr.f_g[2] * tr.f_g[2]);
		double u[3] = {tr.f_g[0] / n, tr.f_g[1] / n, tr.f_g[2] / n};
		octants[(u[0] > 0) | ((u[1] > 0) << 1) | ((u[2] > 0) << 2)]++;
		if (p > 1) {
			const double ang = std::acos(std::min(1.0, u[0] * prev[0] + u[1] * prev[1] +
			                                               u[2] * prev[2])) /
			                   MPCAL_DEG2RAD;
			EXPECT_GT(ang, 40.0) << "pose " << p;
			EXPECT_LT(ang, 50.0) << "pose " << p;
		}
		std::copy(u, u + 3, prev);
	}
	for (int o = 0; o < 8; o++)
		EXPECT_GT(octants[o], 0) << "octant " << o;
}

TEST(Scenario, DefaultUnitIsTable1)
{
	auto sc = parse("mpcal-scenario 1\nrest 1\n");
	EXPECT_DOUBLE_EQ(sc->accel.bias[0], 0.012133);
	EXPECT_DOUBLE_EQ(sc->accel.bias[1], 0.023295);
	EXPECT_DOUBLE_EQ(sc->accel.bias[2], -0.03593);
	EXPECT_DOUBLE_EQ(sc->accel.scale[0], 0.00775);
	EXPECT_DOUBLE_EQ(sc->accel.scale[1], 0.008838);
	EXPECT_DOUBLE_EQ(sc->accel.scale[2], 0.008041);
	EXPECT_DOUBLE_EQ(sc->accel.misalign[0], -0.00086);
	EXPECT_DOUBLE_EQ(sc->accel.misalign[1], 0.01142);
	EXPECT_DOUBLE_EQ(sc->accel.misalign[2], -0.00049);
	EXPECT_DOUBLE_EQ(sc->accel_noise.density, ADIS_ACCEL_NOISE_DENSITY_G_RTHZ);
	EXPECT_DOUBLE_EQ(sc->gyro_noise.density, ADIS_GYRO_NOISE_DENSITY_DPS_RTHZ);
	EXPECT_DOUBLE_EQ(sc->gravity_mps2, mpcal_normal_gravity(39.36, 200));
	EXPECT_EQ(sc->flash[ADIS_REG_SMPL_PRD / 2], ADIS_SMPL_PRD_DEFAULT);
	EXPECT_EQ(sc->flash[ADIS_REG_SENS_AVG / 2], ADIS_SENS_AVG_DEFAULT);
}

// Eq. 10: M = [1+sx 0 0; -theta_yz 1+sy 0; theta_zx -theta_zy 1+sz], l = M f + b.
TEST(Scenario, Eq10SignConvention)
{
	auto sc = parse("mpcal-scenario 1\naccel bias 0.1 0.2 0.3\naccel scale 0.01 0.02 0.03\n"
	                "accel misalign 0.001 0.002 0.003\naccel nonlinear 0.004 0.005 0.006\n"
	                "rest 1\n");
	double out[3];
	const double fx[3] = {1, 0, 0}, fy[3] = {0, 1, 0}, fz[3] = {0, 0, 2};
	adis_emu_accel_model(sc.get(), fx, 25, out);
	EXPECT_DOUBLE_EQ(out[0], 1.01 + 0.004 + 0.1);
	EXPECT_DOUBLE_EQ(out[1], -0.001 + 0.2);
	EXPECT_DOUBLE_EQ(out[2], 0.002 + 0.3);
	adis_emu_accel_model(sc.get(), fy, 25, out);
	EXPECT_DOUBLE_EQ(out[0], 0.1);
	EXPECT_DOUBLE_EQ(out[1], 1.02 + 0.005 + 0.2);
	EXPECT_DOUBLE_EQ(out[2], -0.003 + 0.3);
	adis_emu_accel_model(sc.get(), fz, 25, out);
	EXPECT_DOUBLE_EQ(out[2], 2 * 1.03 + 4 * 0.006 + 0.3);
	// temperature terms relative to 25 C
	auto t =
	    parse("mpcal-scenario 1\naccel bias 0 0 0\naccel scale 0 0 0\naccel misalign 0 0 0\n"
	          "accel bias_tempco 0.004 0 0\naccel scale_tempco 0 1e-4 0\nrest 1\n");
	adis_emu_accel_model(t.get(), fy, 35, out);
	EXPECT_NEAR(out[0], 0.04, 1e-15);
	EXPECT_NEAR(out[1], 1.001, 1e-15);
}

// Orientation: roll/pitch/yaw (Z-Y-X) body to ENU; at rest the accelerometers
// read +1 g on the axis pointing up.
TEST(Scenario, OrientationConvention)
{
	auto sc =
	    parse("mpcal-scenario 1\nrest 1\npose 0 -90 0 1\npose 90 0 0 1\npose 180 0 0 1\n");
	const double want[4][3] = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {0, 0, -1}};
	const double g = sc->gravity_mps2 / MPCAL_STANDARD_GRAVITY_MPS2;
	for (int p = 0; p < 4; p++) {
		uint64_t t0, t1;
		ASSERT_EQ(adis_emu_scenario_pose_interval(sc.get(), p, &t0, &t1), 0);
		adis_emu_truth tr;
		adis_emu_scenario_truth_at(sc.get(), t0 + 1, &tr);
		EXPECT_EQ(tr.pose, p);
		for (int k = 0; k < 3; k++)
			EXPECT_NEAR(tr.f_g[k], want[p][k] * g, 1e-12) << "pose " << p;
	}
}

TEST(Scenario, ErrorsNameFileAndLine)
{
	struct {
		const char *text, *msg;
	} cases[] = {
	    {"", "<text>:1: empty scenario"},
	    {"rest 1\n", "<text>:1: the first line must be 'mpcal-scenario 1'"},
	    {"mpcal-scenario 2\nrest 1\n", "<text>:1: scenario format version 2 is not supported"},
	    {"# comment\n\nmpcal-scenario 1\nfrobnicate 3\n",
	     "<text>:4: unknown keyword 'frobnicate'"},
	    {"mpcal-scenario 1\naccel bias 1 2\n", "<text>:2: 'accel' takes 3 numbers, got 2"},
	    {"mpcal-scenario 1\naccel bias 1 2 x\n", "<text>:2: 'x' is not a number"},
	    {"mpcal-scenario 1\naccel wobble 1\n", "<text>:2: unknown accel parameter 'wobble'"},
	    {"mpcal-scenario 1\nrest 1\norientation 0 0 0\n",
	     "<text>:3: 'orientation' sets the start"},
	    {"mpcal-scenario 1\nrest -1\n", "<text>:2: duration -1 s must be in"},
	    {"mpcal-scenario 1\nfault alarm 2 1 1\n",
	     "<text>:2: fault window must end after it starts"},
	    {"mpcal-scenario 1\nfault melt 1 2\n", "<text>:2: unknown fault 'melt'"},
	    {"mpcal-scenario 1\nfault selftest_fail 1 2 qq\n", "<text>:2: 'qq' is not an axis"},
	    {"mpcal-scenario 1\nregister STATUS 1\n", "<text>:2: 'STATUS' is not a nonvolatile"},
	    {"mpcal-scenario 1\nregister SMPL_PRD 0x1FF\n", "<text>:2: SMPL_PRD has 8 bits"},
	    {"mpcal-scenario 1\nplate sideways 10 5\n", "<text>:2: axis 'sideways' is not"},
	    {"mpcal-scenario 1\nplate up 10 5 spin=3\n", "<text>:2: unknown option 'spin=3'"},
	    {"mpcal-scenario 1\npose 0 0 0\n", "<text>:2: 'pose' takes ROLL PITCH YAW DWELL_S"},
	    {"mpcal-scenario 1\nsite 95 0\n", "<text>:2: site latitude must be in"},
	    {"mpcal-scenario 1\ngravity 3.7\n", "<text>:2: gravity 3.7 m/s2 is not on Earth"},
	    {"mpcal-scenario 1\nname x\n", "no fixture script"},
	    {"mpcal-scenario 1\nrest 1 label=abcdefghijklmnopqrstuvwxyz0123456789\n",
	     "<text>:2: label longer than 31 characters"},
	    {"mpcal-scenario 1\ntemperature ambient_at 10 20\ntemperature ambient_at 5 21\n",
	     "<text>:3: ambient_at times must increase"},
	};
	for (auto &c : cases) {
		adis_emu_scenario *sc = nullptr;
		char err[256] = "";
		EXPECT_NE(adis_emu_scenario_parse(c.text, &sc, err, sizeof err), 0) << c.text;
		EXPECT_EQ(sc, nullptr);
		EXPECT_NE(std::string(err).find(c.msg), std::string::npos)
		    << "got: " << err << "\nwant: " << c.msg;
	}
	adis_emu_scenario *sc = nullptr;
	char err[256];
	EXPECT_NE(adis_emu_scenario_load("/nonexistent/a.scn", &sc, err, sizeof err), 0);
	EXPECT_NE(std::string(err).find("/nonexistent/a.scn:0: cannot open"), std::string::npos);
	// a file error names the file
	const std::string p = std::string(MPCAL_BINARY_DIR) + "/emu_bad_scenario.scn";
	{
		std::ofstream f(p);
		f << "mpcal-scenario 1\nrest 1\nlever_arm 1\n";
	}
	EXPECT_NE(adis_emu_scenario_load(p.c_str(), &sc, err, sizeof err), 0);
	EXPECT_NE(std::string(err).find(p + ":3: 'lever_arm' takes 3 numbers"), std::string::npos)
	    << err;
	std::remove(p.c_str());
}

TEST(Scenario, ParsesEveryKeyword)
{
	auto sc = parse("mpcal-scenario 1\nname full\nsite 45 100\ngravity 9.81\nclock_ppm -20\n"
	                "supply 5.1 0.01\naux_adc 1.25\nlever_arm 0.1 0.2 0.3\n"
	                "gyro g_sensitivity 1 2 3 4 5 6 7 8 9\ngyro g_comp_residual 0.5\n"
	                "gyro random_walk 1e-4\naccel bias_instability 1e-3 50\n"
	                "temperature ambient_at 0 20\ntemperature ambient_at 100 30\n"
	                "temperature warmup 5 20\ntemperature axis_offset 0 1 2\n"
	                "register SENS_AVG 0x0204\nregister XACCL_OFF 12\n"
	                "fault disconnect_zeros 1 2 drdy_stops\nfault supply 3 4 4.5\n"
	                "orientation 10 20 30\nrest 2 label=a\nmove 0 0 0 1\n"
	                "plate 0,0,1 30 12 ramp=2 label=b\npose 0 90 0 3 move=1.5 label=c\n");
	EXPECT_STREQ(sc->name, "full");
	EXPECT_DOUBLE_EQ(sc->gravity_mps2, 9.81);
	EXPECT_DOUBLE_EQ(sc->clock_ppm, -20);
	EXPECT_DOUBLE_EQ(sc->gyro_g_sens[1][2], 6);
	EXPECT_EQ(sc->n_ambient, 2);
	EXPECT_EQ(sc->flash[ADIS_REG_SENS_AVG / 2], 0x0204);
	EXPECT_EQ(sc->n_faults, 2);
	EXPECT_EQ(sc->faults[0].mask, 1);
	EXPECT_EQ(sc->faults[1].kind, ADIS_EMU_FAULT_SUPPLY);
	EXPECT_EQ(adis_emu_scenario_duration_ns(sc.get()), (2 + 1 + 16 + 1.5 + 3) * 1000000000ull);
	uint64_t t0, t1;
	double ax[3], rate;
	ASSERT_EQ(adis_emu_scenario_plate_interval(sc.get(), 0, &t0, &t1, ax, &rate), 0);
	EXPECT_EQ(t0, 5000000000ull);
	EXPECT_EQ(t1, 17000000000ull);
	EXPECT_DOUBLE_EQ(rate, 30);
	// the ambient profile is piecewise linear
	adis_emu_truth tr;
	adis_emu_scenario_truth_at(sc.get(), 50000000000ull, &tr);
	EXPECT_NEAR(tr.temp_c[1], 25 + 1 + 5 * (1 - std::exp(-50.0 / 20)), 1e-9);
}

TEST(Scenario, TruthFile)
{
	auto sc = load("six_position.scn");
	const std::string p = std::string(MPCAL_BINARY_DIR) + "/emu_truth_test.json";
	char err[256];
	ASSERT_EQ(adis_emu_scenario_write_truth(sc.get(), p.c_str(), err, sizeof err), 0) << err;
	std::ifstream f(p);
	std::stringstream ss;
	ss << f.rdbuf();
	const std::string j = ss.str();
	for (const char *key :
	     {"\"format\": \"mpcal-emulator-truth\"", "\"accelerometer\"", "\"gyroscope\"",
	      "\"misalignment\": {\"yz\": -0.00085999999999999998", "\"poses\"", "\"z_down\"",
	      "\"expected_accel_g\"", "\"temperature_timeline\"", "\"gravity_mps2\""})
		EXPECT_NE(j.find(key), std::string::npos) << key;
	int depth = 0, min_depth = 0;
	for (char c : j) {
		depth += (c == '{' || c == '[') - (c == '}' || c == ']');
		min_depth = std::min(min_depth, depth);
	}
	EXPECT_EQ(depth, 0);
	EXPECT_EQ(min_depth, 0);
	// the run version adds the seed
	EmuPtr e(adis_emu_create(sc.get(), 77));
	ASSERT_EQ(adis_emu_write_truth(e.get(), p.c_str()), 0);
	std::ifstream g(p);
	std::stringstream s2;
	s2 << g.rdbuf();
	EXPECT_NE(s2.str().find("\"seed\": 77"), std::string::npos);
	std::remove(p.c_str());
	EXPECT_NE(adis_emu_scenario_write_truth(sc.get(), "/nonexistent/t.json", err, sizeof err),
	          0);
	// labels are escaped as JSON strings
	auto q = parse("mpcal-scenario 1\nname we\\ird\nrest 1 label=a\"b\n");
	ASSERT_EQ(adis_emu_scenario_write_truth(q.get(), p.c_str(), err, sizeof err), 0) << err;
	std::ifstream h(p);
	std::stringstream s3;
	s3 << h.rdbuf();
	EXPECT_NE(s3.str().find("\"label\": \"a\\\"b\""), std::string::npos) << s3.str();
	EXPECT_NE(s3.str().find("\"scenario\": \"we\\\\ird\""), std::string::npos);
	std::remove(p.c_str());
}

} // namespace

namespace
{

// The fixture's orientation is continuous: every move and plate segment ends
// where the next segment starts, including moves of about 180 degrees (where
// the rotation axis comes from the symmetric part of the rotation matrix).
TEST(Scenario, FixtureIsContinuous)
{
	const char *files[] = {"paper39.scn", "six_position.scn", "rate_plate.scn"};
	std::vector<ScenarioPtr> scs;
	for (const char *f : files)
		scs.push_back(load(f));
	scs.push_back(parse("mpcal-scenario 1\nrest 1\npose 180 0 0 1 move=2\npose 0 0 0 1\n"
	                    "pose 0 179.9 0 1\npose 90 -90 45 1\npose -90 90 -135 1\n"));
	for (auto &sc : scs) {
		const uint64_t end = adis_emu_scenario_duration_ns(sc.get());
		const uint64_t dt = 1000000; // 1 ms
		adis_emu_truth prev;
		adis_emu_scenario_truth_at(sc.get(), 0, &prev);
		const double we = MPCAL_EARTH_RATE_RADPS / MPCAL_DEG2RAD;
		for (uint64_t t = dt; t <= end + dt; t += dt) {
			adis_emu_truth cur;
			adis_emu_scenario_truth_at(sc.get(), t, &cur);
			// angle of prev^T cur
			double tr = 0;
			for (int i = 0; i < 3; i++)
				for (int k = 0; k < 3; k++)
					tr += prev.r_nb[k][i] * cur.r_nb[k][i];
			const double ang = std::acos(std::max(-1.0, std::min(1.0, (tr - 1) / 2)));
			const double w0 = std::sqrt(prev.w_dps[0] * prev.w_dps[0] +
			                            prev.w_dps[1] * prev.w_dps[1] +
			                            prev.w_dps[2] * prev.w_dps[2]);
			const double w1 =
			    std::sqrt(cur.w_dps[0] * cur.w_dps[0] + cur.w_dps[1] * cur.w_dps[1] +
			              cur.w_dps[2] * cur.w_dps[2]);
			const double bound =
			    (std::max(w0, w1) + we) * MPCAL_DEG2RAD * 1e-3 * 1.01 + 1e-7;
			ASSERT_LE(ang, bound) << sc->name << " at t = " << (double)t * 1e-9 << " s";
			prev = cur;
		}
	}
}

} // namespace
