#include "core/input.hpp"

#include "core/errors.hpp"
#include "core/noise_fit.hpp"
#include "core/quote.hpp"
#include "core/sample_pipe.hpp"
#include "core/user_file.hpp"

#include <cerrno>
#include <cstring>
#include <sys/stat.h>
#include <unistd.h>

namespace mpcal
{

InputFormat parse_format(const std::string &s)
{
	if (s == "auto")
		return InputFormat::Auto;
	if (s == "text" || s == "csv")
		return InputFormat::Text;
	if (s == "candump")
		return InputFormat::Candump;
	if (s == "recording" || s == "adisrec")
		return InputFormat::Recording;
	throw UsageError("unknown --format '" + quote(s) + "' (auto, text, candump, recording)");
}

InputFormat sniff_format(const std::string &path)
{
	// Sniffing reads the start of the input: from a pipe that would be gone for the
	// reader, which opens it again and would silently miss the first 8 KiB.
	struct stat st {
	};
	if (::stat(path.c_str(), &st) == 0 && S_ISFIFO(st.st_mode))
		throw UsageError(path + ": a FIFO or pipe, so its format cannot be sniffed without "
		                        "consuming it: give --format text, candump or recording");
	const UniqueFd fd = open_user_input(path, false); // refuses directories and devices
	char b[256] = {0};
	ssize_t got;
	do
		got = ::read(fd.get(), b, sizeof b);
	while (got < 0 && errno == EINTR);
	if (got < 0)
		throw Error(kExitNoInput, path + ": " + std::strerror(errno));
	const size_t n = static_cast<size_t>(got);
	if (n >= 8 && std::memcmp(b, "MPCALREC", 8) == 0)
		return InputFormat::Recording;
	// candump -l: "(0000000000.000000) can0 123#..."; skip leading blank lines.
	size_t i = 0;
	while (i < n && (b[i] == '\n' || b[i] == '\r' || b[i] == ' '))
		++i;
	if (i < n && b[i] == '(') {
		size_t j = i + 1;
		while (j < n && ((b[j] >= '0' && b[j] <= '9') || b[j] == '.'))
			++j;
		if (j < n && b[j] == ')')
			return InputFormat::Candump;
	}
	return InputFormat::Text;
}

Series read_input(const std::string &path, const InputOptions &o)
{
	InputFormat f = o.format == InputFormat::Auto ? sniff_format(path) : o.format;
	switch (f) {
	case InputFormat::Recording:
	case InputFormat::Candump:
		return f == InputFormat::Recording ? read_recording(path, o)
		                                   : read_candump(path, o);
	case InputFormat::Text:
	case InputFormat::Auto:
		break;
	}
	return read_text(path, o.text, resolve_units(o.units));
}

InitialRest initial_rest(const std::vector<Interval> &intervals, const Series &head)
{
	for (const Interval &iv : intervals) {
		if (iv.kind != IntervalKind::Static)
			continue;
		const size_t end = std::min(iv.i1, head.size());
		if (head.size() == 0 || iv.t0 - head.t[0] > DetectedInput::kRestLatestStartS ||
		    iv.t1 - iv.t0 < 10.0 || end < iv.i0 + 1000)
			return {
			    0, 0,
			    "the session does not start with a still interval of at least 10 s"};
		return {iv.i0, end, ""};
	}
	return {0, 0, "the session has no still interval"};
}

namespace
{

// Passes every sample to the detector and keeps the first ones, of the columns the
// session has (known by its first sample, as the detector knows them), until the
// initial rest is over: once the detector has started, is in no still run and is past
// the latest start of an initial rest by more than it takes to open a run, every run
// that could be the initial rest has closed, and the head holds all of it. Asked to
// (InputOptions::measure_rest_noise), it then measures the noise of the initial rest
// closed by then in the waits for the reading thread, a step at a time.
class HeadKeeper : public SampleSink
{
      public:
	HeadKeeper(StreamDetector &next, const Series &meta, Series &head, const DetectOptions &d,
	           bool measure_rest_noise)
	    : next_(next), meta_(meta), head_(head), measure_rest_noise_(measure_rest_noise),
	      // a run opens within a window (and a trimmed edge) of its start; one more
	      // second of margin
	      open_by_s_(DetectedInput::kRestLatestStartS + 2.0 * (d.window_s + d.edge_s) + 1.0)
	{
	}
	void add(const SessionSample &x) override
	{
		if (keeping()) {
			if (head_.t.empty()) {
				gyro_ = meta_.has_gyro();
				temp_ = meta_.has_temp();
				// Reserved, not grown: growing copies the columns and touches twice
				// their pages; the pages of a head the session does not fill are
				// never touched.
				head_.t.reserve(DetectedInput::kHeadSamples);
				head_.acc.reserve(DetectedInput::kHeadSamples);
				if (gyro_)
					head_.gyr.reserve(DetectedInput::kHeadSamples);
				if (temp_)
					head_.temp.reserve(DetectedInput::kHeadSamples);
			}
			head_.t.push_back(x.t);
			head_.acc.push_back(x.acc);
			if (gyro_)
				head_.gyr.push_back(x.gyr);
			if (temp_)
				head_.temp.push_back(x.temp);
			if (head_.t.size() % 64 == 0 && x.t - head_.t.front() > open_by_s_) {
				const StreamDetector::Live l = next_.live();
				rest_over_ = l.started && !l.still;
			}
		}
		next_.add(x);
	}
	void add_batch(const SessionSample *x, size_t n) override
	{
		size_t i = 0;
		for (; i < n && keeping(); ++i)
			add(x[i]);
		next_.add_batch(x + i, n - i);
	}
	// Once the head is complete, the initial rest the detector has closed by then is
	// measured, a step at a time.
	bool idle_work() override
	{
		if (!rest_noise_) {
			if (!measure_rest_noise_ || keeping() || rest_looked_)
				return false;
			rest_looked_ = true;
			const InitialRest r = initial_rest(next_.closed_intervals(), head_);
			if (!r.absent.empty())
				return false;
			rest_noise_ = std::make_shared<StagedNoiseMeasurement>(r.i0, r.i1);
		}
		return rest_noise_->step(meta_, head_);
	}
	std::shared_ptr<StagedNoiseMeasurement> rest_noise() const
	{
		return rest_noise_;
	}

      private:
	bool keeping() const
	{
		return !rest_over_ && head_.t.size() < DetectedInput::kHeadSamples;
	}

	StreamDetector &next_;
	const Series &meta_;
	Series &head_;
	const bool measure_rest_noise_;
	const double open_by_s_;
	bool gyro_ = false, temp_ = false, rest_over_ = false, rest_looked_ = false;
	std::shared_ptr<StagedNoiseMeasurement> rest_noise_;
};

// The head as a Series of its own: the session's metadata, its first samples, the
// columns the session has.
void finish_head(DetectedInput &r)
{
	Series h = r.series;
	h.t = std::move(r.head.t);
	h.acc = std::move(r.head.acc);
	if (r.series.has_gyro())
		h.gyr = std::move(r.head.gyr);
	if (r.series.has_temp())
		h.temp = std::move(r.head.temp);
	h.samples = h.t.size();
	r.head = std::move(h);
}

// One session through the detector, read on a second thread when that pays
// (core/sample_pipe.hpp).
DetectedInput detect_stream(const SessionReader &read, const std::vector<std::string> &paths,
                            double rate_hz, const InputOptions &o, const DetectOptions &d)
{
	DetectedInput r;
	StreamDetector det(r.series, d);
	HeadKeeper keep(det, r.series, r.head, d, o.measure_rest_noise);
	using RT = InputOptions::ReaderThread;
	const bool piped = o.reader_thread == RT::Auto     ? pipe_pays(paths)
	                   : o.reader_thread == RT::Always ? regular_files_of(paths, 0)
	                                                   : false;
	if (piped)
		stream_piped(read, r.series, keep);
	else
		read(r.series, keep);
	finish_time(r.series, det.time_base(), rate_hz);
	r.detection = det.finish();
	finish_head(r);
	r.rest_noise = keep.rest_noise();
	return r;
}

} // namespace

DetectedInput detect_input(const std::string &path, const InputOptions &o, const DetectOptions &d)
{
	const InputFormat f = o.format == InputFormat::Auto ? sniff_format(path) : o.format;
	const SessionReader read = [&](Series &meta, SampleSink &sink) {
		switch (f) {
		case InputFormat::Recording:
			stream_recording(path, o, meta, sink);
			return;
		case InputFormat::Candump:
			stream_candump(path, o, meta, sink);
			return;
		case InputFormat::Text:
		case InputFormat::Auto:
			stream_text(path, o.text, resolve_units(o.units), meta, sink);
			return;
		}
	};
	const bool text = f == InputFormat::Text || f == InputFormat::Auto;
	return detect_stream(read, {path}, text ? o.text.rate_hz : 0.0, o, d);
}

DetectedInput detect_input_pair(const std::string &accel_path, const std::string &gyro_path,
                                const InputOptions &o, const DetectOptions &d)
{
	const SessionReader read = [&](Series &meta, SampleSink &sink) {
		stream_text_pair(accel_path, gyro_path, o.text, resolve_units(o.units), meta, sink);
	};
	return detect_stream(read, {accel_path, gyro_path}, o.text.rate_hz, o, d);
}

} // namespace mpcal
