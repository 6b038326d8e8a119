// CAN reassembler: the order guarantee with FD and classic frames of one node
// mixed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <initializer_list>
#include <utility>
#include <vector>

#include "can_stream.hpp"
#include "mpcal/can_layout.h"
#include "util.hpp"

using fmt_test::can_config;
using fmt_test::Dec;
using fmt_test::Lcg;

namespace
{

std::vector<mpcal_can_frame> pack(uint32_t seq, uint8_t mode, Lcg &rng)
{
	mpcal_sample s = fmt_test::native_sample(seq, 1000000000ull + 5000000ull * seq, rng);
	mpcal_can_config c = can_config(mode);
	mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
	size_t n = mpcal_can_pack_sample(&s, &c, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
	return std::vector<mpcal_can_frame>(f, f + n);
}

// Samples (sequence number, mode) pushed in this order, then the end.
Dec decode_samples(std::initializer_list<std::pair<uint32_t, uint8_t>> samples)
{
	Lcg rng(1);
	Dec dec(can_config(), 5000000);
	for (const auto &sm : samples)
		for (auto &f : pack(sm.first, sm.second, rng))
			dec.push(f);
	dec.flush();
	return dec;
}

} // namespace

TEST(CanDecoderOrder, FdSampleAfterAHeldClassicSampleWaitsItsTurn)
{
	// Classic 1 waits for a reference; FD 4 must not overtake it.
	Dec dec = decode_samples({{1, MPCAL_CAN_CLASSIC}, {4, MPCAL_CAN_FDMODE}});
	ASSERT_EQ(dec.out.samples.size(), 2u);
	EXPECT_EQ(dec.out.samples[0].seq, 1u);
	EXPECT_EQ(dec.out.gaps[0], 0u);
	EXPECT_EQ(dec.out.samples[1].seq, 4u);
	EXPECT_EQ(dec.out.gaps[1], 2u);
}

TEST(CanDecoderOrder, ClassicSamplesWithinTheWindowOfAnFdSampleComeOut)
{
	Dec dec = decode_samples({{1, MPCAL_CAN_CLASSIC},
	                          {4, MPCAL_CAN_FDMODE},
	                          {2, MPCAL_CAN_CLASSIC},
	                          {3, MPCAL_CAN_CLASSIC}});
	ASSERT_EQ(dec.out.samples.size(), 4u);
	for (uint32_t i = 0; i < 4; i++) {
		EXPECT_EQ(dec.out.samples[i].seq, i + 1) << i;
		EXPECT_EQ(dec.out.gaps[i], 0u) << i;
	}
}

TEST(CanDecoderOrder, FramesLaterThanTheWindowAreLateAndTheirSampleMissing)
{
	// Sample 3's classic frames come after FD samples 4..8: its place was
	// passed (4 samples ahead), so it never comes out; sample 4 counts it.
	Lcg rng(2);
	Dec dec(can_config(MPCAL_CAN_CLASSIC), 5000000);
	for (uint32_t s = 0; s <= 2; s++)
		for (auto &f : pack(s, MPCAL_CAN_FDMODE, rng))
			dec.push(f);
	std::vector<mpcal_can_frame> late = pack(3, MPCAL_CAN_CLASSIC, rng);
	for (uint32_t s = 4; s <= 8; s++)
		for (auto &f : pack(s, MPCAL_CAN_FDMODE, rng))
			dec.push(f);
	for (auto &f : late)
		dec.push(f);
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), 8u);
	for (uint32_t i = 0; i < 8; i++) {
		uint32_t seq = i < 3 ? i : i + 1;
		EXPECT_EQ(dec.out.samples[i].seq, seq) << i;
		EXPECT_EQ(dec.out.gaps[i], seq == 4 ? 1u : 0u) << i;
	}
	EXPECT_EQ(dec.stats().late, late.size());
	EXPECT_EQ(dec.stats().missing, 1u);
}

namespace
{

// One frame on the wire: the sample (by index in the stream) it belongs to,
// and whether it opens a sample in the decoder (every frame but TIMEREF and
// HEALTH/EPOCH).
struct Wire {
	mpcal_can_frame f;
	uint32_t k;
	bool data;
};

struct Trial {
	uint32_t seq0 = 0;
	std::vector<mpcal_sample> sent;
	std::vector<Wire> wire; // as delivered
};

// A stream of n samples of one node, each sent as an FD frame or as classic
// frames (in runs), then damaged: samples and frames dropped, frames
// duplicated, frames moved up to `spread` places later. Sample 0 arrives
// first and whole, so the numbering is absolute from the start.
Trial make_trial(uint64_t seed, uint32_t n)
{
	Lcg rng(seed);
	Trial t;
	const uint32_t starts[] = {0u, 0xFFFFFF00u, 0x00FFFF80u, rng.next()};
	mpcal_can_config classic = can_config(MPCAL_CAN_CLASSIC);
	const uint16_t every[] = {1, 7, 50, 200};
	classic.timeref_every = every[rng.next() % 4];
	classic.temp_every = static_cast<uint16_t>(rng.next() % 3);
	mpcal_can_config fd = can_config(MPCAL_CAN_FDMODE);
	bool first_fd = rng.next() % 2;
	t.seq0 = starts[rng.next() % 4];
	if (!first_fd) // a classic first sample carries the first reference
		t.seq0 -= t.seq0 % classic.timeref_every;
	const uint32_t drop_sample = rng.next() % 80, drop_frame = rng.next() % 120,
	               dup = rng.next() % 80, switch_mode = 1 + rng.next() % 60;
	const uint32_t spreads[] = {0, 2, 6, 20, 40};
	const uint32_t spread = spreads[rng.next() % 5];
	bool is_fd = first_fd;
	std::vector<Wire> head, rest;
	std::vector<uint64_t> key;
	for (uint32_t k = 0; k < n; k++) {
		mpcal_sample s =
		    fmt_test::native_sample(t.seq0 + k, 1000000000ull + 5000000ull * k, rng);
		s.flags |= MPCAL_SF_RESAMPLED;
		t.sent.push_back(s);
		if (k > 0 && rng.next() % 1000 < switch_mode)
			is_fd = !is_fd;
		mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
		size_t m = mpcal_can_pack_sample(&s, is_fd ? &fd : &classic, f,
		                                 MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
		bool lost = k > 0 && rng.next() % 1000 < drop_sample;
		for (size_t i = 0; i < m; i++) {
			uint32_t base = f[i].id - 1;
			Wire w{f[i], k,
			       base != MPCAL_CAN_ID_TIMEREF && base != MPCAL_CAN_ID_HEALTH};
			if (k == 0) {
				head.push_back(w);
				continue;
			}
			if (lost || rng.next() % 1000 < drop_frame)
				continue;
			int copies = rng.next() % 1000 < dup ? 2 : 1;
			for (int c = 0; c < copies; c++) {
				key.push_back(
				    (static_cast<uint64_t>(rest.size()) + rng.next() % (spread + 1))
				        << 20 |
				    rest.size());
				rest.push_back(w);
			}
		}
	}
	std::vector<size_t> order(rest.size());
	for (size_t i = 0; i < order.size(); i++)
		order[i] = i;
	std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return key[a] < key[b]; });
	t.wire = head;
	for (size_t i : order)
		t.wire.push_back(rest[i]);
	return t;
}

// Samples that must come out: those whose first data frame arrives before
// any data frame of a sample MPCAL_CAN_DEC_WINDOW or more places later.
std::vector<bool> timely_samples(const Trial &t)
{
	std::vector<bool> seen(t.sent.size(), false), timely(t.sent.size(), false);
	bool any = false;
	uint32_t newest = 0;
	for (const Wire &w : t.wire) {
		if (!w.data)
			continue;
		if (!seen[w.k])
			timely[w.k] = !any || newest < w.k + MPCAL_CAN_DEC_WINDOW;
		seen[w.k] = true;
		newest = any ? std::max(newest, w.k) : w.k;
		any = true;
	}
	return timely;
}

} // namespace

TEST(CanDecoderOrder, RandomMixesOfFdAndClassicFramesKeepTheGuarantee)
{
	uint64_t late_missing = 0, never_sent = 0, timely_total = 0;
	for (uint64_t seed = 1; seed <= 300; seed++) {
		SCOPED_TRACE(seed);
		Trial t = make_trial(seed, 400);
		Dec dec(can_config(MPCAL_CAN_CLASSIC));
		for (const Wire &w : t.wire)
			dec.push(w.f);
		dec.flush();
		std::vector<bool> timely = timely_samples(t);
		std::vector<bool> out(t.sent.size(), false);
		uint64_t missing_sum = 0, flagged = 0;
		for (size_t i = 0; i < dec.out.samples.size(); i++) {
			const mpcal_sample &o = dec.out.samples[i];
			uint32_t k = o.seq - t.seq0;
			ASSERT_LT(k, t.sent.size()) << "a sample that was never sent: " << o.seq;
			uint32_t prev = i ? dec.out.samples[i - 1].seq - t.seq0 : 0;
			if (i == 0) {
				ASSERT_EQ(k, 0u);
				ASSERT_EQ(dec.out.gaps[i], 0u);
			} else {
				ASSERT_GT(k, prev) << "out of sequence order at output " << i;
				ASSERT_EQ(dec.out.gaps[i], k - prev - 1)
				    << "missing_before at " << o.seq;
			}
			for (uint32_t m = prev + 1; i && m < k; m++) {
				ASSERT_FALSE(timely[m])
				    << "counted missing but due: " << t.seq0 + m;
				bool delivered =
				    std::any_of(t.wire.begin(), t.wire.end(),
				                [&](const Wire &w) { return w.k == m; });
				(delivered ? late_missing : never_sent)++;
			}
			ASSERT_EQ((o.flags & MPCAL_SF_CAN_GAP) != 0, dec.out.gaps[i] != 0);
			out[k] = true;
			missing_sum += dec.out.gaps[i];
			flagged += (o.flags & MPCAL_SF_CAN_GAP) != 0;
			if (o.present & MPCAL_P_ACCEL) {
				for (int a = 0; a < 3; a++) // within half a wire step
					ASSERT_LE(std::abs(o.accel[a] - t.sent[k].accel[a]),
					          MPCAL_CAN_ACCEL_UNITS_PER_BIT / 2)
					    << o.seq;
			}
			if (!(o.flags & MPCAL_SF_NO_TIME)) {
				ASSERT_EQ(o.t_ns, t.sent[k].t_ns) << o.seq;
			}
		}
		for (size_t k = 0; k < t.sent.size(); k++) {
			ASSERT_TRUE(!timely[k] || out[k]) << "due but not out: " << t.seq0 + k;
			timely_total += timely[k];
		}
		EXPECT_EQ(dec.stats().samples, dec.out.samples.size());
		EXPECT_EQ(dec.stats().missing, missing_sum);
		EXPECT_EQ(dec.stats().gaps, flagged);
		EXPECT_EQ(dec.stats().overflow, 0u);
		EXPECT_EQ(dec.stats().bad_refs, 0u);
	}
	// The damage reached every rule: samples lost, samples passed by the
	// window, and most samples due.
	EXPECT_GT(never_sent, 5000u);
	EXPECT_GT(late_missing, 5000u);
	EXPECT_GT(timely_total, 300u * 300u);
}

TEST(CanDecoderOrder, AFullHoldAndAWindowOfFdSamplesFitTheReadyQueue)
{
	// 512 native samples wait for the period; FD samples 513..516 wait for the
	// lost 512; FD 517 pushes 513 out of the window, which releases the hold,
	// and 514..517 follow: 517 samples become ready on one push.
	Lcg rng(8);
	Dec dec(can_config(MPCAL_CAN_CLASSIC));
	mpcal_can_config classic = can_config(MPCAL_CAN_CLASSIC);
	mpcal_can_frame ref[2];
	ASSERT_EQ(mpcal_can_pack_timeref(0, 1000000000ull, 0, &classic, ref, 2), 2u);
	dec.push(ref[0]);
	dec.push(ref[1]);
	for (uint32_t s = 0; s < MPCAL_CAN_DEC_HOLD; s++)
		for (auto &f : pack(s, MPCAL_CAN_CLASSIC, rng))
			if (f.id != MPCAL_CAN_ID_TIMEREF + 1 && f.id != MPCAL_CAN_ID_HEALTH + 1)
				dec.push(f);
	ASSERT_EQ(dec.out.samples.size(), 0u);
	for (uint32_t s = MPCAL_CAN_DEC_HOLD + 1; s <= MPCAL_CAN_DEC_HOLD + 4; s++)
		dec.push(pack(s, MPCAL_CAN_FDMODE, rng)[0]);
	ASSERT_EQ(dec.out.samples.size(), 0u);
	mpcal_can_decoder_push(dec.d.get(),
	                       &pack(MPCAL_CAN_DEC_HOLD + 5, MPCAL_CAN_FDMODE, rng)[0]);
	EXPECT_EQ(dec.d->ready_count, MPCAL_CAN_DEC_HOLD + 5u);
	EXPECT_EQ(dec.stats().overflow, 0u);
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), MPCAL_CAN_DEC_HOLD + 5u);
	for (uint32_t i = 0; i < dec.out.samples.size(); i++)
		ASSERT_EQ(dec.out.samples[i].seq, i < MPCAL_CAN_DEC_HOLD ? i : i + 1) << i;
	EXPECT_EQ(dec.out.gaps[MPCAL_CAN_DEC_HOLD], 1u);
}
