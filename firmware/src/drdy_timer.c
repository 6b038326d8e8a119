/* Timer fallback for a board without a data-ready line. The tick has no
 * relation to the sensor's sample clock, so the caller qualifies every read by
 * the ND bit, and the edge time is the tick time (uncertain by up to one tick). */
#include "adisd/drdy.h"

static int timer_wait(void *ctx, int64_t timeout_ns, struct adisd_drdy_event *ev)
{
	struct adisd_drdy_timer *t = ctx;
	int64_t now = adisd_now(t->clk);
	if (t->next_ns == 0)
		t->next_ns = now + t->period_ns;
	if (t->next_ns > now + timeout_ns) {
		int rc = adisd_sleep_until(t->clk, now + timeout_ns);
		return rc < 0 ? rc : 0;
	}
	int rc = adisd_sleep_until(t->clk, t->next_ns);
	if (rc < 0)
		return rc;
	ev->t_ns = t->next_ns;
	ev->seqno = ADISD_SEQNO_UNKNOWN;
	ev->queued = 0;
	t->next_ns += t->period_ns;
	/* After a long stall, resynchronise instead of firing a burst of ticks. */
	now = adisd_now(t->clk);
	if (t->next_ns < now)
		t->next_ns = now + t->period_ns;
	return 1;
}

static void timer_close(void *ctx)
{
	(void)ctx;
}

static const struct adisd_drdy_ops timer_ops = {timer_wait, timer_close};

void adisd_drdy_timer_init(struct adisd_drdy *out, struct adisd_drdy_timer *t,
                           const struct adisd_clock *clk, int64_t period_ns)
{
	t->clk = clk;
	t->period_ns = period_ns;
	t->next_ns = 0;
	out->ops = &timer_ops;
	out->ctx = t;
	out->is_timer = true;
}
