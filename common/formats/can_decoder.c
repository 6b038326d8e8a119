/* Reassembles adisd's CAN frames into samples (host side: candump logs and
 * live capture).
 *
 * Frames of one sample share the 8-bit counter (sequence bits 7:0). The
 * decoder extends it to 32 bits against the newest sequence seen (nearest
 * match, so up to 127 samples may be lost between two frames), keeps a window
 * of MPCAL_CAN_DEC_WINDOW samples open so frames reordered across samples
 * still land in the right one, and emits samples strictly in sequence order.
 * TIMEREF + EPOCH give the absolute sequence and the board time; completed
 * samples are held (in order) while the time is not known yet: before the
 * first pair (relative numbering, renumbered when it comes), for native
 * samples until two references give the period, and after a reference that
 * does not follow from the previous one until the next confirms either.
 * README.md, "Transmit order and reassembly", states the rules.
 */
#include <string.h>

#include "can_internal.h"
#include "le.h"
/* adis16350_regs.h's adis_write_cmd() trips -Wsign-conversion when gcc 12
 * builds with -fsanitize=undefined (reported to the header's owner); only its
 * timing constants are used here. */
#include "mpcal/adis16350_regs.h"
#include "mpcal/can_layout.h"

#define DEFAULT_PERIOD_NS 5000000u /* the 200.000 Hz grid */

void mpcal_can_decoder_init(struct mpcal_can_decoder *d, const struct mpcal_can_config *cfg,
                            uint64_t nominal_period_ns)
{
	memset(d, 0, sizeof(*d));
	if (cfg)
		d->cfg = *cfg;
	else
		mpcal_can_config_default(&d->cfg);
	d->period_given = nominal_period_ns != 0;
	d->nominal_period_ns = nominal_period_ns ? nominal_period_ns : DEFAULT_PERIOD_NS;
	d->period_ns_q16 = d->nominal_period_ns << 16;
}

void mpcal_can_decoder_set_sens_avg(struct mpcal_can_decoder *d, uint16_t sens_avg)
{
	d->sens_avg = sens_avg;
	d->sens_avg_known = mpcal_gyro_units_per_lsb(sens_avg) != 0;
}

static int32_t sdiff(uint32_t a, uint32_t b)
{
	/* a - b as a signed distance on the 32-bit sequence circle. */
	uint32_t d = a - b;
	return d <= 0x7FFFFFFFu ? (int32_t)d : -(int32_t)(~d) - 1;
}

static uint32_t extend_counter(struct mpcal_can_decoder *d, uint8_t c)
{
	if (!d->have_ref)
		return c;
	unsigned fwd = ((unsigned)c - (d->newest & 0xFFu)) & 0xFFu; /* 0..255 steps ahead */
	return fwd < 128u ? d->newest + fwd : d->newest - (256u - fwd);
}

/* ---- ready / hold queues */

static void ready_push(struct mpcal_can_decoder *d, const struct mpcal_sample *s, uint32_t gap)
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

static uint64_t time_of(const struct mpcal_can_decoder *d, const struct mpcal_sample *s)
{
	int64_t k = sdiff(s->seq, d->ref_seq);
	uint64_t p = d->period_ns_q16;
	if (!d->have_period && !d->period_given && !(s->flags & MPCAL_SF_RESAMPLED) &&
	    d->native_period_ns_q16)
		p = d->native_period_ns_q16;
	/* p is ns * 2^16; split into whole and fractional ns so k * p cannot
	 * overflow for any sequence distance. */
	int64_t whole = k * (int64_t)(p >> 16);
	int64_t frac = (k * (int64_t)(p & 0xFFFFu) + (k >= 0 ? 0x8000 : -0x8000)) / 65536;
	return (uint64_t)((int64_t)d->ref_t_ns + whole + frac);
}

static void hold_release(struct mpcal_can_decoder *d, bool without_time)
{
	while (d->hold_count) {
		struct mpcal_sample s = d->hold[d->hold_head];
		uint32_t gap = d->hold_gap[d->hold_head];
		d->hold_head = (d->hold_head + 1) % MPCAL_CAN_DEC_HOLD;
		d->hold_count--;
		if (without_time || !d->have_time) {
			s.flags |= MPCAL_SF_NO_TIME;
			s.t_ns = 0;
		} else {
			s.t_ns = time_of(d, &s);
		}
		ready_push(d, &s, gap);
	}
}

static void hold_push(struct mpcal_can_decoder *d, const struct mpcal_sample *s, uint32_t gap)
{
	if (d->hold_count == MPCAL_CAN_DEC_HOLD) {
		/* A whole hold buffer without the reference (or the period) it waits
		 * for: give up waiting, so a stream without TIMEREF still decodes;
		 * with a reference the times use the period estimate there is,
		 * without one they are flagged. */
		hold_release(d, !(d->anchored && d->have_time));
	}
	uint32_t i = (d->hold_head + d->hold_count) % MPCAL_CAN_DEC_HOLD;
	d->hold[i] = *s;
	d->hold_gap[i] = gap;
	d->hold_count++;
}

/* ---- sample completion */

static uint8_t expected_kinds(const struct mpcal_can_decoder_slot *sl)
{
	/* The packer sends the optional frames (TEMP, KF) before ACCEL and GYRO,
	 * so a sample is complete once both of those are in. */
	if (sl->have & MPCAL_CAN_DEC_HAVE_FD)
		return MPCAL_CAN_DEC_HAVE_FD;
	return MPCAL_CAN_DEC_HAVE_ACCEL | MPCAL_CAN_DEC_HAVE_GYRO;
}

static bool rebuild_axis(int32_t *value, uint16_t *raw, int32_t units_per_lsb)
{
	/* A nominal-scale value is raw * units_per_lsb; the wire rounded it to a
	 * step finer than one LSB, so rounding back to the LSB is exact. */
	int64_t v = *value;
	int64_t a = v < 0 ? -v : v;
	int64_t r = (a + units_per_lsb / 2) / units_per_lsb;
	if (v < 0)
		r = -r;
	if (r < -8192 || r > 8191)
		return false;
	*value = (int32_t)(r * units_per_lsb);
	*raw = (uint16_t)((uint32_t)r & 0x3FFFu);
	return true;
}

/* Native samples are not on a grid: their times wait for the period
 * measured between two references, unless the caller gave one. */
static bool needs_period(const struct mpcal_can_decoder *d, const struct mpcal_sample *s)
{
	return !(s->flags & MPCAL_SF_RESAMPLED) && !d->have_period && !d->period_given;
}

static void try_release_hold(struct mpcal_can_decoder *d)
{
	if (!d->anchored || !d->have_time)
		return;
	for (uint32_t k = 0; k < d->hold_count; k++)
		if (needs_period(d, &d->hold[(d->hold_head + k) % MPCAL_CAN_DEC_HOLD]))
			return;
	hold_release(d, false);
}

static void finalize(struct mpcal_can_decoder *d, struct mpcal_can_decoder_slot *sl)
{
	struct mpcal_sample s = sl->s;
	uint8_t st = sl->status;
	uint8_t exp = expected_kinds(sl);
	if ((sl->have & exp) != exp) {
		s.flags |= MPCAL_SF_INCOMPLETE;
		d->stats.incomplete++;
	}
	if (st & MPCAL_CAN_ST_EA)
		s.flags |= MPCAL_SF_EA;
	if (st & MPCAL_CAN_ST_GAP)
		s.flags |= MPCAL_SF_GAP;
	if (st & MPCAL_CAN_ST_RESAMPLED)
		s.flags |= MPCAL_SF_RESAMPLED;
	if (st & MPCAL_CAN_ST_KF_SAT)
		s.flags |= MPCAL_SF_KF_SAT;
	if (st & MPCAL_CAN_ST_STALE)
		s.flags |= MPCAL_SF_STALE;
	if (st & MPCAL_CAN_ST_RECOVERED)
		s.flags |= MPCAL_SF_RECOVERED;
	if (st & MPCAL_CAN_ST_SAT)
		s.flags |= MPCAL_SF_WIRE_SAT;
	if (!(sl->have & MPCAL_CAN_DEC_HAVE_FD)) {
		if (sl->cal & MPCAL_CAN_DEC_HAVE_ACCEL)
			s.flags |= MPCAL_SF_ACCEL_CAL;
		if (sl->cal & MPCAL_CAN_DEC_HAVE_GYRO)
			s.flags |= MPCAL_SF_GYRO_CAL;
		if (sl->have & (MPCAL_CAN_DEC_HAVE_KF_ACC | MPCAL_CAN_DEC_HAVE_KF_VEL |
		                MPCAL_CAN_DEC_HAVE_KF_POS))
			s.flags |= MPCAL_SF_KF_ON;
	}
	/* Raw words back from nominal-scale native samples. */
	if (!(s.flags & MPCAL_SF_RESAMPLED)) {
		if ((s.present & MPCAL_P_ACCEL) && !(s.flags & MPCAL_SF_ACCEL_CAL)) {
			for (unsigned i = 0; i < 3; i++) {
				int32_t w = s.accel[i] / MPCAL_CAN_ACCEL_UNITS_PER_BIT;
				if (w == MPCAL_CAN_WIRE_MAX || w == -MPCAL_CAN_WIRE_MAX)
					continue; /* possibly clamped */
				unsigned ri = (unsigned)MPCAL_RAW_ACCEL_X + i;
				if (rebuild_axis(&s.accel[i], &s.raw[ri],
				                 MPCAL_ACCEL_UNITS_PER_LSB)) {
					s.present |= MPCAL_P_RAW(ri);
					s.flags |= MPCAL_SF_RAW_REBUILT;
				}
			}
		}
		int32_t gupl = d->sens_avg_known ? mpcal_gyro_units_per_lsb(d->sens_avg) : 0;
		if (gupl && (s.present & MPCAL_P_GYRO) && !(s.flags & MPCAL_SF_GYRO_CAL)) {
			for (unsigned i = 0; i < 3; i++) {
				int32_t w = s.gyro[i] / MPCAL_CAN_GYRO_UNITS_PER_BIT;
				if (w == MPCAL_CAN_WIRE_MAX || w == -MPCAL_CAN_WIRE_MAX)
					continue;
				unsigned ri = (unsigned)MPCAL_RAW_GYRO_X + i;
				if (rebuild_axis(&s.gyro[i], &s.raw[ri], gupl)) {
					s.present |= MPCAL_P_RAW(ri);
					s.flags |= MPCAL_SF_RAW_REBUILT;
				}
			}
		}
	}
	if (s.present & (MPCAL_P_RAW(MPCAL_RAW_TEMP_X) | MPCAL_P_RAW(MPCAL_RAW_TEMP_Y) |
	                 MPCAL_P_RAW(MPCAL_RAW_TEMP_Z) | MPCAL_P_RAW(MPCAL_RAW_SUPPLY) |
	                 MPCAL_P_RAW(MPCAL_RAW_AUX_ADC)))
		s.flags |= MPCAL_SF_RAW_REBUILT;

	uint32_t gap = 0;
	if (d->have_emitted && sdiff(s.seq, d->next_seq) < 0) {
		/* Renumbered behind what was already emitted (a reference that
		 * disagreed with the counters): never emit out of order. */
		sl->used = false;
		d->stats.late++;
		return;
	}
	if (d->restart_pending) {
		s.flags |= MPCAL_SF_CAN_GAP; /* a discontinuity of unknown size */
		d->stats.gaps++;
		d->restart_pending = false;
	}
	if (d->have_emitted) {
		int32_t dd = sdiff(s.seq, d->next_seq);
		if (dd > 0) {
			gap = (uint32_t)dd;
			s.flags |= MPCAL_SF_CAN_GAP;
			d->stats.gaps++;
			d->stats.missing += gap;
		}
	}
	d->next_seq = s.seq + 1u;
	d->have_emitted = true;
	sl->used = false;

	if (sl->have & MPCAL_CAN_DEC_HAVE_FD) {
		ready_push(d, &s, gap); /* carries its own time */
	} else if (d->anchored && d->have_time && !needs_period(d, &s) && d->hold_count == 0 &&
	           !d->rej_valid) {
		s.t_ns = time_of(d, &s);
		ready_push(d, &s, gap);
	} else {
		hold_push(d, &s, gap);
	}
}

static struct mpcal_can_decoder_slot *lowest_open(struct mpcal_can_decoder *d)
{
	struct mpcal_can_decoder_slot *lo = NULL;
	for (unsigned i = 0; i < MPCAL_CAN_DEC_WINDOW; i++) {
		struct mpcal_can_decoder_slot *sl = &d->open[i];
		if (sl->used && (!lo || sdiff(sl->s.seq, lo->s.seq) < 0))
			lo = sl;
	}
	return lo;
}

/* Emits what can be emitted: the lowest open sample when it is complete and
 * next in sequence, and anything that fell out of the window. */
static void drain(struct mpcal_can_decoder *d)
{
	for (;;) {
		struct mpcal_can_decoder_slot *lo = lowest_open(d);
		if (!lo)
			return;
		bool old = sdiff(d->newest, lo->s.seq) >= (int32_t)MPCAL_CAN_DEC_WINDOW;
		uint8_t exp = expected_kinds(lo);
		bool complete = (lo->have & exp) == exp;
		bool in_order = !d->have_emitted || lo->s.seq == d->next_seq;
		if (old || (complete && in_order))
			finalize(d, lo);
		else
			return;
	}
}

static struct mpcal_can_decoder_slot *slot_for(struct mpcal_can_decoder *d, uint32_t seq)
{
	for (unsigned i = 0; i < MPCAL_CAN_DEC_WINDOW; i++)
		if (d->open[i].used && d->open[i].s.seq == seq)
			return &d->open[i];
	for (;;) {
		for (unsigned i = 0; i < MPCAL_CAN_DEC_WINDOW; i++) {
			struct mpcal_can_decoder_slot *sl = &d->open[i];
			if (!sl->used) {
				memset(sl, 0, sizeof(*sl));
				sl->used = true;
				sl->s.seq = seq;
				return sl;
			}
		}
		finalize(d, lowest_open(d)); /* window full */
	}
}

/* Moves every sequence number the decoder holds by delta (relative -> absolute
 * numbering, or a correction after a resync). */
static void shift_seqs(struct mpcal_can_decoder *d, uint32_t delta)
{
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
	int32_t k = sdiff(s2, s1);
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

static void use_reference(struct mpcal_can_decoder *d, uint32_t rel, uint32_t seq, uint64_t t_ns)
{
	if (d->anchored && d->have_time) {
		uint64_t p = d->period_ns_q16;
		if (!d->have_period && !d->period_given && d->native_period_ns_q16)
			p = d->native_period_ns_q16;
		bool m = d->have_period || d->period_given;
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
			if (d->hold_count) {
				d->hold_gap[d->hold_head] = 0;
				d->hold[d->hold_head].flags |= MPCAL_SF_CAN_GAP;
				d->stats.gaps++;
			} else {
				d->restart_pending = true;
			}
			d->stats.resyncs++;
		}
	}
	d->rej_valid = false;
	if (!d->anchored) {
		/* Everything so far was numbered relative to the first counter. */
		shift_seqs(d, seq - rel);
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
		int32_t k = sdiff(seq, d->ref_seq);
		if (k > 0 && t_ns > d->ref_t_ns) {
			d->period_ns_q16 = ((t_ns - d->ref_t_ns) << 16) / (uint64_t)k;
			d->have_period = true;
		}
	}
	d->ref_seq = seq;
	d->ref_t_ns = t_ns;
	d->have_time = true;
	d->stats.timerefs++;
	try_release_hold(d);
}

/* Note a data-frame sequence; returns false for a frame of an emitted sample. */
static bool note_seq(struct mpcal_can_decoder *d, uint32_t seq)
{
	if (d->have_emitted && sdiff(seq, d->next_seq) < 0) {
		d->stats.late++;
		return false;
	}
	if (!d->have_ref || sdiff(seq, d->newest) > 0)
		d->newest = seq;
	d->have_ref = true;
	return true;
}

static void get_triplet(const uint8_t *p, int32_t out[3], int32_t upb, bool *any)
{
	*any = false;
	for (unsigned i = 0; i < 3; i++) {
		int16_t w = mpcal_get_le16s(p + 2 * i);
		if (w == MPCAL_CAN_WIRE_NA) {
			out[i] = 0;
			continue;
		}
		out[i] = (int32_t)w * upb;
		*any = true;
	}
}

static void get_temps(const uint8_t *p, struct mpcal_sample *s)
{
	for (unsigned i = 0; i < 3; i++) {
		int16_t w = mpcal_get_le16s(p + 2 * i);
		if (w == MPCAL_CAN_WIRE_NA)
			continue;
		unsigned ri = (unsigned)MPCAL_RAW_TEMP_X + i;
		s->raw[ri] = mpcal_can_temp_from_wire(w);
		s->present |= MPCAL_P_RAW(ri);
	}
}

enum kind {
	K_ACCEL,
	K_GYRO,
	K_TEMP,
	K_TIMEREF,
	K_KF_ACC,
	K_KF_VEL,
	K_KF_POS,
	K_HEALTH,
	K_FD,
	K_NONE
};

static enum kind classify(struct mpcal_can_decoder *d, uint32_t id)
{
	static const uint32_t base[] = {
	    MPCAL_CAN_ID_ACCEL,   MPCAL_CAN_ID_GYRO,   MPCAL_CAN_ID_TEMP,
	    MPCAL_CAN_ID_TIMEREF, MPCAL_CAN_ID_KF_ACC, MPCAL_CAN_ID_KF_VEL,
	    MPCAL_CAN_ID_KF_POS,  MPCAL_CAN_ID_HEALTH, MPCAL_CAN_ID_FD_SAMPLE};
	if (d->cfg.node_id == 0) {
		/* Node id 0: take the node of the first ACCEL, GYRO or FD_SAMPLE
		 * frame seen (ids that only adisd's sample frames use). */
		static const uint32_t lock[] = {MPCAL_CAN_ID_ACCEL, MPCAL_CAN_ID_GYRO,
		                                MPCAL_CAN_ID_FD_SAMPLE};
		for (unsigned k = 0; k < sizeof(lock) / sizeof(lock[0]); k++)
			if (id > lock[k] && id <= lock[k] + MPCAL_CAN_NODE_MAX)
				d->cfg.node_id = (uint8_t)(id - lock[k]);
		if (d->cfg.node_id == 0)
			return K_NONE;
	}
	for (unsigned k = 0; k < sizeof(base) / sizeof(base[0]); k++)
		if (id == base[k] + d->cfg.node_id)
			return (enum kind)k;
	return K_NONE;
}

static int push_fd(struct mpcal_can_decoder *d, const struct mpcal_can_frame *f)
{
	if (f->len != MPCAL_CAN_FD_LEN && f->len != MPCAL_CAN_FD_LEN_KF) {
		d->stats.malformed++;
		return MPCAL_CAN_E_LENGTH;
	}
	const uint8_t *p = f->data;
	uint32_t seq = (uint32_t)p[0] | ((uint32_t)p[2] << 8) | ((uint32_t)p[3] << 16) |
	               ((uint32_t)p[4] << 24);
	if (!d->anchored) {
		uint32_t rel = extend_counter(d, p[0]);
		if (d->have_ref)
			shift_seqs(d, seq - rel);
		d->anchored = true;
	}
	if (!note_seq(d, seq))
		return 0;
	struct mpcal_can_decoder_slot *sl = slot_for(d, seq);
	if (sl->have) {
		d->stats.duplicates++;
		return 0;
	}
	struct mpcal_sample *s = &sl->s;
	sl->have = MPCAL_CAN_DEC_HAVE_FD;
	sl->status = p[1];
	uint8_t content = p[5];
	s->t_ns = mpcal_get_le64(&p[6]);
	bool any;
	get_triplet(&p[14], s->accel, MPCAL_CAN_ACCEL_UNITS_PER_BIT, &any);
	if (any)
		s->present |= MPCAL_P_ACCEL;
	get_triplet(&p[20], s->gyro, MPCAL_CAN_GYRO_UNITS_PER_BIT, &any);
	if (any)
		s->present |= MPCAL_P_GYRO;
	get_temps(&p[26], s);
	if (content & MPCAL_CAN_FD_ACCEL_CAL)
		s->flags |= MPCAL_SF_ACCEL_CAL;
	if (content & MPCAL_CAN_FD_GYRO_CAL)
		s->flags |= MPCAL_SF_GYRO_CAL;
	if (content & MPCAL_CAN_FD_KF_ON)
		s->flags |= MPCAL_SF_KF_ON;
	if (content & MPCAL_CAN_FD_TEMP_COMP)
		s->flags |= MPCAL_SF_TEMP_COMP;
	if (content & MPCAL_CAN_FD_CAL_SAT)
		s->flags |= MPCAL_SF_CAL_SAT;
	if ((content & MPCAL_CAN_FD_HAS_KF) && f->len == MPCAL_CAN_FD_LEN_KF) {
		get_triplet(&p[32], s->kf_acc, MPCAL_CAN_KF_ACC_UNITS_PER_BIT, &any);
		if (any)
			s->present |= MPCAL_P_KF_ACC;
		get_triplet(&p[38], s->kf_vel, MPCAL_CAN_KF_VEL_UNITS_PER_BIT, &any);
		if (any)
			s->present |= MPCAL_P_KF_VEL;
		get_triplet(&p[44], s->kf_pos, MPCAL_CAN_KF_POS_UNITS_PER_BIT, &any);
		if (any)
			s->present |= MPCAL_P_KF_POS;
		uint16_t w = mpcal_get_le16(&p[50]);
		if (w != MPCAL_CAN_RAW_NA) {
			s->raw[MPCAL_RAW_SUPPLY] = w;
			s->present |= MPCAL_P_RAW(MPCAL_RAW_SUPPLY);
		}
		w = mpcal_get_le16(&p[52]);
		if (w != MPCAL_CAN_RAW_NA) {
			s->raw[MPCAL_RAW_AUX_ADC] = w;
			s->present |= MPCAL_P_RAW(MPCAL_RAW_AUX_ADC);
		}
		s->status = mpcal_get_le16(&p[54]);
		if (s->status)
			s->present |= MPCAL_P_STATUS;
		s->kf_sat = mpcal_get_le16(&p[56]);
	}
	drain(d);
	return 0;
}

/* Until two references give the measured period, the sensor's nominal one
 * (SMPL_PRD: (NS + 1) base periods) is a better guess for a native stream
 * than the 200 Hz grid. */
static void seed_period_from_config(struct mpcal_can_decoder *d, uint16_t smpl_prd)
{
	if (d->have_period || d->period_given)
		return;
	double tb = (smpl_prd & ADIS_SMPL_PRD_SLOW_TB) ? ADIS_TB_SLOW_S : ADIS_TB_FAST_S;
	double ns = tb * 1e9 * (double)((smpl_prd & ADIS_SMPL_PRD_NS_MASK) + 1u);
	d->native_period_ns_q16 = (uint64_t)(ns * 65536.0 + 0.5);
}

static void push_health(struct mpcal_can_decoder *d, const uint8_t *p)
{
	unsigned page = p[2];
	const uint8_t *v = &p[3];
	struct mpcal_can_health *h = &d->health;
	switch (page) {
	case MPCAL_CAN_HP_MISSED:
		h->missed_samples = mpcal_get_le32(v);
		break;
	case MPCAL_CAN_HP_SPI_ERRORS:
		h->spi_errors = mpcal_get_le32(v);
		break;
	case MPCAL_CAN_HP_CAN_DROPS:
		h->can_drops = mpcal_get_le32(v);
		break;
	case MPCAL_CAN_HP_RESYNCS:
		h->resyncs = mpcal_get_le32(v);
		break;
	case MPCAL_CAN_HP_RECOVERIES:
		h->recoveries = mpcal_get_le32(v);
		break;
	case MPCAL_CAN_HP_DRDY_TIMEOUTS:
		h->drdy_timeouts = mpcal_get_le32(v);
		break;
	case MPCAL_CAN_HP_ALARMS:
		h->alarm_samples = mpcal_get_le32(v);
		break;
	case MPCAL_CAN_HP_STALE:
		h->stale_samples = mpcal_get_le32(v);
		break;
	case MPCAL_CAN_HP_KF_SAT:
		h->kf_saturations = mpcal_get_le32(v);
		break;
	case MPCAL_CAN_HP_SUPPLY:
		h->supply_raw = mpcal_get_le16(v);
		h->last_status = mpcal_get_le16(v + 2);
		break;
	case MPCAL_CAN_HP_CONFIG:
		h->smpl_prd = mpcal_get_le16(v);
		h->sens_avg = mpcal_get_le16(v + 2);
		h->msc_ctrl_lo = v[4];
		mpcal_can_decoder_set_sens_avg(d, h->sens_avg);
		seed_period_from_config(d, h->smpl_prd);
		break;
	default:
		return;
	}
	d->health_seen |= 1u << page;
}

static void resolve_pending_without_epoch(struct mpcal_can_decoder *d)
{
	/* The EPOCH page of the last TIMEREF never came. With an earlier reference
	 * the high bits follow from continuity: take the values nearest to it. */
	if (!d->pend_valid)
		return;
	d->pend_valid = false;
	if (!d->anchored || !d->have_time)
		return;
	uint32_t seq = (d->ref_seq & 0xFF000000u) | d->pend_seq_lo24;
	int32_t ds = sdiff(seq, d->ref_seq);
	if (ds < -(1 << 23))
		seq += 1u << 24;
	else if (ds > (1 << 23))
		seq -= 1u << 24;
	uint64_t t = (d->ref_t_ns & 0xFFFFFFFF00000000ull) | d->pend_t_lo;
	if (t + 0x80000000ull < d->ref_t_ns)
		t += 0x100000000ull;
	else if (t > d->ref_t_ns + 0x80000000ull && t >= 0x100000000ull)
		t -= 0x100000000ull;
	use_reference(d, d->pend_rel, seq, t);
}

int mpcal_can_decoder_push(struct mpcal_can_decoder *d, const struct mpcal_can_frame *f)
{
	d->stats.frames++;
	if (f->flags & (MPCAL_CANF_EFF | MPCAL_CANF_RTR | MPCAL_CANF_ERR)) {
		d->stats.foreign++;
		return 0;
	}
	enum kind k = classify(d, f->id);
	if (k == K_NONE) {
		d->stats.foreign++;
		return 0;
	}
	bool fd = (f->flags & MPCAL_CANF_FD) != 0;
	if (k == K_FD) {
		if (!fd) {
			d->stats.malformed++;
			return MPCAL_CAN_E_FLAGS;
		}
		return push_fd(d, f);
	}
	if (fd) {
		d->stats.malformed++;
		return MPCAL_CAN_E_FLAGS;
	}
	if (f->len != 8) {
		d->stats.malformed++;
		return MPCAL_CAN_E_LENGTH;
	}
	const uint8_t *p = f->data;
	bool epoch = k == K_HEALTH && p[2] == MPCAL_CAN_HP_EPOCH;
	if (k == K_HEALTH && !epoch && p[2] >= MPCAL_CAN_HP_COUNT) {
		d->stats.malformed++;
		return MPCAL_CAN_E_PAGE;
	}
	if (d->pend_valid && !(epoch && p[0] == d->pend_counter))
		resolve_pending_without_epoch(d);

	if (k == K_TIMEREF) {
		d->pend_valid = true;
		d->pend_counter = p[0];
		d->pend_seq_lo24 = ((uint32_t)mpcal_get_le16(&p[2]) << 8) | p[0];
		d->pend_t_lo = mpcal_get_le32(&p[4]);
		d->pend_rel = extend_counter(d, p[0]);
		return 0;
	}
	if (epoch) {
		if (d->pend_valid) {
			d->pend_valid = false;
			uint32_t seq = ((uint32_t)p[3] << 24) | d->pend_seq_lo24;
			uint64_t t = ((uint64_t)mpcal_get_le32(&p[4]) << 32) | d->pend_t_lo;
			uint32_t rel = d->have_ref ? d->pend_rel : seq;
			if (!d->have_ref) {
				/* nothing numbered yet: start absolute right away */
				d->have_ref = true;
				d->newest = seq - 1u;
				d->anchored = true;
				rel = seq;
			}
			use_reference(d, rel, seq, t);
			drain(d);
		}
		d->health_seen |= 1u << MPCAL_CAN_HP_EPOCH;
		return 0;
	}
	if (k == K_HEALTH) {
		push_health(d, p);
		return 0;
	}

	uint32_t seq = extend_counter(d, p[0]);
	if (!note_seq(d, seq))
		return 0;
	struct mpcal_can_decoder_slot *sl = slot_for(d, seq);
	uint8_t bit;
	switch (k) {
	case K_ACCEL:
		bit = MPCAL_CAN_DEC_HAVE_ACCEL;
		break;
	case K_GYRO:
		bit = MPCAL_CAN_DEC_HAVE_GYRO;
		break;
	case K_TEMP:
		bit = MPCAL_CAN_DEC_HAVE_TEMP;
		break;
	case K_KF_ACC:
		bit = MPCAL_CAN_DEC_HAVE_KF_ACC;
		break;
	case K_KF_VEL:
		bit = MPCAL_CAN_DEC_HAVE_KF_VEL;
		break;
	default:
		bit = MPCAL_CAN_DEC_HAVE_KF_POS;
		break;
	}
	if (sl->have & bit) {
		d->stats.duplicates++;
		return 0;
	}
	sl->have |= bit;
	sl->status |= (uint8_t)(p[1] & (uint8_t) ~(MPCAL_CAN_ST_SAT | MPCAL_CAN_ST_CAL));
	if (p[1] & MPCAL_CAN_ST_SAT) {
		sl->sat |= bit;
		sl->status |= MPCAL_CAN_ST_SAT;
	}
	if (p[1] & MPCAL_CAN_ST_CAL)
		sl->cal |= bit;
	struct mpcal_sample *s = &sl->s;
	bool any;
	switch (k) {
	case K_ACCEL:
		get_triplet(&p[2], s->accel, MPCAL_CAN_ACCEL_UNITS_PER_BIT, &any);
		if (any)
			s->present |= MPCAL_P_ACCEL;
		break;
	case K_GYRO:
		get_triplet(&p[2], s->gyro, MPCAL_CAN_GYRO_UNITS_PER_BIT, &any);
		if (any)
			s->present |= MPCAL_P_GYRO;
		break;
	case K_TEMP:
		get_temps(&p[2], s);
		break;
	case K_KF_ACC:
		get_triplet(&p[2], s->kf_acc, MPCAL_CAN_KF_ACC_UNITS_PER_BIT, &any);
		if (any)
			s->present |= MPCAL_P_KF_ACC;
		break;
	case K_KF_VEL:
		get_triplet(&p[2], s->kf_vel, MPCAL_CAN_KF_VEL_UNITS_PER_BIT, &any);
		if (any)
			s->present |= MPCAL_P_KF_VEL;
		break;
	default:
		get_triplet(&p[2], s->kf_pos, MPCAL_CAN_KF_POS_UNITS_PER_BIT, &any);
		if (any)
			s->present |= MPCAL_P_KF_POS;
		break;
	}
	drain(d);
	return 0;
}

void mpcal_can_decoder_flush(struct mpcal_can_decoder *d)
{
	resolve_pending_without_epoch(d);
	struct mpcal_can_decoder_slot *lo;
	while ((lo = lowest_open(d)) != NULL)
		finalize(d, lo);
	hold_release(d, !(d->anchored && d->have_time));
}

int mpcal_can_decoder_pop(struct mpcal_can_decoder *d, struct mpcal_sample *out,
                          uint32_t *missing_before)
{
	if (!d->ready_count)
		return 0;
	*out = d->ready[d->ready_head];
	if (missing_before)
		*missing_before = d->ready_gap[d->ready_head];
	d->ready_head = (d->ready_head + 1) % MPCAL_CAN_DEC_READY_MAX;
	d->ready_count--;
	return 1;
}
