// The 200 Hz resampler: grid exactness, interpolation error on polynomials and
// sinusoids, clock tracking with an oscillator error, gaps and restarts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

extern "C" {
#include "adisd/resampler.h"
}

namespace
{

constexpr int64_t kPeriod = 4882813; // 204.8 Hz nominal, ns

mpcal_sample make(int64_t t, int32_t v)
{
	mpcal_sample s;
	std::memset(&s, 0, sizeof(s));
	s.t_ns = (uint64_t)t;
	s.present = MPCAL_P_ACCEL | MPCAL_P_GYRO;
	for (int a = 0; a < 3; a++) {
		s.accel[a] = v;
		s.gyro[a] = -v;
	}
	return s;
}

struct Outputs {
	std::vector<mpcal_sample> out;
};

// Feeds n sensor samples at period p (ns) starting at t0, value f(t).
template <class F> Outputs feed(adisd_resampler *r, int64_t t0, int64_t p, int n, F f)
{
	Outputs run;
	mpcal_sample o[4];
	for (int k = 0; k < n; k++) {
		int64_t t = t0 + (int64_t)k * p;
		mpcal_sample s = make(t, f((double)t * 1e-9));
		unsigned m = adisd_rs_push(r, (uint64_t)k, &s, o, 4);
		for (unsigned i = 0; i < m; i++)
			run.out.push_back(o[i]);
	}
	return run;
}

TEST(Resampler, OutputsExactGridWithContiguousSequence)
{
	adisd_resampler r;
	adisd_rs_init(&r, ADISD_RS_CUBIC, kPeriod);
	Outputs run = feed(&r, 1234567891, kPeriod, 2048, [](double) { return 0; });
	ASSERT_GT(run.out.size(), 1900u);
	for (size_t i = 0; i < run.out.size(); i++) {
		EXPECT_EQ(run.out[i].t_ns % ADISD_GRID_NS, 0u);
		if (i) {
			EXPECT_EQ(run.out[i].t_ns - run.out[i - 1].t_ns, (uint64_t)ADISD_GRID_NS);
			EXPECT_EQ(run.out[i].seq, run.out[i - 1].seq + 1);
		}
		EXPECT_TRUE(run.out[i].flags & MPCAL_SF_RESAMPLED);
	}
	// 2048 sensor samples span 10.0 s: 200 Hz gives about 2000 grid points.
	EXPECT_NEAR((double)run.out.size(), 2048.0 * kPeriod / ADISD_GRID_NS, 4.0);
}

TEST(Resampler, CubicIsExactOnACubicPolynomial)
{
	// Lagrange through four points reproduces a cubic up to the Q30 weight
	// and output rounding: within 1 unit.
	adisd_resampler r;
	adisd_rs_init(&r, ADISD_RS_CUBIC, kPeriod);
	auto f = [](double t) {
		double x = t - 10.0;
		return (int32_t)std::lround(1e5 * x * x * x + 2e5 * x * x - 3e5 * x + 7);
	};
	// Integer samples of the polynomial: the reference is the polynomial at
	// the grid time, so allow the sample rounding (0.5) too.
	Outputs run = feed(&r, 8000000000LL, kPeriod, 1000, f);
	ASSERT_GT(run.out.size(), 900u);
	for (size_t i = 64; i < run.out.size(); i++) {
		double t = (double)run.out[i].t_ns * 1e-9, x = t - 10.0;
		double want = 1e5 * x * x * x + 2e5 * x * x - 3e5 * x + 7;
		EXPECT_NEAR((double)run.out[i].accel[0], want, 2.0) << "i=" << i;
	}
}

TEST(Resampler, LinearIsExactOnARamp)
{
	adisd_resampler r;
	adisd_rs_init(&r, ADISD_RS_LINEAR, kPeriod);
	Outputs run = feed(&r, 1000000000LL, kPeriod, 500,
	                   [](double t) { return (int32_t)std::lround(1e6 * t); });
	ASSERT_GT(run.out.size(), 400u);
	for (size_t i = 64; i < run.out.size(); i++)
		EXPECT_NEAR((double)run.out[i].accel[0], 1e6 * (double)run.out[i].t_ns * 1e-9, 1.0);
}

TEST(Resampler, TracksAnOscillatorErrorAndJitter)
{
	// Sensor 35 ppm slow, edges with +-2 us deterministic jitter.
	adisd_resampler r;
	adisd_rs_init(&r, ADISD_RS_CUBIC, kPeriod);
	const double p_true = (double)kPeriod * (1.0 + 35e-6);
	mpcal_sample o[4];
	std::vector<mpcal_sample> out;
	uint32_t lcg = 12345;
	for (int k = 0; k < 20000; k++) {
		lcg = lcg * 1664525u + 1013904223u;
		int64_t jit = (int64_t)(lcg >> 20) % 4001 - 2000;
		double t_true = 5e9 + k * p_true;
		int64_t t = (int64_t)t_true + jit;
		// value: a 5 Hz sine of the TRUE sample time, amplitude 1e6
		mpcal_sample s =
		    make(t, (int32_t)std::lround(1e6 * std::sin(2 * M_PI * 5 * t_true * 1e-9)));
		unsigned m = adisd_rs_push(&r, (uint64_t)k, &s, o, 4);
		for (unsigned i = 0; i < m; i++)
			out.push_back(o[i]);
	}
	// within 1 ppm: the loop's frequency noise with 1.2 us rms edge jitter
	EXPECT_NEAR((double)adisd_rs_period_ns(&r), p_true, p_true * 1e-6);
	// After lock, the output is the sine at the grid time: error from the
	// time estimate (sub-us) and the cubic at 5 Hz (well below 1e-3).
	double max_err = 0;
	for (size_t i = 2000; i < out.size(); i++) {
		double t = (double)out[i].t_ns * 1e-9;
		double e = std::fabs(out[i].accel[0] - 1e6 * std::sin(2 * M_PI * 5 * t));
		max_err = std::max(max_err, e);
	}
	EXPECT_LT(max_err, 100.0); // 1e-4 of full scale: < 3 us of timing error at 5 Hz
}

TEST(Resampler, MissedSampleSkipsGridPointsAndFlagsTheGap)
{
	adisd_resampler r;
	adisd_rs_init(&r, ADISD_RS_CUBIC, kPeriod);
	mpcal_sample o[4];
	std::vector<mpcal_sample> out;
	for (int k = 0; k < 400; k++) {
		if (k == 200 || k == 201)
			continue; // two sensor samples lost
		mpcal_sample s = make(2000000000LL + (int64_t)k * kPeriod, k);
		unsigned m = adisd_rs_push(&r, (uint64_t)k, &s, o, 4);
		for (unsigned i = 0; i < m; i++)
			out.push_back(o[i]);
	}
	uint64_t gaps = 0, flagged = 0;
	for (size_t i = 1; i < out.size(); i++) {
		uint32_t d = out[i].seq - out[i - 1].seq;
		EXPECT_EQ(out[i].t_ns - out[i - 1].t_ns, (uint64_t)d * ADISD_GRID_NS);
		if (d > 1) {
			gaps += d - 1;
			EXPECT_TRUE(out[i].flags & MPCAL_SF_GAP);
			flagged++;
		}
	}
	// No grid point may use a missing neighbour: 2 missing samples leave out
	// their span plus the cubic's support, 4 or 5 grid points.
	EXPECT_EQ(flagged, 1u);
	EXPECT_GE(gaps, 4u);
	EXPECT_LE(gaps, 5u);
	EXPECT_EQ(r.st.skipped, gaps);
}

TEST(Resampler, LongOutageCostsConstantWorkAndKeepsGridNumbering)
{
	adisd_resampler r;
	adisd_rs_init(&r, ADISD_RS_CUBIC, kPeriod);
	mpcal_sample o[4];
	std::vector<mpcal_sample> out;
	auto push = [&](int k) {
		mpcal_sample s = make(3000000000LL + (int64_t)k * kPeriod, 0);
		unsigned m = adisd_rs_push(&r, (uint64_t)k, &s, o, 4);
		for (unsigned i = 0; i < m; i++)
			out.push_back(o[i]);
		return m;
	};
	for (int k = 0; k < 100; k++)
		push(k);
	adisd_rs_restart(&r);
	size_t before = out.size();
	for (int k = 100000; k < 100100; k++)
		EXPECT_LE(push(k), 2u);
	ASSERT_GT(out.size(), before);
	const mpcal_sample &a = out[before - 1], &b = out[before];
	EXPECT_EQ((b.t_ns - a.t_ns) / ADISD_GRID_NS, (uint64_t)(b.seq - a.seq));
	EXPECT_TRUE(b.flags & MPCAL_SF_GAP);
}

TEST(Resampler, WeightsSumToOneAndInterpolateEndpoints)
{
	int64_t w[4];
	for (int32_t mu = 0; mu < 65536; mu += 997) {
		adisd_rs_weights(ADISD_RS_CUBIC, mu, w);
		EXPECT_EQ(w[0] + w[1] + w[2] + w[3], 1LL << 30);
		double m = mu / 65536.0;
		EXPECT_NEAR(w[2] / 1073741824.0, -(m + 1) * m * (m - 2) / 2, 1e-8);
		EXPECT_NEAR(w[0] / 1073741824.0, -m * (m - 1) * (m - 2) / 6, 1e-8);
	}
	adisd_rs_weights(ADISD_RS_CUBIC, 0, w);
	EXPECT_EQ(w[1], 1LL << 30);
	EXPECT_EQ(w[0], 0);
	EXPECT_EQ(w[2], 0);
}

} // namespace
