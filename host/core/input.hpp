// One entry point for every session format: text/CSV, adisd native recordings and
// candump logs of adisd's CAN stream (classic and FD).
#pragma once

#include "core/detect.hpp"
#include "core/sample_pipe.hpp"
#include "core/series.hpp"
#include "core/text_input.hpp"
#include "core/units.hpp"

#include <memory>
#include <string>

namespace mpcal
{

class StagedNoiseMeasurement;

enum class InputFormat { Auto, Text, Candump, Recording };

struct InputOptions {
	InputFormat format = InputFormat::Auto;
	TextInputOptions text;
	UnitOptions units;
	unsigned can_node = 1; // adisd node id in a CAN log
	// Recordings/CAN logs: keep values adisd calibrated (mpcal check of adisd's output),
	// the accelerometer's and the gyro's, instead of going back to the nominal raw words.
	bool keep_calibrated = false;
	// Recordings/CAN logs: refuse the file at its first damage (a torn or cut line, a
	// record whose checksum fails) and at a sample a lost frame left incomplete,
	// instead of skipping them and counting what was lost (Series::damaged,
	// lost_samples).
	bool strict = false;
	// Whether detect_input reads the session on a second thread (core/sample_pipe.hpp;
	// the same samples and errors either way): when that pays (pipe_pays), whenever the
	// inputs are regular files, or never.
	enum class ReaderThread { Auto, Always, Never } reader_thread = ReaderThread::Auto;
	// detect_input begins the noise measurement of the initial rest (for mpcal fit)
	// where the reader's thread keeps the detector waiting: DetectedInput::rest_noise.
	bool measure_rest_noise = false;
};

InputFormat parse_format(const std::string &s); // auto|text|candump|recording; UsageError

// Sniffs the first bytes: "MPCALREC" magic, a candump line "(sec.usec) iface id#...",
// otherwise text. Throws UsageError for a pipe or other non-regular file, whose start
// sniffing would consume: those need an explicit format.
InputFormat sniff_format(const std::string &path);

Series read_input(const std::string &path, const InputOptions &o);

// Provided by input_formats.cpp (the formats library).
Series read_recording(const std::string &path, const InputOptions &o);

// What a recording's reader skipped and counted besides its samples.
struct RecordingDamage {
	std::vector<DamagedPart> damaged; // the first Series::kMaxDamagedParts
	size_t damaged_parts = 0;
	uint64_t damaged_bytes = 0;
};
struct RecordingScan {
	RecordingDamage damage;
	size_t gap_events = 0; // adisd's MPCAL_EV_GAP events
};
class RawSampleSink;
// A recording's samples one by one into sink, in memory that does not depend on the
// file's length (read_recording collects them into a Series).
RecordingScan scan_recording(const std::string &path, const InputOptions &o, RawSampleSink &sink);
Series read_candump(const std::string &path, const InputOptions &o);
// The same streaming into sink (SampleCollector's streaming form).
void stream_recording(const std::string &path, const InputOptions &o, Series &meta,
                      SampleSink &sink);
void stream_candump(const std::string &path, const InputOptions &o, Series &meta, SampleSink &sink);

// A session read and its static poses detected in one pass, keeping no samples: the
// series holds the source, units, counts and time base only.
struct DetectedInput {
	Series series;
	Detection detection;
	// The session's first samples, kept for what is measured on its initial rest (the
	// noise model, the gyro's raw bias, the Kalman filter's figures): at most
	// kHeadSamples, and none after the initial rest is over; series keeps none.
	static constexpr size_t kHeadSamples = 65536;
	// An initial rest is a still interval that starts within this of the first sample.
	static constexpr double kRestLatestStartS = 5.0;
	Series head;
	// The noise measurement of the initial rest (measure_noise on head), begun when the
	// head was complete and continued while the reading thread had the detector
	// waiting (core/sample_pipe.hpp): on the initial rest the detector saw then, which
	// its caller checks against initial_rest(detection.intervals, head) before taking
	// it; null when there was none or no such wait.
	std::shared_ptr<StagedNoiseMeasurement> rest_noise;
};

// The initial rest of a session: its first still interval, when it starts within
// DetectedInput::kRestLatestStartS of the first sample and holds at least 10 s, the
// part of it within the head ([i0, i1) of head); why there is none otherwise.
struct InitialRest {
	size_t i0 = 0, i1 = 0;
	std::string absent;
};
InitialRest initial_rest(const std::vector<Interval> &intervals, const Series &head);
DetectedInput detect_input(const std::string &path, const InputOptions &o, const DetectOptions &d);
// imu_tk's two-file layout (stream_text_pair).
DetectedInput detect_input_pair(const std::string &accel_path, const std::string &gyro_path,
                                const InputOptions &o, const DetectOptions &d);

} // namespace mpcal
