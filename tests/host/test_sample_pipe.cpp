// The reader on a thread of its own (core/sample_pipe.hpp): every sample in order, the
// reader's metadata, the errors of either side as one thread would give them, and
// detect_input's results the same bit for bit read either way, in every format.
#include "core/detect.hpp"
#include "core/errors.hpp"
#include "core/input.hpp"
#include "core/noise_fit.hpp"
#include "core/parallel.hpp"
#include "core/report.hpp"
#include "core/sample_pipe.hpp"

#include "long_session.hpp"
#include "temp_path.hpp"

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <gtest/gtest.h>
#include <sched.h>
#include <sstream>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

using namespace mpcal;

namespace
{

SessionSample sample_at(size_t i)
{
	SessionSample x;
	x.t = static_cast<double>(i) * 0.005;
	x.acc = Eigen::Vector3d(static_cast<double>(i), 1.0, 2.0);
	return x;
}

// Records what it is given and what it saw of the metadata at the first sample.
class Recorder : public SampleSink
{
      public:
	explicit Recorder(const Series &meta, size_t fail_at = SIZE_MAX)
	    : meta_(meta), fail_at_(fail_at)
	{
	}
	void add(const SessionSample &x) override
	{
		if (t.empty()) {
			first_source = meta_.source;
			first_gyro = meta_.has_gyro();
		}
		if (t.size() == fail_at_)
			throw UsageError("the sink refuses sample " + std::to_string(fail_at_));
		t.push_back(x.t);
		a0.push_back(x.acc[0]);
	}
	std::vector<double> t, a0;
	std::string first_source;
	bool first_gyro = false;

      private:
	const Series &meta_;
	size_t fail_at_;
};

} // namespace

TEST(SamplePipe, GivesEverySampleInOrderWithTheReadersMetadata)
{
	const size_t n = 10 * 1024 + 37; // whole batches and a part
	const SessionReader read = [&](Series &meta, SampleSink &sink) {
		meta.source = "reader";
		meta.gyro_present = true;
		for (size_t i = 0; i < n; ++i) {
			meta.samples = i; // the reader goes on writing its metadata
			sink.add(sample_at(i));
		}
		meta.samples = n;
		meta.skipped_lines = 3;
	};
	Series meta;
	Recorder rec(meta);
	stream_piped(read, meta, rec);
	ASSERT_EQ(rec.t.size(), n);
	for (size_t i = 0; i < n; ++i) {
		ASSERT_EQ(rec.t[i], sample_at(i).t);
		ASSERT_EQ(rec.a0[i], static_cast<double>(i));
	}
	EXPECT_EQ(rec.first_source, "reader");
	EXPECT_TRUE(rec.first_gyro);
	EXPECT_EQ(meta.samples, n);
	EXPECT_EQ(meta.skipped_lines, 3u);
}

TEST(SamplePipe, AReadersErrorComesAfterTheSamplesBeforeIt)
{
	for (const size_t before : {size_t{0}, size_t{1}, size_t{1024}, size_t{5000}}) {
		const SessionReader read = [&](Series &meta, SampleSink &sink) {
			meta.source = "reader";
			for (size_t i = 0; i < before; ++i)
				sink.add(sample_at(i));
			throw InputError("reader: line " + std::to_string(before + 1) + " is bad");
		};
		Series meta;
		Recorder rec(meta);
		try {
			stream_piped(read, meta, rec);
			ADD_FAILURE() << "no error";
		} catch (const InputError &e) {
			EXPECT_EQ(std::string(e.what()),
			          "reader: line " + std::to_string(before + 1) + " is bad");
		}
		EXPECT_EQ(rec.t.size(), before);
	}
}

TEST(SamplePipe, ASinksErrorStopsTheReader)
{
	std::atomic<size_t> given{0};
	const size_t endless = 100000000;
	const SessionReader read = [&](Series &, SampleSink &sink) {
		for (size_t i = 0; i < endless; ++i) {
			sink.add(sample_at(i));
			given = i + 1;
		}
	};
	Series meta;
	Recorder rec(meta, 3000);
	try {
		stream_piped(read, meta, rec);
		ADD_FAILURE() << "no error";
	} catch (const UsageError &e) {
		EXPECT_STREQ(e.what(), "the sink refuses sample 3000");
	}
	EXPECT_EQ(rec.t.size(), 3000u);
	// stopped at its next batch: not the 100 million
	EXPECT_LT(given.load(), 3000u + 8 * 1024u);
}

// A sink with work of its own does it while the reader is behind, on its own thread,
// between the batches, and every sample still comes in order.
TEST(SamplePipe, TheSinksIdleWorkFillsTheReadersDelaysOnTheSinksThread)
{
	const size_t n = 4 * 1024;
	std::thread::id reader_thread;
	const SessionReader read = [&](Series &meta, SampleSink &sink) {
		reader_thread = std::this_thread::get_id();
		meta.source = "slow reader";
		for (size_t i = 0; i < n; ++i) {
			if (i % 1024 == 0)
				usleep(3000);
			sink.add(sample_at(i));
		}
	};
	class Busy : public Recorder
	{
	      public:
		using Recorder::Recorder;
		bool idle_work() override
		{
			if (std::this_thread::get_id() != sink_thread)
				++elsewhere;
			if (t.size() != last_seen) { // samples came since the last piece
				last_seen = t.size();
				++between_batches;
			}
			return ++pieces < 40; // then no more work
		}
		std::thread::id sink_thread = std::this_thread::get_id();
		size_t pieces = 0, elsewhere = 0, between_batches = 0, last_seen = SIZE_MAX;
	};
	Series meta;
	Busy rec(meta);
	stream_piped(read, meta, rec);
	ASSERT_EQ(rec.t.size(), n);
	for (size_t i = 0; i < n; ++i)
		ASSERT_EQ(rec.t[i], sample_at(i).t);
	if (reader_thread == std::this_thread::get_id())
		GTEST_SKIP() << "no second thread to be had: the reader ran on this one";
	EXPECT_GE(rec.pieces, 40u);         // the work went on until it had none left
	EXPECT_EQ(rec.elsewhere, 0u);       // always on the sink's thread
	EXPECT_GE(rec.between_batches, 2u); // in the waits before several batches
}

TEST(SamplePipe, PaysOnlyForLargeRegularFiles)
{
	const std::string path = per_process_temp_path("mpcal_pipe_size.csv");
	FILE *f = std::fopen(path.c_str(), "wb");
	ASSERT_TRUE(f != nullptr);
	const std::string line(1023, 'x');
	for (int i = 0; i < 200; ++i)
		std::fprintf(f, "%s\n", line.c_str());
	std::fclose(f);
	EXPECT_TRUE(regular_files_of({path}, 200 << 10));
	EXPECT_FALSE(regular_files_of({path}, 201 << 10));
	EXPECT_TRUE(regular_files_of({path, path}, 400 << 10));
	EXPECT_FALSE(regular_files_of({path, "/dev/null"}, 0)); // not a regular file
	EXPECT_FALSE(regular_files_of({per_process_temp_path("mpcal_pipe_missing.csv")}, 0));
	EXPECT_FALSE(pipe_pays({path})); // below kPipeMinBytes
	std::remove(path.c_str());
}

TEST(RunTasks, IdleCpusAreAmongTheUsableOnes)
{
	EXPECT_GE(usable_cpus(), 1u);
	for (int i = 0; i < 100; ++i) {
		const unsigned idle = idle_cpus();
		ASSERT_GE(idle, 1u);
		ASSERT_LE(idle, usable_cpus());
	}
}

TEST(BesideThread, RunsTheWorkOnceWithItsCreatorsWholeAffinity)
{
	cpu_set_t creator;
	CPU_ZERO(&creator);
	ASSERT_EQ(sched_getaffinity(0, sizeof creator, &creator), 0);
	std::atomic<int> runs{0};
	cpu_set_t seen;
	CPU_ZERO(&seen);
	{
		BesideThread t(
		    [&] {
			    // the other CPUs only while it started; the whole mask back before the
			    // work
			    sched_getaffinity(0, sizeof seen, &seen);
			    ++runs;
		    },
		    "mpcal-test");
		ASSERT_TRUE(t.running());
	} // the destructor joins
	EXPECT_EQ(runs.load(), 1);
	EXPECT_TRUE(CPU_EQUAL(&seen, &creator));

	BesideThread joined([&] { ++runs; }, "mpcal-test");
	joined.join();
	EXPECT_FALSE(joined.running());
	EXPECT_EQ(runs.load(), 2);
	joined.join(); // a second join is no error
}

TEST(RunTasks, EachTaskOnceAndTheFirstErrorInTheOrder)
{
	std::vector<std::atomic<int>> runs(1000);
	run_tasks(runs.size(), [&](size_t i) { ++runs[i]; });
	for (const auto &r : runs)
		ASSERT_EQ(r.load(), 1);
	try {
		run_tasks(100, [&](size_t i) {
			if (i == 37 || i == 80)
				throw InputError("task " + std::to_string(i));
		});
		ADD_FAILURE() << "no error";
	} catch (const InputError &e) {
		EXPECT_STREQ(e.what(), "task 37");
	}
}

namespace
{

std::string write_long(const std::string &fmt, double hours)
{
	const std::string path =
	    per_process_temp_path("mpcal_pipe." + std::string(fmt == "text" ? "csv" : fmt));
	FILE *f = std::fopen(path.c_str(), "wb");
	EXPECT_TRUE(f != nullptr);
	long_session::write(fmt, f, hours);
	std::fclose(f);
	return path;
}

template <class T> bool same_bits(const std::vector<T> &a, const std::vector<T> &b)
{
	return a.size() == b.size() &&
	       (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool same_bits(const Eigen::MatrixXd &a, const Eigen::MatrixXd &b)
{
	return a.rows() == b.rows() && a.cols() == b.cols() &&
	       std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

std::string described(const DetectedInput &r)
{
	std::ostringstream o;
	print_detection(o, r.series, r.detection, 1.0);
	print_damage(o, r.series);
	o << r.series.samples << " samples, " << r.series.skipped_lines << " skipped, "
	  << r.series.gaps << " gaps, " << r.detection.motions.size() << " motions";
	return o.str();
}

void expect_same(const DetectedInput &a, const DetectedInput &b)
{
	EXPECT_EQ(described(a), described(b));
	ASSERT_EQ(a.detection.intervals.size(), b.detection.intervals.size());
	for (size_t k = 0; k < a.detection.intervals.size(); ++k) {
		const Interval &x = a.detection.intervals[k], &y = b.detection.intervals[k];
		EXPECT_EQ(x.i0, y.i0);
		EXPECT_EQ(x.i1, y.i1);
		EXPECT_TRUE(same_bits(x.acc_mean, y.acc_mean));
		EXPECT_TRUE(same_bits(x.acc_cov, y.acc_cov));
		EXPECT_TRUE(same_bits(x.gyr_mean, y.gyr_mean));
		EXPECT_TRUE(same_bits(x.gyr_cov, y.gyr_cov));
	}
	ASSERT_EQ(a.detection.motions.size(), b.detection.motions.size());
	for (size_t k = 0; k < a.detection.motions.size(); ++k) {
		EXPECT_EQ(a.detection.motions[k].n, b.detection.motions[k].n);
		EXPECT_EQ(a.detection.motions[k].samples.size(),
		          b.detection.motions[k].samples.size());
	}
	EXPECT_TRUE(same_bits(a.head.t, b.head.t));
	EXPECT_TRUE(same_bits(a.head.acc, b.head.acc));
	EXPECT_TRUE(same_bits(a.head.gyr, b.head.gyr));
	EXPECT_EQ(a.series.source, b.series.source);
	EXPECT_EQ(a.series.sensor, b.series.sensor);
	EXPECT_EQ(a.series.rate_hz, b.series.rate_hz);
}

InputOptions serial_options()
{
	InputOptions o;
	o.reader_thread = InputOptions::ReaderThread::Never;
	return o;
}

InputOptions piped_options()
{
	InputOptions o;
	o.reader_thread = InputOptions::ReaderThread::Always;
	return o;
}

} // namespace

TEST(DetectInput, ReadOnASecondThreadOrNotTheSameInEveryFormat)
{
	DetectOptions d;
	d.keep_motions = true;
	for (const char *fmt : {"text", "candump", "recording"}) {
		SCOPED_TRACE(fmt);
		const std::string path = write_long(fmt, 0.1); // 6 min, 72 000 samples
		const DetectedInput a = detect_input(path, serial_options(), d),
		                    b = detect_input(path, piped_options(), d);
		EXPECT_EQ(a.series.samples, 72000u);
		EXPECT_GE(a.detection.kept_static(), 10u);
		expect_same(a, b);
		std::remove(path.c_str());
	}
}

// The initial rest's noise measured while the session is read (mpcal fit): on the rest
// the final detection gives, the same measurement bit for bit as measure_noise on the
// head; only when asked for and when the reader had the detector waiting.
TEST(DetectInput, TheInitialRestMeasuredWhileReadingIsTheHeadsMeasurement)
{
	const std::string path = write_long("text", 0.1);
	DetectOptions d;
	InputOptions asked = piped_options();
	asked.measure_rest_noise = true;
	EXPECT_FALSE(detect_input(path, piped_options(), d).rest_noise); // not asked
	InputOptions serial = serial_options();
	serial.measure_rest_noise = true;
	EXPECT_FALSE(detect_input(path, serial, d).rest_noise); // no waits on one thread
	size_t begun = 0;
	for (int run = 0; run < 5; ++run) {
		const DetectedInput r = detect_input(path, asked, d);
		if (!r.rest_noise)
			continue; // the reader kept ahead of the detector the whole time
		++begun;
		const InitialRest rest = initial_rest(r.detection.intervals, r.head);
		ASSERT_EQ(rest.absent, "");
		EXPECT_EQ(r.rest_noise->begin(), rest.i0);
		EXPECT_EQ(r.rest_noise->end(), rest.i1);
		EXPECT_EQ(noise_json(r.rest_noise->result(r.head, r.head)).dump(),
		          noise_json(measure_noise(r.head, rest.i0, rest.i1)).dump());
	}
	RecordProperty("runs_with_the_rest_begun_while_reading", static_cast<int>(begun));
	std::remove(path.c_str());
}

TEST(DetectInput, ImuTksTwoFilesReadOnASecondThreadOrNotTheSame)
{
	const std::string text = write_long("text", 0.05);
	const std::string acc = per_process_temp_path("mpcal_pipe_acc.txt"),
	                  gyr = per_process_temp_path("mpcal_pipe_gyr.txt");
	{
		FILE *in = std::fopen(text.c_str(), "rb");
		FILE *fa = std::fopen(acc.c_str(), "wb"), *fg = std::fopen(gyr.c_str(), "wb");
		ASSERT_TRUE(in && fa && fg);
		char line[256];
		ASSERT_TRUE(std::fgets(line, sizeof line, in)); // the header
		double v[7];
		while (std::fgets(line, sizeof line, in) &&
		       std::sscanf(line, "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &v[0], &v[1], &v[2], &v[3],
		                   &v[4], &v[5], &v[6]) == 7) {
			std::fprintf(fa, "%.3f %.5f %.5f %.5f\n", v[0], v[1], v[2], v[3]);
			std::fprintf(fg, "%.3f %.4f %.4f %.4f\n", v[0], v[4], v[5], v[6]);
		}
		std::fclose(in);
		std::fclose(fa);
		std::fclose(fg);
	}
	DetectOptions d;
	d.keep_motions = true;
	const DetectedInput a = detect_input_pair(acc, gyr, serial_options(), d),
	                    b = detect_input_pair(acc, gyr, piped_options(), d);
	EXPECT_EQ(a.series.samples, 36000u);
	EXPECT_TRUE(a.series.has_gyro());
	expect_same(a, b);
	for (const auto &p : {text, acc, gyr})
		std::remove(p.c_str());
}

// The first error either way: the reader's (a bad line late in the file) after the
// detector has seen the lines before it, the detector's (a window longer than the
// detector's prefix holds) before the reader reaches its end.
TEST(DetectInput, ErrorsReadOnASecondThreadOrNotTheSame)
{
	const std::string path = write_long("text", 0.05);
	{
		FILE *f = std::fopen(path.c_str(), "ab");
		ASSERT_TRUE(f != nullptr);
		std::fputs("180.000,0.1,0.2,oops,0.1,0.2,0.3\n", f);
		std::fclose(f);
	}
	const auto error_of = [&](const InputOptions &o, const DetectOptions &d) {
		try {
			detect_input(path, o, d);
		} catch (const Error &e) {
			return std::string(e.what());
		}
		return std::string("no error");
	};
	DetectOptions d;
	const std::string reader = error_of(serial_options(), d);
	EXPECT_NE(reader.find(":36002: field 4 is not a number: 'oops'"), std::string::npos)
	    << reader;
	EXPECT_EQ(error_of(piped_options(), d), reader);
	d.noise = NoiseReference::Rest;
	d.rest_s = 30.0; // longer than the detector's prefix
	const std::string detector = error_of(serial_options(), d);
	EXPECT_NE(detector.find(": the initial rest of 30 s does not fit in the session"),
	          std::string::npos)
	    << detector;
	EXPECT_EQ(detector.rfind(path, 0), 0u) << detector; // named after the file
	EXPECT_EQ(error_of(piped_options(), d), detector);
	std::remove(path.c_str());
}
