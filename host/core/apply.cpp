#include "core/apply.hpp"

#include "core/errors.hpp"
#include "core/model.hpp"
#include "core/units.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace mpcal
{

namespace
{

double median_norm(const std::vector<Eigen::Vector3d> &x)
{
	std::vector<double> n;
	const size_t step = std::max<size_t>(1, x.size() / 4096);
	for (size_t i = 0; i < x.size(); i += step)
		n.push_back(x[i].norm());
	auto m = n.begin() + static_cast<std::ptrdiff_t>(n.size() / 2);
	std::nth_element(n.begin(), m, n.end());
	return *m;
}

} // namespace

void check_units(const CalibrationFile &c, const Series &s)
{
	if (c.accelerometer) {
		const std::string want = c.accelerometer->input_unit,
		                  have = unit_name(s.accel_unit);
		if (want != have)
			throw InputError(
			    s.source + ": the calibration's accelerometer input unit is " + want +
			    " but the session is declared in " + have +
			    " (--accel-unit); calibrating across units would be wrong");
		// The median norm of a calibration or check session is about 1 g whatever it
		// does; a factor of several means the declared unit is not the real one.
		const double g = gravity_in_unit(
		    c.accelerometer->gravity > 0 ? c.accelerometer->gravity : 9.80665,
		    s.accel_unit);
		const double r = median_norm(s.acc) / g;
		if (!(r > 0.5 && r < 2.0)) {
			char b[200];
			std::snprintf(
			    b, sizeof b,
			    ": the accelerometer numbers have a median norm of %.4g %s, %.3g times "
			    "gravity: they are not in %s",
			    r * g, have.c_str(), r, have.c_str());
			throw InputError(s.source + b);
		}
	}
	if (c.gyroscope) {
		if (!s.has_gyro())
			return; // nothing to apply it to; the accelerometer part may still apply
		const std::string want = c.gyroscope->input_unit, have = unit_name(s.gyro_unit);
		if (want != have)
			throw InputError(s.source + ": the calibration's gyroscope input unit is " +
			                 want + " but the session is declared in " + have +
			                 " (--gyro-unit)");
	}
}

void apply_calibration(const CalibrationFile &c, Series &s)
{
	if (c.accelerometer)
		for (auto &a : s.acc)
			a = calibrate(c.accelerometer->p, a);
	if (c.gyroscope && s.has_gyro())
		for (auto &g : s.gyr)
			g = calibrate(c.gyroscope->p, g);
}

void write_series_csv(const std::string &path, const Series &s)
{
	FILE *f = path == "-" ? stdout : std::fopen(path.c_str(), "wb");
	if (!f)
		throw Error(kExitCantCreate, path + ": " + std::strerror(errno));
	std::string hdr = "t,ax,ay,az";
	if (s.has_gyro())
		hdr += ",gx,gy,gz";
	if (s.has_temp())
		hdr += ",temp";
	std::fprintf(f, "%s\n", hdr.c_str());
	std::vector<char> buf;
	buf.reserve(1 << 16);
	char num[32];
	auto put = [&](double v, int prec) {
		auto r = std::to_chars(num, num + sizeof num, v, std::chars_format::general, prec);
		buf.insert(buf.end(), num, r.ptr);
	};
	for (size_t i = 0; i < s.size(); ++i) {
		put(s.t[i], 12);
		for (int k = 0; k < 3; ++k) {
			buf.push_back(',');
			put(s.acc[i][k], 9);
		}
		if (s.has_gyro())
			for (int k = 0; k < 3; ++k) {
				buf.push_back(',');
				put(s.gyr[i][k], 9);
			}
		if (s.has_temp()) {
			buf.push_back(',');
			put(s.temp[i], 6);
		}
		buf.push_back('\n');
		if (buf.size() > (1 << 16) - 256) {
			std::fwrite(buf.data(), 1, buf.size(), f);
			buf.clear();
		}
	}
	std::fwrite(buf.data(), 1, buf.size(), f);
	const bool err = std::ferror(f) != 0;
	if (f != stdout) {
		if (std::fclose(f) != 0 || err)
			throw Error(kExitIoErr, path + ": write failed");
	} else if (err || std::fflush(f) != 0) {
		throw Error(kExitIoErr, "stdout: write failed");
	}
}

CheckResult check_session(const CalibrationFile &c, const Series &cal, const Detection &d,
                          double target, double bias_stability, std::ostream &o)
{
	Mat9 C = Mat9::Zero();
	if (c.accelerometer) {
		Vec9 k = Vec9::Ones();
		for (int j = 0; j < 9; ++j) {
			const double s = c.accelerometer->sigma[j],
			             sj = c.accelerometer->sigma_jackknife[j];
			if (std::isfinite(sj) && s > 0 && sj > s)
				k[j] = sj / s;
		}
		C = k.asDiagonal() * c.accelerometer->cov * k.asDiagonal();
		for (int j = 0; j < 9; ++j)
			for (int i = 0; i < 9; ++i)
				if (!std::isfinite(C(i, j)))
					C(i, j) = 0;
	}
	CheckResult R;
	double se = 0, sq = 0, chi = 0, exp2 = 0;
	size_t num = 0;
	char b[200];
	o << "  pose   t0 [s]   t1 [s]     |f| [" << unit_name(cal.accel_unit)
	  << "]      |f|-g     sigma     z\n";
	for (const auto &iv : d.intervals) {
		if (!iv.kept || iv.kind != IntervalKind::Static)
			continue;
		++num;
		const double n = iv.acc_mean.norm();
		const Eigen::Vector3d u = iv.acc_mean / n;
		// The calibrated f depends on the parameters through f = M^-1 (l - b): its
		// norm's sensitivity is J of eq. 11 evaluated on the raw pose, approximated on the
		// calibrated one (M near identity).
		Row9 J;
		const Vec9 zero = Vec9::Zero();
		norm_residual(zero, iv.acc_mean, target, &J);
		const double var_cal = (J * C * J.transpose())(0, 0);
		const double sig =
		    std::sqrt(u.dot(iv.acc_cov * u) + var_cal + bias_stability * bias_stability);
		const double e = n - target;
		se += e;
		sq += e * e;
		chi += (e / sig) * (e / sig);
		exp2 += sig * sig;
		std::snprintf(b, sizeof b, "  %4zu %8.2f %8.2f %14.7f %10.3e %9.2e %5.1f\n", num,
		              iv.t0, iv.t1, n, e, sig, e / sig);
		o << b;
	}
	R.poses = num;
	if (num == 0)
		throw FitError(cal.source + ": no static poses to check");
	R.mean_error = se / static_cast<double>(num);
	R.rms_error = std::sqrt(sq / static_cast<double>(num));
	R.expected_rms = std::sqrt(exp2 / static_cast<double>(num));
	R.chi2_per_pose = chi / static_cast<double>(num);
	// chi2 of num independent N(0,1): flag above mean + 4 sd.
	R.consistent =
	    chi <= static_cast<double>(num) + 4.0 * std::sqrt(2.0 * static_cast<double>(num));
	return R;
}

} // namespace mpcal
