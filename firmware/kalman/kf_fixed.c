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
	d->noise_bandwidth_hz = 350.0; /* DS -3 dB bandwidth; matches 35 mg rms output noise */
	d->accel_rw_g2_per_s = ADIS_ACCEL_BIAS_STABILITY_G * ADIS_ACCEL_BIAS_STABILITY_G / 100.0;
	d->sigma0_pos_m = 1e-3;
	d->sigma0_vel_mps = 1e-3;
	d->sigma0_acc_g = 1.0;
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
	if (to_q(r, KF_COV_FRAC, &p->r) || to_q(q, KF_COV_FRAC, &p->q) ||
	    to_q(s_a * s_a, KF_COV_FRAC, &p->p0_aa) || to_q(s_v * s_v, KF_COV_FRAC, &p->p0_vv) ||
	    to_q(s_p * s_p, KF_COV_FRAC, &p->p0_pp))
		return -1;
	if (p->r < KF_R_MIN)
		return -1;
	p->vel_limit = INT64_MAX;
	p->pos_limit = INT64_MAX;
	/* micro-SI per state unit */
	const double f_acc = MPCAL_STANDARD_GRAVITY_MPS2 / (double)(1 << KF_ACC_FRAC);
	const double f_vel = MPCAL_STANDARD_GRAVITY_MPS2 * d->dt_s / (double)(1 << KF_ACC_FRAC);
	const double f_pos =
	    MPCAL_STANDARD_GRAVITY_MPS2 * d->dt_s * d->dt_s * (double)(1 << KF_POS_UNIT_SHIFT);
	if (to_mul_shift(f_acc, &p->si_mul[0], &p->si_shift[0]) ||
	    to_mul_shift(f_vel, &p->si_mul[1], &p->si_shift[1]) ||
	    to_mul_shift(f_pos, &p->si_mul[2], &p->si_shift[2]))
		return -1;
	return 0;
}

int kf_fixed_init(struct kf_fixed *kf, const struct kf_params *p)
{
	memset(kf, 0, sizeof(*kf));
	if (p->r < KF_R_MIN || p->q < 0 || p->p0_aa < 0 || p->p0_vv < 0 || p->p0_pp < 0 ||
	    p->vel_limit <= 0 || p->pos_limit <= 0)
		return -1;
	for (int i = 0; i < 3; i++)
		if (p->si_mul[i] <= 0 || p->si_shift[i] > 62)
			return -1;
	kf->par = *p;
	kf->paa = p->p0_aa;
	kf->pvv = mpcal_i128_from64(p->p0_vv);
	kf->ppp = mpcal_i128_from64(p->p0_pp);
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

void kf_fixed_update(struct kf_fixed *kf, const int32_t accel_in[3], struct kf_fixed_out *out)
{
	uint32_t csat = 0; /* covariance */
	uint32_t asat = 0; /* other arithmetic */
	const int64_t r = kf->par.r;
	const int64_t paa = kf->paa, pva = kf->pva, ppa = kf->ppa;

	/* Prediction of the covariance, P- = Phi P Phi^T + Q with Phi = [[1,1,0],[0,1,1],[0,0,1]]
	 * in dt-normalised units: additions only, exact. */
	struct mpcal_i128 ppp = kf->ppp, ppv = kf->ppv, pvv = kf->pvv;
	ppp = mpcal_i128_add(ppp, ppv, &csat);
	ppp = mpcal_i128_add(ppp, ppv, &csat);
	ppp = mpcal_i128_add(ppp, pvv, &csat); /* P_pp + 2 P_pv + P_vv */
	ppv = mpcal_i128_add(ppv, pvv, &csat);
	ppv = mpcal_i128_add64(ppv, ppa, &csat);
	ppv = mpcal_i128_add64(ppv, pva, &csat); /* P_pv + P_vv + P_pa + P_va */
	pvv = mpcal_i128_add64(pvv, pva, &csat);
	pvv = mpcal_i128_add64(pvv, pva, &csat);
	pvv = mpcal_i128_add64(pvv, paa, &csat);                  /* P_vv + 2 P_va + P_aa */
	const int64_t wp = mpcal_fx_add64(ppa, pva, &csat);       /* P-_pa */
	const int64_t wv = mpcal_fx_add64(pva, paa, &csat);       /* P-_va */
	const int64_t wa = mpcal_fx_add64(paa, kf->par.q, &csat); /* P-_aa */
	const int64_t s = mpcal_fx_add64(wa, r, &csat); /* innovation variance, >= r >= 2^32 */

	/* The one division: 1/S from S normalised to [2^31, 2^32]; sh >= 1 since
	 * S >= r >= KF_R_MIN = 2^32. */
	const unsigned sh = mpcal_fx_bitlen((uint64_t)s) - 32u;
	const int64_t sn = mpcal_fx_rshift_round(s, sh);
	int64_t inv64 = (INT64_C(1) << 62) / sn; /* in [2^30, 2^31] */
	if (((INT64_C(1) << 62) % sn) * 2 >= sn)
		inv64++;
	const int32_t inv = mpcal_fx_sat32(inv64, &csat);
	/* K = w / S = w * inv / 2^(62 + sh): K_v, K_p in Q32, K_a (< 1) in Q48 */
	const unsigned ksh = 30u + sh;
	const int64_t ka = mpcal_fx_mul64x32(wa, inv, ksh - (KF_GAIN_A_FRAC - KF_GAIN_FRAC), &csat);
	const int64_t kv = mpcal_fx_mul64x32(wv, inv, ksh, &csat);
	const int64_t kp = mpcal_fx_mul64x32(wp, inv, ksh, &csat);
	/* alpha = r / S in (0, 1], as a 31-bit mantissa am * 2^-(62 - e): it is tiny
	 * while P_aa >> r, and a fixed Q31 would lose its precision there */
	const int64_t a62 = mpcal_fx_mul64x32(r, inv, sh, &csat); /* Q62 */
	const unsigned nb = mpcal_fx_bitlen((uint64_t)a62);
	const unsigned e = nb > 31u ? nb - 31u : 0u;
	const int32_t am = mpcal_fx_sat32(mpcal_fx_rshift_round(a62, e), &csat);

	/* Measurement update of the acceleration column: P+ = P- * r / S. */
	int64_t naa = mpcal_fx_mul64x32(wa, am, 62u - e, &csat);
	if (naa < 1)
		naa = 1; /* never reached for r, S > 0; keeps P_aa > 0 by construction */
	kf->paa = naa;
	kf->pva = mpcal_fx_mul64x32(wv, am, 62u - e, &csat);
	kf->ppa = mpcal_fx_mul64x32(wp, am, 62u - e, &csat);
	/* ... and of the growing block: B+ = B- - w w^T / S, one product per entry. */
	kf->pvv = mpcal_i128_sub(pvv, mpcal_i128_rshift_round(mpcal_i128_mul64(kv, wv), 32), &csat);
	kf->ppv = mpcal_i128_sub(ppv, mpcal_i128_rshift_round(mpcal_i128_mul64(kp, wv), 32), &csat);
	kf->ppp = mpcal_i128_sub(ppp, mpcal_i128_rshift_round(mpcal_i128_mul64(kp, wp), 32), &csat);
	kf->k[0] = kp;
	kf->k[1] = kv;
	kf->k[2] = ka;
	count(kf, csat, KF_FLAG_COV);

	const int64_t vlim = kf->par.vel_limit, plim = kf->par.pos_limit;
	for (int i = 0; i < 3; i++) {
		uint32_t zsat = 0, vsat = 0, psat = 0;
		const int64_t a = kf->a[i]; /* Q24 */
		/* prediction: p += v, v += a (dt-normalised), a unchanged */
		int64_t p = mpcal_fx_add64(
		    kf->p[i], mpcal_fx_rshift_round(kf->v[i], KF_ACC_FRAC + KF_POS_UNIT_SHIFT),
		    &psat);
		int64_t v = mpcal_fx_add64(
		    kf->v[i], mpcal_fx_rshift_round(a, KF_STATE_A_FRAC - KF_ACC_FRAC), &vsat);
		/* innovation in Q5: z (ug, int32) * 32 - a rounded to Q5, always fits int64 */
		const int64_t y64 = (int64_t)accel_in[i] * (1 << KF_INNOV_FRAC) -
		                    mpcal_fx_rshift_round(a, KF_STATE_A_FRAC - KF_INNOV_FRAC);
		const int32_t y = mpcal_fx_sat32(y64, &zsat);
		kf->a[i] = mpcal_fx_clamp64(
		    mpcal_fx_add64(
		        a,
		        mpcal_fx_mul64x32(ka, y, KF_GAIN_A_FRAC + KF_INNOV_FRAC - KF_STATE_A_FRAC,
		                          &asat),
		        &asat),
		    -KF_STATE_A_LIMIT, KF_STATE_A_LIMIT, &zsat);
		v = mpcal_fx_add64(
		    v, mpcal_fx_mul64x32(kv, y, KF_GAIN_FRAC + KF_INNOV_FRAC - KF_ACC_FRAC, &asat),
		    &vsat);
		p = mpcal_fx_add64(
		    p,
		    mpcal_fx_mul64x32(kp, y, KF_GAIN_FRAC + KF_INNOV_FRAC + KF_POS_UNIT_SHIFT,
		                      &asat),
		    &psat);
		kf->v[i] = mpcal_fx_clamp64(v, -vlim, vlim, &vsat);
		kf->p[i] = mpcal_fx_clamp64(p, -plim, plim, &psat);
		count(kf, zsat, KF_FLAG_ACC(i));
		count(kf, vsat, KF_FLAG_VEL(i));
		count(kf, psat, KF_FLAG_POS(i));
	}
	count(kf, asat, KF_FLAG_ARITH);
	kf->n++;
	if (out) {
		for (int i = 0; i < 3; i++) {
			out->acc[i] =
			    (int32_t)mpcal_fx_rshift_round(kf->a[i], KF_STATE_A_FRAC - KF_ACC_FRAC);
			out->vel[i] = kf->v[i];
			out->pos[i] = kf->p[i];
		}
		out->flags = kf->flags;
	}
}

uint32_t kf_fixed_to_micro_si(const struct kf_fixed *kf, const struct kf_fixed_out *o,
                              int32_t acc[3], int32_t vel[3], int32_t pos[3])
{
	uint32_t flags = 0;
	const struct kf_params *p = &kf->par;
	for (int i = 0; i < 3; i++) {
		uint32_t s0 = 0, s1 = 0, s2 = 0;
		acc[i] = mpcal_fx_sat32(
		    mpcal_fx_mul64x32(o->acc[i], p->si_mul[0], p->si_shift[0], &s0), &s0);
		vel[i] = mpcal_fx_sat32(
		    mpcal_fx_mul64x32(o->vel[i], p->si_mul[1], p->si_shift[1], &s1), &s1);
		pos[i] = mpcal_fx_sat32(
		    mpcal_fx_mul64x32(o->pos[i], p->si_mul[2], p->si_shift[2], &s2), &s2);
		if (s0)
			flags |= KF_FLAG_ACC(i);
		if (s1)
			flags |= KF_FLAG_VEL(i);
		if (s2)
			flags |= KF_FLAG_POS(i);
	}
	return flags;
}
