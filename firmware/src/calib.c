/* Calibration file reader and fixed-point apply (see adisd/calib.h). */
#include "adisd/calib.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "adisd/json.h"
#include "mpcal/adis16350_regs.h"
#include "mpcal/calib_grammar.h"
#include "mpcal/calib_model.h"
#include "mpcal/crc32.h"
#include "mpcal/fixed_point.h"
#include "mpcal/physics.h"
#include "mpcal/user_file.h"

/* The plausibility ranges and structural limits are the calibration grammar's
 * (mpcal/calib_grammar.h, common/formats/README.md), which mpcal's reader
 * checks the same way. */

static void triad_nominal(struct adisd_calib_triad *t, int32_t units_per_lsb)
{
	memset(t, 0, sizeof(*t));
	t->units_per_lsb = units_per_lsb;
	for (int i = 0; i < 3; i++) {
		t->minv_q30[i][i] = 1 << 30;
		t->scale[i] = 0;
	}
}

/* What the samples get until the temperature terms are first evaluated: the
 * calibration as loaded; the temperature filter starts anew. */
static void start_terms(struct adisd_calib *c)
{
	memcpy(c->accel.bias_now, c->accel.bias_units, sizeof(c->accel.bias_now));
	memcpy(c->accel.minv_now_q30, c->accel.minv_q30, sizeof(c->accel.minv_now_q30));
	memcpy(c->gyro.bias_now, c->gyro.bias_units, sizeof(c->gyro.bias_now));
	memcpy(c->gyro.minv_now_q30, c->gyro.minv_q30, sizeof(c->gyro.minv_now_q30));
	memcpy(c->gyro_frame.kinv_now_q30, c->gyro_frame.kinv_q30,
	       sizeof(c->gyro_frame.kinv_now_q30));
	c->temp_primed = false;
	c->temp_countdown = 0;
	c->temp_out = false;
	c->temp_sat = 0;
}

void adisd_calib_nominal(struct adisd_calib *c, int32_t gyro_units_per_lsb)
{
	memset(c, 0, sizeof(*c));
	triad_nominal(&c->accel, MPCAL_ACCEL_UNITS_PER_LSB);
	triad_nominal(&c->gyro, gyro_units_per_lsb);
	start_terms(c);
}

static int get_vec(const struct adisd_json *j, int32_t obj, const char *key, double out[3],
                   const char *where, char *err, size_t errlen)
{
	int32_t a = adisd_json_get(j, obj, key);
	if (a < 0 || j->nodes[a].type != ADISD_JSON_ARRAY || j->nodes[a].n_children != 3) {
		snprintf(err, errlen, "%s.%s: an array of 3 numbers is required", where, key);
		return -1;
	}
	for (uint32_t i = 0; i < 3; i++) {
		int32_t v = adisd_json_at(j, a, i);
		if (j->nodes[v].type != ADISD_JSON_NUMBER || !isfinite(j->nodes[v].number)) {
			snprintf(err, errlen, "%s.%s[%u]: a finite number is required", where, key,
			         i);
			return -1;
		}
		out[i] = j->nodes[v].number;
	}
	return 0;
}

/* key: an array of n numbers (or nulls, when nulls_allowed): what mpcal writes for
 * the uncertainties, which adisd does not apply but which make the file a file. */
static int check_numbers(const struct adisd_json *j, int32_t arr, uint32_t n, bool nulls_allowed)
{
	if (arr < 0 || j->nodes[arr].type != ADISD_JSON_ARRAY || j->nodes[arr].n_children != n)
		return -1;
	for (uint32_t i = 0; i < n; i++) {
		const enum adisd_json_type t = j->nodes[adisd_json_at(j, arr, i)].type;
		if (t != ADISD_JSON_NUMBER && !(nulls_allowed && t == ADISD_JSON_NULL))
			return -1;
	}
	return 0;
}

static int check_uncertainty(const struct adisd_json *j, int32_t obj, const char *where, char *err,
                             size_t errlen)
{
	static const char *const order[9] = {"bx", "by",       "bz",       "sx",      "sy",
	                                     "sz", "theta_yz", "theta_zx", "theta_zy"};
	const int32_t po = adisd_json_get(j, obj, "parameter_order");
	bool po_ok =
	    po >= 0 && j->nodes[po].type == ADISD_JSON_ARRAY && j->nodes[po].n_children == 9;
	for (uint32_t i = 0; po_ok && i < 9; i++)
		po_ok = adisd_json_str_eq(j, adisd_json_at(j, po, i), order[i]);
	if (!po_ok) {
		snprintf(
		    err, errlen,
		    "%s.parameter_order: bx,by,bz,sx,sy,sz,theta_yz,theta_zx,theta_zy required",
		    where);
		return -1;
	}
	const int32_t cov = adisd_json_get(j, obj, "covariance");
	bool cov_ok =
	    cov >= 0 && j->nodes[cov].type == ADISD_JSON_ARRAY && j->nodes[cov].n_children == 9;
	for (uint32_t r = 0; cov_ok && r < 9; r++)
		cov_ok = check_numbers(j, adisd_json_at(j, cov, r), 9, true) == 0;
	if (!cov_ok) {
		snprintf(err, errlen, "%s.covariance: 9 rows of 9 numbers (or null) required",
		         where);
		return -1;
	}
	if (check_numbers(j, adisd_json_get(j, obj, "sigma"), 9, true) ||
	    check_numbers(j, adisd_json_get(j, obj, "sigma_jackknife"), 9, true)) {
		snprintf(err, errlen,
		         "%s.sigma, sigma_jackknife: 9 numbers (or null) each required", where);
		return -1;
	}
	return 0;
}

/* The optional "noise" section: checked as the grammar says, not applied. */
static int check_noise(const struct adisd_json *j, int32_t root, char *err, size_t errlen)
{
	const int32_t n = adisd_json_get(j, root, "noise");
	if (n < 0)
		return 0;
	if (j->nodes[n].type != ADISD_JSON_OBJECT) {
		snprintf(err, errlen, "\"noise\" must be an object");
		return -1;
	}
	for (int i = 0; mpcal_calib_noise_key(i); i++) {
		const int32_t v = adisd_json_get(j, n, mpcal_calib_noise_key(i));
		if (v < 0 || j->nodes[v].type == ADISD_JSON_NULL)
			continue;
		if (j->nodes[v].type != ADISD_JSON_NUMBER || !(j->nodes[v].number >= 0)) {
			snprintf(err, errlen, "noise.%s: a non-negative number or null is required",
			         mpcal_calib_noise_key(i));
			return -1;
		}
	}
	return 0;
}

static int get_num(const struct adisd_json *j, int32_t obj, const char *key, double *out,
                   const char *where, char *err, size_t errlen)
{
	int32_t v = adisd_json_get(j, obj, key);
	if (v < 0 || j->nodes[v].type != ADISD_JSON_NUMBER || !isfinite(j->nodes[v].number)) {
		snprintf(err, errlen, "%s.%s: a finite number is required", where, key);
		return -1;
	}
	*out = j->nodes[v].number;
	return 0;
}

static int32_t temp_q(double c, unsigned q, uint32_t *sat)
{
	return mpcal_fx_sat32(
	    mpcal_fx_from_double((c - ADIS_TEMP_C_AT_ZERO) / ADIS_TEMP_C_PER_LSB, q, sat), sat);
}

/* The triad's "temperature" block: the polynomial in the triad's units converted
 * to sample units per temperature LSB, the range widened by the margin. */
static int parse_temperature(const struct adisd_json *j, int32_t temp, const char *where, bool gyro,
                             int ui, const double s[3], struct adisd_calib_triad *nt, char *err,
                             size_t errlen)
{
	char w3[64];
	double t0, kb[3], ks[3], kb2[3] = {0, 0, 0}, ks2[3] = {0, 0, 0}, range[2] = {0, 0};
	double margin = MPCAL_CALIB_DEFAULT_MARGIN_C;
	snprintf(w3, sizeof(w3), "%s.temperature", where);
	if (j->nodes[temp].type != ADISD_JSON_OBJECT) {
		snprintf(err, errlen, "%s: an object is required", w3);
		return -1;
	}
	if (get_num(j, temp, "reference_c", &t0, w3, err, errlen) ||
	    get_vec(j, temp, "bias_tempco", kb, w3, err, errlen) ||
	    get_vec(j, temp, "scale_tempco", ks, w3, err, errlen) ||
	    mpcal_calib_check_temperature(gyro, ui, t0, kb, ks, where, err, errlen))
		return -1;
	const int32_t model = adisd_json_get(j, temp, "model");
	const bool quadratic = adisd_json_str_eq(j, model, "quadratic");
	if (model >= 0 && !quadratic && !adisd_json_str_eq(j, model, "linear")) {
		snprintf(err, errlen, "%s.model: \"linear\" or \"quadratic\" required", w3);
		return -1;
	}
	const int32_t sensor = adisd_json_get(j, temp, "sensor");
	const bool mean = adisd_json_str_eq(j, sensor, "mean");
	if (sensor >= 0 && !mean && !adisd_json_str_eq(j, sensor, "axis")) {
		snprintf(err, errlen, "%s.sensor: \"mean\" or \"axis\" required", w3);
		return -1;
	}
	if (quadratic && (get_vec(j, temp, "bias_tempco2", kb2, w3, err, errlen) ||
	                  get_vec(j, temp, "scale_tempco2", ks2, w3, err, errlen)))
		return -1;
	const int32_t rg = adisd_json_get(j, temp, "range_c");
	if (rg >= 0 && (check_numbers(j, rg, 2, false) != 0)) {
		snprintf(err, errlen, "%s.range_c: [min, max] (2 numbers) required", w3);
		return -1;
	}
	if (rg >= 0)
		for (uint32_t i = 0; i < 2; i++)
			range[i] = j->nodes[adisd_json_at(j, rg, i)].number;
	if (adisd_json_get(j, temp, "margin_c") >= 0 &&
	    get_num(j, temp, "margin_c", &margin, w3, err, errlen))
		return -1;
	if (mpcal_calib_check_temperature2(gyro, ui, quadratic ? kb2 : NULL, ks2,
	                                   rg >= 0 ? range : NULL, margin, where, err, errlen))
		return -1;
	const double to_base = mpcal_calib_unit_to_base(gyro, ui);
	const double l = ADIS_TEMP_C_PER_LSB;
	uint32_t sat = 0;
	nt->temp = true;
	nt->temp_quadratic = quadratic;
	nt->temp_mean = mean;
	nt->t0_q8 = temp_q(t0, 8, &sat);
	/* no range: every temperature the sensor can report is in it */
	nt->tlo_q16 = rg >= 0 ? temp_q(range[0] - margin, 16, &sat) : INT32_MIN;
	nt->thi_q16 = rg >= 0 ? temp_q(range[1] + margin, 16, &sat) : INT32_MAX;
	for (int i = 0; i < 3; i++) {
		nt->kb_q12[i] =
		    mpcal_fx_sat32(mpcal_fx_from_double(kb[i] * to_base * 1e6 * l, 12, &sat), &sat);
		nt->ks_q36[i] =
		    mpcal_fx_sat32(mpcal_fx_from_double(ks[i] / (1 + s[i]) * l, 36, &sat), &sat);
		nt->kb2_q20[i] = mpcal_fx_sat32(
		    mpcal_fx_from_double(kb2[i] * to_base * 1e6 * l * l, 20, &sat), &sat);
		nt->ks2_q44[i] = mpcal_fx_sat32(
		    mpcal_fx_from_double(ks2[i] / (1 + s[i]) * l * l, 44, &sat), &sat);
	}
	if (sat) {
		snprintf(err, errlen, "%s: a coefficient does not fit its fixed-point format", w3);
		return -1;
	}
	return 0;
}

/* The file's input unit is converted to the sample unit's base (g or deg/s). */
static int parse_triad(const struct adisd_json *j, int32_t obj, const char *where, bool gyro,
                       int32_t units_per_lsb, struct adisd_calib_triad *t, char *err, size_t errlen)
{
	if (j->nodes[obj].type != ADISD_JSON_OBJECT) {
		snprintf(err, errlen, "%s: an object is required", where);
		return -1;
	}
	/* mpcal writes "eq10" for the accelerometer and "eq1" for the gyroscope: the
	 * paper's gyro model (eq. 1) in the same bias, scale and angle form, applied
	 * the same way; "eq10" is accepted for the gyroscope too. "bias-scale" is eq. 10
	 * with the three angles zero (what six faces determine), applied as eq. 10. */
	int32_t model = adisd_json_get(j, obj, "model");
	const bool bias_scale = adisd_json_str_eq(j, model, "bias-scale");
	if (!adisd_json_str_eq(j, model, "eq10") && !bias_scale &&
	    !(gyro && adisd_json_str_eq(j, model, "eq1"))) {
		snprintf(err, errlen, "%s.model: adisd applies only \"%s\"", where,
		         gyro ? "eq1\", \"eq10\" or \"bias-scale" : "eq10\" or \"bias-scale");
		return -1;
	}
	int32_t in = adisd_json_get(j, obj, "input_unit");
	int32_t outu = adisd_json_get(j, obj, "output_unit");
	int ui = -1;
	for (int i = 0; mpcal_calib_unit_name(gyro, i); i++)
		if (adisd_json_str_eq(j, in, mpcal_calib_unit_name(gyro, i)))
			ui = i;
	char got[32];
	if (ui < 0) {
		adisd_json_str_copy(j, in, got, sizeof(got));
		snprintf(err, errlen,
		         "%s.input_unit \"%s\": adisd applies this triad in \"%s\" or \"%s\"",
		         where, got, mpcal_calib_unit_name(gyro, 0),
		         mpcal_calib_unit_name(gyro, 1));
		return -1;
	}
	const char *unit = mpcal_calib_unit_name(gyro, ui);
	const double to_base = mpcal_calib_unit_to_base(gyro, ui);
	if (!adisd_json_str_eq(j, outu, unit)) {
		adisd_json_str_copy(j, outu, got, sizeof(got));
		snprintf(err, errlen, "%s.output_unit \"%s\" differs from input_unit \"%s\"", where,
		         got, unit);
		return -1;
	}
	double b[3], s[3], th[3];
	if (get_vec(j, obj, "bias", b, where, err, errlen) ||
	    get_vec(j, obj, "scale", s, where, err, errlen))
		return -1;
	int32_t mis = adisd_json_get(j, obj, "misalignment");
	if (mis < 0 || j->nodes[mis].type != ADISD_JSON_OBJECT) {
		snprintf(err, errlen, "%s.misalignment: an object {yz, zx, zy} is required", where);
		return -1;
	}
	char w2[64];
	snprintf(w2, sizeof(w2), "%s.misalignment", where);
	if (get_num(j, mis, "yz", &th[0], w2, err, errlen) ||
	    get_num(j, mis, "zx", &th[1], w2, err, errlen) ||
	    get_num(j, mis, "zy", &th[2], w2, err, errlen))
		return -1;
	if (bias_scale && (th[0] != 0.0 || th[1] != 0.0 || th[2] != 0.0)) {
		snprintf(err, errlen, "%s: yz, zx, zy must be 0 for the bias-scale model", w2);
		return -1;
	}
	if (check_uncertainty(j, obj, where, err, errlen))
		return -1;
	int32_t fit = adisd_json_get(j, obj, "fit");
	if (fit < 0 || j->nodes[fit].type != ADISD_JSON_OBJECT) {
		snprintf(err, errlen,
		         "%s.fit: an object {poses, iterations, rms_residual, gravity, "
		         "converged} is required",
		         where);
		return -1;
	}
	char wf[64];
	snprintf(wf, sizeof(wf), "%s.fit", where);
	double poses, iterations, rms, gravity;
	if (get_num(j, fit, "poses", &poses, wf, err, errlen) ||
	    get_num(j, fit, "iterations", &iterations, wf, err, errlen) ||
	    get_num(j, fit, "rms_residual", &rms, wf, err, errlen) ||
	    get_num(j, fit, "gravity", &gravity, wf, err, errlen))
		return -1;
	if (poses != floor(poses) || poses < 0 || iterations != floor(iterations) ||
	    iterations < 0) {
		snprintf(err, errlen, "%s.poses and iterations: whole numbers required", wf);
		return -1;
	}
	int32_t conv = adisd_json_get(j, fit, "converged");
	if (conv < 0 || j->nodes[conv].type != ADISD_JSON_TRUE) {
		snprintf(err, errlen, "%s.converged is not true: refusing an unconverged fit", wf);
		return -1;
	}
	if (mpcal_calib_check_triad(gyro, ui, b, s, th, where, err, errlen))
		return -1;
	for (int i = 0; i < 3; i++)
		b[i] *= to_base;
	struct adisd_calib_triad nt;
	triad_nominal(&nt, units_per_lsb);
	nt.calibrated = true;
	double mi[3][3];
	mpcal_eq10_inverse_matrix(s, th, mi);
	uint32_t sat = 0;
	/* Inside the grammar's ranges |M^-1| < 2 (diagonal 1/(1+s) < 2, off-diagonal
	 * at most 1.12), which Q30 holds; only rounding reaches 2^31, for s within
	 * 2^-33 of -0.5, and is clamped by one LSB (2^-30, far below a count). */
	uint32_t rounding_only = 0;
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++)
			nt.minv_q30[r][c] = mpcal_fx_sat32(mpcal_fx_from_double(mi[r][c], 30, &sat),
			                                   &rounding_only);
	for (int i = 0; i < 3; i++) {
		nt.bias_units[i] = mpcal_fx_from_double(b[i] * 1e6, 0, &sat);
		nt.bias[i] = b[i];
		nt.scale[i] = s[i];
		nt.misalign[i] = th[i];
	}
	int32_t temp = adisd_json_get(j, obj, "temperature");
	if (temp >= 0 && parse_temperature(j, temp, where, gyro, ui, s, &nt, err, errlen))
		return -1;
	if (sat) {
		snprintf(err, errlen, "%s: a coefficient does not fit its fixed-point format",
		         where);
		return -1;
	}
	*t = nt;
	return 0;
}

/* The gyroscope's optional version-2 blocks "cross_axis" {xy, xz, yz} and
 * "g_sensitivity" {per_g: 3 rows of 3}: the full K^-1 and G of the gyro frame. */
static int parse_gyro_frame(const struct adisd_json *j, int32_t obj,
                            const struct adisd_calib_triad *t, struct adisd_calib_gyro_frame *f,
                            char *err, size_t errlen)
{
	memset(f, 0, sizeof(*f));
	const int32_t ca = adisd_json_get(j, obj, "cross_axis");
	const int32_t gs = adisd_json_get(j, obj, "g_sensitivity");
	if (ca < 0 && gs < 0)
		return 0;
	if (ca >= 0) {
		if (j->nodes[ca].type != ADISD_JSON_OBJECT ||
		    get_num(j, ca, "xy", &f->cross[0], "gyroscope.cross_axis", err, errlen) ||
		    get_num(j, ca, "xz", &f->cross[1], "gyroscope.cross_axis", err, errlen) ||
		    get_num(j, ca, "yz", &f->cross[2], "gyroscope.cross_axis", err, errlen)) {
			if (j->nodes[ca].type != ADISD_JSON_OBJECT)
				snprintf(err, errlen,
				         "gyroscope.cross_axis: an object {xy, xz, yz} "
				         "is required");
			return -1;
		}
		for (int i = 0; i < 3; i++)
			if (!(fabs(f->cross[i]) <= MPCAL_CALIB_MAX_ABS_ANGLE)) {
				snprintf(err, errlen,
				         "gyroscope.cross_axis: |%s| <= %g rad required",
				         i == 0   ? "xy"
				         : i == 1 ? "xz"
				                  : "yz",
				         MPCAL_CALIB_MAX_ABS_ANGLE);
				return -1;
			}
	}
	/* the triad's unit: G per g is converted to deg/s per g as the bias is */
	const int32_t in = adisd_json_get(j, obj, "input_unit");
	double to_base = 1.0;
	for (int i = 0; mpcal_calib_unit_name(true, i); i++)
		if (adisd_json_str_eq(j, in, mpcal_calib_unit_name(true, i)))
			to_base = mpcal_calib_unit_to_base(true, i);
	uint32_t sat = 0;
	if (gs >= 0) {
		const int32_t m = adisd_json_get(j, gs, "per_g");
		bool ok = j->nodes[gs].type == ADISD_JSON_OBJECT && m >= 0 &&
		          j->nodes[m].type == ADISD_JSON_ARRAY && j->nodes[m].n_children == 3;
		for (uint32_t r = 0; ok && r < 3; r++) {
			const int32_t row = adisd_json_at(j, m, r);
			ok =
			    j->nodes[row].type == ADISD_JSON_ARRAY && j->nodes[row].n_children == 3;
			for (uint32_t c = 0; ok && c < 3; c++) {
				const int32_t v = adisd_json_at(j, row, c);
				const double g = j->nodes[v].type == ADISD_JSON_NUMBER
				                     ? j->nodes[v].number * to_base
				                     : NAN;
				ok = fabs(g) <= MPCAL_CALIB_MAX_ABS_G_SENS_DPS_PER_G;
				if (ok)
					f->g_q26[r][c] =
					    mpcal_fx_sat32(mpcal_fx_from_double(g, 26, &sat), &sat);
			}
		}
		if (!ok) {
			snprintf(
			    err, errlen,
			    "gyroscope.g_sensitivity.per_g: 3 rows of 3 numbers within %g deg/s "
			    "per g required",
			    MPCAL_CALIB_MAX_ABS_G_SENS_DPS_PER_G);
			return -1;
		}
		f->g_sens = true;
	}
	/* K = eq. 1's M with the upper triangle; its inverse by the adjugate */
	const double *s = t->scale, *th = t->misalign, *u = f->cross;
	const double k[3][3] = {
	    {1 + s[0], u[0], u[1]}, {-th[0], 1 + s[1], u[2]}, {th[1], -th[2], 1 + s[2]}};
	const double det = k[0][0] * (k[1][1] * k[2][2] - k[1][2] * k[2][1]) -
	                   k[0][1] * (k[1][0] * k[2][2] - k[1][2] * k[2][0]) +
	                   k[0][2] * (k[1][0] * k[2][1] - k[1][1] * k[2][0]);
	if (!(fabs(det) > 0.05)) {
		snprintf(err, errlen, "gyroscope: K with cross_axis is near singular (det %g)",
		         det);
		return -1;
	}
	for (int r = 0; r < 3; r++)
		for (int c = 0; c < 3; c++) {
			/* adjugate: the cofactor of (c, r) */
			const int r1 = (c + 1) % 3, r2 = (c + 2) % 3, c1 = (r + 1) % 3,
			          c2 = (r + 2) % 3;
			const double v = (k[r1][c1] * k[r2][c2] - k[r1][c2] * k[r2][c1]) / det;
			f->kinv_q30[r][c] = mpcal_fx_sat32(mpcal_fx_from_double(v, 30, &sat), &sat);
		}
	if (sat) {
		snprintf(
		    err, errlen,
		    "gyroscope: K^-1 or G with cross_axis does not fit its fixed-point format");
		return -1;
	}
	f->full = true;
	return 0;
}

/* A triad's temperature this sample: dT (Q8 temperature LSB) and dT^2 (Q8 LSB^2) per
 * axis. dT is at most the 12-bit word's span plus the reference, |dT| < 2^19.7, so
 * dT^2 < 2^31.4 after its shift. */
struct temp_dt {
	int32_t dt[3];
	int64_t dt2[3];
};

/* The temperature terms' share of b_j, kb dT + kb2 dT^2, in sample units: the products
 * stay below 2^52 (|kb_q12| < 2^29.2, |kb2_q20| < 2^28 by the grammar's limits), so
 * the cheap rounding shift applies. */
static int64_t temp_bias(const struct adisd_calib_triad *t, int j, const struct temp_dt *x)
{
	int64_t b = (int64_t)t->kb_q12[j] * x->dt[j]; /* Q20 */
	if (t->temp_quadratic)
		b += mpcal_fx_rshift_round62((int64_t)t->kb2_q20[j] * x->dt2[j], 8);
	return mpcal_fx_rshift_round62(b, 20);
}

/* The relative scale term of output axis i, (ks dT + ks2 dT^2)/(1+s) in Q24
 * (|ks_q36 dT| < 2^51, |ks2_q44 dT^2| < 2^61), held within +-32 (far beyond any
 * plausible file) so that its product with a Q30 matrix entry stays below 2^60. */
static int64_t temp_scale_q24(const struct adisd_calib_triad *t, int i, const struct temp_dt *x,
                              uint32_t *sat)
{
	int64_t e = (int64_t)t->ks_q36[i] * x->dt[i]; /* Q44 */
	if (t->temp_quadratic)
		e += mpcal_fx_rshift_round62((int64_t)t->ks2_q44[i] * x->dt2[i], 8);
	return mpcal_fx_clamp64(mpcal_fx_rshift_round62(e, 20), -(INT64_C(1) << 29),
	                        INT64_C(1) << 29, sat);
}

/* b(T) and the matrix with its rows scaled by 1 - e_i: m is the triad's M^-1 or the
 * gyro frame's K^-1, m_now what the samples get. b(T) is held within the grammar's
 * bias limit (bias_limit, sample units) as b is at load time, and each entry within
 * int32 as the Q30 matrix is: the bounds of the per-sample products are those of the
 * calibration without temperature terms. */
static void temp_terms(struct adisd_calib_triad *t, const struct temp_dt *x, int64_t bias_limit,
                       const int32_t m[3][3], int32_t m_now[3][3], uint32_t *sat)
{
	for (int j = 0; j < 3; j++)
		t->bias_now[j] = mpcal_fx_clamp64(t->bias_units[j] + temp_bias(t, j, x),
		                                  -bias_limit, bias_limit, sat);
	for (int i = 0; i < 3; i++) {
		const int64_t e = temp_scale_q24(t, i, x, sat);
		for (int k = 0; k < 3; k++)
			m_now[i][k] = mpcal_fx_sat32(
			    m[i][k] - mpcal_fx_rshift_round62((int64_t)m[i][k] * e, 24), sat);
	}
}

/* |raw * units_per_lsb| < 2^30 and |b| <= 300 deg/s as for the triad, |G f| <= 10 deg/s
 * per g times 10 g = 1e8 < 2^27 units, so |d| < 1.13 * 2^30; |K^-1| < 2 in Q30: a
 * row sum stays below 2^62.8 and the rounding shift cannot overflow. */
static void apply_gyro_frame(const struct adisd_calib_triad *t,
                             const struct adisd_calib_gyro_frame *f, const uint16_t *raw3,
                             const int32_t accel[3], int32_t out[3], uint32_t *sat)
{
	int64_t d[3];
	for (int j = 0; j < 3; j++) {
		d[j] = (int64_t)mpcal_raw14(raw3[j]) * t->units_per_lsb - t->bias_now[j];
		if (f->g_sens)
			d[j] -= mpcal_fx_rshift_round62((int64_t)f->g_q26[j][0] * accel[0] +
			                                    (int64_t)f->g_q26[j][1] * accel[1] +
			                                    (int64_t)f->g_q26[j][2] * accel[2],
			                                26);
	}
	for (int i = 0; i < 3; i++)
		out[i] = mpcal_fx_sat32(
		    mpcal_fx_rshift_round62((int64_t)f->kinv_now_q30[i][0] * d[0] +
		                                (int64_t)f->kinv_now_q30[i][1] * d[1] +
		                                (int64_t)f->kinv_now_q30[i][2] * d[2],
		                            30),
		    sat);
}

int adisd_calib_parse(const char *text, size_t len, const char *name, int32_t gyro_units_per_lsb,
                      struct adisd_calib *c, char *err, size_t errlen)
{
	static struct adisd_json j; /* 40 KiB: not on the stack; start-up/SIGHUP only */
	char jerr[128];
	if (len >= MPCAL_CALIB_MAX_FILE_BYTES) {
		snprintf(err, errlen, "%s: %zu bytes, a calibration file is shorter than %d", name,
		         len, MPCAL_CALIB_MAX_FILE_BYTES);
		return -EFBIG;
	}
	if (adisd_json_parse(&j, text, len, jerr, sizeof(jerr)) < 0) {
		snprintf(err, errlen, "%s: %s", name, jerr);
		return -EINVAL;
	}
	int32_t root = 0;
	char msg[200];
	if (j.nodes[root].type != ADISD_JSON_OBJECT) {
		snprintf(err, errlen, "%s: the top level must be an object", name);
		return -EINVAL;
	}
	if (!adisd_json_str_eq(&j, adisd_json_get(&j, root, "format"), "mpcal-calibration")) {
		snprintf(err, errlen, "%s: \"format\" must be \"mpcal-calibration\"", name);
		return -EINVAL;
	}
	int32_t ver = adisd_json_get(&j, root, "version");
	if (ver < 0 || j.nodes[ver].type != ADISD_JSON_NUMBER ||
	    (j.nodes[ver].number != 1.0 && j.nodes[ver].number != 2.0)) {
		snprintf(err, errlen,
		         "%s: \"version\" must be 1 or 2 (this adisd reads versions 1 and 2)",
		         name);
		return -EINVAL;
	}
	struct adisd_calib nc;
	adisd_calib_nominal(&nc, gyro_units_per_lsb);
	int32_t acc = adisd_json_get(&j, root, "accelerometer");
	int32_t gyr = adisd_json_get(&j, root, "gyroscope");
	if (acc < 0 && gyr < 0) {
		snprintf(err, errlen, "%s: neither \"accelerometer\" nor \"gyroscope\" is present",
		         name);
		return -EINVAL;
	}
	if (adisd_json_get(&j, root, "created") < 0 ||
	    j.nodes[adisd_json_get(&j, root, "created")].type != ADISD_JSON_STRING) {
		snprintf(err, errlen, "%s: \"created\" (an ISO-8601 time string) is required",
		         name);
		return -EINVAL;
	}
	if (adisd_json_get(&j, root, "sensor") < 0 ||
	    j.nodes[adisd_json_get(&j, root, "sensor")].type != ADISD_JSON_OBJECT) {
		snprintf(err, errlen, "%s: \"sensor\" (an object) is required", name);
		return -EINVAL;
	}
	if (acc >= 0 && parse_triad(&j, acc, "accelerometer", false, MPCAL_ACCEL_UNITS_PER_LSB,
	                            &nc.accel, msg, sizeof(msg)) < 0) {
		snprintf(err, errlen, "%s: %s", name, msg);
		return -EINVAL;
	}
	if (gyr >= 0 && parse_triad(&j, gyr, "gyroscope", true, gyro_units_per_lsb, &nc.gyro, msg,
	                            sizeof(msg)) < 0) {
		snprintf(err, errlen, "%s: %s", name, msg);
		return -EINVAL;
	}
	if (gyr >= 0 && parse_gyro_frame(&j, gyr, &nc.gyro, &nc.gyro_frame, msg, sizeof(msg)) < 0) {
		snprintf(err, errlen, "%s: %s", name, msg);
		return -EINVAL;
	}
	if (check_noise(&j, root, msg, sizeof(msg)) < 0) {
		snprintf(err, errlen, "%s: %s", name, msg);
		return -EINVAL;
	}
	char created[40];
	adisd_json_str_copy(&j, adisd_json_get(&j, root, "created"), created, sizeof(created));
	snprintf(nc.id, sizeof(nc.id), "%s/%08x", created[0] ? created : "undated",
	         (unsigned)mpcal_crc32(text, len));
	start_terms(&nc);
	*c = nc;
	return 0;
}

int adisd_calib_load(const char *path, int32_t gyro_units_per_lsb, struct adisd_calib *c, char *err,
                     size_t errlen)
{
	static char buf[MPCAL_CALIB_MAX_FILE_BYTES];
	char why[96];
	/* never blocks: a FIFO here would stop start-up, and on SIGHUP the sample loop */
	int fd = mpcal_open_user_file(path, false, why, sizeof why);
	if (fd < 0) {
		int e = errno;
		snprintf(err, errlen, "cannot open calibration %s: %s", path, why);
		return -e;
	}
	size_t n = 0;
	for (;;) {
		ssize_t r = read(fd, buf + n, sizeof(buf) - n);
		if (r < 0) {
			if (errno == EINTR)
				continue;
			int e = errno;
			close(fd);
			snprintf(err, errlen, "cannot read calibration %s: %s", path, strerror(e));
			return -e;
		}
		if (r == 0)
			break;
		n += (size_t)r;
		if (n == sizeof(buf)) {
			close(fd);
			snprintf(err, errlen, "calibration %s is %d bytes or larger", path,
			         MPCAL_CALIB_MAX_FILE_BYTES);
			return -EFBIG;
		}
	}
	close(fd);
	if (n == 0) {
		snprintf(err, errlen, "calibration %s is empty", path);
		return -EINVAL;
	}
	return adisd_calib_parse(buf, n, path, gyro_units_per_lsb, c, err, errlen);
}

/* |d| < 2^30 (14-bit count times at most 73260 units, bias below 300 deg/s or
 * 5 g by the load limits, with the temperature terms too) and |Minv| < 2^31 in Q30,
 * so a row sum stays below 2^62.6: the cheap rounding shift by 30 cannot overflow
 * (it needs v + 2^29 < 2^63). */
static inline void apply_triad(const struct adisd_calib_triad *t, const uint16_t *raw3,
                               int32_t out[3], uint32_t *sat)
{
	int64_t d[3];
	for (int j = 0; j < 3; j++)
		d[j] = (int64_t)mpcal_raw14(raw3[j]) * t->units_per_lsb - t->bias_now[j];
	const int32_t(*m)[3] = t->minv_now_q30;
	out[0] = mpcal_fx_sat32(mpcal_fx_rshift_round62((int64_t)m[0][0] * d[0], 30), sat);
	out[1] = mpcal_fx_sat32(
	    mpcal_fx_rshift_round62((int64_t)m[1][0] * d[0] + (int64_t)m[1][1] * d[1], 30), sat);
	out[2] = mpcal_fx_sat32(
	    mpcal_fx_rshift_round62(
	        (int64_t)m[2][0] * d[0] + (int64_t)m[2][1] * d[1] + (int64_t)m[2][2] * d[2], 30),
	    sat);
}

/* The triad's dT per axis from the filtered temperatures (Q16 LSB; mean: their mean):
 * each axis its own sensor or all the mean, clamped to the range widened by the
 * margin; true when the temperature was outside it. */
static bool triad_dt(const struct adisd_calib_triad *t, const int32_t temp_q16[3], int32_t mean,
                     struct temp_dt *x)
{
	bool out = false;
	for (int j = 0; j < 3; j++) {
		int32_t v = t->temp_mean ? mean : temp_q16[j];
		if (v < t->tlo_q16 || v > t->thi_q16) {
			out = true;
			v = v < t->tlo_q16 ? t->tlo_q16 : t->thi_q16;
		}
		x->dt[j] = (int32_t)mpcal_fx_rshift_round62(v, 8) - t->t0_q8;
		if (t->temp_quadratic)
			x->dt2[j] = mpcal_fx_rshift_round62((int64_t)x->dt[j] * x->dt[j], 8);
	}
	return out;
}

/* The temperature terms of both triads from the filtered temperatures. */
static void evaluate_temperature(struct adisd_calib *c)
{
	const int32_t mean =
	    (int32_t)(((int64_t)c->temp_q16[0] + c->temp_q16[1] + c->temp_q16[2]) / 3);
	uint32_t sat = 0;
	bool out = false;
	struct temp_dt x;
	if (c->accel.temp) {
		out |= triad_dt(&c->accel, c->temp_q16, mean, &x);
		temp_terms(&c->accel, &x, (int64_t)(MPCAL_CALIB_MAX_ABS_BIAS_G * 1e6),
		           c->accel.minv_q30, c->accel.minv_now_q30, &sat);
	}
	if (c->gyro.temp) {
		/* the matrix the gyro samples get: the frame's K^-1 or the triad's M^-1 */
		struct adisd_calib_gyro_frame *f = &c->gyro_frame;
		out |= triad_dt(&c->gyro, c->temp_q16, mean, &x);
		temp_terms(&c->gyro, &x, (int64_t)(MPCAL_CALIB_MAX_ABS_BIAS_DPS * 1e6),
		           f->full ? f->kinv_q30 : c->gyro.minv_q30,
		           f->full ? f->kinv_now_q30 : c->gyro.minv_now_q30, &sat);
	}
	c->temp_out = out;
	c->temp_sat = sat;
}

void adisd_calib_apply(struct adisd_calib *c, struct mpcal_sample *s, uint32_t *sat)
{
	uint32_t before = *sat;
	const uint32_t temps = MPCAL_P_RAW(MPCAL_RAW_TEMP_X) | MPCAL_P_RAW(MPCAL_RAW_TEMP_Y) |
	                       MPCAL_P_RAW(MPCAL_RAW_TEMP_Z);
	const bool temp_ok = (s->present & temps) == temps;
	/* a first-order low-pass per sensor: the words step by 0.145 C and carry the
	 * read-out noise, which the polynomial would put into every sample */
	if (temp_ok)
		for (int k = 0; k < 3; k++) {
			const int32_t x = mpcal_raw12s(s->raw[MPCAL_RAW_TEMP_X + k]) * 65536;
			c->temp_q16[k] =
			    c->temp_primed ? c->temp_q16[k] + (x - c->temp_q16[k]) / 64 : x;
		}
	c->temp_primed |= temp_ok;
	const bool live = (c->accel.temp || c->gyro.temp) && c->temp_primed;
	if (live) {
		if (c->temp_countdown == 0) {
			evaluate_temperature(c);
			c->temp_countdown = ADISD_CALIB_TEMP_EVERY;
		}
		c->temp_countdown--;
		if (c->temp_sat)
			*sat = *sat > UINT32_MAX - c->temp_sat ? UINT32_MAX : *sat + c->temp_sat;
	}
	apply_triad(&c->accel, &s->raw[MPCAL_RAW_ACCEL_X], s->accel, sat);
	if (c->gyro_frame.full)
		apply_gyro_frame(&c->gyro, &c->gyro_frame, &s->raw[MPCAL_RAW_GYRO_X], s->accel,
		                 s->gyro, sat);
	else
		apply_triad(&c->gyro, &s->raw[MPCAL_RAW_GYRO_X], s->gyro, sat);
	s->present |= MPCAL_P_ACCEL | MPCAL_P_GYRO;
	if (c->accel.calibrated)
		s->flags |= MPCAL_SF_ACCEL_CAL;
	if (c->gyro.calibrated)
		s->flags |= MPCAL_SF_GYRO_CAL;
	if (live)
		s->flags |= MPCAL_SF_TEMP_COMP;
	if (live && c->temp_out)
		s->flags |= MPCAL_SF_TEMP_RANGE;
	if (*sat != before)
		s->flags |= MPCAL_SF_CAL_SAT;
}
