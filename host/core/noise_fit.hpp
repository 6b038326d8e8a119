// The noise of a static recording, measured: the overlapping Allan deviation of every
// channel (core/allan.hpp), and per accelerometer and gyro axis the terms of the
// noise model (core/noise_model.hpp) fitted to it, each with its uncertainty, or said
// to be unresolved with the reason. Also the noise.json file that holds them, the
// Kalibr imu.yaml made from them and the CSV of the Allan deviations.
#pragma once

#include "core/allan.hpp"
#include "core/input.hpp"
#include "core/noise_model.hpp"
#include "core/series.hpp"

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mpcal
{

// One axis's terms as fitted. noise holds the resolved ones (the others NaN); a term
// the data do not resolve has its reason here, and an upper bound when the data give
// one (the value its absence allows at two sigma).
struct AxisNoiseFit {
	AxisNoise noise;
	std::string white_reason, bias_reason, random_walk_reason, flicker_reason;
	double random_walk_upper = NAN, bias_sigma_upper = NAN, flicker_upper = NAN;
	double fit_tau_min_s = NAN; // shorter cluster times were not fitted (the sensor's filter)
	double fit_tau_max_s = NAN;
	double chi2_dof = NAN; // of the fit, in the points' degrees of freedom
};

// The fit of the model sigma^2(tau) = N^2/tau + GM(sigma_b, tau_b; tau) + K^2 tau/3 to
// one channel's points (IEEE Std 952-1997, Annex C, with the first-order Gauss-Markov
// Allan variance in place of the flicker term): weighted least squares on the points
// from the first one the sensor's own filtering leaves white on, the weights from each
// point's degrees of freedom for the noise type the model says dominates there, which
// it sets on the points (their intervals change with it).
AxisNoiseFit fit_axis_noise(std::vector<AllanPoint> &points, const AllanAccumulator &acc);
// The same for several axes at once, the models fitted on two threads when there is a
// second CPU (core/parallel.hpp); the same results.
std::vector<AxisNoiseFit> fit_axes_noise(const std::vector<std::vector<AllanPoint> *> &axes,
                                         const AllanAccumulator &acc);

// fit_axes_noise in parts, for a caller that runs them where it has the time: the
// candidate models are tasks() independent fits, run(i) runs each once (on any thread,
// at once or not), then result() chooses each axis's model. The same results. The
// axes' points and acc must outlive it.
class AxesNoiseFit
{
      public:
	AxesNoiseFit(const std::vector<std::vector<AllanPoint> *> &axes,
	             const AllanAccumulator &acc);
	~AxesNoiseFit();
	AxesNoiseFit(const AxesNoiseFit &) = delete;
	AxesNoiseFit &operator=(const AxesNoiseFit &) = delete;
	size_t tasks() const;
	void run(size_t i);
	std::vector<AxisNoiseFit> result();

      private:
	struct State;
	std::unique_ptr<State> s_;
};

// The Allan variance of a first-order Gauss-Markov process of unit variance at
// x = tau / correlation time.
double gauss_markov_avar(double x);

struct ChannelAllan {
	std::string name; // ax, ay, az, gx, gy, gz, temp, temp_x, ...
	std::string unit; // g, m/s2, deg/s, rad/s, C
	std::vector<AllanPoint> points;
};

struct NoiseMeasurement {
	std::vector<std::string> sources;
	std::string format;
	double rate_hz = 0;
	uint64_t samples = 0, segments = 0, longest_segment = 0;
	size_t lost_samples = 0, damaged_parts = 0, gaps = 0;
	double duration_s = 0;
	AccelUnit accel_unit = AccelUnit::G;
	GyroUnit gyro_unit = GyroUnit::DPS;
	bool has_gyro = false;
	std::vector<ChannelAllan> channels; // accelerometers, gyros, temperatures
	AxisNoiseFit accel[3], gyro[3];
	std::vector<std::string> warnings; // said on stderr and written to noise.json
};

// Reads every input (one after the other, each a segment of its own) and measures.
// Native recordings are read sample by sample in memory that does not grow with the
// record; candump logs and text sessions are read whole first. Throws InputError for
// a record too short to measure or inputs in different units.
NoiseMeasurement measure_noise(const std::vector<std::string> &inputs, const InputOptions &o);

// The same on samples [begin, end) of a series (the initial rest of a session).
NoiseMeasurement measure_noise(const Series &s, size_t begin, size_t end);

// measure_noise(s, begin, end) in steps, for a caller with idle moments while it does
// other work (the initial rest measured while the rest of the session is still being
// read): each step() does a bounded part (the Allan sums of 256 samples, about 0.05
// ms, then one candidate model's fit, about 0.2 ms) and is false once only result()'s
// part is left; result() does what is left, the remaining fits on two threads where
// there is a second CPU, and gives what measure_noise gives, or throws what it throws.
// meta gives the source, format and units, samples the samples [begin, end); neither
// is kept between the calls (they may move), and neither may change.
class StagedNoiseMeasurement
{
      public:
	StagedNoiseMeasurement(size_t begin, size_t end);
	~StagedNoiseMeasurement();
	StagedNoiseMeasurement(const StagedNoiseMeasurement &) = delete;
	StagedNoiseMeasurement &operator=(const StagedNoiseMeasurement &) = delete;
	size_t begin() const;
	size_t end() const;
	bool step(const Series &meta, const Series &samples);
	NoiseMeasurement result(const Series &meta, const Series &samples);

      private:
	struct State;
	std::unique_ptr<State> s_;
};

// The model the fit takes: the resolved terms, source Measured.
NoiseModel noise_model_of(const NoiseMeasurement &m, const std::string &origin);
NoiseModel estimate_noise_model(const Series &s, size_t begin, size_t end);

// noise.json (host/README.md, "Noise file"): write, and read back the model.
nlohmann::ordered_json noise_json(const NoiseMeasurement &m);
void write_noise_json(const std::string &path, const NoiseMeasurement &m);
NoiseModel read_noise_model(const std::string &path); // InputError, Error(kExitNoInput)
NoiseModel noise_model_from_json(const nlohmann::json &j, const std::string &name);

// The calibration file's "noise" section (common/formats/README.md): the four Kalibr
// figures in SI units and the per-axis terms in the file's units.
nlohmann::ordered_json calibration_noise_section(const NoiseModel &n, AccelUnit au, GyroUnit gu,
                                                 double rate_hz);

// Kalibr's imu.yaml: the largest axis of each figure, in SI units; a random walk the
// data do not resolve is written as its upper bound and said so in a comment.
std::string kalibr_yaml(const NoiseMeasurement &m, const std::string &rostopic);
std::string allan_csv(const NoiseMeasurement &m);

// The report mpcal noise prints.
std::string noise_report(const NoiseMeasurement &m);

} // namespace mpcal
