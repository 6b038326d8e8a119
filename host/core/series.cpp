// Finishing a series, for every reader: the sample rate from the time column's median
// step, the gap count, and the checks every session must pass.
#include "core/series.hpp"

#include "core/errors.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mpcal
{

namespace
{

// The median time step: element (n - 1) / 2 of the n - 1 steps in sorted order, and
// the number of steps longer than 1.5 times it. A sampled session has a handful of
// distinct steps, so the median of 1001 evenly spaced ones is almost always it:
// verified by counting, in one pass with no copy of the steps that counts the long
// steps too; only otherwise the full selection over a copy, and a second pass.
double median_step(const std::vector<double> &t, size_t &gaps)
{
	const size_t m = t.size() - 1, k = m / 2;
	auto step = [&](size_t i) { return t[i + 1] - t[i]; };
	if (m > 4096) {
		std::vector<double> probe(1001);
		for (size_t j = 0; j < probe.size(); ++j)
			probe[j] = step(j * (m - 1) / (probe.size() - 1));
		std::nth_element(probe.begin(), probe.begin() + 500, probe.end());
		const double c = probe[500], long_step = 1.5 * c;
		size_t below = 0, at = 0, longer = 0;
		for (size_t i = 0; i < m; ++i) {
			const double d = step(i);
			below += d < c;
			at += d == c;
			longer += d > long_step;
		}
		if (below <= k && k < below + at) {
			gaps = longer;
			return c;
		}
	}
	std::vector<double> dt(m);
	for (size_t i = 0; i < m; ++i)
		dt[i] = step(i);
	auto mid = dt.begin() + static_cast<std::ptrdiff_t>(k);
	std::nth_element(dt.begin(), mid, dt.end());
	const double med = *mid;
	gaps = 0;
	for (size_t i = 0; i < m; ++i)
		gaps += step(i) > 1.5 * med;
	return med;
}

} // namespace

void finish_series(Series &s, double rate_option)
{
	const size_t n = s.acc.size();
	if (n == 0)
		throw InputError(s.source + ": no samples (empty file or only comments/header)");
	if (n < 10)
		throw InputError(s.source + ": only " + std::to_string(n) +
		                 " samples; a calibration session has thousands");
	if (!s.t.empty()) {
		const double med = median_step(s.t, s.gaps);
		s.rate_hz = 1.0 / med;
		if (rate_option > 0.0 && std::fabs(rate_option - s.rate_hz) > 0.01 * rate_option) {
			std::ostringstream o;
			o << s.source << ": --rate " << rate_option
			  << " Hz disagrees with the time column (" << s.rate_hz
			  << " Hz median); drop one of them";
			throw InputError(o.str());
		}
	} else {
		if (!(rate_option > 0.0))
			throw UsageError(s.source +
			                 ": no time column: give the sample rate with --rate HZ");
		s.rate_hz = rate_option;
		s.t.resize(n);
		for (size_t i = 0; i < n; ++i)
			s.t[i] = static_cast<double>(i) / rate_option;
	}
	if (!(s.rate_hz > 0.5 && s.rate_hz < 1e5)) {
		std::ostringstream o;
		o << s.source << ": sample rate " << s.rate_hz
		  << " Hz is implausible; is the time column in seconds? (see --time-unit)";
		throw InputError(o.str());
	}
}

} // namespace mpcal
