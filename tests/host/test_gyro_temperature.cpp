// The gyro scale's temperature coefficients (core/gyro_motion): fitted from the motions
// between the poses of the ramp scenario (common/scenarios/ramp.scn, about 30 C of
// poses, the gyro's scale tempco 600, -400 and 300 ppm/C) and from known-angle turns on
// a temperature ramp, jointly with the other gyro parameters; left out, with the span needed said,
// when the rotations' temperatures do not determine them to the sigma asked; applied by mpcal
// apply.
#include "core/calibration.hpp"
#include "temperature_session.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

using namespace mpcal;

namespace
{

const std::string kScn = std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/";

// The ramp with the emulated unit's bias instability off: the fits weight white noise.
emu::Scenario white_ramp()
{
	emu::Scenario sc = emu::load(kScn + "ramp.scn");
	sc->gyro_noise.bias_instability = 0;
	sc->accel_noise.bias_instability = 0;
	return sc;
}

} // namespace

TEST(GyroScaleTempco, RampMotionsRecoverTheCoefficients)
{
	const emu::Scenario sc = white_ramp();
	MotionCalOptions mo;
	const tempsession::Result r = tempsession::run(*sc, 5, 1, mo);
	ASSERT_TRUE(r.gyro.converged);
	ASSERT_EQ(r.gyro.scale_tempco_order, 1) << r.gyro.scale_tempco_note;
	EXPECT_NE(r.gyro.scale_tempco_note.find("fitted"), std::string::npos);
	EXPECT_GE(r.gyro.rotation_tmax - r.gyro.rotation_tmin, 25.0);
	EXPECT_EQ(r.gyro.reference_c, r.gyro_temp.reference_c);
	for (int i = 0; i < 3; ++i) {
		const double ks = r.gyro.ks(i, 0), sigma = r.gyro.ks_sigma(i, 0),
		             truth = sc->gyro.scale_tempco[i];
		std::printf("ks %c: %+.4e truth %+.4e sigma %.2e white %.2e jackknife %.2e\n",
		            "xyz"[i], ks, truth, sigma, r.gyro.ks_sigma_white(i, 0),
		            r.gyro.ks_sigma_jackknife(i, 0));
		EXPECT_GT(sigma, 0);
		EXPECT_LT(sigma, 0.1 * std::fabs(truth)) << "xyz"[i];
		EXPECT_GE(sigma, r.gyro.ks_sigma_white(i, 0));
		EXPECT_TRUE(std::isfinite(r.gyro.ks_sigma_jackknife(i, 0)));
		EXPECT_NEAR(ks, truth, 3 * sigma) << "xyz"[i];
		// the bias's, from the rests
		EXPECT_NEAR(r.gyro_temp.kb(i, 0), sc->gyro.bias_tempco[i],
		            3 * r.gyro_temp.kb_sigma(i, 0))
		    << "xyz"[i];
	}
}

// turns.scn's poses and faces, its faces repeated in four rounds (one turn each way about
// each axis vertical per round, the up faces and the down faces in turn) on an ambient
// ramp of 36 C: each axis' turns spread over the ramp.
TEST(GyroScaleTempco, TurnsAcrossTemperatureRecoverTheCoefficients)
{
	std::ifstream in(kScn + "turns.scn");
	std::stringstream text;
	std::string line;
	while (std::getline(in, line) && line.rfind("pose 0 0 0", 0) != 0)
		text << line << "\n"; // up to the faces
	const char *faces[2][3] = {
	    {"pose 0 0 0 6 label=zup", "pose 0 -90 0 6 label=xup", "pose -90 0 0 6 label=yup"},
	    {"pose 180 0 0 6 label=zdown", "pose 0 90 0 6 label=xdown",
	     "pose 90 0 0 6 label=ydown"}};
	for (int round = 0; round < 4; ++round)
		for (int a = 0; a < 3; ++a) {
			const char ax = "zxy"[a];
			text << faces[round % 2][a] << "\nturn " << ax << " 360 4\nrest 6\nturn "
			     << ax << " -360 4\nrest 6\n";
		}
	text << "temperature ambient_at 0 0\ntemperature ambient_at 450 36\n"
	        "gyro scale_tempco 600e-6 -400e-6 300e-6\n"
	        "gyro bias_tempco 0.1 -0.07 0.04\n"
	        "gyro bias_instability 0 100\naccel bias_instability 0 100\n";
	const std::string path = std::string(MPCAL_BINARY_DIR) + "/tests/host/turns_ramp.scn";
	std::ofstream(path) << text.str();
	const emu::Scenario sc = emu::load(path);
	MotionCalOptions mo;
	mo.method = GyroMethod::Turns;
	mo.turn_angle_deg = 360;
	const tempsession::Result r = tempsession::run(*sc, 3, 1, mo);
	ASSERT_TRUE(r.gyro.converged);
	ASSERT_EQ(r.gyro.scale_tempco_order, 1) << r.gyro.scale_tempco_note;
	EXPECT_GE(r.gyro.used.size(), 12u);
	for (int i = 0; i < 3; ++i) {
		const double ks = r.gyro.ks(i, 0), sigma = r.gyro.ks_sigma(i, 0),
		             truth = sc->gyro.scale_tempco[i];
		std::printf("turns ks %c: %+.4e truth %+.4e sigma %.2e jackknife %.2e\n", "xyz"[i],
		            ks, truth, sigma, r.gyro.ks_sigma_jackknife(i, 0));
		EXPECT_GT(sigma, 0);
		EXPECT_NEAR(ks, truth, 3 * sigma) << "xyz"[i];
	}
}

TEST(GyroScaleTempco, TooLittleSpanForTheSigmaAskedLeavesThemOutAndSaysTheSpan)
{
	const emu::Scenario sc = white_ramp();
	MotionCalOptions mo;
	mo.max_scale_tempco_sigma = 1e-7;
	const tempsession::Result r = tempsession::run(*sc, 5, 1, mo);
	ASSERT_TRUE(r.gyro.converged); // the rest of the gyro is fitted as without a model
	EXPECT_EQ(r.gyro.scale_tempco_order, 0);
	EXPECT_TRUE(r.gyro.ks.isZero());
	EXPECT_TRUE(r.gyro.ks_sigma.array().isNaN().all());
	const std::string &n = r.gyro.scale_tempco_note;
	EXPECT_NE(n.find("not fitted: the rotations span"), std::string::npos) << n;
	EXPECT_NE(n.find("--max-gyro-scale-tempco-sigma 1e-07"), std::string::npos) << n;
	// the span said: the sigma at 1e-4-ish needs some hundred times the span
	const size_t at = n.find("spread over about ");
	ASSERT_NE(at, std::string::npos) << n;
	const double need = std::stod(n.substr(at + 18));
	EXPECT_GT(need, 10 * (r.gyro.rotation_tmax - r.gyro.rotation_tmin)) << n;
	// the scale is then the session's mean
	for (int i = 0; i < 3; ++i)
		EXPECT_TRUE(std::isfinite(r.gyro.p[3 + i]));
}

TEST(GyroScaleTempco, NoTemperatureModelNoCoefficients)
{
	const emu::Scenario sc = white_ramp();
	MotionCalOptions mo;
	const tempsession::Result r = tempsession::run(*sc, 5, 1, mo);
	MotionCalOptions none;
	none.latitude_deg = sc->latitude_deg;
	const MotionCalResult g = calibrate_gyro_motions({r.det}, r.acc, none);
	EXPECT_EQ(g.scale_tempco_order, 0);
	EXPECT_EQ(g.scale_tempco_note, "not fitted (no temperature model)");
	// the motions' residuals without the coefficients: worse than with them
	EXPECT_GT(g.rms_rad, 1.2 * r.gyro.rms_rad);
}

TEST(GyroScaleTempco, TheFileCarriesThemAndApplyUsesThem)
{
	const emu::Scenario sc = white_ramp();
	MotionCalOptions mo;
	const tempsession::Result r = tempsession::run(*sc, 5, 1, mo);
	Calibration cal;
	cal.set_gyro_motions(r.gyro, "deg/s", sc->gravity_mps2, 1.0);
	ASSERT_TRUE(cal.gyroscope);
	set_temperature_model(*cal.gyroscope, r.gyro_temp);
	set_scale_temperature_terms(*cal.gyroscope, r.gyro);
	const TemperatureTerms &T = *cal.gyroscope->temperature;
	for (int i = 0; i < 3; ++i) {
		EXPECT_EQ(T.ks[i], r.gyro.ks(i, 0));
		EXPECT_EQ(T.sigma(i, 1), r.gyro.ks_sigma(i, 0));
		EXPECT_EQ(T.sigma_jackknife(i, 1), r.gyro.ks_sigma_jackknife(i, 0));
	}
	// written and read back
	const Calibration back = Calibration::from_json(cal.to_json(), "back");
	ASSERT_TRUE(back.gyroscope && back.gyroscope->temperature);
	EXPECT_NEAR(back.gyroscope->temperature->ks[0], T.ks[0], 1e-12);
	// mpcal apply: a rate at 10 C from the reference is divided by the scale there
	Series s;
	s.t = {0.0};
	s.acc = {Eigen::Vector3d(0, 0, 1)};
	s.temp = {T.reference_c + 10};
	const Eigen::Matrix3d K0 = cal.gyroscope->frame->k_matrix(cal.gyroscope->p);
	Vec9 q = T.at(cal.gyroscope->p, T.reference_c + 10);
	const Eigen::Matrix3d Kt = cal.gyroscope->frame->k_matrix(q);
	const Eigen::Vector3d w(30, -20, 10);
	const Eigen::Vector3d Gf = cal.gyroscope->frame->g * Eigen::Vector3d(0, 0, 1);
	s.gyr = {Eigen::Vector3d(Kt * w + q.head<3>() + Gf)};
	cal.apply(s);
	EXPECT_LT((s.gyr[0] - w).norm(), 1e-9);
	EXPECT_GT((K0 - Kt).diagonal().cwiseAbs().minCoeff(), 1e-3);
}
