/* candump -l file sink (see adisd/can_sink.h). Lines are formatted by the
 * shared formats library, so they are byte for byte what candump writes,
 * straight into a 64 KiB buffer that the daemon flushes between samples. The
 * buffer goes to the file whole or not at all (adisd/output_file.h): after a
 * failed write its lines are counted as lost and the log goes on with a whole
 * line, never a torn one. */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "adisd/can_sink.h"
#include "mpcal/candump.h"

static int cf_flush(void *ctx)
{
	struct adisd_candump_file *c = ctx;
	if (c->used == 0)
		return 0;
	int rc = adisd_output_write(&c->out, c->buf, c->used, c->lines_pending);
	c->used = 0;
	c->lines_pending = 0;
	if (rc < 0) {
		c->stats.errors++;
		c->stats.last_errno = -rc;
	}
	return rc;
}

static int cf_send(void *ctx, const struct mpcal_can_frame *f, int64_t t_ns)
{
	struct adisd_candump_file *c = ctx;
	/* A full buffer is written at once, as a stdio stream would (the daemon's
	 * flushes between samples keep it from happening). */
	if (sizeof(c->buf) - c->used < MPCAL_CANDUMP_LINE_MAX)
		(void)cf_flush(c);
	uint64_t t_us = t_ns > 0 ? (uint64_t)t_ns / 1000u : 0u;
	int n =
	    mpcal_candump_format_us(&c->buf[c->used], sizeof(c->buf) - c->used, t_us, c->iface, f);
	if (n < 0) {
		c->stats.errors++;
		c->stats.last_errno = EINVAL;
		return -EINVAL;
	}
	c->used += (size_t)n;
	c->lines_pending++;
	c->stats.sent++;
	return 0;
}

static void cf_close(void *ctx)
{
	struct adisd_candump_file *c = ctx;
	(void)cf_flush(c);
	adisd_output_close(&c->out);
}

static const struct adisd_can_sink_ops cf_ops = {cf_send, cf_flush, cf_close};

int adisd_candump_file_open(struct adisd_candump_file *c, const char *path, const char *iface,
                            adisd_write_fn write_fn, void *write_ctx, struct adisd_can_sink *out,
                            char *err, size_t errlen)
{
	memset(&c->stats, 0, sizeof(c->stats));
	c->used = 0;
	c->lines_pending = 0;
	if (!iface[0] || strlen(iface) >= sizeof(c->iface)) {
		snprintf(err, errlen, "bad interface name \"%s\" for the candump log", iface);
		return -EINVAL;
	}
	snprintf(c->iface, sizeof(c->iface), "%s", iface);
	int rc = adisd_output_open(&c->out, "candump log", path, write_fn, write_ctx, err, errlen);
	if (rc < 0)
		return rc;
	out->ops = &cf_ops;
	out->ctx = c;
	out->stats = &c->stats;
	return 0;
}
