/* The emulated device's state, shared by the register and SPI side (emu.c)
 * and the sample production (sampling.c); not installed. */
#ifndef MPCAL_EMU_DEVICE_H
#define MPCAL_EMU_DEVICE_H

#include <stdint.h>

#include "emu_internal.h"

#define NOUT       ADIS_EMU_OUT_COUNT
#define FILT_MAX   64u
#define ALARM_HIST 256u

enum busy {
	B_NONE,
	B_STARTUP,  /* power-on: SPI dead, no samples */
	B_RESET,    /* software or RST pin reset: same */
	B_SLEEP,    /* SLP_CNT sleep: no samples, a CS pulse wakes */
	B_WAKE,     /* sleep recovery: SPI dead, no samples */
	B_SELFTEST, /* internal self-test: samples frozen, SPI answers */
	B_FLASH,    /* flash update: same */
	B_PAN,      /* precision autonull: same, gyro averaged */
};

struct filt {
	double x[FILT_MAX], y1[FILT_MAX];
	double s1, s2;
	unsigned idx;
	int primed;
};

struct adis_emu {
	const struct adis_emu_scenario *sc;
	uint64_t seed;
	struct emu_rng rng;
	uint16_t reg[32]; /* word registers; outputs hold data bits only */
	uint16_t flash[32];
	uint16_t nd;     /* bit i: output i holds unread data */
	int touched;     /* an output register was read since the last update */
	int have_update; /* an update happened since power-on/reset */
	uint16_t status;
	uint16_t pending; /* MISO word of the next frame */
	int alarm_cond;   /* alarm condition at the last sample (for the alarm output) */
	/* sample grid: sample k (k >= 1) at grid_t0 + k * period_ns */
	int grid_on;
	uint64_t grid_t0, grid_k;
	double period_ns, ts_nominal_s;
	uint64_t last_pulse_ns;
	int pulsed;
	/* busy state */
	enum busy busy;
	uint64_t busy_end;
	uint64_t busy_start;
	double pan_sum[3];
	uint64_t pan_n;
	/* frames */
	int have_prev;
	uint64_t prev_fall, prev_rise;
	uint64_t now;
	/* physics */
	int seg_cursor, amb_cursor;
	double we_n[3];
	double gm[6], rw[6];
	struct filt filt[6];
	unsigned filt_n;
	double last_filtered[6]; /* analog, filtered, before offsets */
	int16_t alarm_hist[2][ALARM_HIST];
	unsigned alarm_src[2]; /* source of each history, 0 = none yet */
	unsigned alarm_idx;
	uint64_t sample_count;
	struct adis_emu_sample cur;
	struct adis_emu_stats st;
};

static inline int clampi(long v, int lo, int hi)
{
	return v < lo ? lo : v > hi ? hi : (int)v;
}

static inline int fault_active(const struct adis_emu *e, enum adis_emu_fault_kind kind, uint64_t t,
                               const struct adis_emu_fault **which)
{
	for (int i = 0; i < e->sc->n_faults; i++) {
		const struct adis_emu_fault *f = &e->sc->faults[i];
		if (f->kind == kind && t >= f->t0_ns && t < f->t1_ns) {
			if (which)
				*which = f;
			return 1;
		}
	}
	return 0;
}

static inline double supply_at(const struct adis_emu *e, uint64_t t)
{
	const struct adis_emu_fault *f;
	if (fault_active(e, ADIS_EMU_FAULT_SUPPLY, t, &f))
		return f->value;
	return e->sc->supply_v;
}

/* Whether a fault stops the data-ready pulses at t (and until when). */
static inline int drdy_blocked(const struct adis_emu *e, uint64_t t, uint64_t *until)
{
	for (int i = 0; i < e->sc->n_faults; i++) {
		const struct adis_emu_fault *f = &e->sc->faults[i];
		const int stops = f->kind == ADIS_EMU_FAULT_DRDY_STOP ||
		                  ((f->kind == ADIS_EMU_FAULT_DISCONNECT_ONES ||
		                    f->kind == ADIS_EMU_FAULT_DISCONNECT_ZEROS) &&
		                   (f->mask & 1u));
		if (stops && t >= f->t0_ns && t < f->t1_ns) {
			if (until)
				*until = f->t1_ns;
			return 1;
		}
	}
	return 0;
}

/* Filter length N = 2^M from SENS_AVG, with the data sheet's minimum M at the
 * lower gyro ranges. */
unsigned emu_filter_taps(uint16_t sens_avg);

/* Empty the filter taps (they refill with the next sample) and take N from SENS_AVG. */
void emu_filters_flush(struct adis_emu *e);

/* One internal sample at board time t: physics, noise, filter, output
 * registers, STATUS, alarms and data-ready; fills e->cur. */
void emu_produce_sample(struct adis_emu *e, uint64_t t);

#endif
