/* Ground truth of a scenario (and of a run) as JSON, for the tests, the
 * Monte Carlo harness and users checking a calibration against the truth. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "emu_internal.h"
#include "mpcal/physics.h"

/* A JSON string: labels and names come from the scenario file. */
static void jstr(FILE *f, const char *s)
{
	fputc('"', f);
	for (; *s; s++) {
		const unsigned char c = (unsigned char)*s;
		if (c == '"' || c == '\\')
			fprintf(f, "\\%c", c);
		else if (c < 0x20)
			fprintf(f, "\\u%04x", c);
		else
			fputc(c, f);
	}
	fputc('"', f);
}

static void vec(FILE *f, const double *v, int n)
{
	fputc('[', f);
	for (int i = 0; i < n; i++)
		fprintf(f, "%s%.17g", i ? ", " : "", v[i]);
	fputc(']', f);
}

/* `, "key": [x, y, z]`: the members after the first of an object. */
static void key_vec(FILE *f, const char *key, const double v[3])
{
	fprintf(f, ", \"%s\": ", key);
	vec(f, v, 3);
}

static void mat3(FILE *f, const double m[3][3])
{
	fputc('[', f);
	for (int r = 0; r < 3; r++) {
		fprintf(f, "%s", r ? ", " : "");
		vec(f, m[r], 3);
	}
	fputc(']', f);
}

static void triad(FILE *f, const char *name, const struct adis_emu_triad_errors *t,
                  const struct adis_emu_noise *n, const char *unit)
{
	fprintf(f, "    \"%s\": {\n      \"unit\": \"%s\",\n      \"model\": \"eq10\",\n", name,
	        unit);
	fprintf(f, "      \"bias\": ");
	vec(f, t->bias, 3);
	fprintf(f, ",\n      \"scale\": ");
	vec(f, t->scale, 3);
	fprintf(f, ",\n      \"misalignment\": {\"yz\": %.17g, \"zx\": %.17g, \"zy\": %.17g},\n",
	        t->misalign[0], t->misalign[1], t->misalign[2]);
	fprintf(f, "      \"nonlinear\": ");
	vec(f, t->nonlinear, 3);
	fprintf(f, ",\n      \"bias_tempco_per_C\": ");
	vec(f, t->bias_tempco, 3);
	fprintf(f, ",\n      \"scale_tempco_per_C\": ");
	vec(f, t->scale_tempco, 3);
	fprintf(f, ",\n      \"reference_temperature_C\": %.17g,\n", ADIS_TEMP_C_AT_ZERO);
	fprintf(f,
	        "      \"noise\": {\"density_per_rtHz\": %.17g, \"bias_instability\": %.17g, "
	        "\"bias_tau_s\": %.17g, \"random_walk_per_rts\": %.17g}\n    }",
	        n->density, n->bias_instability, n->bias_tau_s, n->random_walk);
}

/* Mean temperature of each axis over [t0, t1] (the model is smooth: 64 points). */
static void mean_temp(const struct adis_emu_scenario *sc, uint64_t t0, uint64_t t1, double out[3])
{
	int cur = 0;
	out[0] = out[1] = out[2] = 0;
	const int n = 64;
	for (int i = 0; i < n; i++) {
		const double t = ((double)t0 + ((double)i + 0.5) / n * (double)(t1 - t0)) * 1e-9;
		double tc[3];
		emu_temperatures(sc, t, &cur, tc);
		for (int k = 0; k < 3; k++)
			out[k] += tc[k] / n;
	}
}

int emu_write_truth_json(FILE *f, const struct adis_emu_scenario *sc, const struct adis_emu *e)
{
	fprintf(f, "{\n  \"format\": \"mpcal-emulator-truth\",\n  \"version\": 1,\n");
	fprintf(f, "  \"scenario\": ");
	jstr(f, sc->name);
	fprintf(f, ",\n");
	if (e) {
		struct adis_emu_stats st;
		adis_emu_get_stats(e, &st);
		fprintf(f, "  \"seed\": %llu,\n", (unsigned long long)emu_seed(e));
		fprintf(
		    f,
		    "  \"run\": {\"frames\": %llu, \"timing_violations\": %llu, \"samples\": %llu, "
		    "\"samples_unread\": %llu, \"drdy_pulses\": %llu, \"flash_updates\": %llu},\n",
		    (unsigned long long)st.frames, (unsigned long long)st.timing_violations,
		    (unsigned long long)st.samples, (unsigned long long)st.samples_unread,
		    (unsigned long long)st.drdy_pulses, (unsigned long long)st.flash_updates);
	}
	fprintf(f, "  \"duration_s\": %.9f,\n", (double)adis_emu_scenario_duration_ns(sc) * 1e-9);
	fprintf(
	    f,
	    "  \"site\": {\"latitude_deg\": %.17g, \"height_m\": %.17g, \"gravity_mps2\": %.17g, "
	    "\"gravity_g\": %.17g, \"gravity_model\": \"WGS84 Somigliana + 2nd-order height "
	    "(NIMA TR8350.2 eq. 4-3) unless overridden\", \"earth_rate_radps\": %.17g},\n",
	    sc->latitude_deg, sc->height_m, sc->gravity_mps2,
	    sc->gravity_mps2 / MPCAL_STANDARD_GRAVITY_MPS2, MPCAL_EARTH_RATE_RADPS);
	fprintf(f, "  \"standard_gravity_mps2\": %.17g,\n", MPCAL_STANDARD_GRAVITY_MPS2);
	fprintf(f, "  \"clock_ppm\": %.17g,\n  \"lever_arm_m\": ", sc->clock_ppm);
	vec(f, sc->lever_arm_m, 3);
	fprintf(f, ",\n  \"unit\": {\n");
	triad(f, "accelerometer", &sc->accel, &sc->accel_noise, "g");
	fprintf(f, ",\n");
	triad(f, "gyroscope", &sc->gyro, &sc->gyro_noise, "deg/s");
	fprintf(f, ",\n    \"gyro_g_sensitivity_dps_per_g\": ");
	mat3(f, sc->gyro_g_sens);
	fprintf(f, ",\n    \"gyro_g_comp_residual\": %.17g\n  },\n", sc->gyro_g_comp_residual);
	fprintf(f,
	        "  \"temperature_model\": {\"warmup_rise_C\": %.17g, \"warmup_tau_s\": %.17g, "
	        "\"axis_offset_C\": ",
	        sc->warmup_rise_c, sc->warmup_tau_s);
	vec(f, sc->temp_axis_offset_c, 3);
	fprintf(f, ", \"noise_C\": %.17g, \"ambient\": [", sc->temp_noise_c);
	for (int i = 0; i < sc->n_ambient; i++)
		fprintf(f, "%s[%.17g, %.17g]", i ? ", " : "", sc->ambient_t_s[i], sc->ambient_c[i]);
	fprintf(f, "]},\n");

	/* poses */
	fprintf(f, "  \"poses\": [");
	const struct adis_emu_segments *sg = sc->seg;
	int first = 1;
	for (int i = 0; sg && i < sg->n; i++) {
		const struct emu_seg *s = &sg->s[i];
		if (s->pose < 0)
			continue;
		struct adis_emu_truth tr;
		adis_emu_scenario_truth_at(sc, s->t0 + (s->t1 - s->t0) / 2, &tr);
		double tm[3], ea[3], eg[3], rpy[3];
		mean_temp(sc, s->t0, s->t1, tm);
		emu_triad_model(&sc->accel, tr.f_g, tm, ea);
		emu_triad_model(&sc->gyro, tr.w_dps, tm, eg);
		double eg_comp[3];
		memcpy(eg_comp, eg, sizeof eg);
		for (int r = 0; r < 3; r++) {
			double gs = 0;
			for (int c = 0; c < 3; c++)
				gs += sc->gyro_g_sens[r][c] * tr.f_g[c];
			const double sup =
			    ADIS_GYRO_SUPPLY_DPS_PER_V * (sc->supply_v - ADIS_SUPPLY_NOMINAL_V);
			eg[r] += gs + sup;
			eg_comp[r] += sc->gyro_g_comp_residual * gs + sup;
		}
		emu_r_to_rpy(s->r0, rpy);
		fprintf(f, "%s\n    {\"index\": %d, \"label\": ", first ? "" : ",", s->pose);
		jstr(f, s->label);
		fprintf(f, ", \"t0_s\": %.9f, \"t1_s\": %.9f, ", (double)s->t0 * 1e-9,
		        (double)s->t1 * 1e-9);
		fprintf(f, "\"rpy_deg\": ");
		vec(f, rpy, 3);
		fprintf(f, ", \"r_nb\": ");
		mat3(f, s->r0);
		key_vec(f, "true_f_g", tr.f_g);
		key_vec(f, "true_w_dps", tr.w_dps);
		key_vec(f, "mean_temp_C", tm);
		key_vec(f, "expected_accel_g", ea);
		key_vec(f, "expected_gyro_dps", eg);
		key_vec(f, "expected_gyro_dps_comp_on", eg_comp);
		fprintf(f, "}");
		first = 0;
	}
	fprintf(f, "\n  ],\n  \"plates\": [");
	first = 1;
	for (int i = 0; sg && i < sg->n; i++) {
		const struct emu_seg *s = &sg->s[i];
		if (s->kind != ADIS_EMU_SEG_PLATE)
			continue;
		uint64_t t0, t1;
		double ax[3], rate;
		adis_emu_scenario_plate_interval(sc, s->plate, &t0, &t1, ax, &rate);
		double wb[3];
		for (int k = 0; k < 3; k++)
			wb[k] = rate *
			        (s->r0[0][k] * ax[0] + s->r0[1][k] * ax[1] + s->r0[2][k] * ax[2]);
		fprintf(f, "%s\n    {\"index\": %d, \"label\": ", first ? "" : ",", s->plate);
		jstr(f, s->label);
		fprintf(f,
		        ", \"t0_s\": %.9f, \"t1_s\": %.9f, \"ramp_s\": %.9f, \"rate_dps\": %.17g, "
		        "\"axis_nav\": ",
		        (double)t0 * 1e-9, (double)t1 * 1e-9, s->ramp_s, rate);
		vec(f, ax, 3);
		key_vec(f, "plate_rate_body_dps", wb);
		fprintf(f, "}");
		first = 0;
	}
	fprintf(f, "\n  ],\n  \"segments\": [");
	static const char *kinds[] = {"rest", "move", "plate"};
	for (int i = 0; sg && i < sg->n; i++) {
		const struct emu_seg *s = &sg->s[i];
		double rpy0[3], rpy1[3];
		emu_r_to_rpy(s->r0, rpy0);
		emu_r_to_rpy(s->r1, rpy1);
		fprintf(f,
		        "%s\n    {\"kind\": \"%s\", \"t0_s\": %.9f, \"t1_s\": %.9f, \"pose\": %d, "
		        "\"plate\": %d, \"rpy0_deg\": ",
		        i ? "," : "", kinds[s->kind], (double)s->t0 * 1e-9, (double)s->t1 * 1e-9,
		        s->pose, s->plate);
		vec(f, rpy0, 3);
		key_vec(f, "rpy1_deg", rpy1);
		fprintf(f, "}");
	}
	fprintf(f, "\n  ],\n  \"faults\": [");
	static const char *fk[] = {
	    "disconnect_ones", "disconnect_zeros", "drdy_stop", "selftest_fail",
	    "alarm",           "supply",           "flash_fail"};
	for (int i = 0; i < sc->n_faults; i++) {
		const struct adis_emu_fault *fl = &sc->faults[i];
		fprintf(
		    f,
		    "%s\n    {\"kind\": \"%s\", \"t0_s\": %.9f, \"t1_s\": %.9f, \"value\": %.17g, "
		    "\"mask\": %u}",
		    i ? "," : "", fk[fl->kind], (double)fl->t0_ns * 1e-9, (double)fl->t1_ns * 1e-9,
		    fl->value, fl->mask);
	}
	fprintf(f, "\n  ],\n  \"temperature_timeline\": {\"step_s\": 1, \"columns\": [\"t_s\", "
	           "\"x_C\", \"y_C\", \"z_C\"], \"rows\": [");
	const double dur = (double)adis_emu_scenario_duration_ns(sc) * 1e-9;
	int cur = 0;
	for (int i = 0; i <= (int)ceil(dur); i++) {
		double tc[3];
		emu_temperatures(sc, (double)i, &cur, tc);
		fprintf(f, "%s[%d, %.6f, %.6f, %.6f]", i ? ", " : "", i, tc[0], tc[1], tc[2]);
	}
	fprintf(f, "]}\n}\n");
	return ferror(f) ? -EIO : 0;
}

int adis_emu_scenario_write_truth(const struct adis_emu_scenario *sc, const char *path, char *err,
                                  size_t errlen)
{
	FILE *f = fopen(path, "w");
	if (!f) {
		int e = errno;
		snprintf(err, errlen, "%s: %s", path, strerror(e));
		return -e;
	}
	int rc = emu_write_truth_json(f, sc, NULL);
	if (fclose(f) != 0 && rc == 0)
		rc = -EIO;
	if (rc)
		snprintf(err, errlen, "%s: write error", path);
	return rc;
}

int adis_emu_write_truth(const struct adis_emu *e, const char *path)
{
	FILE *f = fopen(path, "w");
	if (!f)
		return -errno;
	int rc = emu_write_truth_json(f, adis_emu_scenario_of(e), e);
	if (fclose(f) != 0 && rc == 0)
		rc = -EIO;
	return rc;
}
