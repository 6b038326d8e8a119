// A session of IMU samples in physical input units, whatever file it came from.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

namespace mpcal
{

// Units in which a triad's numbers are expressed once the nominal count conversion
// (if any) has been done. The calibration is fitted and stored in these units.
enum class AccelUnit { G, MPS2 };
enum class GyroUnit { DPS, RADPS };

const char *unit_name(AccelUnit u);
const char *unit_name(GyroUnit u);

// Nominal conversion of raw counts: physical = (counts - offset) * lsb.
struct CountConversion {
	bool active = false;
	double lsb = 0.0;
	double offset = 0.0;
};

// A stretch of a log the reader skipped as damaged (a torn or cut candump line, a
// recording's records whose checksum fails): where it is and why.
struct DamagedPart {
	uint64_t line = 0;   // candump: 1-based line number; 0 for a recording
	uint64_t offset = 0; // byte offset of its first byte in the file
	uint64_t bytes = 0;  // bytes skipped
	std::string reason;  // quoted, safe to print
};

// Samples the sequence numbers show lost: a gap (count samples never seen before
// first_seq + count), or one sample left incomplete (a frame or record lost) and
// dropped.
struct LostSamples {
	uint32_t first_seq = 0;
	uint32_t count = 0;
	bool incomplete = false;
};

// One sample as a reader gives it, in the series' units; gyr and temp are unused
// (NaN) when the input has no such column.
struct SessionSample {
	double t = 0; // seconds
	Eigen::Vector3d acc = Eigen::Vector3d::Zero();
	Eigen::Vector3d gyr = Eigen::Vector3d::Constant(NAN);
	double temp = NAN;
};

// Where a reader streams its samples: into a Series (SeriesSink) or straight into the
// static-pose detector (StreamDetector), which keeps none of them.
class SampleSink
{
      public:
	virtual ~SampleSink() = default;
	virtual void add(const SessionSample &x) = 0;
	// n samples in order, as add would take them one by one (a sink that can takes
	// them without a call per sample).
	virtual void add_batch(const SessionSample *x, size_t n)
	{
		for (size_t i = 0; i < n; ++i)
			add(x[i]);
	}
	// Called, on the sink's thread, when the samples come from another thread and none
	// is ready: a bounded piece of the sink's own work (a fraction of a millisecond), so
	// that the wait is not lost; false when it has none now.
	virtual bool idle_work()
	{
		return false;
	}
};

// A hole in the time stamps (see gap_threshold_s): the step ending at t.
struct TimeGap {
	double t = 0;    // seconds, the first sample after the hole
	double step = 0; // seconds
};

// A time step longer than this is a hole in the data, not jitter: five median periods
// or 0.1 s, whichever is longer. Steps of 0.5 to 1.5 periods (a logger's scheduling
// jitter) and one or two lost samples are not holes; a tenth of a second is too short
// to move the sensor to another pose and back, so shorter holes cannot hide motion
// that the detector would miss.
double gap_threshold_s(double period_s);

// The time base of a stream of stamps: the period from the median of the first
// kPrefixSteps time steps (robust to jitter and holes), their spread, and the holes
// (gap_threshold_s) over the whole stream. Memory is bounded by the prefix.
class TimeTracker
{
      public:
	static constexpr size_t kPrefixSteps = size_t(1) << 17;
	// Inline: once per sample of every session.
	void add(double t)
	{
		if (settled_) {
			++stamps_;
			const double d = t - prev_;
			prev_ = t;
			step(t, d);
			return;
		}
		add_unsettled(t);
	}
	// The period, settled on the steps seen so far (fixed from then on). 0 when fewer
	// than two stamps were seen.
	double period();
	size_t stamps() const
	{
		return stamps_;
	}
	double first() const
	{
		return first_;
	}
	double last() const
	{
		return prev_;
	}
	double jitter() const
	{
		return jitter_;
	}
	double min_step() const
	{
		return min_step_;
	}
	double max_step() const
	{
		return max_step_;
	}
	size_t gaps() const
	{
		return gaps_;
	}
	double gap_time() const
	{
		return gap_time_;
	}
	const std::vector<TimeGap> &gap_list() const
	{
		return gap_list_;
	}

      private:
	void add_unsettled(double t);
	// The step d to the stamp t, a hole or not.
	void step(double t, double d)
	{
		if (d > threshold_) {
			gap(t, d);
			return;
		}
		min_step_ = std::min(min_step_, d);
		max_step_ = std::max(max_step_, d);
	}
	void gap(double t, double d);
	double prefix_step(size_t i) const; // the step to the prefix's stamp i
	std::vector<double> prefix_t_;
	bool settled_ = false;
	double period_ = 0, jitter_ = 0, threshold_ = 0;
	double first_ = 0, prev_ = 0, min_step_ = INFINITY, max_step_ = 0, gap_time_ = 0;
	size_t stamps_ = 0, gaps_ = 0;
	std::vector<TimeGap> gap_list_;
};

struct Series {
	std::vector<double> t;            // seconds, monotonic
	std::vector<Eigen::Vector3d> acc; // in accel_unit
	std::vector<Eigen::Vector3d> gyr; // in gyro_unit, empty if absent
	std::vector<double> temp;         // deg C, empty if absent
	AccelUnit accel_unit = AccelUnit::G;
	GyroUnit gyro_unit = GyroUnit::DPS;
	CountConversion accel_counts, gyro_counts;
	double rate_hz = 0.0; // nominal sample rate: 1 / the median time step
	std::string source;   // file name, for messages
	std::string format;   // "text", "candump", "recording"
	// The time base (TimeTracker): the robust spread of the steps (1.4826 times their
	// median absolute deviation from the period), the shortest and longest step that
	// is not a gap, and the holes: their count (with those a logger marked itself),
	// total length, and the first kMaxDamagedParts of them.
	double jitter_s = 0, min_step_s = 0, max_step_s = 0, gap_s = 0;
	size_t gaps = 0;
	std::vector<TimeGap> gap_list;
	bool time_from_rate = false; // no time column: times i / --rate
	// A sensor the input names: "ADIS16350" for adisd's streams and recordings
	// (whose nominal scales are that part's), empty for text.
	std::string sensor;
	size_t skipped_lines = 0;
	// Damage skipped by a recording or candump reader (not with --strict), the first
	// kMaxDamagedParts of it; damaged_parts counts them all.
	std::vector<DamagedPart> damaged;
	size_t damaged_parts = 0;
	uint64_t damaged_bytes = 0;
	// Samples the file shows were lost: the sequence numbers missing in gaps, and the
	// samples left incomplete (a frame or record lost) and dropped.
	size_t lost_samples = 0;
	std::vector<LostSamples> lost; // the first kMaxDamagedParts runs of them
	static constexpr size_t kMaxDamagedParts = 100;
	bool accel_calibrated = false; // values already calibrated by adisd (keep_calibrated)

	// A series the detector streamed keeps no samples, only these.
	size_t samples = 0;
	bool gyro_present = false, temp_present = false;

	size_t size() const
	{
		return std::max(samples, acc.size());
	}
	bool has_gyro() const
	{
		return gyro_present || !gyr.empty();
	}
	bool has_temp() const
	{
		return temp_present || !temp.empty();
	}
	bool stored() const // the samples are in t, acc, gyr, temp
	{
		return !acc.empty();
	}
};

// Stores every sample in a Series (what mpcal apply, check and kf need).
class SeriesSink : public SampleSink
{
      public:
	explicit SeriesSink(Series &s) : s_(s)
	{
	}
	void add(const SessionSample &x) override;

      private:
	Series &s_;
};

// The time base and the checks every session must pass, for a series whose samples
// were counted by a stream (samples, time_from_rate set): n at least 10, the rate
// plausible and, when the time column is real, agreeing with rate_option (> 0: the
// --rate). Throws InputError.
void finish_time(Series &s, TimeTracker &tt, double rate_option);

// Finishes a series that a reader filled: the rate from the time column's median step
// (checked against rate_option, the --rate, when that is > 0) or, without a time column,
// rate_option and times i / rate; the gap count; at least 10 samples and a plausible
// rate. Throws InputError, or UsageError when the rate is missing.
void finish_series(Series &s, double rate_option);

// Multiplier from 1 unit to SI (g -> m/s2, deg/s -> rad/s).
double to_si(AccelUnit u);
double to_si(GyroUnit u);

} // namespace mpcal
