// The gyro from the motions between poses and from known-angle turns
// (core/gyro_motion): the attitude integrator, the detector's motion samples, the
// fits on the shipped emulator sessions against the emulator's truth, and the
// observability errors.
#include "core/calibrate.hpp"
#include "core/detect.hpp"
#include "core/errors.hpp"
#include "core/gyro_motion.hpp"
#include "emu_session.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

using namespace mpcal;

namespace
{

const std::string kScn = std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/";

// The truth of the motion model's parameters: eq. 1 of the emulated gyro, no upper
// triangle (the emulator's gyro triad has eq. 1's form in the body frame, which the
// accelerometer's calibration gives), G in deg/s per g.
Eigen::VectorXd motion_truth(const adis_emu_scenario &sc, bool g)
{
	Eigen::VectorXd t = Eigen::VectorXd::Zero(g ? kMotionParamsG : kMotionParams);
	t.head<9>() = emu::gyro_truth(sc);
	if (g)
		for (int k = 0; k < 9; ++k)
			t[kMotionParams + k] = sc.gyro_g_sens[k / 3][k % 3];
	return t;
}

struct Session {
	Series s;
	Detection det;
	AccelCalResult acc;
};

// The emulated unit's bias instability off: its wander moves the session's mean bias
// away from the truth by about its sigma (0.015 deg/s), more than the white noise's.
emu::Scenario white(const std::string &file)
{
	emu::Scenario sc = emu::load(kScn + file);
	sc->gyro_noise.bias_instability = 0;
	sc->accel_noise.bias_instability = 0;
	return sc;
}

Session detect_and_fit_accel(const emu::Scenario &sc, uint64_t seed)
{
	Session r;
	r.s = emu::run(*sc, seed);
	DetectOptions d;
	d.keep_motions = true;
	r.det = detect(r.s, d);
	AccelCalOptions ao;
	ao.fit.jackknife = false;
	r.acc = calibrate_accelerometer({r.det}, sc->gravity_mps2 / 9.80665, "g", ao);
	return r;
}

std::string scenario_file(const std::string &name, const std::string &text)
{
	const std::string p = std::string(MPCAL_BINARY_DIR) + "/tests/host/" + name;
	std::ofstream(p) << text;
	return p;
}

} // namespace

TEST(Attitude, ExactForAConstantRateOnJitteredTimes)
{
	std::mt19937 rng(7);
	std::uniform_real_distribution<double> jitter(-0.4e-3, 0.4e-3);
	const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.5, 0.8).normalized();
	const double rate = 4.0; // rad/s
	std::vector<double> t;
	std::vector<Eigen::Vector3d> w;
	for (int i = 0; i <= 400; ++i) {
		t.push_back(i * 0.005 + (i > 0 && i < 400 ? jitter(rng) : 0.0));
		w.push_back(axis * rate);
	}
	const Eigen::Matrix3d C = integrate_attitude(t, w);
	const Eigen::Matrix3d want = Eigen::AngleAxisd(rate * 2.0, axis).toRotationMatrix();
	EXPECT_LT((C - want).norm(), 1e-12);
}

TEST(Attitude, ComposesRotationsInBodyOrder)
{
	// 90 deg about x, then 90 deg about the (new) z: C = Rx Rz
	std::vector<double> t;
	std::vector<Eigen::Vector3d> w;
	for (int i = 0; i <= 200; ++i) {
		t.push_back(i * 0.01);
		w.push_back(Eigen::Vector3d::UnitX() * (M_PI / 2));
	}
	for (int i = 0; i <= 100; ++i) {
		t.push_back(2.0 + 0.001 + i * 0.01);
		w.push_back(Eigen::Vector3d::UnitZ() * (M_PI / 2));
	}
	// the one interval across the switch mixes the two rates: compare the two halves
	std::vector<double> t1(t.begin(), t.begin() + 101), t2(t.begin() + 201, t.end());
	std::vector<Eigen::Vector3d> w1(w.begin(), w.begin() + 101), w2(w.begin() + 201, w.end());
	const Eigen::Matrix3d C = integrate_attitude(t1, w1) * integrate_attitude(t2, w2);
	const Eigen::Matrix3d want = (Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()) *
	                              Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()))
	                                 .toRotationMatrix();
	EXPECT_LT((C - want).norm(), 1e-9);
}

TEST(MotionDetector, KeepsTheMotionsBetweenPoses)
{
	const emu::Scenario sc = emu::load(kScn + "handheld.scn");
	const Series s = emu::run(*sc, 3);
	DetectOptions d;
	d.keep_motions = true;
	const Detection det = detect(s, d);
	EXPECT_EQ(det.kept_static(), 41u); // start, 40 poses (the last one with the final rest)
	ASSERT_EQ(det.motions.size(), 40u);
	for (const Motion &m : det.motions) {
		EXPECT_TRUE(m.unusable.empty()) << m.unusable;
		EXPECT_EQ(m.to, m.from + 1);
		ASSERT_GE(m.samples.size(), 2u);
		// from the end of one pose to the start of the next, every sample
		EXPECT_DOUBLE_EQ(m.samples.front().t, det.intervals[m.from].t1);
		EXPECT_DOUBLE_EQ(m.samples.back().t, det.intervals[m.to].t0);
		EXPECT_EQ(m.n, m.samples.size());
	}
	DetectOptions off;
	EXPECT_TRUE(detect(s, off).motions.empty());
}

TEST(MotionDetector, SaysWhyAMotionLongerThanTheCapIsNotKept)
{
	// 15 s still, 180 s of a wobbling rotation (never still), 15 s still
	Series s;
	s.source = "synthetic";
	s.accel_unit = AccelUnit::G;
	s.gyro_unit = GyroUnit::DPS;
	std::mt19937 rng(1);
	std::normal_distribution<double> n(0.0, 1.0);
	const double fs = 200.0;
	for (int i = 0; i < static_cast<int>(210 * fs); ++i) {
		const double t = i / fs;
		const bool moving = t >= 15 && t < 195;
		s.t.push_back(t);
		s.acc.push_back(
		    Eigen::Vector3d(0.002 * n(rng), 0.002 * n(rng), 1 + 0.002 * n(rng)));
		const double w = moving ? 30.0 * std::sin(2 * M_PI * 0.5 * t) : 0.0;
		s.gyr.push_back(Eigen::Vector3d(w + 0.5 * n(rng), 0.5 * n(rng), 0.5 * n(rng)));
	}
	DetectOptions d;
	d.keep_motions = true;
	d.noise = NoiseReference::Rest;
	const Detection det = detect(s, d);
	ASSERT_EQ(det.motions.size(), 1u);
	EXPECT_NE(det.motions[0].unusable.find("longer than 32768 samples"), std::string::npos)
	    << det.motions[0].unusable;
	EXPECT_TRUE(det.motions[0].samples.empty());
	EXPECT_GT(det.motions[0].n, Detection::kMaxMotionSamples);
}

// One seed of each shipped session: the fit recovers the emulator's truth within
// four of its sigma (the Monte Carlo in tests/chain checks the sigma themselves).
void expect_truth(const MotionCalResult &r, const Eigen::VectorXd &truth)
{
	ASSERT_EQ(r.p.size(), truth.size());
	for (int k = 0; k < r.p.size(); ++k)
		EXPECT_LT(std::fabs(r.p[k] - truth[k]), 4.0 * r.sigma[k])
		    << kMotionParamNames[static_cast<size_t>(k)] << " " << r.p[k] << " truth "
		    << truth[k] << " sigma " << r.sigma[k];
}

TEST(GyroPoses, HandHeldSessionRecoversTheTruth)
{
	const emu::Scenario sc = white("handheld.scn");
	const Session S = detect_and_fit_accel(sc, 11);
	MotionCalOptions o;
	o.latitude_deg = sc->latitude_deg;
	const MotionCalResult r = calibrate_gyro_motions({S.det}, S.acc, o);
	EXPECT_TRUE(r.converged);
	EXPECT_TRUE(r.g_fitted) << r.g_note;
	EXPECT_EQ(r.used.size(), 40u);
	EXPECT_LT(r.chi2, 1.5 * r.dof);
	expect_truth(r, motion_truth(*sc, true));
	// scales and angles to about 1e-4 rad from 41 hand motions
	for (int k = 3; k < kMotionParams; ++k)
		EXPECT_LT(r.sigma[k], 5e-4) << kMotionParamNames[static_cast<size_t>(k)];
	for (int k = 0; k < r.n; ++k)
		EXPECT_TRUE(std::isfinite(r.sigma_jackknife[k]));
}

TEST(GyroPoses, Paper39SessionAloneGivesTheGyro)
{
	const emu::Scenario sc = white("paper39.scn");
	const Session S = detect_and_fit_accel(sc, 5);
	MotionCalOptions o;
	o.latitude_deg = sc->latitude_deg;
	const MotionCalResult r = calibrate_gyro_motions({S.det}, S.acc, o);
	EXPECT_TRUE(r.converged);
	expect_truth(r, motion_truth(*sc, true));
}

namespace
{
// turns.scn's 360-degree turns at its site
MotionCalOptions turns_options(const adis_emu_scenario &sc)
{
	MotionCalOptions o;
	o.method = GyroMethod::Turns;
	o.turn_angle_deg = 360;
	o.latitude_deg = sc.latitude_deg;
	return o;
}
} // namespace

TEST(GyroTurns, KnownAngleTurnsRecoverTheTruth)
{
	const emu::Scenario sc = white("turns.scn");
	const Session S = detect_and_fit_accel(sc, 2);
	MotionCalOptions o = turns_options(*sc);
	const MotionCalResult r = calibrate_gyro_motions({S.det}, S.acc, o);
	EXPECT_TRUE(r.converged);
	EXPECT_EQ(r.used.size(), 12u);
	// the moves from one pose to the next are listed, not used
	ASSERT_EQ(r.not_used.size(), 18u);
	EXPECT_NE(r.not_used[0].find("not the --turn-angle 360"), std::string::npos)
	    << r.not_used[0];
	expect_truth(r, motion_truth(*sc, true));
}

TEST(GyroTurns, NeedsTheTurnAngle)
{
	MotionCalOptions o;
	o.method = GyroMethod::Turns;
	EXPECT_THROW(calibrate_gyro_motions({}, AccelCalResult{}, o), UsageError);
}

// The error names what to add.
std::string fit_error(const std::string &scn_text, GyroMethod method = GyroMethod::Poses)
{
	const emu::Scenario sc = emu::load(scenario_file("gyro_obs.scn", scn_text));
	const Series s = emu::run(*sc, 1);
	DetectOptions d;
	d.keep_motions = true;
	const Detection det = detect(s, d);
	// the accelerometer's calibration as the emulator's truth: these sessions are too
	// poor for the accelerometer fit
	AccelCalResult acc;
	acc.fit.p = emu::accel_truth(*sc);
	acc.target = 1.0;
	MotionCalOptions o;
	o.method = method;
	o.turn_angle_deg = 360;
	try {
		calibrate_gyro_motions({det}, acc, o);
	} catch (const FitError &e) {
		return e.what();
	}
	return "";
}

const char *kHead = "mpcal-scenario 1\nregister SMPL_PRD 0x07\nrest 20\n";

TEST(GyroObservability, MotionsAboutOneAxisOnlyNameTheOthers)
{
	std::string scn = kHead;
	for (int k = 0; k < 14; ++k)
		scn += std::string("turn x ") + (k % 2 ? "-" : "") + "120 1.2\nrest 4\n";
	const std::string m = fit_error(scn);
	EXPECT_NE(m.find("add rotations about y and z"), std::string::npos) << m;
	EXPECT_NE(m.find("do not determine"), std::string::npos) << m;
}

TEST(GyroObservability, TooFewMotionsSayHowMany)
{
	std::string scn = kHead;
	scn += "turn x 90 1\nrest 4\nturn y 90 1\nrest 4\nturn z 90 1\nrest 4\n";
	const std::string m = fit_error(scn);
	EXPECT_NE(m.find("3 usable motions between poses"), std::string::npos) << m;
	EXPECT_NE(m.find("needs at least 9"), std::string::npos) << m;
}

TEST(GyroObservability, TurnsAboutTheVerticalZOnlyAskForXAndYVertical)
{
	std::string scn = kHead;
	for (int k = 0; k < 10; ++k)
		scn += std::string("turn z ") + (k % 2 ? "-" : "") + "360 4\nrest 4\n";
	const std::string m = fit_error(scn, GyroMethod::Turns);
	EXPECT_NE(m.find("add turns with x and y vertical"), std::string::npos) << m;
}

// turns.scn's twelve turns as a stopwatch gives them: the scripted starts and ends
// (30 s rest, twelve 9 s poses, then per face a 9 s pose, turn, 6 s rest, turn, 6 s
// rest) widened by 0.2 s into the motion on each side (the detector's poses end about
// 0.4 s inside the scripted rests).
std::vector<TurnInterval> turns_scn_intervals()
{
	std::vector<TurnInterval> v;
	for (int face = 0; face < 6; ++face)
		for (int k = 0; k < 2; ++k) {
			const double t0 = 147.0 + 29.0 * face + 10.0 * k;
			v.push_back({0, t0 - 0.2, t0 + 4.2});
		}
	return v;
}

TEST(GyroTurns, TurnsGivenByTimeRecoverTheTruth)
{
	const emu::Scenario sc = white("turns.scn");
	const Session S = detect_and_fit_accel(sc, 2);
	MotionCalOptions o = turns_options(*sc);
	o.turn_intervals = turns_scn_intervals();
	const MotionCalResult r = calibrate_gyro_motions({S.det}, S.acc, o);
	EXPECT_TRUE(r.converged);
	EXPECT_EQ(r.used.size(), 12u);
	// the moves between the poses are no turns: listed as not used, none of the turns
	EXPECT_FALSE(r.not_used.empty());
	for (const std::string &s : r.not_used)
		EXPECT_NE(s.find("no turn of --turns in it"), std::string::npos) << s;
	std::printf("%zu motions without a given turn\n", r.not_used.size());
	expect_truth(r, motion_truth(*sc, true));
	// the same turns as the ones found between the rests, integrated over 0.4 s less of
	// their still ends (another draw of those samples' noise): the same fit within
	// 1.5 sigma
	o.turn_intervals.clear();
	const MotionCalResult found = calibrate_gyro_motions({S.det}, S.acc, o);
	for (int k = 0; k < r.n; ++k)
		EXPECT_LT(std::fabs(r.p[k] - found.p[k]), 1.5 * found.sigma[k])
		    << kMotionParamNames[static_cast<size_t>(k)];
}

// The error for a turn given by time, empty when the fit takes it.
std::string turn_interval_error(const std::string &extra, TurnInterval bad)
{
	std::ifstream in(kScn + "turns.scn");
	std::stringstream text;
	text << in.rdbuf() << extra;
	emu::Scenario sc = emu::load(scenario_file("turns_extra.scn", text.str()));
	sc->gyro_noise.bias_instability = 0;
	sc->accel_noise.bias_instability = 0;
	const Session S = detect_and_fit_accel(sc, 2);
	MotionCalOptions o = turns_options(*sc);
	o.turn_intervals = turns_scn_intervals();
	if (bad.t0 < 0) // from the session's end
		bad.t0 += S.det.t_last, bad.t1 += S.det.t_last;
	o.turn_intervals.push_back(bad);
	try {
		calibrate_gyro_motions({S.det}, S.acc, o);
	} catch (const UsageError &e) {
		return e.what();
	}
	return "";
}

TEST(GyroTurns, ATurnGivenByTimeMustLieBetweenTwoRests)
{
	std::string m = turn_interval_error("", {0, 141.0, 146.0});
	EXPECT_NE(m.find("--turns: the turn 141.00-146.00 s overlaps the pose at 141."),
	          std::string::npos)
	    << m;
	m = turn_interval_error("", {0, 900.0, 904.0});
	EXPECT_NE(m.find("900.00-904.00 s is outside the session ("), std::string::npos) << m;
	m = turn_interval_error("", {0, 157.0, 155.0});
	EXPECT_NE(m.find("ends before it starts"), std::string::npos) << m;
	m = turn_interval_error("", {0, 156.0, 162.0});
	EXPECT_NE(m.find("overlaps the turn 156.80-161.20 s"), std::string::npos) << m;
	m = turn_interval_error("", {1, 156.0, 162.0});
	EXPECT_NE(m.find("there is one input"), std::string::npos) << m;
	// a turn after the last rest: the session ends turning
	m = turn_interval_error("turn z 360 4\n", {0, -3.9, -0.1});
	EXPECT_NE(m.find("does not lie between two rests"), std::string::npos) << m;
}

// The wander's covariance the fit weights with, against the process it models: a
// first-order Gauss-Markov bias stepped as the emulator steps it (the gaps between the
// spans in one exact step), its means over a 6 s rest, a 4 s turn 1 s after it and a
// rest 60 s later (correlations 0.96 to 0.5).
TEST(GyroWander, MeanCovarianceMatchesASimulatedGaussMarkovBias)
{
	const double sigma = 0.015, tau = 100, ts = 0.02;
	TriadNoise t;
	for (AxisNoise &a : t.axis) {
		a.bias_sigma = sigma;
		a.bias_tau_s = tau;
	}
	const std::pair<double, double> rest = {0, 6}, turn = {7, 11}, later = {71, 77};
	const double phi = std::exp(-ts / tau), q = sigma * std::sqrt(1 - phi * phi);
	std::mt19937_64 rng(11);
	std::normal_distribution<double> gauss;
	const int runs = 20000;
	double s_rr = 0, s_tt = 0, s_rt = 0, s_rl = 0;
	// the mean of the bias over [t0, t1] stepped from t0, the bias left at t1
	const auto mean_over = [&](double &b, double t0, double t1) {
		double m = 0;
		int n = 0;
		for (double ti = t0; ti <= t1 + 1e-9; ti += ts) {
			m += b;
			++n;
			b = phi * b + q * gauss(rng);
		}
		return m / n;
	};
	// the bias after a gap of g seconds, in one step
	const auto jump = [&](double &b, double g) {
		const double f = std::exp(-g / tau);
		b = f * b + sigma * std::sqrt(1 - f * f) * gauss(rng);
	};
	for (int k = 0; k < runs; ++k) {
		double b = sigma * gauss(rng);
		const double m_r = mean_over(b, rest.first, rest.second);
		jump(b, turn.first - rest.second - ts);
		const double m_t = mean_over(b, turn.first, turn.second);
		jump(b, later.first - turn.second - ts);
		const double m_l = mean_over(b, later.first, later.second);
		s_rr += m_r * m_r;
		s_tt += m_t * m_t;
		s_rt += m_r * m_t;
		s_rl += m_r * m_l;
	}
	// the estimates' relative standard deviations are 1 % (variances) to 1.6 %
	const auto near = [](double simulated, double model) {
		EXPECT_NEAR(simulated / model, 1.0, 0.05) << simulated << " vs " << model;
	};
	for (int a = 0; a < 3; ++a) {
		near(s_rr / runs, wander_mean_covariance(t, rest, rest)[a]);
		near(s_tt / runs, wander_mean_covariance(t, turn, turn)[a]);
		near(s_rt / runs, wander_mean_covariance(t, rest, turn)[a]);
		near(s_rt / runs, wander_mean_covariance(t, turn, rest)[a]);
		near(s_rl / runs, wander_mean_covariance(t, rest, later)[a]);
	}
	// without a wander nothing correlates
	EXPECT_EQ(wander_mean_covariance(TriadNoise{}, rest, turn).norm(), 0.0);
}
