/* The data-ready source: rising edges of the sensor's DIO line with kernel
 * time stamps (libgpiod v1 or v2), the emulator's data-ready output, or a
 * timer when no line is wired (then the ND bit decides whether a read is new). */
#ifndef ADISD_DRDY_H
#define ADISD_DRDY_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "adisd/clock.h"

#ifdef __cplusplus
extern "C" {
#endif

#define ADISD_SEQNO_UNKNOWN UINT64_MAX

struct adisd_drdy_event {
	int64_t t_ns;    /* edge time in the daemon's clock (kernel stamp on hardware) */
	uint64_t seqno;  /* the line's edge counter, or ADISD_SEQNO_UNKNOWN */
	uint32_t queued; /* edges that were already waiting behind this one (the
	                    source returns the newest; older ones are missed) */
};

struct adisd_drdy_ops {
	/* 1: edge in *ev; 0: timeout; negative errno on failure. */
	int (*wait)(void *ctx, int64_t timeout_ns, struct adisd_drdy_event *ev);
	void (*close)(void *ctx);
};

struct adisd_drdy {
	const struct adisd_drdy_ops *ops;
	void *ctx;
	bool is_timer; /* no real edges: reads must be qualified by ND */
};

static inline int adisd_drdy_wait(const struct adisd_drdy *d, int64_t timeout_ns,
                                  struct adisd_drdy_event *ev)
{
	return d->ops->wait(d->ctx, timeout_ns, ev);
}

/* libgpiod backend (the v1 or v2 file, chosen at configure time). chip is a
 * name ("gpiochip0"), a number or a path; the line is requested for rising
 * edges with monotonic stamps. 0 or a negative errno; err gets a message. */
struct adisd_gpiod;
int adisd_drdy_gpiod_open(struct adisd_drdy *out, const char *chip, unsigned int line, char *err,
                          size_t errlen);
/* Optional RST line: pulse it low for pulse_ns (the sensor's hardware reset). */
int adisd_gpio_reset_pulse(const char *chip, unsigned int line, int64_t pulse_ns, char *err,
                           size_t errlen);
/* Whether a libgpiod backend was compiled in (MPCAL_GPIOD_API != 0). */
int adisd_gpiod_api_version(void);

/* Timer fallback: ticks every period_ns on clk, stamped with the tick time. */
struct adisd_drdy_timer {
	const struct adisd_clock *clk;
	int64_t period_ns;
	int64_t next_ns;
};
void adisd_drdy_timer_init(struct adisd_drdy *out, struct adisd_drdy_timer *t,
                           const struct adisd_clock *clk, int64_t period_ns);

#ifdef __cplusplus
}
#endif
#endif
