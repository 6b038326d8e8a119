/* The static-case Kalman filter of Artese & Trecroci (eq. 13-15) in integer
 * fixed point, for the adisd sample loop.
 *
 * Model (per axis, the three axes are identical and independent):
 *   x = [p, v, a],  x_{t+1} = Phi x_t + e_t,  z_t = a_t + n_t
 *   Phi = [[1, dt, 0], [0, 1, dt], [0, 0, 1]]  exactly as eq. 13 writes it: the
 *   position step has no dt^2/2 term, p_{t+1} = p_t + v_t dt.
 *   Q = diag(0, 0, q): random walk of the acceleration only (eq. 13's e).
 *   R = r: the sensor's white noise, per sample.
 * See firmware/kalman/README.md for the choice of q and r and the proofs of the
 * ranges below.
 *
 * Units inside the filter are normalised by the sample interval, so the
 * prediction has no multiplication at all:
 *   acceleration   micro-g                      (1 ug = 9.80665e-6 m/s^2)
 *   velocity       micro-g * dt                 (x dt * 9.80665e-6 -> m/s)
 *   position       micro-g * dt^2               (x dt^2 * 9.80665e-6 -> m)
 * Q formats (fractional bits; "Q-8" = units of 2^8):
 *   a      int64  Q24  ug              state; clamped to +-134 g (KF_STATE_A_LIMIT)
 *          int32  Q4   ug              output (struct kf_fixed_out), step 1/16 ug
 *   y      int32  Q5   ug              innovation z - a, range +-67 g
 *   v      int64  Q4   ug*dt           range +-2^62 = +-2.9e17 ug*dt (2.3 years at 20 g)
 *   p      int64  Q-8  ug*dt^2         range +-2^62 units = +-1.2e21 ug*dt^2
 *                                      (68 h at 1 g, 21 h at 10 g, 200 Hz)
 *   gains  31-bit mantissa and exponent (km, kx), 5e-10 relative; reported by
 *          kf_fixed_gain() as Q48 K_a (< 1), Q32 K_v (~1, in dt), Q32 K_p (~1/K_a, dt^2)
 *   P      Q12 in (ug, ug*dt, ug*dt^2) units; the acceleration column
 *          (P_aa, P_va, P_pa) as int64, the growing velocity/position block
 *          (P_vv, P_pv, P_pp) as 128-bit integers (struct mpcal_i128).
 *
 * Range limits: v and p saturate at vel_limit / pos_limit of struct kf_params
 * (default and maximum KF_STATE_LIMIT_MAX = 2^62), the state stays clamped there and the
 * per-axis flag KF_FLAG_VEL(axis) / KF_FLAG_POS(axis) is set and stays set
 * (sticky) until kf_fixed_init() or kf_fixed_clear_flags(). The innovation is
 * clamped to +-67 g and the acceleration state to +-134 g (KF_FLAG_ACC(axis)).
 * The velocity/position block of P is frozen when it reaches 2^124 (13.6 days
 * at 200 Hz; it stays positive definite; the gain and the state do not depend
 * on it) and KF_FLAG_COV is set. Any other saturation in the covariance sets
 * KF_FLAG_COV too; KF_FLAG_ARITH is reserved for other
 * intermediates (the current arithmetic has none that can saturate: every other
 * sum is proven in range). Every event is counted in kf->sat_count; nothing ever
 * wraps around.
 */
#ifndef MPCAL_KF_FIXED_H
#define MPCAL_KF_FIXED_H

#include <stdint.h>

#include "mpcal/fixed_point.h"
#include "mpcal/kf_defaults.h"

#ifdef __cplusplus
extern "C" {
#endif

#define KF_ACC_FRAC     4  /* output acceleration and v: fractional bits */
#define KF_STATE_A_FRAC 24 /* the acceleration state */
#define KF_INNOV_FRAC   5  /* the innovation */
/* |a| limit: 134 g, so that the int32 Q4 output always holds it */
#define KF_STATE_A_LIMIT  ((int64_t)INT32_MAX * (INT64_C(1) << (KF_STATE_A_FRAC - KF_ACC_FRAC)))
#define KF_POS_UNIT_SHIFT 8  /* p is stored in units of 2^8 ug*dt^2 */
#define KF_GAIN_FRAC      32 /* gains K_p, K_v */
#define KF_GAIN_A_FRAC    48 /* gain K_a (< 1) */
/* r >= 2^32 in Q12 (2^20 ug^2, 1.02 mg rms): keeps 1/S in range */
#define KF_R_MIN    (INT64_C(1) << 32)
#define KF_COV_FRAC 12 /* every covariance entry */
/* Largest allowed |v| and |p| limit (and the default): 2^62, so that the
 * state sums never overflow and are checked once. */
#define KF_STATE_LIMIT_MAX (INT64_C(1) << 62)
/* Longest initial rest averaged for the gravity reference: 2^24 samples (23 h
 * at 200 Hz) keeps the int32 sum of every input in an int64. */
#define KF_LEVEL_SAMPLES_MAX (UINT32_C(1) << 24)

/* Flags of struct kf_fixed_out and kf->flags. Bits 0..8 have the layout of
 * MPCAL_KF_SAT_* in mpcal/sample.h (acc, vel, pos per axis). */
#define KF_FLAG_ACC(axis) (1u << (0u + (unsigned)(axis))) /* input/estimate clamped */
#define KF_FLAG_VEL(axis) (1u << (3u + (unsigned)(axis))) /* velocity at its limit */
#define KF_FLAG_POS(axis) (1u << (6u + (unsigned)(axis))) /* position at its limit */
#define KF_FLAG_COV       (1u << 9)  /* a covariance entry hit its container limit */
#define KF_FLAG_ARITH     (1u << 10) /* reserved: another intermediate saturated */

/* Design values in physical units, converted once at start-up. */
struct kf_design {
	double dt_s;                 /* true sample interval (1/200, 1/204.8 s) */
	double noise_density_g_rthz; /* accelerometer white noise, g/sqrt(Hz) */
	double noise_bandwidth_hz;   /* noise-equivalent bandwidth of the samples */
	double accel_rw_g2_per_s;    /* acceleration random walk: q = this * dt (g^2) */
	double sigma0_pos_m;         /* initial standard deviations; the state starts at 0 */
	double sigma0_vel_mps;
	double sigma0_acc_g;
	/* Gravity removed before the integration: the mean of the first
	 * gravity_rest_s seconds of input (the initial rest) is subtracted from
	 * every later sample, so that v and p are the drift of a static unit (the
	 * paper's Figures 3-5) instead of gravity integrated (9.8 m/s per second).
	 * 0: nothing removed, v and p integrate the input as it is. */
	double gravity_rest_s;
};

/* Defaults from the data sheet (adis16350_regs.h):
 *   r = (1.85 mg/sqrt(Hz))^2 * 350 Hz   (34.6 mg rms, the data sheet's 35 mg
 *                                         "output noise, no filter")
 *   q = (0.7 mg)^2 / 100 s * dt         (bias instability reached as a random
 *                                         walk over a 100 s correlation time)
 *   sigma0 = 1 mm, 1 mm/s, 1 g;
 *   gravity_rest_s = 0 (the library integrates its input; adisd sets it). */
void kf_design_default(struct kf_design *d, double dt_s);

/* Fixed-form parameters, shared by the three axes. */
struct kf_params {
	int64_t r;         /* Q12 ug^2 */
	int64_t q;         /* Q12 ug^2 per step */
	int64_t p0_aa;     /* Q12 ug^2 */
	int64_t p0_vv;     /* Q12 (ug*dt)^2 */
	int64_t p0_pp;     /* Q12 (ug*dt^2)^2 */
	int64_t vel_limit; /* |v| limit, Q4 ug*dt, 0 < limit <= KF_STATE_LIMIT_MAX */
	int64_t pos_limit; /* |p| limit, units of 2^8 ug*dt^2, idem */
	/* Samples of the initial rest averaged into the gravity reference, at most
	 * KF_LEVEL_SAMPLES_MAX; 0: no gravity removed. */
	uint32_t level_samples;
	/* kf_fixed_to_micro_si(): acc = round(a * si_acc_mul / 2^si_acc_shift) with a
	 * 31-bit factor; vel and pos (j = 0, 1) = round(x * 2^si_pre[j] * si_mul[j] /
	 * 2^(64 + si_shift[j])) with a 62-bit factor, so that the result is the
	 * high word of one 64 x 64-bit product (ties round up; |x| >= 2^(62 -
	 * si_pre) saturates). */
	int32_t si_acc_mul;
	uint8_t si_acc_shift;
	uint8_t si_pre[2], si_shift[2];
	int64_t si_mul[2];
};

/* Convert a design to parameters. Returns 0, or -1 if a value is not finite,
 * not positive where it must be, or does not fit its Q format. Uses libm:
 * start-up only. */
int kf_params_from_design(struct kf_params *p, const struct kf_design *d);

/* What one covariance step hands to the state update, and, once the
 * acceleration column has stopped changing, what every later step repeats.
 * The column recursion does not depend on the data, and in integer arithmetic
 * it reaches an exact fixed point (after about 97 000 steps with the default
 * design at 200 Hz, 8 min): from then on the gains, the shifts, the column's
 * own saturation count and the increments of the velocity/position block are
 * the same at every step, and the update reuses them bit for bit (the gains
 * themselves are struct kf_fixed's km, kx). */
struct kf_fixed_step {
	unsigned sp, sv, sa;                   /* shifts of the state products K y */
	uint32_t csat;                         /* saturations of the column arithmetic */
	struct mpcal_i128 d_ppp, d_ppv, d_pvv; /* block increments besides P_pv, P_vv */
};

struct kf_fixed {
	struct kf_params par;
	int64_t a[3]; /* Q24 ug */
	int64_t v[3]; /* Q4 ug*dt */
	int64_t p[3]; /* 2^8 ug*dt^2 */
	/* shared covariance, all Q12 */
	int64_t paa, pva, ppa;
	struct mpcal_i128 pvv, ppv, ppp;
	/* last gains K_p, K_v, K_a (dt-normalised) as km * 2^-kx: see kf_fixed_gain() */
	int32_t km[3];
	int kx[3];
	int32_t r_m; /* r = r_m * 2^r_e */
	unsigned r_e;
	uint32_t flags;            /* sticky KF_FLAG_* */
	uint32_t sat_count;        /* sticky count of saturations (mpcal_fx_* convention) */
	uint64_t n;                /* updates done */
	struct kf_fixed_step step; /* of the last update */
	int steady;                /* the column is at its fixed point: step is reused */
	/* derived from par.si_* for kf_fixed_to_micro_si (vel, pos): the |x| limit
	 * 2^(62 - pre) and the rounding constant 2^(63 + shift) of the product */
	int64_t si_lim[2];
	uint64_t si_rnd_lo[2];
	int64_t si_rnd_hi[2];
	/* Gravity removal (par.level_samples > 0): while level_n < level_samples
	 * the inputs are summed and the filter waits (output: their mean so far,
	 * v = p = 0); then gravity_ug = round(sum / level_samples) and every later
	 * input enters
	 * the filter as z - gravity_ug, the estimate a being the deviation from it
	 * (the acceleration output adds it back). */
	int64_t level_sum[3];
	uint32_t level_n;
	int32_t gravity_ug[3];
};

struct kf_fixed_out {
	int32_t acc[3]; /* Q4 ug: filtered acceleration */
	int64_t vel[3]; /* Q4 ug*dt */
	int64_t pos[3]; /* units of 2^8 ug*dt^2 */
	uint32_t flags; /* sticky KF_FLAG_* */
};

/* Start from x = 0, P = diag(p0_pp, p0_vv, p0_aa). Returns 0, or -1 for
 * invalid parameters (r < KF_R_MIN, q < 0, p0 < 0, limits not in
 * (0, KF_STATE_LIMIT_MAX]). */
int kf_fixed_init(struct kf_fixed *kf, const struct kf_params *p);

/* One sample: accel_in[i] is the acceleration of axis i in micro-g (the unit of
 * mpcal_sample.accel). Prediction, then the measurement update (or, during the
 * initial rest of par.level_samples, the sum of the gravity reference).
 * Bounded work, no allocation, no floating point. `out` may be NULL. */
void kf_fixed_update(struct kf_fixed *kf, const int32_t accel_in[3], struct kf_fixed_out *out);

/* Change the model (e.g. dt refined to the measured sample interval, or new
 * noise values) keeping state and covariance; p0 is not used. Returns 0, or
 * -1 (and changes nothing) for invalid parameters. Use this rather than
 * assigning kf->par: derived values are recomputed here. */
int kf_fixed_set_params(struct kf_fixed *kf, const struct kf_params *p);

void kf_fixed_clear_flags(struct kf_fixed *kf);

/* 1 while the initial rest is being averaged into the gravity reference (the
 * outputs are then the mean of the rest so far and v = p = 0), else 0. */
int kf_fixed_levelling(const struct kf_fixed *kf);

/* The gain of the last update: j = 0 K_p (Q32, in dt^2), 1 K_v (Q32, in dt),
 * 2 K_a (Q48); 0 for another j. */
int64_t kf_fixed_gain(const struct kf_fixed *kf, int j);

/* The outputs in the units of mpcal_sample (1e-6 m/s^2, 1e-6 m/s, 1e-6 m),
 * saturated to int32 with the KF_FLAG_ACC/VEL/POS bits of what did not fit
 * returned (0 if all fit). Integer only; cost about 9 multiplications. */
uint32_t kf_fixed_to_micro_si(const struct kf_fixed *kf, const struct kf_fixed_out *o,
                              int32_t acc[3], int32_t vel[3], int32_t pos[3]);
/* The same for the filter's current state, without a struct kf_fixed_out (the
 * sample loop's form: kf_fixed_update(kf, in, NULL), then this). */
uint32_t kf_fixed_state_micro_si(const struct kf_fixed *kf, int32_t acc[3], int32_t vel[3],
                                 int32_t pos[3]);

#ifdef __cplusplus
}
#endif

#endif
