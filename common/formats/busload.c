/* mpcal-can-busload: prints the bus-load table of README.md ("Bus load"),
 * from mpcal_can_bus_load(): the frames the packer really produces over one
 * second, with can-utils' worst-case stuffing for classic frames and the
 * ISO 11898-1:2015 CAN FD frame format.
 *
 *   mpcal-can-busload [RATE_HZ [HEALTH_PAGES_PER_S]]
 *
 * RATE_HZ: output sample rate (default 200); HEALTH_PAGES_PER_S: HEALTH
 * counter pages per second (default 11, every page once a second). */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mpcal/can_layout.h"

static void row(const char *name, const struct mpcal_can_load *l, int fd)
{
	static const double classic_rates[] = {125e3, 250e3, 500e3, 1e6};
	static const double fd_rates[][2] = {{500e3, 2e6}, {1e6, 5e6}};
	printf("| %s | %.0f | %.1f–%.1f k |", name, l->frames_per_s,
	       (l->nominal_bits_per_s[0] + l->data_bits_per_s[0]) / 1e3,
	       (l->nominal_bits_per_s[1] + l->data_bits_per_s[1]) / 1e3);
	if (!fd) {
		for (int r = 0; r < 4; r++)
			printf(" %.1f–%.1f %% |",
			       100.0 * mpcal_can_load_fraction(l, false, classic_rates[r], 0),
			       100.0 * mpcal_can_load_fraction(l, true, classic_rates[r], 0));
		printf(" – | – |\n");
	} else {
		printf(" – | – | – | – |");
		for (int r = 0; r < 2; r++)
			printf(" %.2f–%.2f %% |",
			       100.0 * mpcal_can_load_fraction(l, false, fd_rates[r][0],
			                                       fd_rates[r][1]),
			       100.0 * mpcal_can_load_fraction(l, true, fd_rates[r][0],
			                                       fd_rates[r][1]));
		printf("\n");
	}
}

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
	static const struct {
		const char *name;
		uint8_t mode;
		uint16_t temp_every;
		bool kf;
	} rows[] = {
	    {"classic: ACCEL+GYRO", MPCAL_CAN_CLASSIC, 0, false},
	    {"classic: ACCEL+GYRO, TEMP every 20 samples", MPCAL_CAN_CLASSIC, 20, false},
	    {"classic default: ACCEL+GYRO+TEMP every sample", MPCAL_CAN_CLASSIC, 1, false},
	    {"classic default + KF_ACC/KF_VEL/KF_POS", MPCAL_CAN_CLASSIC, 1, true},
	    {"FD: 32-byte FD_SAMPLE (BRS)", MPCAL_CAN_FDMODE, 1, false},
	    {"FD: 64-byte FD_SAMPLE with KF (BRS)", MPCAL_CAN_FDMODE, 1, true},
	};
	for (size_t i = 0; i < sizeof(rows) / sizeof(rows[0]); i++) {
		struct mpcal_can_config c;
		mpcal_can_config_default(&c);
		c.mode = rows[i].mode;
		c.temp_every = rows[i].temp_every;
		c.send_kf = rows[i].kf;
		struct mpcal_can_load l;
		if (mpcal_can_bus_load(&c, rate, health, rows[i].kf, &l) != 0) {
			fprintf(stderr, "invalid configuration\n");
			return 1;
		}
		row(rows[i].name, &l, rows[i].mode == MPCAL_CAN_FDMODE);
	}
	return 0;
}
