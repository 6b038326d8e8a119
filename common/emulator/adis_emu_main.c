/* adis-emu: run a scenario on the emulator's physics-only path and write the
 * samples (CSV) and the ground truth (JSON); or measure the emulator's speed. */
#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "mpcal/adis16350_emu.h"
#include "mpcal/cpu_time.h"
#include "mpcal/sample.h"

static void usage(FILE *f)
{
	fprintf(
	    f,
	    "usage: adis-emu SCENARIO [options]\n"
	    "Run an ADIS16350 emulator scenario at the physics level (no SPI) and write\n"
	    "every internal sample and the ground truth.\n\n"
	    "  -s, --seed N         random seed (default 1)\n"
	    "  -o, --output FILE    sample CSV ('-' = stdout; default: none)\n"
	    "  -t, --truth FILE     ground truth JSON\n"
	    "      --smpl-prd V     SMPL_PRD at power-on (e.g. 0x07 for 204.8 SPS)\n"
	    "      --sens-avg V     SENS_AVG at power-on (e.g. 0x0402)\n"
	    "      --white-only     no bias instability and no random walk\n"
	    "      --format F       full (default) or mpcal: t,ax,ay,az,gx,gy,gz,temp in\n"
	    "                       s, g, deg/s, C (mean of the three sensors), for\n"
	    "                       mpcal fit --columns t,ax,ay,az,gx,gy,gz,temp\n"
	    "      --check          parse the scenario, print a summary, exit\n"
	    "      --bench N        run the scenario N times without output and print the\n"
	    "                       median emulated samples per CPU second\n"
	    "  -h, --help           this text\n\n"
	    "Full CSV columns: t_ns,index,pose,plate, the eleven output words 0x02..0x16 as read\n"
	    "(hex, ND and EA included), decoded gyro (deg/s), accel (g), temperatures (C),\n"
	    "supply (V), then the true specific force (g) and rate (deg/s).\n"
	    "Exit status: 0 ok, 1 bad scenario or options, 2 I/O error.\n");
}

static int parse_u16(const char *s, uint16_t *out)
{
	char *end;
	errno = 0;
	unsigned long v = strtoul(s, &end, 0);
	if (end == s || *end || errno || v > 0xFFFF)
		return -1;
	*out = (uint16_t)v;
	return 0;
}

int main(int argc, char **argv)
{
	enum { OPT_SMPL = 1000, OPT_SENS, OPT_WHITE, OPT_CHECK, OPT_BENCH, OPT_FORMAT };
	static const struct option opts[] = {{"seed", required_argument, NULL, 's'},
	                                     {"output", required_argument, NULL, 'o'},
	                                     {"truth", required_argument, NULL, 't'},
	                                     {"smpl-prd", required_argument, NULL, OPT_SMPL},
	                                     {"sens-avg", required_argument, NULL, OPT_SENS},
	                                     {"white-only", no_argument, NULL, OPT_WHITE},
	                                     {"check", no_argument, NULL, OPT_CHECK},
	                                     {"bench", required_argument, NULL, OPT_BENCH},
	                                     {"format", required_argument, NULL, OPT_FORMAT},
	                                     {"help", no_argument, NULL, 'h'},
	                                     {NULL, 0, NULL, 0}};
	uint64_t seed = 1;
	const char *out_path = NULL, *truth_path = NULL;
	int have_smpl = 0, have_sens = 0, white = 0, check = 0, bench = 0, short_fmt = 0;
	uint16_t smpl = 0, sens = 0;
	int c;
	while ((c = getopt_long(argc, argv, "s:o:t:h", opts, NULL)) != -1) {
		switch (c) {
		case 's': {
			char *end;
			errno = 0;
			seed = strtoull(optarg, &end, 0);
			if (end == optarg || *end || errno) {
				fprintf(stderr, "adis-emu: bad seed '%s'\n", optarg);
				return 1;
			}
			break;
		}
		case 'o':
			out_path = optarg;
			break;
		case 't':
			truth_path = optarg;
			break;
		case OPT_SMPL:
			if (parse_u16(optarg, &smpl) || smpl > 0xFF) {
				fprintf(stderr, "adis-emu: bad SMPL_PRD '%s'\n", optarg);
				return 1;
			}
			have_smpl = 1;
			break;
		case OPT_SENS:
			if (parse_u16(optarg, &sens) || (sens & ~0x0707u)) {
				fprintf(stderr, "adis-emu: bad SENS_AVG '%s'\n", optarg);
				return 1;
			}
			have_sens = 1;
			break;
		case OPT_WHITE:
			white = 1;
			break;
		case OPT_CHECK:
			check = 1;
			break;
		case OPT_FORMAT:
			if (!strcmp(optarg, "full"))
				short_fmt = 0;
			else if (!strcmp(optarg, "mpcal"))
				short_fmt = 1;
			else {
				fprintf(stderr, "adis-emu: --format is full or mpcal\n");
				return 1;
			}
			break;
		case OPT_BENCH:
			bench = atoi(optarg);
			if (bench < 1 || bench > 1000) {
				fprintf(stderr, "adis-emu: --bench takes 1..1000\n");
				return 1;
			}
			break;
		case 'h':
			usage(stdout);
			return 0;
		default:
			usage(stderr);
			return 1;
		}
	}
	if (optind != argc - 1) {
		usage(stderr);
		return 1;
	}
	char err[512];
	struct adis_emu_scenario *sc;
	if (adis_emu_scenario_load(argv[optind], &sc, err, sizeof err)) {
		fprintf(stderr, "adis-emu: %s\n", err);
		return 1;
	}
	if (have_smpl)
		sc->flash[ADIS_REG_SMPL_PRD / 2] = smpl;
	if (have_sens)
		sc->flash[ADIS_REG_SENS_AVG / 2] = sens;
	if (white) {
		sc->accel_noise.bias_instability = sc->gyro_noise.bias_instability = 0;
		sc->accel_noise.random_walk = sc->gyro_noise.random_walk = 0;
	}
	if (check) {
		printf("scenario %s: %.3f s, %d static poses, %d plate segments, %d faults, "
		       "gravity %.6f m/s2\n",
		       sc->name, (double)adis_emu_scenario_duration_ns(sc) * 1e-9,
		       adis_emu_scenario_pose_count(sc), adis_emu_scenario_plate_count(sc),
		       sc->n_faults, sc->gravity_mps2);
		adis_emu_scenario_free(sc);
		return 0;
	}
	if (bench) {
		double rates[1000];
		uint64_t n = 0;
		for (int r = 0; r < bench; r++) {
			struct adis_emu *e = adis_emu_create(sc, seed + (uint64_t)r);
			struct adis_emu_sample s;
			uint64_t k = 0, sink = 0;
			const double t0 = mpcal_cpu_seconds();
			while (adis_emu_next_sample(e, &s) == 1) {
				sink += s.out[ADIS_EMU_OUT_ZACCL];
				k++;
			}
			const double dt = mpcal_cpu_seconds() - t0;
			rates[r] = (double)k / dt;
			n = k + (sink & 0);
			adis_emu_destroy(e);
		}
		qsort(rates, (size_t)bench, sizeof rates[0], mpcal_compare_doubles);
		printf(
		    "adis-emu bench: %s, %llu samples per run, %d runs: median %.0f samples/s CPU "
		    "(min %.0f, max %.0f)\n",
		    sc->name, (unsigned long long)n, bench, rates[bench / 2], rates[0],
		    rates[bench - 1]);
		adis_emu_scenario_free(sc);
		return 0;
	}
	struct adis_emu *e = adis_emu_create(sc, seed);
	if (!e) {
		fprintf(stderr, "adis-emu: out of memory\n");
		adis_emu_scenario_free(sc);
		return 2;
	}
	int rc = 0;
	FILE *f = NULL;
	if (out_path) {
		f = strcmp(out_path, "-") ? fopen(out_path, "w") : stdout;
		if (!f) {
			fprintf(stderr, "adis-emu: %s: %s\n", out_path, strerror(errno));
			rc = 2;
		}
	}
	const uint16_t sa = sc->flash[ADIS_REG_SENS_AVG / 2];
	const unsigned range = (sa & ADIS_SENS_RANGE_MASK) >> ADIS_SENS_RANGE_SHIFT;
	const double glsb = (range & ADIS_SENS_RANGE_300 || range == 0) ? ADIS_GYRO_DPS_PER_LSB_300
	                    : (range & ADIS_SENS_RANGE_150) ? ADIS_GYRO_DPS_PER_LSB_300 / 2
	                                                    : ADIS_GYRO_DPS_PER_LSB_300 / 4;
	if (f && !rc && short_fmt)
		fprintf(f, "t,ax,ay,az,gx,gy,gz,temp\n");
	else if (f && !rc)
		fprintf(f,
		        "t_ns,index,pose,plate,supply_out,xgyro_out,ygyro_out,zgyro_out,xaccl_out,"
		        "yaccl_out,zaccl_out,xtemp_out,ytemp_out,ztemp_out,aux_adc,gx_dps,gy_dps,"
		        "gz_dps,ax_g,ay_g,az_g,tx_c,ty_c,tz_c,supply_v,true_fx_g,true_fy_g,"
		        "true_fz_g,true_wx_dps,true_wy_dps,true_wz_dps\n");
	struct adis_emu_sample s;
	uint64_t n = 0;
	while (!rc && adis_emu_next_sample(e, &s) == 1) {
		n++;
		if (!f)
			continue;
		if (short_fmt) {
			fprintf(f, "%.9f", (double)s.t_ns * 1e-9);
			for (int k = 0; k < 3; k++)
				fprintf(f, ",%.6f",
				        mpcal_raw14(s.out[ADIS_EMU_OUT_XACCL + k]) *
				            ADIS_ACCEL_G_PER_LSB);
			for (int k = 0; k < 3; k++)
				fprintf(f, ",%.6f",
				        mpcal_raw14(s.out[ADIS_EMU_OUT_XGYRO + k]) * glsb);
			double tm = 0;
			for (int k = 0; k < 3; k++)
				tm += ADIS_TEMP_C_AT_ZERO +
				      mpcal_raw12s(s.out[ADIS_EMU_OUT_XTEMP + k]) *
				          ADIS_TEMP_C_PER_LSB;
			fprintf(f, ",%.4f\n", tm / 3);
			if (ferror(f)) {
				fprintf(stderr, "adis-emu: write error on %s\n", out_path);
				rc = 2;
			}
			continue;
		}
		fprintf(f, "%llu,%llu,%d,%d", (unsigned long long)s.t_ns,
		        (unsigned long long)s.index, s.pose, s.plate);
		for (int i = 0; i < ADIS_EMU_OUT_COUNT; i++)
			fprintf(f, ",0x%04x", s.out[i]);
		for (int k = 0; k < 3; k++)
			fprintf(f, ",%.6f", mpcal_raw14(s.out[ADIS_EMU_OUT_XGYRO + k]) * glsb);
		for (int k = 0; k < 3; k++)
			fprintf(f, ",%.6f",
			        mpcal_raw14(s.out[ADIS_EMU_OUT_XACCL + k]) * ADIS_ACCEL_G_PER_LSB);
		for (int k = 0; k < 3; k++)
			fprintf(f, ",%.4f",
			        ADIS_TEMP_C_AT_ZERO + mpcal_raw12s(s.out[ADIS_EMU_OUT_XTEMP + k]) *
			                                  ADIS_TEMP_C_PER_LSB);
		fprintf(f, ",%.4f", (s.out[ADIS_EMU_OUT_SUPPLY] & 0xFFFu) * ADIS_SUPPLY_V_PER_LSB);
		fprintf(f, ",%.9f,%.9f,%.9f,%.9f,%.9f,%.9f\n", s.true_f_g[0], s.true_f_g[1],
		        s.true_f_g[2], s.true_w_dps[0], s.true_w_dps[1], s.true_w_dps[2]);
		if (ferror(f)) {
			fprintf(stderr, "adis-emu: write error on %s\n", out_path);
			rc = 2;
		}
	}
	if (f && f != stdout && fclose(f) != 0 && !rc) {
		fprintf(stderr, "adis-emu: write error on %s\n", out_path);
		rc = 2;
	}
	if (!rc && truth_path && adis_emu_write_truth(e, truth_path)) {
		fprintf(stderr, "adis-emu: cannot write %s\n", truth_path);
		rc = 2;
	}
	if (!rc)
		fprintf(stderr, "adis-emu: %s seed %llu: %llu samples, %.3f s\n", sc->name,
		        (unsigned long long)seed, (unsigned long long)n,
		        (double)adis_emu_scenario_duration_ns(sc) * 1e-9);
	adis_emu_destroy(e);
	adis_emu_scenario_free(sc);
	return rc;
}
