/* The daemon's time source: the board's monotonic clock, or a virtual clock
 * that jumps instead of sleeping, so that the whole daemon runs against the
 * emulator faster than real time. Everything in adisd that waits or stamps
 * goes through this interface; nothing calls clock_gettime directly. */
#ifndef ADISD_CLOCK_H
#define ADISD_CLOCK_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

struct adisd_clock_ops {
	int64_t (*now_ns)(void *ctx);
	/* Returns 0, or -EINTR when a signal interrupted the wait (real clock). */
	int (*sleep_until_ns)(void *ctx, int64_t t_ns);
};

struct adisd_clock {
	const struct adisd_clock_ops *ops;
	void *ctx;
};

static inline int64_t adisd_now(const struct adisd_clock *c)
{
	return c->ops->now_ns(c->ctx);
}
static inline int adisd_sleep_until(const struct adisd_clock *c, int64_t t_ns)
{
	return c->ops->sleep_until_ns(c->ctx, t_ns);
}
int adisd_sleep_for(const struct adisd_clock *c, int64_t dt_ns);

/* CLOCK_MONOTONIC; clock_nanosleep(TIMER_ABSTIME). */
void adisd_clock_monotonic(struct adisd_clock *out);

/* A virtual clock: now() returns *t_ns, sleep_until() advances it. The storage
 * is the caller's, so the emulator and the daemon can share one time line. */
struct adisd_vclock {
	int64_t t_ns;
};
void adisd_clock_virtual(struct adisd_clock *out, struct adisd_vclock *v);

/* Monotonic nanoseconds of the host, for measuring CPU cost on any path. */
int64_t adisd_host_mono_ns(void);

#ifdef __cplusplus
}
#endif
#endif
