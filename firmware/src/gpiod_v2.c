/* Data-ready through libgpiod 2.x (Debian 13, Raspberry Pi OS trixie). v2
 * reports the kernel's per-line sequence number, so a missed edge is a gap in
 * seqno rather than an inference from time stamps. */
#include <errno.h>
#include <gpiod.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "adisd/drdy.h"
#include "gpiod_common.h"

#define V2_BATCH 16

struct adisd_gpiod {
	struct gpiod_chip *chip;
	struct gpiod_line_request *req;
	struct gpiod_edge_event_buffer *buf;
};

int adisd_gpiod_api_version(void)
{
	return 2;
}

static int v2_wait(void *ctx, int64_t timeout_ns, struct adisd_drdy_event *ev)
{
	struct adisd_gpiod *g = ctx;
	if (timeout_ns < 0)
		timeout_ns = 0;
	int rc = gpiod_line_request_wait_edge_events(g->req, timeout_ns);
	if (rc < 0)
		return -errno;
	if (rc == 0)
		return 0;
	int n = gpiod_line_request_read_edge_events(g->req, g->buf, V2_BATCH);
	if (n < 0)
		return -errno;
	if (n == 0)
		return 0;
	struct gpiod_edge_event *e =
	    gpiod_edge_event_buffer_get_event(g->buf, (unsigned long)(n - 1));
	ev->t_ns = (int64_t)gpiod_edge_event_get_timestamp_ns(e);
	ev->seqno = (uint64_t)gpiod_edge_event_get_line_seqno(e);
	ev->queued = (uint32_t)(n - 1);
	return 1;
}

static void v2_close(void *ctx)
{
	struct adisd_gpiod *g = ctx;
	if (g->buf)
		gpiod_edge_event_buffer_free(g->buf);
	if (g->req)
		gpiod_line_request_release(g->req);
	if (g->chip)
		gpiod_chip_close(g->chip);
	free(g);
}

static const struct adisd_drdy_ops v2_ops = {v2_wait, v2_close};

static struct gpiod_line_request *request(struct gpiod_chip *chip, unsigned int line, int output,
                                          const char *consumer)
{
	struct gpiod_line_settings *s = gpiod_line_settings_new();
	struct gpiod_line_config *lc = gpiod_line_config_new();
	struct gpiod_request_config *rc = gpiod_request_config_new();
	struct gpiod_line_request *req = NULL;
	if (!s || !lc || !rc)
		goto out;
	if (output) {
		gpiod_line_settings_set_direction(s, GPIOD_LINE_DIRECTION_OUTPUT);
		gpiod_line_settings_set_output_value(s, GPIOD_LINE_VALUE_INACTIVE);
	} else {
		gpiod_line_settings_set_direction(s, GPIOD_LINE_DIRECTION_INPUT);
		gpiod_line_settings_set_edge_detection(s, GPIOD_LINE_EDGE_RISING);
		gpiod_line_settings_set_event_clock(s, GPIOD_LINE_CLOCK_MONOTONIC);
	}
	if (gpiod_line_config_add_line_settings(lc, &line, 1, s) < 0)
		goto out;
	gpiod_request_config_set_consumer(rc, consumer);
	if (!output)
		gpiod_request_config_set_event_buffer_size(rc, 64);
	req = gpiod_chip_request_lines(chip, rc, lc);
out:
	if (rc)
		gpiod_request_config_free(rc);
	if (lc)
		gpiod_line_config_free(lc);
	if (s)
		gpiod_line_settings_free(s);
	return req;
}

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
	g->req = request(g->chip, line, 0, "adisd");
	g->buf = gpiod_edge_event_buffer_new(V2_BATCH);
	if (!g->req || !g->buf) {
		int e = errno ? errno : ENOMEM;
		snprintf(err, errlen, "cannot request rising edges on %s line %u: %s", path, line,
		         strerror(e));
		v2_close(g);
		return -e;
	}
	out->ops = &v2_ops;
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
	struct gpiod_line_request *req = request(c, line, 1, "adisd-reset");
	if (!req) {
		int e = errno;
		snprintf(err, errlen, "cannot drive reset line %s:%u: %s", path, line, strerror(e));
		gpiod_chip_close(c);
		return -e;
	}
	adisd_hold_reset(pulse_ns);
	int rc = gpiod_line_request_set_value(req, line, GPIOD_LINE_VALUE_ACTIVE);
	int e = errno;
	gpiod_line_request_release(req);
	gpiod_chip_close(c);
	if (rc < 0) {
		snprintf(err, errlen, "cannot release reset line %s:%u: %s", path, line,
		         strerror(e));
		return -e;
	}
	return 0;
}
