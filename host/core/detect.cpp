#include "core/detect.hpp"

#include "core/block_pool.hpp"
#include "core/errors.hpp"

extern "C" {
#include "mpcal/adis16350_regs.h"
#include "mpcal/physics.h"
}

#include <algorithm>
#include <cmath>
#include <memory>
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

// Integrated correlation time tau = 1 + 2 sum rho_k of one triad's noise, summed up
// to Sokal's automatic window (k >= 5 tau). Estimated on 4 s blocks inside the
// candidate intervals, each block demeaned on its own, pooled over the blocks whose
// variance is typical: a block that straddles a pose change or slow motion would
// otherwise pass its step off as correlation.
// The blocks are given by their first samples, each followed by block - 1 more in
// memory; block is at least kCorrelationMinBlock.
constexpr int kCorrelationMaxLag = 64;
constexpr size_t kCorrelationMinBlock = 8 * kCorrelationMaxLag;
double correlation_time(const std::vector<const Eigen::Vector3d *> &starts, size_t block)
{
	constexpr int kMaxLag = kCorrelationMaxLag;
	constexpr size_t kMaxBlocks = 48; // about 40k samples: tau to about 1 %
	struct Block {
		const Eigen::Vector3d *x;
		double v;
		Eigen::Vector3d m;
	};
	std::vector<Block> blocks;
	const double inv_block = 1.0 / static_cast<double>(block);
	for (const Eigen::Vector3d *start : starts) {
		// One pass on values relative to the block's first sample (noise scale).
		const double *X = start->data();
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
		blocks.push_back({start, v,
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
			d[i] = b.x[i] - b.m;
		for (int j = 0; j < kFirst; ++j) {
			const size_t k = static_cast<size_t>(j + 1);
			double ck = cfirst[j];
			for (size_t i = 0; i + k < block; ++i)
				ck += d[i].dot(d[i + k]);
			cfirst[j] = ck;
		}
	}
	// Demeaning a block of n samples takes the variance of its mean, tau sigma^2 / n,
	// from every lag product (not sigma^2 / n: that holds for white noise only), and
	// lag k has n - k products: E[c_k] = (n - k)(gamma_k - tau sigma^2 / n),
	// E[c_0] = n sigma^2 (1 - tau / n). With R = sum_k n c_k / ((n - k) c_0) up to the
	// window W, tau = 1 + 2 sum rho_k solves tau = (1 + 2R) / (1 + 2 (R - W) / n).
	// Without it a 4-tap Bartlett filter's 5.82 samples read as 5.48 on 4 s blocks.
	const double nb = static_cast<double>(block);
	double tau = 1.0, R = 0;
	for (int k = 1; k <= kMaxLag; ++k) {
		double ck = 0;
		if (k <= kFirst)
			ck = cfirst[k - 1];
		else
			for (const auto &b : use)
				for (size_t i = 0; i + static_cast<size_t>(k) < block; ++i)
					ck += (b.x[i] - b.m)
					          .dot(b.x[i + static_cast<size_t>(k)] - b.m);
		R += ck / c0 * nb / (nb - k);
		tau = (1.0 + 2.0 * R) / (1.0 + 2.0 * (R - k) / nb);
		if (k >= 5.0 * tau)
			break;
	}
	return std::max(tau, 0.25); // guards against an anti-correlated estimate
}

// The same on the blocks that fit in each range of x, one after the other.
double correlation_time(const std::vector<Eigen::Vector3d> &x,
                        const std::vector<std::pair<size_t, size_t>> &ranges, size_t block)
{
	block = std::max(block, kCorrelationMinBlock);
	std::vector<const Eigen::Vector3d *> starts;
	for (auto [a, b] : ranges)
		for (size_t s = a; s + block <= b; s += block)
			starts.push_back(&x[s]);
	return correlation_time(starts, block);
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
};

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

} // namespace

namespace
{

// One correlation-time block of the pool: blk accelerometer samples, then as many gyro
// ones when there is a gyro; back to the pool when it goes. A copy (the detector's
// snapshot) takes a block of its own from the same pool.
class TauBlock
{
      public:
	TauBlock() = default;
	// What one block holds: its samples, and the pool's block size.
	static size_t samples(size_t blk, bool gyro)
	{
		return gyro ? 2 * blk : blk;
	}
	static size_t bytes(size_t blk, bool gyro)
	{
		return samples(blk, gyro) * sizeof(Eigen::Vector3d);
	}
	TauBlock(const std::shared_ptr<BlockPool> &pool, size_t blk, bool gyro)
	    : pool_(pool), n_(samples(blk, gyro)), a_(take(*pool, n_))
	{
		g_ = gyro ? a_ + blk : nullptr;
	}
	TauBlock(const TauBlock &o) : pool_(o.pool_), n_(o.n_)
	{
		if (o.a_) {
			a_ = take(*pool_, n_);
			std::copy_n(o.a_, n_, a_);
			g_ = o.g_ ? a_ + (o.g_ - o.a_) : nullptr;
		}
	}
	TauBlock(TauBlock &&o) noexcept : pool_(std::move(o.pool_)), n_(o.n_), a_(o.a_), g_(o.g_)
	{
		o.a_ = o.g_ = nullptr;
	}
	TauBlock &operator=(TauBlock o) noexcept
	{
		std::swap(pool_, o.pool_);
		std::swap(n_, o.n_);
		std::swap(a_, o.a_);
		std::swap(g_, o.g_);
		return *this;
	}
	~TauBlock()
	{
		if (a_)
			pool_->give(a_); // Vector3d: nothing to destroy
	}
	explicit operator bool() const
	{
		return a_ != nullptr;
	}
	Eigen::Vector3d *a() const
	{
		return a_;
	}
	Eigen::Vector3d *g() const
	{
		return g_;
	}

      private:
	static Eigen::Vector3d *take(BlockPool &pool, size_t n)
	{
		auto *v = static_cast<Eigen::Vector3d *>(pool.take());
		std::uninitialized_default_construct_n(v, n);
		return v;
	}
	std::shared_ptr<BlockPool> pool_;
	size_t n_ = 0;
	Eigen::Vector3d *a_ = nullptr, *g_ = nullptr;
};

// Sliding sums of one triad over the window, and of its two halves (the centre shared
// out), relative to a centre value c that keeps them at noise scale.
struct WindowSums {
	Eigen::Vector3d c = Eigen::Vector3d::Zero(), s = Eigen::Vector3d::Zero(),
	                q = Eigen::Vector3d::Zero(), h1 = Eigen::Vector3d::Zero(),
	                h2 = Eigen::Vector3d::Zero();
};

// Per-axis standard deviation of a triad over [i0, i1) of v.
template <class Get>
Eigen::Vector3d axis_std_of(const std::vector<SessionSample> &v, size_t i0, size_t i1, Get get)
{
	Eigen::Vector3d m = Eigen::Vector3d::Zero(), q = Eigen::Vector3d::Zero();
	for (size_t i = i0; i < i1; ++i)
		m += get(v[i]);
	m /= static_cast<double>(i1 - i0);
	for (size_t i = i0; i < i1; ++i)
		q += (get(v[i]) - m).cwiseAbs2();
	return (q / static_cast<double>(i1 - i0 - 1)).cwiseSqrt();
}

// Still by its own statistics: five sub-blocks of [0, m) with the same noise (no
// block more than twice another's spread) and the same mean (the spread of the whole
// at most 1.25 times the blocks' own). Empty when still, else why not.
template <class Get>
std::string not_still(const std::vector<SessionSample> &v, size_t m, Get get, const char *what)
{
	const size_t b = m / 5;
	if (b < 4)
		return "too few samples";
	Eigen::Vector3d lo = Eigen::Vector3d::Constant(INFINITY), hi = Eigen::Vector3d::Zero(),
	                ms = Eigen::Vector3d::Zero();
	for (size_t k = 0; k < 5; ++k) {
		const Eigen::Vector3d sd = axis_std_of(v, k * b, (k + 1) * b, get);
		lo = lo.cwiseMin(sd);
		hi = hi.cwiseMax(sd);
		ms += sd.cwiseAbs2();
	}
	const Eigen::Vector3d whole = axis_std_of(v, 0, 5 * b, get);
	const Eigen::Vector3d rms = (ms / 5.0).cwiseSqrt();
	for (int k = 0; k < 3; ++k) {
		if (!(lo[k] > 0))
			return std::string(what) + " axis " + "xyz"[k] + " constant";
		if (hi[k] > 2.0 * lo[k])
			return std::string(what) + " axis " + "xyz"[k] + " noise changes " +
			       fmt(hi[k] / lo[k], 2) + "x";
		if (whole[k] > 1.25 * rms[k])
			return std::string(what) + " axis " + "xyz"[k] + " mean moves";
	}
	return "";
}

// Per axis, the 20th percentile of the standard deviations of
// the non-overlapping blocks of w samples of [0, m).
template <class Get>
Eigen::Vector3d quiet_std(const std::vector<SessionSample> &v, size_t m, size_t w, Get get)
{
	std::vector<double> sd[3];
	for (size_t a = 0; a + w <= m; a += w) {
		const Eigen::Vector3d s = axis_std_of(v, a, a + w, get);
		for (int k = 0; k < 3; ++k)
			sd[k].push_back(s[k]);
	}
	Eigen::Vector3d r;
	for (int k = 0; k < 3; ++k) {
		auto &x = sd[k];
		auto q = x.begin() + static_cast<std::ptrdiff_t>(x.size() / 5);
		std::nth_element(x.begin(), q, x.end());
		r[k] = *q;
	}
	return r;
}

double median_of(std::vector<double> v)
{
	auto m = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
	std::nth_element(v.begin(), m, v.end());
	return *m;
}

} // namespace

struct StreamDetector::Impl {
	DetectOptions o;
	std::string source;
	AccelUnit accel_unit;
	GyroUnit gyro_unit;
	bool gyro = false, temp = false, known = false;
	TimeTracker tt;
	Detection D;

	// the prefix, until the period and the noise anchor are settled
	std::vector<SessionSample> pre;
	bool started = false;
	static constexpr size_t kMaxPrefix = size_t(1) << 17;
	static constexpr double kPrefixSeconds = 20.0;

	double fs = 0, period = 0, gap_thr = 0, tau_rest = 1.0;
	double inv_w = 0, inv_wm1 = 0, inv_half = 0;
	size_t w = 0, half = 0, edge = 0, blk = 0;
	Eigen::Vector3d thr2_a, thr2_g, shift_a, shift_g;

	std::vector<SessionSample> ring;
	size_t mask = 0, i = 0, zero_until = 0;
	WindowSums wa, wg;

	// the current still run
	bool open = false;
	size_t run_start = 0, run_last = 0;
	double t_run_start = 0, t_run_last = 0;
	// its trimmed part: moments in sub-blocks (for the thirds), doubled in length
	// whenever there are kBlocks of them
	static constexpr size_t kBlocks = 384;
	struct Block {
		Moments a, g;
	};
	std::vector<Block> blocks;
	Block cur;
	size_t block_len = 1, count = 0;
	Eigen::Vector3d ca, cg;
	double t_first = 0, t_last = 0, temp_sum = 0;
	std::vector<double> temp_bin_sum, temp_bin_n; // the warm-up's one-second means
	bool committed = false;

	// 4 s blocks of still samples for the correlation time: the current one, those of
	// a run not yet long enough to be a pose, and every stride-th committed one. A
	// block of a committed run that is not a stride-th one is counted, not copied: the
	// stride only doubles, so a block it skips now it skips at the block's end too.
	std::shared_ptr<BlockPool> tau_pool; // blocks of blk samples of each triad
	TauBlock tau;
	size_t tau_n = 0;      // samples in the current block
	bool tau_copy = false; // the current block's samples are copied
	std::vector<TauBlock> pending, kept_blocks;
	size_t stride = 1, blocks_seen = 0;
	static constexpr size_t kKeepBlocks = 96;

	// the statistics of each kept interval until the correlation time is known
	struct Stats {
		Moments a, g, a1, a3, g1, g3;
		Eigen::Vector3d ca, cg;
	};
	std::vector<Stats> stats;
	std::vector<size_t> stats_of; // interval index of each

	const Series *meta = nullptr;
	bool seen = false;

	// the current motion's samples since the end of the last committed still run:
	// mbuf from mbuf_head on (trimming moves the head; the samples before it are
	// dropped once they are half the buffer, so a trim costs no copy of the rest)
	std::vector<MotionSample> mbuf;
	size_t mbuf_head = 0;
	size_t mbuf_len() const
	{
		return mbuf.size() - mbuf_head;
	}
	bool mbuf_gap = false;
	size_t mbuf_n = 0, motion_total = 0;
	long prev_rest = -1; // interval index of the last committed still run

	void motion_add(const SessionSample &x)
	{
		if (prev_rest < 0)
			return; // before the first pose: no motion between two rests yet
		if (mbuf_len() > 0 && x.t - mbuf.back().t > gap_thr)
			mbuf_gap = true;
		++mbuf_n;
		if (mbuf_len() >= Detection::kMaxMotionSamples)
			return; // counted in mbuf_n: the motion is listed as too long
		MotionSample m;
		m.t = x.t;
		for (int k = 0; k < 3; ++k) {
			m.gyr[k] = static_cast<float>(x.gyr[k]);
			m.acc[k] = static_cast<float>(x.acc[k]);
		}
		mbuf.push_back(m);
	}

	// A still run just became a pose starting at t_first: the motion since the last
	// pose ends there.
	void motion_commit()
	{
		const size_t to = D.intervals.size(); // the index close_run will give this run
		if (prev_rest >= 0) {
			Motion mo;
			mo.from = static_cast<size_t>(prev_rest);
			mo.to = to;
			size_t end = 0;
			while (end < mbuf_len() && mbuf[mbuf_head + end].t <= t_first)
				++end;
			mo.n = mbuf_n - (mbuf_len() - end);
			if (mbuf_n > mbuf_len() && mo.n > end)
				mo.unusable = "longer than " +
				              std::to_string(Detection::kMaxMotionSamples) +
				              " samples (the cap kept per motion)";
			else if (mbuf_gap)
				mo.unusable = "a time gap (samples lost) within the motion";
			else if (end < 2)
				mo.unusable = "fewer than two samples between the rests";
			else if (motion_total + end > Detection::kMaxMotionTotal)
				mo.unusable = "beyond the " +
				              std::to_string(Detection::kMaxMotionTotal) +
				              " motion samples kept for one session";
			if (mo.unusable.empty()) {
				const auto first = mbuf.begin() + static_cast<long>(mbuf_head);
				mo.samples.assign(first, first + static_cast<long>(end));
				motion_total += end;
			}
			D.motions.push_back(std::move(mo));
		}
		mbuf.clear();
		mbuf_head = 0;
		mbuf_gap = false;
		mbuf_n = 0;
		prev_rest = static_cast<long>(to);
	}

	// Within a committed run only the samples after its last accumulated one can
	// belong to the next motion.
	void motion_trim()
	{
		size_t k = 0;
		while (k < mbuf_len() && mbuf[mbuf_head + k].t < t_last)
			++k;
		if (k) {
			mbuf_head += k;
			mbuf_n -= k;
			if (2 * mbuf_head >= mbuf.size()) {
				mbuf.erase(mbuf.begin(),
				           mbuf.begin() + static_cast<long>(mbuf_head));
				mbuf_head = 0;
			}
		}
		mbuf_gap = false;
	}

	void add(const SessionSample &x)
	{
		if (!seen) {
			// the columns, units and name a reader found are known by its first
			// sample (not when the detector is made: a reader fills them in)
			seen = true;
			source = meta->source;
			accel_unit = meta->accel_unit;
			gyro_unit = meta->gyro_unit;
			gyro = meta->has_gyro();
			temp = meta->has_temp();
			known = meta->sensor == "ADIS16350";
		}
		tt.add(x.t);
		if (temp && std::isfinite(x.temp)) {
			if (std::isnan(D.temp_t0))
				D.temp_t0 = x.t;
			const double b = std::floor(x.t - D.temp_t0);
			// a time far beyond the session is the time base's to refuse, not a bin
			if (b >= 0 && b < 1e7) {
				const auto k = static_cast<size_t>(b);
				if (k >= temp_bin_sum.size()) {
					temp_bin_sum.resize(k + 1, 0.0);
					temp_bin_n.resize(k + 1, 0.0);
				}
				temp_bin_sum[k] += x.temp;
				temp_bin_n[k] += 1.0;
			}
		}
		if (!started) {
			// Its whole length at once: growing it copied it and touched twice its
			// pages (a fault each) while the reader waited; the pages a prefix does
			// not reach are never touched.
			if (pre.empty())
				pre.reserve(kMaxPrefix);
			pre.push_back(x);
			if (pre.size() >= kMaxPrefix || x.t - pre.front().t >= kPrefixSeconds)
				start();
			return;
		}
		process(x);
	}

	void start()
	{
		started = true;
		period = tt.period();
		fs = period > 0 ? 1.0 / period : 0;
		if (!(fs > 0))
			throw InputError(source + ": time does not advance");
		if (!(o.window_s > 0) || !(o.factor > 1.0) || !(o.min_dwell_s > 0) || o.edge_s < 0)
			throw UsageError(
			    "detector: --window and --min-dwell must be > 0, --static-factor > 1, "
			    "--edge >= 0");
		w = static_cast<size_t>(std::lround(o.window_s * fs));
		w = std::max<size_t>(w, 5) | 1u; // odd, so the window has a centre sample
		half = w / 2;
		inv_w = 1.0 / static_cast<double>(w);
		inv_wm1 = 1.0 / static_cast<double>(w - 1);
		inv_half = 1.0 / static_cast<double>(half);
		D.window = w;
		edge = static_cast<size_t>(std::lround(o.edge_s * fs));
		gap_thr = gap_threshold_s(period);
		blk = std::max<size_t>(static_cast<size_t>(std::lround(4.0 * fs)),
		                       kCorrelationMinBlock);
		if (pre.size() < w + 2)
			throw InputError(source + ": " + std::to_string(pre.size()) +
			                 " samples is shorter than one " + fmt(o.window_s) +
			                 " s detector window");
		anchor();
		const Eigen::Vector3d fa = D.accel_ref_std * o.factor,
		                      fg = D.gyro_ref_std * o.factor;
		thr2_a = fa.cwiseAbs2();
		thr2_g = fg.cwiseAbs2();
		// The half-window means of still data differ by noise of sd
		// sigma sqrt(2 tau / half), tau the correlation time (of the initial rest when
		// it is still); a margin of 3 x factor of it keeps the noise from splitting
		// poses.
		const double shift_k =
		    3.0 * o.factor * std::sqrt(2.0 * tau_rest / static_cast<double>(half));
		shift_a = D.accel_ref_std * shift_k;
		shift_g = D.gyro_ref_std * shift_k;
		size_t r = 1;
		while (r < w + edge + 4)
			r <<= 1;
		ring.resize(r);
		mask = r - 1;
		tau_pool = std::make_shared<BlockPool>(TauBlock::bytes(blk, gyro));
		std::vector<SessionSample> p;
		p.swap(pre);
		for (const auto &x : p)
			process(x);
	}

	// The absolute noise anchor. White noise of one-sided density d sampled at fs with
	// an ideal anti-alias filter has a per-sample standard deviation d*sqrt(fs/2).
	void anchor()
	{
		const double g_unit =
		    accel_unit == AccelUnit::G ? 1.0 : MPCAL_STANDARD_GRAVITY_MPS2;
		const double r_unit = gyro_unit == GyroUnit::DPS ? 1.0 : MPCAL_DEG2RAD;
		const double root = std::sqrt(fs / 2.0);
		const Eigen::Vector3d ds_acc =
		    Eigen::Vector3d::Constant(ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * g_unit * root);
		const Eigen::Vector3d ds_gyr =
		    Eigen::Vector3d::Constant(ADIS_GYRO_NOISE_DENSITY_DPS_RTHZ * r_unit * root);
		const std::string au = unit_name(accel_unit), gu = unit_name(gyro_unit);
		const bool given_a = o.accel_density > 0, given_g = o.gyro_density > 0 || !gyro;
		const auto acc_of = [](const SessionSample &x) { return x.acc; };
		const auto gyr_of = [](const SessionSample &x) { return x.gyr; };
		const size_t m =
		    std::min(pre.size(), static_cast<size_t>(std::lround(o.rest_s * fs)));
		std::string why = not_still(pre, m, acc_of, "accelerometer");
		if (why.empty() && gyro)
			why = not_still(pre, m, gyr_of, "gyro");
		// A steady vibration passes that test; it is far above the noise of the
		// quietest blocks of the prefix.
		const auto louder = [&](auto get, const char *what) -> std::string {
			const Eigen::Vector3d r = axis_std_of(pre, 0, m, get),
			                      q = quiet_std(pre, pre.size(), w, get);
			for (int k = 0; k < 3; ++k)
				if (r[k] > 3.0 * q[k])
					return std::string(what) + " axis " + "xyz"[k] +
					       " varies by " + fmt(r[k]) + " rms, " +
					       fmt(r[k] / q[k], 2) +
					       " times the quietest fifth of the first " +
					       fmt(static_cast<double>(pre.size()) / fs, 3) + " s";
			return "";
		};
		if (why.empty())
			why = louder(acc_of, "accelerometer");
		if (why.empty() && gyro)
			why = louder(gyr_of, "gyro");
		if (why.empty() && m >= 20) {
			// the noise's correlation time, for the half-window test
			std::vector<Eigen::Vector3d> xa(m), xg;
			for (size_t k = 0; k < m; ++k)
				xa[k] = pre[k].acc;
			tau_rest = correlation_time(xa, {{0, m}}, m);
			if (gyro) {
				xg.resize(m);
				for (size_t k = 0; k < m; ++k)
					xg[k] = pre[k].gyr;
				tau_rest = std::max(tau_rest, correlation_time(xg, {{0, m}}, m));
			}
			tau_rest = std::clamp(tau_rest, 1.0, 64.0);
		}
		std::string given;
		if (given_a) {
			D.accel_ref_std = Eigen::Vector3d::Constant(o.accel_density * root);
			given =
			    "accelerometer " + fmt(o.accel_density) + " " + au + "/sqrt(Hz) given";
		}
		if (o.gyro_density > 0 && gyro) {
			D.gyro_ref_std = Eigen::Vector3d::Constant(o.gyro_density * root);
			given += std::string(given.empty() ? "" : ", ") + "gyro " +
			         fmt(o.gyro_density) + " " + gu + "/sqrt(Hz) given";
		}
		if (!gyro)
			D.gyro_ref_std = ds_gyr;
		if (given_a && given_g) {
			D.reference = "noise densities (" + given + ") at " + fmt(fs, 5) + " Hz";
			return;
		}
		const bool datasheet = o.noise == NoiseReference::Datasheet ||
		                       (o.noise == NoiseReference::Auto && known);
		if (datasheet) {
			if (!given_a)
				D.accel_ref_std = ds_acc;
			if (!given_g)
				D.gyro_ref_std = ds_gyr;
			D.reference =
			    "ADIS16350 data sheet noise density (" +
			    fmt(ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * g_unit) + " " + au + "/sqrt(Hz)" +
			    (gyro ? ", " + fmt(ADIS_GYRO_NOISE_DENSITY_DPS_RTHZ * r_unit) + " " +
			                gu + "/sqrt(Hz)"
			          : "") +
			    ")" + (given.empty() ? "" : ", " + given) + " at " + fmt(fs, 5) +
			    " Hz" +
			    (known && o.noise == NoiseReference::Auto
			         ? " (the input is an ADIS16350 stream)"
			         : "");
		} else if (o.noise == NoiseReference::Rest) {
			if (m < 20 || static_cast<double>(m) < 0.9 * o.rest_s * fs)
				throw InputError(
				    source + ": the initial rest of " + fmt(o.rest_s) +
				    " s does not fit in the session; shorten --rest or "
				    "give --accel-noise-density");
			if (!why.empty())
				throw InputError(
				    source + ": the initial rest (first " + fmt(o.rest_s) +
				    " s) is not still (" + why +
				    "); record a still start, or give --accel-noise-density "
				    "and --gyro-noise-density");
		}
		const double secs = static_cast<double>(m) / fs;
		if (datasheet)
			return;
		if (why.empty() && m >= 20) {
			if (!given_a)
				D.accel_ref_std = axis_std_of(pre, 0, m, acc_of);
			if (!given_g)
				D.gyro_ref_std = axis_std_of(pre, 0, m, gyr_of);
			D.reference = "measured initial rest (first " + fmt(secs, 3) +
			              " s: " + fmt(D.accel_ref_std.maxCoeff()) + " " + au + " rms" +
			              (gyro && !given_g ? ", " + fmt(D.gyro_ref_std.maxCoeff()) +
			                                      " " + gu + " rms"
			                                : "") +
			              ")" + (given.empty() ? "" : ", " + given);
		} else {
			const size_t all = pre.size();
			if (!given_a)
				D.accel_ref_std = quiet_std(pre, all, w, acc_of);
			if (!given_g)
				D.gyro_ref_std = quiet_std(pre, all, w, gyr_of);
			D.reference =
			    "measured on the quietest fifth of the " + fmt(o.window_s, 3) +
			    " s blocks of the first " + fmt(static_cast<double>(all) / fs, 3) +
			    " s (" + fmt(D.accel_ref_std.maxCoeff()) + " " + au + " rms" +
			    (gyro && !given_g
			         ? ", " + fmt(D.gyro_ref_std.maxCoeff()) + " " + gu + " rms"
			         : "") +
			    "; the initial rest is not still: " + why + ")" +
			    (given.empty() ? "" : ", " + given);
		}
		for (int k = 0; k < 3; ++k) {
			if (!(D.accel_ref_std[k] > 0))
				throw InputError(
				    source + ": the accelerometer's axis " + "xyz"[k] +
				    " does not vary where the sensor is still: constant or "
				    "clipped data? Give its noise with --accel-noise-density");
			if (gyro && !(D.gyro_ref_std[k] > 0))
				throw InputError(
				    source + ": the gyro's axis " + "xyz"[k] +
				    " does not vary where the sensor is still: constant or "
				    "clipped data? Give its noise with --gyro-noise-density");
		}
	}

	static void window_init(WindowSums &ws, const std::vector<SessionSample> &ring, size_t mask,
	                        size_t k, size_t w, size_t half, bool gyr)
	{
		const auto at = [&](size_t j) -> const Eigen::Vector3d & {
			return gyr ? ring[j & mask].gyr : ring[j & mask].acc;
		};
		ws.c = at(k);
		ws.s.setZero();
		ws.q.setZero();
		ws.h1.setZero();
		ws.h2.setZero();
		for (size_t j = 0; j < w; ++j) {
			const Eigen::Vector3d d = at(k + j) - ws.c;
			ws.s += d;
			ws.q += d.cwiseAbs2();
			if (j < half)
				ws.h1 += d;
			else if (j > half)
				ws.h2 += d;
		}
	}

	static void window_slide(WindowSums &ws, const std::vector<SessionSample> &ring,
	                         size_t mask, size_t k, size_t w, size_t half, bool gyr)
	{
		const auto at = [&](size_t j) {
			const SessionSample &x = ring[j & mask];
			return gyr ? x.gyr.data() : x.acc.data();
		};
		const double *in = at(k + w - 1), *out = at(k - 1), *h1in = at(k + half - 1),
		             *h2out = at(k + half);
		double *S = ws.s.data(), *Q = ws.q.data(), *H1 = ws.h1.data(), *H2 = ws.h2.data();
		const double *c = ws.c.data();
		for (int a = 0; a < 3; ++a) {
			const double di = in[a] - c[a], dout = out[a] - c[a];
			S[a] += di - dout;
			Q[a] += di * di - dout * dout;
			H1[a] += h1in[a] - out[a];
			H2[a] += in[a] - h2out[a];
		}
	}

	bool quiet(const WindowSums &ws, const Eigen::Vector3d &thr2,
	           const Eigen::Vector3d &shift_thr) const
	{
		for (int k = 0; k < 3; ++k) {
			const double var = (ws.q[k] - ws.s[k] * ws.s[k] * inv_w) * inv_wm1;
			if (!(var <= thr2[k]) ||
			    !(std::fabs(ws.h2[k] - ws.h1[k]) * inv_half <= shift_thr[k]))
				return false;
		}
		return true;
	}

	void process(const SessionSample &x)
	{
		ring[i & mask] = x;
		// A time gap breaks any run: the sensor may have moved while nothing was
		// logged. The windows centred within half a window of it are not still.
		if (i > 0 && x.t - ring[(i - 1) & mask].t > gap_thr)
			zero_until = i + half;
		if (i + 1 >= w) {
			const size_t k = i + 1 - w;
			// Re-summed now and then so that rounding cannot build up over a long
			// session.
			if (k % 65536 == 0) {
				window_init(wa, ring, mask, k, w, half, false);
				if (gyro)
					window_init(wg, ring, mask, k, w, half, true);
			} else {
				window_slide(wa, ring, mask, k, w, half, false);
				if (gyro)
					window_slide(wg, ring, mask, k, w, half, true);
			}
			const size_t c = k + half;
			const bool still = c >= zero_until && quiet(wa, thr2_a, shift_a) &&
			                   (!gyro || quiet(wg, thr2_g, shift_g));
			on_flag(c, still);
		}
		++i;
	}

	void on_flag(size_t f, bool still)
	{
		const bool motions = o.keep_motions && gyro;
		if (motions)
			motion_add(ring[f & mask]);
		if (!still) {
			if (open)
				close_run();
			return;
		}
		const SessionSample &x = ring[f & mask];
		if (!open) {
			open = true;
			run_start = f;
			t_run_start = x.t;
		}
		run_last = f;
		t_run_last = x.t;
		if (f - run_start >= 2 * edge)
			accumulate(ring[(f - edge) & mask]);
		if (motions && committed && count > 0)
			motion_trim();
	}

	static void add_moment(Moments &m, const Eigen::Vector3d &x, const Eigen::Vector3d &c)
	{
		const double d0 = x[0] - c[0], d1 = x[1] - c[1], d2 = x[2] - c[2];
		++m.n;
		m.s[0] += d0;
		m.s[1] += d1;
		m.s[2] += d2;
		double *q = m.q.data(); // symmetric: the upper triangle now, the rest at the end
		q[0] += d0 * d0;
		q[3] += d0 * d1;
		q[4] += d1 * d1;
		q[6] += d0 * d2;
		q[7] += d1 * d2;
		q[8] += d2 * d2;
	}

	static void symmetrise(Moments &m)
	{
		m.q(1, 0) = m.q(0, 1);
		m.q(2, 0) = m.q(0, 2);
		m.q(2, 1) = m.q(1, 2);
	}

	void accumulate(const SessionSample &x)
	{
		if (count == 0) {
			ca = x.acc;
			cg = gyro ? x.gyr : Eigen::Vector3d::Zero();
			t_first = x.t;
			blocks.clear();
			cur = Block();
			block_len = 1;
			temp_sum = 0;
			committed = false;
			tau_n = 0; // the current block, if any, is filled again
			pending.clear();
		}
		++count;
		t_last = x.t;
		add_moment(cur.a, x.acc, ca);
		if (gyro)
			add_moment(cur.g, x.gyr, cg);
		if (temp)
			temp_sum += x.temp;
		if (cur.a.n == block_len) {
			blocks.push_back(cur);
			cur = Block();
			if (blocks.size() == kBlocks) {
				for (size_t k = 0; k < kBlocks / 2; ++k) {
					Block b = blocks[2 * k];
					b.a += blocks[2 * k + 1].a;
					b.g += blocks[2 * k + 1].g;
					blocks[k] = b;
				}
				blocks.resize(kBlocks / 2);
				block_len *= 2;
			}
		}
		if (tau_n == 0)
			tau_copy = !committed || blocks_seen % stride == 0;
		if (tau_copy) {
			if (!tau)
				tau = TauBlock(tau_pool, blk, gyro);
			tau.a()[tau_n] = x.acc;
			if (gyro)
				tau.g()[tau_n] = x.gyr;
		}
		if (++tau_n == blk) {
			tau_n = 0;
			if (!tau_copy) {
				++blocks_seen; // committed: pending is empty, this block is next
			} else {
				pending.push_back(std::move(tau));
				if (pending.size() > kKeepBlocks)
					pending.erase(pending.begin());
			}
		}
		if (!committed && t_last - t_first + period >= o.min_dwell_s * (1 - 1e-9) &&
		    count >= 10) {
			committed = true;
			if (o.keep_motions && gyro)
				motion_commit();
		}
		if (committed && !pending.empty()) {
			for (auto &b : pending)
				keep_block(std::move(b));
			pending.clear();
		}
	}

	void keep_block(TauBlock &&b)
	{
		if (blocks_seen++ % stride != 0)
			return;
		kept_blocks.push_back(std::move(b));
		if (kept_blocks.size() > kKeepBlocks) {
			// from k = 1: block 0 stays where it is (a move onto itself would empty it)
			for (size_t k = 1; 2 * k < kept_blocks.size(); ++k)
				kept_blocks[k] = std::move(kept_blocks[2 * k]);
			kept_blocks.resize((kept_blocks.size() + 1) / 2);
			stride *= 2;
		}
	}

	void close_run()
	{
		open = false;
		const size_t j = run_last + 1;
		Interval iv;
		iv.i0 = run_start;
		iv.i1 = j;
		iv.t0 = t_run_start;
		iv.t1 = t_run_last;
		if (j - run_start > 2 * edge) {
			iv.i0 = run_start + edge;
			iv.i1 = j - edge;
		}
		const size_t n = count;
		count = 0;
		const double dur = n ? t_last - t_first + period : 0.0;
		iv.n = iv.i1 - iv.i0;
		if (!committed || n == 0) {
			if (D.intervals.size() >= Detection::kMaxShortListed) {
				++D.short_unlisted;
				return;
			}
			iv.reason = "too short: " + fmt(dur, 2) + " s still after trimming " +
			            fmt(o.edge_s, 2) + " s edges (min dwell " +
			            fmt(o.min_dwell_s, 2) + " s)";
			D.intervals.push_back(std::move(iv));
			return;
		}
		if (cur.a.n)
			blocks.push_back(cur);
		iv.kept = true;
		iv.t0 = t_first;
		iv.t1 = t_last;
		iv.n = n;
		Stats st;
		st.ca = ca;
		st.cg = cg;
		// the thirds, to the nearest sub-block
		const size_t third = n / 3;
		size_t k1 = 0, acc = 0;
		while (k1 < blocks.size() && acc + blocks[k1].a.n / 2 < third)
			acc += blocks[k1++].a.n;
		size_t k3 = blocks.size(), acc3 = 0;
		while (k3 > k1 && acc3 + blocks[k3 - 1].a.n / 2 < third)
			acc3 += blocks[--k3].a.n;
		for (auto &b : blocks) {
			symmetrise(b.a);
			symmetrise(b.g);
		}
		for (size_t k = 0; k < blocks.size(); ++k) {
			st.a += blocks[k].a;
			st.g += blocks[k].g;
			if (k < k1) {
				st.a1 += blocks[k].a;
				st.g1 += blocks[k].g;
			}
			if (k >= k3) {
				st.a3 += blocks[k].a;
				st.g3 += blocks[k].g;
			}
		}
		if (temp)
			iv.temp_mean = temp_sum / static_cast<double>(n);
		const size_t per_part =
		    (blocks.size() + Interval::kMaxParts - 1) / Interval::kMaxParts;
		for (size_t k = 0; k < blocks.size(); k += per_part) {
			Interval::PartSum part;
			for (size_t b = k; b < std::min(blocks.size(), k + per_part); ++b) {
				part.n += blocks[b].a.n;
				part.sum += blocks[b].a.s;
			}
			part.sum += static_cast<double>(part.n) * ca;
			iv.acc_parts.push_back(part);
		}
		stats_of.push_back(D.intervals.size());
		stats.push_back(st);
		D.intervals.push_back(std::move(iv));
	}

	Detection finish()
	{
		if (!seen)
			throw InputError(source +
			                 ": no samples (empty file or only comments/header)");
		D.temp_seconds.resize(temp_bin_sum.size());
		for (size_t k = 0; k < temp_bin_sum.size(); ++k)
			D.temp_seconds[k] =
			    temp_bin_n[k] > 0 ? temp_bin_sum[k] / temp_bin_n[k] : NAN;
		if (!started)
			start();
		if (open)
			close_run();
		// The correlation time is a property of the sensor's filter setting: pooled
		// over the still runs so each pose's standard error does not carry its own
		// noisy estimate of it.
		// Each kept block is blk samples (blk >= kCorrelationMinBlock), read where
		// it lies.
		std::vector<const Eigen::Vector3d *> starts_a, starts_g;
		for (const auto &b : kept_blocks) {
			starts_a.push_back(b.a());
			if (gyro)
				starts_g.push_back(b.g());
		}
		D.accel_tau = correlation_time(starts_a, blk);
		D.gyro_tau = gyro ? correlation_time(starts_g, blk) : 1.0;
		kept_blocks.clear();

		const double g_unit =
		    accel_unit == AccelUnit::G ? 1.0 : MPCAL_STANDARD_GRAVITY_MPS2;
		const double r_unit = gyro_unit == GyroUnit::DPS ? 1.0 : MPCAL_DEG2RAD;
		const double acc_floor = 1e-3 * g_unit, gyr_floor = 0.05 * r_unit;
		for (size_t k = 0; k < stats.size(); ++k) {
			Interval &iv = D.intervals[stats_of[k]];
			const Stats &st = stats[k];
			Interval A, B;
			set_acc(iv, st.a, st.ca, D.accel_tau);
			set_acc(A, st.a1, st.ca, D.accel_tau);
			set_acc(B, st.a3, st.ca, D.accel_tau);
			if (gyro) {
				set_gyr(iv, st.g, st.cg, D.gyro_tau);
				set_gyr(A, st.g1, st.cg, D.gyro_tau);
				set_gyr(B, st.g3, st.cg, D.gyro_tau);
			}
			// Slow motion or settling passes a variance test; a shift of the mean
			// between the first and last third does not.
			for (int a = 0; a < 3 && iv.kept && st.a1.n > 1 && st.a3.n > 1; ++a) {
				const double d = B.acc_mean[a] - A.acc_mean[a];
				const double se = std::sqrt(A.acc_cov(a, a) + B.acc_cov(a, a));
				if (std::fabs(d) > o.drift_sigma * se && std::fabs(d) > acc_floor) {
					iv.kept = false;
					iv.reason = std::string("drifting: accelerometer ") +
					            "xyz"[a] + " moves " + fmt(d) + " " +
					            unit_name(accel_unit) +
					            " between first and last third (" +
					            fmt(std::fabs(d) / se, 2) +
					            " sigma): settling or slow motion";
				}
				if (iv.kept && gyro) {
					const double dg = B.gyr_mean[a] - A.gyr_mean[a];
					const double sg =
					    std::sqrt(A.gyr_cov(a, a) + B.gyr_cov(a, a));
					if (std::fabs(dg) > o.drift_sigma * sg &&
					    std::fabs(dg) > gyr_floor) {
						iv.kept = false;
						iv.reason = std::string("drifting: gyro ") +
						            "xyz"[a] + " changes " + fmt(dg) + " " +
						            unit_name(gyro_unit) +
						            " between first and last third (" +
						            fmt(std::fabs(dg) / sg, 2) +
						            " sigma): rate not constant";
					}
				}
			}
		}
		if (gyro)
			classify_rotation(o.rotation_dps * r_unit);
		const auto is_pose = [](const Interval &iv) {
			return iv.kept && iv.kind == IntervalKind::Static;
		};
		D.t_first = tt.first();
		D.t_last = tt.last();
		for (Motion &mo : D.motions) {
			const Interval &a = D.intervals[mo.from], &b = D.intervals[mo.to];
			if (!mo.unusable.empty() || (is_pose(a) && is_pose(b)))
				continue;
			const Interval &bad = is_pose(a) ? b : a;
			mo.unusable = std::string("the rest at ") + fmt(bad.t0, 1) + "-" +
			              fmt(bad.t1, 1) + " s is not a static pose (" +
			              (bad.kept ? "rotating" : bad.reason) + ")";
			mo.samples.clear();
			mo.samples.shrink_to_fit();
		}
		return std::move(D);
	}

	// Rotation segments on bias-corrected rates: the bias is the median rate of the
	// runs within the threshold of it, found from the slowest run by a few rounds.
	void classify_rotation(double thr)
	{
		std::vector<Interval *> kept;
		for (auto &iv : D.intervals)
			if (iv.kept)
				kept.push_back(&iv);
		if (kept.empty())
			return;
		Eigen::Vector3d b = kept[0]->gyr_mean;
		for (const Interval *iv : kept)
			if (iv->gyr_mean.norm() < b.norm())
				b = iv->gyr_mean;
		for (int round = 0; round < 4; ++round) {
			std::vector<double> ax[3];
			for (const Interval *iv : kept)
				if ((iv->gyr_mean - b).norm() <= thr)
					for (int k = 0; k < 3; ++k)
						ax[k].push_back(iv->gyr_mean[k]);
			if (ax[0].empty())
				break;
			for (int k = 0; k < 3; ++k)
				b[k] = median_of(ax[k]);
		}
		D.gyro_bias = b;
		for (Interval *iv : kept)
			iv->kind = (iv->gyr_mean - b).norm() > thr ? IntervalKind::Rotation
			                                           : IntervalKind::Static;
	}
};

StreamDetector::StreamDetector(const Series &meta, const DetectOptions &o)
    : p_(std::make_unique<Impl>())
{
	p_->o = o;
	p_->source = meta.source;
	p_->accel_unit = meta.accel_unit;
	p_->gyro_unit = meta.gyro_unit;
	p_->meta = &meta;
}

StreamDetector::~StreamDetector() = default;

void StreamDetector::add(const SessionSample &x)
{
	p_->add(x);
}

void StreamDetector::add_batch(const SessionSample *x, size_t n)
{
	Impl &d = *p_;
	for (size_t i = 0; i < n; ++i)
		d.add(x[i]);
}

TimeTracker &StreamDetector::time_base()
{
	return p_->tt;
}

Detection StreamDetector::finish()
{
	return p_->finish();
}

const std::vector<Interval> &StreamDetector::closed_intervals() const
{
	return p_->D.intervals;
}

StreamDetector::Live StreamDetector::live() const
{
	const Impl &d = *p_;
	Live l;
	l.started = d.started;
	l.prefix_need_s = Impl::kPrefixSeconds;
	if (!d.started && !d.pre.empty())
		l.prefix_s = d.pre.back().t - d.pre.front().t;
	l.still = d.open;
	l.min_dwell_s = d.o.min_dwell_s;
	if (d.open && d.count > 0)
		l.held_s = d.t_last - d.t_first + d.period;
	l.closed = d.D.intervals.size() + d.D.short_unlisted;
	return l;
}

Detection StreamDetector::snapshot() const
{
	if (!p_->started)
		throw InputError(p_->source +
		                 ": the detector has not settled its noise anchor yet");
	Impl copy = *p_;
	copy.open = false; // the run being held is not a pose yet
	return copy.finish();
}

Detection detect(const Series &s, const DetectOptions &o)
{
	StreamDetector d(s, o);
	SessionSample x;
	for (size_t k = 0; k < s.acc.size(); ++k) {
		x.t = s.t[k];
		x.acc = s.acc[k];
		if (s.has_gyro())
			x.gyr = s.gyr[k];
		if (s.has_temp())
			x.temp = s.temp[k];
		d.add(x);
	}
	return d.finish();
}

} // namespace mpcal
