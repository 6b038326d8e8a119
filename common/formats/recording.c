/* adisd's native recording format. Layout: README.md, section "Recording". */
#include "mpcal/recording.h"

#include <errno.h>
#include <stdarg.h>
#include <string.h>

#include "le.h"
#include "mpcal/crc32.h"

/* Header field offsets */
enum {
	H_MAGIC = 0,
	H_VERSION = 8,
	H_HEADER_SIZE = 10,
	H_RECORD_SIZE = 12,
	H_FLAGS = 14,
	H_START_T = 16,
	H_START_RT = 24,
	H_SMPL_PRD = 32,
	H_SENS_AVG = 34,
	H_MSC_CTRL = 36,
	H_GYRO_RANGE = 38,
	H_RATE_NOMINAL = 40,
	H_RATE_TRUE = 44,
	H_RATE_OUT = 48,
	H_FW = 56,
	H_CALIB = 88,
	H_SOURCE = 152,
	H_CRC = 252
};
/* Record field offsets */
enum {
	R_TYPE = 0,
	R_SEQ = 4,
	R_T = 8,
	R_FLAGS = 16,
	R_PRESENT = 20,
	R_STATUS = 24,
	R_KF_SAT = 26,
	R_RAW = 28,
	R_RESERVED0 = 50,
	R_ACCEL = 52,
	R_GYRO = 64,
	R_KF_ACC = 76,
	R_KF_VEL = 88,
	R_KF_POS = 100,
	R_CRC = 124,
	E_CODE = 2,
	E_VALUE = 16,
	E_VALUE2 = 20,
	E_TEXT = 24
};

_Static_assert(H_SOURCE + 32 <= H_CRC, "header fields overlap the CRC");
_Static_assert(R_KF_POS + 12 <= R_CRC, "record fields overlap the CRC");
_Static_assert(E_TEXT + 100 == R_CRC, "event text must end at the CRC");

const char *mpcal_rec_strerror(int err)
{
	switch (err) {
	case 0:
		return "no error";
	case MPCAL_REC_E_ARG:
		return "invalid argument";
	case MPCAL_REC_E_FULL:
		return "recording buffer full, record dropped";
	case MPCAL_REC_E_IO:
		return "I/O error";
	case MPCAL_REC_E_BAD_MAGIC:
		return "not an mpcal recording (bad magic)";
	case MPCAL_REC_E_VERSION:
		return "unsupported recording format version";
	case MPCAL_REC_E_TRUNCATED:
		return "recording truncated";
	case MPCAL_REC_E_CRC:
		return "checksum mismatch (corrupt data)";
	case MPCAL_REC_E_BAD_RECORD:
		return "invalid record";
	case MPCAL_REC_E_HEADER:
		return "inconsistent recording header";
	case MPCAL_REC_E_ORDER:
		return "header must be written exactly once, before any record";
	default:
		return "unknown recording error";
	}
}

static void put_str(uint8_t *p, const char *s, size_t field)
{
	/* Always NUL-terminated on disk; longer strings are cut. */
	size_t n = 0;
	while (n < field - 1 && s[n])
		n++;
	memset(p, 0, field);
	memcpy(p, s, n);
}

static bool get_str(char *dst, const uint8_t *p, size_t field)
{
	const void *nul = memchr(p, 0, field);
	if (!nul)
		return false;
	memcpy(dst, p, field);
	return true;
}

static void put_i32x3(uint8_t *p, const int32_t v[3])
{
	for (unsigned i = 0; i < 3; i++)
		mpcal_put_le32(p + 4 * i, (uint32_t)v[i]);
}

static void get_i32x3(const uint8_t *p, int32_t v[3])
{
	for (unsigned i = 0; i < 3; i++)
		v[i] = (int32_t)mpcal_get_le32(p + 4 * i);
}

void mpcal_rec_encode_header(const struct mpcal_rec_header *h, uint8_t out[MPCAL_REC_HEADER_SIZE])
{
	memset(out, 0, MPCAL_REC_HEADER_SIZE);
	memcpy(&out[H_MAGIC], MPCAL_REC_MAGIC, 8);
	mpcal_put_le16(&out[H_VERSION], MPCAL_REC_VERSION);
	mpcal_put_le16(&out[H_HEADER_SIZE], MPCAL_REC_HEADER_SIZE);
	mpcal_put_le16(&out[H_RECORD_SIZE], MPCAL_REC_RECORD_SIZE);
	mpcal_put_le16(&out[H_FLAGS], h->flags);
	mpcal_put_le64(&out[H_START_T], h->start_t_ns);
	mpcal_put_le64(&out[H_START_RT], h->start_realtime_ns);
	mpcal_put_le16(&out[H_SMPL_PRD], h->smpl_prd);
	mpcal_put_le16(&out[H_SENS_AVG], h->sens_avg);
	mpcal_put_le16(&out[H_MSC_CTRL], h->msc_ctrl);
	mpcal_put_le16(&out[H_GYRO_RANGE], h->gyro_range_dps);
	mpcal_put_le32(&out[H_RATE_NOMINAL], h->sensor_rate_nominal_uhz);
	mpcal_put_le32(&out[H_RATE_TRUE], h->sensor_rate_true_uhz);
	mpcal_put_le32(&out[H_RATE_OUT], h->output_rate_uhz);
	put_str(&out[H_FW], h->firmware_version, sizeof(h->firmware_version));
	put_str(&out[H_CALIB], h->calibration_id, sizeof(h->calibration_id));
	put_str(&out[H_SOURCE], h->source, sizeof(h->source));
	mpcal_put_le32(&out[H_CRC], mpcal_crc32(out, H_CRC));
}

int mpcal_rec_decode_header(const uint8_t *in, size_t len, struct mpcal_rec_header *h,
                            uint16_t *header_size, uint16_t *record_size)
{
	if (!in || !h)
		return MPCAL_REC_E_ARG;
	if (len < 8)
		return MPCAL_REC_E_TRUNCATED;
	if (memcmp(&in[H_MAGIC], MPCAL_REC_MAGIC, 8) != 0)
		return MPCAL_REC_E_BAD_MAGIC;
	if (len < H_VERSION + 2)
		return MPCAL_REC_E_TRUNCATED;
	memset(h, 0, sizeof(*h));
	h->version = mpcal_get_le16(&in[H_VERSION]);
	if (h->version != MPCAL_REC_VERSION)
		return MPCAL_REC_E_VERSION;
	if (len < MPCAL_REC_HEADER_SIZE)
		return MPCAL_REC_E_TRUNCATED;
	if (mpcal_get_le32(&in[H_CRC]) != mpcal_crc32(in, H_CRC))
		return MPCAL_REC_E_CRC;
	uint16_t hs = mpcal_get_le16(&in[H_HEADER_SIZE]);
	uint16_t rs = mpcal_get_le16(&in[H_RECORD_SIZE]);
	if (hs < MPCAL_REC_HEADER_SIZE || rs < MPCAL_REC_RECORD_SIZE)
		return MPCAL_REC_E_HEADER;
	h->flags = mpcal_get_le16(&in[H_FLAGS]);
	h->start_t_ns = mpcal_get_le64(&in[H_START_T]);
	h->start_realtime_ns = mpcal_get_le64(&in[H_START_RT]);
	h->smpl_prd = mpcal_get_le16(&in[H_SMPL_PRD]);
	h->sens_avg = mpcal_get_le16(&in[H_SENS_AVG]);
	h->msc_ctrl = mpcal_get_le16(&in[H_MSC_CTRL]);
	h->gyro_range_dps = mpcal_get_le16(&in[H_GYRO_RANGE]);
	h->sensor_rate_nominal_uhz = mpcal_get_le32(&in[H_RATE_NOMINAL]);
	h->sensor_rate_true_uhz = mpcal_get_le32(&in[H_RATE_TRUE]);
	h->output_rate_uhz = mpcal_get_le32(&in[H_RATE_OUT]);
	if (!get_str(h->firmware_version, &in[H_FW], sizeof(h->firmware_version)) ||
	    !get_str(h->calibration_id, &in[H_CALIB], sizeof(h->calibration_id)) ||
	    !get_str(h->source, &in[H_SOURCE], sizeof(h->source)))
		return MPCAL_REC_E_HEADER;
	if (h->gyro_range_dps != 75 && h->gyro_range_dps != 150 && h->gyro_range_dps != 300)
		return MPCAL_REC_E_HEADER;
	if (h->output_rate_uhz == 0)
		return MPCAL_REC_E_HEADER;
	if (header_size)
		*header_size = hs;
	if (record_size)
		*record_size = rs;
	return 0;
}

void mpcal_rec_encode_sample(const struct mpcal_sample *s, uint8_t out[MPCAL_REC_RECORD_SIZE])
{
	memset(out, 0, MPCAL_REC_RECORD_SIZE);
	out[R_TYPE] = MPCAL_REC_SAMPLE;
	mpcal_put_le32(&out[R_SEQ], s->seq);
	mpcal_put_le64(&out[R_T], s->t_ns);
	mpcal_put_le32(&out[R_FLAGS], s->flags);
	mpcal_put_le32(&out[R_PRESENT], s->present);
	mpcal_put_le16(&out[R_STATUS], s->status);
	mpcal_put_le16(&out[R_KF_SAT], s->kf_sat);
	for (unsigned i = 0; i < MPCAL_RAW_COUNT; i++)
		mpcal_put_le16(&out[R_RAW + 2 * i], s->raw[i]);
	mpcal_put_le16(&out[R_RESERVED0], s->reserved0);
	put_i32x3(&out[R_ACCEL], s->accel);
	put_i32x3(&out[R_GYRO], s->gyro);
	put_i32x3(&out[R_KF_ACC], s->kf_acc);
	put_i32x3(&out[R_KF_VEL], s->kf_vel);
	put_i32x3(&out[R_KF_POS], s->kf_pos);
	mpcal_put_le32(&out[R_CRC], mpcal_crc32(out, R_CRC));
}

void mpcal_rec_encode_event(const struct mpcal_rec_event *e, uint8_t out[MPCAL_REC_RECORD_SIZE])
{
	memset(out, 0, MPCAL_REC_RECORD_SIZE);
	out[R_TYPE] = MPCAL_REC_EVENT;
	mpcal_put_le16(&out[E_CODE], e->code);
	mpcal_put_le32(&out[R_SEQ], e->seq);
	mpcal_put_le64(&out[R_T], e->t_ns);
	mpcal_put_le32(&out[E_VALUE], e->value);
	mpcal_put_le32(&out[E_VALUE2], e->value2);
	put_str(&out[E_TEXT], e->text, sizeof(e->text));
	mpcal_put_le32(&out[R_CRC], mpcal_crc32(out, R_CRC));
}

int mpcal_rec_decode_record(const uint8_t in[MPCAL_REC_RECORD_SIZE], struct mpcal_rec_item *item)
{
	if (!in || !item)
		return MPCAL_REC_E_ARG;
	if (mpcal_get_le32(&in[R_CRC]) != mpcal_crc32(in, R_CRC))
		return MPCAL_REC_E_CRC;
	memset(item, 0, sizeof(*item));
	item->type = in[R_TYPE];
	if (item->type == MPCAL_REC_SAMPLE) {
		struct mpcal_sample *s = &item->u.sample;
		s->seq = mpcal_get_le32(&in[R_SEQ]);
		s->t_ns = mpcal_get_le64(&in[R_T]);
		s->flags = mpcal_get_le32(&in[R_FLAGS]);
		s->present = mpcal_get_le32(&in[R_PRESENT]);
		s->status = mpcal_get_le16(&in[R_STATUS]);
		s->kf_sat = mpcal_get_le16(&in[R_KF_SAT]);
		for (unsigned i = 0; i < MPCAL_RAW_COUNT; i++)
			s->raw[i] = mpcal_get_le16(&in[R_RAW + 2 * i]);
		s->reserved0 = mpcal_get_le16(&in[R_RESERVED0]);
		get_i32x3(&in[R_ACCEL], s->accel);
		get_i32x3(&in[R_GYRO], s->gyro);
		get_i32x3(&in[R_KF_ACC], s->kf_acc);
		get_i32x3(&in[R_KF_VEL], s->kf_vel);
		get_i32x3(&in[R_KF_POS], s->kf_pos);
		return 0;
	}
	if (item->type == MPCAL_REC_EVENT) {
		struct mpcal_rec_event *e = &item->u.event;
		e->code = mpcal_get_le16(&in[E_CODE]);
		e->seq = mpcal_get_le32(&in[R_SEQ]);
		e->t_ns = mpcal_get_le64(&in[R_T]);
		e->value = mpcal_get_le32(&in[E_VALUE]);
		e->value2 = mpcal_get_le32(&in[E_VALUE2]);
		if (!get_str(e->text, &in[E_TEXT], sizeof(e->text)))
			return MPCAL_REC_E_BAD_RECORD;
		return 0;
	}
	return MPCAL_REC_E_BAD_RECORD;
}

/* ---- writer */

int mpcal_rec_sink_stdio(void *ctx, const void *data, size_t len)
{
	FILE *fp = ctx;
	if (!fp)
		return -EINVAL;
	if (fwrite(data, 1, len, fp) != len)
		return errno ? -errno : -EIO;
	return 0;
}

int mpcal_rec_writer_init(struct mpcal_rec_writer *w, void *buf, size_t cap, mpcal_rec_sink_fn sink,
                          void *sink_ctx)
{
	if (!w)
		return MPCAL_REC_E_ARG;
	memset(w, 0, sizeof(*w));
	if (!buf || cap < MPCAL_REC_HEADER_SIZE)
		return MPCAL_REC_E_ARG;
	w->buf = buf;
	w->cap = cap;
	w->sink = sink;
	w->sink_ctx = sink_ctx;
	return 0;
}

int mpcal_rec_writer_header(struct mpcal_rec_writer *w, const struct mpcal_rec_header *h)
{
	if (!w || !h || !w->buf)
		return MPCAL_REC_E_ARG;
	if (w->header_done)
		return MPCAL_REC_E_ORDER;
	if (h->gyro_range_dps != 75 && h->gyro_range_dps != 150 && h->gyro_range_dps != 300)
		return MPCAL_REC_E_HEADER;
	if (h->output_rate_uhz == 0)
		return MPCAL_REC_E_HEADER;
	if (w->cap - w->used < MPCAL_REC_HEADER_SIZE)
		return MPCAL_REC_E_FULL;
	mpcal_rec_encode_header(h, &w->buf[w->used]);
	w->used += MPCAL_REC_HEADER_SIZE;
	w->header_done = true;
	return 0;
}

static uint8_t *reserve(struct mpcal_rec_writer *w, int *rc)
{
	if (!w->header_done) {
		*rc = MPCAL_REC_E_ORDER;
		return NULL;
	}
	if (w->cap - w->used < MPCAL_REC_RECORD_SIZE) {
		w->dropped++;
		*rc = MPCAL_REC_E_FULL;
		return NULL;
	}
	uint8_t *p = &w->buf[w->used];
	w->used += MPCAL_REC_RECORD_SIZE;
	w->records++;
	*rc = 0;
	return p;
}

int mpcal_rec_writer_sample(struct mpcal_rec_writer *w, const struct mpcal_sample *s)
{
	if (!w || !s || !w->buf)
		return MPCAL_REC_E_ARG;
	int rc;
	uint8_t *p = reserve(w, &rc);
	if (p)
		mpcal_rec_encode_sample(s, p);
	return rc;
}

int mpcal_rec_writer_event(struct mpcal_rec_writer *w, const struct mpcal_rec_event *e)
{
	if (!w || !e || !w->buf)
		return MPCAL_REC_E_ARG;
	int rc;
	uint8_t *p = reserve(w, &rc);
	if (p)
		mpcal_rec_encode_event(e, p);
	return rc;
}

int mpcal_rec_writer_flush(struct mpcal_rec_writer *w)
{
	if (!w || !w->buf)
		return MPCAL_REC_E_ARG;
	if (w->used == 0)
		return 0;
	if (!w->sink)
		return MPCAL_REC_E_ARG;
	int rc = w->sink(w->sink_ctx, w->buf, w->used);
	if (rc != 0) {
		w->sink_error = rc;
		return MPCAL_REC_E_IO;
	}
	w->bytes_out += w->used;
	w->used = 0;
	return 0;
}

/* ---- reader */

long mpcal_rec_source_stdio(void *ctx, void *buf, size_t len)
{
	FILE *fp = ctx;
	size_t n = fread(buf, 1, len, fp);
	if (n < len && ferror(fp))
		return -1;
	return (long)n;
}

static int rfail(struct mpcal_rec_reader *r, int err, const char *fmt, ...)
{
	va_list ap;
	int n = snprintf(r->message, sizeof(r->message), "%s: ", mpcal_rec_strerror(err));
	if (n < 0)
		n = 0;
	if ((size_t)n < sizeof(r->message)) {
		va_start(ap, fmt);
		vsnprintf(r->message + n, sizeof(r->message) - (size_t)n, fmt, ap);
		va_end(ap);
	}
	r->error = err;
	return err;
}

/* Reads exactly len bytes unless the file ends; returns the count or -1. */
static long read_full(struct mpcal_rec_reader *r, uint8_t *buf, size_t len)
{
	size_t got = 0;
	while (got < len) {
		long n = r->source(r->source_ctx, buf + got, len - got);
		if (n < 0)
			return -1;
		if (n == 0)
			break;
		got += (size_t)n;
	}
	r->offset += got;
	return (long)got;
}

int mpcal_rec_reader_open(struct mpcal_rec_reader *r, mpcal_rec_source_fn source, void *ctx)
{
	if (!r)
		return MPCAL_REC_E_ARG;
	memset(r, 0, sizeof(*r));
	if (!source)
		return rfail(r, MPCAL_REC_E_ARG, "no source");
	r->source = source;
	r->source_ctx = ctx;
	uint8_t hb[MPCAL_REC_HEADER_SIZE];
	long got = read_full(r, hb, sizeof(hb));
	if (got < 0)
		return rfail(r, MPCAL_REC_E_IO, "reading the header");
	int rc =
	    mpcal_rec_decode_header(hb, (size_t)got, &r->header, &r->header_size, &r->record_size);
	switch (rc) {
	case 0:
		break;
	case MPCAL_REC_E_TRUNCATED:
		return rfail(r, rc,
		             got == 0 ? "empty file" : "file ends after %ld of the %u header bytes",
		             got, MPCAL_REC_HEADER_SIZE);
	case MPCAL_REC_E_BAD_MAGIC:
		return rfail(r, rc, "the file does not start with \"%s\"", MPCAL_REC_MAGIC);
	case MPCAL_REC_E_VERSION:
		return rfail(r, rc, "format version %u, this reader knows version %u",
		             (unsigned)mpcal_get_le16(&hb[H_VERSION]), MPCAL_REC_VERSION);
	case MPCAL_REC_E_CRC:
		return rfail(r, rc, "header checksum");
	default:
		return rfail(r, rc,
		             "header fields out of range (sizes, gyro range, strings, rate)");
	}
	/* Header extension bytes of a later minor revision: skip them. */
	for (size_t left = r->header_size - MPCAL_REC_HEADER_SIZE; left > 0;) {
		uint8_t skip[64];
		size_t n = left < sizeof(skip) ? left : sizeof(skip);
		long k = read_full(r, skip, n);
		if (k < 0)
			return rfail(r, MPCAL_REC_E_IO, "reading the header extension");
		if ((size_t)k < n)
			return rfail(r, MPCAL_REC_E_TRUNCATED,
			             "file ends inside the header extension");
		left -= n;
	}
	return 0;
}

int mpcal_rec_reader_open_file(struct mpcal_rec_reader *r, FILE *fp)
{
	if (!fp) {
		if (r)
			memset(r, 0, sizeof(*r));
		return r ? rfail(r, MPCAL_REC_E_ARG, "no file") : MPCAL_REC_E_ARG;
	}
	return mpcal_rec_reader_open(r, mpcal_rec_source_stdio, fp);
}

static int skip_extension(struct mpcal_rec_reader *r, uint64_t at)
{
	for (size_t left = r->record_size - MPCAL_REC_RECORD_SIZE; left > 0;) {
		uint8_t skip[64];
		size_t n = left < sizeof(skip) ? left : sizeof(skip);
		long k = read_full(r, skip, n);
		if (k < 0 || (size_t)k < n)
			return rfail(r, k < 0 ? MPCAL_REC_E_IO : MPCAL_REC_E_TRUNCATED,
			             "record %llu extension (offset %llu)",
			             (unsigned long long)r->records, (unsigned long long)at);
		left -= n;
	}
	return 0;
}

/* The window holds the 128 bytes after a damaged start: slide it one byte at a
 * time until it decodes. 1: a record is held; 0: end of file; < 0: I/O error. The
 * damaged stretch grows by every byte that leaves the window. */
static int resync(struct mpcal_rec_reader *r, struct mpcal_rec_item *item)
{
	for (uint64_t scanned = 0; scanned < MPCAL_REC_RESYNC_MAX; scanned++) {
		memmove(r->window, r->window + 1, MPCAL_REC_RECORD_SIZE - 1);
		r->damaged_bytes++;
		long got = read_full(r, &r->window[MPCAL_REC_RECORD_SIZE - 1], 1);
		if (got < 0)
			return rfail(r, MPCAL_REC_E_IO, "reading at offset %llu",
			             (unsigned long long)r->offset);
		if (got == 0) { /* the rest of the window is a cut record */
			r->damaged_bytes += MPCAL_REC_RECORD_SIZE - 1;
			r->resyncing = false;
			return 0;
		}
		if (mpcal_rec_decode_record(r->window, item) == 0) {
			r->resyncing = false;
			r->held = true;
			return 1;
		}
	}
	return 2; /* still inside the damage */
}

static int report_damage(struct mpcal_rec_reader *r)
{
	r->damaged_total += r->damaged_bytes;
	return MPCAL_REC_DAMAGED;
}

int mpcal_rec_read(struct mpcal_rec_reader *r, struct mpcal_rec_item *item)
{
	if (!r || !item)
		return MPCAL_REC_E_ARG;
	if (r->error)
		return r->error;
	if (!r->source)
		return rfail(r, MPCAL_REC_E_ARG, "reader not open");
	if (r->held) {
		r->held = false;
		int rc = skip_extension(r, r->offset - MPCAL_REC_RECORD_SIZE);
		if (rc < 0)
			return rc;
		mpcal_rec_decode_record(r->window, item);
		r->records++;
		return 1;
	}
	if (r->resyncing) {
		r->damaged_offset += r->damaged_bytes;
		r->damaged_bytes = 0;
		int rc = resync(r, item);
		return rc < 0 ? rc : report_damage(r);
	}
	uint8_t *rb = r->window;
	uint64_t at = r->offset;
	long got = read_full(r, rb, MPCAL_REC_RECORD_SIZE);
	if (got < 0)
		return rfail(r, MPCAL_REC_E_IO, "reading record %llu at offset %llu",
		             (unsigned long long)r->records, (unsigned long long)at);
	if (got == 0)
		return 0;
	if ((size_t)got < MPCAL_REC_RECORD_SIZE) {
		if (r->skip_damaged) {
			r->damaged_offset = at;
			r->damaged_bytes = (uint64_t)got;
			return report_damage(r);
		}
		return rfail(r, MPCAL_REC_E_TRUNCATED,
		             "file ends %ld bytes into record %llu (offset %llu)", got,
		             (unsigned long long)r->records, (unsigned long long)at);
	}
	/* the extension is skipped only behind a good record: a damaged stretch is
	 * scanned as one contiguous run of bytes */
	int rc = mpcal_rec_decode_record(rb, item);
	if (rc != 0 && r->skip_damaged) {
		r->damaged_offset = at;
		r->damaged_bytes = 0;
		r->resyncing = true;
		int found = resync(r, item);
		return found < 0 ? found : report_damage(r);
	}
	if (rc == MPCAL_REC_E_CRC)
		return rfail(r, rc, "record %llu at offset %llu", (unsigned long long)r->records,
		             (unsigned long long)at);
	if (rc != 0)
		return rfail(r, rc, "record %llu at offset %llu: type %u",
		             (unsigned long long)r->records, (unsigned long long)at,
		             (unsigned)rb[R_TYPE]);
	rc = skip_extension(r, at);
	if (rc < 0)
		return rc;
	r->records++;
	return 1;
}
