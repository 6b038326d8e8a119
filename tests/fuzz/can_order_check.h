/* What adisd's CAN decoder promises of the samples it gives out, checked on
 * every sample the fuzz targets pop (abort() on a broken promise, so libFuzzer
 * keeps the input): each sample follows the one before by missing_before + 1
 * sequence steps, unless it starts a discontinuity (MPCAL_SF_CAN_GAP with
 * missing_before 0); MPCAL_SF_CAN_GAP is set exactly where something is
 * missing or discontinuous; and, once the stream is flushed, the statistics
 * count what came out (before, held samples are counted but not out yet).
 * The caller pops after every push, so no ready sample is ever dropped. */
#ifndef MPCAL_FUZZ_CAN_ORDER_CHECK_H
#define MPCAL_FUZZ_CAN_ORDER_CHECK_H

#include <stdbool.h>
#include <stdint.h>
#include <stdlib.h>

#include "mpcal/can_layout.h"
#include "mpcal/sample.h"

struct can_order_check {
	bool have_prev;
	uint32_t prev_seq;
	uint64_t samples, missing, flagged;
};

static inline void can_order_check_pop_all(struct can_order_check *c, struct mpcal_can_decoder *d)
{
	struct mpcal_sample s;
	uint32_t gap;
	while (mpcal_can_decoder_pop(d, &s, &gap) == 1) {
		bool flagged = (s.flags & MPCAL_SF_CAN_GAP) != 0;
		if (gap != 0 && !flagged)
			abort(); /* samples missing without the flag */
		if (c->have_prev && !(flagged && gap == 0) && s.seq - c->prev_seq != gap + 1u)
			abort(); /* out of sequence order, or a wrong missing_before */
		if (!c->have_prev && gap != 0)
			abort(); /* nothing came before the first sample */
		c->have_prev = true;
		c->prev_seq = s.seq;
		c->samples++;
		c->missing += gap;
		c->flagged += flagged;
	}
	if (d->stats.overflow != 0)
		abort();
}

/* After mpcal_can_decoder_flush(): pops the rest and checks the totals. */
static inline void can_order_check_end(struct can_order_check *c, struct mpcal_can_decoder *d)
{
	can_order_check_pop_all(c, d);
	const struct mpcal_can_decoder_stats *st = &d->stats;
	if (st->samples != c->samples || st->missing != c->missing || st->gaps != c->flagged)
		abort();
}

#endif
