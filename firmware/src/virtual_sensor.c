/* The emulator's and a replayed trace's data-ready and bus sources on the
 * virtual clock (see adisd/virtual_sensor.h). Its one job: make a sensor that
 * is not hardware look, to the sample loop, like a data-ready line and an SPI
 * bus, with the virtual time advancing as the hardware's would. */
#include "adisd/virtual_sensor.h"

#include <errno.h>
#include <string.h>

#include "mpcal/adis16350_emu.h"
#include "mpcal/spi_trace.h"

#define KERNEL_EVENT_FIFO 16u /* edges the kernel queues for a GPIO line */

static void nop_close(void *ctx)
{
	(void)ctx;
}

/* --- emulator data-ready */

static int emu_drdy_wait(void *ctx, int64_t timeout_ns, struct adisd_drdy_event *ev)
{
	struct adisd_emu_drdy *x = ctx;
	uint64_t now = (uint64_t)x->v->t_ns, e1, after = x->last_edge, newest = 0;
	uint32_t n = 0;
	/* Edges that passed while the loop was busy, oldest first, as the
	 * kernel's event FIFO would hold them. */
	while (after < now && n < KERNEL_EVENT_FIFO &&
	       adis_emu_drdy_next_edge(x->emu, after, &e1) == 0 && e1 <= now) {
		newest = e1;
		after = e1;
		n++;
	}
	if (n > 0) {
		x->last_edge = newest;
		x->seqno += n;
		ev->t_ns = (int64_t)newest;
		/* a full FIFO lost edges we did not count: then time decides */
		ev->seqno = n == KERNEL_EVENT_FIFO ? ADISD_SEQNO_UNKNOWN : x->seqno;
		ev->queued = n - 1;
		return 1;
	}
	uint64_t from = after > now ? after : now;
	if (adis_emu_drdy_next_edge(x->emu, from, &e1) != 0)
		return -ENODATA; /* no edge before the scenario ends */
	if (timeout_ns < 0)
		timeout_ns = 0;
	if (e1 > now + (uint64_t)timeout_ns) {
		x->v->t_ns = (int64_t)(now + (uint64_t)timeout_ns);
		return 0;
	}
	x->v->t_ns = (int64_t)e1;
	x->last_edge = e1;
	x->seqno++;
	ev->t_ns = (int64_t)e1;
	ev->seqno = x->seqno;
	ev->queued = 0;
	return 1;
}

static const struct adisd_drdy_ops emu_drdy_ops = {emu_drdy_wait, nop_close};

void adisd_emu_drdy_init(struct adisd_emu_drdy *x, struct adis_emu *emu, struct adisd_vclock *v)
{
	memset(x, 0, sizeof(*x));
	x->emu = emu;
	x->v = v;
}

void adisd_emu_drdy_source(struct adisd_emu_drdy *x, struct adisd_drdy *out)
{
	out->ops = &emu_drdy_ops;
	out->ctx = x;
	out->is_timer = false;
}

/* --- replay: data-ready from the trace's events, time from its transfers */

static int replay_drdy_wait(void *ctx, int64_t timeout_ns, struct adisd_drdy_event *ev)
{
	(void)timeout_ns;
	struct adisd_replay_source *x = ctx;
	while (x->next_event < x->tr->n_events) {
		const struct mpcal_spi_trace_event *e = &x->tr->events[x->next_event++];
		int64_t t = (int64_t)e->t_ns;
		if (!strcmp(e->name, "drdy")) {
			if (t > x->v->t_ns)
				x->v->t_ns = t;
			ev->t_ns = t;
			if (e->value < 0) {
				ev->seqno = ADISD_SEQNO_UNKNOWN;
				ev->queued = (uint32_t)(-1 - e->value);
			} else {
				ev->seqno = (uint64_t)e->value >> 8;
				ev->queued = (uint32_t)(e->value & 0xFF);
			}
			return 1;
		}
		if (!strcmp(e->name, "drdy_timeout")) {
			if (t > x->v->t_ns)
				x->v->t_ns = t;
			return 0;
		}
	}
	return -ENODATA;
}

static const struct adisd_drdy_ops replay_drdy_ops = {replay_drdy_wait, nop_close};

static int replay_timed_transfer(void *ctx, const uint16_t *tx, uint16_t *rx, size_t n,
                                 const struct mpcal_spi_timing *t)
{
	struct adisd_replay_source *r = ctx;
	int rc = mpcal_spi_transfer(&r->inner, tx, rx, n, t);
	size_t pos = mpcal_spi_replay_position(r->rp);
	if (rc == 0 && pos > 0 && pos <= r->tr->n_transfers) {
		const struct mpcal_spi_trace_transfer *x = &r->tr->transfers[pos - 1];
		int64_t end = (int64_t)(x->t_ns + x->dur_ns);
		if (end > r->v->t_ns)
			r->v->t_ns = end;
		if (x->rc < 0)
			return x->rc; /* the recorded backend failed here */
	}
	return rc;
}

static void replay_timed_close(void *ctx)
{
	struct adisd_replay_source *r = ctx;
	r->inner.ops->close(r->inner.ctx);
}

static const struct mpcal_spi_bus_ops replay_timed_ops = {replay_timed_transfer,
                                                          replay_timed_close};

void adisd_replay_source_init(struct adisd_replay_source *x, struct mpcal_spi_replay *rp,
                              struct adisd_vclock *v, struct mpcal_spi_bus *bus,
                              struct adisd_drdy *drdy)
{
	memset(x, 0, sizeof(*x));
	x->rp = rp;
	x->tr = mpcal_spi_replay_trace(rp);
	x->v = v;
	mpcal_spi_replay_bus(rp, &x->inner);
	bus->ops = &replay_timed_ops;
	bus->ctx = x;
	drdy->ops = &replay_drdy_ops;
	drdy->ctx = x;
	drdy->is_timer = false;
}
