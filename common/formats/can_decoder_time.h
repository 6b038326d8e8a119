/* The decoder's sequence and time reconstruction (can_decoder_time.c), shared
 * with the frame side (can_decoder.c); not a public interface. */
#ifndef MPCAL_FORMATS_CAN_DECODER_TIME_H
#define MPCAL_FORMATS_CAN_DECODER_TIME_H

#include <stdbool.h>
#include <stdint.h>

#include "mpcal/can_layout.h"

/* a - b as a signed distance on the 32-bit sequence circle. */
static inline int32_t mpcal_can_seq_diff(uint32_t a, uint32_t b)
{
	uint32_t d = a - b;
	return d <= 0x7FFFFFFFu ? (int32_t)d : -(int32_t)(~d) - 1;
}

/* A finished sample to the caller (gap: samples lost just before it). */
void mpcal_can_dec_ready_push(struct mpcal_can_decoder *d, const struct mpcal_sample *s,
                              uint32_t gap);
/* Board time of s from the current reference and period, saturated to the
 * uint64 range (counted in stats.time_saturated). */
uint64_t mpcal_can_dec_time_of(struct mpcal_can_decoder *d, const struct mpcal_sample *s);
/* The period measured over samples (> 0) sequence steps that took
 * elapsed_ns, saturated at 2^48 ns. */
void mpcal_can_dec_set_period(struct mpcal_can_decoder *d, uint64_t elapsed_ns, uint32_t samples);
/* Whether s must wait for a measured period before it gets a time. */
bool mpcal_can_dec_needs_period(const struct mpcal_can_decoder *d, const struct mpcal_sample *s);
/* A finished sample that waits for its time, or (own_time: an FD sample) for
 * the held samples before it; hold_release passes all held samples on (the
 * classic ones flagged MPCAL_SF_NO_TIME if without_time or no time is known). */
void mpcal_can_dec_hold_push(struct mpcal_can_decoder *d, const struct mpcal_sample *s,
                             uint32_t gap, bool own_time);
void mpcal_can_dec_hold_release(struct mpcal_can_decoder *d, bool without_time);
/* The next sample to go out does not follow from the one before (a restart, or
 * relative numbers became absolute): MPCAL_SF_CAN_GAP, missing_before 0. */
void mpcal_can_dec_mark_discontinuity(struct mpcal_can_decoder *d);
/* Renumbers every sample the decoder holds by delta. */
void mpcal_can_dec_shift_seqs(struct mpcal_can_decoder *d, uint32_t delta);
/* A complete time reference: sequence seq (rel: what the counters made of
 * it) at board time t_ns. */
void mpcal_can_dec_use_reference(struct mpcal_can_decoder *d, uint32_t rel, uint32_t seq,
                                 uint64_t t_ns);
/* A TIMEREF whose EPOCH page did not come, completed from continuity. */
void mpcal_can_dec_resolve_pending(struct mpcal_can_decoder *d);
/* The sensor's sample period from the HEALTH CONFIG page's SMPL_PRD. */
void mpcal_can_dec_seed_period(struct mpcal_can_decoder *d, uint16_t smpl_prd);

#endif
