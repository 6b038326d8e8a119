/* Shared by the benchmark programs: N from the command line and a fixed,
 * cycled input buffer, so that the cost of one update is the difference of two
 * runs (N and 2N updates) or the inclusive cost of the update function under
 * callgrind --toggle-collect. */
#ifndef MPCAL_KF_BENCH_COMMON_H
#define MPCAL_KF_BENCH_COMMON_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define KF_BENCH_BUF 1024

static inline long kf_bench_n(int argc, char **argv)
{
	if (argc < 2 || argc > 3) {
		fprintf(stderr, "usage: %s N [steady]  (number of filter updates)\n", argv[0]);
		exit(2);
	}
	char *end = NULL;
	const long n = strtol(argv[1], &end, 10);
	if (!end || *end || n <= 0) {
		fprintf(stderr, "%s: N must be a positive integer\n", argv[0]);
		exit(2);
	}
	return n;
}

/* A deterministic static input in micro-g: gravity on z plus +-20 LSB of
 * pseudo-random noise in whole LSBs (2522 ug), an LCG so no libm is needed. */
static inline void kf_bench_input(int32_t buf[KF_BENCH_BUF][3])
{
	uint32_t s = 12345u;
	for (int i = 0; i < KF_BENCH_BUF; i++) {
		for (int k = 0; k < 3; k++) {
			s = s * 1664525u + 1013904223u;
			const int32_t noise = (int32_t)(s >> 27) - 16; /* -16..15 LSB */
			const int32_t g = k == 2 ? 396 : (k == 0 ? 21 : -35);
			buf[i][k] = (g + noise) * 2522;
		}
	}
}

#endif
