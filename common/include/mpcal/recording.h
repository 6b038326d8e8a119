/* adisd's native recording format ("MPCALREC"): writer and reader.
 *
 * A 256-byte header (sensor configuration, rates, firmware version,
 * calibration id, start time), then fixed-size 128-byte records: sample
 * records keep every raw output word as read plus the processed values and
 * flags, event records mark faults and recoveries. Little-endian, CRC-32 on the
 * header and on every record. Byte-by-byte layout: common/formats/README.md.
 *
 * The writer never allocates and never does I/O while appending: records go
 * into a caller-provided buffer, and mpcal_rec_writer_flush() hands the bytes
 * to a sink when the caller chooses (outside the hard part of the sample loop).
 */
#ifndef MPCAL_RECORDING_H
#define MPCAL_RECORDING_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "mpcal/sample.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MPCAL_REC_MAGIC       "MPCALREC" /* 8 bytes, no NUL on disk */
#define MPCAL_REC_VERSION     1u
#define MPCAL_REC_HEADER_SIZE 256u
#define MPCAL_REC_RECORD_SIZE 128u

/* mpcal_rec_header.flags */
#define MPCAL_REC_HF_RESAMPLED  0x0001u /* output is the 200.000 Hz grid, else native */
#define MPCAL_REC_HF_KF_ON      0x0002u /* the Kalman filter ran */
#define MPCAL_REC_HF_CALIBRATED 0x0004u /* a calibration was applied (calibration_id) */

struct mpcal_rec_header {
	uint16_t version;    /* reader: as found; writer: ignored, always MPCAL_REC_VERSION */
	uint16_t flags;      /* MPCAL_REC_HF_* */
	uint64_t start_t_ns; /* board CLOCK_MONOTONIC at the start */
	uint64_t start_realtime_ns; /* CLOCK_REALTIME at the start, 0 if unknown */
	uint16_t smpl_prd;          /* register values as configured and read back */
	uint16_t sens_avg;
	uint16_t msc_ctrl;
	uint16_t gyro_range_dps;          /* 75, 150 or 300 */
	uint32_t sensor_rate_nominal_uhz; /* 1/((NS+1) * base period) in uHz, e.g. 204800000 */
	uint32_t sensor_rate_true_uhz;    /* measured against the board clock, 0 unknown */
	uint32_t output_rate_uhz;         /* 200000000 when resampled */
	char firmware_version[32];        /* NUL-terminated */
	char calibration_id[64];          /* NUL-terminated, "" when uncalibrated */
	char source[32];                  /* e.g. "spidev:/dev/spidev0.0", "emu:paper39" */
};

enum mpcal_rec_type { MPCAL_REC_SAMPLE = 1, MPCAL_REC_EVENT = 2 };

enum mpcal_rec_event_code {
	MPCAL_EV_START = 1,
	MPCAL_EV_STOP = 2,
	MPCAL_EV_SENSOR_FAULT = 3, /* value: fault kind (firmware-defined), text says */
	MPCAL_EV_RECOVERY = 4,     /* value: attempt number */
	MPCAL_EV_DRDY_TIMEOUT = 5,
	MPCAL_EV_SPI_ERROR = 6,    /* value: errno */
	MPCAL_EV_ALARM = 7,        /* value: STATUS register */
	MPCAL_EV_GAP = 8,          /* value: samples missed */
	MPCAL_EV_CALIB_LOADED = 9, /* text: calibration id */
	MPCAL_EV_CAN_DROPS = 10,   /* value: frames dropped so far */
	MPCAL_EV_RESYNC = 11,
	MPCAL_EV_KF_SATURATED = 12,
	MPCAL_EV_RECORD_DROPS = 13, /* value: records the writer had to drop (buffer full) */
	/* Records made but never written (a write of the file failed: disk full),
	 * right before the first record that reached the file again. value: records
	 * lost in that outage, value2: errno, seq: the next output sample's. */
	MPCAL_EV_OUTPUT_LOST = 14
};

struct mpcal_rec_event {
	uint16_t code; /* enum mpcal_rec_event_code */
	uint32_t seq;  /* sequence number of the sample it belongs to */
	uint64_t t_ns;
	uint32_t value;
	uint32_t value2;
	char text[100]; /* NUL-terminated */
};

struct mpcal_rec_item {
	uint8_t type; /* enum mpcal_rec_type */
	union {
		struct mpcal_sample sample;
		struct mpcal_rec_event event;
	} u;
};

/* Errors (negative). */
#define MPCAL_REC_E_ARG        (-1)
#define MPCAL_REC_E_FULL       (-2) /* writer buffer full: record dropped and counted */
#define MPCAL_REC_E_IO         (-3) /* sink/source failed */
#define MPCAL_REC_E_BAD_MAGIC  (-4)
#define MPCAL_REC_E_VERSION    (-5)  /* unknown format version */
#define MPCAL_REC_E_TRUNCATED  (-6)  /* file ends inside the header or a record */
#define MPCAL_REC_E_CRC        (-7)  /* header or record checksum mismatch */
#define MPCAL_REC_E_BAD_RECORD (-8)  /* unknown record type or bad field */
#define MPCAL_REC_E_HEADER     (-9)  /* header fields inconsistent */
#define MPCAL_REC_E_ORDER      (-10) /* writer: record before header, or second header */
const char *mpcal_rec_strerror(int err);

/* ---- Pure encoders/decoders (no state, no I/O). */
void mpcal_rec_encode_header(const struct mpcal_rec_header *h, uint8_t out[MPCAL_REC_HEADER_SIZE]);
/* 0 or MPCAL_REC_E_*; sizes found in the header are returned for skipping
 * extension bytes (both may be NULL). */
int mpcal_rec_decode_header(const uint8_t *in, size_t len, struct mpcal_rec_header *h,
                            uint16_t *header_size, uint16_t *record_size);
void mpcal_rec_encode_sample(const struct mpcal_sample *s, uint8_t out[MPCAL_REC_RECORD_SIZE]);
void mpcal_rec_encode_event(const struct mpcal_rec_event *e, uint8_t out[MPCAL_REC_RECORD_SIZE]);
int mpcal_rec_decode_record(const uint8_t in[MPCAL_REC_RECORD_SIZE], struct mpcal_rec_item *item);

/* ---- Writer. sink gets the pending bytes on flush; it writes all of them and
 * returns 0, or returns a negative errno-style value (the bytes stay
 * pending). */
typedef int (*mpcal_rec_sink_fn)(void *ctx, const void *data, size_t len);
int mpcal_rec_sink_stdio(void *ctx /* FILE* */, const void *data, size_t len);

struct mpcal_rec_writer {
	uint8_t *buf;
	size_t cap;
	size_t used;
	mpcal_rec_sink_fn sink;
	void *sink_ctx;
	uint64_t records;   /* records appended (after the header) */
	uint64_t dropped;   /* records refused because the buffer was full */
	uint64_t bytes_out; /* bytes handed to the sink */
	int sink_error;     /* last sink return value, 0 if none */
	bool header_done;
};

/* buf must hold at least the header (MPCAL_REC_HEADER_SIZE bytes); more
 * records between flushes need cap = 256 + n * 128. */
int mpcal_rec_writer_init(struct mpcal_rec_writer *w, void *buf, size_t cap, mpcal_rec_sink_fn sink,
                          void *sink_ctx);
int mpcal_rec_writer_header(struct mpcal_rec_writer *w, const struct mpcal_rec_header *h);
/* O(1), no I/O: 0, or MPCAL_REC_E_FULL (dropped++), MPCAL_REC_E_ORDER. */
int mpcal_rec_writer_sample(struct mpcal_rec_writer *w, const struct mpcal_sample *s);
int mpcal_rec_writer_event(struct mpcal_rec_writer *w, const struct mpcal_rec_event *e);
/* Hands all pending bytes to the sink: 0 or MPCAL_REC_E_IO (see sink_error). */
int mpcal_rec_writer_flush(struct mpcal_rec_writer *w);

/* ---- Reader. source reads up to len bytes; returns the count (fewer only at
 * end of file) or a negative value on error. */
typedef long (*mpcal_rec_source_fn)(void *ctx, void *buf, size_t len);
long mpcal_rec_source_stdio(void *ctx /* FILE* */, void *buf, size_t len);

struct mpcal_rec_reader {
	mpcal_rec_source_fn source;
	void *source_ctx;
	struct mpcal_rec_header header;
	uint16_t header_size;
	uint16_t record_size;
	uint64_t offset;   /* bytes consumed */
	uint64_t records;  /* records returned */
	int error;         /* sticky error, 0 if none */
	char message[160]; /* human-readable description of the last error */
	/* Set by the caller after opening: a damaged record does not end the reading
	 * (see mpcal_rec_read). */
	bool skip_damaged;
	uint64_t damaged_offset; /* the last damaged stretch: where it starts */
	uint64_t damaged_bytes;  /* and how long it is */
	uint64_t damaged_total;  /* bytes skipped in all */
	bool resyncing;          /* inside a damaged stretch (the scan stopped at its limit) */
	bool held;               /* a record found after damage, returned by the next call */
	uint8_t window[MPCAL_REC_RECORD_SIZE];
};

/* Longest stretch of damaged bytes one call scans before it reports what it has
 * skipped so far; the caller decides whether to go on (a file of garbage must
 * not be scanned to its end before anybody hears of it). */
#define MPCAL_REC_RESYNC_MAX (64u * 1024u)
/* mpcal_rec_read with skip_damaged: bytes were skipped (damaged_offset/_bytes). */
#define MPCAL_REC_DAMAGED 2

/* Reads and checks the header: 0, or MPCAL_REC_E_BAD_MAGIC / _VERSION /
 * _TRUNCATED / _CRC / _HEADER / _IO with r->message saying what and where. */
int mpcal_rec_reader_open(struct mpcal_rec_reader *r, mpcal_rec_source_fn source, void *ctx);
int mpcal_rec_reader_open_file(struct mpcal_rec_reader *r, FILE *fp);
/* 1: *item filled; 0: clean end of file; < 0: error (r->message; the offset and
 * record index of the bad record are in it). Errors are sticky.
 * With r->skip_damaged, a record whose checksum or type is wrong, or a file cut
 * inside its last record, is not an error: the reader slides byte by byte to the
 * next 128 bytes that check (every record carries its CRC-32, so a false match
 * is a 2^-32 event), and returns MPCAL_REC_DAMAGED once for the stretch it skipped
 * (at most MPCAL_REC_RESYNC_MAX bytes per call) before that record. I/O errors
 * stay errors. */
int mpcal_rec_read(struct mpcal_rec_reader *r, struct mpcal_rec_item *item);

#ifdef __cplusplus
}
#endif

#endif
