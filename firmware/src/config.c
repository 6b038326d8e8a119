/* INI file and command line (see adisd/config.h). */
#include "adisd/config.h"

#include <ctype.h>
#include <errno.h>
#include <getopt.h>
#include <ini.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "mpcal/adis16350_regs.h"
#include "mpcal/quote.h"
#include "mpcal/user_file.h"

void adisd_options_defaults(struct adisd_options *o)
{
	memset(o, 0, sizeof(*o));
	adis_config_defaults(&o->adis);
	o->emu_seed = 1;
	o->fault_threshold = 3;
	o->drdy_timeout_periods = 4;
	o->backoff_min_ns = 100000000LL;
	o->backoff_max_ns = 5000000000LL;
	o->max_start_attempts = 0;
	o->resampler = ADISD_RS_CUBIC;
	o->can_node = 1;
	o->can_temp_every = 1;
	o->can_timeref_every = 200;
	o->can_health_every = 200;
	o->kf_enabled = true;
	o->mlockall = true;
	o->cpu = -1;
	o->log_level = 6;
}

/* --- value parsers: 0 or -1 with a reason */
static int parse_bool(const char *v, bool *out)
{
	if (!strcasecmp(v, "yes") || !strcasecmp(v, "true") || !strcasecmp(v, "on") ||
	    !strcmp(v, "1")) {
		*out = true;
		return 0;
	}
	if (!strcasecmp(v, "no") || !strcasecmp(v, "false") || !strcasecmp(v, "off") ||
	    !strcmp(v, "0")) {
		*out = false;
		return 0;
	}
	return -1;
}

/* Numbers are decimal digits only: strtoull would also take a blank, a sign (" -1"
 * becomes 2^64 - 1) and, with base 0, a leading zero as octal ("010" is 8). */
static bool is_plain_decimal(const char *v)
{
	if (!isdigit((unsigned char)v[0]) || (v[0] == '0' && v[1] != '\0'))
		return false;
	for (const char *c = v; *c; c++)
		if (!isdigit((unsigned char)*c))
			return false;
	return true;
}

static int parse_u64(const char *v, uint64_t lo, uint64_t hi, uint64_t *out)
{
	char *end;
	errno = 0;
	if (!is_plain_decimal(v))
		return -1;
	unsigned long long x = strtoull(v, &end, 10);
	if (errno || *end || x < lo || x > hi)
		return -1;
	*out = x;
	return 0;
}

/* A register value: decimal, or hexadecimal with an explicit 0x as the data sheet
 * writes register contents. */
static int parse_register(const char *v, uint32_t lo, uint32_t hi, uint32_t *out)
{
	if ((v[0] == '0' && (v[1] == 'x' || v[1] == 'X'))) {
		const char *digits = v + 2;
		if (!*digits || strlen(digits) > 8)
			return -1;
		for (const char *c = digits; *c; c++)
			if (!isxdigit((unsigned char)*c))
				return -1;
		unsigned long x = strtoul(digits, NULL, 16);
		if (x < lo || x > hi)
			return -1;
		*out = (uint32_t)x;
		return 0;
	}
	uint64_t x;
	if (parse_u64(v, lo, hi, &x))
		return -1;
	*out = (uint32_t)x;
	return 0;
}

static int parse_u32(const char *v, uint32_t lo, uint32_t hi, uint32_t *out)
{
	uint64_t x;
	if (parse_u64(v, lo, hi, &x))
		return -1;
	*out = (uint32_t)x;
	return 0;
}

static int parse_double(const char *v, double lo, double hi, double *out)
{
	char *end;
	errno = 0;
	/* a digit or a dot first: no blank, sign, hex float, inf or nan */
	if (!isdigit((unsigned char)v[0]) && !(v[0] == '.' && isdigit((unsigned char)v[1])))
		return -1;
	double x = strtod(v, &end);
	if (errno || !*v || *end || !isfinite(x) || x < lo || x > hi)
		return -1;
	*out = x;
	return 0;
}

/* A run length in seconds, into ns. It must give at least one output sample: a
 * value that rounds to nothing would otherwise mean "no limit" and run forever. */
static int parse_duration(const char *v, int64_t *out_ns)
{
	double s;
	if (parse_double(v, 0, 1e7, &s))
		return -1;
	const int64_t ns = (int64_t)llround(s * 1e9);
	if (ns < ADISD_GRID_NS)
		return -1;
	*out_ns = ns;
	return 0;
}

/* A network interface name as the kernel takes it (dev_valid_name): 1..15
 * characters, not "." or "..", no '/', ':' or white space. */
static int copy_ifname(char *dst, size_t cap, const char *v)
{
	const size_t n = strlen(v);
	if (n == 0 || n >= cap || n > 15 || !strcmp(v, ".") || !strcmp(v, ".."))
		return -1;
	for (const char *c = v; *c; c++)
		if (*c == '/' || *c == ':' || isspace((unsigned char)*c) ||
		    iscntrl((unsigned char)*c))
			return -1;
	snprintf(dst, cap, "%s", v);
	return 0;
}

static int copy_str(char *dst, size_t cap, const char *v)
{
	if (strlen(v) >= cap)
		return -1;
	snprintf(dst, cap, "%s", v);
	return 0;
}

static int parse_rate(struct adisd_options *o, const char *v)
{
	if (!strcmp(v, "200")) {
		o->rate_native = false;
		return 0;
	}
	if (!strcmp(v, "native")) {
		o->rate_native = true;
		return 0;
	}
	return -1;
}

static int parse_range(struct adisd_options *o, const char *v)
{
	if (!strcmp(v, "300"))
		o->adis.range = ADIS_SENS_RANGE_300;
	else if (!strcmp(v, "150"))
		o->adis.range = ADIS_SENS_RANGE_150;
	else if (!strcmp(v, "75"))
		o->adis.range = ADIS_SENS_RANGE_75;
	else
		return -1;
	return 0;
}

static int parse_taps(struct adisd_options *o, const char *v)
{
	uint32_t taps;
	if (parse_u32(v, 1, 64, &taps))
		return -1;
	for (uint8_t m = 0; m <= ADIS_SENS_FILTER_M_MAX; m++)
		if ((1u << m) == taps) {
			o->adis.filter_m = m;
			return 0;
		}
	return -1;
}

/* One key: 0 ok, -1 bad value (why in *why), -2 unknown key. */
static int set_key(struct adisd_options *o, const char *sec, const char *key, const char *v,
                   const char **why)
{
	uint32_t u;
#define KEY(s, k) (!strcmp(sec, s) && !strcmp(key, k))
	if (KEY("sensor", "source")) {
		*why = "too long";
		return copy_str(o->sensor, sizeof(o->sensor), v);
	}
	if (KEY("sensor", "drdy")) {
		*why = "CHIP:LINE, none or timer expected";
		if (!strcmp(v, "none") || !strcmp(v, "timer")) {
			/* no line: poll; "timer" also replaces the emulator's pin */
			snprintf(o->drdy, sizeof(o->drdy), "%s", strcmp(v, "timer") ? "" : "timer");
			return 0;
		}
		if (!strcmp(v, "none")) {
			o->drdy[0] = '\0';
			return 0;
		}
		return copy_str(o->drdy, sizeof(o->drdy), v);
	}
	if (KEY("sensor", "reset")) {
		*why = "CHIP:LINE or none expected";
		if (!strcmp(v, "none")) {
			o->reset_gpio[0] = '\0';
			return 0;
		}
		return copy_str(o->reset_gpio, sizeof(o->reset_gpio), v);
	}
	if (KEY("sensor", "drdy_dio")) {
		*why = "1 or 2 expected";
		if (parse_u32(v, 1, 2, &u))
			return -1;
		o->adis.drdy_dio2 = u == 2;
		return 0;
	}
	if (KEY("sensor", "smpl_prd")) {
		*why = "a SMPL_PRD register value 0x01..0xFF expected";
		if (parse_register(v, 1, 0xFF, &u))
			return -1;
		o->adis.smpl_prd = (uint8_t)u;
		return 0;
	}
	if (KEY("sensor", "gyro_range")) {
		*why = "300, 150 or 75 expected";
		return parse_range(o, v);
	}
	if (KEY("sensor", "filter_taps")) {
		*why = "1, 2, 4, 8, 16, 32 or 64 expected";
		return parse_taps(o, v);
	}
	if (KEY("sensor", "selftest")) {
		*why = "yes or no expected";
		return parse_bool(v, &o->adis.selftest);
	}
	if (KEY("sensor", "sclk_hz")) {
		*why = "10000..2000000 expected";
		return parse_u32(v, ADIS_SCLK_MIN_HZ, ADIS_FAST_SCLK_MAX_HZ, &o->adis.sclk_fast_hz);
	}
	if (KEY("sensor", "reset_wait_ms")) {
		*why = "150..5000 expected (the datasheet start-up time is the minimum)";
		if (parse_u32(v, (uint32_t)(ADIS_RESET_NS / 1000000u), 5000, &u))
			return -1;
		o->adis.reset_wait_ns = (int64_t)u * 1000000LL;
		return 0;
	}
	if (KEY("sensor", "fault_threshold")) {
		*why = "1..1000 expected";
		return parse_u32(v, 1, 1000, &o->fault_threshold);
	}
	if (KEY("sensor", "drdy_timeout_periods")) {
		*why = "2..1000 expected";
		return parse_u32(v, 2, 1000, &o->drdy_timeout_periods);
	}
	if (KEY("sensor", "backoff_min_ms") || KEY("sensor", "backoff_max_ms")) {
		*why = "1..600000 expected";
		if (parse_u32(v, 1, 600000, &u))
			return -1;
		if (!strcmp(key, "backoff_min_ms"))
			o->backoff_min_ns = (int64_t)u * 1000000LL;
		else
			o->backoff_max_ns = (int64_t)u * 1000000LL;
		return 0;
	}
	if (KEY("sensor", "max_start_attempts")) {
		*why = "0 (forever) .. 1000000 expected";
		return parse_u32(v, 0, 1000000, &o->max_start_attempts);
	}
	if (KEY("sensor", "seed")) {
		*why = "an unsigned integer expected";
		return parse_u64(v, 0, UINT64_MAX, &o->emu_seed);
	}
	if (KEY("output", "rate")) {
		*why = "200 or native expected";
		return parse_rate(o, v);
	}
	if (KEY("output", "resampler")) {
		*why = "cubic or linear expected";
		if (!strcmp(v, "cubic"))
			o->resampler = ADISD_RS_CUBIC;
		else if (!strcmp(v, "linear"))
			o->resampler = ADISD_RS_LINEAR;
		else
			return -1;
		return 0;
	}
	if (KEY("output", "can")) {
		*why =
		    "an interface name (1..15 characters, no blank, '/' or ':') or none expected";
		if (!strcmp(v, "none")) {
			o->can_iface[0] = '\0';
			return 0;
		}
		return copy_ifname(o->can_iface, sizeof(o->can_iface), v);
	}
	if (KEY("output", "can_fd")) {
		*why = "yes or no expected";
		return parse_bool(v, &o->can_fd);
	}
	if (KEY("output", "can_brs")) {
		*why = "yes or no expected";
		return parse_bool(v, &o->can_brs);
	}
	if (KEY("output", "can_kf_frames")) {
		*why = "yes or no expected";
		return parse_bool(v, &o->can_send_kf);
	}
	if (KEY("output", "can_node")) {
		*why = "1..63 expected";
		return parse_u32(v, 1, 63, &o->can_node);
	}
	if (KEY("output", "temp_every")) {
		*why = "0..65535 expected";
		return parse_u32(v, 0, 65535, &o->can_temp_every);
	}
	if (KEY("output", "timeref_every")) {
		*why = "1..255 expected";
		return parse_u32(v, 1, 255, &o->can_timeref_every);
	}
	if (KEY("output", "health_every")) {
		*why = "0 (never) .. 65535 expected";
		return parse_u32(v, 0, 65535, &o->can_health_every);
	}
	if (KEY("output", "can_log")) {
		*why = "too long";
		return copy_str(o->can_log, sizeof(o->can_log), v);
	}
	if (KEY("output", "can_log_iface")) {
		*why = "an interface name (1..15 characters, no blank, '/' or ':') expected";
		if (!*v) { /* empty: the streaming interface's name, or can0 */
			o->can_log_iface[0] = '\0';
			return 0;
		}
		return copy_ifname(o->can_log_iface, sizeof(o->can_log_iface), v);
	}
	if (KEY("output", "log")) {
		*why = "too long";
		return copy_str(o->log_path, sizeof(o->log_path), v);
	}
	if (KEY("calibration", "file")) {
		*why = "too long";
		return copy_str(o->calib_path, sizeof(o->calib_path), v);
	}
	if (KEY("filter", "enabled")) {
		*why = "yes or no expected";
		return parse_bool(v, &o->kf_enabled);
	}
	if (KEY("filter", "accel_noise_g_rthz")) {
		*why = "a noise density in g/sqrt(Hz), 0 (default) .. 1 expected";
		return parse_double(v, 0, 1, &o->kf_accel_noise_g_rthz);
	}
	if (KEY("filter", "model_noise")) {
		*why = "0 (default) .. 1e6 expected";
		return parse_double(v, 0, 1e6, &o->kf_model_noise);
	}
	if (KEY("realtime", "mlockall")) {
		*why = "yes or no expected";
		return parse_bool(v, &o->mlockall);
	}
	if (KEY("realtime", "sched_fifo_priority")) {
		*why = "0 (off) .. 99 expected";
		if (parse_u32(v, 0, 99, &u))
			return -1;
		o->sched_fifo_priority = (int)u;
		return 0;
	}
	if (KEY("realtime", "cpu")) {
		*why = "a CPU number or -1 expected";
		if (!strcmp(v, "-1")) {
			o->cpu = -1;
			return 0;
		}
		if (parse_u32(v, 0, 1023, &u))
			return -1;
		o->cpu = (int)u;
		return 0;
	}
	if (KEY("run", "duration")) {
		*why = "seconds of at least one output period (0.005) expected; leave the key out "
		       "to run until stopped";
		return parse_duration(v, &o->duration_ns);
	}
	if (KEY("run", "log_level")) {
		*why = "0..7 expected";
		if (parse_u32(v, 0, 7, &u))
			return -1;
		o->log_level = (int)u;
		return 0;
	}
	if (KEY("debug", "frame_period_us")) {
		*why = "0 (datasheet timing) .. 100000 expected";
		return parse_u32(v, 0, 100000, &o->debug_frame_period_us);
	}
#undef KEY
	return -2;
}

/* What a value that failed looks like to a reader who meant a number. */
static const char *number_form_hint(const char *v)
{
	bool leading_zero = v[0] == '0' && v[1] != '\0';
	for (const char *c = v; leading_zero && *c; c++)
		leading_zero = isdigit((unsigned char)*c);
	if (leading_zero || v[0] == '-' || v[0] == '+' || isspace((unsigned char)v[0]))
		return " (numbers are decimal, without a sign, blank or leading zero)";
	return "";
}

/* The file is read line by line here, not by ini_parse, so that the handler knows the
 * line it is called for (inih reports only the first error's line, while its handler
 * goes on being called for the lines after it) and a line longer than inih's buffer
 * is refused with its own message instead of being split into a syntax error. */
struct ini_reader {
	FILE *f;
	int lineno;
	int overlong_line; /* first line that did not fit the buffer, 0 if none */
};

static char *read_ini_line(char *buf, int size, void *stream)
{
	struct ini_reader *r = stream;
	if (r->overlong_line || !fgets(buf, size, r->f))
		return NULL;
	r->lineno++;
	const size_t n = strlen(buf);
	if (n + 1 == (size_t)size && buf[n - 1] != '\n' && !feof(r->f)) {
		r->overlong_line = r->lineno; /* stop here: the rest of the file is not read */
		return NULL;
	}
	return buf;
}

/* A user's text in a message: control bytes escaped, long fields cut. */
struct quoted {
	char s[4 * MPCAL_QUOTE_MAX_SHOWN + 32];
};
static struct quoted quote(const char *v)
{
	struct quoted q;
	mpcal_quote(q.s, sizeof q.s, v, strlen(v), MPCAL_QUOTE_MAX_SHOWN);
	return q;
}

struct ini_ctx {
	struct adisd_options *o;
	const struct ini_reader *reader;
	char msg[1024];
	int msg_line; /* the line msg is about: the first bad key or value */
};

static int on_ini_key(void *user, const char *section, const char *name, const char *value)
{
	struct ini_ctx *c = user;
	const char *why = "";
	int rc = set_key(c->o, section, name, value, &why);
	if (rc == 0 || c->msg_line)
		return rc == 0;
	c->msg_line = c->reader->lineno;
	if (rc == -2)
		snprintf(c->msg, sizeof(c->msg), "unknown key \"%s\" in section [%s]",
		         quote(name).s, quote(section).s);
	else
		snprintf(c->msg, sizeof(c->msg), "[%s] %s = \"%s\": %s%s", quote(section).s,
		         quote(name).s, quote(value).s, why, number_form_hint(value));
	return 0;
}

int adisd_options_load_ini(struct adisd_options *o, const char *path, char *err, size_t errlen)
{
	char why[96];
	FILE *f = mpcal_fopen_user_file(path, false, why, sizeof why);
	if (!f) {
		snprintf(err, errlen, "%s: cannot open: %s", quote(path).s, why);
		return MPCAL_EXIT_CONFIG;
	}
	const int rc = adisd_options_read_ini(o, f, path, err, errlen);
	fclose(f);
	return rc;
}

int adisd_options_read_ini(struct adisd_options *o, FILE *f, const char *path, char *err,
                           size_t errlen)
{
	struct ini_reader reader = {f, 0, 0};
	struct ini_ctx c = {o, &reader, "", 0};
	int rc = ini_parse_stream(read_ini_line, &reader, on_ini_key, &c);
	const bool read_error = ferror(reader.f) != 0;
	if (rc == -2) {
		snprintf(err, errlen, "%s: out of memory", path);
		return MPCAL_EXIT_CONFIG;
	}
	if (read_error) {
		snprintf(err, errlen, "%s: read error after line %d", path, reader.lineno);
		return MPCAL_EXIT_CONFIG;
	}
	/* the first problem in the file, whichever kind it is */
	int line = rc > 0 ? rc : 0;
	const char *what = "syntax error (lines are [section], key = value, or # comments)";
	char longmsg[96];
	if (reader.overlong_line && (!line || reader.overlong_line <= line)) {
		line = reader.overlong_line;
		snprintf(longmsg, sizeof longmsg,
		         "line longer than %d characters, the most one takes", ini_max_line - 3);
		what = longmsg;
	} else if (line && c.msg_line == line) {
		what = c.msg;
	}
	if (line) {
		snprintf(err, errlen, "%s:%d: %s", path, line, what);
		return MPCAL_EXIT_CONFIG;
	}
	return 0;
}

/* dir/base with the directory resolved, so that "x.log" and "./x.log" compare equal
 * before either file exists. */
static void canonical_path(const char *path, char *out, size_t cap)
{
	char dir[ADISD_PATH_MAX];
	const char *slash = strrchr(path, '/');
	const char *base = slash ? slash + 1 : path;
	if (!slash)
		snprintf(dir, sizeof dir, ".");
	else if (slash == path)
		snprintf(dir, sizeof dir, "/");
	else
		snprintf(dir, sizeof dir, "%.*s", (int)(slash - path), path);
	char resolved[4096];
	if (realpath(dir, resolved))
		snprintf(out, cap, "%s/%s", resolved, base);
	else
		snprintf(out, cap, "%s", path);
}

static bool same_file(const char *a, const char *b)
{
	if (!strcmp(a, b))
		return true;
	struct stat sa, sb;
	if (!stat(a, &sa) && !stat(b, &sb))
		return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
	char ca[4096 + ADISD_PATH_MAX + 2], cb[sizeof ca];
	canonical_path(a, ca, sizeof ca);
	canonical_path(b, cb, sizeof cb);
	return !strcmp(ca, cb);
}

/* Two outputs on one path would interleave two formats in one file, and an output
 * on an input's path would overwrite it. */
static int check_distinct_files(const struct adisd_options *o, char *err, size_t errlen)
{
	const struct {
		const char *what, *path;
		bool output;
	} files[] = {
	    {"the native recording (--log, [output] log)", o->log_path, true},
	    {"the candump log (--can-log, [output] can_log)", o->can_log, true},
	    {"the SPI trace (--record-spi)", o->record_spi, true},
	    {"the calibration (--calib, [calibration] file)", o->calib_path, false},
	    {"the replayed SPI trace (--replay-spi)", o->replay_spi, false},
	    {"the configuration (--config)", o->config_path, false},
	};
	const size_t n = sizeof files / sizeof files[0];
	for (size_t i = 0; i < n; i++) {
		if (!files[i].output || !files[i].path[0])
			continue;
		for (size_t j = 0; j < n; j++) {
			if (j == i || !files[j].path[0] || (files[j].output && j < i))
				continue;
			if (same_file(files[i].path, files[j].path)) {
				snprintf(err, errlen,
				         "%s and %s are the same file \"%s\": each output needs a "
				         "file of "
				         "its own",
				         files[i].what, files[j].what, quote(files[i].path).s);
				return MPCAL_EXIT_USAGE;
			}
		}
	}
	return 0;
}

int adisd_options_validate(const struct adisd_options *o, char *err, size_t errlen)
{
	if (!o->sensor[0] && !o->replay_spi[0]) {
		snprintf(err, errlen,
		         "no sensor: give --sensor spidev:/dev/spidevB.C or "
		         "--sensor emu:SCENARIO (or [sensor] source)");
		return MPCAL_EXIT_USAGE;
	}
	if (o->sensor[0] && strncmp(o->sensor, "spidev:", 7) && strncmp(o->sensor, "emu:", 4)) {
		snprintf(err, errlen,
		         "sensor \"%s\": spidev:/dev/spidevB.C or emu:SCENARIO expected",
		         quote(o->sensor).s);
		return MPCAL_EXIT_USAGE;
	}
	if (o->replay_spi[0] && o->record_spi[0]) {
		snprintf(err, errlen, "--replay-spi and --record-spi exclude each other");
		return MPCAL_EXIT_USAGE;
	}
	const int distinct = check_distinct_files(o, err, errlen);
	if (distinct)
		return distinct;
	if (o->drdy[0] && strcmp(o->drdy, "timer")) {
		const char *colon = strrchr(o->drdy, ':');
		uint32_t line;
		if (!colon || colon == o->drdy || parse_u32(colon + 1, 0, 65535, &line)) {
			snprintf(err, errlen,
			         "data-ready \"%s\": CHIP:LINE expected (gpiochip0:17)",
			         quote(o->drdy).s);
			return MPCAL_EXIT_USAGE;
		}
	}
	if (o->backoff_min_ns > o->backoff_max_ns) {
		snprintf(err, errlen, "backoff_min_ms is larger than backoff_max_ms");
		return MPCAL_EXIT_CONFIG;
	}
	if (!o->rate_native && o->adis.smpl_prd != ADIS_SMPL_PRD_200HZ) {
		/* The grid can be made from any rate above 200 Hz, but below it the
		 * interpolation would invent samples. */
		int64_t p = adis_sample_period_ns(o->adis.smpl_prd);
		if (p > ADISD_GRID_NS) {
			snprintf(err, errlen,
			         "rate 200 needs a sensor rate above 200 Hz; SMPL_PRD 0x%02x "
			         "gives %.1f Hz (use --rate native)",
			         o->adis.smpl_prd, 1e9 / (double)p);
			return MPCAL_EXIT_CONFIG;
		}
	}
	char e2[160];
	if (adis_config_validate(&o->adis, e2, sizeof(e2)) < 0) {
		snprintf(err, errlen, "%s", e2);
		return MPCAL_EXIT_CONFIG;
	}
	return 0;
}

void adisd_usage(void *fpv)
{
	FILE *fp = fpv;
	fprintf(
	    fp,
	    "Usage: adisd [OPTION]...\n"
	    "Drive an ADIS16350 IMU over spidev, paced by data-ready, calibrate and filter the\n"
	    "samples in fixed point, stream them over SocketCAN and record them.\n"
	    "\n"
	    "  -c, --config FILE       read settings from an INI file (see adisd(8) / README)\n"
	    "      --check-config      parse the settings, print them and exit\n"
	    "      --sensor SRC        spidev:/dev/spidevB.C, or emu:SCENARIO to run on the\n"
	    "                          ADIS16350 emulator in virtual time (faster than real time)\n"
	    "      --seed N            emulator noise seed (default 1)\n"
	    "      --drdy CHIP:LINE    data-ready GPIO line (e.g. gpiochip0:17); without it a\n"
	    "                          timer paces the reads and the ND bit qualifies them\n"
	    "      --can IFACE         stream on this SocketCAN interface (e.g. can0)\n"
	    "      --can-log FILE      write the CAN stream as a candump -l log\n"
	    "      --log FILE          write a native recording (MPCALREC)\n"
	    "      --calib FILE        apply this mpcal calibration (JSON); SIGHUP reloads it\n"
	    "      --duration S        stop after S seconds of samples (duration x rate samples)\n"
	    "      --rate 200|native   200.000 Hz grid (default) or the sensor's own 204.8 Hz\n"
	    "      --record-spi FILE   record every SPI transfer to a trace\n"
	    "      --replay-spi FILE   run against a recorded trace instead of a sensor\n"
	    "  -v, --verbose           log debug messages\n"
	    "  -h, --help              show this help and exit\n"
	    "  -V, --version           show the version and exit\n"
	    "\n"
	    "Signals: SIGTERM/SIGINT stop and flush; SIGHUP reloads the calibration;\n"
	    "SIGUSR1 prints counters and timing statistics.\n"
	    "Exit status: 0 ok, 64 usage, 65 bad calibration, 66 missing input, 69 sensor\n"
	    "unavailable, 74 I/O error, 78 configuration error.\n");
}

enum {
	OPT_CHECK = 256,
	OPT_SENSOR,
	OPT_SEED,
	OPT_DRDY,
	OPT_CAN,
	OPT_CANLOG,
	OPT_LOG,
	OPT_CALIB,
	OPT_DURATION,
	OPT_RECORD,
	OPT_REPLAY,
	OPT_RATE,
};

static const struct option long_opts[] = {
    {"config", required_argument, NULL, 'c'},
    {"check-config", no_argument, NULL, OPT_CHECK},
    {"sensor", required_argument, NULL, OPT_SENSOR},
    {"seed", required_argument, NULL, OPT_SEED},
    {"drdy", required_argument, NULL, OPT_DRDY},
    {"can", required_argument, NULL, OPT_CAN},
    {"can-log", required_argument, NULL, OPT_CANLOG},
    {"log", required_argument, NULL, OPT_LOG},
    {"calib", required_argument, NULL, OPT_CALIB},
    {"duration", required_argument, NULL, OPT_DURATION},
    {"record-spi", required_argument, NULL, OPT_RECORD},
    {"replay-spi", required_argument, NULL, OPT_REPLAY},
    {"rate", required_argument, NULL, OPT_RATE},
    {"verbose", no_argument, NULL, 'v'},
    {"help", no_argument, NULL, 'h'},
    {"version", no_argument, NULL, 'V'},
    {NULL, 0, NULL, 0},
};

static int bad_arg(const char *opt, const char *v, const char *why)
{
	fprintf(stderr, "adisd: %s \"%s\": %s%s\nTry 'adisd --help'.\n", opt, quote(v).s, why,
	        number_form_hint(v));
	return MPCAL_EXIT_USAGE;
}

int adisd_options_parse(struct adisd_options *o, int argc, char **argv)
{
	int c;
	/* Pass 1: --config, --help, --version (the file comes before the rest). */
	opterr = 0;
	optind = 0; /* glibc: 0 re-initialises getopt completely */
	while ((c = getopt_long(argc, argv, "c:vhV", long_opts, NULL)) != -1) {
		if (c == 'h') {
			adisd_usage(stdout);
			return 0;
		}
		if (c == 'V') {
			printf("adisd %s (libgpiod API v%d)\n", ADISD_VERSION, MPCAL_GPIOD_API);
			return 0;
		}
		if (c == 'c' && copy_str(o->config_path, sizeof(o->config_path), optarg))
			return bad_arg("--config", optarg, "path too long");
	}
	if (o->config_path[0]) {
		char err[700];
		int rc = adisd_options_load_ini(o, o->config_path, err, sizeof(err));
		if (rc) {
			fprintf(stderr, "<3>adisd: %s\n", err);
			return rc;
		}
	}
	/* Pass 2: everything else overrides the file. */
	opterr = 1;
	optind = 0; /* glibc: 0 re-initialises getopt completely */
	const char *why;
	while ((c = getopt_long(argc, argv, "c:vhV", long_opts, NULL)) != -1) {
		switch (c) {
		case 'c':
			break;
		case OPT_CHECK:
			o->check_config = true;
			break;
		case OPT_SENSOR:
			if (set_key(o, "sensor", "source", optarg, &why))
				return bad_arg("--sensor", optarg, why);
			break;
		case OPT_SEED:
			if (set_key(o, "sensor", "seed", optarg, &why))
				return bad_arg("--seed", optarg, why);
			break;
		case OPT_DRDY:
			if (set_key(o, "sensor", "drdy", optarg, &why))
				return bad_arg("--drdy", optarg, why);
			break;
		case OPT_CAN:
			if (set_key(o, "output", "can", optarg, &why))
				return bad_arg("--can", optarg, why);
			break;
		case OPT_CANLOG:
			if (set_key(o, "output", "can_log", optarg, &why))
				return bad_arg("--can-log", optarg, why);
			break;
		case OPT_LOG:
			if (set_key(o, "output", "log", optarg, &why))
				return bad_arg("--log", optarg, why);
			break;
		case OPT_CALIB:
			if (set_key(o, "calibration", "file", optarg, &why))
				return bad_arg("--calib", optarg, why);
			break;
		case OPT_DURATION:
			if (set_key(o, "run", "duration", optarg, &why))
				return bad_arg("--duration", optarg, why);
			break;
		case OPT_RECORD:
			if (copy_str(o->record_spi, sizeof(o->record_spi), optarg))
				return bad_arg("--record-spi", optarg, "path too long");
			break;
		case OPT_REPLAY:
			if (copy_str(o->replay_spi, sizeof(o->replay_spi), optarg))
				return bad_arg("--replay-spi", optarg, "path too long");
			break;
		case OPT_RATE:
			if (set_key(o, "output", "rate", optarg, &why))
				return bad_arg("--rate", optarg, why);
			break;
		case 'v':
			o->log_level = 7;
			break;
		case 'h':
		case 'V':
			break;
		default:
			fprintf(stderr, "Try 'adisd --help'.\n");
			return MPCAL_EXIT_USAGE;
		}
	}
	if (optind < argc) {
		fprintf(stderr, "adisd: unexpected argument \"%s\"\nTry 'adisd --help'.\n",
		        quote(argv[optind]).s);
		return MPCAL_EXIT_USAGE;
	}
	char err[700];
	int rc = adisd_options_validate(o, err, sizeof(err));
	if (rc) {
		fprintf(stderr, "<3>adisd: %s\n", err);
		return rc;
	}
	return -1;
}

void adisd_options_print(const struct adisd_options *o, void *fpv)
{
	FILE *fp = fpv;
	static const char *const rng[8] = {"?", "75", "150", "?", "300", "?", "?", "?"};
	fprintf(fp, "[sensor]\nsource = %s\ndrdy = %s\nreset = %s\ndrdy_dio = %d\n",
	        o->sensor[0] ? o->sensor : "(replay)", o->drdy[0] ? o->drdy : "none",
	        o->reset_gpio[0] ? o->reset_gpio : "none", o->adis.drdy_dio2 ? 2 : 1);
	fprintf(fp, "smpl_prd = 0x%02x\ngyro_range = %s\nfilter_taps = %u\nselftest = %s\n",
	        o->adis.smpl_prd, rng[o->adis.range & 7u], 1u << o->adis.filter_m,
	        o->adis.selftest ? "yes" : "no");
	fprintf(fp, "sclk_hz = %u\nreset_wait_ms = %lld\nfault_threshold = %u\n",
	        (unsigned)o->adis.sclk_fast_hz, (long long)(o->adis.reset_wait_ns / 1000000),
	        (unsigned)o->fault_threshold);
	fprintf(fp, "drdy_timeout_periods = %u\nbackoff_min_ms = %lld\nbackoff_max_ms = %lld\n",
	        (unsigned)o->drdy_timeout_periods, (long long)(o->backoff_min_ns / 1000000),
	        (long long)(o->backoff_max_ns / 1000000));
	fprintf(fp, "max_start_attempts = %u\nseed = %" PRIu64 "\n",
	        (unsigned)o->max_start_attempts, o->emu_seed);
	fprintf(fp, "\n[output]\nrate = %s\nresampler = %s\ncan = %s\ncan_fd = %s\n",
	        o->rate_native ? "native" : "200",
	        o->resampler == ADISD_RS_LINEAR ? "linear" : "cubic",
	        o->can_iface[0] ? o->can_iface : "none", o->can_fd ? "yes" : "no");
	fprintf(fp, "can_brs = %s\ncan_kf_frames = %s\ncan_node = %u\ntemp_every = %u\n",
	        o->can_brs ? "yes" : "no", o->can_send_kf ? "yes" : "no", (unsigned)o->can_node,
	        (unsigned)o->can_temp_every);
	fprintf(fp, "timeref_every = %u\nhealth_every = %u\ncan_log = %s\nlog = %s\n",
	        (unsigned)o->can_timeref_every, (unsigned)o->can_health_every, o->can_log,
	        o->log_path);
	fprintf(fp, "\n[calibration]\nfile = %s\n", o->calib_path);
	fprintf(fp, "\n[filter]\nenabled = %s\naccel_noise_g_rthz = %g\nmodel_noise = %g\n",
	        o->kf_enabled ? "yes" : "no", o->kf_accel_noise_g_rthz, o->kf_model_noise);
	fprintf(fp, "\n[realtime]\nmlockall = %s\nsched_fifo_priority = %d\ncpu = %d\n",
	        o->mlockall ? "yes" : "no", o->sched_fifo_priority, o->cpu);
	fprintf(fp, "\n[run]\nduration = %.3f\nlog_level = %d\n", (double)o->duration_ns * 1e-9,
	        o->log_level);
}
