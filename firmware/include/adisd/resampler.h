/* The 200.000 Hz resampler.
 *
 * The ADIS16350 samples at 819.2/(NS+1) Hz from its own oscillator, 204.8 Hz at
 * SMPL_PRD = 0x07. The resampler outputs an exact grid t = m * 5 ms in the
 * board's monotonic time: it tracks the sensor clock against the board clock
 * (a second-order phase-locked loop on data-ready edge times versus sensor
 * sample index), maps each grid time to a fractional sensor index, and
 * interpolates between the sensor samples around it (4-point Lagrange, exact
 * for cubics, or linear). Integer arithmetic only:
 *   times:   Q8 ns relative to the first edge of the run (range 417 days)
 *   period:  Q8 ns
 *   index:   Q16 fraction of a sensor sample
 *   weights: Q30
 * A grid point whose neighbours include a missed sensor sample is not made
 * up: it is skipped, its sequence number is not reused, and the next output
 * carries MPCAL_SF_GAP. README.md ("Resampler") gives passband, delay and noise
 * figures and how they were measured. */
#ifndef ADISD_RESAMPLER_H
#define ADISD_RESAMPLER_H

#include <stdbool.h>
#include <stdint.h>

#include "mpcal/sample.h"

#ifdef __cplusplus
extern "C" {
#endif

enum adisd_rs_kind { ADISD_RS_CUBIC = 0, ADISD_RS_LINEAR = 1 };

#define ADISD_RS_HIST 8u        /* power of two */
#define ADISD_GRID_NS 5000000LL /* 200.000 Hz */

struct adisd_rs_stats {
	uint64_t in, out;
	uint64_t skipped;       /* grid points not produced (missing neighbours) */
	uint64_t phase_clamped; /* edge times rejected as outliers by the PLL */
	int64_t last_err_q8;    /* last phase error, Q8 ns */
};

struct adisd_resampler {
	enum adisd_rs_kind kind;
	int64_t nominal_period_ns;
	/* clock tracker */
	bool started;
	int64_t t0_ns; /* first edge: origin of the Q8 times */
	uint64_t k0, k_last;
	int64_t phase_q8;  /* estimated time of sample k_last, relative to t0 */
	int64_t period_q8; /* estimated sensor period */
	uint32_t n_track;  /* updates since start (acquisition schedule) */
	/* history: the samples, and the values interpolated (the six inertial
	 * words sign-extended, accel, gyro) as one int32 row each */
	struct mpcal_sample hist[ADISD_RS_HIST];
	int32_t hist_v[ADISD_RS_HIST][12];
	uint64_t hist_k[ADISD_RS_HIST];
	bool hist_valid[ADISD_RS_HIST];
	/* output grid */
	bool grid_started;
	int64_t g_next_ns;
	uint32_t seq_next;
	bool pending_gap;
	struct adisd_rs_stats st;
};

void adisd_rs_init(struct adisd_resampler *r, enum adisd_rs_kind kind, int64_t nominal_period_ns);
/* Forget the sensor (after a re-initialisation) but keep the output sequence
 * numbering tied to the grid, so the outage shows as a sequence gap. */
void adisd_rs_restart(struct adisd_resampler *r);
/* Push sensor sample k (indices may jump: missed samples) stamped by its
 * data-ready edge s->t_ns. Writes up to max_out grid samples to out (max_out =
 * 0: only the clock is tracked, nothing is kept for a grid); returns
 * how many. */
unsigned adisd_rs_push(struct adisd_resampler *r, uint64_t k, const struct mpcal_sample *s,
                       struct mpcal_sample *out, unsigned max_out);
/* The tracked sensor period in ns (rounded), for the filter's sample interval. */
int64_t adisd_rs_period_ns(const struct adisd_resampler *r);

/* Interpolation kernels, exposed for the characterisation benchmark. mu is
 * the Q16 fraction between y0 and y1; w gets Q30 weights of y[-1], y0, y1, y2. */
void adisd_rs_weights(enum adisd_rs_kind kind, int32_t mu_q16, int64_t w[4]);

#ifdef __cplusplus
}
#endif
#endif
