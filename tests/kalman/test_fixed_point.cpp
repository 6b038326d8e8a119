// mpcal/fixed_point.h: rounding, saturation reporting, exact wide products.
#include "mpcal/fixed_point.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace
{

// Exact reference for round(a * b / 2^s), ties to even, in long double where
// the product fits its 64-bit mantissa, and in __int128 where the compiler has it.
#ifdef __SIZEOF_INT128__
__int128 rne_shift(__int128 v, unsigned s)
{
	if (s == 0)
		return v;
	const __int128 q = v >> s;
	const __int128 rem = v - q * (static_cast<__int128>(1) << s); // no shift of a negative
	const __int128 half = static_cast<__int128>(1) << (s - 1);
	if (rem > half || (rem == half && (q & 1)))
		return q + 1;
	return q;
}
#endif

} // namespace

TEST(FixedPoint, RoundShiftIsNearestTiesToEven)
{
	EXPECT_EQ(mpcal_fx_rshift_round(5, 1), 2);   // 2.5 -> 2
	EXPECT_EQ(mpcal_fx_rshift_round(7, 1), 4);   // 3.5 -> 4
	EXPECT_EQ(mpcal_fx_rshift_round(-5, 1), -2); // -2.5 -> -2
	EXPECT_EQ(mpcal_fx_rshift_round(-7, 1), -4);
	EXPECT_EQ(mpcal_fx_rshift_round(6, 2), 2); // 1.5 -> 2
	EXPECT_EQ(mpcal_fx_rshift_round(-6, 2), -2);
	EXPECT_EQ(mpcal_fx_rshift_round(9, 3), 1); // 1.125 -> 1
	EXPECT_EQ(mpcal_fx_rshift_round(-9, 3), -1);
	EXPECT_EQ(mpcal_fx_rshift_round(INT64_MAX, 62), 2);
	EXPECT_EQ(mpcal_fx_rshift_round(INT64_MIN, 62), -2);
	EXPECT_EQ(mpcal_fx_rshift_round(123, 0), 123);
	// no bias: the mean rounding error over all residues of a shift is zero
	long long sum = 0;
	for (int64_t v = -4096; v < 4096; v++)
		sum += mpcal_fx_rshift_round(v, 4) * 16 - v;
	EXPECT_EQ(sum, 0);
}

TEST(FixedPoint, SaturationIsCountedAndSticky)
{
	uint32_t sat = 0;
	EXPECT_EQ(mpcal_fx_sat32(INT64_C(1) << 40, &sat), INT32_MAX);
	EXPECT_EQ(mpcal_fx_sat32(-(INT64_C(1) << 40), &sat), INT32_MIN);
	EXPECT_EQ(sat, 2u);
	EXPECT_EQ(mpcal_fx_sat32(12345, &sat), 12345);
	EXPECT_EQ(mpcal_fx_sat16(40000, &sat), INT16_MAX);
	EXPECT_EQ(mpcal_fx_sat16(-40000, &sat), INT16_MIN);
	EXPECT_EQ(sat, 4u);
	EXPECT_EQ(mpcal_fx_add64(INT64_MAX, 1, &sat), INT64_MAX);
	EXPECT_EQ(mpcal_fx_add64(INT64_MIN, -1, &sat), INT64_MIN);
	EXPECT_EQ(mpcal_fx_sub64(INT64_MIN, 1, &sat), INT64_MIN);
	EXPECT_EQ(mpcal_fx_sub64(INT64_MAX, -1, &sat), INT64_MAX);
	EXPECT_EQ(mpcal_fx_add32(INT32_MAX, 1, &sat), INT32_MAX);
	EXPECT_EQ(mpcal_fx_sub32(INT32_MIN, 1, &sat), INT32_MIN);
	EXPECT_EQ(sat, 10u);
	EXPECT_EQ(mpcal_fx_add64(-5, 3, &sat), -2);
	EXPECT_EQ(mpcal_fx_lshift_sat(-3, 4, &sat), -48);
	EXPECT_EQ(mpcal_fx_lshift_sat(INT64_C(1) << 60, 3, &sat), INT64_MAX);
	EXPECT_EQ(mpcal_fx_lshift_sat(-(INT64_C(1) << 60), 3, &sat), INT64_MIN); // fits exactly
	EXPECT_EQ(sat, 11u);
	EXPECT_EQ(mpcal_fx_lshift_sat(-(INT64_C(1) << 60) - 1, 3, &sat), INT64_MIN);
	EXPECT_EQ(mpcal_fx_clamp64(7, -5, 5, &sat), 5);
	EXPECT_EQ(sat, 13u);
	uint32_t full = UINT32_MAX;
	mpcal_fx_note_sat(&full);
	EXPECT_EQ(full, UINT32_MAX); // the counter itself never wraps
}

TEST(FixedPoint, RequantAndConversions)
{
	uint32_t sat = 0;
	EXPECT_EQ(mpcal_fx_requant(3, 4, 8, &sat), 48);
	EXPECT_EQ(mpcal_fx_requant(40, 8, 4, &sat), 2); // 2.5 -> 2
	EXPECT_EQ(mpcal_fx_from_double(1.5, 4, &sat), 24);
	EXPECT_EQ(mpcal_fx_from_double(-0.03125, 4, &sat), 0); // -0.5 -> 0 (ties to even)
	EXPECT_EQ(sat, 0u);
	EXPECT_EQ(mpcal_fx_from_double(1e30, 4, &sat), INT64_MAX);
	EXPECT_EQ(mpcal_fx_from_double(-1e30, 4, &sat), INT64_MIN);
	EXPECT_EQ(mpcal_fx_from_double(std::nan(""), 4, &sat), 0);
	EXPECT_EQ(sat, 3u);
	EXPECT_DOUBLE_EQ(mpcal_fx_to_double(24, 4), 1.5);
}

TEST(FixedPoint, DivisionRoundsAndRefusesZero)
{
	uint32_t sat = 0;
	EXPECT_EQ(mpcal_fx_div_round(7, 2, &sat), 4);
	EXPECT_EQ(mpcal_fx_div_round(-7, 2, &sat), -4);
	EXPECT_EQ(mpcal_fx_div_round(5, 3, &sat), 2);
	EXPECT_EQ(mpcal_fx_div_round(-5, -3, &sat), 2);
	EXPECT_EQ(sat, 0u);
	EXPECT_EQ(mpcal_fx_div_round(5, 0, &sat), INT64_MAX);
	EXPECT_EQ(mpcal_fx_div_round(-5, 0, &sat), INT64_MIN);
	EXPECT_EQ(mpcal_fx_div_round(INT64_MIN, -1, &sat), INT64_MAX);
	EXPECT_EQ(sat, 3u);
}

TEST(FixedPoint, Mul64x32IsExact)
{
	uint32_t sat = 0;
	EXPECT_EQ(mpcal_fx_mul64x32(INT64_C(1) << 40, 3, 20, &sat), INT64_C(3) << 20);
	EXPECT_EQ(mpcal_fx_mul64x32(3, 1, 1, &sat), 2); // 1.5 -> 2
	EXPECT_EQ(mpcal_fx_mul64x32(5, 1, 1, &sat), 2); // 2.5 -> 2
	EXPECT_EQ(mpcal_fx_mul64x32(-5, 1, 1, &sat), -2);
	EXPECT_EQ(mpcal_fx_mul64x32(-3, -1, 1, &sat), 2);
	EXPECT_EQ(mpcal_fx_mul64x32(INT64_MIN, 1, 0, &sat), INT64_MIN);
	EXPECT_EQ(sat, 0u);
	EXPECT_EQ(mpcal_fx_mul64x32(INT64_MAX, INT32_MAX, 0, &sat), INT64_MAX);
	EXPECT_EQ(mpcal_fx_mul64x32(INT64_MAX, INT32_MIN, 0, &sat), INT64_MIN);
	EXPECT_EQ(mpcal_fx_mul64x32(INT64_MIN, -1, 0, &sat), INT64_MAX);
	EXPECT_EQ(sat, 3u);
	// (2^63 - 1)(2^31 - 1) / 2^63 = 2^31 - 1 - 2.3e-10: rounds to 2^31 - 1
	EXPECT_EQ(mpcal_fx_mul64x32(INT64_MAX, INT32_MAX, 63, &sat), INT32_MAX);
	EXPECT_EQ(mpcal_fx_mul64x32(INT64_MIN, INT32_MIN, 63, &sat), INT64_C(1) << 31);
	// exactly -2^63 fits, -2^64 saturates
	EXPECT_EQ(mpcal_fx_mul64x32(INT64_C(1) << 32, INT32_MIN, 0, &sat), INT64_MIN);
	EXPECT_EQ(sat, 3u);
	EXPECT_EQ(mpcal_fx_mul64x32(INT64_C(1) << 33, INT32_MIN, 0, &sat), INT64_MIN);
	EXPECT_EQ(sat, 4u);
	EXPECT_EQ(mpcal_fx_mul32(-3, 3, 1), -4); // -4.5 -> -4
	EXPECT_EQ(mpcal_fx_mul32_sat(INT32_MAX, INT32_MAX, 0, &sat), INT32_MAX);
#ifdef __SIZEOF_INT128__
	std::mt19937_64 rng(1);
	for (int i = 0; i < 200000; i++) {
		const auto a = static_cast<int64_t>(rng()) >> (rng() % 64);
		const auto b =
		    static_cast<int32_t>(static_cast<int64_t>(rng()) >> (32 + rng() % 32));
		const unsigned s = static_cast<unsigned>(rng() % 64);
		const __int128 e = rne_shift(static_cast<__int128>(a) * b, s);
		uint32_t st = 0;
		const int64_t got = mpcal_fx_mul64x32(a, b, s, &st);
		if (e > INT64_MAX || e < INT64_MIN) {
			ASSERT_EQ(st, 1u);
			ASSERT_EQ(got, e > 0 ? INT64_MAX : INT64_MIN);
		} else {
			ASSERT_EQ(st, 0u) << a << " * " << b << " >> " << s;
			ASSERT_EQ(got, static_cast<int64_t>(e)) << a << " * " << b << " >> " << s;
		}
	}
#endif
}

TEST(FixedPoint, ProductsSaturatedToInt32AreExact)
{
	// The Kalman acceleration output: round(a * b / 2^s) straight to int32.
	uint32_t sat = 0;
	EXPECT_EQ(mpcal_fx_mul32x32_sat32(5, 1, 1, &sat), 2);   // 2.5 -> 2
	EXPECT_EQ(mpcal_fx_mul32x32_sat32(-7, 1, 1, &sat), -4); // -3.5 -> -4
	EXPECT_EQ(mpcal_fx_mul32x32_sat32(-5, 1, 1, &sat), -2);
	EXPECT_EQ(sat, 0u);
	EXPECT_EQ(mpcal_fx_mul32x32_sat32(INT32_MAX, 2, 1, &sat), INT32_MAX); // just fits
	EXPECT_EQ(mpcal_fx_mul32x32_sat32(INT32_MIN, 1, 0, &sat), INT32_MIN);
	EXPECT_EQ(sat, 0u); // the exact INT32_MIN is not a saturation
	EXPECT_EQ(mpcal_fx_mul32x32_sat32(INT32_MAX, 4, 1, &sat), INT32_MAX);
	EXPECT_EQ(mpcal_fx_mul32x32_sat32(INT32_MIN, 4, 1, &sat), INT32_MIN);
	EXPECT_EQ(sat, 2u);
	EXPECT_EQ(mpcal_fx_mul32x32_sat32(INT32_MIN, INT32_MIN, 0, &sat), INT32_MAX);
	EXPECT_EQ(sat, 3u);
	std::mt19937_64 rng(5);
	for (int i = 0; i < 300000; i++) {
		const auto a32 =
		    static_cast<int32_t>(static_cast<int64_t>(rng()) >> (32 + rng() % 32));
		const auto b =
		    static_cast<int32_t>(static_cast<int64_t>(rng()) >> (32 + rng() % 32));
		const unsigned s = static_cast<unsigned>(rng() % 63);
		uint32_t s1 = 0, s2 = 0;
		// the composition it replaces
		ASSERT_EQ(mpcal_fx_mul32x32_sat32(a32, b, s, &s1),
		          mpcal_fx_sat32(mpcal_fx_mul32(a32, b, s), &s2))
		    << a32 << " * " << b << " >> " << s;
		ASSERT_EQ(s1, s2);
	}
}

TEST(FixedPoint, Int128Arithmetic)
{
	uint32_t sat = 0;
	const struct mpcal_i128 m =
	    mpcal_i128_mul64(-INT64_C(123456789012345), INT64_C(987654321098));
	EXPECT_DOUBLE_EQ(mpcal_i128_to_double(m), -123456789012345.0 * 987654321098.0);
	const struct mpcal_i128 z = mpcal_i128_sub(m, m, &sat);
	EXPECT_EQ(z.lo, 0u);
	EXPECT_EQ(z.hi, 0);
	EXPECT_EQ(mpcal_i128_to64(mpcal_i128_from64(-42), &sat), -42);
	EXPECT_EQ(sat, 0u);
	EXPECT_EQ(mpcal_i128_to64(m, &sat), INT64_MIN);
	EXPECT_EQ(sat, 1u);
	// saturation at +-(2^127 - 1)
	const struct mpcal_i128 big = mpcal_i128_mul64(INT64_MIN, INT64_MIN); // 2^126
	struct mpcal_i128 acc = mpcal_i128_add(big, big, &sat);               // 2^127: too big
	EXPECT_EQ(sat, 2u);
	EXPECT_EQ(acc.hi, INT64_MAX);
	EXPECT_EQ(acc.lo, ~UINT64_C(0));
	acc = mpcal_i128_sub(mpcal_i128_neg(big), big, &sat);
	EXPECT_EQ(sat, 3u);
	EXPECT_TRUE(mpcal_i128_is_neg(acc));
	EXPECT_EQ(mpcal_i128_to64(mpcal_i128_rshift_round(mpcal_i128_from64(-5), 1), &sat), -2);
	EXPECT_EQ(mpcal_i128_to64(mpcal_i128_rshift_round(mpcal_i128_from64(7), 1), &sat), 4);
#ifdef __SIZEOF_INT128__
	std::mt19937_64 rng(2);
	for (int i = 0; i < 200000; i++) {
		const auto a = static_cast<int64_t>(rng()) >> (rng() % 64);
		const auto b = static_cast<int64_t>(rng()) >> (rng() % 64);
		const unsigned s = 1 + static_cast<unsigned>(rng() % 63);
		const __int128 e = static_cast<__int128>(a) * b;
		const struct mpcal_i128 p = mpcal_i128_mul64(a, b);
		ASSERT_EQ(
		    static_cast<__int128>(
		        (static_cast<unsigned __int128>(static_cast<uint64_t>(p.hi)) << 64) | p.lo),
		    e);
		const struct mpcal_i128 r = mpcal_i128_rshift_round(p, s);
		ASSERT_EQ(
		    static_cast<__int128>(
		        (static_cast<unsigned __int128>(static_cast<uint64_t>(r.hi)) << 64) | r.lo),
		    rne_shift(e, s));
		uint32_t st = 0;
		const struct mpcal_i128 sum = mpcal_i128_add(p, mpcal_i128_from64(b), &st);
		ASSERT_EQ(st, 0u);
		ASSERT_EQ(
		    static_cast<__int128>(
		        (static_cast<unsigned __int128>(static_cast<uint64_t>(sum.hi)) << 64) |
		        sum.lo),
		    e + b);
	}
#endif
}

TEST(FixedPoint, Bitlen)
{
	EXPECT_EQ(mpcal_fx_bitlen(0), 0u);
	EXPECT_EQ(mpcal_fx_bitlen(1), 1u);
	EXPECT_EQ(mpcal_fx_bitlen(255), 8u);
	EXPECT_EQ(mpcal_fx_bitlen(~UINT64_C(0)), 64u);
}

TEST(FixedPoint, PortableAndNativePathsAgree)
{
	// The portable code is what armhf runs; on 64-bit targets the native one.
	std::mt19937_64 rng(3);
	for (int i = 0; i < 300000; i++) {
		const auto a = static_cast<int64_t>(rng()) >> (rng() % 64);
		const auto b32 =
		    static_cast<int32_t>(static_cast<int64_t>(rng()) >> (32 + rng() % 32));
		const auto b = static_cast<int64_t>(rng()) >> (rng() % 64);
		const unsigned s = static_cast<unsigned>(rng() % 64);
		uint32_t s1 = 0, s2 = 0;
		ASSERT_EQ(mpcal_fx_mul64x32(a, b32, s, &s1),
		          mpcal_fx_mul64x32_portable(a, b32, s, &s2))
		    << a << " * " << b32 << " >> " << s;
		ASSERT_EQ(s1, s2);
		const struct mpcal_i128 p1 = mpcal_i128_mul64(a, b),
		                        p2 = mpcal_i128_mul64_portable(a, b);
		ASSERT_EQ(p1.lo, p2.lo);
		ASSERT_EQ(p1.hi, p2.hi);
		if (s >= 1) {
			const struct mpcal_i128 r1 = mpcal_i128_rshift_round(p1, s);
			const struct mpcal_i128 r2 = mpcal_i128_rshift_round_portable(p1, s);
			ASSERT_EQ(r1.lo, r2.lo);
			ASSERT_EQ(r1.hi, r2.hi);
		}
		// sums that may overflow: shift the product up
		struct mpcal_i128 big = p1;
		big.hi = static_cast<int64_t>(rng());
		const struct mpcal_i128 q1 = mpcal_i128_add(big, p1, &s1);
		const struct mpcal_i128 q2 = mpcal_i128_add_portable(big, p1, &s2);
		ASSERT_EQ(q1.lo, q2.lo);
		ASSERT_EQ(q1.hi, q2.hi);
		ASSERT_EQ(s1, s2);
	}
}

TEST(FixedPoint, Recip62IsExact)
{
	auto exact = [](uint64_t d) {
		const uint64_t two62 = UINT64_C(1) << 62;
		uint64_t q = two62 / d;
		if (2 * (two62 - q * d) >= d)
			q++;
		return static_cast<int64_t>(q);
	};
	for (uint64_t d : {UINT64_C(1) << 31, (UINT64_C(1) << 31) + 1, UINT64_C(3) << 30,
	                   (UINT64_C(1) << 32) - 1, UINT64_C(1) << 32, UINT64_C(0xAAAAAAAB)})
		ASSERT_EQ(mpcal_fx_recip62(d), exact(d)) << d;
	std::mt19937_64 rng(4);
	for (int i = 0; i < 1000000; i++) {
		const uint64_t d = (UINT64_C(1) << 31) + (rng() % ((UINT64_C(1) << 31) + 1));
		ASSERT_EQ(mpcal_fx_recip62(d), exact(d)) << d;
	}
}
