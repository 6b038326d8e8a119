/* Emulator speed: emulated samples per CPU second on the physics path (the
 * Monte Carlo path) and on the SPI path (11 pipelined reads per sample, paced by
 * data-ready), medians over repeated runs of a scenario.
 * usage: emu_bench SCENARIO [RUNS] */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "mpcal/adis16350_emu.h"
#include "mpcal/cpu_time.h"

int main(int argc, char **argv)
{
	if (argc < 2) {
		fprintf(stderr, "usage: emu_bench SCENARIO [RUNS]\n");
		return 1;
	}
	const int runs = argc > 2 ? atoi(argv[2]) : 7;
	if (runs < 1 || runs > 100) {
		fprintf(stderr, "emu_bench: RUNS must be 1..100\n");
		return 1;
	}
	char err[256];
	struct adis_emu_scenario *sc;
	if (adis_emu_scenario_load(argv[1], &sc, err, sizeof err)) {
		fprintf(stderr, "emu_bench: %s\n", err);
		return 1;
	}
	sc->flash[ADIS_REG_MSC_CTRL / 2] = ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH;
	double fast[100], spi[100];
	unsigned long long n = 0, sink = 0;
	for (int r = 0; r < runs; r++) {
		struct adis_emu *e = adis_emu_create(sc, (uint64_t)r + 1);
		struct adis_emu_sample s;
		n = 0;
		double t0 = mpcal_cpu_seconds();
		while (adis_emu_next_sample(e, &s) == 1) {
			sink += s.out[ADIS_EMU_OUT_ZACCL];
			n++;
		}
		fast[r] = (double)n / (mpcal_cpu_seconds() - t0);
		adis_emu_destroy(e);

		e = adis_emu_create(sc, (uint64_t)r + 1);
		uint64_t t = 0, edge, k = 0;
		t0 = mpcal_cpu_seconds();
		while (adis_emu_drdy_next_edge(e, t, &edge) == 0) {
			t = edge + 10000;
			for (int i = 0; i <= ADIS_EMU_OUT_COUNT; i++) {
				const uint8_t a =
				    (uint8_t)(ADIS_REG_SUPPLY_OUT + 2 * (i % ADIS_EMU_OUT_COUNT));
				sink += adis_emu_frame(e, t, t + 8000, 2000000, adis_read_cmd(a));
				t += 40000;
			}
			k++;
		}
		spi[r] = (double)k / (mpcal_cpu_seconds() - t0);
		adis_emu_destroy(e);
	}
	qsort(fast, (size_t)runs, sizeof fast[0], mpcal_compare_doubles);
	qsort(spi, (size_t)runs, sizeof spi[0], mpcal_compare_doubles);
	printf("scenario %s: %llu samples per run, %d runs\n", sc->name, n, runs);
	printf("physics path: median %.0f samples/s CPU (min %.0f, max %.0f)\n", fast[runs / 2],
	       fast[0], fast[runs - 1]);
	printf("SPI path (12 frames per sample): median %.0f samples/s CPU (min %.0f, max %.0f)\n",
	       spi[runs / 2], spi[0], spi[runs - 1]);
	printf("(checksum %llu)\n", sink & 0xFFFF);
	adis_emu_scenario_free(sc);
	return 0;
}
