// The noise measurement (core/allan, core/noise_fit): the Allan estimator against
// closed forms on synthetic series, the fit's terms and the coverage of their
// uncertainties (Monte Carlo), noise.json and Kalibr's yaml, and mpcal noise's errors.
#include "core/allan.hpp"
#include "core/errors.hpp"
#include "core/noise_fit.hpp"
#include "core/noise_source.hpp"
#include "run_command.hpp"
#include "synth.hpp"

#include "mpcal/recording.h"
#include "temp_path.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <unistd.h>

using namespace mpcal;

namespace
{

// A channel of white noise (per-sample sigma w), a first-order Gauss-Markov process
// (stationary sigma s, correlation time T) and a random walk (per-sample step q).
struct Synth {
	double w = 0, s = 0, phi = 0, q = 0;
	double gm = 0, rw = 0;
	std::normal_distribution<double> n{0.0, 1.0};
	Synth(double white, double gm_sigma, double tau_samples, double step, std::mt19937_64 &g)
	    : w(white), s(gm_sigma), phi(tau_samples > 0 ? std::exp(-1.0 / tau_samples) : 0),
	      q(step)
	{
		gm = s * n(g);
	}
	double next(std::mt19937_64 &g)
	{
		const double v = w * n(g) + gm + rw;
		gm = phi * gm + s * std::sqrt(1 - phi * phi) * n(g);
		rw += q * n(g);
		return v;
	}
};

// The exact Allan variance at cluster length m of a stationary series of
// autocovariance R(d): Var(mean) - Cov(adjacent means).
template <class R> double exact_avar(R r, double m)
{
	double var = r(0) * m, cov = 0;
	for (double d = 1; d < m; ++d)
		var += 2.0 * (m - d) * r(d);
	for (double d = 1; d < 2 * m; ++d)
		cov += (m - std::fabs(d - m)) * r(d);
	return (var - cov) / (m * m);
}

// |ln(estimate / truth)| in units of the point's relative uncertainty.
double z_of(const AllanPoint &p, double truth)
{
	return std::fabs(std::log(p.avar / truth)) / std::sqrt(2.0 / p.edf);
}

// The direct fully overlapping Allan variance (NIST SP 1065, eq. 14).
double brute_avar(const std::vector<double> &y, size_t m)
{
	std::vector<double> S(y.size() + 1, 0.0);
	for (size_t i = 0; i < y.size(); ++i)
		S[i + 1] = S[i] + (y[i] - y[0]);
	double sum = 0;
	size_t n = 0;
	for (size_t j = 0; j + 2 * m < S.size(); ++j, ++n) {
		const double d = S[j + 2 * m] - 2 * S[j + m] + S[j];
		sum += d * d;
	}
	return sum / (2.0 * double(m) * double(m) * double(n));
}

} // namespace

TEST(Chi2, QuantilesMatchTables)
{
	// Abramowitz & Stegun Table 26.8 / any chi-squared table.
	EXPECT_NEAR(chi2_quantile(0.975, 1), 5.0239, 1e-4);
	EXPECT_NEAR(chi2_quantile(0.025, 10), 3.2470, 1e-4);
	EXPECT_NEAR(chi2_quantile(0.5, 2), 2 * std::log(2.0), 1e-9);
	EXPECT_NEAR(chi2_quantile(0.95, 100), 124.342, 1e-3);
	// Wilson-Hilferty above 1000 degrees of freedom agrees with the exact inversion.
	EXPECT_NEAR(chi2_quantile(0.8413, 1001) / chi2_quantile(0.8413, 999.999), 1.001, 2e-4);
	EXPECT_THROW(chi2_quantile(0.0, 3), std::invalid_argument);
}

TEST(Allan, EdfFormulasOfNistTable5)
{
	// white FM at large N: 3 N / (2 m) times 4m^2/(4m^2+5)
	EXPECT_NEAR(allan_edf(1e6, 1, AllanNoiseType::WhiteFM) / (1.5e6 * 4.0 / 9.0), 1.0, 1e-5);
	const double N = 1e6 + 1; // phase points
	EXPECT_NEAR(allan_edf(1e6, 100, AllanNoiseType::FlickerFM), 5 * N * N / (400 * (N + 300)),
	            1e-6);
	// random walk FM: about N / m (1 - 3 m / N) for m << N
	EXPECT_NEAR(allan_edf(1e6, 1000, AllanNoiseType::RandomWalkFM), 1000 * (1 - 3e-3), 0.01);
	EXPECT_EQ(allan_edf(100, 50, AllanNoiseType::WhiteFM), 0.0); // shorter than 2m + 1
}

TEST(Allan, WhiteNoiseMatchesSigmaSquaredOverM)
{
	std::mt19937_64 g(1);
	std::normal_distribution<double> n(3.0, 2.0); // an offset changes nothing
	AllanAccumulator acc(1);
	for (int i = 0; i < (1 << 20); ++i) {
		const double x = n(g);
		acc.add(&x);
	}
	const auto pts = acc.points(0, 100.0);
	ASSERT_EQ(pts.size(), 17u); // m = 1 .. 65536 <= a tenth of 2^20
	for (const AllanPoint &p : pts) {
		EXPECT_NEAR(p.tau_s, p.m / 100.0, 1e-12);
		EXPECT_LT(z_of(p, 4.0 / p.m), 4.0) << "m " << p.m << " avar " << p.avar;
		EXPECT_LT(p.adev_lo, p.adev());
		EXPECT_GT(p.adev_hi, p.adev());
	}
}

TEST(Allan, RandomWalkMatchesItsClosedForm)
{
	std::mt19937_64 g(2);
	std::normal_distribution<double> n(0.0, 1.0);
	AllanAccumulator acc(1);
	double x = 0;
	for (int i = 0; i < (1 << 20); ++i) {
		x += 0.01 * n(g);
		acc.add(&x);
	}
	for (AllanPoint p : acc.points(0, 1.0)) {
		acc.set_noise_type(p, AllanNoiseType::RandomWalkFM);
		const double m = double(p.m), truth = 1e-4 * (2 * m * m + 1) / (6 * m);
		EXPECT_LT(z_of(p, truth), 4.0) << "m " << p.m;
	}
}

TEST(Allan, GaussMarkovMatchesItsClosedForm)
{
	std::mt19937_64 g(3);
	const double tau = 64, s = 1.5;
	Synth gm(0, s, tau, 0, g);
	AllanAccumulator acc(1);
	for (int i = 0; i < (1 << 21); ++i) {
		const double x = gm.next(g);
		acc.add(&x);
	}
	const double phi = std::exp(-1.0 / tau);
	for (AllanPoint p : acc.points(0, 1.0)) {
		acc.set_noise_type(p, p.m < tau ? AllanNoiseType::RandomWalkFM
		                                : AllanNoiseType::FlickerFM);
		const double m = double(p.m);
		const double truth =
		    exact_avar([&](double d) { return s * s * std::pow(phi, d); }, m);
		EXPECT_LT(z_of(p, truth), 4.0) << "m " << p.m;
		// the continuous-time form the fit uses, beyond a few samples
		if (m >= 8) {
			EXPECT_NEAR(s * s * gauss_markov_avar(m / tau) / truth, 1.0, 0.02) << m;
		}
	}
}

TEST(Allan, PartialOverlapAgreesWithTheFullyOverlappingEstimator)
{
	std::mt19937_64 g(4);
	std::vector<double> y;
	Synth ch(1.0, 0.3, 500, 0.001, g);
	AllanAccumulator acc(2);
	for (int i = 0; i < (1 << 18); ++i) {
		y.push_back(ch.next(g));
		const double x[2] = {y.back(), -2.0 * y.back()};
		acc.add(x);
	}
	for (const AllanPoint &p : acc.points(0, 1.0)) {
		const double full = brute_avar(y, p.m);
		if (p.m <= AllanAccumulator::kFullOverlap)
			EXPECT_NEAR(p.avar / full, 1.0, 1e-9) << p.m;
		else // far inside the point's own uncertainty
			EXPECT_LT(std::fabs(std::log(p.avar / full)), 0.1 * std::sqrt(2.0 / p.edf))
			    << p.m;
	}
	// every channel is accumulated alike
	const auto a = acc.points(0, 1.0), b = acc.points(1, 1.0);
	for (size_t k = 0; k < a.size(); ++k)
		EXPECT_NEAR(b[k].avar / a[k].avar, 4.0, 1e-6) << a[k].m;
}

TEST(Allan, AGapStartsANewSegment)
{
	std::mt19937_64 g(5);
	std::normal_distribution<double> n(0.0, 1.0);
	AllanAccumulator acc(1), first(1), second(1);
	for (int i = 0; i < 50000; ++i) {
		const double x = n(g);
		acc.add(&x);
		first.add(&x);
	}
	acc.reset();
	for (int i = 0; i < 50000; ++i) {
		const double x = n(g) + 100.0; // a step across the gap is never differenced
		acc.add(&x);
		second.add(&x);
	}
	EXPECT_EQ(acc.segments(), 2u);
	EXPECT_EQ(acc.longest_segment(), 50000u);
	const auto a = acc.points(0, 1.0), b = first.points(0, 1.0), c = second.points(0, 1.0);
	ASSERT_EQ(a.size(), b.size());
	for (size_t k = 0; k < a.size(); ++k) {
		EXPECT_EQ(a[k].terms, b[k].terms + c[k].terms);
		EXPECT_NEAR(a[k].avar,
		            (b[k].avar * b[k].terms + c[k].avar * c[k].terms) / a[k].terms,
		            1e-9 * a[k].avar);
		EXPECT_NEAR(a[k].edf, b[k].edf + c[k].edf, 1e-6 * a[k].edf);
	}
}

// Synthetic series in the emulator's proportions (white, a Gauss-Markov bias that
// dominates from about T/4 to 10 T, a random walk at the longest cluster times, a
// record of 1080 T): the fit finds every term, and its reported sigma covers the truth.
TEST(NoiseFit, UncertaintyCoversTruth)
{
	const double fs = 100, T = 2.0, N = 1.0;
	const double sb = N / std::sqrt(0.1746 * T), K = std::sqrt(0.0163 * sb * sb / T);
	const size_t n = static_cast<size_t>(1080 * T * fs);
	int trials = 0, resolved = 0, in2[4] = {0, 0, 0, 0};
	double z2sum[4] = {0, 0, 0, 0};
	for (int seed = 0; seed < 30; ++seed) {
		std::mt19937_64 g(1000 + seed);
		std::vector<Synth> ch;
		for (int c = 0; c < 3; ++c)
			ch.emplace_back(N * std::sqrt(fs), sb, T * fs, K / std::sqrt(fs), g);
		AllanAccumulator acc(3);
		for (size_t i = 0; i < n; ++i) {
			const double x[3] = {ch[0].next(g), ch[1].next(g), ch[2].next(g)};
			acc.add(x);
		}
		for (size_t c = 0; c < 3; ++c) {
			auto pts = acc.points(c, fs);
			const AxisNoiseFit f = fit_axis_noise(pts, acc);
			++trials;
			const AxisNoise &a = f.noise;
			if (!(a.has_white() && a.has_bias() && a.has_random_walk())) {
				std::printf("unresolved: %s | %s | %s\n", f.white_reason.c_str(),
				            f.bias_reason.c_str(), f.random_walk_reason.c_str());
				continue;
			}
			++resolved;
			const double z[4] = {(a.white - N) / a.white_sigma,
			                     (a.bias_sigma - sb) / a.bias_sigma_sigma,
			                     (a.bias_tau_s - T) / a.bias_tau_s_sigma,
			                     (a.random_walk - K) / a.random_walk_sigma};
			for (int k = 0; k < 4; ++k) {
				in2[k] += std::fabs(z[k]) <= 2.0;
				z2sum[k] += z[k] * z[k];
			}
		}
	}
	const char *name[4] = {"white", "bias sigma", "bias tau", "random walk"};
	for (int k = 0; k < 4; ++k) {
		const double cover = double(in2[k]) / resolved,
		             rms = std::sqrt(z2sum[k] / resolved);
		std::printf("%-12s 2-sigma coverage %.3f, rms z %.3f (%d of %d resolved)\n",
		            name[k], cover, rms, resolved, trials);
		EXPECT_GE(cover, 0.90) << name[k];
		EXPECT_LT(rms, 1.2) << name[k];
	}
	EXPECT_GE(resolved, trials * 9 / 10);
}

// ---- mpcal noise on the command line

namespace
{

std::string tmp(const std::string &name)
{
	return per_process_temp_path("mpcal_noise_" + name);
}

testcmd::Result run_mpcal(const std::string &args)
{
	return testcmd::run(std::string(MPCAL_EXE) + " " + args);
}

// A text session t,ax,ay,az,gx,gy,gz,temp at fs of white noise (Allan N per channel
// kind) about a resting attitude; step: the accelerometer x jumps by it halfway.
std::string write_text_session(const std::string &name, size_t n, double fs, double na, double ng,
                               double step = 0)
{
	std::mt19937_64 g(42);
	std::normal_distribution<double> z(0.0, 1.0);
	const std::string path = tmp(name);
	std::FILE *f = std::fopen(path.c_str(), "w");
	std::fprintf(f, "t,ax,ay,az,gx,gy,gz,temp\n");
	const double sa = na * std::sqrt(fs), sg = ng * std::sqrt(fs);
	for (size_t i = 0; i < n; ++i)
		std::fprintf(f, "%.6f,%.7f,%.7f,%.7f,%.6f,%.6f,%.6f,%.3f\n", double(i) / fs,
		             0.01 + sa * z(g) + (i > n / 2 ? step : 0.0), -0.02 + sa * z(g),
		             1.0 + sa * z(g), 0.3 + sg * z(g), -0.1 + sg * z(g), 0.2 + sg * z(g),
		             25.0 + 0.05 * z(g));
	std::fclose(f);
	return path;
}

bool contains(const std::string &s, const std::string &what)
{
	return s.find(what) != std::string::npos;
}

} // namespace

TEST(NoiseCli, TooShortARecordIsRefusedWithTheReason)
{
	const std::string in = write_text_session("short.csv", 500, 100, 1e-3, 0.03);
	const testcmd::Result r = run_mpcal("noise " + in);
	EXPECT_EQ(r.code, 65) << r.out;
	EXPECT_TRUE(contains(r.out, in + ": 500 samples: too short a record")) << r.out;
	EXPECT_EQ(run_mpcal("noise").code, 64);
	EXPECT_EQ(run_mpcal("noise " + tmp("missing.csv")).code, 66);
}

TEST(NoiseCli, AMovingSensorIsWarnedAbout)
{
	const std::string in = write_text_session("moved.csv", 20000, 100, 1e-3, 0.03, 0.5);
	const testcmd::Result r = run_mpcal("noise " + in);
	EXPECT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(contains(r.out, "warning: " + in +
	                                ": not a static recording? the 1-s means of ax span"))
	    << r.out;
	const std::string still = write_text_session("still.csv", 20000, 100, 1e-3, 0.03);
	EXPECT_FALSE(contains(run_mpcal("noise " + still).out, "not a static"));
}

TEST(NoiseCli, WritesNoiseJsonCsvAndAKalibrYamlAYamlParserReads)
{
	const double fs = 100, na = 1.2e-3, ng = 0.04; // g/sqrt(Hz), deg/s/sqrt(Hz)
	const std::string in = write_text_session("white.csv", 60000, fs, na, ng);
	const std::string js = tmp("white.json"), yml = tmp("imu.yaml"), csv = tmp("allan.csv");
	const testcmd::Result r = run_mpcal("noise " + in + " -o " + js + " --kalibr " + yml +
	                                    " --csv " + csv + " --rostopic /adis/imu");
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(contains(r.out, "random walk unresolved")) << r.out;

	// noise.json: the documented shape, and mpcal reads its model back
	const nlohmann::json j = nlohmann::json::parse(testcmd::read_file(js));
	EXPECT_EQ(j["format"], "mpcal-noise");
	EXPECT_EQ(j["version"], 1);
	EXPECT_EQ(j["samples"], 60000);
	EXPECT_TRUE(j["accelerometer"]["x"]["random_walk"].is_null());
	EXPECT_TRUE(j["accelerometer"]["x"]["unresolved"]["random_walk"]["reason"].is_string());
	for (const char *ch : {"ax", "ay", "az", "gx", "gy", "gz", "temp"})
		EXPECT_TRUE(j["allan"].contains(ch)) << ch;
	const NoiseModel m = read_noise_model(js);
	EXPECT_EQ(m.source, NoiseSource::Given);
	EXPECT_TRUE(m.has_gyro);
	for (int k = 0; k < 3; ++k) {
		const char axis[2] = {"xyz"[k], 0};
		EXPECT_EQ(m.accel.axis[k].white, j["accelerometer"][axis]["white"].get<double>());
		EXPECT_NEAR(m.accel.axis[k].white, na, 4 * m.accel.axis[k].white_sigma);
		EXPECT_NEAR(m.gyro.axis[k].white, ng, 4 * m.gyro.axis[k].white_sigma);
		EXPECT_FALSE(m.accel.axis[k].has_random_walk());
	}

	// the CSV: a header and octave-spaced points of every channel up to a tenth
	const std::string c = testcmd::read_file(csv);
	EXPECT_EQ(c.rfind("channel,unit,tau_s,m,adev,adev_lo,adev_hi,edf,noise_type,terms\n", 0),
	          0u);
	EXPECT_TRUE(contains(c, "\ngz,deg/s,40.96,4096,")) << c;
	EXPECT_FALSE(contains(c, ",8192,")) << c; // beyond a tenth of 60000 samples

	// Kalibr's yaml through a YAML parser (python3-yaml), in Kalibr's SI units
	const std::string as_json = tmp("imu.json");
	const testcmd::Result py = testcmd::run(
	    "python3 -c 'import json, sys, yaml; json.dump(yaml.safe_load(open(sys.argv[1])), "
	    "open(sys.argv[2], \"w\"))' " +
	    yml + " " + as_json);
	ASSERT_EQ(py.code, 0) << py.out;
	const nlohmann::json y = nlohmann::json::parse(testcmd::read_file(as_json));
	EXPECT_EQ(y["rostopic"], "/adis/imu");
	EXPECT_EQ(y["update_rate"], 100);
	double worst_a = 0, worst_g = 0;
	for (int k = 0; k < 3; ++k) {
		worst_a = std::max(worst_a, m.accel.axis[k].white);
		worst_g = std::max(worst_g, m.gyro.axis[k].white);
	}
	EXPECT_NEAR(y["accelerometer_noise_density"].get<double>(), worst_a * 9.80665,
	            1e-6 * worst_a * 9.80665);
	EXPECT_NEAR(y["gyroscope_noise_density"].get<double>(), worst_g * M_PI / 180,
	            1e-6 * worst_g * M_PI / 180);
	// unresolved random walks: their upper bounds, as numbers Kalibr takes
	EXPECT_GT(y["accelerometer_random_walk"].get<double>(), 0);
	EXPECT_GT(y["gyroscope_random_walk"].get<double>(), 0);
	EXPECT_TRUE(contains(testcmd::read_file(yml), "an upper bound"));
}

TEST(NoiseFile, BadFilesAreRefusedByName)
{
	const std::string p = tmp("bad.json");
	std::ofstream(p) << "{\"format\": \"mpcal-noise\", \"version\": 1, \"accelerometer\": "
	                    "{\"x\": {\"white\": -1}, \"y\": {}, \"z\": {}}}";
	try {
		read_noise_model(p);
		FAIL() << "accepted";
	} catch (const InputError &e) {
		EXPECT_TRUE(contains(e.what(), p + ": accelerometer.x.white")) << e.what();
	}
	std::ofstream(p) << "{\"format\": \"mpcal-calibration\"}";
	EXPECT_THROW(read_noise_model(p), InputError);
	std::ofstream(p) << "{";
	EXPECT_THROW(read_noise_model(p), InputError);
	EXPECT_THROW(read_noise_model(tmp("none.json")), Error);
}

TEST(NoiseCli, SeveralInputsAreSegmentsOfOneMeasurement)
{
	// the first input shorter than the samples that set the period: each input still
	// has its own time base, and only clusters within one input are differenced
	const std::string a = write_text_session("seg_a.csv", 300, 100, 1e-3, 0.03);
	const std::string b = write_text_session("seg_b.csv", 5000, 100, 1e-3, 0.03);
	const std::string js = tmp("seg.json");
	const testcmd::Result r = run_mpcal("noise " + a + " " + b + " -o " + js);
	ASSERT_EQ(r.code, 0) << r.out;
	const nlohmann::json j = nlohmann::json::parse(testcmd::read_file(js));
	EXPECT_EQ(j["samples"], 5300);
	EXPECT_EQ(j["segments"], 2);
	EXPECT_EQ(j["sources"].size(), 2u);
}

// ---- a native recording, read sample by sample

namespace
{

// Writes a recording of n native samples at 200 Hz (accelerometer as raw words and
// values, gyro values, temperature words) of white noise; the sequence numbers in
// [skip_from, skip_from + skip) are left out (samples lost).
void write_recording(const std::string &path, size_t n, size_t skip_from = 0, size_t skip = 0)
{
	std::FILE *f = std::fopen(path.c_str(), "wb");
	ASSERT_NE(f, nullptr);
	std::vector<uint8_t> buf(MPCAL_REC_HEADER_SIZE + 64 * MPCAL_REC_RECORD_SIZE);
	mpcal_rec_writer w;
	ASSERT_EQ(mpcal_rec_writer_init(&w, buf.data(), buf.size(), mpcal_rec_sink_stdio, f), 0);
	mpcal_rec_header h{};
	h.smpl_prd = 0x0007;
	h.sens_avg = 0x0402;
	h.gyro_range_dps = 300;
	h.sensor_rate_nominal_uhz = 204800000u;
	h.output_rate_uhz = 200000000u;
	std::strcpy(h.firmware_version, "test");
	std::strcpy(h.source, "test:white");
	ASSERT_EQ(mpcal_rec_writer_header(&w, &h), 0);
	std::mt19937_64 g(9);
	std::normal_distribution<double> z(0.0, 1.0);
	for (size_t k = 0; k < n; ++k) {
		if (k >= skip_from && k < skip_from + skip)
			continue;
		mpcal_sample s{};
		s.t_ns = 1000000000ull + k * 5000000ull;
		s.seq = static_cast<uint32_t>(k);
		s.present = MPCAL_P_RAW_ALL | MPCAL_P_ACCEL | MPCAL_P_GYRO;
		const double base[3] = {0.0, 0.0, 1.0};
		for (int a = 0; a < 3; ++a) {
			const int code =
			    static_cast<int>(std::lround((base[a] + 0.02 * z(g)) / 0.002522));
			s.raw[MPCAL_RAW_ACCEL_X + a] = static_cast<uint16_t>(code & 0x3FFF);
			s.accel[a] = code * MPCAL_ACCEL_UNITS_PER_LSB;
			const int gc = static_cast<int>(std::lround(0.5 * z(g) / 0.07326));
			s.raw[MPCAL_RAW_GYRO_X + a] = static_cast<uint16_t>(gc & 0x3FFF);
			s.gyro[a] = gc * MPCAL_GYRO_UNITS_PER_LSB_300;
			s.raw[MPCAL_RAW_TEMP_X + a] = static_cast<uint16_t>(40 + (k / 1000) % 3);
		}
		int rc = mpcal_rec_writer_sample(&w, &s);
		if (rc == MPCAL_REC_E_FULL) {
			ASSERT_EQ(mpcal_rec_writer_flush(&w), 0);
			rc = mpcal_rec_writer_sample(&w, &s);
		}
		ASSERT_EQ(rc, 0);
	}
	ASSERT_EQ(mpcal_rec_writer_flush(&w), 0);
	std::fclose(f);
}

} // namespace

// The measurement in steps (while a session is still being read) against the one at
// once: the same bit for bit wherever the steps stop and result() takes over, with the
// series moved between the steps, and the same error for a rest too short.
TEST(NoiseMeasurementInSteps, TheSameAsAtOnceWhereverTheStepsStop)
{
	std::mt19937_64 g(21);
	Series s;
	s.source = "rest.csv";
	s.format = "text";
	Synth ax(0.002, 0.0004, 400, 0, g), gx(0.05, 0, 0, 0.0005, g);
	for (size_t i = 0; i < 9000; ++i) {
		s.t.push_back(static_cast<double>(i) * 0.005);
		s.acc.emplace_back(ax.next(g), 0.001 * ax.next(g), 1.0 + ax.next(g));
		s.gyr.emplace_back(gx.next(g), gx.next(g), 0.3 + gx.next(g));
	}
	const size_t b = 700, e = 8800;
	const std::string at_once = noise_json(measure_noise(s, b, e)).dump();
	size_t all_steps = 0;
	{
		StagedNoiseMeasurement z(b, e);
		while (z.step(s, s))
			++all_steps;
		EXPECT_EQ(noise_json(z.result(s, s)).dump(), at_once);
	}
	// the Allan sums 256 samples a step, the points, one model fit a step (4 per axis)
	EXPECT_EQ(all_steps, (e - b + 255) / 256 + 1 + 6 * 4);
	for (const size_t stop : {size_t{0}, size_t{1}, size_t{31}, size_t{32}, size_t{33},
	                          size_t{40}, all_steps - 1}) {
		SCOPED_TRACE(stop);
		StagedNoiseMeasurement z(b, e);
		Series moving = s;
		for (size_t k = 0; k < stop; ++k) {
			ASSERT_TRUE(z.step(moving, moving));
			Series next = std::move(moving); // the caller's series may move in between
			moving = std::move(next);
		}
		EXPECT_EQ(noise_json(z.result(moving, moving)).dump(), at_once);
	}
	// too short a rest: the error measure_noise gives, after steps or not
	std::string want;
	try {
		measure_noise(s, 0, 600);
	} catch (const InputError &x) {
		want = x.what();
	}
	ASSERT_NE(want.find("too short a record"), std::string::npos) << want;
	for (const size_t stop : {size_t{0}, size_t{2}, size_t{10}}) {
		StagedNoiseMeasurement z(0, 600);
		for (size_t k = 0; k < stop && z.step(s, s); ++k) {
		}
		try {
			z.result(s, s);
			ADD_FAILURE() << "no error";
		} catch (const InputError &x) {
			EXPECT_EQ(x.what(), want);
		}
	}
}

TEST(NoiseRecording, StreamedSamplesGiveTheAllanPointsOfTheWholeSeries)
{
	const std::string path = tmp("white.rec");
	write_recording(path, 50000);
	InputOptions o;
	const NoiseMeasurement streamed = measure_noise({path}, o);
	const Series s = read_input(path, o);
	const NoiseMeasurement whole = measure_noise(s, 0, s.size());
	EXPECT_EQ(streamed.format, "recording");
	EXPECT_EQ(streamed.samples, 50000u);
	EXPECT_NEAR(streamed.rate_hz, 200.0, 1e-6);
	// three temperature channels from a recording, beside the six of the series
	ASSERT_EQ(streamed.channels.size(), 9u);
	EXPECT_EQ(streamed.channels[8].name, "temp_z");
	for (size_t c = 0; c < 6; ++c) {
		ASSERT_EQ(streamed.channels[c].points.size(), whole.channels[c].points.size());
		for (size_t k = 0; k < whole.channels[c].points.size(); ++k)
			EXPECT_NEAR(streamed.channels[c].points[k].avar /
			                whole.channels[c].points[k].avar,
			            1.0, 1e-9)
			    << streamed.channels[c].name << " m " << whole.channels[c].points[k].m;
	}
	// white noise only: the white terms, nothing else
	for (int k = 0; k < 3; ++k) {
		EXPECT_NEAR(streamed.accel[k].noise.white, 0.02 / std::sqrt(200.0),
		            4 * streamed.accel[k].noise.white_sigma);
		EXPECT_FALSE(streamed.accel[k].noise.has_random_walk());
	}
}

TEST(NoiseRecording, LostSamplesSplitTheRecordAndAreSaid)
{
	const std::string path = tmp("lost.rec");
	write_recording(path, 30000, 12000, 7);
	const NoiseMeasurement m = measure_noise({path}, InputOptions{});
	EXPECT_EQ(m.samples, 30000u - 7u);
	EXPECT_EQ(m.lost_samples, 7u);
	EXPECT_EQ(m.segments, 2u);
	EXPECT_EQ(m.longest_segment, 30000u - 12000u - 7u);
	ASSERT_FALSE(m.warnings.empty());
	EXPECT_TRUE(contains(m.warnings.back(), "7 samples lost")) << m.warnings.back();
}

// ---- the fit's noise model: a file given, the initial rest, the data sheet

namespace
{

AxisNoise axis_of(double white, double bias, double tau, double rw)
{
	AxisNoise a;
	a.white = white;
	a.bias_sigma = bias;
	a.bias_tau_s = tau;
	a.random_walk = rw;
	return a;
}

} // namespace

TEST(FitNoiseModel, AFileInSIUnitsIsConvertedToTheSessionsUnits)
{
	NoiseModel m;
	for (AxisNoise &a : m.accel.axis)
		a = axis_of(0.01, 0.00980665, 50.0, 1e-4);
	for (AxisNoise &a : m.gyro.axis)
		a = axis_of(1e-3, 1.745329e-4, 80.0, NAN);
	m.has_gyro = true;
	m.accel_unit = "m/s2";
	m.gyro_unit = "rad/s";
	const NoiseModel g = noise_model_in_units(m, AccelUnit::G, GyroUnit::DPS);
	EXPECT_NEAR(g.accel.axis[1].white, 0.01 / 9.80665, 1e-12);
	EXPECT_NEAR(g.accel.axis[1].bias_sigma, 1e-3, 1e-9);
	EXPECT_NEAR(g.accel.axis[1].random_walk, 1e-4 / 9.80665, 1e-12);
	EXPECT_EQ(g.accel.axis[1].bias_tau_s, 50.0); // times stay seconds
	EXPECT_NEAR(g.gyro.axis[2].bias_sigma, 0.01, 1e-7);
	EXPECT_NEAR(g.gyro.axis[2].white, 1e-3 * 180 / M_PI, 1e-12);
	EXPECT_EQ(g.accel_unit, "g");
	// in its own units nothing moves
	const NoiseModel same = noise_model_in_units(m, AccelUnit::MPS2, GyroUnit::RADPS);
	EXPECT_EQ(same.accel.axis[0].bias_sigma, 0.00980665);
}

TEST(FitNoiseModel, TheWanderComesFromTheFileTheRestTheDataSheetOrTheResiduals)
{
	NoiseModel rest; // a minute's rest: white noise only
	for (AxisNoise &a : rest.accel.axis)
		a = axis_of(2e-4, NAN, NAN, NAN);
	for (AxisNoise &a : rest.gyro.axis)
		a = axis_of(0.02, NAN, NAN, NAN);
	rest.has_gyro = true;
	rest.origin = "measured on s.csv 0-60 s";

	// not an ADIS16350: nothing known before the fit, the residuals decide
	FitWander w =
	    choose_fit_wander(std::nullopt, rest, false, 10.0, AccelUnit::G, GyroUnit::DPS);
	EXPECT_FALSE(w.accel.wander);
	EXPECT_FALSE(w.gyro.wander);

	// adisd's stream: the data sheet's wander, the rest's white noise
	w = choose_fit_wander(std::nullopt, rest, true, 10.0, AccelUnit::G, GyroUnit::DPS);
	ASSERT_TRUE(w.accel.wander);
	EXPECT_EQ(w.accel.origin, "ADIS16350 data sheet");
	EXPECT_EQ(w.accel.wander->axis[0].bias_sigma, ADIS_ACCEL_BIAS_STABILITY_G);
	EXPECT_EQ(w.accel.wander->axis[0].white, 2e-4);
	ASSERT_TRUE(w.gyro.wander);
	EXPECT_EQ(w.gyro.wander->axis[2].bias_sigma, ADIS_GYRO_BIAS_STABILITY_DPS);

	// a rest long enough to resolve the wander on x: x from it, y and z from the sheet
	rest.accel.axis[0] = axis_of(2e-4, 3e-4, 20.0, NAN);
	w = choose_fit_wander(std::nullopt, rest, true, 10.0, AccelUnit::G, GyroUnit::DPS);
	ASSERT_TRUE(w.accel.wander);
	EXPECT_EQ(w.accel.wander->axis[0].bias_sigma, 3e-4);
	EXPECT_EQ(w.accel.wander->axis[1].bias_sigma, ADIS_ACCEL_BIAS_STABILITY_G);
	EXPECT_EQ(w.accel.origin,
	          "bias wander measured on s.csv 0-60 s (x), ADIS16350 data sheet (y, z)");
	// a correlation faster than the dwells (a filter's) is not the wander between poses
	rest.accel.axis[0] = axis_of(2e-4, 1.4e-3, 0.36, NAN);
	w = choose_fit_wander(std::nullopt, rest, true, 10.0, AccelUnit::G, GyroUnit::DPS);
	EXPECT_EQ(w.accel.origin, "ADIS16350 data sheet");
	EXPECT_EQ(w.accel.wander->axis[0].bias_sigma, ADIS_ACCEL_BIAS_STABILITY_G);
	// on every axis: the rest alone, whatever the sensor
	for (AxisNoise &a : rest.accel.axis)
		a = axis_of(2e-4, 3e-4, 20.0, NAN);
	w = choose_fit_wander(std::nullopt, rest, false, 10.0, AccelUnit::G, GyroUnit::DPS);
	ASSERT_TRUE(w.accel.wander);
	EXPECT_EQ(w.accel.origin, "bias wander measured on s.csv 0-60 s");
	EXPECT_FALSE(w.gyro.wander); // the gyro's rest resolved none

	// a file given wins, in the session's units; a file without a gyro leaves the gyro
	// to the defaults
	NoiseModel file;
	for (AxisNoise &a : file.accel.axis)
		a = axis_of(0.01, 0.00980665, 50.0, NAN);
	file.accel_unit = "m/s2";
	file.origin = "n.json";
	w = choose_fit_wander(file, rest, true, 10.0, AccelUnit::G, GyroUnit::DPS);
	ASSERT_TRUE(w.accel.wander);
	EXPECT_EQ(w.accel.origin, "noise model n.json");
	EXPECT_NEAR(w.accel.wander->axis[2].bias_sigma, 1e-3, 1e-9);
	ASSERT_TRUE(w.gyro.wander);
	EXPECT_EQ(w.gyro.origin, "ADIS16350 data sheet");
}

TEST(FitNoiseModel, FitTakesANoiseFileInAnyUnitAndRefusesABadOneBeforeReading)
{
	synth::SessionSpec sp;
	sp.with_gyro = false;
	const std::string in = tmp("poses.csv");
	synth::write_text(in, synth::make_session(sp));
	// 1 mg of bias instability at 60 s, written in m/s2
	const std::string nm = tmp("model_mps2.json");
	std::ofstream(nm) << "{\"format\": \"mpcal-noise\", \"version\": 1, \"accel_unit\": "
	                     "\"m/s2\", \"gyro_unit\": \"rad/s\", \"accelerometer\": {"
	                     "\"x\": {\"white\": 0.002, \"bias_sigma\": 0.00980665, "
	                     "\"bias_tau_s\": 60},"
	                     "\"y\": {\"white\": 0.002, \"bias_sigma\": 0.00980665, "
	                     "\"bias_tau_s\": 60},"
	                     "\"z\": {\"white\": 0.002, \"bias_sigma\": 0.00980665, "
	                     "\"bias_tau_s\": 60}}}";
	const std::string out = tmp("with_model.json");
	testcmd::Result r = run_mpcal("fit " + in + " --noise-model " + nm + " -o " + out);
	ASSERT_EQ(r.code, 0) << r.out;
	EXPECT_TRUE(
	    contains(r.out, "noise model " + nm + ": bias instability 0.001 g, 60 s correlation"))
	    << r.out;
	const nlohmann::json with = nlohmann::json::parse(testcmd::read_file(out));
	r = run_mpcal("fit " + in + " -o " + tmp("without.json"));
	ASSERT_EQ(r.code, 0) << r.out;
	const nlohmann::json without =
	    nlohmann::json::parse(testcmd::read_file(tmp("without.json")));
	// the wander widens the biases' sigma well beyond the white-noise one
	const double s_with = with["accelerometer"]["sigma"][0].get<double>();
	const double s_without = without["accelerometer"]["sigma"][0].get<double>();
	EXPECT_GT(s_with, 2.0 * s_without) << s_with << " " << s_without;
	EXPECT_EQ(with["noise"]["origin"], nm);

	// a model without its units, or not a noise file: refused by name, before the input
	const std::string bad = tmp("model_nounit.json");
	std::ofstream(bad) << "{\"format\": \"mpcal-noise\", \"version\": 1, \"accelerometer\": {"
	                      "\"x\": {\"white\": 0.002}, \"y\": {\"white\": 0.002}, "
	                      "\"z\": {\"white\": 0.002}}}";
	r = run_mpcal("fit " + tmp("no_such_input.csv") + " --noise-model " + bad + " -o " +
	              tmp("x.json"));
	EXPECT_NE(r.code, 0);
	EXPECT_TRUE(contains(r.out, bad + ": no \"accel_unit\"")) << r.out;
}

TEST(FitLeverage, ARestThatAloneDeterminesABiasIsNamed)
{
	std::mt19937_64 rng(5);
	const Vec9 truth = synth::gyro_truth();
	const auto obs = synth::pose_means(truth, synth::paper39(), 60.0, 2e-3, &rng);
	auto with_rests = [&](double first_rest_sigma_x) {
		FitOptions o;
		o.g_scale = 60.0;
		o.prior_rows = Eigen::MatrixXd::Zero(6, 9);
		o.prior_rows.block<3, 3>(0, 0) = Eigen::Matrix3d::Identity() / 1e-3;
		o.prior_rows(0, 0) = 1.0 / first_rest_sigma_x;
		o.prior_rows.block<3, 3>(3, 0) = Eigen::Matrix3d::Identity() / 1e-3;
		o.prior_rhs = o.prior_rows * truth;
		o.prior_info = {{0, 10, 0, 0},    {0, 10, 0, 0},    {0, 10, 0, 0},
		                {200, 230, 0, 1}, {200, 230, 0, 1}, {200, 230, 0, 1}};
		return fit_norm_model(obs, o);
	};
	auto named = [](const FitResult &r, const std::string &label, int par) {
		for (const auto &d : r.dominant)
			if (d.label == label && (par < 0 || d.parameter == par))
				return true;
		return false;
	};
	// rests as precise as the segments together: neither alone decides
	const FitResult even = with_rests(1e-3);
	ASSERT_TRUE(even.converged);
	EXPECT_FALSE(named(even, "rest (0.0-10.0 s)", -1));
	EXPECT_FALSE(named(even, "rest (200.0-230.0 s)", -1));
	// the first rest fixes bx ten thousand times more precisely than the rest of the
	// session: it alone determines bx
	const FitResult one = with_rests(1e-7);
	ASSERT_TRUE(one.converged);
	EXPECT_TRUE(named(one, "rest (0.0-10.0 s)", BX));
	EXPECT_FALSE(named(one, "rest (200.0-230.0 s)", -1));
}
