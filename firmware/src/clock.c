/* Monotonic and virtual clocks (see adisd/clock.h). */
#include "adisd/clock.h"

#include <errno.h>
#include <time.h>

static int64_t ts_to_ns(const struct timespec *ts)
{
	return (int64_t)ts->tv_sec * 1000000000LL + (int64_t)ts->tv_nsec;
}

int64_t adisd_host_mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts_to_ns(&ts);
}

static int64_t mono_now(void *ctx)
{
	(void)ctx;
	return adisd_host_mono_ns();
}

static int mono_sleep_until(void *ctx, int64_t t_ns)
{
	(void)ctx;
	struct timespec ts;
	ts.tv_sec = (time_t)(t_ns / 1000000000LL);
	ts.tv_nsec = (long)(t_ns % 1000000000LL);
	int rc = clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL);
	return rc == 0 ? 0 : -rc;
}

static const struct adisd_clock_ops mono_ops = {mono_now, mono_sleep_until};

void adisd_clock_monotonic(struct adisd_clock *out)
{
	out->ops = &mono_ops;
	out->ctx = NULL;
}

static int64_t virt_now(void *ctx)
{
	return ((struct adisd_vclock *)ctx)->t_ns;
}

static int virt_sleep_until(void *ctx, int64_t t_ns)
{
	struct adisd_vclock *v = ctx;
	if (t_ns > v->t_ns)
		v->t_ns = t_ns;
	return 0;
}

static const struct adisd_clock_ops virt_ops = {virt_now, virt_sleep_until};

void adisd_clock_virtual(struct adisd_clock *out, struct adisd_vclock *v)
{
	out->ops = &virt_ops;
	out->ctx = v;
}

int adisd_sleep_for(const struct adisd_clock *c, int64_t dt_ns)
{
	int64_t until = adisd_now(c) + dt_ns;
	int rc;
	/* A real sleep is restarted after a signal so start-up waits are not cut
	 * short; the signal's flag is handled by the caller afterwards. */
	while ((rc = adisd_sleep_until(c, until)) == -EINTR)
		;
	return rc;
}
