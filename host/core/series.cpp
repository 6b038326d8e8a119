// The time base of a session (period, jitter, holes) and the checks every session
// must pass, for every reader and for the streaming detector alike.
#include "core/series.hpp"

#include "core/errors.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace mpcal
{

double gap_threshold_s(double period_s)
{
	return std::max(5.0 * period_s, 0.1);
}

void TimeTracker::add_unsettled(double t)
{
	if (stamps_++ == 0) {
		first_ = prev_ = t;
		// The prefix's whole length at once: no copies as it grows, and the pages a
		// short session never reaches are never touched.
		prefix_t_.reserve(kPrefixSteps);
		return;
	}
	// its steps are the differences of its stamps, taken again when needed
	prev_ = t;
	prefix_t_.push_back(t);
	if (prefix_t_.size() >= kPrefixSteps)
		period();
}

double TimeTracker::prefix_step(size_t i) const
{
	return prefix_t_[i] - (i ? prefix_t_[i - 1] : first_);
}

void TimeTracker::gap(double t, double d)
{
	++gaps_;
	gap_time_ += d;
	if (gap_list_.size() < 100)
		gap_list_.push_back({t, d});
}

double TimeTracker::period()
{
	if (settled_ || prefix_t_.empty())
		return period_;
	std::vector<double> d(prefix_t_.size());
	for (size_t i = 0; i < d.size(); ++i)
		d[i] = prefix_step(i);
	const auto mid = d.begin() + static_cast<std::ptrdiff_t>((d.size() - 1) / 2);
	std::nth_element(d.begin(), mid, d.end());
	period_ = *mid;
	for (double &x : d)
		x = std::fabs(x - period_);
	std::nth_element(d.begin(), mid, d.end());
	jitter_ = 1.4826 * *mid;
	threshold_ = gap_threshold_s(period_);
	settled_ = true;
	for (size_t i = 0; i < prefix_t_.size(); ++i)
		step(prefix_t_[i], prefix_step(i));
	std::vector<double>().swap(prefix_t_);
	return period_;
}

void SeriesSink::add(const SessionSample &x)
{
	s_.t.push_back(x.t);
	s_.acc.push_back(x.acc);
	if (s_.gyro_present)
		s_.gyr.push_back(x.gyr);
	if (s_.temp_present)
		s_.temp.push_back(x.temp);
}

void finish_time(Series &s, TimeTracker &tt, double rate_option)
{
	const size_t n = s.size();
	if (n == 0)
		throw InputError(s.source + ": no samples (empty file or only comments/header)");
	if (n < 10)
		throw InputError(s.source + ": only " + std::to_string(n) +
		                 " samples; a calibration session has thousands");
	const double period = tt.period();
	s.rate_hz = period > 0 ? 1.0 / period : 0.0;
	if (s.time_from_rate)
		s.rate_hz = rate_option;
	else if (rate_option > 0.0 && std::fabs(rate_option - s.rate_hz) > 0.01 * rate_option) {
		std::ostringstream o;
		o << s.source << ": --rate " << rate_option
		  << " Hz disagrees with the time column (" << s.rate_hz
		  << " Hz median); drop one of them";
		throw InputError(o.str());
	}
	if (!(s.rate_hz > 0.5 && s.rate_hz < 1e5)) {
		std::ostringstream o;
		o << s.source << ": sample rate " << s.rate_hz
		  << " Hz is implausible; is the time column in seconds? (see --time-unit)";
		throw InputError(o.str());
	}
	s.jitter_s = tt.jitter();
	s.min_step_s = std::isfinite(tt.min_step()) ? tt.min_step() : period;
	s.max_step_s = tt.max_step();
	s.gaps += tt.gaps();
	s.gap_s = tt.gap_time();
	s.gap_list = tt.gap_list();
}

void finish_series(Series &s, double rate_option)
{
	const size_t n = s.acc.size();
	s.samples = n;
	s.gyro_present = !s.gyr.empty();
	s.temp_present = !s.temp.empty();
	if (s.t.empty() && n) {
		if (!(rate_option > 0.0))
			throw UsageError(s.source +
			                 ": no time column: give the sample rate with --rate HZ");
		s.time_from_rate = true;
		s.t.resize(n);
		for (size_t i = 0; i < n; ++i)
			s.t[i] = static_cast<double>(i) / rate_option;
	}
	TimeTracker tt;
	for (double t : s.t)
		tt.add(t);
	finish_time(s, tt, rate_option);
}

} // namespace mpcal
