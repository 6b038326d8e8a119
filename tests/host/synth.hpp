// Synthetic sessions with known truth for the host tests and benchmarks: poses and
// rotation-plate segments of an eq. 10 unit with white noise at the datasheet
// densities, joined by smooth rotations.
#pragma once

#include "core/fit.hpp"
#include "core/model.hpp"
#include "core/series.hpp"

extern "C" {
#include "mpcal/adis16350_regs.h"
#include "mpcal/physics.h"
}

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

namespace synth
{

using mpcal::Vec9;

// Table 1 of the paper as the true accelerometer.
inline Vec9 table1()
{
	Vec9 p;
	p << 0.012133, 0.023295, -0.03593, 0.00775, 0.008838, 0.008041, -0.00086, 0.01142, -0.00049;
	return p;
}

inline Vec9 gyro_truth()
{
	Vec9 p;
	p << 0.8, -1.2, 0.5, 0.004, -0.003, 0.006, 0.0008, -0.0005, 0.0011;
	return p;
}

// The paper's 39 positions about 45 deg apart on a two-axis instrument: rings of
// 8 azimuths 45 deg apart at tilts 22.5, 67.5, 112.5 and 157.5 deg, and 7 more at
// 90 deg between them.
inline std::vector<Eigen::Vector3d> paper39()
{
	std::vector<Eigen::Vector3d> d;
	const double tilts[5] = {22.5, 67.5, 90.0, 112.5, 157.5};
	for (int b = 0; b < 5; ++b)
		for (int a = 0; a < (b == 2 ? 7 : 8); ++a) {
			const double A = (a * 45.0 + (b == 2 ? 22.5 : 0.0)) * M_PI / 180;
			const double B = tilts[b] * M_PI / 180;
			d.emplace_back(-std::sin(B) * std::cos(A), std::sin(B) * std::sin(A),
			               std::cos(B));
		}
	return d;
}

inline std::vector<Eigen::Vector3d> six_faces(double tilt_rad = 0.0)
{
	std::vector<Eigen::Vector3d> d;
	for (int k = 0; k < 6; ++k) {
		Eigen::Vector3d v = Eigen::Vector3d::Zero();
		v[k / 2] = k % 2 ? -1.0 : 1.0;
		v[(k / 2 + 1) % 3] += tilt_rad;
		d.push_back(v.normalized());
	}
	return d;
}

// Pose means synthesised at the datasheet noise for a dwell of dwell_s at fs: the
// fast path of the Monte Carlo (no samples).
inline std::vector<mpcal::Observation> pose_means(const Vec9 &truth,
                                                  const std::vector<Eigen::Vector3d> &dirs,
                                                  double target, double sigma, std::mt19937_64 *rng)
{
	std::normal_distribution<double> N(0.0, 1.0);
	std::vector<mpcal::Observation> obs;
	for (const auto &d : dirs) {
		mpcal::Observation o;
		o.mean = mpcal::forward(truth, target * d);
		if (rng)
			for (int k = 0; k < 3; ++k)
				o.mean[k] += sigma * N(*rng);
		o.cov = Eigen::Matrix3d::Identity() * sigma * sigma;
		o.target = target;
		obs.push_back(o);
	}
	return obs;
}

struct SessionSpec {
	double fs = 204.8;
	double rest_s = 10.0;
	double dwell_s = 5.0;
	double move_s = 2.0;
	double accel_sigma =
	    ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * std::sqrt(204.8 / 2.0); // g per sample
	double gyro_sigma = ADIS_GYRO_NOISE_DENSITY_DPS_RTHZ * std::sqrt(204.8 / 2.0);
	double g = 1.0; // target norm in g
	Vec9 accel = table1();
	Vec9 gyro = gyro_truth();
	std::vector<Eigen::Vector3d> dirs = paper39();
	// plate segments after the poses: up direction, signed rate (deg/s)
	std::vector<std::pair<Eigen::Vector3d, double>> plate;
	double plate_s = 8.0;
	bool with_gyro = true;
	uint64_t seed = 1;
};

inline mpcal::Series make_session(const SessionSpec &sp)
{
	mpcal::Series s;
	s.source = "synthetic";
	s.format = "synthetic";
	s.rate_hz = sp.fs;
	std::mt19937_64 rng(sp.seed);
	std::normal_distribution<double> N(0.0, 1.0);
	double t = 0;
	const double dt = 1.0 / sp.fs;
	auto emit = [&](const Eigen::Vector3d &up, const Eigen::Vector3d &w_dps) {
		Eigen::Vector3d a = mpcal::forward(sp.accel, sp.g * up);
		for (int k = 0; k < 3; ++k)
			a[k] += sp.accel_sigma * N(rng);
		s.t.push_back(t);
		s.acc.push_back(a);
		if (sp.with_gyro) {
			Eigen::Vector3d g = mpcal::forward(sp.gyro, w_dps);
			for (int k = 0; k < 3; ++k)
				g[k] += sp.gyro_sigma * N(rng);
			s.gyr.push_back(g);
		}
		t += dt;
	};
	auto hold = [&](const Eigen::Vector3d &up, double dur, const Eigen::Vector3d &w) {
		const int n = static_cast<int>(dur * sp.fs);
		for (int i = 0; i < n; ++i)
			emit(up, w);
	};
	auto move = [&](const Eigen::Vector3d &a, const Eigen::Vector3d &b) {
		// Rotation about a x b, raised-cosine rate profile.
		Eigen::Vector3d ax = a.cross(b);
		double ang = std::atan2(ax.norm(), a.dot(b));
		if (ax.norm() < 1e-9) {
			ax = a.unitOrthogonal();
			ang = std::fabs(ang);
		}
		ax.normalize();
		const int n = static_cast<int>(sp.move_s * sp.fs);
		for (int i = 0; i < n; ++i) {
			const double x = (i + 0.5) / n;
			const double frac = 0.5 - 0.5 * std::cos(M_PI * x);
			const double rate =
			    ang * 0.5 * M_PI * std::sin(M_PI * x) / sp.move_s; // rad/s
			const Eigen::Vector3d up = Eigen::AngleAxisd(ang * frac, ax) * a;
			emit(up, -ax * rate * 180.0 / M_PI);
		}
	};
	const Eigen::Vector3d zero = Eigen::Vector3d::Zero();
	hold(sp.dirs[0], sp.rest_s, zero);
	for (size_t k = 0; k < sp.dirs.size(); ++k) {
		if (k)
			move(sp.dirs[k - 1], sp.dirs[k]);
		hold(sp.dirs[k], sp.dwell_s, zero);
	}
	Eigen::Vector3d last = sp.dirs.back();
	for (const auto &[up, rate] : sp.plate) {
		move(last, up);
		hold(up, 2.0, zero);
		// spin up over 1 s, hold the rate, spin down
		for (int i = 0; i < static_cast<int>(sp.fs); ++i)
			emit(up, up * rate * (i + 0.5) / sp.fs);
		hold(up, sp.plate_s, up * rate);
		for (int i = 0; i < static_cast<int>(sp.fs); ++i)
			emit(up, up * rate * (1.0 - (i + 0.5) / sp.fs));
		hold(up, 2.0, zero);
		last = up;
	}
	return s;
}

inline void write_text(const std::string &path, const mpcal::Series &s, bool header = true,
                       const char *sep = ",")
{
	FILE *f = std::fopen(path.c_str(), "w");
	if (!f)
		return;
	if (header)
		std::fprintf(f, s.has_gyro() ? "t,ax,ay,az,gx,gy,gz\n" : "t,ax,ay,az\n");
	for (size_t i = 0; i < s.size(); ++i) {
		std::fprintf(f, "%.6f%s%.6f%s%.6f%s%.6f", s.t[i], sep, s.acc[i][0], sep,
		             s.acc[i][1], sep, s.acc[i][2]);
		if (s.has_gyro())
			std::fprintf(f, "%s%.5f%s%.5f%s%.5f", sep, s.gyr[i][0], sep, s.gyr[i][1],
			             sep, s.gyr[i][2]);
		std::fputc('\n', f);
	}
	std::fclose(f);
}

} // namespace synth
