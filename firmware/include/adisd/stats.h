/* Timing statistics of the sample loop: edge-to-frame latency histogram
 * (percentiles), data-ready interval jitter, SPI bus time per sample. Fixed
 * storage, O(1) per sample. */
#ifndef ADISD_STATS_H
#define ADISD_STATS_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define ADISD_HIST_BIN_NS 2000  /* 2 us bins */
#define ADISD_HIST_BINS   10000 /* up to 20 ms; beyond goes to the last bin */

struct adisd_hist {
	uint64_t n;
	int64_t min, max;
	int64_t sum; /* ns */
	uint32_t bins[ADISD_HIST_BINS];
};

void adisd_hist_add(struct adisd_hist *h, int64_t v_ns);
/* Upper edge of the bin holding quantile q (0..1), ns; max for q = 1. */
int64_t adisd_hist_quantile(const struct adisd_hist *h, double q);

struct adisd_timing {
	struct adisd_hist latency;  /* data-ready edge to the last frame of the sample queued */
	struct adisd_hist bus_time; /* SPI transfer time of one sample read */
	struct adisd_hist age;      /* output time stamp to frame queued (resampler buffering) */
	/* edge interval minus the tracked sensor period */
	uint64_t jit_n;
	int64_t jit_max_abs_ns;
	int64_t jit_sum;   /* ns */
	uint64_t jit_sum2; /* us^2: integer so the loop has no floating point */
};

void adisd_timing_jitter(struct adisd_timing *t, int64_t dev_ns);

#ifdef __cplusplus
}
#endif
#endif
