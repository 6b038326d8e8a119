/* candump -l file sink (see adisd/can_sink.h). Lines are formatted by the
 * shared formats library, so they are byte for byte what candump writes; the
 * FILE has a 64 KiB buffer so a line costs a memcpy, and the daemon flushes
 * between samples. */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "adisd/can_sink.h"
#include "mpcal/candump.h"

static int cf_send(void *ctx, const struct mpcal_can_frame *f, int64_t t_ns)
{
	struct adisd_candump_file *c = ctx;
	char line[MPCAL_CANDUMP_LINE_MAX];
	uint64_t t_us = t_ns > 0 ? (uint64_t)t_ns / 1000u : 0u;
	int n = mpcal_candump_format_us(line, sizeof(line), t_us, c->iface, f);
	if (n < 0) {
		c->stats.errors++;
		c->stats.last_errno = EINVAL;
		return -EINVAL;
	}
	if (fwrite(line, 1, (size_t)n, c->fp) != (size_t)n) {
		c->stats.errors++;
		c->stats.last_errno = errno ? errno : EIO;
		return -c->stats.last_errno;
	}
	c->stats.sent++;
	return 0;
}

static int cf_flush(void *ctx)
{
	struct adisd_candump_file *c = ctx;
	if (fflush(c->fp) != 0) {
		c->stats.errors++;
		c->stats.last_errno = errno;
		return -errno;
	}
	return 0;
}

static void cf_close(void *ctx)
{
	struct adisd_candump_file *c = ctx;
	if (c->fp) {
		fflush(c->fp);
		fclose(c->fp);
	}
	c->fp = NULL;
}

static const struct adisd_can_sink_ops cf_ops = {cf_send, cf_flush, cf_close};

int adisd_candump_file_open(struct adisd_candump_file *c, const char *path, const char *iface,
                            struct adisd_can_sink *out, char *err, size_t errlen)
{
	memset(&c->stats, 0, sizeof(c->stats));
	if (!iface[0] || strlen(iface) >= sizeof(c->iface)) {
		snprintf(err, errlen, "bad interface name \"%s\" for the candump log", iface);
		return -EINVAL;
	}
	snprintf(c->iface, sizeof(c->iface), "%s", iface);
	c->fp = fopen(path, "we");
	if (!c->fp) {
		int e = errno;
		snprintf(err, errlen, "cannot create %s: %s", path, strerror(e));
		return -e;
	}
	setvbuf(c->fp, c->vbuf, _IOFBF, sizeof(c->vbuf));
	out->ops = &cf_ops;
	out->ctx = c;
	out->stats = &c->stats;
	return 0;
}
