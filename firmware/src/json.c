/* Strict JSON reader (see adisd/json.h). */
#include "adisd/json.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

struct parser {
	struct adisd_json *j;
	const char *s;
	size_t n, pos;
	char *err;
	size_t errlen;
	int failed;
};

static void fail(struct parser *p, const char *why)
{
	if (p->failed)
		return;
	p->failed = 1;
	size_t line = 1, col = 1;
	for (size_t i = 0; i < p->pos && i < p->n; i++) {
		if (p->s[i] == '\n') {
			line++;
			col = 1;
		} else {
			col++;
		}
	}
	snprintf(p->err, p->errlen, "line %zu, column %zu: %s", line, col, why);
}

static void ws(struct parser *p)
{
	while (p->pos < p->n) {
		char c = p->s[p->pos];
		if (c != ' ' && c != '\t' && c != '\n' && c != '\r')
			break;
		p->pos++;
	}
}

static int32_t new_node(struct parser *p, enum adisd_json_type t)
{
	if (p->j->n_nodes >= ADISD_JSON_MAX_NODES) {
		fail(p, "too many values (the calibration file is larger than expected)");
		return -1;
	}
	int32_t i = (int32_t)p->j->n_nodes++;
	struct adisd_json_node *nd = &p->j->nodes[i];
	memset(nd, 0, sizeof(*nd));
	nd->type = t;
	nd->key = -1;
	nd->first_child = -1;
	nd->next = -1;
	nd->start = (uint32_t)p->pos;
	return i;
}

static int hexval(char c)
{
	if (c >= '0' && c <= '9')
		return c - '0';
	if (c >= 'a' && c <= 'f')
		return c - 'a' + 10;
	if (c >= 'A' && c <= 'F')
		return c - 'A' + 10;
	return -1;
}

/* The four hex digits at s (n bytes left) as a number, or -1. */
static long hex4(const char *s, size_t n)
{
	long v = 0;
	if (n < 4)
		return -1;
	for (size_t k = 0; k < 4; k++) {
		const int h = hexval(s[k]);
		if (h < 0)
			return -1;
		v = v * 16 + h;
	}
	return v;
}

/* Length of the UTF-8 sequence at s (n bytes left), or 0 if it is not well formed:
 * no overlong form, no surrogate, nothing above U+10FFFF (RFC 3629). */
static size_t utf8_sequence(const unsigned char *s, size_t n)
{
	size_t len;
	uint32_t cp, min;
	if (s[0] < 0x80)
		return 1;
	if ((s[0] & 0xE0u) == 0xC0u) {
		len = 2, cp = s[0] & 0x1Fu, min = 0x80;
	} else if ((s[0] & 0xF0u) == 0xE0u) {
		len = 3, cp = s[0] & 0x0Fu, min = 0x800;
	} else if ((s[0] & 0xF8u) == 0xF0u) {
		len = 4, cp = s[0] & 0x07u, min = 0x10000;
	} else {
		return 0;
	}
	if (n < len)
		return 0;
	for (size_t k = 1; k < len; k++) {
		if ((s[k] & 0xC0u) != 0x80u)
			return 0;
		cp = (cp << 6) | (s[k] & 0x3Fu);
	}
	if (cp < min || cp > 0x10FFFFu || (cp >= 0xD800u && cp <= 0xDFFFu))
		return 0;
	return len;
}

static int32_t parse_string(struct parser *p)
{
	p->pos++; /* opening quote */
	int32_t i = new_node(p, ADISD_JSON_STRING);
	if (i < 0)
		return -1;
	size_t start = p->pos;
	while (p->pos < p->n) {
		unsigned char c = (unsigned char)p->s[p->pos];
		if (c == '"') {
			p->j->nodes[i].start = (uint32_t)start;
			p->j->nodes[i].len = (uint32_t)(p->pos - start);
			p->pos++;
			return i;
		}
		if (c < 0x20) {
			fail(p, "control character in string");
			return -1;
		}
		if (c >= 0x80) {
			const size_t len =
			    utf8_sequence((const unsigned char *)p->s + p->pos, p->n - p->pos);
			if (!len) {
				fail(p, "invalid UTF-8 in string");
				return -1;
			}
			p->pos += len;
			continue;
		}
		if (c == '\\') {
			p->pos++;
			if (p->pos >= p->n)
				break;
			char e = p->s[p->pos];
			if (e == 'u') {
				const long u = hex4(p->s + p->pos + 1, p->n - p->pos - 1);
				if (u < 0) {
					fail(p, "bad \\u escape");
					return -1;
				}
				p->pos += 4;
				/* a UTF-16 surrogate is a character only as a high-low pair */
				const bool high = u >= 0xD800 && u <= 0xDBFF;
				const long low = high && p->pos + 2 < p->n &&
				                         p->s[p->pos + 1] == '\\' &&
				                         p->s[p->pos + 2] == 'u'
				                     ? hex4(p->s + p->pos + 3, p->n - p->pos - 3)
				                     : -1;
				if ((u >= 0xDC00 && u <= 0xDFFF) ||
				    (high && !(low >= 0xDC00 && low <= 0xDFFF))) {
					fail(p, "a \\u escape of a lone UTF-16 surrogate");
					return -1;
				}
				if (high)
					p->pos += 6;
			} else if (!strchr("\"\\/bfnrt", e)) {
				fail(p, "bad escape in string");
				return -1;
			}
		}
		p->pos++;
	}
	fail(p, "unterminated string");
	return -1;
}

static int32_t parse_number(struct parser *p)
{
	size_t st = p->pos;
	int32_t i = new_node(p, ADISD_JSON_NUMBER);
	if (i < 0)
		return -1;
	if (p->pos < p->n && p->s[p->pos] == '-')
		p->pos++;
	if (p->pos >= p->n) {
		fail(p, "bad number");
		return -1;
	}
	if (p->s[p->pos] == '0') {
		p->pos++;
	} else if (p->s[p->pos] >= '1' && p->s[p->pos] <= '9') {
		while (p->pos < p->n && p->s[p->pos] >= '0' && p->s[p->pos] <= '9')
			p->pos++;
	} else {
		fail(p, "bad number");
		return -1;
	}
	if (p->pos < p->n && p->s[p->pos] == '.') {
		p->pos++;
		size_t d = p->pos;
		while (p->pos < p->n && p->s[p->pos] >= '0' && p->s[p->pos] <= '9')
			p->pos++;
		if (p->pos == d) {
			fail(p, "bad number: digits expected after '.'");
			return -1;
		}
	}
	if (p->pos < p->n && (p->s[p->pos] == 'e' || p->s[p->pos] == 'E')) {
		p->pos++;
		if (p->pos < p->n && (p->s[p->pos] == '+' || p->s[p->pos] == '-'))
			p->pos++;
		size_t d = p->pos;
		while (p->pos < p->n && p->s[p->pos] >= '0' && p->s[p->pos] <= '9')
			p->pos++;
		if (p->pos == d) {
			fail(p, "bad number: exponent digits expected");
			return -1;
		}
	}
	char buf[MPCAL_CALIB_MAX_NUMBER_CHARS + 1];
	size_t len = p->pos - st;
	if (len >= sizeof(buf)) {
		fail(p, "number longer than 63 characters");
		return -1;
	}
	memcpy(buf, p->s + st, len);
	buf[len] = '\0';
	p->j->nodes[i].number = strtod(buf, NULL);
	if (!isfinite(p->j->nodes[i].number)) {
		fail(p, "number beyond the range of a double");
		return -1;
	}
	p->j->nodes[i].start = (uint32_t)st;
	p->j->nodes[i].len = (uint32_t)len;
	return i;
}

static int32_t parse_value(struct parser *p, int depth);

static int keys_equal(const struct adisd_json *j, int32_t a, int32_t b)
{
	const struct adisd_json_node *x = &j->nodes[a], *y = &j->nodes[b];
	return x->len == y->len && memcmp(j->text + x->start, j->text + y->start, x->len) == 0;
}

static int32_t parse_container(struct parser *p, int depth, int is_obj)
{
	if (depth >= ADISD_JSON_MAX_DEPTH) {
		fail(p, "nesting too deep");
		return -1;
	}
	int32_t i = new_node(p, is_obj ? ADISD_JSON_OBJECT : ADISD_JSON_ARRAY);
	if (i < 0)
		return -1;
	p->pos++;
	ws(p);
	char close = is_obj ? '}' : ']';
	if (p->pos < p->n && p->s[p->pos] == close) {
		p->pos++;
		return i;
	}
	int32_t last = -1;
	for (;;) {
		int32_t key = -1;
		ws(p);
		if (is_obj) {
			if (p->pos >= p->n || p->s[p->pos] != '"') {
				fail(p, "object key (a string) expected");
				return -1;
			}
			key = parse_string(p);
			if (key < 0)
				return -1;
			/* keys are compared as written: an escaped key would never match */
			if (memchr(p->s + p->j->nodes[key].start, '\\', p->j->nodes[key].len)) {
				fail(p, "escape sequence in an object key");
				return -1;
			}
			for (int32_t c = p->j->nodes[i].first_child; c >= 0;
			     c = p->j->nodes[c].next)
				if (keys_equal(p->j, p->j->nodes[c].key, key)) {
					fail(p, "duplicate key");
					return -1;
				}
			ws(p);
			if (p->pos >= p->n || p->s[p->pos] != ':') {
				fail(p, "':' expected");
				return -1;
			}
			p->pos++;
		}
		int32_t v = parse_value(p, depth + 1);
		if (v < 0)
			return -1;
		p->j->nodes[v].key = key;
		if (last < 0)
			p->j->nodes[i].first_child = v;
		else
			p->j->nodes[last].next = v;
		last = v;
		p->j->nodes[i].n_children++;
		ws(p);
		if (p->pos < p->n && p->s[p->pos] == ',') {
			p->pos++;
			continue;
		}
		if (p->pos < p->n && p->s[p->pos] == close) {
			p->pos++;
			return i;
		}
		fail(p, is_obj ? "',' or '}' expected" : "',' or ']' expected");
		return -1;
	}
}

static int32_t parse_literal(struct parser *p, const char *word, enum adisd_json_type t)
{
	size_t l = strlen(word);
	if (p->pos + l > p->n || memcmp(p->s + p->pos, word, l) != 0) {
		fail(p, "unexpected character");
		return -1;
	}
	int32_t i = new_node(p, t);
	p->pos += l;
	return i;
}

static int32_t parse_value(struct parser *p, int depth)
{
	ws(p);
	if (p->pos >= p->n) {
		fail(p, "unexpected end of input");
		return -1;
	}
	char c = p->s[p->pos];
	switch (c) {
	case '{':
		return parse_container(p, depth, 1);
	case '[':
		return parse_container(p, depth, 0);
	case '"':
		return parse_string(p);
	case 't':
		return parse_literal(p, "true", ADISD_JSON_TRUE);
	case 'f':
		return parse_literal(p, "false", ADISD_JSON_FALSE);
	case 'n':
		return parse_literal(p, "null", ADISD_JSON_NULL);
	default:
		if (c == '-' || (c >= '0' && c <= '9'))
			return parse_number(p);
		fail(p, "unexpected character");
		return -1;
	}
}

int adisd_json_parse(struct adisd_json *j, const char *text, size_t len, char *err, size_t errlen)
{
	struct parser p = {j, text, len, 0, err, errlen, 0};
	j->text = text;
	j->text_len = len;
	j->n_nodes = 0;
	if (len >= 3 && !memcmp(text, "\xEF\xBB\xBF", 3)) {
		fail(&p, "a UTF-8 byte-order mark at the start (JSON text has none)");
		return -1;
	}
	const char *nul = memchr(text, '\0', len);
	if (nul) {
		p.pos = (size_t)(nul - text);
		fail(&p, "NUL byte");
		return -1;
	}
	int32_t root = parse_value(&p, 0);
	if (root < 0)
		return -1;
	ws(&p);
	if (p.pos != len) {
		fail(&p, "trailing characters after the JSON value");
		return -1;
	}
	return 0;
}

int32_t adisd_json_get(const struct adisd_json *j, int32_t obj, const char *key)
{
	if (obj < 0 || j->nodes[obj].type != ADISD_JSON_OBJECT)
		return -1;
	size_t kl = strlen(key);
	for (int32_t c = j->nodes[obj].first_child; c >= 0; c = j->nodes[c].next) {
		const struct adisd_json_node *k = &j->nodes[j->nodes[c].key];
		if (k->len == kl && memcmp(j->text + k->start, key, kl) == 0)
			return c;
	}
	return -1;
}

int32_t adisd_json_at(const struct adisd_json *j, int32_t arr, uint32_t i)
{
	if (arr < 0 || j->nodes[arr].type != ADISD_JSON_ARRAY)
		return -1;
	int32_t c = j->nodes[arr].first_child;
	for (uint32_t k = 0; c >= 0 && k < i; k++)
		c = j->nodes[c].next;
	return c;
}

/* The character at s[*i] of a string parse_string accepted, escapes decoded,
 * as UTF-8 into out (up to 4 bytes); *i moves past it. */
static size_t next_char(const char *s, size_t *i, char out[4])
{
	if (s[*i] != '\\') {
		out[0] = s[(*i)++];
		return 1;
	}
	const char e = s[*i + 1];
	*i += 2;
	if (e != 'u') {
		static const char from[] = "bfnrt", to[] = "\b\f\n\r\t";
		const char *k = strchr(from, e);
		out[0] = k ? to[k - from] : e;
		return 1;
	}
	unsigned long cp = (unsigned long)hex4(s + *i, 4);
	*i += 4;
	if (cp >= 0xD800 && cp <= 0xDBFF) { /* the low half follows: parse_string checked */
		cp =
		    0x10000 + ((cp - 0xD800) << 10) + ((unsigned long)hex4(s + *i + 2, 4) - 0xDC00);
		*i += 6;
	}
	if (cp < 0x80) {
		out[0] = (char)cp;
		return 1;
	}
	if (cp < 0x800) {
		out[0] = (char)(0xC0 | (cp >> 6));
		out[1] = (char)(0x80 | (cp & 0x3F));
		return 2;
	}
	if (cp < 0x10000) {
		out[0] = (char)(0xE0 | (cp >> 12));
		out[1] = (char)(0x80 | ((cp >> 6) & 0x3F));
		out[2] = (char)(0x80 | (cp & 0x3F));
		return 3;
	}
	out[0] = (char)(0xF0 | (cp >> 18));
	out[1] = (char)(0x80 | ((cp >> 12) & 0x3F));
	out[2] = (char)(0x80 | ((cp >> 6) & 0x3F));
	out[3] = (char)(0x80 | (cp & 0x3F));
	return 4;
}

bool adisd_json_str_eq(const struct adisd_json *j, int32_t node, const char *s)
{
	if (node < 0 || j->nodes[node].type != ADISD_JSON_STRING)
		return false;
	const char *raw = j->text + j->nodes[node].start;
	const size_t n = j->nodes[node].len, l = strlen(s);
	size_t i = 0, o = 0;
	while (i < n) {
		char c[4];
		const size_t k = next_char(raw, &i, c);
		if (o + k > l || memcmp(s + o, c, k) != 0)
			return false;
		o += k;
	}
	return o == l;
}

void adisd_json_str_copy(const struct adisd_json *j, int32_t node, char *out, size_t outlen)
{
	size_t o = 0;
	if (outlen == 0)
		return;
	if (node >= 0 && j->nodes[node].type == ADISD_JSON_STRING) {
		const char *raw = j->text + j->nodes[node].start;
		const size_t n = j->nodes[node].len;
		size_t i = 0;
		while (i < n) {
			char c[4];
			const size_t k = next_char(raw, &i, c);
			if (o + k + 1 > outlen)
				break;
			memcpy(out + o, c, k);
			o += k;
		}
	}
	out[o] = '\0';
}
