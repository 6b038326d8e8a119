/* mpcal-can-busload: bus load of adisd's CAN stream, computed from the frames
 * the packer really produces over one second (so it cannot drift from the
 * layout), with the classic worst-case bit stuffing of can-utils'
 * canframelen.c and the ISO 11898-1:2015 CAN FD frame format.
 *
 *   mpcal-can-busload [RATE_HZ [HEALTH_PAGES_PER_S]]
 *
 * RATE_HZ: output sample rate (default 200); HEALTH_PAGES_PER_S: HEALTH
 * counter pages per second (default 11, every page once a second). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mpcal/can_layout.h"

struct load {
	double frames;
	double nominal_bits[2]; /* [nominal, worst] per second at the arbitration rate */
	double data_bits[2];    /* per second at the data rate */
};

static void add_frame(struct load *l, const struct mpcal_can_frame *f, double times)
{
	for (int w = 0; w < 2; w++) {
		struct mpcal_can_bits b = mpcal_can_frame_bits(f, w != 0);
		l->nominal_bits[w] += times * b.nominal_bits;
		l->data_bits[w] += times * b.data_bits;
	}
	l->frames += times;
}

static struct load measure(const struct mpcal_can_config *cfg, unsigned rate, double health_per_s,
                           int with_kf)
{
	struct load l;
	memset(&l, 0, sizeof(l));
	for (unsigned k = 0; k < rate; k++) {
		struct mpcal_sample s;
		memset(&s, 0, sizeof(s));
		s.seq = k;
		s.present = MPCAL_P_ACCEL | MPCAL_P_GYRO | MPCAL_P_RAW_ALL;
		if (with_kf)
			s.present |= MPCAL_P_KF_ALL;
		struct mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
		size_t n = mpcal_can_pack_sample(&s, cfg, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
		if (n == 0) {
			fprintf(stderr, "packer refused the configuration\n");
			exit(1);
		}
		for (size_t i = 0; i < n; i++)
			add_frame(&l, &f[i], 1.0);
	}
	struct mpcal_can_health h;
	memset(&h, 0, sizeof(h));
	struct mpcal_can_frame hf;
	mpcal_can_pack_health_page(&h, MPCAL_CAN_HP_MISSED, 0, 0, cfg, &hf);
	add_frame(&l, &hf, health_per_s);
	return l;
}

static void row(const char *name, const struct load *l, int fd)
{
	static const double classic_rates[] = {125e3, 250e3, 500e3, 1e6};
	static const double fd_rates[][2] = {{500e3, 2e6}, {1e6, 5e6}};
	printf("| %-44s | %6.0f | %5.1f-%5.1f k |", name, l->frames,
	       (l->nominal_bits[0] + l->data_bits[0]) / 1e3,
	       (l->nominal_bits[1] + l->data_bits[1]) / 1e3);
	if (!fd) {
		for (int r = 0; r < 4; r++)
			printf(" %5.1f-%5.1f %% |", 100.0 * l->nominal_bits[0] / classic_rates[r],
			       100.0 * l->nominal_bits[1] / classic_rates[r]);
		printf(" - | - |\n");
	} else {
		printf(" - | - | - | - |");
		for (int r = 0; r < 2; r++) {
			double lo =
			    l->nominal_bits[0] / fd_rates[r][0] + l->data_bits[0] / fd_rates[r][1];
			double hi =
			    l->nominal_bits[1] / fd_rates[r][0] + l->data_bits[1] / fd_rates[r][1];
			printf(" %4.2f-%4.2f %% |", 100.0 * lo, 100.0 * hi);
		}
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
	struct mpcal_can_config c;
	mpcal_can_config_default(&c);
	c.temp_every = 0;
	struct load l = measure(&c, rate, health, 0);
	row("classic: ACCEL+GYRO", &l, 0);
	c.temp_every = 20;
	l = measure(&c, rate, health, 0);
	row("classic: ACCEL+GYRO, TEMP every 20 samples", &l, 0);
	mpcal_can_config_default(&c);
	l = measure(&c, rate, health, 0);
	row("classic default: ACCEL+GYRO+TEMP every sample", &l, 0);
	c.send_kf = true;
	l = measure(&c, rate, health, 1);
	row("classic default + KF_ACC/KF_VEL/KF_POS", &l, 0);
	mpcal_can_config_default(&c);
	c.mode = MPCAL_CAN_FDMODE;
	l = measure(&c, rate, health, 0);
	row("FD: 32-byte FD_SAMPLE (BRS)", &l, 1);
	l = measure(&c, rate, health, 1);
	row("FD: 64-byte FD_SAMPLE with KF (BRS)", &l, 1);
	return 0;
}
