/* can-utils candump -l log lines. Writer: byte for byte what candump -l writes
 * (candump.c: "(%010lu.%06lu) %*s %s\n" around lib.c sprint_canframe). Parser:
 * the same grammar as lib.c parse_canframe, plus canplayer's rule of skipping
 * lines that do not start with '(', with a reason for every rejected line. */
#include "mpcal/candump.h"

#include <errno.h>
#include <stdarg.h>
#include <stdbool.h>
#include <string.h>

#define MPCAL_CANDUMP_XSTR(x) #x
#define MPCAL_CANDUMP_STR(x)  MPCAL_CANDUMP_XSTR(x)
#define CAN_ERR_FLAG_BIT      0x20000000u
#define SFF_MASK              0x7FFu
#define EFF_MASK              0x1FFFFFFFu

static const char hexdig[] = "0123456789ABCDEF";

static bool fd_len_valid(unsigned len)
{
	return len <= 8 || len == 12 || len == 16 || len == 20 || len == 24 || len == 32 ||
	       len == 48 || len == 64;
}

static size_t put_hex(char *p, uint32_t v, unsigned digits)
{
	for (unsigned i = 0; i < digits; i++)
		p[i] = hexdig[(v >> (4u * (digits - 1u - i))) & 0xFu];
	return digits;
}

/* Two decimal digits per step: the daemon formats a line per frame. */
static const char dec2[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

static size_t put_dec(char *p, uint64_t v, unsigned min_digits)
{
	char tmp[24];
	unsigned n = sizeof(tmp);
	while (v >= 100u) {
		unsigned r = (unsigned)(v % 100u);
		v /= 100u;
		tmp[--n] = dec2[2u * r + 1u];
		tmp[--n] = dec2[2u * r];
	}
	if (v >= 10u) {
		tmp[--n] = dec2[2u * v + 1u];
		tmp[--n] = dec2[2u * v];
	} else {
		tmp[--n] = (char)('0' + (int)v);
	}
	while (sizeof(tmp) - n < min_digits)
		tmp[--n] = '0';
	size_t len = sizeof(tmp) - n;
	memcpy(p, &tmp[n], len);
	return len;
}

static size_t put_bytes(char *p, const uint8_t *d, unsigned len)
{
	for (unsigned i = 0; i < len; i++) {
		p[2 * i] = hexdig[d[i] >> 4];
		p[2 * i + 1] = hexdig[d[i] & 0xFu];
	}
	return 2u * len;
}

int mpcal_candump_format(char *buf, size_t cap, uint64_t sec, uint32_t usec, const char *iface,
                         const struct mpcal_can_frame *f)
{
	if (!buf || !iface || !f || usec > 999999u)
		return -1;
	size_t ilen = strlen(iface);
	if (ilen == 0 || ilen >= MPCAL_CANDUMP_IFACE_MAX)
		return -1;
	for (size_t i = 0; i < ilen; i++)
		if ((unsigned char)iface[i] <= 0x20u || iface[i] == 0x7F)
			return -1; /* blanks and control characters would break the line */
	bool fd = (f->flags & MPCAL_CANF_FD) != 0;
	bool rtr = (f->flags & MPCAL_CANF_RTR) != 0;
	if (fd ? (f->len > 64 || !fd_len_valid(f->len) || rtr) : f->len > 8)
		return -1;
	if ((f->flags & (MPCAL_CANF_EFF | MPCAL_CANF_ERR)) ? f->id > EFF_MASK : f->id > SFF_MASK)
		return -1;

	char tmp[MPCAL_CANDUMP_LINE_MAX];
	size_t n = 0;
	tmp[n++] = '(';
	n += put_dec(&tmp[n], sec, 10);
	tmp[n++] = '.';
	n += put_dec(&tmp[n], usec, 6);
	tmp[n++] = ')';
	tmp[n++] = ' ';
	memcpy(&tmp[n], iface, ilen);
	n += ilen;
	tmp[n++] = ' ';
	if (f->flags & MPCAL_CANF_ERR)
		n += put_hex(&tmp[n], f->id | CAN_ERR_FLAG_BIT, 8);
	else if (f->flags & MPCAL_CANF_EFF)
		n += put_hex(&tmp[n], f->id, 8);
	else
		n += put_hex(&tmp[n], f->id, 3);
	tmp[n++] = '#';
	if (!fd && rtr) {
		tmp[n++] = 'R';
		if (f->len)
			tmp[n++] = (char)('0' + f->len);
	} else {
		if (fd) {
			unsigned nib = ((f->flags & MPCAL_CANF_BRS) ? 1u : 0u) |
			               ((f->flags & MPCAL_CANF_ESI) ? 2u : 0u) |
			               ((f->flags & MPCAL_CANF_FDF) ? 4u : 0u);
			tmp[n++] = '#';
			tmp[n++] = hexdig[nib];
		}
		n += put_bytes(&tmp[n], f->data, f->len);
		/* candump >= 2021 prints a raw DLC 9..15 of 8-byte classic frames. */
		if (!fd && f->len == 8 && f->len8_dlc > 8 && f->len8_dlc <= 15) {
			tmp[n++] = '_';
			tmp[n++] = hexdig[f->len8_dlc];
		}
	}
	tmp[n++] = '\n';
	if (n + 1 > cap)
		return -1;
	memcpy(buf, tmp, n);
	buf[n] = '\0';
	return (int)n;
}

int mpcal_candump_format_us(char *buf, size_t cap, uint64_t t_us, const char *iface,
                            const struct mpcal_can_frame *f)
{
	return mpcal_candump_format(buf, cap, t_us / 1000000u, (uint32_t)(t_us % 1000000u), iface,
	                            f);
}

int mpcal_candump_write(FILE *fp, uint64_t t_us, const char *iface, const struct mpcal_can_frame *f)
{
	char line[MPCAL_CANDUMP_LINE_MAX];
	int n = mpcal_candump_format_us(line, sizeof(line), t_us, iface, f);
	if (n < 0) {
		errno = EINVAL;
		return -1;
	}
	if (fwrite(line, 1, (size_t)n, fp) != (size_t)n)
		return -1;
	return 0;
}

/* ---- parser */

static int fail(struct mpcal_candump_error *err, size_t col, const char *fmt, ...)
{
	if (err) {
		va_list ap;
		err->column = col;
		va_start(ap, fmt);
		vsnprintf(err->reason, sizeof(err->reason), fmt, ap);
		va_end(ap);
	}
	return -1;
}

static int nibble(char c)
{
	if (c >= '0' && c <= '9')
		return c - '0';
	if (c >= 'A' && c <= 'F')
		return c - 'A' + 10;
	if (c >= 'a' && c <= 'f')
		return c - 'a' + 10;
	return -1;
}

static bool is_space(char c)
{
	return c == ' ' || c == '\t';
}

/* End of the blank-free token starting at b: the host reads long logs, and
 * memchr is several times faster than a byte loop here. */
static size_t token_end(const char *line, size_t b, size_t len)
{
	const char *sp = memchr(line + b, ' ', len - b);
	const char *tab = memchr(line + b, '\t', len - b);
	size_t e = len;
	if (sp && (size_t)(sp - line) < e)
		e = (size_t)(sp - line);
	if (tab && (size_t)(tab - line) < e)
		e = (size_t)(tab - line);
	return e;
}

static int parse_frame(const char *s, size_t len, size_t col0, struct mpcal_can_frame *f,
                       struct mpcal_candump_error *err)
{
	size_t i = 0;
	uint32_t id = 0;
	while (i < len && s[i] != '#') {
		int v = nibble(s[i]);
		if (v < 0)
			return fail(err, col0 + i, "invalid character '%c' in CAN identifier",
			            s[i]);
		if (i >= 8)
			return fail(err, col0 + i, "CAN identifier longer than 8 hex digits");
		id = (id << 4) | (uint32_t)v;
		i++;
	}
	if (i == len)
		return fail(err, col0 + i, "missing '#' after the CAN identifier");
	if (i == 3) {
		if (id > SFF_MASK)
			return fail(err, col0, "11-bit identifier %03X is above 7FF", id);
		f->id = id;
	} else if (i == 8) {
		if (id & 0xC0000000u)
			return fail(err, col0, "identifier %08X has bits above the 29-bit range",
			            id);
		if (id & CAN_ERR_FLAG_BIT) {
			f->flags |= MPCAL_CANF_ERR;
			f->id = id & EFF_MASK;
		} else {
			f->flags |= MPCAL_CANF_EFF;
			f->id = id;
		}
	} else {
		return fail(err, col0,
		            "CAN identifier must have 3 (11-bit) or 8 (29-bit) hex digits, not %zu",
		            i);
	}
	i++; /* '#' */
	unsigned maxlen = 8;
	if (i < len && (s[i] == 'R' || s[i] == 'r')) {
		f->flags |= MPCAL_CANF_RTR;
		i++;
		if (i < len) {
			int v = nibble(s[i]);
			if (v < 0 || v > 8)
				return fail(err, col0 + i,
				            "remote frame length must be one digit 0..8");
			f->len = (uint8_t)v;
			i++;
		}
		if (i != len)
			return fail(err, col0 + i, "unexpected text after the remote frame");
		return 0;
	}
	if (i < len && s[i] == '#') {
		i++;
		if (i >= len)
			return fail(err, col0 + i,
			            "CAN FD frame without the flags nibble after '##'");
		int nib = nibble(s[i]);
		if (nib < 0)
			return fail(err, col0 + i, "CAN FD flags must be one hex digit, not '%c'",
			            s[i]);
		f->flags |= MPCAL_CANF_FD;
		if (nib & 1)
			f->flags |= MPCAL_CANF_BRS;
		if (nib & 2)
			f->flags |= MPCAL_CANF_ESI;
		if (nib & 4)
			f->flags |= MPCAL_CANF_FDF;
		if (f->flags & MPCAL_CANF_ERR)
			return fail(err, col0, "an error frame cannot be a CAN FD frame");
		i++;
		maxlen = 64;
	}
	unsigned n = 0;
	while (i < len) {
		if (s[i] == '.') {
			i++;
			continue;
		}
		if (s[i] == '_' && !(f->flags & MPCAL_CANF_FD)) {
			if (n != 8)
				return fail(err, col0 + i, "a raw DLC suffix needs 8 data bytes");
			if (i + 2 != len)
				return fail(err, col0 + i,
				            "raw DLC suffix must be '_' and one hex digit");
			int v = nibble(s[i + 1]);
			if (v < 9)
				return fail(err, col0 + i + 1, "raw DLC must be 9..F");
			f->len8_dlc = (uint8_t)v;
			break;
		}
		int hi = nibble(s[i]);
		if (hi < 0)
			return fail(err, col0 + i, "invalid character '%c' in CAN data", s[i]);
		if (i + 1 >= len)
			return fail(err, col0 + i, "odd number of hex digits in CAN data");
		int lo = nibble(s[i + 1]);
		if (lo < 0)
			return fail(err, col0 + i + 1, "invalid character '%c' in CAN data",
			            s[i + 1]);
		if (n >= maxlen)
			return fail(err, col0 + i, "more than %u data bytes", maxlen);
		f->data[n++] = (uint8_t)((hi << 4) | lo);
		i += 2;
	}
	if ((f->flags & MPCAL_CANF_FD) && !fd_len_valid(n))
		return fail(err, col0, "%u data bytes is not a valid CAN FD length", n);
	f->len = (uint8_t)n;
	return 0;
}

int mpcal_candump_parse_line(const char *line, size_t len, struct mpcal_candump_record *out,
                             struct mpcal_candump_error *err)
{
	if (err) {
		err->line = 0;
		err->column = 0;
		err->reason[0] = '\0';
	}
	while (len && (line[len - 1] == '\n' || line[len - 1] == '\r'))
		len--;
	if (len == 0 || line[0] != '(')
		return 0;
	memset(out, 0, sizeof(*out));
	size_t i = 1;
	uint64_t sec = 0;
	size_t digits = 0;
	while (i < len && line[i] >= '0' && line[i] <= '9') {
		unsigned d = (unsigned)(line[i] - '0');
		if (digits >= 19 && sec > (UINT64_MAX - d) / 10u)
			return fail(err, i, "timestamp seconds overflow");
		sec = sec * 10u + d;
		i++;
		digits++;
	}
	if (digits == 0)
		return fail(err, i, "timestamp must start with the seconds: '(SECONDS.USEC)'");
	if (i >= len || line[i] != '.')
		return fail(err, i, "expected '.' between timestamp seconds and fraction");
	i++;
	uint64_t frac = 0;
	digits = 0;
	size_t frac_col = i;
	while (i < len && line[i] >= '0' && line[i] <= '9') {
		frac = frac * 10u + (unsigned)(line[i] - '0');
		i++;
		if (++digits > 9)
			return fail(err, frac_col, "timestamp fraction longer than 9 digits");
	}
	if (digits == 6)
		out->usec = (uint32_t)frac;
	else if (digits == 9)
		out->usec = (uint32_t)(frac / 1000u);
	else
		return fail(err, frac_col,
		            "timestamp fraction must have 6 (us) or 9 (ns) digits, not %zu",
		            digits);
	out->sec = sec;
	if (i >= len || line[i] != ')')
		return fail(err, i, "expected ')' after the timestamp");
	i++;
	if (i >= len || !is_space(line[i]))
		return fail(err, i, "expected a space after the timestamp");
	while (i < len && is_space(line[i]))
		i++;
	size_t ib = i;
	while (i < len && !is_space(line[i]))
		i++;
	if (i == ib)
		return fail(err, i, "missing interface name");
	if (i - ib >= MPCAL_CANDUMP_IFACE_MAX)
		return fail(err, ib, "interface name longer than %d characters",
		            MPCAL_CANDUMP_IFACE_MAX - 1);
	for (size_t k = ib; k < i; k++)
		if ((unsigned char)line[k] < 0x20u || line[k] == 0x7F)
			return fail(err, k, "control character in interface name");
	memcpy(out->iface, &line[ib], i - ib);
	out->iface[i - ib] = '\0';
	if (i >= len)
		return fail(err, i, "missing CAN frame after the interface name");
	while (i < len && is_space(line[i]))
		i++;
	size_t fb = i;
	i = token_end(line, fb, len);
	if (i == fb)
		return fail(err, i, "missing CAN frame after the interface name");
	if (parse_frame(&line[fb], i - fb, fb, &out->frame, err) < 0)
		return -1;
	while (i < len && is_space(line[i]))
		i++;
	if (i < len) {
		if ((line[i] == 'R' || line[i] == 'T') && (i + 1 == len || is_space(line[i + 1]))) {
			out->dir = line[i];
			i++;
			while (i < len && is_space(line[i]))
				i++;
		}
		if (i < len)
			return fail(err, i, "unexpected text after the CAN frame");
	}
	return 1;
}

void mpcal_candump_reader_init(struct mpcal_candump_reader *r, FILE *fp)
{
	memset(r, 0, sizeof(*r));
	r->fp = fp;
}

static void set_err(struct mpcal_candump_error *err, unsigned long line, size_t col,
                    const char *reason)
{
	if (!err)
		return;
	err->line = line;
	err->column = col;
	snprintf(err->reason, sizeof(err->reason), "%s", reason);
}

int mpcal_candump_read(struct mpcal_candump_reader *r, struct mpcal_candump_record *out,
                       struct mpcal_candump_error *err)
{
	for (;;) {
		int c;
		if (r->in_long_line) {
			size_t skipped = 0;
			while ((c = getc(r->fp)) != EOF && c != '\n')
				if (++skipped == MPCAL_CANDUMP_SKIP_MAX) {
					r->offset += skipped;
					char reason[64];
					snprintf(reason, sizeof reason,
					         "no end of line within another %u bytes",
					         MPCAL_CANDUMP_SKIP_MAX);
					set_err(err, r->line_no, MPCAL_CANDUMP_LINE_MAX, reason);
					return -1;
				}
			r->offset += skipped + (c == '\n');
			r->in_long_line = false;
			if (c == EOF && !ferror(r->fp))
				return 0;
		}
		r->line_start = r->offset;
		size_t len = 0;
		bool too_long = false, nul = false;
		while ((c = getc(r->fp)) != EOF && c != '\n') {
			if (c == '\0')
				nul = true;
			if (len == MPCAL_CANDUMP_LINE_MAX) {
				too_long = true;
				r->in_long_line = true;
				break;
			}
			r->buf[len++] = (char)c;
		}
		r->offset += len + (c != EOF); /* the newline, or the byte past an over-long line */
		if (c == EOF && ferror(r->fp)) {
			char reason[80];
			snprintf(reason, sizeof(reason), "read error: %s", strerror(errno));
			clearerr(r->fp);
			set_err(err, r->line_no + 1, 0, reason);
			return -1;
		}
		if (c == EOF && len == 0)
			return 0;
		r->line_no++;
		r->buf[len] = '\0';
		if (too_long) {
			set_err(
			    err, r->line_no, MPCAL_CANDUMP_LINE_MAX,
			    "line longer than " MPCAL_CANDUMP_STR(MPCAL_CANDUMP_LINE_MAX) " bytes");
			return -1;
		}
		if (nul && len && r->buf[0] == '(') {
			set_err(err, r->line_no, strlen(r->buf), "NUL byte in line");
			return -1;
		}
		int rc = mpcal_candump_parse_line(r->buf, len, out, err);
		if (rc == 0) {
			r->ignored++;
			continue;
		}
		if (rc < 0 && err)
			err->line = r->line_no;
		return rc;
	}
}
