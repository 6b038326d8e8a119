// CAN reassembler: time arithmetic over the whole uint64 range of references
// and periods, and across the 32-bit sequence wrap. Times and periods that do
// not fit saturate and are counted; nothing overflows (the asan preset's UBSan
// aborts on a signed overflow).
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "can_stream.hpp"
#include "mpcal/can_layout.h"
#include "util.hpp"

using fmt_test::can_config;
using fmt_test::Dec;
using fmt_test::Lcg;

namespace
{

constexpr uint64_t kMax = UINT64_MAX;

// TIMEREF + EPOCH naming sequence seq at board time t_ns.
void push_reference(Dec &dec, uint32_t seq, uint64_t t_ns, bool with_epoch = true)
{
	mpcal_can_config cfg = can_config();
	mpcal_can_frame f[2];
	ASSERT_EQ(mpcal_can_pack_timeref(seq, t_ns, 0, &cfg, f, 2), 2u);
	dec.push(f[0]);
	if (with_epoch)
		dec.push(f[1]);
}

// The ACCEL and GYRO frames of a native sample (its own t_ns is not on the
// wire; the decoder derives it from the reference).
void push_sample(Dec &dec, uint32_t seq, Lcg &rng)
{
	mpcal_can_config cfg = can_config();
	mpcal_sample s = fmt_test::native_sample(seq, 0, rng);
	mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
	size_t n = mpcal_can_pack_sample(&s, &cfg, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
	for (size_t i = 0; i < n; i++)
		if (f[i].id == MPCAL_CAN_ID_ACCEL + 1 || f[i].id == MPCAL_CAN_ID_GYRO + 1)
			dec.push(f[i]);
}

} // namespace

TEST(CanDecoderTime, ReferenceAtOrAbove2To63ThenASampleBeforeIt)
{
	for (uint64_t t_ref : {1ull << 63, (1ull << 63) + 1000000ull, kMax - 4000000ull}) {
		SCOPED_TRACE(t_ref);
		Lcg rng(3);
		Dec dec(can_config(), 5000000);
		push_reference(dec, 100, t_ref);
		push_sample(dec, 99, rng);
		push_sample(dec, 100, rng);
		push_sample(dec, 101, rng);
		dec.flush();
		ASSERT_EQ(dec.out.samples.size(), 3u);
		EXPECT_EQ(dec.out.samples[0].t_ns, t_ref - 5000000ull);
		EXPECT_EQ(dec.out.samples[1].t_ns, t_ref);
		if (t_ref <= kMax - 5000000ull)
			EXPECT_EQ(dec.out.samples[2].t_ns, t_ref + 5000000ull);
		else
			EXPECT_EQ(dec.out.samples[2].t_ns, kMax);
		EXPECT_EQ(dec.stats().time_saturated, t_ref <= kMax - 5000000ull ? 0u : 1u);
	}
}

TEST(CanDecoderTime, TimesBeyondTheRangeSaturateAndAreCounted)
{
	Lcg rng(4);
	Dec low(can_config(), 5000000);
	push_reference(low, 10, 1000);
	push_sample(low, 9, rng); // 4999000 ns before 0
	push_sample(low, 10, rng);
	low.flush();
	ASSERT_EQ(low.out.samples.size(), 2u);
	EXPECT_EQ(low.out.samples[0].t_ns, 0u);
	EXPECT_EQ(low.out.samples[1].t_ns, 1000u);
	EXPECT_EQ(low.stats().time_saturated, 1u);

	Dec high(can_config(), 5000000);
	push_reference(high, 10, kMax - 1000);
	push_sample(high, 10, rng);
	push_sample(high, 11, rng);
	high.flush();
	ASSERT_EQ(high.out.samples.size(), 2u);
	EXPECT_EQ(high.out.samples[0].t_ns, kMax - 1000);
	EXPECT_EQ(high.out.samples[1].t_ns, kMax);
	EXPECT_EQ(high.stats().time_saturated, 1u);
}

#ifdef __SIZEOF_INT128__
TEST(CanDecoderTime, EveryReferencePeriodAndDistanceAgainstWideArithmetic)
{
	using u128 = unsigned __int128;
	const uint64_t refs[] = {
	    0,         1,          (1ull << 32) - 1, 1ull << 32,          1ull << 62,
	    kMax >> 1, 1ull << 63, (1ull << 63) + 1, kMax - (1ull << 32), kMax - 1,
	    kMax};
	const uint64_t periods[] = {1,
	                            3,
	                            4882812,
	                            5000000,
	                            (1ull << 32) + 7,
	                            1ull << 47,
	                            (1ull << 48) - 1,
	                            1ull << 48,
	                            1ull << 63,
	                            kMax};
	const int32_t dists[] = {-127, -3, -1, 0, 1, 2, 126};
	const uint32_t ref_seqs[] = {100, 0xFFFFFFFFu, 0xFFFFFFC0u, 5};
	Lcg rng(9);
	for (uint32_t ref_seq : ref_seqs)
		for (uint64_t t_ref : refs)
			for (uint64_t period : periods)
				for (int32_t k : dists) {
					SCOPED_TRACE(testing::Message()
					             << "seq " << ref_seq << " ref " << t_ref
					             << " period " << period << " k " << k);
					Dec dec(can_config(), period);
					push_reference(dec, ref_seq, t_ref);
					uint32_t seq = ref_seq + static_cast<uint32_t>(k);
					push_sample(dec, seq, rng);
					dec.flush();
					ASSERT_EQ(dec.out.samples.size(), 1u);
					EXPECT_EQ(dec.out.samples[0].seq, seq);
					// the period in ns * 2^16, saturated; the offset rounded
					// half away from zero; the time saturated to the uint64
					// range
					u128 p = static_cast<u128>(period) << 16;
					bool period_sat = p > kMax;
					if (period_sat)
						p = kMax;
					u128 n = static_cast<u128>(k < 0 ? -k : k);
					u128 off = (n * p + 0x8000u) >> 16;
					u128 t = static_cast<u128>(t_ref);
					bool time_sat = k < 0 ? off > t : t + off > kMax;
					uint64_t want =
					    time_sat
					        ? (k < 0 ? 0 : kMax)
					        : static_cast<uint64_t>(k < 0 ? t - off : t + off);
					EXPECT_EQ(dec.out.samples[0].t_ns, want);
					EXPECT_EQ(dec.stats().time_saturated,
					          (period_sat ? 1u : 0u) + (time_sat ? 1u : 0u));
				}
}
#endif

TEST(CanDecoderTime, PeriodMeasuredOverDaysBetweenReferences)
{
	// 2^42 ns (73 min) per sample, references 256 samples (2^50 ns) apart: the
	// measured period is exact, however far the references lie apart.
	const uint64_t period = 1ull << 42, t0 = 1ull << 62;
	Lcg rng(5);
	Dec dec(can_config(), period);
	push_reference(dec, 0, t0);
	for (uint32_t s = 0; s < 256; s++)
		push_sample(dec, s, rng);
	push_reference(dec, 256, t0 + 256 * period);
	for (uint32_t s = 256; s < 300; s++)
		push_sample(dec, s, rng);
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), 300u);
	for (uint32_t s = 0; s < 300; s++)
		ASSERT_EQ(dec.out.samples[s].t_ns, t0 + s * period) << s;
	EXPECT_EQ(dec.stats().timerefs, 2u);
	EXPECT_EQ(dec.stats().bad_refs, 0u);
	EXPECT_EQ(dec.stats().time_saturated, 0u);
	EXPECT_EQ(dec.d->period_ns_q16, period << 16);

	// 2^49 ns over 2 samples: 2^48 ns per sample saturates the period.
	Dec far(can_config(), (1ull << 48) - 1);
	push_reference(far, 0, 0);
	push_sample(far, 0, rng);
	push_sample(far, 1, rng);
	push_reference(far, 2, 1ull << 49);
	push_sample(far, 2, rng);
	push_sample(far, 3, rng);
	far.flush();
	ASSERT_EQ(far.out.samples.size(), 4u);
	EXPECT_EQ(far.stats().timerefs, 2u);
	EXPECT_EQ(far.d->period_ns_q16, kMax);
	EXPECT_EQ(far.stats().time_saturated, 1u);
	EXPECT_EQ(far.out.samples[3].t_ns, (1ull << 49) + (1ull << 48)); // rounded
}

TEST(CanDecoderTime, LostEpochPageBridgedNearTheTopOfTheRange)
{
	// The EPOCH page of the second reference is lost: its high 32 time bits
	// follow from the first one, also where the next 2^32 would not fit.
	const uint64_t t0 = kMax - (1ull << 30);
	Lcg rng(6);
	Dec dec(can_config(), 5000000);
	push_reference(dec, 1000, t0);
	for (uint32_t s = 1000; s < 1100; s++)
		push_sample(dec, s, rng);
	push_reference(dec, 1100, t0 + 100 * 5000000ull, false);
	for (uint32_t s = 1100; s < 1110; s++)
		push_sample(dec, s, rng);
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), 110u);
	for (uint32_t i = 0; i < 110; i++)
		ASSERT_EQ(dec.out.samples[i].t_ns, t0 + i * 5000000ull) << i;
	EXPECT_EQ(dec.stats().timerefs, 2u);
	EXPECT_EQ(dec.stats().bad_refs, 0u);
	EXPECT_EQ(dec.stats().time_saturated, 0u);
}
