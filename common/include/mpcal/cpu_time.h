/* The process's CPU time, and the order of measurements for their median and
 * range, for the programs that report speed (adis-emu --bench, the benchmarks). */
#ifndef MPCAL_CPU_TIME_H
#define MPCAL_CPU_TIME_H

#include <stdlib.h>
#include <time.h>

static inline double mpcal_cpu_seconds(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static inline int mpcal_compare_doubles(const void *a, const void *b)
{
	const double x = *(const double *)a, y = *(const double *)b;
	return x < y ? -1 : x > y;
}

#endif
