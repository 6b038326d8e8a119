// CAN reassembler: round trips, mid-stream start, missing / duplicated /
// reordered frames, sequence wrap, time reconstruction, FD, foreign frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <memory>
#include <vector>

#include "can_stream.hpp"
#include "mpcal/can_layout.h"
#include "util.hpp"

using fmt_test::can_config;
using fmt_test::Dec;
using fmt_test::Lcg;
using fmt_test::make_stream;
using fmt_test::Stream;

namespace
{

// What the decoder should give back for a native nominal sample: everything
// the wire carries, raw words rebuilt (ND/EA bits are not on the wire).
mpcal_sample expected_from_wire(const mpcal_sample &in, bool gyro_range_known)
{
	mpcal_sample e = in;
	e.flags |= MPCAL_SF_RAW_REBUILT;
	e.present = MPCAL_P_ACCEL | MPCAL_P_GYRO | MPCAL_P_RAW(MPCAL_RAW_ACCEL_X) |
	            MPCAL_P_RAW(MPCAL_RAW_ACCEL_Y) | MPCAL_P_RAW(MPCAL_RAW_ACCEL_Z) |
	            MPCAL_P_RAW(MPCAL_RAW_TEMP_X) | MPCAL_P_RAW(MPCAL_RAW_TEMP_Y) |
	            MPCAL_P_RAW(MPCAL_RAW_TEMP_Z);
	e.raw[MPCAL_RAW_SUPPLY] = 0;
	e.raw[MPCAL_RAW_AUX_ADC] = 0;
	for (int i = 0; i < 3; i++) {
		e.raw[MPCAL_RAW_ACCEL_X + i] &= 0x3FFF;
		e.raw[MPCAL_RAW_TEMP_X + i] &= 0x0FFF;
		if (gyro_range_known) {
			e.raw[MPCAL_RAW_GYRO_X + i] &= 0x3FFF;
			e.present |= MPCAL_P_RAW(MPCAL_RAW_GYRO_X + i);
		} else {
			e.raw[MPCAL_RAW_GYRO_X + i] = 0;
			// without the range the gyro stays the wire value (0.01 deg/s)
			int32_t w = e.gyro[i] / MPCAL_CAN_GYRO_UNITS_PER_BIT;
			int32_t r = e.gyro[i] % MPCAL_CAN_GYRO_UNITS_PER_BIT;
			if (2 * r >= MPCAL_CAN_GYRO_UNITS_PER_BIT)
				w++;
			else if (2 * r <= -MPCAL_CAN_GYRO_UNITS_PER_BIT)
				w--;
			e.gyro[i] = w * MPCAL_CAN_GYRO_UNITS_PER_BIT;
		}
	}
	return e;
}

// Every sample of the stream came out, as the wire carries it.
void expect_as_sent(const Dec &dec, const std::vector<mpcal_sample> &sent, bool gyro_range_known)
{
	ASSERT_EQ(dec.out.samples.size(), sent.size());
	for (size_t i = 0; i < sent.size(); i++) {
		SCOPED_TRACE(i);
		fmt_test::expect_sample_eq(dec.out.samples[i],
		                           expected_from_wire(sent[i], gyro_range_known));
	}
}

} // namespace

TEST(CanDecoder, RoundTripExactOnTheGrid)
{
	mpcal_can_config cfg = can_config();
	Stream st = make_stream(0, 1000, cfg);
	Dec dec(cfg);
	mpcal_can_decoder_set_sens_avg(dec.d.get(), 0x0402);
	dec.decode(st.frames);
	expect_as_sent(dec, st.samples, true);
	for (size_t i = 0; i < st.samples.size(); i++)
		EXPECT_EQ(dec.out.gaps[i], 0u) << i;
	EXPECT_EQ(dec.stats().gaps, 0u);
	EXPECT_EQ(dec.stats().incomplete, 0u);
	EXPECT_EQ(dec.stats().timerefs, 5u);
	EXPECT_EQ(dec.stats().no_time, 0u);
}

TEST(CanDecoder, WithoutGyroRangeKeepsWireValues)
{
	mpcal_can_config cfg = can_config();
	Stream st = make_stream(0, 50, cfg);
	Dec dec(cfg);
	dec.decode(st.frames);
	expect_as_sent(dec, st.samples, false);
}

TEST(CanDecoder, HealthConfigPageGivesTheGyroRange)
{
	mpcal_can_config cfg = can_config();
	Lcg rng(5);
	Dec dec(cfg, 5000000); // period given: native samples come out at once
	mpcal_can_health h;
	std::memset(&h, 0, sizeof(h));
	h.sens_avg = 0x0102; // +-75 deg/s
	h.missed_samples = 42;
	mpcal_can_frame hf[16];
	ASSERT_EQ(mpcal_can_pack_health(&h, 0, 0, &cfg, hf, 16), 11u);
	for (size_t i = 0; i < 11; i++)
		dec.push(hf[i]);
	EXPECT_EQ(dec.d->health.missed_samples, 42u);
	EXPECT_EQ(dec.d->health.sens_avg, 0x0102);
	for (uint32_t k = 0; k < 10; k++) {
		mpcal_sample s =
		    fmt_test::native_sample(k, 5000000ull * k, rng, MPCAL_GYRO_UNITS_PER_LSB_75);
		mpcal_can_frame f[8];
		size_t n = mpcal_can_pack_sample(&s, &cfg, f, 8);
		for (size_t i = 0; i < n; i++)
			dec.push(f[i]);
		ASSERT_EQ(dec.out.samples.size(), k + 1);
		const mpcal_sample &o = dec.out.samples.back();
		for (int i = 0; i < 3; i++) {
			EXPECT_EQ(o.gyro[i], s.gyro[i]) << "exact at +-75 deg/s";
			EXPECT_EQ(o.raw[MPCAL_RAW_GYRO_X + i],
			          s.raw[MPCAL_RAW_GYRO_X + i] & 0x3FFF);
		}
	}
}

TEST(CanDecoder, CalibratedAndResampledValuesAreNotRebuilt)
{
	mpcal_can_config cfg = can_config();
	Dec dec(cfg, 5000000); // period given: native samples come out at once
	mpcal_can_decoder_set_sens_avg(dec.d.get(), 0x0402);
	mpcal_sample s;
	std::memset(&s, 0, sizeof(s));
	s.present = MPCAL_P_ACCEL | MPCAL_P_GYRO;
	s.flags = MPCAL_SF_ACCEL_CAL | MPCAL_SF_GYRO_CAL;
	s.accel[0] = 1234567; // not a multiple of 2522
	s.gyro[1] = -7654321;
	mpcal_can_frame f[8];
	size_t n = mpcal_can_pack_sample(&s, &cfg, f, 8);
	for (size_t i = 0; i < n; i++)
		dec.push(f[i]);
	s.seq = 1;
	s.flags = MPCAL_SF_RESAMPLED;
	n = mpcal_can_pack_sample(&s, &cfg, f, 8);
	for (size_t i = 0; i < n; i++)
		dec.push(f[i]);
	ASSERT_EQ(dec.out.samples.size(), 2u);
	for (const auto &o : dec.out.samples) {
		EXPECT_EQ(o.accel[0], 1234500);
		EXPECT_EQ(o.gyro[1], -7650000);
		EXPECT_EQ(o.present & MPCAL_P_RAW_ALL, 0u);
	}
	EXPECT_EQ(dec.out.samples[0].flags & (MPCAL_SF_ACCEL_CAL | MPCAL_SF_GYRO_CAL),
	          MPCAL_SF_ACCEL_CAL | MPCAL_SF_GYRO_CAL);
	EXPECT_NE(dec.out.samples[1].flags & MPCAL_SF_RESAMPLED, 0u);
}

TEST(CanDecoder, StartsMidStreamAndHoldsUntilTheTimeReference)
{
	mpcal_can_config cfg = can_config();
	Stream st = make_stream(1000, 600, cfg); // references at 1000, 1200, 1400
	Dec dec(cfg);
	size_t first = 0;
	while (st.frame_seq[first] < 1050) // join at sample 1050
		first++;
	for (size_t i = first; i < st.frames.size(); i++)
		dec.push(st.frames[i]);
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), 550u);
	for (size_t i = 0; i < 550; i++) {
		const mpcal_sample &o = dec.out.samples[i];
		const mpcal_sample &in = st.samples[50 + i];
		ASSERT_EQ(o.seq, in.seq) << i;
		EXPECT_EQ(o.t_ns, in.t_ns) << i;
		EXPECT_EQ(o.flags & MPCAL_SF_NO_TIME, 0u);
	}
	EXPECT_EQ(dec.stats().gaps, 0u);
}

TEST(CanDecoder, NoTimeReferenceAtAllIsFlagged)
{
	mpcal_can_config cfg = can_config();
	Stream st = make_stream(1, 150, cfg); // 1..150: no reference
	Dec dec(cfg);
	for (auto &f : st.frames)
		dec.push(f);
	EXPECT_EQ(dec.out.samples.size(), 0u) << "held while waiting for a reference";
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), 150u);
	for (size_t i = 0; i < 150; i++) {
		EXPECT_NE(dec.out.samples[i].flags & MPCAL_SF_NO_TIME, 0u);
		EXPECT_EQ(dec.out.samples[i].t_ns, 0u);
		EXPECT_EQ(dec.out.samples[i].seq, dec.out.samples[0].seq + i)
		    << "relative numbering";
	}
	EXPECT_EQ(dec.stats().no_time, 150u);
}

TEST(CanDecoder, MissingWholeSamplesAreReportedAsAGap)
{
	mpcal_can_config cfg = can_config();
	Stream st = make_stream(0, 400, cfg);
	Dec dec(cfg);
	dec.decode_only(
	    st, [](uint32_t seq, const mpcal_can_frame &) { return seq < 100 || seq > 102; });
	ASSERT_EQ(dec.out.samples.size(), 397u);
	EXPECT_EQ(dec.out.samples[99].seq, 99u);
	EXPECT_EQ(dec.out.samples[100].seq, 103u);
	EXPECT_EQ(dec.out.gaps[100], 3u);
	EXPECT_NE(dec.out.samples[100].flags & MPCAL_SF_CAN_GAP, 0u);
	EXPECT_EQ(dec.out.samples[101].flags & MPCAL_SF_CAN_GAP, 0u);
	EXPECT_EQ(dec.out.samples[100].t_ns, st.samples[103].t_ns);
	EXPECT_EQ(dec.stats().gaps, 1u);
	EXPECT_EQ(dec.stats().missing, 3u);
}

TEST(CanDecoder, MissingFrameMakesAnIncompleteSample)
{
	mpcal_can_config cfg = can_config();
	Stream st = make_stream(0, 20, cfg);
	Dec dec(cfg);
	dec.decode_only(st, [](uint32_t seq, const mpcal_can_frame &f) {
		return !(seq == 7 && f.id == 0x281);
	});
	ASSERT_EQ(dec.out.samples.size(), 20u);
	const mpcal_sample &o = dec.out.samples[7];
	EXPECT_EQ(o.seq, 7u);
	EXPECT_NE(o.flags & MPCAL_SF_INCOMPLETE, 0u);
	EXPECT_NE(o.present & MPCAL_P_ACCEL, 0u);
	EXPECT_EQ(o.present & MPCAL_P_GYRO, 0u);
	EXPECT_EQ(o.t_ns, st.samples[7].t_ns);
	EXPECT_EQ(dec.stats().incomplete, 1u);
	EXPECT_EQ(dec.stats().gaps, 0u);
	for (size_t i = 0; i < 20; i++)
		EXPECT_EQ(dec.out.samples[i].seq, i);
}

TEST(CanDecoder, DuplicatedFramesAreIgnored)
{
	mpcal_can_config cfg = can_config();
	Stream st = make_stream(0, 300, cfg);
	Dec dec(cfg);
	mpcal_can_decoder_set_sens_avg(dec.d.get(), 0x0402);
	for (auto &f : st.frames) {
		dec.push(f);
		dec.push(f);
	}
	dec.flush();
	expect_as_sent(dec, st.samples, true);
	// Data frames of an emitted sample are "late", others "duplicates"; so is
	// the reference at 200 (the one at 0 was not in use when it repeated)
	EXPECT_EQ(dec.stats().duplicates + dec.stats().late, 300u * 3u + 1u);
	EXPECT_EQ(dec.stats().bad_refs, 0u);
	EXPECT_EQ(dec.stats().gaps, 0u);
	EXPECT_EQ(dec.stats().incomplete, 0u);
}

TEST(CanDecoder, ReorderedFramesWithinAndAcrossSamples)
{
	mpcal_can_config cfg = can_config();
	Stream st = make_stream(0, 100, cfg);
	// Swap ACCEL and GYRO of each sample, and move the GYRO of sample 50
	// after the ACCEL of sample 52.
	std::vector<mpcal_can_frame> fr = st.frames;
	std::vector<uint32_t> sq = st.frame_seq;
	for (size_t i = 0; i + 1 < fr.size(); i++)
		if (fr[i].id == 0x181 && fr[i + 1].id == 0x281) {
			std::swap(fr[i], fr[i + 1]);
			i++;
		}
	auto find = [&](uint32_t seq, uint32_t id) {
		for (size_t i = 0; i < fr.size(); i++)
			if (sq[i] == seq && fr[i].id == id)
				return i;
		return fr.size();
	};
	size_t g50 = find(50, 0x281);
	mpcal_can_frame moved = fr[g50];
	fr.erase(fr.begin() + static_cast<long>(g50));
	sq.erase(sq.begin() + static_cast<long>(g50));
	size_t a52 = find(52, 0x181);
	fr.insert(fr.begin() + static_cast<long>(a52) + 1, moved);
	sq.insert(sq.begin() + static_cast<long>(a52) + 1, 50);

	Dec dec(cfg);
	mpcal_can_decoder_set_sens_avg(dec.d.get(), 0x0402);
	dec.decode(fr);
	expect_as_sent(dec, st.samples, true);
	EXPECT_EQ(dec.stats().incomplete, 0u);
	EXPECT_EQ(dec.stats().gaps, 0u);
	EXPECT_EQ(dec.stats().late, 0u);
}

TEST(CanDecoder, SequenceWrapsAt32Bits)
{
	mpcal_can_config cfg = can_config();
	cfg.timeref_every = 100;
	// References fall where seq % 100 == 0, which is irregular across the
	// wrap (2^32 % 100 = 96): spacing 96 there, still under 255.
	uint32_t seq0 = 0xFFFFFF00u;
	Stream st = make_stream(seq0, 600, cfg, 0xFFFFFFF0000ull);
	Dec dec(cfg);
	dec.decode(st.frames);
	ASSERT_EQ(dec.out.samples.size(), 600u);
	for (size_t i = 0; i < 600; i++) {
		ASSERT_EQ(dec.out.samples[i].seq, static_cast<uint32_t>(seq0 + i)) << i;
		EXPECT_EQ(dec.out.samples[i].t_ns, st.samples[i].t_ns) << i;
	}
	EXPECT_EQ(dec.stats().gaps, 0u);
	EXPECT_EQ(dec.stats().resyncs, 0u);
}

TEST(CanDecoder, Sequence24BitBoundaryAndLostEpochPages)
{
	mpcal_can_config cfg = can_config();
	uint32_t seq0 = (0x00FFFF00u / 200u) * 200u - 600u;
	ASSERT_EQ(seq0 % 200u, 0u);
	Stream st = make_stream(seq0, 2000, cfg, 0xFFFF0000ull); // time crosses 2^32 ns too
	Dec dec(cfg);
	int dropped = 0;
	for (size_t i = 0; i < st.frames.size(); i++) {
		bool epoch = st.frames[i].id == 0x4C1 && st.frames[i].data[2] == 0;
		// keep the first EPOCH, drop all later ones
		if (epoch && st.frame_seq[i] != seq0) {
			dropped++;
			continue;
		}
		dec.push(st.frames[i]);
	}
	dec.flush();
	ASSERT_GT(dropped, 5);
	ASSERT_EQ(dec.out.samples.size(), 2000u);
	for (size_t i = 0; i < 2000; i++) {
		ASSERT_EQ(dec.out.samples[i].seq, seq0 + i) << i;
		ASSERT_EQ(dec.out.samples[i].t_ns, st.samples[i].t_ns) << i;
	}
	EXPECT_EQ(dec.stats().timerefs, 10u);
}

TEST(CanDecoder, NativeRatePeriodFromTheReferences)
{
	// 204.8 Hz: period 4882812.5 ns. Time stamps t0 + floor(k * P); the
	// decoder measures the period between references and interpolates.
	mpcal_can_config cfg = can_config();
	Lcg rng(3);
	Dec dec(cfg); // no period given: native samples wait for the measured one
	std::vector<uint64_t> truth;
	for (uint32_t k = 0; k < 1000; k++) {
		uint64_t t = 7000000000ull + (static_cast<uint64_t>(k) * 9765625ull) / 2ull;
		truth.push_back(t);
		mpcal_sample s = fmt_test::native_sample(k, t, rng);
		mpcal_can_frame f[8];
		size_t n = mpcal_can_pack_sample(&s, &cfg, f, 8);
		for (size_t i = 0; i < n; i++)
			dec.push(f[i]);
	}
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), 1000u);
	for (size_t k = 0; k < 1000; k++)
		EXPECT_NEAR(static_cast<double>(dec.out.samples[k].t_ns),
		            static_cast<double>(truth[k]), 1.0)
		    << k;
	EXPECT_TRUE(dec.d->have_period);
	EXPECT_EQ(dec.stats().no_time, 0u);
}

TEST(CanDecoder, NativeStreamEndingBeforeTheSecondReferenceUsesTheSensorPeriod)
{
	// 150 native samples, one reference: the period cannot be measured, so
	// the HEALTH CONFIG page's SMPL_PRD (0x07: 8 base periods of 0.61035 ms)
	// gives it.
	mpcal_can_config cfg = can_config();
	Lcg rng(8);
	Dec dec(cfg);
	mpcal_can_health h;
	std::memset(&h, 0, sizeof(h));
	h.smpl_prd = 0x0007;
	h.sens_avg = 0x0402;
	mpcal_can_frame hf;
	ASSERT_EQ(mpcal_can_pack_health_page(&h, MPCAL_CAN_HP_CONFIG, 0, 0, &cfg, &hf), 1u);
	dec.push(hf);
	std::vector<uint64_t> truth;
	for (uint32_t k = 0; k < 150; k++) {
		uint64_t t = 1000000000ull + (static_cast<uint64_t>(k) * 9765625ull) / 2ull;
		truth.push_back(t);
		mpcal_sample s = fmt_test::native_sample(k, t, rng);
		mpcal_can_frame f[8];
		size_t n = mpcal_can_pack_sample(&s, &cfg, f, 8);
		for (size_t i = 0; i < n; i++)
			dec.push(f[i]);
	}
	EXPECT_EQ(dec.out.samples.size(), 0u) << "waiting for the period";
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), 150u);
	for (size_t k = 0; k < 150; k++) {
		// 0.61035 ms (the rounded data-sheet base period) vs 1/1638.4 s: 2.6 ppm
		double tol = 2.0 + 2.6e-6 * 4882812.5 * static_cast<double>(k);
		EXPECT_NEAR(static_cast<double>(dec.out.samples[k].t_ns),
		            static_cast<double>(truth[k]), tol)
		    << k;
		EXPECT_EQ(dec.out.samples[k].flags & MPCAL_SF_NO_TIME, 0u);
	}
}

TEST(CanDecoder, LongOutageIsResynchronisedByTheNextReference)
{
	mpcal_can_config cfg = can_config();
	Stream st = make_stream(0, 1000, cfg);
	Dec dec(cfg);
	// 300 samples lost
	dec.decode_only(
	    st, [](uint32_t seq, const mpcal_can_frame &) { return seq < 300 || seq >= 600; });
	// Samples after the reference at 600 are numbered and timed right.
	ASSERT_FALSE(dec.out.samples.empty());
	const mpcal_sample &last = dec.out.samples.back();
	EXPECT_EQ(last.seq, 999u);
	EXPECT_EQ(last.t_ns, st.samples[999].t_ns);
	size_t n600 = 0;
	for (const auto &s : dec.out.samples)
		if (s.seq >= 600)
			n600++;
	EXPECT_EQ(n600, 400u);
	EXPECT_GE(dec.stats().gaps, 1u);
}

TEST(CanDecoder, FdStream)
{
	mpcal_can_config cfg = can_config();
	cfg.mode = MPCAL_CAN_FDMODE;
	Lcg rng(11);
	Dec dec(cfg);
	mpcal_can_decoder_set_sens_avg(dec.d.get(), 0x0402);
	std::vector<mpcal_sample> in;
	for (uint32_t k = 0; k < 300; k++) {
		if (k == 150 || k == 151)
			continue; // lost
		mpcal_sample s = fmt_test::native_sample(
		    0xFFFFFF80u + k, 123456789ull + 4882812ull * k + (k % 3), rng);
		s.present |= MPCAL_P_KF_ALL;
		s.kf_acc[0] = 1000 * static_cast<int32_t>(k);
		s.kf_vel[1] = -100 * static_cast<int32_t>(k);
		s.kf_pos[2] = 1000 * static_cast<int32_t>(k);
		s.flags |= MPCAL_SF_KF_ON;
		in.push_back(s);
		mpcal_can_frame f[2];
		ASSERT_EQ(mpcal_can_pack_sample(&s, &cfg, f, 2), 1u);
		dec.push(f[0]);
	}
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), in.size());
	for (size_t i = 0; i < in.size(); i++) {
		const mpcal_sample &o = dec.out.samples[i];
		EXPECT_EQ(o.seq, in[i].seq);
		EXPECT_EQ(o.t_ns, in[i].t_ns) << "FD carries the exact time";
		for (int a = 0; a < 3; a++) {
			EXPECT_EQ(o.accel[a], in[i].accel[a]);
			EXPECT_EQ(o.gyro[a], in[i].gyro[a]);
			EXPECT_EQ(o.kf_acc[a], in[i].kf_acc[a]);
			EXPECT_EQ(o.kf_vel[a], in[i].kf_vel[a]);
			EXPECT_EQ(o.kf_pos[a], in[i].kf_pos[a]);
		}
		EXPECT_EQ(o.raw[MPCAL_RAW_SUPPLY], in[i].raw[MPCAL_RAW_SUPPLY]);
		EXPECT_EQ(o.raw[MPCAL_RAW_AUX_ADC], in[i].raw[MPCAL_RAW_AUX_ADC]);
		EXPECT_NE(o.flags & MPCAL_SF_KF_ON, 0u);
	}
	EXPECT_EQ(dec.out.gaps[150], 2u);
	EXPECT_EQ(dec.stats().missing, 2u);
}

TEST(CanDecoder, ForeignAndMalformedFrames)
{
	mpcal_can_config cfg = can_config();
	Dec dec(cfg);
	mpcal_can_frame f;
	std::memset(&f, 0, sizeof(f));
	f.id = 0x182; // node 2
	f.len = 8;
	EXPECT_EQ(mpcal_can_decoder_push(dec.d.get(), &f), 0);
	f.id = 0x181;
	f.flags = MPCAL_CANF_EFF; // 29-bit 0x181 is someone else
	EXPECT_EQ(mpcal_can_decoder_push(dec.d.get(), &f), 0);
	f.flags = MPCAL_CANF_RTR;
	EXPECT_EQ(mpcal_can_decoder_push(dec.d.get(), &f), 0);
	EXPECT_EQ(dec.stats().foreign, 3u);
	f.flags = 0;
	f.len = 7;
	EXPECT_EQ(mpcal_can_decoder_push(dec.d.get(), &f), MPCAL_CAN_E_LENGTH);
	f.len = 8;
	f.flags = MPCAL_CANF_FD;
	EXPECT_EQ(mpcal_can_decoder_push(dec.d.get(), &f), MPCAL_CAN_E_FLAGS);
	f.id = 0x141;
	f.flags = 0;
	EXPECT_EQ(mpcal_can_decoder_push(dec.d.get(), &f), MPCAL_CAN_E_FLAGS);
	f.flags = MPCAL_CANF_FD;
	f.len = 48;
	EXPECT_EQ(mpcal_can_decoder_push(dec.d.get(), &f), MPCAL_CAN_E_LENGTH);
	f.id = 0x4C1;
	f.flags = 0;
	f.len = 8;
	f.data[2] = 200;
	EXPECT_EQ(mpcal_can_decoder_push(dec.d.get(), &f), MPCAL_CAN_E_PAGE);
	EXPECT_EQ(dec.stats().malformed, 5u);
	dec.flush();
	EXPECT_EQ(dec.out.samples.size(), 0u);
}

TEST(CanDecoder, RoundTripExtremesThroughTheWire)
{
	// Calibrated values at and beyond the int16 range: clamped values come
	// back at the range limit with MPCAL_SF_WIRE_SAT.
	mpcal_can_config cfg = can_config();
	cfg.send_kf = true;
	Dec dec(cfg, 5000000); // period given: native samples come out at once
	const int32_t vals[] = {INT32_MIN, -16383500, -16383750, -1,       0,        1,
	                        249,       250,       16383500,  16383750, INT32_MAX};
	uint32_t seq = 0;
	for (int32_t v : vals) {
		mpcal_sample s;
		std::memset(&s, 0, sizeof(s));
		s.seq = seq++;
		s.t_ns = 5000000ull * s.seq;
		s.present = MPCAL_P_ACCEL | MPCAL_P_GYRO | MPCAL_P_KF_ALL;
		s.flags = MPCAL_SF_ACCEL_CAL | MPCAL_SF_GYRO_CAL | MPCAL_SF_KF_ON;
		s.accel[0] = v;
		s.gyro[1] = v;
		s.kf_pos[2] = v;
		mpcal_can_frame f[8];
		size_t n = mpcal_can_pack_sample(&s, &cfg, f, 8);
		for (size_t i = 0; i < n; i++)
			dec.push(f[i]);
		ASSERT_EQ(dec.out.samples.size(), seq);
		const mpcal_sample &o = dec.out.samples.back();
		auto expect = [](int32_t x, int32_t upb, bool &sat) {
			int64_t a = x < 0 ? -static_cast<int64_t>(x) : x;
			int64_t q = (a + upb / 2) / upb;
			if (x < 0)
				q = -q;
			sat = q > 32767 || q < -32767;
			q = std::max<int64_t>(-32767, std::min<int64_t>(32767, q));
			return static_cast<int32_t>(q * upb);
		};
		bool sa, sg, sp;
		EXPECT_EQ(o.accel[0], expect(v, 500, sa)) << v;
		EXPECT_EQ(o.gyro[1], expect(v, 10000, sg)) << v;
		EXPECT_EQ(o.kf_pos[2], expect(v, 1000, sp)) << v;
		EXPECT_EQ((o.flags & MPCAL_SF_WIRE_SAT) != 0, sa || sg || sp) << v;
		EXPECT_EQ(o.flags & (MPCAL_SF_ACCEL_CAL | MPCAL_SF_GYRO_CAL | MPCAL_SF_KF_ON),
		          MPCAL_SF_ACCEL_CAL | MPCAL_SF_GYRO_CAL | MPCAL_SF_KF_ON);
	}
}

TEST(CanDecoder, NodeIdZeroLearnsTheNode)
{
	mpcal_can_config cfg = can_config();
	cfg.node_id = 7;
	Stream st = make_stream(0, 450, cfg);
	mpcal_can_config any = can_config();
	any.node_id = 0;
	Dec dec(any);
	// another node's TPDO4 before ours must not be taken for adisd
	mpcal_can_frame other;
	std::memset(&other, 0, sizeof(other));
	other.id = 0x485;
	other.len = 8;
	dec.push(other);
	dec.decode(st.frames);
	EXPECT_EQ(dec.d->cfg.node_id, 7);
	// The first TIMEREF came before the node was known; the samples are
	// held and numbered from the next reference.
	ASSERT_EQ(dec.out.samples.size(), 450u);
	for (size_t i = 0; i < 450; i++) {
		EXPECT_EQ(dec.out.samples[i].seq, i);
		EXPECT_EQ(dec.out.samples[i].t_ns, st.samples[i].t_ns);
	}
	// the other node, and TIMEREF, EPOCH and TEMP of sample 0 (before its ACCEL)
	EXPECT_EQ(dec.stats().foreign, 4u);
}

TEST(CanDecoder, DamagedTimeReferenceIsRejected)
{
	mpcal_can_config cfg = can_config();
	Stream st = make_stream(0, 1000, cfg);
	for (size_t i = 0; i < st.frames.size(); i++)
		if (st.frame_seq[i] == 400 && st.frames[i].id == 0x481)
			st.frames[i].data[3] ^= 0x10; // seq bits 23:16 wrong
		else if (st.frame_seq[i] == 600 && st.frames[i].id == 0x481)
			st.frames[i].data[7] ^= 0x01; // time off by 16.8 ms
	Dec dec(cfg);
	dec.decode(st.frames);
	ASSERT_EQ(dec.out.samples.size(), 1000u);
	for (size_t i = 0; i < 1000; i++) {
		ASSERT_EQ(dec.out.samples[i].seq, i);
		ASSERT_EQ(dec.out.samples[i].t_ns, st.samples[i].t_ns) << i;
	}
	EXPECT_EQ(dec.stats().bad_refs, 2u);
	EXPECT_EQ(dec.stats().gaps, 0u);
	EXPECT_EQ(dec.stats().resyncs, 0u);
}

TEST(CanDecoder, DaemonRestartIsFollowed)
{
	// adisd restarts: the sequence starts again at 0, the board clock goes on.
	mpcal_can_config cfg = can_config();
	Stream a = make_stream(0, 1000, cfg, 1000000000ull);
	Stream b = make_stream(0, 1000, cfg, 1000000000ull + 1000 * 5000000ull + 3000000000ull,
	                       5000000ull, 2);
	Dec dec(cfg);
	for (auto &f : a.frames)
		dec.push(f);
	for (auto &f : b.frames)
		dec.push(f);
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), 2000u);
	for (size_t i = 0; i < 1000; i++) {
		ASSERT_EQ(dec.out.samples[i].seq, a.samples[i].seq);
		ASSERT_EQ(dec.out.samples[i].t_ns, a.samples[i].t_ns);
		ASSERT_EQ(dec.out.samples[1000 + i].seq, b.samples[i].seq) << i;
		ASSERT_EQ(dec.out.samples[1000 + i].t_ns, b.samples[i].t_ns) << i;
	}
	EXPECT_NE(dec.out.samples[1000].flags & MPCAL_SF_CAN_GAP, 0u) << "the restart is marked";
	EXPECT_EQ(dec.out.samples[1001].flags & MPCAL_SF_CAN_GAP, 0u);
	EXPECT_EQ(dec.stats().bad_refs, 1u);
	EXPECT_EQ(dec.stats().resyncs, 1u);
}
