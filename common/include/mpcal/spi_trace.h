/* SPI traces: a recorder that wraps any struct mpcal_spi_bus and writes every
 * transfer to a text trace, a reader, and a replay bus that answers from a
 * trace and fails loudly when the driver departs from it. Format:
 * common/spitrace/README.md ("mpcal-spitrace 1").
 */
#ifndef MPCAL_SPI_TRACE_H
#define MPCAL_SPI_TRACE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "mpcal/spi_bus.h"

#ifdef __cplusplus
extern "C" {
#endif

#define MPCAL_SPITRACE_VERSION        1
#define MPCAL_SPITRACE_EVENT_NAME_LEN 32

/* --- Recorder. The clock gives the board time of each transfer. */
struct mpcal_spi_recorder;

/* Wraps inner (not owned: closing the recorder does not close inner). Writes the
 * header immediately; returns NULL with errno set on failure. `comment` (may be
 * NULL) goes into the header, e.g. "emulator recording: adisd --sensor emu:...". */
struct mpcal_spi_recorder *mpcal_spi_recorder_open(const char *path,
                                                   const struct mpcal_spi_bus *inner,
                                                   uint64_t (*now_ns)(void *ctx), void *clock_ctx,
                                                   const char *comment);
/* The recording bus; its close flushes and frees the recorder. */
void mpcal_spi_recorder_bus(struct mpcal_spi_recorder *rec, struct mpcal_spi_bus *out);
/* A non-SPI event in time order with the transfers (e.g. "drdy" edges, "reset"). */
int mpcal_spi_recorder_event(struct mpcal_spi_recorder *rec, uint64_t t_ns, const char *name,
                             int64_t value);
/* Writes what is buffered: 0, or -errno of a write that failed since the last
 * call (then the trace misses lines; the reader reports a torn one). */
int mpcal_spi_recorder_flush(struct mpcal_spi_recorder *rec);
/* Flush, close and free (same as the bus's close). */
int mpcal_spi_recorder_close(struct mpcal_spi_recorder *rec);

/* --- Reader */
struct mpcal_spi_trace_transfer {
	uint64_t t_ns;   /* board time when the transfer started */
	uint64_t dur_ns; /* until it returned */
	struct mpcal_spi_timing timing;
	int rc;         /* what the recorded backend returned */
	uint32_t n;     /* frames */
	uint32_t first; /* index of its first frame in the trace's word arrays */
	uint32_t line;  /* line number in the file */
};
struct mpcal_spi_trace_event {
	uint64_t t_ns;
	char name[MPCAL_SPITRACE_EVENT_NAME_LEN];
	int64_t value;
	uint32_t after_transfer; /* number of transfers recorded before it */
};
struct mpcal_spi_trace {
	int version;
	char *comment; /* header comment lines joined with '\n' */
	size_t n_transfers, n_frames, n_events;
	struct mpcal_spi_trace_transfer *transfers;
	uint16_t *tx, *rx; /* n_frames each */
	struct mpcal_spi_trace_event *events;
};
/* 0, or negative with "path:line: reason" in err. */
int mpcal_spi_trace_load(const char *path, struct mpcal_spi_trace **out, char *err, size_t errlen);
int mpcal_spi_trace_parse(const char *text, const char *name, struct mpcal_spi_trace **out,
                          char *err, size_t errlen);
void mpcal_spi_trace_free(struct mpcal_spi_trace *tr);

/* --- Replay bus. Each transfer must match the next recorded one: same frame
 * count, same MOSI words and (unless MPCAL_REPLAY_IGNORE_TIMING) same timing.
 * On a departure transfer() returns -EPROTO, the message ("frame 17 (transfer 5,
 * word 2, trace line 23): expected tx 0x3e00, got 0x3c00") is kept and, unless
 * MPCAL_REPLAY_QUIET, printed to stderr; every later transfer fails too. After
 * the last recorded transfer, transfer() returns -ENODATA. */
#define MPCAL_REPLAY_IGNORE_TIMING 1u
#define MPCAL_REPLAY_QUIET         2u
struct mpcal_spi_replay;
/* Takes ownership of tr. */
struct mpcal_spi_replay *mpcal_spi_replay_open(struct mpcal_spi_trace *tr, unsigned flags);
void mpcal_spi_replay_bus(struct mpcal_spi_replay *rp, struct mpcal_spi_bus *out);
/* The trace being replayed (for its events and times). */
const struct mpcal_spi_trace *mpcal_spi_replay_trace(const struct mpcal_spi_replay *rp);
/* Transfers consumed so far; the recorded start time of the next one (0 and *t, or -1 at the end).
 */
size_t mpcal_spi_replay_position(const struct mpcal_spi_replay *rp);
int mpcal_spi_replay_next_time(const struct mpcal_spi_replay *rp, uint64_t *t_ns);
/* NULL while no departure happened. */
const char *mpcal_spi_replay_error(const struct mpcal_spi_replay *rp);
/* Frees rp and its trace (same as the bus's close). */
void mpcal_spi_replay_close(struct mpcal_spi_replay *rp);

#ifdef __cplusplus
}
#endif
#endif
