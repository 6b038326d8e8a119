/* can-utils `candump -l` log lines: writer and parser.
 *
 * The writer produces byte for byte what candump -l (can-utils 2020.11 and
 * later, lib.c sprint_canframe) writes:
 *   "(%010llu.%06llu) IFACE ID#DATA\n"
 * ID is 3 uppercase hex digits for 11-bit ids, 8 for 29-bit ids and error
 * frames; DATA is uppercase hex without separators; CAN FD frames are
 * "ID##F" + DATA with F the canfd_frame.flags nibble (BRS=1, ESI=2, FDF=4);
 * remote frames "ID#R" (plus the length digit when len > 0); classic 8-byte
 * frames with len8_dlc 9..15 get "_" + that DLC digit.
 * The parser accepts what the writer writes plus what parse_canframe accepts
 * (optional '.' between data bytes, lowercase hex, any FD flags nibble, a
 * trailing " R"/" T" direction from candump -x) and, like canplayer, ignores
 * every line that does not start with '('. Malformed lines are rejected with
 * the line number and the reason.
 */
#ifndef MPCAL_CANDUMP_H
#define MPCAL_CANDUMP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "mpcal/can_layout.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Longest line the writer produces: "(" 10+ "." 6 ") " iface(15) " " 8 "##" 1
 * + 128 hex + "\n" is well under this; the reader accepts lines up to it. */
#define MPCAL_CANDUMP_LINE_MAX  256
#define MPCAL_CANDUMP_IFACE_MAX 16 /* IFNAMSIZ, including the terminating NUL */

struct mpcal_candump_record {
	uint64_t sec;  /* timestamp as logged (host wall clock) */
	uint32_t usec; /* 0..999999; a 9-digit (ns) fraction is reduced to us */
	char iface[MPCAL_CANDUMP_IFACE_MAX];
	char dir; /* 'R', 'T' or 0 when absent */
	struct mpcal_can_frame frame;
};

struct mpcal_candump_error {
	unsigned long line; /* 1-based line number (0 when parsing a lone line) */
	size_t column;      /* 0-based byte offset of the problem in the line */
	char reason[96];
};

/* Formats one record as candump -l would, with the newline. Returns the line
 * length (without the NUL) or -1 if cap is too small, iface is empty or too
 * long, or the frame is invalid (len > 8 classic / > 64 FD, id out of range). */
int mpcal_candump_format(char *buf, size_t cap, uint64_t sec, uint32_t usec, const char *iface,
                         const struct mpcal_can_frame *f);
/* Same, timestamp in microseconds. */
int mpcal_candump_format_us(char *buf, size_t cap, uint64_t t_us, const char *iface,
                            const struct mpcal_can_frame *f);
/* Writes the formatted line to fp. 0 or -1 (errno from stdio, or EINVAL). */
int mpcal_candump_write(FILE *fp, uint64_t t_us, const char *iface,
                        const struct mpcal_can_frame *f);

/* Parses one line (with or without the trailing newline; len bytes, no NUL
 * needed). Returns 1 for a frame, 0 for a line canplayer ignores (not
 * starting with '('), -1 for a malformed line (*err filled, err->line 0). */
int mpcal_candump_parse_line(const char *line, size_t len, struct mpcal_candump_record *out,
                             struct mpcal_candump_error *err);

/* Streaming reader over a FILE*. */
struct mpcal_candump_reader {
	FILE *fp;
	unsigned long line_no;
	unsigned long ignored; /* lines skipped as canplayer skips them */
	bool in_long_line;     /* the rest of an over-long line is still to be skipped */
	uint64_t offset;       /* bytes consumed from fp */
	uint64_t line_start;   /* byte offset of the line last returned or reported */
	char buf[MPCAL_CANDUMP_LINE_MAX + 2];
};

/* Bytes of an over-long line one call skips before it reports again: a file of
 * NULs or another binary must not be read to its end before its first error. */
#define MPCAL_CANDUMP_SKIP_MAX (64u * 1024u)
void mpcal_candump_reader_init(struct mpcal_candump_reader *r, FILE *fp);
/* 1: *out is the next frame; 0: end of file; -1: error (*err says which line
 * and why; an I/O error or an over-long line is an error too). The reader may
 * be called again after an error and continues with the next line. An over-long
 * line is reported as soon as its first MPCAL_CANDUMP_LINE_MAX bytes are read; the
 * calls after it skip the rest of it, reporting "no end of line" again after every
 * MPCAL_CANDUMP_SKIP_MAX bytes without one. */
int mpcal_candump_read(struct mpcal_candump_reader *r, struct mpcal_candump_record *out,
                       struct mpcal_candump_error *err);

#ifdef __cplusplus
}
#endif

#endif
