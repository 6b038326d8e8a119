// A session of IMU samples in physical input units, whatever file it came from.
#pragma once

#include <Eigen/Core>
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

struct Series {
	std::vector<double> t;            // seconds, monotonic
	std::vector<Eigen::Vector3d> acc; // in accel_unit
	std::vector<Eigen::Vector3d> gyr; // in gyro_unit, empty if absent
	std::vector<double> temp;         // deg C, empty if absent
	AccelUnit accel_unit = AccelUnit::G;
	GyroUnit gyro_unit = GyroUnit::DPS;
	CountConversion accel_counts, gyro_counts;
	double rate_hz = 0.0; // nominal sample rate
	std::string source;   // file name, for messages
	std::string format;   // "text", "candump", "recording"
	size_t gaps = 0;      // time steps longer than 1.5 nominal periods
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

	size_t size() const
	{
		return acc.size();
	}
	bool has_gyro() const
	{
		return !gyr.empty();
	}
	bool has_temp() const
	{
		return !temp.empty();
	}
};

// Finishes a series that a reader filled: the rate from the time column's median step
// (checked against rate_option, the --rate, when that is > 0) or, without a time column,
// rate_option and times i / rate; the gap count; at least 10 samples and a plausible
// rate. Throws InputError, or UsageError when the rate is missing.
void finish_series(Series &s, double rate_option);

// Multiplier from 1 unit to SI (g -> m/s2, deg/s -> rad/s).
double to_si(AccelUnit u);
double to_si(GyroUnit u);

} // namespace mpcal
