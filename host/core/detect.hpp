// Static-pose and rotation-plate segment detection, in seconds and anchored to an
// absolute noise level.
#pragma once

#include "core/series.hpp"

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

namespace mpcal
{

// The noise anchor of the thresholds. Auto: the noise densities given, else the
// data sheet's when the input is known to be an ADIS16350 (Series::sensor), else
// measured on the initial rest when it is still, else on the quietest fifth of the
// first 20 s. Datasheet and Rest force those.
enum class NoiseReference { Auto, Datasheet, Rest };

struct DetectOptions {
	NoiseReference noise = NoiseReference::Auto;
	double window_s = 0.5;     // moving-variance window
	double factor = 3.0;       // static if window std <= factor * reference std, per axis
	double min_dwell_s = 1.0;  // shortest interval kept, after trimming
	double edge_s = 0.25;      // trimmed from each end of a still run (settling)
	double rest_s = 10.0;      // initial rest measured by Auto and Rest
	double drift_sigma = 6.0;  // reject when the first and last thirds differ by more
	double rotation_dps = 5.0; // |mean gyro - bias| above this: a rotation segment
	// Noise densities in the series' units per sqrt(Hz) (--accel-noise-density,
	// --gyro-noise-density); zero = not given.
	double accel_density = 0.0;
	double gyro_density = 0.0;
	// Keep the samples of every motion between two consecutive static poses (the gyro
	// fit from the motions): Detection::motions.
	bool keep_motions = false;
};

enum class IntervalKind { Static, Rotation };

struct Interval {
	size_t i0 = 0, i1 = 0; // sample range [i0, i1)
	double t0 = 0, t1 = 0; // seconds
	bool kept = false;
	IntervalKind kind = IntervalKind::Static;
	std::string reason; // why rejected (empty when kept)
	Eigen::Vector3d acc_mean = Eigen::Vector3d::Zero();
	Eigen::Matrix3d acc_cov = Eigen::Matrix3d::Zero(); // covariance of the mean
	Eigen::Vector3d acc_std = Eigen::Vector3d::Zero(); // per-sample standard deviation
	Eigen::Vector3d gyr_mean = Eigen::Vector3d::Zero();
	Eigen::Matrix3d gyr_cov = Eigen::Matrix3d::Zero();
	double temp_mean = NAN;
	size_t n = 0;
	// The accelerometer's sums over consecutive parts of a kept interval, at most
	// kMaxParts of about equal length: what a jackknife within the pose needs, without
	// the samples.
	struct PartSum {
		size_t n = 0;
		Eigen::Vector3d sum = Eigen::Vector3d::Zero();
	};
	static constexpr size_t kMaxParts = 64;
	std::vector<PartSum> acc_parts;
};

// One sample of a motion, as read (series units), at its own time stamp.
struct MotionSample {
	double t = 0;
	float gyr[3] = {0, 0, 0};
	float acc[3] = {0, 0, 0};
};

// The samples between the end of one kept static pose and the start of the next
// (both included), for integrating the attitude across the motion.
struct Motion {
	size_t from = 0, to = 0;           // indices into Detection::intervals of the two rests
	std::vector<MotionSample> samples; // empty when unusable
	size_t n = 0;                      // samples the motion had, kept or not
	std::string unusable;              // why it cannot be used (empty: usable)
};

struct Detection {
	std::vector<Interval> intervals; // all candidates in time order, kept and rejected
	Eigen::Vector3d accel_ref_std;   // per-sample reference noise (series unit)
	Eigen::Vector3d gyro_ref_std;
	double accel_tau = 1.0; // integrated autocorrelation time, samples
	double gyro_tau = 1.0;
	std::string reference; // text description of the noise anchor
	size_t window = 0;     // samples
	// The gyro bias the rotation test removes: the median rate of the still runs that
	// are not turning (zero without a gyro).
	Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
	// Still runs too short to be a pose beyond the first kMaxShortListed, counted only.
	size_t short_unlisted = 0;
	static constexpr size_t kMaxShortListed = 10000;
	// With DetectOptions::keep_motions: the motions between consecutive still runs
	// that became poses, in time order. Memory is bounded: a motion longer than
	// kMaxMotionSamples, or beyond kMaxMotionTotal samples kept in all, is listed
	// with the reason and without its samples (never dropped silently).
	std::vector<Motion> motions;
	static constexpr size_t kMaxMotionSamples = size_t(1) << 15; // 160 s at 204.8 Hz
	static constexpr size_t kMaxMotionTotal = size_t(1) << 21;   // 64 MiB
	// The temperature's one-second means from the first sample (temp_t0, its time; NaN
	// where a second had none); empty without a temperature: the warm-up
	// (core/temperature.hpp).
	double temp_t0 = NAN;
	std::vector<double> temp_seconds;
	// The first and last sample's time (seconds, the series' time axis).
	double t_first = NAN, t_last = NAN;
	size_t kept_static() const;
	size_t kept_rotation() const;
};

// The detector on a stream of samples: it keeps a bounded prefix (the first 20 s, at
// most 2^17 samples) to settle the period and the noise anchor, then a ring of one
// window, the moments of the current still run, and a bounded set of 4 s blocks for
// the correlation time; memory does not grow with the session's length (the
// intervals found aside). meta: the source, units, sensor and columns of the series.
class StreamDetector : public SampleSink
{
      public:
	StreamDetector(const Series &meta, const DetectOptions &o);
	~StreamDetector() override;
	void add(const SessionSample &x) override;
	void add_batch(const SessionSample *x, size_t n) override;
	// The time base of the samples seen (for finish_time).
	TimeTracker &time_base();
	// Throws InputError when the session is shorter than a window, or the rest
	// reference is forced but the start is not still.
	Detection finish();

	// What the detector sees now, for a live display (mpcal capture).
	struct Live {
		// False while the first samples are kept to settle the period and the noise
		// anchor (the prefix): no still run is tested before.
		bool started = false;
		double prefix_s = 0, prefix_need_s = 0; // seconds kept of the prefix's
		bool still = false; // the latest window tested is still (a run is open)
		// Seconds of the open run after trimming its first edge, against the
		// minimum dwell that makes it a pose.
		double held_s = 0, min_dwell_s = 0;
		size_t closed = 0; // still runs closed so far (kept, too short or unlisted)
	};
	Live live() const;
	// The still runs closed so far, as finish() lists them before its last judgements
	// (the rotation test, the correlation time): what may be the initial rest before
	// the session ends.
	const std::vector<Interval> &closed_intervals() const;
	// The detection as finish would give it if the session had ended before the open
	// still run: every closed run with its verdict and statistics (the correlation
	// time and the rotation test on what has been seen so far). The detector keeps
	// going. Throws InputError before the prefix has settled (live().started).
	Detection snapshot() const;

      private:
	struct Impl;
	std::unique_ptr<Impl> p_;
};

// The same on a series whose samples are stored.
Detection detect(const Series &s, const DetectOptions &o);

} // namespace mpcal
