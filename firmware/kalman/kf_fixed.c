/* Fixed-point static-case Kalman filter (paper eq. 13-15); units, Q formats
 * and range limits in mpcal/kf_fixed.h and README.md.
 *
 * Structure used (README.md, "Why the acceleration column is enough"):
 * - R and Q are the same on the three axes, so the 3x3 covariance and the gain
 *   are shared and propagated once per sample.
 * - With H = [0 0 1] the column (P_pa, P_va, P_aa) obeys a closed recursion
 *   and alone gives the gain. Its update is P+_ia = P-_ia * r / S (the Joseph
 *   form for this H), a product of positive numbers, so P_aa stays > 0 whatever
 *   the rounding.
 * - The velocity/position block grows without bound (P_vv ~ t, P_pp ~ t^3), is
 *   kept in 128-bit integers in the same Q12 as the column, so every addition
 *   of the prediction is exact and only the products w w^T / S round.
 */
#include "mpcal/kf_fixed.h"

#include <math.h>
#include <string.h>

#include "mpcal/adis16350_regs.h"
#include "mpcal/physics.h"

#define UG_PER_G    1e6
#define MPS2_PER_UG (MPCAL_STANDARD_GRAVITY_MPS2 * 1e-6)

void kf_design_default(struct kf_design *d, double dt_s)
{
	d->dt_s = dt_s;
	d->noise_density_g_rthz = ADIS_ACCEL_NOISE_DENSITY_G_RTHZ;
	d->noise_bandwidth_hz = ADIS_ANALOG_BW_HZ; /* matches the 35 mg rms output noise */
	d->accel_rw_g2_per_s = ADIS_ACCEL_BIAS_STABILITY_G * ADIS_ACCEL_BIAS_STABILITY_G / 100.0;
	d->sigma0_pos_m = 1e-3;
	d->sigma0_vel_mps = 1e-3;
	d->sigma0_acc_g = 1.0;
	d->gravity_rest_s = 0.0;
}

static int to_q(double x, unsigned frac, int64_t *out)
{
	uint32_t sat = 0;
	if (!isfinite(x))
		return -1;
	*out = mpcal_fx_from_double(x, frac, &sat);
	return sat ? -1 : 0;
}

/* factor f > 0 as round(f * 2^sh) with a 31-bit mantissa */
static int to_mul_shift(double f, int32_t *mul, uint8_t *shift)
{
	int e;
	if (!isfinite(f) || f <= 0.0)
		return -1;
	(void)frexp(f, &e); /* f = m * 2^e, 0.5 <= m < 1 */
	int sh = 31 - e;
	if (sh < 0 || sh > 62)
		return -1;
	double m = nearbyint(ldexp(f, sh));
	if (m >= 2147483648.0) {
		sh--;
		m = nearbyint(ldexp(f, sh));
	}
	*mul = (int32_t)m;
	*shift = (uint8_t)sh;
	return 0;
}

/* factor f > 0 as round(f / 2^pre * 2^(64 + sh)) with a 62-bit mantissa in
 * [2^61, 2^62]; pre makes f / 2^pre < 1/4 so that the mantissa needs sh >= 0 */
static int to_mul_hi(double f, int64_t *mul, uint8_t *pre, uint8_t *shift)
{
	int e;
	if (!isfinite(f) || f <= 0.0)
		return -1;
	(void)frexp(f, &e); /* f = m * 2^e, 0.5 <= m < 1 */
	int k = e + 2 > 0 ? e + 2 : 0;
	int sh = -2 - (e - k); /* f * 2^(64 + sh - k) = m * 2^62 */
	if (k > 62 || sh < 0 || sh > 62)
		return -1;
	*mul = (int64_t)nearbyint(ldexp(f, 64 + sh - k));
	*pre = (uint8_t)k;
	*shift = (uint8_t)sh;
	return 0;
}

int kf_params_from_design(struct kf_params *p, const struct kf_design *d)
{
	memset(p, 0, sizeof(*p));
	if (!(d->dt_s > 0.0) || !isfinite(d->dt_s))
		return -1;
	const double sigma_r_ug = d->noise_density_g_rthz * UG_PER_G * sqrt(d->noise_bandwidth_hz);
	const double r = sigma_r_ug * sigma_r_ug;
	const double q = d->accel_rw_g2_per_s * UG_PER_G * UG_PER_G * d->dt_s;
	const double vel_unit = MPS2_PER_UG * d->dt_s;           /* m/s per ug*dt */
	const double pos_unit = MPS2_PER_UG * d->dt_s * d->dt_s; /* m per ug*dt^2 */
	const double s_a = d->sigma0_acc_g * UG_PER_G;
	const double s_v = d->sigma0_vel_mps / vel_unit;
	const double s_p = d->sigma0_pos_m / pos_unit;
	if (!(r > 0.0) || !(q >= 0.0) || !(s_a >= 0.0) || !(s_v >= 0.0) || !(s_p >= 0.0))
		return -1;
	const double level = nearbyint(d->gravity_rest_s / d->dt_s);
	if (!(level >= 0.0) || level > (double)KF_LEVEL_SAMPLES_MAX)
		return -1;
	p->level_samples = (uint32_t)level;
	if (to_q(r, KF_COV_FRAC, &p->r) || to_q(q, KF_COV_FRAC, &p->q) ||
	    to_q(s_a * s_a, KF_COV_FRAC, &p->p0_aa) || to_q(s_v * s_v, KF_COV_FRAC, &p->p0_vv) ||
	    to_q(s_p * s_p, KF_COV_FRAC, &p->p0_pp))
		return -1;
	if (p->r < KF_R_MIN)
		return -1;
	p->vel_limit = KF_STATE_LIMIT_MAX;
	p->pos_limit = KF_STATE_LIMIT_MAX;
	/* micro-SI per state unit */
	const double f_acc = MPCAL_STANDARD_GRAVITY_MPS2 / (double)(1 << KF_ACC_FRAC);
	const double f_vel = MPCAL_STANDARD_GRAVITY_MPS2 * d->dt_s / (double)(1 << KF_ACC_FRAC);
	const double f_pos =
	    MPCAL_STANDARD_GRAVITY_MPS2 * d->dt_s * d->dt_s * (double)(1 << KF_POS_UNIT_SHIFT);
	if (to_mul_shift(f_acc, &p->si_acc_mul, &p->si_acc_shift) ||
	    to_mul_hi(f_vel, &p->si_mul[0], &p->si_pre[0], &p->si_shift[0]) ||
	    to_mul_hi(f_pos, &p->si_mul[1], &p->si_pre[1], &p->si_shift[1]))
		return -1;
	return 0;
}

static int params_valid(const struct kf_params *p)
{
	if (p->r < KF_R_MIN || p->q < 0 || p->p0_aa < 0 || p->p0_vv < 0 || p->p0_pp < 0 ||
	    p->vel_limit <= 0 || p->pos_limit <= 0 || p->vel_limit > KF_STATE_LIMIT_MAX ||
	    p->pos_limit > KF_STATE_LIMIT_MAX || p->level_samples > KF_LEVEL_SAMPLES_MAX)
		return 0;
	if (p->si_acc_mul <= 0 || p->si_acc_shift > 62)
		return 0;
	for (int i = 0; i < 2; i++)
		if (p->si_mul[i] <= 0 || p->si_mul[i] > (INT64_C(1) << 62) || p->si_pre[i] > 62 ||
		    p->si_shift[i] > 62)
			return 0;
	return 1;
}

static void si_setup(struct kf_fixed *kf)
{
	for (int j = 0; j < 2; j++) {
		const unsigned sh = kf->par.si_shift[j];
		kf->si_lim[j] = INT64_C(1) << (62u - kf->par.si_pre[j]);
		kf->si_rnd_lo[j] = sh == 0 ? UINT64_C(1) << 63 : 0u;
		kf->si_rnd_hi[j] = sh == 0 ? 0 : INT64_C(1) << (sh - 1u);
	}
}

int kf_fixed_init(struct kf_fixed *kf, const struct kf_params *p)
{
	memset(kf, 0, sizeof(*kf));
	if (!params_valid(p))
		return -1;
	kf->par = *p;
	kf->r_m = mpcal_fx_mant31(p->r, &kf->r_e);
	kf->paa = p->p0_aa;
	kf->pvv = mpcal_i128_from64(p->p0_vv);
	kf->ppp = mpcal_i128_from64(p->p0_pp);
	si_setup(kf);
	return 0;
}

int kf_fixed_set_params(struct kf_fixed *kf, const struct kf_params *p)
{
	if (!params_valid(p))
		return -1;
	kf->par = *p;
	kf->r_m = mpcal_fx_mant31(p->r, &kf->r_e);
	kf->steady = 0; /* new q or r: the column moves to another fixed point */
	si_setup(kf);
	/* a state beyond new, tighter limits is clamped by the next update */
	return 0;
}

void kf_fixed_clear_flags(struct kf_fixed *kf)
{
	kf->flags = 0;
	kf->sat_count = 0;
}

static void count(struct kf_fixed *kf, uint32_t n, uint32_t flag)
{
	if (!n)
		return;
	kf->flags |= flag;
	kf->sat_count = kf->sat_count > UINT32_MAX - n ? UINT32_MAX : kf->sat_count + n;
}

/* |P_vv|, |P_pv|, |P_pp| range limit (Q12): below it no sum of the prediction
 * can overflow 128 bits, so one check per update suffices. */
#define KF_BLOCK_LIMIT_HI (INT64_C(1) << 60) /* 2^124 as the high word */

static int block_in_range(struct mpcal_i128 v)
{
	return v.hi < KF_BLOCK_LIMIT_HI && v.hi >= -KF_BLOCK_LIMIT_HI;
}

/* m * 2^-x as int64 Q`frac`, saturating (for the gain accessor) */
static int64_t mant_to_q(int32_t m, int x, unsigned frac)
{
	uint32_t sat = 0;
	return mpcal_fx_shift(m, (int)frac - x, &sat);
}

int64_t kf_fixed_gain(const struct kf_fixed *kf, int j)
{
	if (j < 0 || j > 2)
		return 0;
	return mant_to_q(kf->km[j], kf->kx[j], j == 2 ? KF_GAIN_A_FRAC : KF_GAIN_FRAC);
}

/* w * inv as 31-bit mantissa m and exponent x with K = m * 2^-x, where
 * w = mw * 2^ew and 1/S = inv * 2^-(62 + sh) */
static int32_t gain_mant(int32_t mw, unsigned ew, int32_t inv, unsigned sh, int *x)
{
	unsigned e2;
	const int32_t m = mpcal_fx_mant31((int64_t)mw * inv, &e2);
	*x = 62 + (int)sh - (int)e2 - (int)ew;
	return m;
}

/* shift amount for a product with a gain mantissa, kept in [1, 62]: beyond
 * 62 the product (< 2^62) rounds to 0 or +-1 anyway */
static unsigned prod_shift(int x)
{
	return x < 1 ? 1u : (x > 62 ? 62u : (unsigned)x);
}

/* round(m * w / 2^s), ties to even, for 1 <= s <= 62 and |m w| < 2^95 (a gain
 * mantissa times a column entry), as a 128-bit integer: the sum below is at
 * most 2^95 + 2^62 in magnitude, far from the 128-bit limits. */
#ifdef MPCAL_FX_NATIVE_I128
static inline mpcal_fx_n128 gain_prod(int32_t m, int64_t w, unsigned s)
{
	const mpcal_fx_n128 p = (mpcal_fx_n128)w * (int64_t)m;
	/* half - 1 plus the parity bit of the quotient (bit s, in the low word):
	 * the floor shift then rounds to nearest, ties to even */
	const uint64_t bias = ((UINT64_C(1) << (s - 1u)) - 1u) + (((uint64_t)p >> s) & 1u);
	return (p + (mpcal_fx_n128)bias) >> s;
}
#endif

/* The covariance step: gains from the predicted acceleration column (into
 * kf->km, kf->kx), the column's measurement update, and the increments of the
 * velocity/position block. Returns whether the column came out unchanged (its
 * fixed point). */
static int covariance_step(struct kf_fixed *kf, struct kf_fixed_step *st)
{
	uint32_t csat = 0;
	const int64_t paa = kf->paa, pva = kf->pva, ppa = kf->ppa;

	/* Prediction of the acceleration column (P- = Phi P Phi^T + Q with
	 * Phi = [[1,1,0],[0,1,1],[0,0,1]] in dt-normalised units): additions only. */
	const int64_t wp = mpcal_fx_add64(ppa, pva, &csat);       /* P-_pa */
	const int64_t wv = mpcal_fx_add64(pva, paa, &csat);       /* P-_va */
	const int64_t wa = mpcal_fx_add64(paa, kf->par.q, &csat); /* P-_aa */
	const int64_t s = mpcal_fx_add64(wa, kf->par.r, &csat);   /* innovation variance >= r */

	/* The one division: 1/S from S normalised to [2^31, 2^32]; sh >= 1 since
	 * S >= r >= KF_R_MIN = 2^32. */
	const unsigned sh = mpcal_fx_bitlen((uint64_t)s) - 32u;
	const int64_t sn = mpcal_fx_rshift_round62(s, sh);
	const int32_t inv =
	    mpcal_fx_sat32(mpcal_fx_recip62((uint64_t)sn), &csat); /* [2^30, 2^31] */

	/* Every covariance and gain product is 32 x 32 -> 64 bits on 31-bit
	 * mantissas (5e-10 relative each; README, "Precision budget"). */
	unsigned ewa, ewv, ewp;
	const int32_t mwa = mpcal_fx_mant31(wa, &ewa);
	const int32_t mwv = mpcal_fx_mant31(wv, &ewv);
	const int32_t mwp = mpcal_fx_mant31(wp, &ewp);
	/* The gains K = w / S, each stored with the shift of its state product
	 * (K_a y to Q24, K_v y to Q4, K_p y to units of 2^8, from y in Q5) as soon
	 * as it is known: grouped at the end, these stores were packed into vector
	 * registers at a cost of more instructions than they are. */
	int xa, xv, xp, xr;
	const int32_t ma = gain_mant(mwa, ewa, inv, sh, &xa); /* K_a = w_a / S */
	kf->km[2] = ma;
	kf->kx[2] = xa;
	st->sa = prod_shift(xa - (KF_STATE_A_FRAC - KF_INNOV_FRAC));
	const int32_t mv = gain_mant(mwv, ewv, inv, sh, &xv); /* K_v = w_v / S */
	kf->km[1] = mv;
	kf->kx[1] = xv;
	st->sv = prod_shift(xv - (KF_ACC_FRAC - KF_INNOV_FRAC));
	const int32_t mp = gain_mant(mwp, ewp, inv, sh, &xp); /* K_p = w_p / S */
	kf->km[0] = mp;
	kf->kx[0] = xp;
	st->sp = prod_shift(xp + KF_INNOV_FRAC + KF_POS_UNIT_SHIFT);
	const int32_t mr = gain_mant(kf->r_m, kf->r_e, inv, sh, &xr); /* alpha = r / S */
	if (xv < 0 || xp < 0)
		csat++; /* a gain >= 2^31 (dt-normalised): clamped below */

	/* Measurement update of the acceleration column: P+ = P- * r / S (the
	 * Joseph form for H = e_a), a product of positive factors. */
	/* alpha <= 1, so each result is at most its w (< 2^63): the shifts back by
	 * e_w cannot overflow */
	const unsigned sr = prod_shift(xr);
	int64_t naa = (int64_t)((uint64_t)mpcal_fx_rshift_round62((int64_t)mwa * mr, sr) << ewa);
	if (naa < 1)
		naa = 1; /* keeps P_aa > 0 whatever the rounding */
	const int64_t nva =
	    (int64_t)((uint64_t)mpcal_fx_rshift_round62((int64_t)mwv * mr, sr) << ewv);
	const int64_t npa =
	    (int64_t)((uint64_t)mpcal_fx_rshift_round62((int64_t)mwp * mr, sr) << ewp);
	kf->paa = naa;
	kf->pva = nva;
	kf->ppa = npa;

	/* Increments of the velocity/position block besides its own entries:
	 * B+ = Phi B Phi^T (exact additions) + the column terms - K w^T; the
	 * products are below 2^94, every sum is bounded. */
	const unsigned bv = prod_shift(xv), bp = prod_shift(xp);
#ifdef MPCAL_FX_NATIVE_I128
	st->d_ppp = mpcal_i128_from_native(-gain_prod(mp, wp, bp));
	st->d_ppv = mpcal_i128_from_native((mpcal_fx_n128)wp - gain_prod(mp, wv, bp));
	st->d_pvv = mpcal_i128_from_native((mpcal_fx_n128)pva + wv - gain_prod(mv, wv, bv));
#else
	st->d_ppp = mpcal_i128_neg(mpcal_i128_rshift_round(mpcal_i128_mul64(mp, wp), bp));
	st->d_ppv = mpcal_i128_add_bounded(
	    mpcal_i128_from64(wp),
	    mpcal_i128_neg(mpcal_i128_rshift_round(mpcal_i128_mul64(mp, wv), bp)));
	st->d_pvv = mpcal_i128_add_bounded(
	    mpcal_i128_add_bounded(mpcal_i128_from64(pva), mpcal_i128_from64(wv)),
	    mpcal_i128_neg(mpcal_i128_rshift_round(mpcal_i128_mul64(mv, wv), bv)));
#endif

	st->csat = csat;
	return naa == paa && nva == pva && npa == ppa;
}

int kf_fixed_levelling(const struct kf_fixed *kf)
{
	return kf->level_n < kf->par.level_samples;
}

/* One sample of the initial rest: summed (|sum| < 2^31 * 2^24, no overflow).
 * The acceleration output is the mean so far, rounded to the micro-g (ties away
 * from zero), and at the last sample of the rest that mean is the gravity
 * reference: the filter then starts on the deviation from it (a = 0). One
 * division per axis and sample, during the rest only. */
static void level_update(struct kf_fixed *kf, const int32_t accel_in[3])
{
	kf->level_n++;
	const int64_t n = (int64_t)kf->level_n;
	const int last = kf->level_n >= kf->par.level_samples;
	for (int i = 0; i < 3; i++) {
		kf->level_sum[i] += accel_in[i];
		const int64_t s = kf->level_sum[i];
		const int64_t m = s >= 0 ? (s + n / 2) / n : -((-s + n / 2) / n);
		kf->gravity_ug[i] = (int32_t)m; /* a mean of int32 values is an int32 */
		kf->a[i] = last ? 0 : m * (INT64_C(1) << KF_STATE_A_FRAC);
	}
}

/* The acceleration output in Q4 ug: the state plus the gravity reference,
 * saturated to int32 (KF_FLAG_ACC when it does not fit). */
static int32_t acc_out_q4(const struct kf_fixed *kf, int i, uint32_t *sat)
{
	const int64_t a = mpcal_fx_rshift_round62(kf->a[i], KF_STATE_A_FRAC - KF_ACC_FRAC);
	if (kf_fixed_levelling(kf))
		return mpcal_fx_sat32(a, sat); /* the rest's mean so far */
	return mpcal_fx_sat32(a + (int64_t)kf->gravity_ug[i] * (1 << KF_ACC_FRAC), sat);
}

void kf_fixed_update(struct kf_fixed *kf, const int32_t accel_in[3], struct kf_fixed_out *out)
{
	struct kf_fixed_step *st = &kf->step;
	if (kf_fixed_levelling(kf)) {
		level_update(kf, accel_in);
		if (out) {
			for (int i = 0; i < 3; i++) {
				uint32_t sat = 0;
				out->acc[i] = acc_out_q4(kf, i, &sat);
				if (sat)
					count(kf, sat, KF_FLAG_ACC(i));
				out->vel[i] = 0;
				out->pos[i] = 0;
			}
			out->flags = kf->flags;
		}
		return;
	}
	if (!kf->steady)
		kf->steady = covariance_step(kf, st);
	uint32_t csat = st->csat;

	/* The growing velocity/position block: prediction (exact additions), then
	 * B+ = B- - w w^T / S = B- - K w^T, one product per entry. The gain does not
	 * depend on it; at its range limit it is frozen (still positive definite)
	 * and KF_FLAG_COV says so. */
	if (!(kf->flags & KF_FLAG_COV)) {
		/* all three below 2^124 and the increments below 2^95: no sum can
		 * overflow */
		const struct mpcal_i128 ppp0 = kf->ppp, ppv0 = kf->ppv, pvv0 = kf->pvv;
		struct mpcal_i128 ppp = mpcal_i128_add_bounded(ppp0, ppv0);
		ppp = mpcal_i128_add_bounded(ppp, ppv0);
		ppp = mpcal_i128_add_bounded(ppp, pvv0); /* P_pp + 2 P_pv + P_vv */
		ppp = mpcal_i128_add_bounded(ppp, st->d_ppp);
		struct mpcal_i128 ppv = mpcal_i128_add_bounded(ppv0, pvv0);
		ppv = mpcal_i128_add_bounded(ppv, st->d_ppv); /* + P_pa + P_va - K_p w_v */
		const struct mpcal_i128 pvv =
		    mpcal_i128_add_bounded(pvv0, st->d_pvv); /* + 2 P_va + P_aa - K_v w_v */
		if (!block_in_range(ppp) || !block_in_range(ppv) || !block_in_range(pvv)) {
			csat++;
		} else {
			kf->ppp = ppp;
			kf->ppv = ppv;
			kf->pvv = pvv;
		}
	}
	count(kf, csat, KF_FLAG_COV);

	/* Per axis. With |v|, |p| <= their limits <= KF_STATE_LIMIT_MAX = 2^62 and
	 * |a| <= 2^51, no sum below can overflow (the increments are < 2^50), so
	 * each state is range-checked once, at its limit. One state at a time over
	 * the three axes, each with only its own gain and shift live; the
	 * predictions p += v, v += a (dt-normalised) use the states before this
	 * update, so the order is y, p, v, a. */
	int32_t y[3];
	for (int i = 0; i < 3; i++) {
		uint32_t zsat = 0;
		/* innovation in Q5: (z - gravity) (ug, |.| < 2^32) * 32 - a (Q24) rounded to Q5 */
		const int64_t y64 =
		    ((int64_t)accel_in[i] - kf->gravity_ug[i]) * (1 << KF_INNOV_FRAC) -
		    mpcal_fx_rshift_round62(kf->a[i], KF_STATE_A_FRAC - KF_INNOV_FRAC);
		y[i] = mpcal_fx_sat32(y64, &zsat);
		if (zsat)
			count(kf, zsat, KF_FLAG_ACC(i));
	}
	const int32_t mp = kf->km[0];
	const unsigned sp = st->sp;
	const int64_t plim = kf->par.pos_limit;
	for (int i = 0; i < 3; i++) {
		uint32_t psat = 0;
		const int64_t p =
		    kf->p[i] + mpcal_fx_rshift_round62(kf->v[i], KF_ACC_FRAC + KF_POS_UNIT_SHIFT) +
		    mpcal_fx_rshift_round62((int64_t)mp * y[i], sp);
		kf->p[i] = mpcal_fx_clamp64(p, -plim, plim, &psat);
		if (psat)
			count(kf, psat, KF_FLAG_POS(i));
	}
	const int32_t mv = kf->km[1];
	const unsigned sv = st->sv;
	const int64_t vlim = kf->par.vel_limit;
	for (int i = 0; i < 3; i++) {
		uint32_t vsat = 0;
		const int64_t v = kf->v[i] +
		                  mpcal_fx_rshift_round62(kf->a[i], KF_STATE_A_FRAC - KF_ACC_FRAC) +
		                  mpcal_fx_rshift_round62((int64_t)mv * y[i], sv);
		kf->v[i] = mpcal_fx_clamp64(v, -vlim, vlim, &vsat);
		if (vsat)
			count(kf, vsat, KF_FLAG_VEL(i));
	}
	const int32_t ma = kf->km[2];
	const unsigned sa = st->sa;
	for (int i = 0; i < 3; i++) {
		uint32_t zsat = 0;
		kf->a[i] =
		    mpcal_fx_clamp64(kf->a[i] + mpcal_fx_rshift_round62((int64_t)ma * y[i], sa),
		                     -KF_STATE_A_LIMIT, KF_STATE_A_LIMIT, &zsat);
		if (zsat)
			count(kf, zsat, KF_FLAG_ACC(i));
	}
	kf->n++;
	if (out) {
		for (int i = 0; i < 3; i++) {
			uint32_t sat = 0;
			out->acc[i] = acc_out_q4(kf, i, &sat);
			if (sat)
				count(kf, sat, KF_FLAG_ACC(i));
			out->vel[i] = kf->v[i];
			out->pos[i] = kf->p[i];
		}
		out->flags = kf->flags;
	}
}

/* One of the two 62-bit conversions (vel, pos), its constants copied out of the
 * filter: the stores of the results could alias the filter's members as far as
 * the compiler knows, which would reload every constant for every axis. */
struct si_conv {
	int64_t lim, mul;
#ifdef MPCAL_FX_NATIVE_I128
	mpcal_fx_n128 rnd;
#else
	struct mpcal_i128 rnd;
#endif
	unsigned pre, shift;
};

static inline struct si_conv si_conv_of(const struct kf_fixed *kf, int j)
{
	struct si_conv c;
	c.lim = kf->si_lim[j];
	c.mul = kf->par.si_mul[j];
#ifdef MPCAL_FX_NATIVE_I128
	c.rnd =
	    (mpcal_fx_n128)(((mpcal_fx_u128)(uint64_t)kf->si_rnd_hi[j] << 64) | kf->si_rnd_lo[j]);
#else
	c.rnd.lo = kf->si_rnd_lo[j];
	c.rnd.hi = kf->si_rnd_hi[j];
#endif
	c.pre = kf->par.si_pre[j];
	c.shift = kf->par.si_shift[j];
	return c;
}

/* round(x * 2^pre * mul / 2^(64 + sh)) saturated to int32, ties up: the high
 * word of the product plus the rounding constant, shifted (see struct
 * kf_params; lim and the constant from si_setup); *sat set when saturated */
static inline int32_t hi_word_sat32(const struct si_conv *c, int64_t x, uint32_t *sat)
{
	if (x >= c->lim || x <= -c->lim) {
		/* beyond 2^31 by far: f >= 2^(pre - 3) */
		*sat = 1;
		return x < 0 ? INT32_MIN : INT32_MAX;
	}
	const int64_t xs = x * (INT64_C(1) << c->pre); /* |xs| < 2^62 */
	int64_t hi;
#ifdef MPCAL_FX_NATIVE_I128
	hi = (int64_t)(((mpcal_fx_n128)xs * c->mul + c->rnd) >> 64);
#else
	hi = mpcal_i128_add_bounded(mpcal_i128_mul64(xs, c->mul), c->rnd).hi; /* |p| < 2^124 */
#endif
	return mpcal_fx_sat32(hi >> c->shift, sat); /* |hi| < 2^61 */
}

static inline uint32_t micro_si(const struct kf_fixed *kf, const int32_t acc_q4[3],
                                const int64_t v[3], const int64_t x[3], int32_t acc[3],
                                int32_t vel[3], int32_t pos[3])
{
	/* one quantity at a time, with only its own constants live */
	uint32_t flags = 0;
	const int32_t am = kf->par.si_acc_mul;
	const unsigned as = kf->par.si_acc_shift;
	for (int i = 0; i < 3; i++) {
		uint32_t s = 0;
		acc[i] = mpcal_fx_mul32x32_sat32(acc_q4[i], am, as, &s);
		flags |= (s != 0) * KF_FLAG_ACC(i);
	}
	const struct si_conv cv = si_conv_of(kf, 0);
	for (int i = 0; i < 3; i++) {
		uint32_t s = 0;
		vel[i] = hi_word_sat32(&cv, v[i], &s);
		flags |= (s != 0) * KF_FLAG_VEL(i);
	}
	const struct si_conv cp = si_conv_of(kf, 1);
	for (int i = 0; i < 3; i++) {
		uint32_t s = 0;
		pos[i] = hi_word_sat32(&cp, x[i], &s);
		flags |= (s != 0) * KF_FLAG_POS(i);
	}
	return flags;
}

uint32_t kf_fixed_to_micro_si(const struct kf_fixed *kf, const struct kf_fixed_out *o,
                              int32_t acc[3], int32_t vel[3], int32_t pos[3])
{
	return micro_si(kf, o->acc, o->vel, o->pos, acc, vel, pos);
}

uint32_t kf_fixed_state_micro_si(const struct kf_fixed *kf, int32_t acc[3], int32_t vel[3],
                                 int32_t pos[3])
{
	int32_t a_q4[3];
	uint32_t flags = 0;
	for (int i = 0; i < 3; i++) {
		uint32_t sat = 0;
		a_q4[i] = acc_out_q4(kf, i, &sat);
		if (sat)
			flags |= KF_FLAG_ACC(i);
	}
	return flags | micro_si(kf, a_q4, kf->v, kf->p, acc, vel, pos);
}
