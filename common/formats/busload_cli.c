/* mpcal-can-busload: prints the bus-load table of README.md ("Bus load"),
 * from mpcal_can_load_table_row() (busload.c).
 *
 *   mpcal-can-busload [RATE_HZ [HEALTH_PAGES_PER_S]]
 *
 * RATE_HZ: output sample rate (default 200); HEALTH_PAGES_PER_S: HEALTH
 * counter pages per second (default 11, every page once a second). */
#include <stdio.h>
#include <stdlib.h>

#include "mpcal/can_layout.h"

int main(int argc, char **argv)
{
	unsigned rate = 200;
	double health = 11.0;
	if (argc > 1) {
		char *end;
		unsigned long v = strtoul(argv[1], &end, 10);
		if (*end || v == 0 || v > 2000) {
			fprintf(stderr, "usage: %s [RATE_HZ (1..2000) [HEALTH_PAGES_PER_S]]\n",
			        argv[0]);
			return 2;
		}
		rate = (unsigned)v;
	}
	if (argc > 2) {
		char *end;
		health = strtod(argv[2], &end);
		if (*end || health < 0 || health > 1000) {
			fprintf(stderr, "usage: %s [RATE_HZ [HEALTH_PAGES_PER_S (0..1000)]]\n",
			        argv[0]);
			return 2;
		}
	}
	printf("adisd CAN stream at %u samples/s, %.0f HEALTH pages/s, time reference every 200 "
	       "samples.\nLoad = bits on the wire per second / bit rate; first figure without "
	       "stuff bits, second with worst-case stuffing.\n\n",
	       rate, health);
	printf("| layout | frames/s | bit/s | 125k | 250k | 500k | 1M | FD 500k/2M | FD 1M/5M |\n");
	printf("|---|---|---|---|---|---|---|---|---|\n");
	for (size_t i = 0; i < mpcal_can_load_table_rows(); i++) {
		char line[512];
		if (mpcal_can_load_table_row(i, rate, health, line, sizeof(line)) != 0) {
			fprintf(stderr, "invalid configuration\n");
			return 1;
		}
		printf("%s\n", line);
	}
	return 0;
}
