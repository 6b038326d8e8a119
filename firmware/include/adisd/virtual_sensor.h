/* The two sensors adisd runs against without hardware, both on the virtual
 * clock: the ADIS16350 emulator's data-ready output, and a recorded SPI trace
 * replayed (its data-ready events, and its transfers with their recorded times
 * and failures). Each source's state lives in a struct its owner (struct adisd)
 * holds; the source hands out a struct adisd_drdy or struct mpcal_spi_bus that
 * points into it. */
#ifndef ADISD_VIRTUAL_SENSOR_H
#define ADISD_VIRTUAL_SENSOR_H

#include <stddef.h>
#include <stdint.h>

#include "adisd/clock.h"
#include "adisd/drdy.h"
#include "mpcal/spi_bus.h"

#ifdef __cplusplus
extern "C" {
#endif

struct adis_emu;
struct mpcal_spi_replay;
struct mpcal_spi_trace;

/* Emulator data-ready: edges from adis_emu_drdy_next_edge on the virtual
 * clock (edges that passed while the loop was busy are reported as queued,
 * like the kernel's event FIFO). */
struct adisd_emu_drdy {
	struct adis_emu *emu;
	struct adisd_vclock *v;
	uint64_t last_edge;
	uint64_t seqno;
};
void adisd_emu_drdy_init(struct adisd_emu_drdy *x, struct adis_emu *emu, struct adisd_vclock *v);
/* Makes *out wait on x's edges. */
void adisd_emu_drdy_source(struct adisd_emu_drdy *x, struct adisd_drdy *out);

/* Trace replay: data-ready from the trace's "drdy" / "drdy_timeout" events,
 * the bus from the replayer, with the virtual clock advanced to the end of
 * every replayed transfer and the recorded backend's failures returned. */
struct adisd_replay_source {
	struct mpcal_spi_bus inner; /* the replayer's own bus */
	struct mpcal_spi_replay *rp;
	const struct mpcal_spi_trace *tr;
	struct adisd_vclock *v;
	size_t next_event;
};
void adisd_replay_source_init(struct adisd_replay_source *x, struct mpcal_spi_replay *rp,
                              struct adisd_vclock *v, struct mpcal_spi_bus *bus,
                              struct adisd_drdy *drdy);

#ifdef __cplusplus
}
#endif
#endif
