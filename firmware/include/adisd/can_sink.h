/* Where the CAN frames go: a SocketCAN raw socket (classic, or FD when the
 * interface's MTU allows), or a file in can-utils `candump -l` format, so a
 * board without a transceiver and the tests produce the same artefact. A send
 * never blocks: a full transmit queue (ENOBUFS/EAGAIN) drops the frame and
 * counts it. */
#ifndef ADISD_CAN_SINK_H
#define ADISD_CAN_SINK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "adisd/output_file.h"
#include "mpcal/can_layout.h"

#ifdef __cplusplus
extern "C" {
#endif

struct adisd_can_stats {
	uint64_t sent;
	uint64_t dropped; /* full queue: ENOBUFS or EAGAIN */
	uint64_t errors;  /* any other failure (link down: ENETDOWN, ...) */
	int last_errno;
};

struct adisd_can_sink_ops {
	/* 0 sent; -ENOBUFS dropped on a full queue; other negative errno. t_ns
	 * is the log time stamp (file sinks). */
	int (*send)(void *ctx, const struct mpcal_can_frame *f, int64_t t_ns);
	int (*flush)(void *ctx);
	void (*close)(void *ctx);
};

struct adisd_can_sink {
	const struct adisd_can_sink_ops *ops;
	void *ctx;
	struct adisd_can_stats *stats;
};

/* SocketCAN. want_fd asks for CAN FD; *fd_ok says whether the interface can
 * (MTU 72). Socket and interface errors come back as negative errno + err. */
struct adisd_socketcan {
	int fd;
	bool fd_frames;
	char iface[16];
	struct adisd_can_stats stats;
};
int adisd_socketcan_open(struct adisd_socketcan *s, const char *iface, bool want_fd,
                         struct adisd_can_sink *out, char *err, size_t errlen);
/* Converts to the kernel's frame (exposed for tests): returns the byte count
 * to write (CAN_MTU or CANFD_MTU) into buf (at least 72 bytes). */
size_t adisd_socketcan_encode(const struct mpcal_can_frame *f, void *buf);

/* candump -l file. iface is the name written in each line; write_fn NULL is
 * write(2) (a test injects faults there). stats.sent counts the lines made;
 * out says which reached the file. */
struct adisd_candump_file {
	struct adisd_output_file out;
	char iface[16];
	struct adisd_can_stats stats;
	size_t used;            /* bytes in buf */
	uint64_t lines_pending; /* lines in buf */
	char buf[65536];
};
int adisd_candump_file_open(struct adisd_candump_file *c, const char *path, const char *iface,
                            adisd_write_fn write_fn, void *write_ctx, struct adisd_can_sink *out,
                            char *err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
