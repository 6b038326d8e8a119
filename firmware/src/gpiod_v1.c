/* Data-ready through libgpiod 1.6 (Debian 12, Ubuntu 24.04, Raspberry Pi OS
 * bookworm). v1 has no sequence numbers, so missed edges show up only as gaps
 * in the time stamps (the driver checks those), and as events queued behind
 * the one we read. Stamps are CLOCK_MONOTONIC on kernels >= 5.7. */
#include <errno.h>
#include <gpiod.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "adisd/drdy.h"
#include "gpiod_common.h"

#define V1_BATCH 16

struct adisd_gpiod {
	struct gpiod_chip *chip;
	struct gpiod_line *line;
	uint64_t count;
	struct gpiod_line_event evs[V1_BATCH];
};

int adisd_gpiod_api_version(void)
{
	return 1;
}

static int v1_wait(void *ctx, int64_t timeout_ns, struct adisd_drdy_event *ev)
{
	struct adisd_gpiod *g = ctx;
	struct timespec to;
	if (timeout_ns < 0)
		timeout_ns = 0;
	to.tv_sec = (time_t)(timeout_ns / 1000000000LL);
	to.tv_nsec = (long)(timeout_ns % 1000000000LL);
	int rc = gpiod_line_event_wait(g->line, &to);
	if (rc < 0)
		return -errno;
	if (rc == 0)
		return 0;
	int n = gpiod_line_event_read_multiple(g->line, g->evs, V1_BATCH);
	if (n < 0)
		return -errno;
	if (n == 0)
		return 0;
	const struct gpiod_line_event *e = &g->evs[n - 1];
	g->count += (uint64_t)n;
	ev->t_ns = (int64_t)e->ts.tv_sec * 1000000000LL + (int64_t)e->ts.tv_nsec;
	ev->seqno = g->count; /* synthesised: counts only what the kernel delivered */
	ev->queued = (uint32_t)(n - 1);
	return 1;
}

static void v1_close(void *ctx)
{
	struct adisd_gpiod *g = ctx;
	if (g->line)
		gpiod_line_release(g->line);
	if (g->chip)
		gpiod_chip_close(g->chip);
	free(g);
}

static const struct adisd_drdy_ops v1_ops = {v1_wait, v1_close};

int adisd_drdy_gpiod_open(struct adisd_drdy *out, const char *chip, unsigned int line, char *err,
                          size_t errlen)
{
	char path[256];
	struct adisd_gpiod *g = calloc(1, sizeof(*g));
	if (!g)
		return -ENOMEM;
	int rc = 0;
	g->chip = adisd_gpiochip_open(chip, path, sizeof(path), err, errlen, &rc);
	if (!g->chip) {
		free(g);
		return rc;
	}
	g->line = gpiod_chip_get_line(g->chip, line);
	if (!g->line || gpiod_line_request_rising_edge_events(g->line, "adisd") < 0) {
		int e = errno;
		snprintf(err, errlen, "cannot request rising edges on %s line %u: %s", path, line,
		         strerror(e));
		g->line = NULL;
		v1_close(g);
		return -e;
	}
	out->ops = &v1_ops;
	out->ctx = g;
	out->is_timer = false;
	return 0;
}

int adisd_gpio_reset_pulse(const char *chip, unsigned int line, int64_t pulse_ns, char *err,
                           size_t errlen)
{
	char path[256];
	int open_rc = 0;
	struct gpiod_chip *c = adisd_gpiochip_open(chip, path, sizeof(path), err, errlen, &open_rc);
	if (!c)
		return open_rc;
	struct gpiod_line *l = gpiod_chip_get_line(c, line);
	/* RST is active low: drive it low, hold, release high. */
	if (!l || gpiod_line_request_output(l, "adisd-reset", 0) < 0) {
		int e = errno;
		snprintf(err, errlen, "cannot drive reset line %s:%u: %s", path, line, strerror(e));
		gpiod_chip_close(c);
		return -e;
	}
	adisd_hold_reset(pulse_ns);
	int rc = gpiod_line_set_value(l, 1);
	int e = errno;
	gpiod_line_release(l);
	gpiod_chip_close(c);
	if (rc < 0) {
		snprintf(err, errlen, "cannot release reset line %s:%u: %s", path, line,
		         strerror(e));
		return -e;
	}
	return 0;
}
