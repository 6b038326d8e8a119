#include "core/detect.hpp"

#include "core/errors.hpp"

extern "C" {
#include "mpcal/adis16350_regs.h"
#include "mpcal/physics.h"
}

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mpcal
{

size_t Detection::kept_static() const
{
	size_t n = 0;
	for (const auto &i : intervals)
		n += i.kept && i.kind == IntervalKind::Static;
	return n;
}
size_t Detection::kept_rotation() const
{
	size_t n = 0;
	for (const auto &i : intervals)
		n += i.kept && i.kind == IntervalKind::Rotation;
	return n;
}

namespace
{

std::string fmt(double v, int prec = 3)
{
	std::ostringstream o;
	o.precision(prec);
	o << v;
	return o.str();
}

// Per-axis standard deviation of a triad over [i0, i1).
Eigen::Vector3d axis_std(const std::vector<Eigen::Vector3d> &x, size_t i0, size_t i1)
{
	Eigen::Vector3d m = Eigen::Vector3d::Zero(), q = Eigen::Vector3d::Zero();
	for (size_t i = i0; i < i1; ++i)
		m += x[i];
	m /= static_cast<double>(i1 - i0);
	for (size_t i = i0; i < i1; ++i)
		q += (x[i] - m).cwiseAbs2();
	return (q / static_cast<double>(i1 - i0 - 1)).cwiseSqrt();
}

// Marks sample i static when every axis' standard deviation over the centred window
// is at most thr. The window sums slide in O(1) per sample on values centred on the
// first sample, so no prefix arrays are needed (memory stays O(1)).
// A second test catches slow, smooth motion that a variance test misses: the means of
// the two halves of the window may differ by at most shift_thr.
void flag_quiet(const std::vector<Eigen::Vector3d> &x, size_t w, const Eigen::Vector3d &thr,
                const Eigen::Vector3d &shift_thr, std::vector<uint8_t> &flag)
{
	const size_t n = x.size();
	if (n < w)
		return;
	const size_t half = w / 2;
	const Eigen::Vector3d c = x[0];
	Eigen::Vector3d s = Eigen::Vector3d::Zero(), q = Eigen::Vector3d::Zero();
	for (size_t i = 0; i < w; ++i) {
		const Eigen::Vector3d d = x[i] - c;
		s += d;
		q += d.cwiseAbs2();
	}
	const double inv = 1.0 / static_cast<double>(w), invm1 = 1.0 / static_cast<double>(w - 1);
	const Eigen::Vector3d thr2 = thr.cwiseAbs2();
	// First half [k, k + half), second half [k + half + 1, k + w): the centre is shared out.
	Eigen::Vector3d h1 = Eigen::Vector3d::Zero(), h2 = Eigen::Vector3d::Zero();
	for (size_t i = 0; i < half; ++i)
		h1 += x[i] - c;
	for (size_t i = half + 1; i < w; ++i)
		h2 += x[i] - c;
	const double invh = 1.0 / static_cast<double>(half);
	for (size_t k = 0;; ++k) {
		// window [k, k + w), centre k + half
		const Eigen::Vector3d var = (q - s.cwiseAbs2() * inv) * invm1;
		const Eigen::Vector3d shift = ((h2 - h1) * invh).cwiseAbs();
		if (!((var.array() <= thr2.array()).all()) ||
		    !((shift.array() <= shift_thr.array()).all()))
			flag[k + half] = 0;
		if (k + w >= n)
			break;
		const Eigen::Vector3d a = x[k] - c, b = x[k + w] - c;
		s += b - a;
		q += b.cwiseAbs2() - a.cwiseAbs2();
		h1 += (x[k + half] - c) - a;
		h2 += b - (x[k + half + 1] - c);
	}
}

// Integrated correlation time tau = 1 + 2 sum rho_k of one triad's noise, summed up
// to Sokal's automatic window (k >= 5 tau). Estimated on 4 s blocks inside the
// candidate intervals, each block demeaned on its own, pooled over the blocks whose
// variance is typical: a block that straddles a pose change or slow motion would
// otherwise pass its step off as correlation.
double correlation_time(const std::vector<Eigen::Vector3d> &x,
                        const std::vector<std::pair<size_t, size_t>> &ranges, size_t block)
{
	constexpr int kMaxLag = 64;
	constexpr size_t kMaxBlocks = 48; // about 40k samples: tau to about 1 %
	block = std::max<size_t>(block, 8 * kMaxLag);
	struct Block {
		size_t s;
		double v;
		Eigen::Vector3d m;
	};
	std::vector<Block> blocks;
	const double inv_block = 1.0 / static_cast<double>(block);
	for (auto [a, b] : ranges)
		for (size_t s = a; s + block <= b; s += block) {
			// One pass on values relative to the block's first sample (noise scale).
			const double *X = x[s].data();
			const double x0 = X[0], x1 = X[1], x2 = X[2];
			double s0 = 0, s1 = 0, s2 = 0, q = 0;
			for (size_t i = 0; i < block; ++i) {
				const double d0 = X[3 * i] - x0, d1 = X[3 * i + 1] - x1,
				             d2 = X[3 * i + 2] - x2;
				s0 += d0;
				s1 += d1;
				s2 += d2;
				q += d0 * d0 + d1 * d1 + d2 * d2;
			}
			const double v = q - (s0 * s0 + s1 * s1 + s2 * s2) * inv_block;
			blocks.push_back({s, v,
			                  Eigen::Vector3d(x0 + s0 * inv_block, x1 + s1 * inv_block,
			                                  x2 + s2 * inv_block)});
		}
	if (blocks.empty())
		return 1.0;
	std::vector<double> vs;
	for (const auto &b : blocks)
		vs.push_back(b.v);
	std::nth_element(vs.begin(), vs.begin() + static_cast<std::ptrdiff_t>(vs.size() / 2),
	                 vs.end());
	const double vmed = vs[vs.size() / 2];
	std::vector<Block> use;
	// Spread the blocks used over the whole session, not just its start.
	const size_t stride = std::max<size_t>(1, blocks.size() / kMaxBlocks);
	for (size_t i = 0; i < blocks.size(); i += stride)
		if (blocks[i].v <= 1.5 * vmed)
			use.push_back(blocks[i]);
	double c0 = 0;
	for (const auto &b : use)
		c0 += b.v;
	if (!(c0 > 0))
		return 1.0;
	// Lags one at a time, stopping at Sokal's window: a few lags for white noise. The
	// first kFirst lags (white noise stops at 6) are summed block by block on the
	// demeaned block, each lag's sum in the same order as the lag-by-lag loop, so the
	// sums are the same to the bit, without demeaning every product's two samples.
	constexpr int kFirst = 6;
	double cfirst[kFirst] = {};
	std::vector<Eigen::Vector3d> d(block);
	for (const auto &b : use) {
		for (size_t i = 0; i < block; ++i)
			d[i] = x[b.s + i] - b.m;
		for (int j = 0; j < kFirst; ++j) {
			const size_t k = static_cast<size_t>(j + 1);
			double ck = cfirst[j];
			for (size_t i = 0; i + k < block; ++i)
				ck += d[i].dot(d[i + k]);
			cfirst[j] = ck;
		}
	}
	double tau = 1.0;
	for (int k = 1; k <= kMaxLag; ++k) {
		double ck = 0;
		if (k <= kFirst)
			ck = cfirst[k - 1];
		else
			for (const auto &b : use)
				for (size_t i = b.s; i + static_cast<size_t>(k) < b.s + block; ++i)
					ck += (x[i] - b.m).dot(x[i + static_cast<size_t>(k)] - b.m);
		// Demeaning a block of n biases each rho_k by about -1/n; undo it.
		tau += 2.0 * (ck / c0 + 1.0 / static_cast<double>(block));
		if (k >= 5.0 * tau)
			break;
	}
	return std::max(tau, 0.25); // guards against an anti-correlated estimate
}

} // namespace

namespace
{

// Sums of x - c and of its outer products over a range: one pass gives the mean and
// covariance of the range and, added up, of any union of ranges. c, a sample of the
// interval, keeps the sums at noise scale so nothing cancels.
struct Moments {
	size_t n = 0;
	Eigen::Vector3d s = Eigen::Vector3d::Zero();
	Eigen::Matrix3d q = Eigen::Matrix3d::Zero();

	Moments &operator+=(const Moments &o)
	{
		n += o.n;
		s += o.s;
		q += o.q;
		return *this;
	}
	friend Moments operator+(Moments a, const Moments &b)
	{
		return a += b;
	}
};

Moments moments(const std::vector<Eigen::Vector3d> &x, size_t a, size_t b, const Eigen::Vector3d &c)
{
	double sx = 0, sy = 0, sz = 0, xx = 0, yy = 0, zz = 0, xy = 0, xz = 0, yz = 0;
	const double cx = c[0], cy = c[1], cz = c[2];
	for (size_t i = a; i < b; ++i) {
		const double dx = x[i][0] - cx, dy = x[i][1] - cy, dz = x[i][2] - cz;
		sx += dx;
		sy += dy;
		sz += dz;
		xx += dx * dx;
		yy += dy * dy;
		zz += dz * dz;
		xy += dx * dy;
		xz += dx * dz;
		yz += dy * dz;
	}
	Moments m;
	m.n = b - a;
	m.s << sx, sy, sz;
	m.q << xx, xy, xz, xy, yy, yz, xz, yz, zz;
	return m;
}

// Mean, and per-sample covariance (n - 1 normalised).
void mean_cov(const Moments &m, const Eigen::Vector3d &c, Eigen::Vector3d &mean, Eigen::Matrix3d &S)
{
	const double n = static_cast<double>(m.n);
	mean = c + m.s / n;
	S = (m.q - m.s * m.s.transpose() / n) / (n - 1);
}

void set_acc(Interval &iv, const Moments &m, const Eigen::Vector3d &c, double tau)
{
	Eigen::Matrix3d S;
	mean_cov(m, c, iv.acc_mean, S);
	iv.acc_std = S.diagonal().cwiseMax(0.0).cwiseSqrt();
	iv.acc_cov = S * (tau / static_cast<double>(m.n));
}

void set_gyr(Interval &iv, const Moments &m, const Eigen::Vector3d &c, double tau)
{
	Eigen::Matrix3d S;
	mean_cov(m, c, iv.gyr_mean, S);
	iv.gyr_cov = S * (tau / static_cast<double>(m.n));
}

double sum(const std::vector<double> &x, size_t a, size_t b)
{
	double t = 0;
	for (size_t i = a; i < b; ++i)
		t += x[i];
	return t;
}

} // namespace

void interval_stats(const Series &s, Interval &iv, double acc_tau, double gyr_tau)
{
	const size_t a = iv.i0, b = iv.i1, n = b - a;
	iv.n = n;
	iv.t0 = s.t[a];
	iv.t1 = s.t[b - 1];
	set_acc(iv, moments(s.acc, a, b, s.acc[a]), s.acc[a], acc_tau);
	if (s.has_gyro())
		set_gyr(iv, moments(s.gyr, a, b, s.gyr[a]), s.gyr[a], gyr_tau);
	if (s.has_temp())
		iv.temp_mean = sum(s.temp, a, b) / static_cast<double>(n);
}

Detection detect(const Series &s, const DetectOptions &o)
{
	Detection D;
	const size_t n = s.size();
	const double fs = s.rate_hz;
	if (!(o.window_s > 0) || !(o.factor > 1.0) || !(o.min_dwell_s > 0) || o.edge_s < 0)
		throw UsageError(
		    "detector: --window and --min-dwell must be > 0, --static-factor > 1, "
		    "--edge >= 0");
	size_t w = static_cast<size_t>(std::lround(o.window_s * fs));
	w = std::max<size_t>(w, 5) | 1u; // odd, so the window has a centre sample
	D.window = w;
	if (n < w + 2)
		throw InputError(s.source + ": " + std::to_string(n) +
		                 " samples is shorter than one " + fmt(o.window_s) +
		                 " s detector window");

	// Absolute noise anchor. White noise of one-sided density d sampled at fs with
	// an ideal anti-alias filter has a per-sample standard deviation d*sqrt(fs/2).
	const double g_unit = s.accel_unit == AccelUnit::G ? 1.0 : MPCAL_STANDARD_GRAVITY_MPS2;
	const double r_unit = s.gyro_unit == GyroUnit::DPS ? 1.0 : MPCAL_DEG2RAD;
	const double ad =
	    o.accel_density > 0 ? o.accel_density : ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * g_unit;
	const double gd =
	    o.gyro_density > 0 ? o.gyro_density : ADIS_GYRO_NOISE_DENSITY_DPS_RTHZ * r_unit;
	const Eigen::Vector3d ds_acc = Eigen::Vector3d::Constant(ad * std::sqrt(fs / 2.0));
	const Eigen::Vector3d ds_gyr = Eigen::Vector3d::Constant(gd * std::sqrt(fs / 2.0));
	if (o.noise == NoiseReference::Datasheet) {
		D.accel_ref_std = ds_acc;
		D.gyro_ref_std = ds_gyr;
		D.reference =
		    "datasheet noise density (" + fmt(ad) + " " + unit_name(s.accel_unit) +
		    "/sqrt(Hz)" +
		    (s.has_gyro() ? ", " + fmt(gd) + " " + unit_name(s.gyro_unit) + "/sqrt(Hz)"
		                  : "") +
		    ") at " + fmt(fs, 5) + " Hz";
	} else {
		size_t m = static_cast<size_t>(std::lround(o.rest_s * fs));
		if (m < 20 || m > n)
			throw InputError(s.source + ": the initial rest of " + fmt(o.rest_s) +
			                 " s does not fit in the session (" +
			                 fmt(static_cast<double>(n) / fs) +
			                 " s); shorten --rest or use --noise datasheet");
		D.accel_ref_std = axis_std(s.acc, 0, m);
		if (s.has_gyro())
			D.gyro_ref_std = axis_std(s.gyr, 0, m);
		else
			D.gyro_ref_std = ds_gyr;
		// A restless start must not silently inflate the thresholds (imu_tk's failure).
		for (int k = 0; k < 3; ++k) {
			if (D.accel_ref_std[k] > 4.0 * ds_acc[k])
				throw InputError(
				    s.source + ": the initial rest (first " + fmt(o.rest_s) +
				    " s) is not still: accelerometer axis " + "xyz"[k] +
				    " varies by " + fmt(D.accel_ref_std[k]) + " " +
				    unit_name(s.accel_unit) +
				    " rms, more than 4x the datasheet noise " + fmt(ds_acc[k]) +
				    "; record a still start or use --noise datasheet");
			if (s.has_gyro() && D.gyro_ref_std[k] > 4.0 * ds_gyr[k])
				throw InputError(
				    s.source + ": the initial rest (first " + fmt(o.rest_s) +
				    " s) is not still: gyro axis " + "xyz"[k] + " varies by " +
				    fmt(D.gyro_ref_std[k]) + " " + unit_name(s.gyro_unit) +
				    " rms, more than 4x the datasheet noise; record a still "
				    "start or use --noise datasheet");
			if (!(D.accel_ref_std[k] > 0))
				throw InputError(s.source +
				                 ": the initial rest has zero variance on axis " +
				                 "xyz"[k] + ": constant or clipped data?");
		}
		D.reference = "measured initial rest (first " + fmt(o.rest_s) +
		              " s: " + fmt(D.accel_ref_std.maxCoeff()) + " " +
		              unit_name(s.accel_unit) + " rms)";
	}

	std::vector<uint8_t> flag(n, 0);
	const size_t half = w / 2;
	for (size_t i = half; i + half < n; ++i)
		flag[i] = 1;
	// The half-window means of still data differ by noise of sd 2 sigma / sqrt(w); a
	// margin of 3 x factor keeps correlated (filtered) noise from splitting poses.
	const double shift_k = 3.0 * o.factor * 2.0 / std::sqrt(static_cast<double>(w));
	flag_quiet(s.acc, w, D.accel_ref_std * o.factor, D.accel_ref_std * shift_k, flag);
	if (s.has_gyro())
		flag_quiet(s.gyr, w, D.gyro_ref_std * o.factor, D.gyro_ref_std * shift_k, flag);
	// A time gap breaks any run: the sensor may have moved while nothing was logged.
	const double gap = 1.5 / fs;
	for (size_t i = 1; i < n; ++i)
		if (s.t[i] - s.t[i - 1] > gap) {
			for (size_t k = (i > half ? i - half : 0); k < std::min(n, i + half); ++k)
				flag[k] = 0;
		}

	// Runs of still samples, trimmed by the settling margin.
	const size_t edge = static_cast<size_t>(std::lround(o.edge_s * fs));
	const size_t min_n =
	    std::max<size_t>(10, static_cast<size_t>(std::ceil(o.min_dwell_s * fs)));
	std::vector<std::pair<size_t, size_t>> good;
	for (size_t i = 0; i < n;) {
		if (!flag[i]) {
			++i;
			continue;
		}
		size_t j = i;
		while (j < n && flag[j])
			++j;
		Interval iv;
		iv.i0 = i;
		iv.i1 = j;
		iv.t0 = s.t[i];
		iv.t1 = s.t[j - 1];
		if (j - i > 2 * edge) {
			iv.i0 = i + edge;
			iv.i1 = j - edge;
		}
		const size_t len = j - i > 2 * edge ? j - i - 2 * edge : 0;
		if (len < min_n) {
			iv.reason = "too short: " + fmt(static_cast<double>(len) / fs, 2) +
			            " s still after trimming " + fmt(o.edge_s, 2) +
			            " s edges (min dwell " + fmt(o.min_dwell_s, 2) + " s)";
		} else {
			iv.kept = true;
			good.emplace_back(iv.i0, iv.i1);
		}
		D.intervals.push_back(iv);
		i = j;
	}

	// The correlation time is a property of the sensor's filter setting: pool it over
	// all candidate intervals so each pose's standard error does not carry its own
	// noisy estimate of it.
	const size_t blk = static_cast<size_t>(std::lround(4.0 * fs));
	D.accel_tau = correlation_time(s.acc, good, blk);
	D.gyro_tau = s.has_gyro() ? correlation_time(s.gyr, good, blk) : 1.0;

	const double rot_thr = o.rotation_dps * r_unit;
	const double acc_floor = 1e-3 * g_unit, gyr_floor = 0.05 * r_unit;
	for (auto &iv : D.intervals) {
		if (!iv.kept) {
			iv.n = iv.i1 - iv.i0;
			continue;
		}
		// The interval's statistics and those of its first and last thirds, in one pass.
		// Slow motion or settling passes a variance test; a shift of the mean between
		// the first and last third does not.
		const size_t a = iv.i0, b = iv.i1, third = (b - a) / 3;
		iv.n = b - a;
		iv.t0 = s.t[a];
		iv.t1 = s.t[b - 1];
		Interval A, B;
		// one channel: the thirds' moments, and the whole from them
		const auto split =
		    [&](const std::vector<Eigen::Vector3d> &x, double tau,
		        void (*set)(Interval &, const Moments &, const Eigen::Vector3d &, double)) {
			    const Eigen::Vector3d c = x[a];
			    const Moments ma = moments(x, a, a + third, c),
			                  mb = moments(x, b - third, b, c);
			    set(iv, ma + moments(x, a + third, b - third, c) + mb, c, tau);
			    set(A, ma, c, tau);
			    set(B, mb, c, tau);
		    };
		split(s.acc, D.accel_tau, set_acc);
		if (s.has_gyro())
			split(s.gyr, D.gyro_tau, set_gyr);
		if (s.has_temp())
			iv.temp_mean = sum(s.temp, a, b) / static_cast<double>(b - a);
		if (s.has_gyro() && iv.gyr_mean.norm() > rot_thr)
			iv.kind = IntervalKind::Rotation;
		for (int k = 0; k < 3 && iv.kept; ++k) {
			const double d = B.acc_mean[k] - A.acc_mean[k];
			const double se = std::sqrt(A.acc_cov(k, k) + B.acc_cov(k, k));
			if (std::fabs(d) > o.drift_sigma * se && std::fabs(d) > acc_floor) {
				iv.kept = false;
				iv.reason = std::string("drifting: accelerometer ") + "xyz"[k] +
				            " moves " + fmt(d) + " " + unit_name(s.accel_unit) +
				            " between first and last third (" +
				            fmt(std::fabs(d) / se, 2) +
				            " sigma): settling or slow motion";
			}
			if (iv.kept && s.has_gyro()) {
				const double dg = B.gyr_mean[k] - A.gyr_mean[k];
				const double sg = std::sqrt(A.gyr_cov(k, k) + B.gyr_cov(k, k));
				if (std::fabs(dg) > o.drift_sigma * sg &&
				    std::fabs(dg) > gyr_floor) {
					iv.kept = false;
					iv.reason = std::string("drifting: gyro ") + "xyz"[k] +
					            " changes " + fmt(dg) + " " +
					            unit_name(s.gyro_unit) +
					            " between first and last third (" +
					            fmt(std::fabs(dg) / sg, 2) +
					            " sigma): rate not constant";
				}
			}
		}
	}
	return D;
}

} // namespace mpcal
