#include "core/allan.hpp"

#include <type_traits>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace mpcal
{

const char *allan_noise_name(AllanNoiseType t)
{
	switch (t) {
	case AllanNoiseType::WhiteFM:
		return "white";
	case AllanNoiseType::FlickerFM:
		return "flicker";
	case AllanNoiseType::RandomWalkFM:
		return "random walk";
	}
	return "?";
}

double allan_edf(double n_samples, double m, AllanNoiseType t)
{
	const double N = n_samples + 1.0; // phase points
	if (n_samples < 2.0 * m + 1.0 || m < 1.0)
		return 0.0;
	double edf = 0;
	switch (t) {
	case AllanNoiseType::WhiteFM:
		edf = (3.0 * (N - 1.0) / (2.0 * m) - 2.0 * (N - 2.0) / N) * 4.0 * m * m /
		      (4.0 * m * m + 5.0);
		break;
	case AllanNoiseType::FlickerFM:
		edf = m == 1.0 ? 2.0 * (N - 2.0) / (2.3 * N - 4.9)
		               : 5.0 * N * N / (4.0 * m * (N + 3.0 * m));
		break;
	case AllanNoiseType::RandomWalkFM:
		edf = (N - 2.0) / m * ((N - 1.0) * (N - 1.0) - 3.0 * m * (N - 1.0) + 4.0 * m * m) /
		      ((N - 3.0) * (N - 3.0));
		break;
	}
	// The formulas are approximations: a short segment must not count negatively.
	return std::max(edf, 0.0);
}

namespace
{

// The regularised lower incomplete gamma function P(a, x): its series below a + 1,
// the continued fraction of Q = 1 - P above (Lentz's method).
double gamma_p(double a, double x)
{
	if (x <= 0)
		return 0.0;
	// lgamma_r: lgamma writes the global signgam, a race when two threads fit
	int sign = 0;
	const double lg = ::lgamma_r(a, &sign);
	if (x < a + 1.0) {
		double term = 1.0 / a, sum = term;
		for (int n = 1; n < 100000; ++n) {
			term *= x / (a + n);
			sum += term;
			if (std::fabs(term) < std::fabs(sum) * 1e-15)
				break;
		}
		return sum * std::exp(-x + a * std::log(x) - lg);
	}
	const double tiny = 1e-300;
	double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
	for (int i = 1; i < 100000; ++i) {
		const double an = -i * (i - a);
		b += 2.0;
		d = an * d + b;
		if (std::fabs(d) < tiny)
			d = tiny;
		c = b + an / c;
		if (std::fabs(c) < tiny)
			c = tiny;
		d = 1.0 / d;
		const double del = d * c;
		h *= del;
		if (std::fabs(del - 1.0) < 1e-15)
			break;
	}
	return 1.0 - std::exp(-x + a * std::log(x) - lg) * h;
}

} // namespace

namespace
{
double chi2_quantile_uncached(double p, double nu);
} // namespace

double chi2_quantile(double p, double nu)
{
	if (!(p > 0 && p < 1) || !(nu > 0))
		throw std::invalid_argument("chi2_quantile: p must be in (0, 1) and nu > 0");
	// The noise fit asks for the same few (p, nu) thousands of times (each point's
	// interval whenever its noise type is set): the last answers are kept.
	struct Known {
		double p, nu, x;
	};
	thread_local Known known[64];
	thread_local size_t next_known = 0, known_count = 0;
	for (size_t i = 0; i < known_count; ++i)
		if (known[i].p == p && known[i].nu == nu)
			return known[i].x;
	const double x = chi2_quantile_uncached(p, nu);
	known[next_known] = {p, nu, x};
	next_known = (next_known + 1) % 64;
	known_count = std::min<size_t>(known_count + 1, 64);
	return x;
}

namespace
{

double chi2_quantile_uncached(double p, double nu)
{
	// Wilson-Hilferty: accurate to far better than 1e-4 of the value at this many
	// degrees of freedom, where the series of P would need thousands of terms.
	const double z = std::sqrt(2.0) * [](double q) {
		// inverse erf by Newton on std::erf, from a rational start
		double w = q < 0 ? -1.0 : 1.0, y = 0;
		const double a = 0.147, l = std::log(1.0 - q * q);
		const double t = 2.0 / (M_PI * a) + l / 2.0;
		y = w * std::sqrt(std::sqrt(t * t - l / a) - t);
		for (int i = 0; i < 4; ++i)
			y -= (std::erf(y) - q) / (2.0 / std::sqrt(M_PI) * std::exp(-y * y));
		return y;
	}(2.0 * p - 1.0);
	const double h = 2.0 / (9.0 * nu);
	const double wh = nu * std::pow(1.0 - h + z * std::sqrt(h), 3.0);
	if (nu > 1000.0)
		return wh;
	// Bisection on P(nu/2, x/2) in log x: monotone, and exact to the tolerance.
	double lo = 1e-300, hi = std::max(10.0 * nu, 100.0);
	while (gamma_p(nu / 2.0, hi / 2.0) < p)
		hi *= 2.0;
	double llo = std::log(lo), lhi = std::log(hi);
	for (int i = 0; i < 200 && lhi - llo > 1e-13; ++i) {
		const double mid = 0.5 * (llo + lhi);
		if (gamma_p(nu / 2.0, std::exp(mid) / 2.0) < p)
			llo = mid;
		else
			lhi = mid;
	}
	return std::exp(0.5 * (llo + lhi));
}

} // namespace

double AllanPoint::adev() const
{
	return std::sqrt(avar);
}

AllanAccumulator::AllanAccumulator(size_t channels) : channels_(channels)
{
	if (channels == 0)
		throw std::invalid_argument("AllanAccumulator: no channels");
	oct_.resize(kMaxOctaves);
	for (int k = 0; k < kMaxOctaves; ++k) {
		Octave &o = oct_[static_cast<size_t>(k)];
		o.m = uint64_t{1} << k;
		o.stride = std::max<uint64_t>(1, o.m / kFullOverlap);
		o.lag = static_cast<unsigned>(o.m / o.stride);
		unsigned size = 1;
		while (size < 2 * o.lag + 1)
			size <<= 1;
		o.mask = size - 1;
		o.ring.assign(static_cast<size_t>(size) * channels, 0.0);
		o.sum.assign(channels, 0.0);
	}
	offset_.assign(channels, 0.0);
	cum_.assign(channels, 0.0);
	reset();
}

namespace
{

// One octave's new sum and, from its third, the squared second difference; C the
// channels, a constant for the usual counts so that the loops unroll.
template <size_t C>
void push_sums(double *ring, uint64_t pushed, unsigned lag, unsigned mask, const double *cum,
               double *sum, uint64_t &terms, size_t channels)
{
	const size_t n = C ? C : channels;
	double *now = &ring[(pushed & mask) * n];
	for (size_t c = 0; c < n; ++c)
		now[c] = cum[c];
	if (pushed >= 2u * lag) {
		const double *a = &ring[((pushed - lag) & mask) * n];
		const double *b = &ring[((pushed - 2u * lag) & mask) * n];
		for (size_t c = 0; c < n; ++c) {
			const double d = now[c] - 2.0 * a[c] + b[c];
			sum[c] += d * d;
		}
		++terms;
	}
}

} // namespace

void AllanAccumulator::push(Octave &o)
{
	const auto run = [&](auto fixed) {
		push_sums<decltype(fixed)::value>(o.ring.data(), o.pushed, o.lag, o.mask,
		                                  cum_.data(), o.sum.data(), o.terms, channels_);
	};
	switch (channels_) {
	case 3:
		run(std::integral_constant<size_t, 3>());
		break;
	case 6:
		run(std::integral_constant<size_t, 6>());
		break;
	case 9:
		run(std::integral_constant<size_t, 9>());
		break;
	default:
		run(std::integral_constant<size_t, 0>());
		break;
	}
	++o.pushed;
}

void AllanAccumulator::add(const double *x)
{
	const size_t C = channels_;
	if (!have_offset_) {
		// Sums of deviations from the first sample stay small: no precision is lost
		// to a large constant (1 g on a vertical accelerometer).
		for (size_t c = 0; c < C; ++c)
			offset_[c] = x[c];
		have_offset_ = true;
	}
	for (size_t c = 0; c < C; ++c)
		cum_[c] += x[c] - offset_[c];
	++seg_n_;
	++total_;
	// Strides are powers of two growing with the octave: the first octave whose
	// stride does not divide the count ends the octaves due at this sample.
	for (Octave &o : oct_) {
		if (seg_n_ & (o.stride - 1))
			break;
		push(o);
	}
}

void AllanAccumulator::finish_segment()
{
	if (seg_n_ == 0)
		return;
	for (Octave &o : oct_)
		for (int t = 0; t < 3; ++t)
			o.edf[t] += allan_edf(static_cast<double>(seg_n_), static_cast<double>(o.m),
			                      static_cast<AllanNoiseType>(t));
	longest_ = std::max(longest_, seg_n_);
	++segments_;
}

void AllanAccumulator::reset()
{
	finish_segment();
	seg_n_ = 0;
	std::fill(cum_.begin(), cum_.end(), 0.0);
	for (Octave &o : oct_) {
		o.pushed = 0;
		push(o); // S_0 = 0
	}
}

uint64_t AllanAccumulator::longest_segment() const
{
	return std::max(longest_, seg_n_);
}

void AllanAccumulator::set_noise_type(AllanPoint &p, AllanNoiseType t) const
{
	const Octave &o = oct_[static_cast<size_t>(p.octave)];
	p.noise_type = t;
	p.edf = o.edf[static_cast<int>(t)] +
	        allan_edf(static_cast<double>(seg_n_), static_cast<double>(o.m), t);
	const double dev = p.adev();
	if (p.edf > 0) {
		p.adev_lo = dev * std::sqrt(p.edf / chi2_quantile(0.5 + 0.6826894921 / 2, p.edf));
		p.adev_hi = dev * std::sqrt(p.edf / chi2_quantile(0.5 - 0.6826894921 / 2, p.edf));
	} else {
		p.adev_lo = 0;
		p.adev_hi = INFINITY;
	}
}

std::vector<AllanPoint> AllanAccumulator::points(size_t c, double rate_hz,
                                                 double max_fraction) const
{
	std::vector<AllanPoint> out;
	const double longest = static_cast<double>(longest_segment());
	for (size_t k = 0; k < oct_.size(); ++k) {
		const Octave &o = oct_[k];
		const double m = static_cast<double>(o.m);
		if (o.terms == 0 || m > max_fraction * longest)
			break;
		AllanPoint p;
		p.octave = static_cast<int>(k);
		p.m = o.m;
		p.tau_s = m / rate_hz;
		p.terms = o.terms;
		p.avar = o.sum[c] / (2.0 * m * m * static_cast<double>(o.terms));
		set_noise_type(p, AllanNoiseType::WhiteFM);
		out.push_back(p);
	}
	return out;
}

} // namespace mpcal
