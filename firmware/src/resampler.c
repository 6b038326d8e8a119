/* 200 Hz resampler (see adisd/resampler.h). */
#include "adisd/resampler.h"

#include <string.h>

#include "mpcal/adis16350_regs.h"
#include "mpcal/fixed_point.h"
#include "mpcal/sample.h"

#define Q8      256
#define ONE_Q16 65536LL
#define ONE_Q30 (1LL << 30)
/* PLL: phase gain 1/32, frequency gain 1/2048 (close to critical damping,
 * beta = alpha^2/2). After ACQ samples of endpoint regression. */
#define PLL_ALPHA_SHIFT 5
#define PLL_BETA_SHIFT  11
#define ACQ_SAMPLES     64u

void adisd_rs_init(struct adisd_resampler *r, enum adisd_rs_kind kind, int64_t nominal_period_ns)
{
	memset(r, 0, sizeof(*r));
	r->kind = kind;
	r->nominal_period_ns = nominal_period_ns;
}

void adisd_rs_restart(struct adisd_resampler *r)
{
	r->started = false;
	r->n_track = 0;
	for (unsigned i = 0; i < ADISD_RS_HIST; i++)
		r->hist_valid[i] = false;
	r->pending_gap = true;
}

int64_t adisd_rs_period_ns(const struct adisd_resampler *r)
{
	if (!r->started || r->period_q8 <= 0)
		return r->nominal_period_ns;
	return (r->period_q8 + Q8 / 2) / Q8;
}

static void track(struct adisd_resampler *r, uint64_t k, int64_t t_ns)
{
	if (!r->started) {
		r->started = true;
		if (!r->grid_started) {
			/* The time origin is set once per run so grid times stay exact. */
			r->t0_ns = t_ns;
		}
		r->k0 = k;
		r->k_last = k;
		r->phase_q8 = (t_ns - r->t0_ns) * Q8;
		r->period_q8 = r->nominal_period_ns * Q8;
		r->n_track = 1;
		return;
	}
	uint64_t steps = k - r->k_last;
	int64_t meas = (t_ns - r->t0_ns) * Q8;
	if (r->n_track < ACQ_SAMPLES) {
		/* Acquisition: the period from the first and the latest edge, the
		 * phase from the latest edge. */
		r->period_q8 =
		    (meas - (r->phase_q8 - (int64_t)(r->k_last - r->k0) * r->period_q8)) /
		    (int64_t)(k - r->k0);
		r->phase_q8 = meas;
	} else {
		int64_t pred = r->phase_q8 + (int64_t)steps * r->period_q8;
		int64_t err = meas - pred;
		/* A stamp far off the prediction (a late interrupt, a timer tick)
		 * moves the loop by at most an eighth of a period. */
		int64_t lim = r->period_q8 / 8;
		if (err > lim || err < -lim) {
			r->st.phase_clamped++;
			err = err > lim ? lim : -lim;
		}
		r->phase_q8 = pred + err / (1 << PLL_ALPHA_SHIFT);
		r->period_q8 += err / ((int64_t)(1 << PLL_BETA_SHIFT) * (int64_t)steps);
		r->st.last_err_q8 = err;
	}
	/* The sensor's oscillator is within a fraction of a percent of nominal:
	 * an estimate outside +-5 % comes from bad stamps, not from the sensor. */
	int64_t pmin = r->nominal_period_ns * Q8 / 100 * 95,
	        pmax = r->nominal_period_ns * Q8 / 100 * 105;
	if (r->period_q8 < pmin || r->period_q8 > pmax) {
		r->st.phase_clamped++;
		r->period_q8 = r->period_q8 < pmin ? pmin : pmax;
	}
	r->k_last = k;
	r->n_track++;
}

void adisd_rs_weights(enum adisd_rs_kind kind, int32_t mu_q16, int64_t w[4])
{
	int64_t m = mu_q16;
	if (kind == ADISD_RS_LINEAR) {
		w[0] = 0;
		w[2] = m << 14;
		w[1] = ONE_Q30 - w[2];
		w[3] = 0;
		return;
	}
	/* Lagrange through x = -1, 0, 1, 2 at x = mu (all Q16; products Q48). */
	int64_t ap1 = m + ONE_Q16, am1 = m - ONE_Q16, am2 = m - 2 * ONE_Q16;
	int64_t p01 = (m * am1) >> 2;                       /* Q30 */
	int64_t wm1 = -((p01 * am2) >> 16) / 6;             /* -mu(mu-1)(mu-2)/6 */
	int64_t w2 = ((p01 * ap1) >> 16) / 6;               /* (mu+1)mu(mu-1)/6 */
	int64_t w1 = -((((ap1 * m) >> 2) * am2) >> 16) / 2; /* -(mu+1)mu(mu-2)/2 */
	w[0] = wm1;
	w[2] = w1;
	w[3] = w2;
	w[1] = ONE_Q30 - wm1 - w1 - w2; /* weights sum to exactly one: DC gain 1 */
}

/* The output sample at mu between y[1] and y[2]. The gyro and accelerometer
 * words are interpolated like the scaled values (rounded to whole LSB, with the
 * ND/EA bits of the nearer sample); supply and temperature words, which change
 * by less than an LSB per sample, are the nearer sample's words as read. */
static void combine(const struct mpcal_sample *const y[4], const int32_t *const v[4],
                    const int64_t w64[4], int nearest, struct mpcal_sample *o)
{
	const struct mpcal_sample *n = y[nearest];
	const int32_t w0 = (int32_t)w64[0], w1 = (int32_t)w64[1], w2 = (int32_t)w64[2],
	              w3 = (int32_t)w64[3];
	uint32_t sat = 0;
	int64_t r[12];
	/* Half up, not ties to even: see "Rounding" in mpcal/fixed_point.h. */
	for (int c = 0; c < 12; c++)
		r[c] =
		    mpcal_fx_rshift_round_half_up((int64_t)w0 * v[0][c] + (int64_t)w1 * v[1][c] +
		                                      (int64_t)w2 * v[2][c] + (int64_t)w3 * v[3][c],
		                                  30);
	/* Saturation is rare (a cubic overshoot at a range limit): one range test
	 * of the twelve sums, and the counting clamps only when one is out. The
	 * 14-bit words can only leave the word range, the values int32. */
	bool in_range = true;
	for (int c = 0; c < 6; c++)
		in_range &= r[c] >= -8192 && r[c] <= 8191;
	for (int c = 6; c < 12; c++)
		in_range &= r[c] >= INT32_MIN && r[c] <= INT32_MAX;
	if (!in_range) {
		for (int c = 0; c < 6; c++)
			r[c] = mpcal_fx_clamp64(r[c], -8192, 8191, &sat);
		for (int c = 6; c < 12; c++)
			r[c] = mpcal_fx_sat32(r[c], &sat);
	}
	*o = *n;
	for (unsigned c = 0; c < 6; c++) {
		const unsigned ch = MPCAL_RAW_GYRO_X + c;
		o->raw[ch] = (uint16_t)(((uint32_t)(int32_t)r[c] & ADIS_OUT_MASK14) |
		                        (n->raw[ch] & (ADIS_OUT_ND | ADIS_OUT_EA)));
	}
	for (unsigned c = 0; c < 3; c++) {
		o->accel[c] = (int32_t)r[6 + c];
		o->gyro[c] = (int32_t)r[9 + c];
	}
	/* The two samples that bracket the grid time decide flags and STATUS. */
	const struct mpcal_sample *a = y[1], *b = y[2];
	o->flags = (a->flags | b->flags) & MPCAL_SF_FIRMWARE_MASK;
	o->flags &= ~(uint32_t)MPCAL_SF_GAP;
	o->flags |= MPCAL_SF_RESAMPLED;
	if (sat)
		o->flags |= MPCAL_SF_CAL_SAT;
	o->status = (uint16_t)(a->status | b->status);
	o->present = a->present & b->present;
	if ((a->present | b->present) & MPCAL_P_STATUS)
		o->present |= MPCAL_P_STATUS;
	o->kf_sat = (uint16_t)(a->kf_sat | b->kf_sat);
}

unsigned adisd_rs_push(struct adisd_resampler *r, uint64_t k, const struct mpcal_sample *s,
                       struct mpcal_sample *out, unsigned max_out)
{
	r->st.in++;
	if (r->started && k <= r->k_last)
		return 0; /* not newer: nothing to learn */
	track(r, k, (int64_t)s->t_ns);
	if (max_out == 0)
		return 0; /* clock tracking only (--rate native): no grid, no history */
	unsigned slot = (unsigned)(k & (ADISD_RS_HIST - 1u));
	r->hist[slot] = *s;
	int32_t *hv = r->hist_v[slot];
	for (unsigned c = 0; c < 6; c++)
		hv[c] = mpcal_raw14(s->raw[MPCAL_RAW_GYRO_X + c]);
	memcpy(&hv[6], s->accel, sizeof s->accel);
	memcpy(&hv[9], s->gyro, sizeof s->gyro);
	r->hist_k[slot] = k;
	r->hist_valid[slot] = true;

	const int lead = r->kind == ADISD_RS_CUBIC ? 2 : 1; /* samples needed after floor(u) */
	const int lag = r->kind == ADISD_RS_CUBIC ? 1 : 0;  /* and before it */
	if (!r->grid_started) {
		/* First grid point: the first multiple of 5 ms that the history
		 * covers once `lead` more samples arrive. */
		int64_t t_first = r->t0_ns + (r->phase_q8 + (int64_t)lag * r->period_q8) / Q8;
		r->g_next_ns = (t_first / ADISD_GRID_NS + 1) * ADISD_GRID_NS;
		r->grid_started = true;
	}
	unsigned n_out = 0;
	/* Each pass emits a grid point or jumps over missing ones; a handful of
	 * passes covers any push (bounded work). */
	for (unsigned pass = 0; n_out < max_out && pass < 2 * max_out + 2; pass++) {
		/* Fractional index of the grid time relative to k_last, Q16. */
		int64_t dt_q8 = (r->g_next_ns - r->t0_ns) * Q8 - r->phase_q8;
		int64_t du_q16 = (dt_q8 * ONE_Q16) / r->period_q8;
		/* floor division, for negative du too */
		int64_t fl = du_q16 >= 0 ? du_q16 / ONE_Q16 : -((-du_q16 + ONE_Q16 - 1) / ONE_Q16);
		if (fl + lead > 0)
			break; /* the samples after the grid time have not come yet */
		int32_t mu = (int32_t)(du_q16 - fl * ONE_Q16);
		int64_t i0 = (int64_t)k + fl;
		const struct mpcal_sample *y[4];
		const int32_t *yv[4];
		bool ok = true;
		for (int i = 0; i < 4; i++) {
			int64_t idx = i0 - 1 + i;
			if (r->kind == ADISD_RS_LINEAR && (i == 0 || i == 3)) {
				idx = i0 + (i == 3 ? 1 : 0); /* unused, weight 0 */
			}
			unsigned sl = (unsigned)((uint64_t)idx & (ADISD_RS_HIST - 1u));
			if (idx < 0 || !r->hist_valid[sl] || r->hist_k[sl] != (uint64_t)idx) {
				ok = false;
				break;
			}
			y[i] = &r->hist[sl];
			yv[i] = r->hist_v[sl];
		}
		if (ok) {
			int64_t w[4];
			adisd_rs_weights(r->kind, mu, w);
			combine(y, yv, w, mu < ONE_Q16 / 2 ? 1 : 2, &out[n_out]);
			out[n_out].t_ns = (uint64_t)r->g_next_ns;
			out[n_out].seq = r->seq_next;
			if (r->pending_gap)
				out[n_out].flags |= MPCAL_SF_GAP;
			r->pending_gap = false;
			n_out++;
			r->st.out++;
			r->g_next_ns += ADISD_GRID_NS;
			r->seq_next++;
			continue;
		}
		/* A neighbour is missing. Jump in one step to the first grid point
		 * the contiguous run of samples ending at k covers, so an outage of
		 * any length costs constant work; the skipped points keep their
		 * sequence numbers unused. */
		uint64_t run = 1;
		while (run < ADISD_RS_HIST && k >= run) {
			unsigned sl = (unsigned)((k - run) & (ADISD_RS_HIST - 1u));
			if (!r->hist_valid[sl] || r->hist_k[sl] != k - run)
				break;
			run++;
		}
		int64_t back = (int64_t)run - 1 - lag; /* samples from k back to the first usable */
		int64_t t_ok = r->t0_ns + (r->phase_q8 - back * r->period_q8) / Q8;
		int64_t g_new = (t_ok / ADISD_GRID_NS + 1) * ADISD_GRID_NS;
		if (g_new <= r->g_next_ns)
			g_new = r->g_next_ns + ADISD_GRID_NS;
		int64_t n_skip = (g_new - r->g_next_ns) / ADISD_GRID_NS;
		r->st.skipped += (uint64_t)n_skip;
		r->seq_next += (uint32_t)n_skip;
		r->g_next_ns = g_new;
		r->pending_gap = true;
	}
	return n_out;
}
