/* The CAN decoder's sequence and time reconstruction: time references
 * (TIMEREF + EPOCH), checked against the previous one before they are taken;
 * the sample period, measured between references or seeded from the
 * sensor's configuration; the hold queue of samples waiting for their time
 * and the ready queue the caller pops. The frame side is can_decoder.c;
 * README.md, "Transmit order and reassembly", states the rules. */
#include <string.h>

#include "can_decoder_time.h"
/* adis16350_regs.h's adis_write_cmd() trips -Wsign-conversion when gcc 12
 * builds with -fsanitize=undefined (reported to the header's owner); only its
 * timing constants are used here. */
#include "mpcal/adis16350_regs.h"

void mpcal_can_dec_ready_push(struct mpcal_can_decoder *d, const struct mpcal_sample *s,
                              uint32_t gap)
{
	if (d->ready_count == MPCAL_CAN_DEC_READY_MAX) {
		d->ready_head = (d->ready_head + 1) % MPCAL_CAN_DEC_READY_MAX;
		d->ready_count--;
		d->stats.overflow++;
	}
	uint32_t i = (d->ready_head + d->ready_count) % MPCAL_CAN_DEC_READY_MAX;
	d->ready[i] = *s;
	d->ready_gap[i] = gap;
	d->ready_count++;
	d->stats.samples++;
	if (s->flags & MPCAL_SF_NO_TIME)
		d->stats.no_time++;
}

/* ref + k * p_q16 / 2^16 ns, rounded half away from zero, saturated to
 * 0..2^64-1 (counted). |k| <= 2^31 and p_q16 < 2^64: the whole and the
 * fractional nanoseconds are multiplied apart, so no product overflows. */
static uint64_t offset_time(struct mpcal_can_decoder *d, uint64_t ref, int32_t k, uint64_t p_q16)
{
	uint64_t n = k < 0 ? (uint64_t)(-(int64_t)k) : (uint64_t)k;
	uint64_t whole = p_q16 >> 16;
	uint64_t frac = (n * (p_q16 & 0xFFFFu) + 0x8000u) >> 16;
	bool fits = n == 0 || whole <= (UINT64_MAX - frac) / n;
	uint64_t offset = fits ? n * whole + frac : UINT64_MAX;
	if (k >= 0 && offset <= UINT64_MAX - ref)
		return ref + offset;
	if (k < 0 && offset <= ref)
		return ref - offset;
	d->stats.time_saturated++;
	return k >= 0 ? UINT64_MAX : 0;
}

uint64_t mpcal_can_dec_time_of(struct mpcal_can_decoder *d, const struct mpcal_sample *s)
{
	uint64_t p = d->period_ns_q16;
	if (!d->have_period && !d->period_given && !(s->flags & MPCAL_SF_RESAMPLED) &&
	    d->native_period_ns_q16)
		p = d->native_period_ns_q16;
	return offset_time(d, d->ref_t_ns, mpcal_can_seq_diff(s->seq, d->ref_seq), p);
}

void mpcal_can_dec_set_period(struct mpcal_can_decoder *d, uint64_t elapsed_ns, uint32_t samples)
{
	/* (elapsed << 16) / samples, in two parts so the shift cannot overflow;
	 * a period of 2^48 ns (3.3 days) or more saturates. */
	uint64_t q = elapsed_ns / samples, r = elapsed_ns % samples;
	if (q > UINT64_MAX >> 16) {
		d->period_ns_q16 = UINT64_MAX;
		d->stats.time_saturated++;
	} else {
		d->period_ns_q16 = (q << 16) + (r << 16) / samples;
	}
}

/* A sample that leaves the hold: a classic one gets its time now, an FD one
 * has its own. */
static void release_one(struct mpcal_can_decoder *d, bool without_time)
{
	struct mpcal_sample s = d->hold[d->hold_head];
	uint32_t gap = d->hold_gap[d->hold_head];
	bool own_time = d->hold_own_time[d->hold_head];
	d->hold_head = (d->hold_head + 1) % MPCAL_CAN_DEC_HOLD;
	d->hold_count--;
	if (own_time) {
		/* nothing to add */
	} else if (without_time || !d->have_time) {
		s.flags |= MPCAL_SF_NO_TIME;
		s.t_ns = 0;
	} else {
		s.t_ns = mpcal_can_dec_time_of(d, &s);
	}
	if (!d->anchored)
		d->relative_out = true;
	mpcal_can_dec_ready_push(d, &s, gap);
}

void mpcal_can_dec_hold_release(struct mpcal_can_decoder *d, bool without_time)
{
	while (d->hold_count)
		release_one(d, without_time);
}

void mpcal_can_dec_hold_push(struct mpcal_can_decoder *d, const struct mpcal_sample *s,
                             uint32_t gap, bool own_time)
{
	if (d->hold_count == MPCAL_CAN_DEC_HOLD) {
		/* A whole hold buffer without the reference (or the period) it waits
		 * for: give up waiting, so a stream without TIMEREF still decodes;
		 * with a reference the times use the period estimate there is,
		 * without one they are flagged. */
		mpcal_can_dec_hold_release(d, !(d->anchored && d->have_time));
		if (own_time) {
			mpcal_can_dec_ready_push(d, s, gap); /* nothing left to wait behind */
			return;
		}
	}
	uint32_t i = (d->hold_head + d->hold_count) % MPCAL_CAN_DEC_HOLD;
	d->hold[i] = *s;
	d->hold_gap[i] = gap;
	d->hold_own_time[i] = own_time;
	d->hold_count++;
}

/* Native samples are not on a grid: their times wait for the period
 * measured between two references, unless the caller gave one. */
bool mpcal_can_dec_needs_period(const struct mpcal_can_decoder *d, const struct mpcal_sample *s)
{
	return !(s->flags & MPCAL_SF_RESAMPLED) && !d->have_period && !d->period_given;
}

static void try_release_hold(struct mpcal_can_decoder *d)
{
	if (!d->anchored || !d->have_time)
		return;
	for (uint32_t k = 0; k < d->hold_count; k++) {
		uint32_t i = (d->hold_head + k) % MPCAL_CAN_DEC_HOLD;
		if (!d->hold_own_time[i] && mpcal_can_dec_needs_period(d, &d->hold[i]))
			return;
	}
	mpcal_can_dec_hold_release(d, false);
}

void mpcal_can_dec_mark_discontinuity(struct mpcal_can_decoder *d)
{
	if (d->hold_count == 0) {
		d->restart_pending = true; /* finalize marks the next sample */
		return;
	}
	struct mpcal_sample *head = &d->hold[d->hold_head];
	d->stats.missing -= d->hold_gap[d->hold_head];
	d->hold_gap[d->hold_head] = 0;
	if (!(head->flags & MPCAL_SF_CAN_GAP))
		d->stats.gaps++;
	head->flags |= MPCAL_SF_CAN_GAP;
}

/* Moves every sequence number the decoder holds by delta (relative -> absolute
 * numbering, or a correction after a resync). Samples that already went out
 * with relative numbers stay as they are: the next one starts a new count. */
void mpcal_can_dec_shift_seqs(struct mpcal_can_decoder *d, uint32_t delta)
{
	if (d->relative_out && delta != 0)
		mpcal_can_dec_mark_discontinuity(d);
	d->relative_out = false;
	for (unsigned i = 0; i < MPCAL_CAN_DEC_WINDOW; i++)
		if (d->open[i].used)
			d->open[i].s.seq += delta;
	for (uint32_t k = 0; k < d->hold_count; k++)
		d->hold[(d->hold_head + k) % MPCAL_CAN_DEC_HOLD].seq += delta;
	d->newest += delta;
	d->next_seq += delta;
}

/* Whether reference 2 follows reference 1 as the clock says: the samples
 * between them match the elapsed time at period p (ns * 2^16). With a
 * measured period the match must be within half a sample (or 0.1 %, for
 * long gaps and clock drift); with only a nominal period within 1/16 (the
 * 200 Hz grid against a native 204.8 Hz stream is 2.4 %). */
static bool refs_consistent(uint32_t s1, uint64_t t1, uint32_t s2, uint64_t t2, uint64_t p_q16,
                            bool measured)
{
	int32_t k = mpcal_can_seq_diff(s2, s1);
	if (k <= 0 || t2 <= t1 || p_q16 == 0)
		return false;
	double expected = (double)(t2 - t1) * 65536.0 / (double)p_q16;
	double diff = expected - (double)k;
	if (diff < 0)
		diff = -diff;
	double tol = measured ? (double)k / 1000.0 : (double)k / 16.0;
	double floor_tol = measured ? 0.5 : 2.0;
	return diff <= (tol > floor_tol ? tol : floor_tol);
}

void mpcal_can_dec_use_reference(struct mpcal_can_decoder *d, uint32_t rel, uint32_t seq,
                                 uint64_t t_ns)
{
	if (d->anchored && d->have_time) {
		uint64_t p = d->period_ns_q16;
		if (!d->have_period && !d->period_given && d->native_period_ns_q16)
			p = d->native_period_ns_q16;
		bool m = d->have_period || d->period_given;
		if (seq == d->ref_seq && t_ns == d->ref_t_ns) {
			d->stats.duplicates++; /* the reference in use, repeated */
			return;
		}
		if (refs_consistent(seq, t_ns, d->ref_seq, d->ref_t_ns, p, m)) {
			d->stats.late++; /* an earlier reference, overtaken by this one */
			return;
		}
		if (!refs_consistent(d->ref_seq, d->ref_t_ns, seq, t_ns, p, m)) {
			/* A reference that does not follow from the last one is either
			 * damaged or the start of a new stream (daemon restart): take it
			 * only when the next one confirms it. */
			if (!(d->rej_valid &&
			      refs_consistent(d->rej_seq, d->rej_t_ns, seq, t_ns, p, m))) {
				d->rej_valid = true;
				d->rej_seq = seq;
				d->rej_t_ns = t_ns;
				d->stats.bad_refs++;
				return;
			}
			/* Confirmed: a new stream. Everything since the first of the
			 * two was numbered on the old one; renumber it like a stream
			 * joined mid-way, and mark the discontinuity. */
			d->ref_seq = d->rej_seq;
			d->ref_t_ns = d->rej_t_ns;
			d->have_period = false;
			d->anchored = false;
			mpcal_can_dec_mark_discontinuity(d);
			d->stats.resyncs++;
		}
	}
	d->rej_valid = false;
	if (!d->anchored) {
		/* Everything so far was numbered relative to the first counter. */
		mpcal_can_dec_shift_seqs(d, seq - rel);
		d->anchored = true;
	} else if (rel != seq) {
		/* The counter extension guessed the wrong lap (more than 127 samples
		 * lost, and the time agrees): trust the reference. */
		d->stats.resyncs++;
		uint32_t delta = seq - rel;
		for (unsigned i = 0; i < MPCAL_CAN_DEC_WINDOW; i++)
			if (d->open[i].used)
				d->open[i].s.seq += delta;
		d->newest += delta;
	}
	if (d->have_time) {
		int32_t k = mpcal_can_seq_diff(seq, d->ref_seq);
		if (k > 0 && t_ns > d->ref_t_ns) {
			mpcal_can_dec_set_period(d, t_ns - d->ref_t_ns, (uint32_t)k);
			d->have_period = true;
		}
	}
	d->ref_seq = seq;
	d->ref_t_ns = t_ns;
	d->have_time = true;
	d->stats.timerefs++;
	try_release_hold(d);
}

/* Until two references give the measured period, the sensor's nominal one
 * (SMPL_PRD: (NS + 1) base periods) is a better guess for a native stream
 * than the 200 Hz grid. */
void mpcal_can_dec_seed_period(struct mpcal_can_decoder *d, uint16_t smpl_prd)
{
	if (d->have_period || d->period_given)
		return;
	double tb = (smpl_prd & ADIS_SMPL_PRD_SLOW_TB) ? ADIS_TB_SLOW_S : ADIS_TB_FAST_S;
	double ns = tb * 1e9 * (double)((smpl_prd & ADIS_SMPL_PRD_NS_MASK) + 1u);
	d->native_period_ns_q16 = (uint64_t)(ns * 65536.0 + 0.5);
}

void mpcal_can_dec_resolve_pending(struct mpcal_can_decoder *d)
{
	/* The EPOCH page of the last TIMEREF never came. With an earlier reference
	 * the high bits follow from continuity: take the values nearest to it. */
	if (!d->pend_valid)
		return;
	d->pend_valid = false;
	if (!d->anchored || !d->have_time)
		return;
	uint32_t seq = (d->ref_seq & 0xFF000000u) | d->pend_seq_lo24;
	int32_t ds = mpcal_can_seq_diff(seq, d->ref_seq);
	if (ds < -(1 << 23))
		seq += 1u << 24;
	else if (ds > (1 << 23))
		seq -= 1u << 24;
	uint64_t t = (d->ref_t_ns & 0xFFFFFFFF00000000ull) | d->pend_t_lo;
	if (t < d->ref_t_ns && d->ref_t_ns - t > 0x80000000ull && t <= UINT64_MAX - 0x100000000ull)
		t += 0x100000000ull;
	else if (t > d->ref_t_ns && t - d->ref_t_ns > 0x80000000ull && t >= 0x100000000ull)
		t -= 0x100000000ull;
	mpcal_can_dec_use_reference(d, d->pend_rel, seq, t);
}
