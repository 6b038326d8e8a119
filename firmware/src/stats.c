/* Timing statistics (see adisd/stats.h). */
#include "adisd/stats.h"

void adisd_hist_add(struct adisd_hist *h, int64_t v)
{
	if (v < 0)
		v = 0;
	if (h->n == 0 || v < h->min)
		h->min = v;
	if (h->n == 0 || v > h->max)
		h->max = v;
	h->n++;
	h->sum += v;
	int64_t b = v / ADISD_HIST_BIN_NS;
	if (b >= ADISD_HIST_BINS)
		b = ADISD_HIST_BINS - 1;
	h->bins[b]++;
}

int64_t adisd_hist_quantile(const struct adisd_hist *h, double q)
{
	if (h->n == 0)
		return 0;
	if (q >= 1.0)
		return h->max;
	uint64_t want = (uint64_t)(q * (double)h->n) + 1u;
	uint64_t acc = 0;
	for (int64_t b = 0; b < ADISD_HIST_BINS; b++) {
		acc += h->bins[b];
		if (acc >= want) {
			int64_t edge = (b + 1) * ADISD_HIST_BIN_NS;
			return edge < h->max ? edge : h->max;
		}
	}
	return h->max;
}

void adisd_timing_jitter(struct adisd_timing *t, int64_t dev)
{
	t->jit_n++;
	t->jit_sum += dev;
	{
		int64_t us = dev / 1000;
		t->jit_sum2 += (uint64_t)(us * us);
	}
	int64_t a = dev < 0 ? -dev : dev;
	if (a > t->jit_max_abs_ns)
		t->jit_max_abs_ns = a;
}
