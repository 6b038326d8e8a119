// The session of the gyro-from-motions benchmark against imu_tk, and the errors of
// either tool's result against its truth.
//
//   imutk_session write ACC GYR [minutes] [rest_s]
//     A synthetic session with known truth (tests/host/synth.hpp: the paper's 39
//     orientations, white noise at the data sheet's densities, 200 Hz) after a rest of
//     rest_s (50 s, imu_tk's initial interval), the dwells stretched to `minutes` (10).
//     The orientations are visited as a hand turns the unit, each about 90 degrees
//     from the last, in 1 s rotations: imu_tk finds the poses by the accelerometer's
//     variance alone, and misses the paper's 17-degree steps between neighbours of one
//     ring over 2 s. Written in imu_tk's two-file layout, `t x y z` in raw unsigned
//     counts (offset 32768, the ADIS16350's nominal LSBs), one file per triad.
//   imutk_session mpcal CALIB.json
//     The errors of an `mpcal fit --gyro` calibration of that session.
//   imutk_session imutk ACC.calib GYRO.calib
//     The errors of imu_tk's (test_imu_calib's) calibration files of that session.
//
// Both tools' results are raw-count-to-calibrated maps, calibrated = A (raw - B), each
// in its own body frame: mpcal's is its accelerometer's lower-triangular frame, imu_tk's
// its upper-triangular one. Each is turned into the truth's frame by the rotation its own
// accelerometer fit implies (the orthogonal polar factor of A_acc,fit A_acc,true^-1), so
// the errors compared are the tool's, not the choice of frame: E = R^T A_fit A_true^-1 - I
// (scale-factor errors on the diagonal, misalignment off it) and the bias error in the
// sensor's unit.
#include "synth.hpp"

#include "mpcal/adis16350_regs.h"

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>

namespace
{

constexpr double kCountOffset = 32768.0;
// test_imu_calib's gravity magnitude: imu_tk's calibrated accelerometer is in these
// m/s², whatever the session's gravity; only the unit of its matrix changes.
constexpr double kImuTkGravity = 9.81744;

// Greedy: from the first direction, always the unvisited one nearest to 90 degrees away.
std::vector<Eigen::Vector3d> quarter_turn_order(std::vector<Eigen::Vector3d> left)
{
	std::vector<Eigen::Vector3d> order{left.front()};
	left.erase(left.begin());
	while (!left.empty()) {
		size_t best = 0;
		for (size_t k = 1; k < left.size(); ++k)
			if (std::fabs(left[k].dot(order.back())) <
			    std::fabs(left[best].dot(order.back())))
				best = k;
		order.push_back(left[best]);
		left.erase(left.begin() + static_cast<std::ptrdiff_t>(best));
	}
	return order;
}

synth::SessionSpec spec(double minutes, double rest_s)
{
	synth::SessionSpec sp;
	sp.fs = 200.0;
	sp.accel_sigma = ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * std::sqrt(sp.fs / 2.0);
	sp.gyro_sigma = ADIS_GYRO_NOISE_DENSITY_DPS_RTHZ * std::sqrt(sp.fs / 2.0);
	sp.rest_s = rest_s;
	sp.move_s = 1.0;
	sp.dirs = quarter_turn_order(sp.dirs);
	const double fixed = sp.rest_s + (sp.dirs.size() - 1) * sp.move_s;
	sp.dwell_s = (minutes * 60.0 - fixed) / sp.dirs.size();
	return sp;
}

int write(const char *acc_path, const char *gyr_path, double minutes, double rest_s)
{
	const synth::SessionSpec sp = spec(minutes, rest_s);
	if (sp.dwell_s < 2.0) {
		std::fprintf(stderr, "%.1f minutes leave no dwell after a %.0f s rest\n", minutes,
		             rest_s);
		return 64;
	}
	const mpcal::Series s = synth::make_session(sp);
	FILE *fa = std::fopen(acc_path, "w");
	FILE *fg = std::fopen(gyr_path, "w");
	if (!fa || !fg) {
		std::fprintf(stderr, "cannot write %s or %s\n", acc_path, gyr_path);
		return 73;
	}
	for (size_t i = 0; i < s.size(); ++i) {
		std::fprintf(fa, "%.6f %.0f %.0f %.0f\n", s.t[i],
		             s.acc[i][0] / ADIS_ACCEL_G_PER_LSB + kCountOffset,
		             s.acc[i][1] / ADIS_ACCEL_G_PER_LSB + kCountOffset,
		             s.acc[i][2] / ADIS_ACCEL_G_PER_LSB + kCountOffset);
		std::fprintf(fg, "%.6f %.0f %.0f %.0f\n", s.t[i],
		             s.gyr[i][0] / ADIS_GYRO_DPS_PER_LSB_300 + kCountOffset,
		             s.gyr[i][1] / ADIS_GYRO_DPS_PER_LSB_300 + kCountOffset,
		             s.gyr[i][2] / ADIS_GYRO_DPS_PER_LSB_300 + kCountOffset);
	}
	const bool ok = std::fclose(fa) == 0 && std::fclose(fg) == 0;
	std::fprintf(stderr, "%zu samples, %.1f s rest, %.2f s dwells\n", s.size(), sp.rest_s,
	             sp.dwell_s);
	return ok ? 0 : 74;
}

// A raw-count-to-calibrated map: calibrated = a (raw - b), raw in counts.
struct RawMap {
	Eigen::Matrix3d a;
	Eigen::Vector3d b;
};

// The truth as such a map: l = M f + bias in the sensor's unit, l = lsb (raw - offset),
// so f = (lsb M^-1) (raw - offset - bias / lsb); out_unit scales f.
RawMap truth_map(const mpcal::Vec9 &p, double lsb, double out_unit)
{
	RawMap m;
	m.a = out_unit * lsb * mpcal::model_matrix(p).inverse();
	m.b = Eigen::Vector3d::Constant(kCountOffset) + mpcal::model_bias(p) / lsb;
	return m;
}

Eigen::Matrix3d polar_rotation(const Eigen::Matrix3d &x)
{
	Eigen::JacobiSVD<Eigen::Matrix3d> svd(x, Eigen::ComputeFullU | Eigen::ComputeFullV);
	return svd.matrixU() * svd.matrixV().transpose();
}

void report(const char *what, const RawMap &fit, const RawMap &truth, const Eigen::Matrix3d &r,
            double lsb, const char *unit)
{
	const Eigen::Matrix3d e =
	    r.transpose() * fit.a * truth.a.inverse() - Eigen::Matrix3d::Identity();
	const Eigen::Vector3d db = (fit.b - truth.b) * lsb;
	std::printf("%s bias error (%s): %+.5f %+.5f %+.5f\n", what, unit, db[0], db[1], db[2]);
	std::printf("%s scale error (ppm): %+.0f %+.0f %+.0f\n", what, e(0, 0) * 1e6, e(1, 1) * 1e6,
	            e(2, 2) * 1e6);
	double off_max = 0, off_sq = 0;
	for (int i = 0; i < 3; ++i)
		for (int j = 0; j < 3; ++j)
			if (i != j) {
				off_max = std::max(off_max, std::fabs(e(i, j)));
				off_sq += e(i, j) * e(i, j);
			}
	std::printf("%s misalignment error (µrad): max %.0f, rms %.0f\n", what, off_max * 1e6,
	            std::sqrt(off_sq / 6) * 1e6);
}

nlohmann::json load_json(const char *path)
{
	std::ifstream in(path);
	if (!in)
		throw std::runtime_error(std::string("cannot read ") + path);
	return nlohmann::json::parse(in);
}

// mpcal's triads: l = K f + b (the gyro's K full, upper triangle from cross_axis), in
// the unit the counts were converted to.
RawMap mpcal_map(const nlohmann::json &t, double lsb, double out_unit, bool full)
{
	Eigen::Matrix3d k;
	const auto &s = t["scale"];
	const auto &m = t["misalignment"];
	k << 1 + s[0].get<double>(), 0, 0, -m["yz"].get<double>(), 1 + s[1].get<double>(), 0,
	    m["zx"].get<double>(), -m["zy"].get<double>(), 1 + s[2].get<double>();
	if (full && t.contains("cross_axis")) {
		k(0, 1) = t["cross_axis"]["xy"].get<double>();
		k(0, 2) = t["cross_axis"]["xz"].get<double>();
		k(1, 2) = t["cross_axis"]["yz"].get<double>();
	}
	RawMap r;
	r.a = out_unit * lsb * k.inverse();
	for (int i = 0; i < 3; ++i)
		r.b[i] = kCountOffset + t["bias"][i].get<double>() / lsb;
	return r;
}

// imu_tk's CalibratedTriad::save: the misalignment T, the scale K (3 × 3 each, row by
// row) and the bias B; calibrated = T K (raw - B).
RawMap imutk_map(const char *path)
{
	std::ifstream in(path);
	if (!in)
		throw std::runtime_error(std::string("cannot read ") + path);
	Eigen::Matrix3d t, k;
	Eigen::Vector3d b;
	for (int i = 0; i < 9; ++i)
		in >> t(i / 3, i % 3);
	for (int i = 0; i < 9; ++i)
		in >> k(i / 3, i % 3);
	for (int i = 0; i < 3; ++i)
		in >> b[i];
	if (!in)
		throw std::runtime_error(std::string("malformed imu_tk calibration ") + path);
	return {t * k, b};
}

constexpr double kRadPerDeg = M_PI / 180.0;

void usage(const char *self)
{
	std::fprintf(stderr,
	             "usage: %s write ACC GYR [minutes] [rest_s]\n"
	             "       %s mpcal CALIB.json\n"
	             "       %s imutk ACC.calib GYRO.calib\n",
	             self, self, self);
}

} // namespace

int main(int argc, char **argv)
{
	if (argc < 3) {
		usage(argv[0]);
		return 64;
	}
	try {
		const std::string mode = argv[1];
		if (mode == "write" && argc >= 4)
			return write(argv[2], argv[3], argc > 4 ? std::atof(argv[4]) : 10.0,
			             argc > 5 ? std::atof(argv[5]) : 50.0);
		// mpcal's output is in g and deg/s, imu_tk's in its m/s² and rad/s.
		const synth::SessionSpec sp;
		const double acc_lsb = ADIS_ACCEL_G_PER_LSB, gyr_lsb = ADIS_GYRO_DPS_PER_LSB_300;
		RawMap acc, gyr;
		double acc_unit = 1.0, gyr_unit = 1.0;
		if (mode == "mpcal") {
			const nlohmann::json c = load_json(argv[2]);
			acc = mpcal_map(c["accelerometer"], acc_lsb, 1.0, false);
			gyr = mpcal_map(c["gyroscope"], gyr_lsb, 1.0, true);
		} else if (mode == "imutk" && argc >= 4) {
			acc = imutk_map(argv[2]);
			gyr = imutk_map(argv[3]);
			acc_unit = kImuTkGravity;
			gyr_unit = kRadPerDeg;
		} else {
			usage(argv[0]);
			return 64;
		}
		const RawMap acc_truth = truth_map(sp.accel, acc_lsb, acc_unit);
		const RawMap gyr_truth = truth_map(sp.gyro, gyr_lsb, gyr_unit);
		const Eigen::Matrix3d r = polar_rotation(acc.a * acc_truth.a.inverse());
		const Eigen::AngleAxisd frame(r);
		std::printf(
		    "frame: the accelerometer fit's body frame is %.0f µrad from the truth's\n",
		    frame.angle() * 1e6);
		report("accelerometer", acc, acc_truth, r, acc_lsb, "g");
		report("gyroscope", gyr, gyr_truth, r, gyr_lsb, "deg/s");
	} catch (const std::exception &e) {
		std::fprintf(stderr, "%s\n", e.what());
		return 65;
	}
	return 0;
}
