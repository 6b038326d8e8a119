/* One of adisd's output files (the native recording, the candump log) written
 * through a descriptor in whole units (records, lines): a write that fails part
 * way is cut back to where it started, so the file always ends with a whole
 * unit and writing can resume after an outage without a torn record or line in
 * the middle. What did not reach the disk is counted here, per file, for the
 * summary, the HEALTH frames and the exit status. No allocation, no logging:
 * the daemon logs the outage's start and end (with the path and errno) between
 * samples. */
#ifndef ADISD_OUTPUT_FILE_H
#define ADISD_OUTPUT_FILE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/types.h>

#ifdef __cplusplus
extern "C" {
#endif

/* write(2), or a test's fault injection in its place. */
typedef ssize_t (*adisd_write_fn)(void *ctx, int fd, const void *buf, size_t len);

struct adisd_output_file {
	const char *what; /* "recording", "candump log": for messages */
	const char *path;
	int fd;
	adisd_write_fn write;
	void *write_ctx;
	uint64_t bytes;    /* bytes on disk (where the next write goes) */
	uint64_t units;    /* records or lines on disk */
	uint64_t lost;     /* records or lines that never reached the disk */
	uint64_t failures; /* write attempts that failed */
	int last_errno;
	/* the current outage: 0 when writing works */
	uint64_t outage_lost;
	uint64_t outage_failures;
	int outage_errno;
	bool last_write_ok;
	/* the daemon's reporting: failures already counted and logged */
	uint64_t reported_failures;
	bool outage_logged;
};

/* Opens path for writing with mpcal_open_user_file (never blocks on a FIFO; a
 * FIFO, directory or other non-file is refused with its kind named in err).
 * write may be NULL (write(2)). 0 or -errno. */
int adisd_output_open(struct adisd_output_file *o, const char *what, const char *path,
                      adisd_write_fn write, void *write_ctx, char *err, size_t errlen);
/* Writes len bytes holding units records or lines. 0 when all reached the
 * file; else -errno, with the file cut back to its previous end, the units
 * counted as lost and the outage started or extended. */
int adisd_output_write(struct adisd_output_file *o, const void *buf, size_t len, uint64_t units);
/* Units given up without a write (a buffer discarded after a failure). */
void adisd_output_discard(struct adisd_output_file *o, uint64_t units);
static inline bool adisd_output_failing(const struct adisd_output_file *o)
{
	return o->outage_failures != 0;
}
/* Ends the current outage (after a successful write, last_write_ok): the
 * caller logs it. */
void adisd_output_outage_over(struct adisd_output_file *o);
void adisd_output_close(struct adisd_output_file *o);

#ifdef __cplusplus
}
#endif
#endif
