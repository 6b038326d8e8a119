/* Scenario files: parsing, the default unit, the fixture kinematics and the
 * unit's forward model (eq. 1, 2 and 10 of Artese & Trecroci). */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "emu_internal.h"
#include "mpcal/calib_model.h"
#include "mpcal/physics.h"

#define MAX_TOKENS 24

/* --- rotations */

void emu_matmul(const double a[3][3], const double b[3][3], double out[3][3])
{
	double t[3][3];
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			t[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
	memcpy(out, t, sizeof t);
}

/* R = Rz(yaw) Ry(pitch) Rx(roll): body to ENU, so at 0/0/0 the body z axis is up. */
void emu_rpy_to_r(const double rpy_deg[3], double r[3][3])
{
	const double cr = cos(rpy_deg[0] * MPCAL_DEG2RAD), sr = sin(rpy_deg[0] * MPCAL_DEG2RAD);
	const double cp = cos(rpy_deg[1] * MPCAL_DEG2RAD), sp = sin(rpy_deg[1] * MPCAL_DEG2RAD);
	const double cy = cos(rpy_deg[2] * MPCAL_DEG2RAD), sy = sin(rpy_deg[2] * MPCAL_DEG2RAD);
	r[0][0] = cy * cp;
	r[0][1] = cy * sp * sr - sy * cr;
	r[0][2] = cy * sp * cr + sy * sr;
	r[1][0] = sy * cp;
	r[1][1] = sy * sp * sr + cy * cr;
	r[1][2] = sy * sp * cr - cy * sr;
	r[2][0] = -sp;
	r[2][1] = cp * sr;
	r[2][2] = cp * cr;
}

void emu_r_to_rpy(const double r[3][3], double rpy_deg[3])
{
	double sp = -r[2][0];
	if (sp > 1.0)
		sp = 1.0;
	if (sp < -1.0)
		sp = -1.0;
	rpy_deg[1] = asin(sp) / MPCAL_DEG2RAD;
	rpy_deg[0] = atan2(r[2][1], r[2][2]) / MPCAL_DEG2RAD;
	rpy_deg[2] = atan2(r[1][0], r[0][0]) / MPCAL_DEG2RAD;
}

void emu_axis_angle_r(const double u[3], double angle, double r[3][3])
{
	const double c = cos(angle), s = sin(angle), v = 1.0 - c;
	r[0][0] = c + u[0] * u[0] * v;
	r[0][1] = u[0] * u[1] * v - u[2] * s;
	r[0][2] = u[0] * u[2] * v + u[1] * s;
	r[1][0] = u[1] * u[0] * v + u[2] * s;
	r[1][1] = c + u[1] * u[1] * v;
	r[1][2] = u[1] * u[2] * v - u[0] * s;
	r[2][0] = u[2] * u[0] * v - u[1] * s;
	r[2][1] = u[2] * u[1] * v + u[0] * s;
	r[2][2] = c + u[2] * u[2] * v;
}

/* Rotation vector of a rotation matrix (axis * angle), angle in [0, pi]. */
static void r_to_axis_angle(const double r[3][3], double axis[3], double *angle)
{
	double c = 0.5 * (r[0][0] + r[1][1] + r[2][2] - 1.0);
	if (c > 1.0)
		c = 1.0;
	if (c < -1.0)
		c = -1.0;
	double x = r[2][1] - r[1][2], y = r[0][2] - r[2][0], z = r[1][0] - r[0][1];
	double n = sqrt(x * x + y * y + z * z);
	/* |antisymmetric part| = 2 sin(a): atan2 is accurate near 0 and near pi */
	const double a = atan2(0.5 * n, c);
	if (a > 3.0) {
		/* near pi the antisymmetric part vanishes: use the symmetric part,
		 * R_ii = c + (1 - c) u_i^2 and R_ij + R_ji = 2 (1 - c) u_i u_j */
		const double v = 1.0 - c;
		double xx = sqrt(fmax(0.0, (r[0][0] - c) / v));
		double yy = sqrt(fmax(0.0, (r[1][1] - c) / v));
		double zz = sqrt(fmax(0.0, (r[2][2] - c) / v));
		if (xx >= yy && xx >= zz) {
			yy = copysign(yy, r[0][1] + r[1][0]);
			zz = copysign(zz, r[0][2] + r[2][0]);
		} else if (yy >= zz) {
			xx = copysign(xx, r[0][1] + r[1][0]);
			zz = copysign(zz, r[1][2] + r[2][1]);
		} else {
			xx = copysign(xx, r[0][2] + r[2][0]);
			yy = copysign(yy, r[1][2] + r[2][1]);
		}
		/* keep the sign consistent with the antisymmetric part where it exists */
		if (n > 1e-9 && xx * x + yy * y + zz * z < 0) {
			xx = -xx;
			yy = -yy;
			zz = -zz;
		}
		x = xx;
		y = yy;
		z = zz;
		n = sqrt(x * x + y * y + z * z);
	}
	if (n < 1e-15) {
		axis[0] = 0;
		axis[1] = 0;
		axis[2] = 1;
		*angle = 0;
		return;
	}
	axis[0] = x / n;
	axis[1] = y / n;
	axis[2] = z / n;
	*angle = a;
}

/* --- defaults */

void adis_emu_scenario_defaults(struct adis_emu_scenario *sc)
{
	memset(sc, 0, sizeof *sc);
	sc->version = 1;
	snprintf(sc->name, sizeof sc->name, "default");
	/* Rende (University of Calabria), where the paper's unit was calibrated */
	sc->latitude_deg = 39.36;
	sc->height_m = 200.0;
	sc->gravity_mps2 = mpcal_normal_gravity(sc->latitude_deg, sc->height_m);
	/* Table 1 of the paper */
	const double ab[3] = {0.012133, 0.023295, -0.03593};
	const double as[3] = {0.00775, 0.008838, 0.008041};
	const double am[3] = {-0.00086, 0.01142, -0.00049};
	memcpy(sc->accel.bias, ab, sizeof ab);
	memcpy(sc->accel.scale, as, sizeof as);
	memcpy(sc->accel.misalign, am, sizeof am);
	/* The data sheet gives no initial gyro bias or scale error: plausible values of
	 * a factory-calibrated part, misalignment within the +-0.05 deg of [DS Table 1]. */
	const double gb[3] = {0.35, -0.52, 0.18};
	const double gs[3] = {0.004, -0.003, 0.006};
	const double gm[3] = {0.0005, -0.0007, 0.0004};
	memcpy(sc->gyro.bias, gb, sizeof gb);
	memcpy(sc->gyro.scale, gs, sizeof gs);
	memcpy(sc->gyro.misalign, gm, sizeof gm);
	/* [DS] gives 0.05 deg/s/g with compensation on; assume 4x that without. */
	for (int i = 0; i < 3; i++)
		sc->gyro_g_sens[i][i] = 4.0 * ADIS_GYRO_G_SENSITIVITY_DPS_PER_G;
	sc->gyro_g_comp_residual = 0.25;
	sc->accel_noise.density = ADIS_ACCEL_NOISE_DENSITY_G_RTHZ;
	sc->accel_noise.bias_instability = ADIS_ACCEL_BIAS_STABILITY_G;
	sc->accel_noise.bias_tau_s = 100.0;
	sc->gyro_noise.density = ADIS_GYRO_NOISE_DENSITY_DPS_RTHZ;
	sc->gyro_noise.bias_instability = ADIS_GYRO_BIAS_STABILITY_DPS;
	sc->gyro_noise.bias_tau_s = 100.0;
	sc->supply_v = 5.0;
	sc->supply_noise_v = 0.002;
	sc->aux_adc_v = 0.0;
	sc->n_ambient = 1;
	sc->ambient_t_s[0] = 0.0;
	sc->ambient_c[0] = 22.0;
	sc->temp_axis_offset_c[0] = 0.0;
	sc->temp_axis_offset_c[1] = 1.2;
	sc->temp_axis_offset_c[2] = 2.0;
	sc->warmup_rise_c = 9.0;
	sc->warmup_tau_s = 30.0;
	sc->temp_noise_c = 0.05;
	sc->flash[ADIS_REG_SMPL_PRD / 2] = ADIS_SMPL_PRD_DEFAULT;
	sc->flash[ADIS_REG_SENS_AVG / 2] = ADIS_SENS_AVG_DEFAULT;
}

/* --- fixture script */

static struct adis_emu_segments *segs_new(void)
{
	struct adis_emu_segments *sg = calloc(1, sizeof *sg);
	if (!sg)
		return NULL;
	for (int i = 0; i < 3; i++)
		sg->cur[i][i] = 1.0;
	return sg;
}

static struct emu_seg *segs_push(struct adis_emu_segments *sg)
{
	if (sg->n == sg->cap) {
		int cap = sg->cap ? sg->cap * 2 : 64;
		struct emu_seg *s = realloc(sg->s, (size_t)cap * sizeof *s);
		if (!s)
			return NULL;
		sg->s = s;
		sg->cap = cap;
	}
	struct emu_seg *s = &sg->s[sg->n++];
	memset(s, 0, sizeof *s);
	s->t0 = sg->n > 1 ? sg->s[sg->n - 2].t1 : 0;
	memcpy(s->r0, sg->cur, sizeof s->r0);
	memcpy(s->r1, sg->cur, sizeof s->r1);
	memcpy(s->rpy_deg, sg->cur_rpy, sizeof s->rpy_deg);
	s->pose = -1;
	s->plate = -1;
	return s;
}

static uint64_t s_to_ns(double s)
{
	return (uint64_t)llround(s * 1e9);
}

/* minimum-jerk step h(s) = 10s^3 - 15s^4 + 6s^5, its derivative and integral */
static double mj(double s)
{
	return s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}
static double mj_d(double s)
{
	return 30.0 * s * s * (1.0 - s) * (1.0 - s);
}
static double mj_dd(double s)
{
	return 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s);
}
static double mj_int(double s)
{
	return s * s * s * s * (2.5 + s * (-3.0 + s));
}

/* Plate angle, rate and acceleration at tau seconds into the segment. */
static void plate_profile(const struct emu_seg *s, double tau, double *phi, double *dphi,
                          double *ddphi)
{
	const double total = (double)(s->t1 - s->t0) * 1e-9;
	const double rmp = s->ramp_s, w = s->rate;
	const double flat = total - 2.0 * rmp;
	if (rmp > 0 && tau < rmp) {
		const double u = tau / rmp;
		*phi = w * rmp * mj_int(u);
		*dphi = w * mj(u);
		*ddphi = w / rmp * mj_d(u);
	} else if (tau <= rmp + flat || rmp <= 0) {
		*phi = w * rmp * 0.5 + w * (tau - rmp);
		*dphi = w;
		*ddphi = 0;
	} else {
		double u = (tau - rmp - flat) / rmp;
		if (u > 1)
			u = 1;
		*phi = w * rmp * 0.5 + w * flat + w * rmp * (0.5 - mj_int(1.0 - u));
		*dphi = w * mj(1.0 - u);
		*ddphi = -w / rmp * mj_d(1.0 - u);
	}
}

void emu_fixture_eval(const struct adis_emu_segments *sg, uint64_t t, int *cursor, double r[3][3],
                      double w[3], double a[3], int *seg_index)
{
	int i = *cursor;
	if (!sg || sg->n == 0) {
		memset(r, 0, 9 * sizeof(double));
		r[0][0] = r[1][1] = r[2][2] = 1.0;
		w[0] = w[1] = w[2] = 0;
		a[0] = a[1] = a[2] = 0;
		*seg_index = -1;
		return;
	}
	if (i < 0 || i >= sg->n || sg->s[i].t0 > t)
		i = 0;
	while (i + 1 < sg->n && sg->s[i].t1 <= t)
		i++;
	*cursor = i;
	*seg_index = i;
	const struct emu_seg *s = &sg->s[i];
	if (t >= s->t1) {
		/* after the end of the script: stay where the last segment left off */
		memcpy(r, s->r1, 9 * sizeof(double));
		w[0] = w[1] = w[2] = 0;
		a[0] = a[1] = a[2] = 0;
		return;
	}
	const double tau = (double)(t - s->t0) * 1e-9;
	switch (s->kind) {
	case ADIS_EMU_SEG_REST:
		memcpy(r, s->r0, 9 * sizeof(double));
		w[0] = w[1] = w[2] = 0;
		a[0] = a[1] = a[2] = 0;
		return;
	case ADIS_EMU_SEG_MOVE: {
		const double T = (double)(s->t1 - s->t0) * 1e-9;
		const double u = tau / T;
		double rr[3][3];
		emu_axis_angle_r(s->axis, s->angle * mj(u), rr);
		emu_matmul(s->r0, rr, r);
		const double d = s->angle / T * mj_d(u), dd = s->angle / (T * T) * mj_dd(u);
		for (int k = 0; k < 3; k++) {
			w[k] = d * s->axis[k];
			a[k] = dd * s->axis[k];
		}
		return;
	}
	case ADIS_EMU_SEG_PLATE: {
		double phi, dphi, ddphi, rr[3][3];
		plate_profile(s, tau, &phi, &dphi, &ddphi);
		emu_axis_angle_r(s->axis, phi, rr);
		emu_matmul(rr, s->r0, r);
		/* body rate: R^T axis (unchanged by the rotation about that axis) */
		for (int k = 0; k < 3; k++) {
			const double ub = s->r0[0][k] * s->axis[0] + s->r0[1][k] * s->axis[1] +
			                  s->r0[2][k] * s->axis[2];
			w[k] = dphi * ub;
			a[k] = ddphi * ub;
		}
		return;
	}
	}
}

void emu_sensor_inputs(const struct adis_emu_scenario *sc, const double r[3][3], const double w[3],
                       const double a[3], double f_g[3], double w_dps[3])
{
	const double g = sc->gravity_mps2;
	const double *l = sc->lever_arm_m;
	/* w x (w x l) + a x l: the sensor point's acceleration relative to the fixture centre */
	const double wl[3] = {w[1] * l[2] - w[2] * l[1], w[2] * l[0] - w[0] * l[2],
	                      w[0] * l[1] - w[1] * l[0]};
	const double cen[3] = {w[1] * wl[2] - w[2] * wl[1], w[2] * wl[0] - w[0] * wl[2],
	                       w[0] * wl[1] - w[1] * wl[0]};
	const double tan_[3] = {a[1] * l[2] - a[2] * l[1], a[2] * l[0] - a[0] * l[2],
	                        a[0] * l[1] - a[1] * l[0]};
	const double phi = sc->latitude_deg * MPCAL_DEG2RAD;
	const double we_n[3] = {0.0, MPCAL_EARTH_RATE_RADPS * cos(phi),
	                        MPCAL_EARTH_RATE_RADPS * sin(phi)};
	for (int k = 0; k < 3; k++) {
		/* specific force = a - gravity; gravity is (0, 0, -g) in ENU */
		f_g[k] = (r[2][k] * g + cen[k] + tan_[k]) / MPCAL_STANDARD_GRAVITY_MPS2;
		const double we_b = r[0][k] * we_n[0] + r[1][k] * we_n[1] + r[2][k] * we_n[2];
		w_dps[k] = (w[k] + we_b) / MPCAL_DEG2RAD;
	}
}

double emu_ambient_c(const struct adis_emu_scenario *sc, double t_s, int *cursor)
{
	const int n = sc->n_ambient;
	if (n <= 0)
		return 25.0;
	if (n == 1 || t_s <= sc->ambient_t_s[0])
		return sc->ambient_c[0];
	if (t_s >= sc->ambient_t_s[n - 1])
		return sc->ambient_c[n - 1];
	int i = *cursor;
	if (i < 0 || i >= n - 1 || sc->ambient_t_s[i] > t_s)
		i = 0;
	while (i + 2 < n && sc->ambient_t_s[i + 1] <= t_s)
		i++;
	*cursor = i;
	const double u = (t_s - sc->ambient_t_s[i]) / (sc->ambient_t_s[i + 1] - sc->ambient_t_s[i]);
	return sc->ambient_c[i] + u * (sc->ambient_c[i + 1] - sc->ambient_c[i]);
}

void emu_temperatures(const struct adis_emu_scenario *sc, double t_s, int *cursor, double temp_c[3])
{
	const double amb = emu_ambient_c(sc, t_s, cursor);
	const double warm = sc->warmup_tau_s > 0
	                        ? sc->warmup_rise_c * (1.0 - exp(-t_s / sc->warmup_tau_s))
	                        : sc->warmup_rise_c;
	for (int k = 0; k < 3; k++)
		temp_c[k] = amb + sc->temp_axis_offset_c[k] + warm;
}

/* --- forward model */

void emu_triad_model(const struct adis_emu_triad_errors *p, const double x[3],
                     const double temp_c[3], double out[3])
{
	double s[3], dt[3];
	for (int k = 0; k < 3; k++) {
		dt[k] = temp_c[k] - ADIS_TEMP_C_AT_ZERO;
		s[k] = 1.0 + p->scale[k] + p->scale_tempco[k] * dt[k];
	}
	const double x0 = x[0], x1 = x[1], x2 = x[2];
	mpcal_eq10_times_m(s, p->misalign, x, out);
	out[0] += p->nonlinear[0] * x0 * x0 + p->bias[0] + p->bias_tempco[0] * dt[0];
	out[1] += p->nonlinear[1] * x1 * x1 + p->bias[1] + p->bias_tempco[1] * dt[1];
	out[2] += p->nonlinear[2] * x2 * x2 + p->bias[2] + p->bias_tempco[2] * dt[2];
}

static void triad_model(const struct adis_emu_triad_errors *p, const double x[3], double temp_c,
                        double out[3])
{
	const double t3[3] = {temp_c, temp_c, temp_c};
	emu_triad_model(p, x, t3, out);
}

void adis_emu_accel_model(const struct adis_emu_scenario *sc, const double f_g[3], double temp_c,
                          double out_g[3])
{
	triad_model(&sc->accel, f_g, temp_c, out_g);
}

void adis_emu_gyro_model(const struct adis_emu_scenario *sc, const double w_dps[3],
                         const double f_g[3], int g_comp, double temp_c, double out_dps[3])
{
	triad_model(&sc->gyro, w_dps, temp_c, out_dps);
	const double k = g_comp ? sc->gyro_g_comp_residual : 1.0;
	for (int i = 0; i < 3; i++)
		out_dps[i] += ADIS_GYRO_SUPPLY_DPS_PER_V * (sc->supply_v - ADIS_SUPPLY_NOMINAL_V) +
		              k * (sc->gyro_g_sens[i][0] * f_g[0] + sc->gyro_g_sens[i][1] * f_g[1] +
		                   sc->gyro_g_sens[i][2] * f_g[2]);
}

/* --- queries */

uint64_t adis_emu_scenario_duration_ns(const struct adis_emu_scenario *sc)
{
	if (!sc->seg || sc->seg->n == 0)
		return 0;
	return sc->seg->s[sc->seg->n - 1].t1;
}

int adis_emu_scenario_truth_at(const struct adis_emu_scenario *sc, uint64_t t_ns,
                               struct adis_emu_truth *out)
{
	double w[3], a[3];
	int cur = 0, seg = -1, tc = 0;
	static const struct adis_emu_segments empty;
	const struct adis_emu_segments *sg = sc->seg ? sc->seg : &empty;
	emu_fixture_eval(sg, t_ns, &cur, out->r_nb, w, a, &seg);
	emu_sensor_inputs(sc, out->r_nb, w, a, out->f_g, out->w_dps);
	emu_temperatures(sc, (double)t_ns * 1e-9, &tc, out->temp_c);
	out->segment = seg;
	out->kind = ADIS_EMU_SEG_REST;
	out->pose = -1;
	out->plate = -1;
	if (seg >= 0 && t_ns < sg->s[seg].t1) {
		const struct emu_seg *s = &sg->s[seg];
		out->kind = s->kind;
		out->pose = s->pose;
		if (s->kind == ADIS_EMU_SEG_PLATE) {
			const double tau = (double)(t_ns - s->t0) * 1e-9;
			const double total = (double)(s->t1 - s->t0) * 1e-9;
			if (tau >= s->ramp_s && tau <= total - s->ramp_s)
				out->plate = s->plate;
		}
	}
	return 0;
}

int adis_emu_scenario_pose_count(const struct adis_emu_scenario *sc)
{
	return sc->seg ? sc->seg->n_poses : 0;
}

int adis_emu_scenario_plate_count(const struct adis_emu_scenario *sc)
{
	return sc->seg ? sc->seg->n_plates : 0;
}

int adis_emu_scenario_pose_interval(const struct adis_emu_scenario *sc, int pose, uint64_t *t0,
                                    uint64_t *t1)
{
	if (!sc->seg)
		return -1;
	for (int i = 0; i < sc->seg->n; i++)
		if (sc->seg->s[i].pose == pose) {
			*t0 = sc->seg->s[i].t0;
			*t1 = sc->seg->s[i].t1;
			return 0;
		}
	return -1;
}

int adis_emu_scenario_plate_interval(const struct adis_emu_scenario *sc, int plate, uint64_t *t0,
                                     uint64_t *t1, double axis_nav[3], double *rate_dps)
{
	if (!sc->seg)
		return -1;
	for (int i = 0; i < sc->seg->n; i++) {
		const struct emu_seg *s = &sc->seg->s[i];
		if (s->kind == ADIS_EMU_SEG_PLATE && s->plate == plate) {
			*t0 = s->t0 + s_to_ns(s->ramp_s);
			*t1 = s->t1 - s_to_ns(s->ramp_s);
			memcpy(axis_nav, s->axis, 3 * sizeof(double));
			*rate_dps = s->rate / MPCAL_DEG2RAD;
			return 0;
		}
	}
	return -1;
}

void adis_emu_scenario_free(struct adis_emu_scenario *sc)
{
	if (!sc)
		return;
	if (sc->seg) {
		free(sc->seg->s);
		free(sc->seg);
	}
	free(sc);
}

/* --- parser */

struct parse {
	const char *file;
	int line;
	char *err;
	size_t errlen;
	struct adis_emu_scenario *sc;
	int have_version;
	int ambient_points; /* set by ambient_at */
	int gravity_override;
};

static int perr(struct parse *p, const char *fmt, ...)
{
	if (p->err && p->errlen) {
		int n = snprintf(p->err, p->errlen, "%s:%d: ", p->file, p->line);
		if (n >= 0 && (size_t)n < p->errlen) {
			va_list ap;
			va_start(ap, fmt);
			vsnprintf(p->err + n, p->errlen - (size_t)n, fmt, ap);
			va_end(ap);
		}
	}
	return -EINVAL;
}

static int num(struct parse *p, const char *tok, double *out)
{
	char *end;
	errno = 0;
	double v = strtod(tok, &end);
	if (end == tok || *end != '\0' || errno == ERANGE || !isfinite(v))
		return perr(p, "'%s' is not a number", tok);
	*out = v;
	return 0;
}

static int nums(struct parse *p, char **tok, int ntok, int first, int count, double *out)
{
	if (ntok - first != count)
		return perr(p, "'%s' takes %d numbers, got %d", tok[0], count, ntok - first);
	for (int i = 0; i < count; i++)
		if (num(p, tok[first + i], &out[i]))
			return -EINVAL;
	return 0;
}

static int parse_time(struct parse *p, const char *tok, uint64_t *out)
{
	double v = 0;
	if (num(p, tok, &v))
		return -EINVAL;
	if (v < 0 || v > 1e6)
		return perr(p, "time %s s out of range (0 .. 1e6 s)", tok);
	*out = s_to_ns(v);
	return 0;
}

static int parse_triad(struct parse *p, struct adis_emu_triad_errors *tr, struct adis_emu_noise *nz,
                       char **tok, int ntok, int is_gyro)
{
	if (ntok < 2)
		return perr(p, "'%s' needs a parameter name", tok[0]);
	const char *k = tok[1];
	double *dst = NULL;
	if (!strcmp(k, "bias"))
		dst = tr->bias;
	else if (!strcmp(k, "scale"))
		dst = tr->scale;
	else if (!strcmp(k, "misalign"))
		dst = tr->misalign;
	else if (!strcmp(k, "nonlinear"))
		dst = tr->nonlinear;
	else if (!strcmp(k, "bias_tempco"))
		dst = tr->bias_tempco;
	else if (!strcmp(k, "scale_tempco"))
		dst = tr->scale_tempco;
	if (dst)
		return nums(p, tok, ntok, 2, 3, dst);
	if (!strcmp(k, "density") || !strcmp(k, "random_walk")) {
		double v = 0;
		if (nums(p, tok, ntok, 2, 1, &v))
			return -EINVAL;
		if (v < 0)
			return perr(p, "%s must not be negative", k);
		if (k[0] == 'd')
			nz->density = v;
		else
			nz->random_walk = v;
		return 0;
	}
	if (!strcmp(k, "bias_instability")) {
		double v[2] = {0, 0};
		if (nums(p, tok, ntok, 2, 2, v))
			return -EINVAL;
		if (v[0] < 0 || v[1] <= 0)
			return perr(p, "bias_instability needs sigma >= 0 and tau > 0");
		nz->bias_instability = v[0];
		nz->bias_tau_s = v[1];
		return 0;
	}
	if (is_gyro && !strcmp(k, "g_sensitivity")) {
		struct adis_emu_scenario *sc = p->sc;
		if (ntok == 5) {
			double v[3] = {0, 0, 0};
			if (nums(p, tok, ntok, 2, 3, v))
				return -EINVAL;
			memset(sc->gyro_g_sens, 0, sizeof sc->gyro_g_sens);
			for (int i = 0; i < 3; i++)
				sc->gyro_g_sens[i][i] = v[i];
			return 0;
		}
		double v[9] = {0};
		if (ntok != 11)
			return perr(p, "g_sensitivity takes 3 (diagonal) or 9 (row-major) numbers");
		if (nums(p, tok, ntok, 2, 9, v))
			return -EINVAL;
		for (int i = 0; i < 9; i++)
			sc->gyro_g_sens[i / 3][i % 3] = v[i];
		return 0;
	}
	if (is_gyro && !strcmp(k, "g_comp_residual"))
		return nums(p, tok, ntok, 2, 1, &p->sc->gyro_g_comp_residual);
	return perr(p, "unknown %s parameter '%s'", tok[0], k);
}

static const struct {
	const char *name;
	uint8_t addr;
} reg_names[] = {
    {"ENDURANCE", ADIS_REG_ENDURANCE}, {"XGYRO_OFF", ADIS_REG_XGYRO_OFF},
    {"YGYRO_OFF", ADIS_REG_YGYRO_OFF}, {"ZGYRO_OFF", ADIS_REG_ZGYRO_OFF},
    {"XACCL_OFF", ADIS_REG_XACCL_OFF}, {"YACCL_OFF", ADIS_REG_YACCL_OFF},
    {"ZACCL_OFF", ADIS_REG_ZACCL_OFF}, {"ALM_MAG1", ADIS_REG_ALM_MAG1},
    {"ALM_MAG2", ADIS_REG_ALM_MAG2},   {"ALM_SMPL1", ADIS_REG_ALM_SMPL1},
    {"ALM_SMPL2", ADIS_REG_ALM_SMPL2}, {"ALM_CTRL", ADIS_REG_ALM_CTRL},
    {"MSC_CTRL", ADIS_REG_MSC_CTRL},   {"SMPL_PRD", ADIS_REG_SMPL_PRD},
    {"SENS_AVG", ADIS_REG_SENS_AVG},
};

static int parse_register(struct parse *p, char **tok, int ntok)
{
	if (ntok != 3)
		return perr(p, "'register' takes a name and a value");
	int addr = -1;
	for (size_t i = 0; i < sizeof reg_names / sizeof reg_names[0]; i++)
		if (!strcmp(tok[1], reg_names[i].name))
			addr = reg_names[i].addr;
	if (addr < 0)
		return perr(
		    p,
		    "'%s' is not a nonvolatile register (ENDURANCE, *_OFF, ALM_*, MSC_CTRL, "
		    "SMPL_PRD, SENS_AVG)",
		    tok[1]);
	char *end;
	errno = 0;
	unsigned long v = strtoul(tok[2], &end, 0);
	if (end == tok[2] || *end || errno || v > 0xFFFF)
		return perr(p, "register value '%s' is not a 16-bit number", tok[2]);
	if (addr == ADIS_REG_MSC_CTRL && (v & 0xFF00u))
		return perr(p, "only the lower byte of MSC_CTRL is nonvolatile");
	if (addr == ADIS_REG_SMPL_PRD && (v & ~ADIS_SMPL_PRD_SLOW_TB & ~ADIS_SMPL_PRD_NS_MASK))
		return perr(p, "SMPL_PRD has 8 bits");
	p->sc->flash[addr / 2] = (uint16_t)v;
	return 0;
}

static int parse_fault(struct parse *p, char **tok, int ntok)
{
	struct adis_emu_scenario *sc = p->sc;
	if (ntok < 4)
		return perr(p, "'fault' takes a kind, a start and an end time (s)");
	if (sc->n_faults >= ADIS_EMU_MAX_FAULTS)
		return perr(p, "too many faults (at most %d)", ADIS_EMU_MAX_FAULTS);
	struct adis_emu_fault f;
	memset(&f, 0, sizeof f);
	if (parse_time(p, tok[2], &f.t0_ns) || parse_time(p, tok[3], &f.t1_ns))
		return -EINVAL;
	if (f.t1_ns <= f.t0_ns)
		return perr(p, "fault window must end after it starts");
	const char *k = tok[1];
	int extra = ntok - 4;
	if (!strcmp(k, "disconnect_ones") || !strcmp(k, "disconnect_zeros")) {
		f.kind =
		    k[11] == 'o' ? ADIS_EMU_FAULT_DISCONNECT_ONES : ADIS_EMU_FAULT_DISCONNECT_ZEROS;
		if (extra == 1 && !strcmp(tok[4], "drdy_stops"))
			f.mask = 1;
		else if (extra != 0)
			return perr(p, "%s takes only the option 'drdy_stops'", k);
	} else if (!strcmp(k, "drdy_stop")) {
		f.kind = ADIS_EMU_FAULT_DRDY_STOP;
		if (extra)
			return perr(p, "drdy_stop takes no arguments");
	} else if (!strcmp(k, "flash_fail")) {
		f.kind = ADIS_EMU_FAULT_FLASH_FAIL;
		if (extra)
			return perr(p, "flash_fail takes no arguments");
	} else if (!strcmp(k, "selftest_fail")) {
		f.kind = ADIS_EMU_FAULT_SELFTEST_FAIL;
		if (extra != 1)
			return perr(
			    p, "selftest_fail takes the failing axes: all or a list like xg,za");
		if (!strcmp(tok[4], "all")) {
			f.mask = 0xFC00;
		} else {
			/* xg yg zg xa ya za, comma separated */
			char buf[64];
			snprintf(buf, sizeof buf, "%s", tok[4]);
			for (char *sp = NULL, *s = strtok_r(buf, ",", &sp); s;
			     s = strtok_r(NULL, ",", &sp)) {
				static const char *names[6] = {"xg", "yg", "zg", "xa", "ya", "za"};
				int hit = -1;
				for (int i = 0; i < 6; i++)
					if (!strcmp(s, names[i]))
						hit = i;
				if (hit < 0)
					return perr(p, "'%s' is not an axis (xg yg zg xa ya za)",
					            s);
				f.mask |= (uint16_t)(1u << (10 + hit));
			}
		}
	} else if (!strcmp(k, "alarm")) {
		f.kind = ADIS_EMU_FAULT_ALARM;
		if (extra != 1 || (strcmp(tok[4], "1") && strcmp(tok[4], "2")))
			return perr(p, "alarm takes the alarm number, 1 or 2");
		f.value = tok[4][0] == '1' ? 1 : 2;
	} else if (!strcmp(k, "supply")) {
		f.kind = ADIS_EMU_FAULT_SUPPLY;
		if (extra != 1 || num(p, tok[4], &f.value))
			return perr(p, "supply takes the voltage");
		if (f.value < 0 || f.value > 7.5)
			return perr(p, "supply voltage %g V outside 0 .. 7.5 V", f.value);
	} else {
		return perr(p,
		            "unknown fault '%s' (disconnect_ones, disconnect_zeros, drdy_stop, "
		            "selftest_fail, alarm, supply, flash_fail)",
		            k);
	}
	sc->faults[sc->n_faults++] = f;
	return 0;
}

/* key=value options at the end of a fixture line */
static int take_opts(struct parse *p, char **tok, int *ntok, double *move_s, int allow_move,
                     double *ramp_s, int allow_ramp, char *label)
{
	while (*ntok > 1 && strchr(tok[*ntok - 1], '=')) {
		char *t = tok[*ntok - 1];
		if (!strncmp(t, "label=", 6)) {
			if (strlen(t + 6) >= EMU_LABEL_LEN)
				return perr(p, "label longer than %d characters",
				            EMU_LABEL_LEN - 1);
			snprintf(label, EMU_LABEL_LEN, "%s", t + 6);
		} else if (allow_move && !strncmp(t, "move=", 5)) {
			if (num(p, t + 5, move_s))
				return -EINVAL;
			if (*move_s <= 0 || *move_s > 3600)
				return perr(p, "move time must be in (0, 3600] s");
		} else if (allow_ramp && !strncmp(t, "ramp=", 5)) {
			if (num(p, t + 5, ramp_s))
				return -EINVAL;
			if (*ramp_s < 0 || *ramp_s > 600)
				return perr(p, "ramp time must be in [0, 600] s");
		} else {
			return perr(p, "unknown option '%s'", t);
		}
		(*ntok)--;
	}
	return 0;
}

static int dur_arg(struct parse *p, const char *tok, double *out)
{
	if (num(p, tok, out))
		return -EINVAL;
	if (*out <= 0 || *out > 1e5)
		return perr(p, "duration %s s must be in (0, 1e5]", tok);
	return 0;
}

static int add_rest(struct parse *p, double dur, const char *label)
{
	struct adis_emu_segments *sg = p->sc->seg;
	struct emu_seg *s = segs_push(sg);
	if (!s)
		return perr(p, "out of memory");
	s->kind = ADIS_EMU_SEG_REST;
	s->t1 = s->t0 + s_to_ns(dur);
	s->pose = sg->n_poses++;
	snprintf(s->label, sizeof s->label, "%s", label);
	sg->have_motion = 1;
	return 0;
}

static int add_move(struct parse *p, const double rpy[3], double dur)
{
	struct adis_emu_segments *sg = p->sc->seg;
	double target[3][3], rel[3][3], cur_t[3][3];
	emu_rpy_to_r(rpy, target);
	for (int i = 0; i < 3; i++)
		for (int j = 0; j < 3; j++)
			cur_t[i][j] = sg->cur[j][i];
	emu_matmul(cur_t, target, rel);
	struct emu_seg *s = segs_push(sg);
	if (!s)
		return perr(p, "out of memory");
	s->kind = ADIS_EMU_SEG_MOVE;
	s->t1 = s->t0 + s_to_ns(dur);
	r_to_axis_angle(rel, s->axis, &s->angle);
	/* end exactly at the target; the axis-angle round trip is exact to ~1e-15 */
	memcpy(s->r1, target, sizeof s->r1);
	memcpy(sg->cur, target, sizeof sg->cur);
	memcpy(sg->cur_rpy, rpy, sizeof sg->cur_rpy);
	sg->have_motion = 1;
	return 0;
}

static int parse_axis(struct parse *p, const char *tok, double axis[3])
{
	static const struct {
		const char *n;
		double v[3];
	} named[] = {{"x", {1, 0, 0}},   {"y", {0, 1, 0}},    {"z", {0, 0, 1}},
	             {"-x", {-1, 0, 0}}, {"-y", {0, -1, 0}},  {"-z", {0, 0, -1}},
	             {"up", {0, 0, 1}},  {"down", {0, 0, -1}}};
	for (size_t i = 0; i < sizeof named / sizeof named[0]; i++)
		if (!strcmp(tok, named[i].n)) {
			memcpy(axis, named[i].v, sizeof named[i].v);
			return 0;
		}
	char buf[96];
	snprintf(buf, sizeof buf, "%s", tok);
	int k = 0;
	for (char *sp = NULL, *s = strtok_r(buf, ",", &sp); s; s = strtok_r(NULL, ",", &sp)) {
		if (k == 3 || num(p, s, &axis[k]))
			return perr(p, "axis '%s' is not x|y|z|-x|-y|-z|up|down or ax,ay,az", tok);
		k++;
	}
	if (k != 3)
		return perr(p, "axis '%s' is not x|y|z|-x|-y|-z|up|down or ax,ay,az", tok);
	const double n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
	if (n < 1e-9)
		return perr(p, "axis '%s' has zero length", tok);
	for (int i = 0; i < 3; i++)
		axis[i] /= n;
	return 0;
}

static int parse_plate(struct parse *p, char **tok, int ntok)
{
	struct adis_emu_segments *sg = p->sc->seg;
	double ramp = 1.0, dummy = 0, rate = 0, dur = 0, axis[3] = {0, 0, 1};
	char label[EMU_LABEL_LEN] = "";
	if (take_opts(p, tok, &ntok, &dummy, 0, &ramp, 1, label))
		return -EINVAL;
	if (ntok != 4)
		return perr(p, "'plate' takes AXIS RATE_DPS SECONDS [ramp=S] [label=NAME]");
	if (parse_axis(p, tok[1], axis) || num(p, tok[2], &rate) || dur_arg(p, tok[3], &dur))
		return -EINVAL;
	if (fabs(rate) > 2000)
		return perr(p, "plate rate %g deg/s is beyond any rate table here (2000 deg/s)",
		            rate);
	struct emu_seg *s = segs_push(sg);
	if (!s)
		return perr(p, "out of memory");
	s->kind = ADIS_EMU_SEG_PLATE;
	s->t1 = s->t0 + s_to_ns(dur + 2.0 * ramp);
	memcpy(s->axis, axis, sizeof axis);
	s->rate = rate * MPCAL_DEG2RAD;
	s->ramp_s = ramp;
	s->plate = sg->n_plates++;
	snprintf(s->label, sizeof s->label, "%s", label);
	double phi, d, dd, rr[3][3];
	plate_profile(s, (double)(s->t1 - s->t0) * 1e-9, &phi, &d, &dd);
	emu_axis_angle_r(axis, phi, rr);
	emu_matmul(rr, s->r0, s->r1);
	memcpy(sg->cur, s->r1, sizeof sg->cur);
	emu_r_to_rpy(sg->cur, sg->cur_rpy);
	sg->have_motion = 1;
	return 0;
}

static int parse_line(struct parse *p, char **tok, int ntok)
{
	struct adis_emu_scenario *sc = p->sc;
	const char *k = tok[0];
	if (!p->have_version) {
		if (strcmp(k, "mpcal-scenario") || ntok != 2)
			return perr(p, "the first line must be 'mpcal-scenario 1'");
		if (strcmp(tok[1], "1"))
			return perr(
			    p, "scenario format version %s is not supported (this build reads 1)",
			    tok[1]);
		p->have_version = 1;
		return 0;
	}
	if (!strcmp(k, "name")) {
		if (ntok != 2)
			return perr(p, "'name' takes one word");
		snprintf(sc->name, sizeof sc->name, "%s", tok[1]);
		return 0;
	}
	if (!strcmp(k, "site")) {
		double v[2] = {0, 0};
		if (nums(p, tok, ntok, 1, 2, v))
			return -EINVAL;
		if (fabs(v[0]) > 90 || v[1] < -500 || v[1] > 10000)
			return perr(
			    p, "site latitude must be in [-90, 90] deg, height in [-500, 10000] m");
		sc->latitude_deg = v[0];
		sc->height_m = v[1];
		if (!p->gravity_override)
			sc->gravity_mps2 = mpcal_normal_gravity(v[0], v[1]);
		return 0;
	}
	if (!strcmp(k, "gravity")) {
		if (nums(p, tok, ntok, 1, 1, &sc->gravity_mps2))
			return -EINVAL;
		if (sc->gravity_mps2 < 9.7 || sc->gravity_mps2 > 9.9)
			return perr(p, "gravity %g m/s2 is not on Earth's surface",
			            sc->gravity_mps2);
		p->gravity_override = 1;
		return 0;
	}
	if (!strcmp(k, "clock_ppm")) {
		if (nums(p, tok, ntok, 1, 1, &sc->clock_ppm))
			return -EINVAL;
		if (fabs(sc->clock_ppm) > 10000)
			return perr(p, "clock_ppm must be within +-10000");
		return 0;
	}
	if (!strcmp(k, "supply")) {
		if (ntok != 2 && ntok != 3)
			return perr(p, "'supply' takes VOLTS [NOISE_VOLTS]");
		if (num(p, tok[1], &sc->supply_v) ||
		    (ntok == 3 && num(p, tok[2], &sc->supply_noise_v)))
			return -EINVAL;
		if (sc->supply_v < 0 || sc->supply_v > 7.5 || sc->supply_noise_v < 0)
			return perr(p, "supply must be in 0 .. 7.5 V with noise >= 0");
		return 0;
	}
	if (!strcmp(k, "aux_adc")) {
		if (nums(p, tok, ntok, 1, 1, &sc->aux_adc_v))
			return -EINVAL;
		if (sc->aux_adc_v < 0 || sc->aux_adc_v > 2.5)
			return perr(p, "aux_adc must be in 0 .. 2.5 V");
		return 0;
	}
	if (!strcmp(k, "lever_arm"))
		return nums(p, tok, ntok, 1, 3, sc->lever_arm_m);
	if (!strcmp(k, "accel"))
		return parse_triad(p, &sc->accel, &sc->accel_noise, tok, ntok, 0);
	if (!strcmp(k, "gyro"))
		return parse_triad(p, &sc->gyro, &sc->gyro_noise, tok, ntok, 1);
	if (!strcmp(k, "temperature")) {
		if (ntok < 2)
			return perr(p, "'temperature' needs a parameter");
		const char *q = tok[1];
		if (!strcmp(q, "ambient")) {
			double v = 0;
			if (nums(p, tok, ntok, 2, 1, &v))
				return -EINVAL;
			sc->n_ambient = 1;
			sc->ambient_t_s[0] = 0;
			sc->ambient_c[0] = v;
			p->ambient_points = 0;
			return 0;
		}
		if (!strcmp(q, "ambient_at")) {
			double v[2] = {0, 0};
			if (nums(p, tok, ntok, 2, 2, v))
				return -EINVAL;
			if (p->ambient_points >= ADIS_EMU_MAX_AMBIENT_POINTS)
				return perr(p, "at most %d ambient points",
				            ADIS_EMU_MAX_AMBIENT_POINTS);
			if (p->ambient_points > 0 && v[0] <= sc->ambient_t_s[p->ambient_points - 1])
				return perr(p, "ambient_at times must increase");
			sc->ambient_t_s[p->ambient_points] = v[0];
			sc->ambient_c[p->ambient_points] = v[1];
			sc->n_ambient = ++p->ambient_points;
			return 0;
		}
		if (!strcmp(q, "axis_offset"))
			return nums(p, tok, ntok, 2, 3, sc->temp_axis_offset_c);
		if (!strcmp(q, "warmup")) {
			double v[2] = {0, 0};
			if (nums(p, tok, ntok, 2, 2, v))
				return -EINVAL;
			if (v[1] < 0)
				return perr(p, "warm-up time constant must not be negative");
			sc->warmup_rise_c = v[0];
			sc->warmup_tau_s = v[1];
			return 0;
		}
		if (!strcmp(q, "noise")) {
			if (nums(p, tok, ntok, 2, 1, &sc->temp_noise_c))
				return -EINVAL;
			if (sc->temp_noise_c < 0)
				return perr(p, "temperature noise must not be negative");
			return 0;
		}
		return perr(p, "unknown temperature parameter '%s'", q);
	}
	if (!strcmp(k, "register"))
		return parse_register(p, tok, ntok);
	if (!strcmp(k, "fault"))
		return parse_fault(p, tok, ntok);
	if (!strcmp(k, "orientation")) {
		double rpy[3] = {0, 0, 0};
		if (nums(p, tok, ntok, 1, 3, rpy))
			return -EINVAL;
		if (sc->seg->have_motion)
			return perr(p,
			            "'orientation' sets the start and must come before the fixture "
			            "script; use 'move' or 'pose' later");
		emu_rpy_to_r(rpy, sc->seg->cur);
		memcpy(sc->seg->cur_rpy, rpy, sizeof rpy);
		return 0;
	}
	if (!strcmp(k, "rest")) {
		double dur = 0, dummy = 0;
		char label[EMU_LABEL_LEN] = "";
		if (take_opts(p, tok, &ntok, &dummy, 0, &dummy, 0, label))
			return -EINVAL;
		if (ntok != 2)
			return perr(p, "'rest' takes SECONDS [label=NAME]");
		if (dur_arg(p, tok[1], &dur))
			return -EINVAL;
		return add_rest(p, dur, label);
	}
	if (!strcmp(k, "move")) {
		double rpy[3] = {0, 0, 0}, dur = 0;
		if (ntok != 5)
			return perr(p, "'move' takes ROLL PITCH YAW SECONDS");
		if (nums(p, tok, 4, 1, 3, rpy) || dur_arg(p, tok[4], &dur))
			return -EINVAL;
		return add_move(p, rpy, dur);
	}
	if (!strcmp(k, "pose")) {
		double rpy[3] = {0, 0, 0}, dwell = 0, move = 3.0, dummy = 0;
		char label[EMU_LABEL_LEN] = "";
		if (take_opts(p, tok, &ntok, &move, 1, &dummy, 0, label))
			return -EINVAL;
		if (ntok != 5)
			return perr(p, "'pose' takes ROLL PITCH YAW DWELL_S [move=S] [label=NAME]");
		if (nums(p, tok, 4, 1, 3, rpy) || dur_arg(p, tok[4], &dwell))
			return -EINVAL;
		if (add_move(p, rpy, move))
			return -EINVAL;
		return add_rest(p, dwell, label);
	}
	if (!strcmp(k, "plate"))
		return parse_plate(p, tok, ntok);
	return perr(p, "unknown keyword '%s'", k);
}

static int parse_text(const char *text, const char *file, struct adis_emu_scenario **out, char *err,
                      size_t errlen)
{
	struct parse p = {.file = file, .line = 0, .err = err, .errlen = errlen};
	if (err && errlen)
		err[0] = '\0';
	*out = NULL;
	struct adis_emu_scenario *sc = calloc(1, sizeof *sc);
	if (!sc)
		return -ENOMEM;
	adis_emu_scenario_defaults(sc);
	sc->seg = segs_new();
	if (!sc->seg) {
		free(sc);
		return -ENOMEM;
	}
	p.sc = sc;
	int rc = 0;
	const char *s = text;
	char buf[1024];
	while (*s) {
		const char *e = strchr(s, '\n');
		size_t len = e ? (size_t)(e - s) : strlen(s);
		p.line++;
		if (len >= sizeof buf) {
			rc = perr(&p, "line longer than %zu characters", sizeof buf - 1);
			break;
		}
		memcpy(buf, s, len);
		buf[len] = '\0';
		s = e ? e + 1 : s + len;
		char *hash = strchr(buf, '#');
		if (hash)
			*hash = '\0';
		char *tok[MAX_TOKENS];
		int ntok = 0;
		for (char *sp = NULL, *t = strtok_r(buf, " \t\r", &sp); t;
		     t = strtok_r(NULL, " \t\r", &sp)) {
			if (ntok == MAX_TOKENS) {
				rc = perr(&p, "more than %d words on a line", MAX_TOKENS);
				break;
			}
			tok[ntok++] = t;
		}
		if (rc)
			break;
		if (ntok == 0)
			continue;
		rc = parse_line(&p, tok, ntok);
		if (rc)
			break;
	}
	if (!rc && !p.have_version) {
		p.line = p.line ? p.line : 1;
		rc = perr(&p, "empty scenario: the first line must be 'mpcal-scenario 1'");
	}
	if (!rc && sc->seg->n == 0) {
		rc = perr(&p, "no fixture script (rest, pose, move, plate)");
	}
	if (rc) {
		adis_emu_scenario_free(sc);
		return rc;
	}
	*out = sc;
	return 0;
}

int adis_emu_scenario_parse(const char *text, struct adis_emu_scenario **out, char *err,
                            size_t errlen)
{
	return parse_text(text, "<text>", out, err, errlen);
}

int adis_emu_scenario_load(const char *path, struct adis_emu_scenario **out, char *err,
                           size_t errlen)
{
	*out = NULL;
	FILE *f = fopen(path, "rb");
	if (!f) {
		int e = errno;
		snprintf(err, errlen, "%s:0: cannot open: %s", path, strerror(e));
		return -e;
	}
	size_t cap = 1 << 16, len = 0;
	char *buf = malloc(cap);
	if (!buf) {
		fclose(f);
		return -ENOMEM;
	}
	for (;;) {
		if (len + 4096 > cap) {
			if (cap >= (16u << 20)) {
				free(buf);
				fclose(f);
				snprintf(err, errlen, "%s:0: larger than 16 MiB", path);
				return -EFBIG;
			}
			char *nb = realloc(buf, cap * 2);
			if (!nb) {
				free(buf);
				fclose(f);
				return -ENOMEM;
			}
			buf = nb;
			cap *= 2;
		}
		size_t n = fread(buf + len, 1, cap - len - 1, f);
		len += n;
		if (n == 0)
			break;
	}
	int rd_err = ferror(f);
	fclose(f);
	if (rd_err) {
		free(buf);
		snprintf(err, errlen, "%s:0: read error", path);
		return -EIO;
	}
	buf[len] = '\0';
	if (memchr(buf, '\0', len)) {
		free(buf);
		snprintf(err, errlen, "%s:0: not a text file (contains NUL bytes)", path);
		return -EINVAL;
	}
	int rc = parse_text(buf, path, out, err, errlen);
	free(buf);
	return rc;
}
