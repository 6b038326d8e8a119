/* Saturating, round-to-nearest fixed-point helpers shared by the firmware
 * (calibration of raw words, the fixed-point Kalman filter) and their tests.
 *
 * Conventions
 * - A value "in Qn" is the integer round(x * 2^n). Formats are named by their
 *   fractional bits only; the integer range is whatever the container holds.
 * - Every product is formed exactly (int64 for 32x32, a 96-bit split for 64x32)
 *   and every right shift rounds to nearest, ties to even, so the rounding error
 *   is symmetric and has zero mean even for inputs that hit exact ties (plain `>>`
 *   truncates and biases integrating states by -0.5 LSB per operation).
 * - Rounding: one implementation per rounding mode. Ties to even
 *   (mpcal_fx_rshift_round; mpcal_fx_rshift_round62 is the same rounding for a
 *   caller that has bounded |v| < 2^62) is the rule: the calibration and the
 *   Kalman filter, whose results are summed and integrated. The one exception is
 *   mpcal_fx_rshift_round_half_up, used by adisd's 200 Hz resampler for its Q30
 *   interpolation sums: a tie needs the 30 fraction bits of a sum of four
 *   weight x value products to be exactly one half (about one sum in 2^30),
 *   its output is not integrated by the firmware, and rounding it differently
 *   would change the stream adisd has always produced; half up is one add and
 *   one shift there.
 * - Results that do not fit their container are clamped to its limit and the
 *   caller's saturation counter `*sat` is incremented. The counter is sticky: it
 *   is only ever incremented (saturating at UINT32_MAX itself), so a caller can
 *   run a whole block of arithmetic and check once. `sat` may not be NULL.
 * - No signed overflow, no left shift of negative values, no division by zero
 *   (undefined behaviour in C). Right shifts of negative values are
 *   implementation-defined in C11; the static assertion below refuses a compiler
 *   that does not shift arithmetically.
 * - No __int128: the armhf (32-bit) build has none.
 */
#ifndef MPCAL_FIXED_POINT_H
#define MPCAL_FIXED_POINT_H

#include <math.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#ifdef __cplusplus
static_assert((-8 >> 1) == -4, "mpcal fixed point needs arithmetic right shift of signed values");
#else
_Static_assert((-8 >> 1) == -4, "mpcal fixed point needs arithmetic right shift of signed values");
#endif

/* Sticky saturation report: count one more saturation event. */
static inline void mpcal_fx_note_sat(uint32_t *sat)
{
	if (*sat != UINT32_MAX)
		(*sat)++;
}

/* --- Saturating casts ----------------------------------------------------- */

static inline int32_t mpcal_fx_sat32(int64_t v, uint32_t *sat)
{
	if (v > INT32_MAX) {
		mpcal_fx_note_sat(sat);
		return INT32_MAX;
	}
	if (v < INT32_MIN) {
		mpcal_fx_note_sat(sat);
		return INT32_MIN;
	}
	return (int32_t)v;
}

static inline int16_t mpcal_fx_sat16(int64_t v, uint32_t *sat)
{
	if (v > INT16_MAX) {
		mpcal_fx_note_sat(sat);
		return INT16_MAX;
	}
	if (v < INT16_MIN) {
		mpcal_fx_note_sat(sat);
		return INT16_MIN;
	}
	return (int16_t)v;
}

/* Clamp to [lo, hi] (lo <= hi), counting a saturation when clamped. Used for
 * documented range limits that are narrower than the container. */
static inline int64_t mpcal_fx_clamp64(int64_t v, int64_t lo, int64_t hi, uint32_t *sat)
{
	if (v > hi) {
		mpcal_fx_note_sat(sat);
		return hi;
	}
	if (v < lo) {
		mpcal_fx_note_sat(sat);
		return lo;
	}
	return v;
}

/* --- Saturating add / subtract ------------------------------------------- */

static inline int64_t mpcal_fx_add64(int64_t a, int64_t b, uint32_t *sat)
{
#if defined(__GNUC__) || defined(__clang__)
	/* one add and a branch on the overflow flag; the sum overflows only
	 * towards the sign of b */
	int64_t r;
	if (__builtin_add_overflow(a, b, &r)) {
		mpcal_fx_note_sat(sat);
		return b > 0 ? INT64_MAX : INT64_MIN;
	}
	return r;
#else
	if (b > 0 && a > INT64_MAX - b) {
		mpcal_fx_note_sat(sat);
		return INT64_MAX;
	}
	if (b < 0 && a < INT64_MIN - b) {
		mpcal_fx_note_sat(sat);
		return INT64_MIN;
	}
	return a + b;
#endif
}

static inline int64_t mpcal_fx_sub64(int64_t a, int64_t b, uint32_t *sat)
{
	if (b < 0 && a > INT64_MAX + b) {
		mpcal_fx_note_sat(sat);
		return INT64_MAX;
	}
	if (b > 0 && a < INT64_MIN + b) {
		mpcal_fx_note_sat(sat);
		return INT64_MIN;
	}
	return a - b;
}

static inline int32_t mpcal_fx_add32(int32_t a, int32_t b, uint32_t *sat)
{
	return mpcal_fx_sat32((int64_t)a + (int64_t)b, sat);
}

static inline int32_t mpcal_fx_sub32(int32_t a, int32_t b, uint32_t *sat)
{
	return mpcal_fx_sat32((int64_t)a - (int64_t)b, sat);
}

/* --- Shifts ----------------------------------------------------------------- */

/* round(v / 2^s), ties to even, for 0 <= s <= 62. Never overflows: the
 * quotient is at most INT64_MAX >> s, so adding one cannot wrap. */
static inline int64_t mpcal_fx_rshift_round(int64_t v, unsigned s)
{
	if (s == 0)
		return v;
	const int64_t q = v >> s; /* floor */
	const uint64_t rem = (uint64_t)v & ((UINT64_C(1) << s) - 1u);
	const uint64_t half = UINT64_C(1) << (s - 1u);
	if (rem > half || (rem == half && (q & 1)))
		return q + 1;
	return q;
}

/* round(v / 2^s), ties towards +infinity ("half up"), for 1 <= s <= 62 and
 * v + 2^(s-1) <= INT64_MAX. Only for the resampler (see "Rounding" above). */
static inline int64_t mpcal_fx_rshift_round_half_up(int64_t v, unsigned s)
{
	return (v + (INT64_C(1) << (s - 1u))) >> s;
}

/* The same for |v| < 2^62 and 1 <= s <= 62 (the caller has bounded v): adding
 * half - 1 plus the parity bit of the quotient turns the floor shift into
 * round to nearest, ties to even, with no compare. */
static inline int64_t mpcal_fx_rshift_round62(int64_t v, unsigned s)
{
	const int64_t half_m1 = (INT64_C(1) << (s - 1u)) - 1;
	return (v + half_m1 + ((v >> s) & 1)) >> s;
}

/* v * 2^s, saturating, for 0 <= s <= 62 (defined for negative v, unlike <<). */
static inline int64_t mpcal_fx_lshift_sat(int64_t v, unsigned s, uint32_t *sat)
{
	const int64_t lim = INT64_MAX >> s;
	if (v > lim) {
		mpcal_fx_note_sat(sat);
		return INT64_MAX;
	}
	if (v < -lim - 1) {
		mpcal_fx_note_sat(sat);
		return INT64_MIN;
	}
	return v * ((int64_t)1 << s);
}

/* round(v * 2^sh) for -62 <= sh <= 62: a rounding right shift for sh < 0,
 * a saturating left shift for sh > 0. */
static inline int64_t mpcal_fx_shift(int64_t v, int sh, uint32_t *sat)
{
	if (sh >= 0)
		return mpcal_fx_lshift_sat(v, (unsigned)sh, sat);
	return mpcal_fx_rshift_round(v, (unsigned)(-sh));
}

/* Change the number of fractional bits from `from` to `to` (each 0..62). */
static inline int64_t mpcal_fx_requant(int64_t v, unsigned from, unsigned to, uint32_t *sat)
{
	if (to >= from)
		return mpcal_fx_lshift_sat(v, to - from, sat);
	return mpcal_fx_rshift_round(v, from - to);
}

/* --- Multiplication ------------------------------------------------------- */

/* round(a * b / 2^s) for 32-bit factors, 0 <= s <= 62: the int64 product is
 * exact (|a*b| <= 2^62), only the shift rounds. */
static inline int64_t mpcal_fx_mul32(int32_t a, int32_t b, unsigned s)
{
	return mpcal_fx_rshift_round((int64_t)a * (int64_t)b, s);
}

/* The same, saturated to int32. */
static inline int32_t mpcal_fx_mul32_sat(int32_t a, int32_t b, unsigned s, uint32_t *sat)
{
	return mpcal_fx_sat32(mpcal_fx_mul32(a, b, s), sat);
}

/* round(a * b / 2^s), ties to even, for a 64-bit and a 32-bit factor and
 * 0 <= s <= 63, saturated to int64. The 95-bit product is formed exactly from
 * two 32x32 partial products of the magnitudes (sign-magnitude rounding with
 * ties to even is the same as two's complement ties to even). */
static inline int64_t mpcal_fx_mul64x32_portable(int64_t a, int32_t b, unsigned s, uint32_t *sat)
{
	const int neg = (a < 0) != (b < 0);
	const uint64_t ma = a < 0 ? (uint64_t)0 - (uint64_t)a : (uint64_t)a;
	const uint64_t mb = b < 0 ? (uint64_t)0 - (uint64_t)(int64_t)b : (uint64_t)b;
	/* ma < 2^64, mb <= 2^31: hi < 2^63, lo < 2^63 */
	const uint64_t hi = (ma >> 32) * mb;
	const uint64_t lo = (ma & 0xffffffffu) * mb;
	/* product = H * 2^32 + L with 0 <= L < 2^32; H < 2^63 + 2^31 cannot wrap */
	const uint64_t h = hi + (lo >> 32);
	const uint64_t l = lo & 0xffffffffu;
	uint64_t q, rem, half;
	if (s >= 32) {
		const unsigned t = s - 32u; /* 0..31 */
		q = h >> t;
		/* the remainder has s <= 63 bits: (h mod 2^t) * 2^32 + l */
		rem = ((h & ((UINT64_C(1) << t) - 1u)) << 32) | l;
		half = UINT64_C(1) << (s - 1u);
	} else {
		const unsigned t = 32u - s; /* 1..32 */
		if (h >> (64u - t)) {       /* q >= 2^64: does not fit */
			mpcal_fx_note_sat(sat);
			return neg ? INT64_MIN : INT64_MAX;
		}
		q = (h << t) | (l >> s);
		if (s == 0) {
			rem = 0;
			half = 1;
		} else {
			rem = l & ((UINT64_C(1) << s) - 1u);
			half = UINT64_C(1) << (s - 1u);
		}
	}
	if (rem > half || (rem == half && (q & 1u))) {
		if (q == ~UINT64_C(0)) {
			mpcal_fx_note_sat(sat);
			return neg ? INT64_MIN : INT64_MAX;
		}
		q++;
	}
	if (neg) {
		if (q > (uint64_t)INT64_MAX + 1u) {
			mpcal_fx_note_sat(sat);
			return INT64_MIN;
		}
		return q == (uint64_t)INT64_MAX + 1u ? INT64_MIN : -(int64_t)q;
	}
	if (q > (uint64_t)INT64_MAX) {
		mpcal_fx_note_sat(sat);
		return INT64_MAX;
	}
	return (int64_t)q;
}

/* --- Division ------------------------------------------------------------- */

/* round(num / den), ties away from zero, den != 0. A zero denominator
 * saturates towards the sign of num (0 / 0 gives 0) and is counted. */
static inline int64_t mpcal_fx_div_round(int64_t num, int64_t den, uint32_t *sat)
{
	if (den == 0) {
		mpcal_fx_note_sat(sat);
		return num > 0 ? INT64_MAX : (num < 0 ? INT64_MIN : 0);
	}
	if (num == INT64_MIN && den == -1) {
		mpcal_fx_note_sat(sat);
		return INT64_MAX;
	}
	const uint64_t un = num < 0 ? (uint64_t)0 - (uint64_t)num : (uint64_t)num;
	const uint64_t ud = den < 0 ? (uint64_t)0 - (uint64_t)den : (uint64_t)den;
	uint64_t q = un / ud;
	const uint64_t r = un % ud;
	if (r >= ud - r) /* r >= ud / 2 without overflow */
		q++;
	if ((num < 0) != (den < 0))
		return q > (uint64_t)INT64_MAX ? INT64_MIN : -(int64_t)q;
	return q > (uint64_t)INT64_MAX ? INT64_MAX : (int64_t)q;
}

/* round(2^62 / d), halves up, for 2^31 <= d <= 2^32 (a normalised divisor):
 * the reciprocal in [2^30, 2^31]. 64-bit targets divide; 32-bit ones (armhf,
 * where a 64-bit division is a ~700-instruction libgcc call) refine a 32-bit
 * division by one Newton step and correct the last units exactly, so both
 * give the same result. */
static inline int64_t mpcal_fx_recip62(uint64_t d)
{
	const uint64_t two62 = UINT64_C(1) << 62;
#if UINTPTR_MAX > 0xffffffffu
	uint64_t q = two62 / d;
	uint64_t r = two62 - q * d;
#else
	if (d >= (UINT64_C(1) << 32))
		return INT64_C(1) << 30;
	/* 2^46 / (d >> 16): 2^-15 relative */
	uint64_t q = (uint64_t)(0x80000000u / (uint32_t)(d >> 16)) << 15;
	/* one Newton step on e = 2^62 - q d (|e| < 2^49), to ~2^-28 */
	int64_t e = (int64_t)(two62 - q * d);
	q = (uint64_t)((int64_t)q + (((int64_t)q * (e >> 20)) >> 42));
	/* exact: at most a few units off; the loops are bounded regardless */
	int64_t rs = (int64_t)(two62 - q * d);
	for (int i = 0; i < 64 && rs < 0; i++) {
		q--;
		rs += (int64_t)d;
	}
	for (int i = 0; i < 64 && rs >= (int64_t)d; i++) {
		q++;
		rs -= (int64_t)d;
	}
	uint64_t r = (uint64_t)rs;
#endif
	if (2u * r >= d)
		q++;
	return (int64_t)q;
}

/* Number of significant bits of a value (0 for 0). */
static inline unsigned mpcal_fx_bitlen(uint64_t v)
{
#if defined(__GNUC__) || defined(__clang__)
	return v ? 64u - (unsigned)__builtin_clzll(v) : 0u;
#else
	unsigned n = 0;
	while (v) {
		v >>= 1;
		n++;
	}
	return n;
#endif
}

/* --- 128-bit integers (for accumulators that outgrow int64) ------------- */

/* hi * 2^64 + lo, two's complement. */
struct mpcal_i128 {
	uint64_t lo;
	int64_t hi;
};

static inline struct mpcal_i128 mpcal_i128_from64(int64_t v)
{
	struct mpcal_i128 r;
	r.lo = (uint64_t)v;
	r.hi = v < 0 ? -1 : 0;
	return r;
}

/* Saturating to +-(2^127 - 1) (the negative limit is -2^127 + 1 so that
 * negation is always defined). */
static inline struct mpcal_i128 mpcal_i128_max(int neg)
{
	struct mpcal_i128 r;
	r.hi = neg ? INT64_MIN : INT64_MAX;
	r.lo = neg ? 1u : ~UINT64_C(0);
	return r;
}

static inline struct mpcal_i128 mpcal_i128_add_portable(struct mpcal_i128 a, struct mpcal_i128 b,
                                                        uint32_t *sat)
{
	struct mpcal_i128 r;
	r.lo = a.lo + b.lo;
	const uint64_t carry = r.lo < a.lo;
	const uint64_t uh = (uint64_t)a.hi + (uint64_t)b.hi + carry;
	const int sa = a.hi < 0, sb = b.hi < 0, sr = (uh >> 63) != 0;
	if (sa == sb && sr != sa) {
		mpcal_fx_note_sat(sat);
		return mpcal_i128_max(sa);
	}
	r.hi = (int64_t)uh; /* two's complement conversion (GCC, Clang: modulo) */
	if (r.hi == INT64_MIN && r.lo == 0) {
		mpcal_fx_note_sat(sat);
		return mpcal_i128_max(1);
	}
	return r;
}

static inline struct mpcal_i128 mpcal_i128_neg(struct mpcal_i128 a)
{
	struct mpcal_i128 r;
	r.lo = ~a.lo + 1u;
	r.hi = (int64_t)(~(uint64_t)a.hi + (r.lo == 0 ? 1u : 0u));
	return r;
}

static inline int mpcal_i128_is_neg(struct mpcal_i128 a)
{
	return a.hi < 0;
}

/* Exact a * b (|product| < 2^126). */
static inline struct mpcal_i128 mpcal_i128_mul64_portable(int64_t a, int64_t b)
{
	const int neg = (a < 0) != (b < 0);
	const uint64_t ma = a < 0 ? (uint64_t)0 - (uint64_t)a : (uint64_t)a;
	const uint64_t mb = b < 0 ? (uint64_t)0 - (uint64_t)b : (uint64_t)b;
	const uint64_t a0 = ma & 0xffffffffu, a1 = ma >> 32;
	const uint64_t b0 = mb & 0xffffffffu, b1 = mb >> 32;
	const uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
	/* middle column: at most 3 * (2^32 - 1) fits easily in 64 bits */
	const uint64_t mid = (p00 >> 32) + (p01 & 0xffffffffu) + (p10 & 0xffffffffu);
	struct mpcal_i128 r;
	r.lo = (mid << 32) | (p00 & 0xffffffffu);
	r.hi = (int64_t)(p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32));
	return neg ? mpcal_i128_neg(r) : r;
}

/* round(a / 2^s), ties to even, 1 <= s <= 63. */
static inline struct mpcal_i128 mpcal_i128_rshift_round_portable(struct mpcal_i128 a, unsigned s)
{
	const uint64_t rem = a.lo & ((UINT64_C(1) << s) - 1u);
	const uint64_t half = UINT64_C(1) << (s - 1u);
	struct mpcal_i128 q;
	q.lo = (a.lo >> s) | ((uint64_t)a.hi << (64u - s));
	q.hi = a.hi >> s;
	if (rem > half || (rem == half && (q.lo & 1u))) {
		q.lo++;
		if (q.lo == 0)
			q.hi++; /* cannot overflow: |q| <= 2^127 / 2 */
	}
	return q;
}

/* Saturating conversion to int64. */
static inline int64_t mpcal_i128_to64(struct mpcal_i128 a, uint32_t *sat)
{
	const int64_t lo_signed = (int64_t)a.lo;
	if ((a.hi == 0 && lo_signed >= 0) || (a.hi == -1 && lo_signed < 0))
		return lo_signed;
	mpcal_fx_note_sat(sat);
	return a.hi < 0 ? INT64_MIN : INT64_MAX;
}

static inline double mpcal_i128_to_double(struct mpcal_i128 a)
{
	/* hi * 2^64 + lo; both parts convert exactly enough (53-bit result) */
	return ldexp((double)a.hi, 64) + (double)a.lo;
}

/* --- Native fast paths --------------------------------------------------- */
/* Where the compiler has a 128-bit integer (x86-64, aarch64; not armhf), the
 * same operations with the same results (tested against the portable ones):
 * the wide products are then one or two multiply instructions. */
#if defined(__SIZEOF_INT128__) && !defined(MPCAL_FX_PORTABLE)
#define MPCAL_FX_NATIVE_I128 1
__extension__ typedef __int128 mpcal_fx_n128;
__extension__ typedef unsigned __int128 mpcal_fx_u128;

static inline mpcal_fx_n128 mpcal_i128_to_native(struct mpcal_i128 a)
{
	return (mpcal_fx_n128)(((mpcal_fx_u128)(uint64_t)a.hi << 64) | a.lo);
}

static inline struct mpcal_i128 mpcal_i128_from_native(mpcal_fx_n128 v)
{
	struct mpcal_i128 r;
	r.lo = (uint64_t)v;
	r.hi = (int64_t)(v >> 64);
	return r;
}

/* round(v / 2^s), ties to even, 1 <= s <= 126, |v| < 2^126: adding
 * half - 1 plus the parity bit of the quotient makes the floor shift round
 * to nearest with ties to even, without a remainder compare. */
static inline mpcal_fx_n128 mpcal_fx_n128_rshift_round(mpcal_fx_n128 v, unsigned s)
{
	const mpcal_fx_n128 half_m1 = ((mpcal_fx_n128)1 << (s - 1u)) - 1;
	return (v + half_m1 + ((v >> s) & 1)) >> s;
}

static inline int64_t mpcal_fx_mul64x32(int64_t a, int32_t b, unsigned s, uint32_t *sat)
{
	mpcal_fx_n128 p = (mpcal_fx_n128)a * b;
	if (s)
		p = mpcal_fx_n128_rshift_round(p, s);
	if (p > INT64_MAX) {
		mpcal_fx_note_sat(sat);
		return INT64_MAX;
	}
	if (p < INT64_MIN) {
		mpcal_fx_note_sat(sat);
		return INT64_MIN;
	}
	return (int64_t)p;
}

static inline struct mpcal_i128 mpcal_i128_add(struct mpcal_i128 a, struct mpcal_i128 b,
                                               uint32_t *sat)
{
	mpcal_fx_n128 r;
	if (__builtin_add_overflow(mpcal_i128_to_native(a), mpcal_i128_to_native(b), &r)) {
		mpcal_fx_note_sat(sat);
		return mpcal_i128_max(a.hi < 0);
	}
	const struct mpcal_i128 o = mpcal_i128_from_native(r);
	if (o.hi == INT64_MIN && o.lo == 0) {
		mpcal_fx_note_sat(sat);
		return mpcal_i128_max(1);
	}
	return o;
}

static inline struct mpcal_i128 mpcal_i128_mul64(int64_t a, int64_t b)
{
	return mpcal_i128_from_native((mpcal_fx_n128)a * b);
}

static inline struct mpcal_i128 mpcal_i128_rshift_round(struct mpcal_i128 a, unsigned s)
{
	if (s < 64u) /* in words: no 128-bit shift (the Kalman products shift by <= 62) */
		return mpcal_i128_rshift_round_portable(a, s);
	return mpcal_i128_from_native(mpcal_fx_n128_rshift_round(mpcal_i128_to_native(a), s));
}
#else
static inline int64_t mpcal_fx_mul64x32(int64_t a, int32_t b, unsigned s, uint32_t *sat)
{
	return mpcal_fx_mul64x32_portable(a, b, s, sat);
}
static inline struct mpcal_i128 mpcal_i128_add(struct mpcal_i128 a, struct mpcal_i128 b,
                                               uint32_t *sat)
{
	return mpcal_i128_add_portable(a, b, sat);
}
static inline struct mpcal_i128 mpcal_i128_mul64(int64_t a, int64_t b)
{
	return mpcal_i128_mul64_portable(a, b);
}
static inline struct mpcal_i128 mpcal_i128_rshift_round(struct mpcal_i128 a, unsigned s)
{
	return mpcal_i128_rshift_round_portable(a, s);
}
#endif

/* sat32(round(a * b / 2^s)), ties to even, 0 <= s <= 62: the same result as
 * mpcal_fx_sat32(mpcal_fx_mul32(a, b, s)), one saturation counted, with the
 * cheap rounding shift (the exact product is at most 2^62 in magnitude). */
static inline int32_t mpcal_fx_mul32x32_sat32(int32_t a, int32_t b, unsigned s, uint32_t *sat)
{
	const int64_t p = (int64_t)a * b;
	return mpcal_fx_sat32(s ? mpcal_fx_rshift_round62(p, s) : p, sat);
}

/* a + b for operands the caller has bounded (|a|, |b| < 2^126): no overflow
 * is possible, so no check. */
static inline struct mpcal_i128 mpcal_i128_add_bounded(struct mpcal_i128 a, struct mpcal_i128 b)
{
#ifdef MPCAL_FX_NATIVE_I128
	return mpcal_i128_from_native(mpcal_i128_to_native(a) + mpcal_i128_to_native(b));
#else
	struct mpcal_i128 r;
	r.lo = a.lo + b.lo;
	r.hi = (int64_t)((uint64_t)a.hi + (uint64_t)b.hi + (r.lo < a.lo ? 1u : 0u));
	return r;
#endif
}

static inline struct mpcal_i128 mpcal_i128_add64(struct mpcal_i128 a, int64_t b, uint32_t *sat)
{
	return mpcal_i128_add(a, mpcal_i128_from64(b), sat);
}

static inline struct mpcal_i128 mpcal_i128_sub(struct mpcal_i128 a, struct mpcal_i128 b,
                                               uint32_t *sat)
{
	return mpcal_i128_add(a, mpcal_i128_neg(b), sat);
}

/* v >= 0 as m * 2^e with 0 <= m < 2^31 (31 significant bits, rounded to
 * nearest): lets a 64-bit factor that is shared by many products be applied
 * with 32x32 -> 64-bit multiplications. */
static inline int32_t mpcal_fx_mant31(int64_t v, unsigned *e)
{
	const uint64_t u = (uint64_t)v;
	/* u | 1 has the bit length of u except for u = 0, which returns 0 below
	 * either way: no zero test */
	const unsigned nb = mpcal_fx_bitlen(u | 1u);
	if (nb <= 31u) {
		*e = 0;
		return (int32_t)v;
	}
	unsigned sh = nb - 31u;
	/* round to nearest, ties to even, in unsigned arithmetic (no overflow) */
	uint64_t m = (u + ((UINT64_C(1) << (sh - 1u)) - 1u) + ((u >> sh) & 1u)) >> sh;
	if (m > (uint64_t)INT32_MAX) { /* rounded up to 2^31 */
		m >>= 1;
		sh++;
	}
	*e = sh;
	return (int32_t)m;
}

/* --- Conversion at start-up (not for the sample loop: uses libm) --------- */

/* round(x * 2^frac) as int64, saturating (NaN counts and gives 0). */
static inline int64_t mpcal_fx_from_double(double x, unsigned frac, uint32_t *sat)
{
	const double v = ldexp(x, (int)frac);
	if (v != v) {
		mpcal_fx_note_sat(sat);
		return 0;
	}
	/* 2^63 is exactly representable; anything >= it does not fit */
	if (v >= 9223372036854775808.0) {
		mpcal_fx_note_sat(sat);
		return INT64_MAX;
	}
	if (v < -9223372036854775808.0) {
		mpcal_fx_note_sat(sat);
		return INT64_MIN;
	}
	const double r = nearbyint(v); /* current rounding mode: to nearest, ties to even */
	if (r >= 9223372036854775808.0)
		return INT64_MAX;
	return (int64_t)r;
}

static inline double mpcal_fx_to_double(int64_t v, unsigned frac)
{
	return ldexp((double)v, -(int)frac);
}

#ifdef __cplusplus
}
#endif

#endif
