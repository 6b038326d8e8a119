/* SPI trace recorder, reader and replay bus ("mpcal-spitrace 1", README.md). */
#include <errno.h>
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mpcal/spi_trace.h"
#include "mpcal/text_file.h"

/* --- recorder */

struct mpcal_spi_recorder {
	FILE *f;
	struct mpcal_spi_bus inner;
	uint64_t (*now)(void *);
	void *clock_ctx;
	int write_error; /* sticky: close reports it */
	int unreported;  /* errno of a failed write since the last flush */
	uint64_t transfers;
};

static void write_comment(FILE *f, const char *c)
{
	while (c && *c) {
		const char *e = strchr(c, '\n');
		const size_t len = e ? (size_t)(e - c) : strlen(c);
		fprintf(f, "# %.*s\n", (int)len, c);
		c = e ? e + 1 : c + len;
	}
}

struct mpcal_spi_recorder *mpcal_spi_recorder_open(const char *path,
                                                   const struct mpcal_spi_bus *inner,
                                                   uint64_t (*now_ns)(void *ctx), void *clock_ctx,
                                                   const char *comment)
{
	if (!path || !inner || !inner->ops || !now_ns) {
		errno = EINVAL;
		return NULL;
	}
	struct mpcal_spi_recorder *r = calloc(1, sizeof *r);
	if (!r)
		return NULL;
	char why[96];
	r->f = mpcal_fopen_user_file(path, true, why, sizeof why);
	if (!r->f) {
		int e = errno;
		free(r);
		errno = e;
		return NULL;
	}
	r->inner = *inner;
	r->now = now_ns;
	r->clock_ctx = clock_ctx;
	fprintf(r->f, "mpcal-spitrace %d\n", MPCAL_SPITRACE_VERSION);
	write_comment(r->f, comment);
	fprintf(r->f, "# X t_ns dur_ns sclk_hz delay_after_us cs_high_us rc n tx:rx...\n");
	if (fflush(r->f) != 0) {
		fclose(r->f);
		free(r);
		errno = EIO;
		return NULL;
	}
	return r;
}

static int rec_transfer(void *ctx, const uint16_t *tx, uint16_t *rx, size_t n,
                        const struct mpcal_spi_timing *t)
{
	struct mpcal_spi_recorder *r = ctx;
	uint16_t local[MPCAL_SPI_MAX_FRAMES];
	uint16_t *out = rx;
	if (!out) {
		if (n > MPCAL_SPI_MAX_FRAMES)
			return -EINVAL;
		memset(local, 0, sizeof local);
		out = local;
	}
	const uint64_t t0 = r->now(r->clock_ctx);
	const int rc = r->inner.ops->transfer(r->inner.ctx, tx, out, n, t);
	const uint64_t t1 = r->now(r->clock_ctx);
	const struct mpcal_spi_timing z = {0, 0, 0};
	const struct mpcal_spi_timing *tm = t ? t : &z;
	int w = fprintf(
	    r->f, "X %" PRIu64 " %" PRIu64 " %" PRIu32 " %" PRIu32 " %" PRIu32 " %d %zu", t0,
	    t1 >= t0 ? t1 - t0 : 0, tm->sclk_hz, tm->delay_after_us, tm->cs_high_us, rc, n);
	for (size_t i = 0; i < n && w >= 0; i++)
		w = fprintf(r->f, " %04x:%04x", tx ? tx[i] : 0u, out[i]);
	if (w < 0 || fputc('\n', r->f) == EOF) {
		r->write_error = 1;
		r->unreported = errno ? errno : EIO;
	}
	r->transfers++;
	return rc;
}

int mpcal_spi_recorder_event(struct mpcal_spi_recorder *rec, uint64_t t_ns, const char *name,
                             int64_t value)
{
	if (!name || !*name || strlen(name) >= MPCAL_SPITRACE_EVENT_NAME_LEN ||
	    strpbrk(name, " \t\r\n#"))
		return -EINVAL;
	if (fprintf(rec->f, "E %" PRIu64 " %s %" PRId64 "\n", t_ns, name, value) < 0) {
		rec->write_error = 1;
		rec->unreported = errno ? errno : EIO;
		return -EIO;
	}
	return 0;
}

int mpcal_spi_recorder_flush(struct mpcal_spi_recorder *rec)
{
	if (fflush(rec->f) != 0) {
		rec->write_error = 1;
		rec->unreported = errno ? errno : EIO;
	}
	const int e = rec->unreported;
	rec->unreported = 0;
	clearerr(rec->f);
	return -e;
}

int mpcal_spi_recorder_close(struct mpcal_spi_recorder *rec)
{
	if (!rec)
		return 0;
	int rc = rec->write_error ? -EIO : 0;
	if (fclose(rec->f) != 0)
		rc = -EIO;
	free(rec);
	return rc;
}

static void rec_close(void *ctx)
{
	(void)mpcal_spi_recorder_close(ctx);
}

static const struct mpcal_spi_bus_ops rec_ops = {.transfer = rec_transfer, .close = rec_close};

void mpcal_spi_recorder_bus(struct mpcal_spi_recorder *rec, struct mpcal_spi_bus *out)
{
	out->ops = &rec_ops;
	out->ctx = rec;
}

/* --- reader */

struct growbuf {
	void *p;
	size_t n, cap, size;
};

static int grow(struct growbuf *g, size_t more)
{
	if (g->n + more <= g->cap)
		return 0;
	size_t cap = g->cap ? g->cap : 256;
	while (cap < g->n + more)
		cap *= 2;
	void *p = realloc(g->p, cap * g->size);
	if (!p)
		return -ENOMEM;
	g->p = p;
	g->cap = cap;
	return 0;
}

static int terr(char *err, size_t errlen, const char *name, unsigned line, const char *fmt, ...)
{
	if (err && errlen) {
		int n = snprintf(err, errlen, "%s:%u: ", name, line);
		if (n >= 0 && (size_t)n < errlen) {
			va_list ap;
			va_start(ap, fmt);
			vsnprintf(err + n, errlen - (size_t)n, fmt, ap);
			va_end(ap);
		}
	}
	return -EINVAL;
}

static int parse_u64(const char **s, uint64_t *out)
{
	const char *p = *s;
	while (*p == ' ' || *p == '\t')
		p++;
	if (*p < '0' || *p > '9')
		return -1;
	char *end;
	errno = 0;
	unsigned long long v = strtoull(p, &end, 10);
	if (errno || (*end && *end != ' ' && *end != '\t'))
		return -1;
	*out = v;
	*s = end;
	return 0;
}

static int parse_i64(const char **s, int64_t *out)
{
	const char *p = *s;
	while (*p == ' ' || *p == '\t')
		p++;
	char *end;
	errno = 0;
	long long v = strtoll(p, &end, 10);
	if (end == p || errno || (*end && *end != ' ' && *end != '\t'))
		return -1;
	*out = v;
	*s = end;
	return 0;
}

static int hex16(const char *p, uint16_t *out)
{
	unsigned v = 0;
	for (int i = 0; i < 4; i++) {
		const char c = p[i];
		unsigned d;
		if (c >= '0' && c <= '9')
			d = (unsigned)(c - '0');
		else if (c >= 'a' && c <= 'f')
			d = (unsigned)(c - 'a' + 10);
		else if (c >= 'A' && c <= 'F')
			d = (unsigned)(c - 'A' + 10);
		else
			return -1;
		v = v * 16u + d;
	}
	*out = (uint16_t)v;
	return 0;
}

void mpcal_spi_trace_free(struct mpcal_spi_trace *tr)
{
	if (!tr)
		return;
	free(tr->comment);
	free(tr->transfers);
	free(tr->tx);
	free(tr->rx);
	free(tr->events);
	free(tr);
}

int mpcal_spi_trace_parse(const char *text, const char *name, struct mpcal_spi_trace **out,
                          char *err, size_t errlen)
{
	*out = NULL;
	if (!name)
		name = "<trace>";
	struct growbuf xf = {.size = sizeof(struct mpcal_spi_trace_transfer)};
	struct growbuf tx = {.size = sizeof(uint16_t)}, rx = {.size = sizeof(uint16_t)};
	struct growbuf ev = {.size = sizeof(struct mpcal_spi_trace_event)};
	struct growbuf cm = {.size = 1};
	int have_header = 0, rc = 0;
	unsigned line = 0;
	const char *s = text;
	char buf[8192];
	uint64_t last_t = 0;
	while (*s && !rc) {
		const char *e = strchr(s, '\n');
		const size_t len = e ? (size_t)(e - s) : strlen(s);
		line++;
		if (len >= sizeof buf) {
			rc = terr(err, errlen, name, line, "line too long");
			break;
		}
		memcpy(buf, s, len);
		buf[len] = '\0';
		if (len && buf[len - 1] == '\r')
			buf[len - 1] = '\0';
		s = e ? e + 1 : s + len;
		if (buf[0] == '\0')
			continue;
		if (!have_header) {
			int v;
			char extra;
			if (sscanf(buf, "mpcal-spitrace %d %c", &v, &extra) != 1) {
				rc = terr(
				    err, errlen, name, line,
				    "not an SPI trace: the first line must be 'mpcal-spitrace 1'");
				break;
			}
			if (v != MPCAL_SPITRACE_VERSION) {
				rc = terr(err, errlen, name, line,
				          "trace format version %d is not supported (this build "
				          "reads %d)",
				          v, MPCAL_SPITRACE_VERSION);
				break;
			}
			have_header = 1;
			continue;
		}
		if (buf[0] == '#') {
			const char *c = buf + 1;
			if (*c == ' ')
				c++;
			if (strncmp(c, "X t_ns", 6) == 0)
				continue;
			const size_t cl = strlen(c);
			if (grow(&cm, cl + 2)) {
				rc = -ENOMEM;
				break;
			}
			if (cm.n)
				((char *)cm.p)[cm.n++] = '\n';
			memcpy((char *)cm.p + cm.n, c, cl);
			cm.n += cl;
			continue;
		}
		const char *p = buf + 1;
		if (buf[0] == 'E' && buf[1] == ' ') {
			struct mpcal_spi_trace_event evt;
			memset(&evt, 0, sizeof evt);
			if (parse_u64(&p, &evt.t_ns)) {
				rc = terr(err, errlen, name, line, "event: bad time");
				break;
			}
			while (*p == ' ')
				p++;
			size_t nl = strcspn(p, " \t");
			if (nl == 0 || nl >= sizeof evt.name) {
				rc = terr(err, errlen, name, line, "event: bad name");
				break;
			}
			memcpy(evt.name, p, nl);
			p += nl;
			if (parse_i64(&p, &evt.value)) {
				rc = terr(err, errlen, name, line, "event: bad value");
				break;
			}
			while (*p == ' ' || *p == '\t')
				p++;
			if (*p) {
				rc = terr(err, errlen, name, line, "event: trailing text '%s'", p);
				break;
			}
			evt.after_transfer = (uint32_t)xf.n;
			if (grow(&ev, 1)) {
				rc = -ENOMEM;
				break;
			}
			((struct mpcal_spi_trace_event *)ev.p)[ev.n++] = evt;
			continue;
		}
		if (buf[0] != 'X' || buf[1] != ' ') {
			rc = terr(err, errlen, name, line,
			          "unknown record '%c' (expected X, E or #)", buf[0]);
			break;
		}
		uint64_t v[7];
		int64_t trc;
		int bad = 0;
		for (int i = 0; i < 5 && !bad; i++)
			bad = parse_u64(&p, &v[i]);
		if (!bad)
			bad = parse_i64(&p, &trc);
		if (!bad)
			bad = parse_u64(&p, &v[6]);
		if (bad) {
			rc = terr(err, errlen, name, line,
			          "transfer: expected t_ns dur_ns sclk_hz delay_after_us "
			          "cs_high_us rc n");
			break;
		}
		if (v[2] > UINT32_MAX || v[3] > UINT32_MAX || v[4] > UINT32_MAX ||
		    v[6] > MPCAL_SPI_MAX_FRAMES || trc < -4096 || trc > 0) {
			rc = terr(err, errlen, name, line, "transfer: field out of range");
			break;
		}
		if (v[0] < last_t) {
			rc = terr(err, errlen, name, line, "transfer time goes backwards");
			break;
		}
		last_t = v[0];
		struct mpcal_spi_trace_transfer t = {
		    .t_ns = v[0],
		    .dur_ns = v[1],
		    .timing = {(uint32_t)v[2], (uint32_t)v[3], (uint32_t)v[4]},
		    .rc = (int)trc,
		    .n = (uint32_t)v[6],
		    .first = (uint32_t)tx.n,
		    .line = line,
		};
		if (grow(&tx, t.n) || grow(&rx, t.n) || grow(&xf, 1)) {
			rc = -ENOMEM;
			break;
		}
		for (uint32_t i = 0; i < t.n; i++) {
			while (*p == ' ' || *p == '\t')
				p++;
			uint16_t a, b;
			if (hex16(p, &a) || p[4] != ':' || hex16(p + 5, &b) ||
			    (p[9] && p[9] != ' ' && p[9] != '\t')) {
				rc = terr(err, errlen, name, line,
				          "transfer: word %u is not TTTT:RRRR hex", i);
				break;
			}
			((uint16_t *)tx.p)[tx.n++] = a;
			((uint16_t *)rx.p)[rx.n++] = b;
			p += 9;
		}
		if (rc)
			break;
		while (*p == ' ' || *p == '\t')
			p++;
		if (*p) {
			rc = terr(err, errlen, name, line, "transfer: more words than n=%u", t.n);
			break;
		}
		((struct mpcal_spi_trace_transfer *)xf.p)[xf.n++] = t;
	}
	if (!rc && !have_header)
		rc = terr(err, errlen, name, line ? line : 1, "empty file, not an SPI trace");
	struct mpcal_spi_trace *tr = NULL;
	if (!rc) {
		tr = calloc(1, sizeof *tr);
		if (!tr || grow(&cm, 1))
			rc = -ENOMEM;
	}
	if (rc) {
		free(tr);
		free(xf.p);
		free(tx.p);
		free(rx.p);
		free(ev.p);
		free(cm.p);
		return rc;
	}
	((char *)cm.p)[cm.n] = '\0';
	tr->version = MPCAL_SPITRACE_VERSION;
	tr->comment = cm.p;
	tr->n_transfers = xf.n;
	tr->transfers = xf.p;
	tr->n_frames = tx.n;
	tr->tx = tx.p;
	tr->rx = rx.p;
	tr->n_events = ev.n;
	tr->events = ev.p;
	*out = tr;
	return 0;
}

int mpcal_spi_trace_load(const char *path, struct mpcal_spi_trace **out, char *err, size_t errlen)
{
	*out = NULL;
	char *text, why[128];
	size_t len;
	const int rc = mpcal_read_text_file(path, 256u << 20, &text, &len, why, sizeof why);
	if (rc) {
		(void)terr(err, errlen, path, 0, "%s", why);
		return rc;
	}
	const int prc = mpcal_spi_trace_parse(text, path, out, err, errlen);
	free(text);
	return prc;
}

/* --- replay */

struct mpcal_spi_replay {
	struct mpcal_spi_trace *tr;
	unsigned flags;
	size_t pos;
	int failed;
	char msg[256];
};

struct mpcal_spi_replay *mpcal_spi_replay_open(struct mpcal_spi_trace *tr, unsigned flags)
{
	if (!tr) {
		errno = EINVAL;
		return NULL;
	}
	struct mpcal_spi_replay *rp = calloc(1, sizeof *rp);
	if (!rp)
		return NULL;
	rp->tr = tr;
	rp->flags = flags;
	return rp;
}

static int depart(struct mpcal_spi_replay *rp, int code, const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	vsnprintf(rp->msg, sizeof rp->msg, fmt, ap);
	va_end(ap);
	rp->failed = code;
	if (!(rp->flags & MPCAL_REPLAY_QUIET))
		fprintf(stderr, "spi replay: %s\n", rp->msg);
	return code;
}

static int rp_transfer(void *ctx, const uint16_t *tx, uint16_t *rx, size_t n,
                       const struct mpcal_spi_timing *t)
{
	struct mpcal_spi_replay *rp = ctx;
	if (rp->failed)
		return rp->failed;
	const struct mpcal_spi_trace *tr = rp->tr;
	if (rp->pos >= tr->n_transfers)
		return depart(
		    rp, -ENODATA,
		    "transfer %zu (%zu frames, first tx 0x%04x): the trace ended after %zu "
		    "transfers",
		    rp->pos, n, n && tx ? tx[0] : 0u, tr->n_transfers);
	const struct mpcal_spi_trace_transfer *x = &tr->transfers[rp->pos];
	if (n != x->n)
		return depart(rp, -EPROTO,
		              "transfer %zu (trace line %u, frame %u): expected %u frames, got %zu",
		              rp->pos, x->line, x->first, x->n, n);
	for (size_t i = 0; i < n; i++) {
		const uint16_t want = tr->tx[x->first + i], got = tx ? tx[i] : 0u;
		if (want != got)
			return depart(
			    rp, -EPROTO,
			    "frame %zu (transfer %zu, word %zu, trace line %u): expected tx "
			    "0x%04x, got 0x%04x",
			    (size_t)x->first + i, rp->pos, i, x->line, want, got);
	}
	if (!(rp->flags & MPCAL_REPLAY_IGNORE_TIMING)) {
		const struct mpcal_spi_timing z = {0, 0, 0};
		const struct mpcal_spi_timing *tm = t ? t : &z;
		if (tm->sclk_hz != x->timing.sclk_hz ||
		    tm->delay_after_us != x->timing.delay_after_us ||
		    tm->cs_high_us != x->timing.cs_high_us)
			return depart(
			    rp, -EPROTO,
			    "transfer %zu (trace line %u, frame %u): expected timing sclk %u Hz "
			    "delay %u us cs_high %u us, got %u Hz %u us %u us",
			    rp->pos, x->line, x->first, x->timing.sclk_hz, x->timing.delay_after_us,
			    x->timing.cs_high_us, tm->sclk_hz, tm->delay_after_us, tm->cs_high_us);
	}
	if (rx && n) /* a trace of 0-frame transfers has no frame array to offset into */
		memcpy(rx, tr->rx + x->first, n * sizeof *rx);
	rp->pos++;
	return x->rc;
}

static void rp_close(void *ctx)
{
	mpcal_spi_replay_close(ctx);
}

static const struct mpcal_spi_bus_ops rp_ops = {.transfer = rp_transfer, .close = rp_close};

void mpcal_spi_replay_bus(struct mpcal_spi_replay *rp, struct mpcal_spi_bus *out)
{
	out->ops = &rp_ops;
	out->ctx = rp;
}

const struct mpcal_spi_trace *mpcal_spi_replay_trace(const struct mpcal_spi_replay *rp)
{
	return rp->tr;
}

size_t mpcal_spi_replay_position(const struct mpcal_spi_replay *rp)
{
	return rp->pos;
}

int mpcal_spi_replay_next_time(const struct mpcal_spi_replay *rp, uint64_t *t_ns)
{
	if (rp->pos >= rp->tr->n_transfers)
		return -1;
	*t_ns = rp->tr->transfers[rp->pos].t_ns;
	return 0;
}

const char *mpcal_spi_replay_error(const struct mpcal_spi_replay *rp)
{
	return rp->failed ? rp->msg : NULL;
}

void mpcal_spi_replay_close(struct mpcal_spi_replay *rp)
{
	if (!rp)
		return;
	mpcal_spi_trace_free(rp->tr);
	free(rp);
}
