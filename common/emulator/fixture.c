/* The calibration fixture: rotations, the script's segments and their
 * kinematics (orientation, body rate, angular acceleration at any board time),
 * the true inputs at the sensor point, the temperature model, and the
 * scenario queries built on them. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "emu_internal.h"
#include "mpcal/physics.h"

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
void emu_r_to_axis_angle(const double r[3][3], double axis[3], double *angle)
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

/* --- fixture script */

struct adis_emu_segments *emu_segments_new(void)
{
	struct adis_emu_segments *sg = calloc(1, sizeof *sg);
	if (!sg)
		return NULL;
	for (int i = 0; i < 3; i++)
		sg->cur[i][i] = 1.0;
	return sg;
}

struct emu_seg *emu_segments_push(struct adis_emu_segments *sg)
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

uint64_t emu_s_to_ns(double s)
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
void emu_plate_profile(const struct emu_seg *s, double tau, double *phi, double *dphi,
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
		emu_plate_profile(s, tau, &phi, &dphi, &ddphi);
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

/* --- queries */

uint64_t adis_emu_scenario_duration_ns(const struct adis_emu_scenario *sc)
{
	if (!sc->seg || sc->seg->n == 0)
		return 0;
	return sc->seg->s[sc->seg->n - 1].t1;
}

const struct emu_seg *emu_segment_place(const struct adis_emu_segments *sg, int seg, uint64_t t,
                                        int *pose, int *plate)
{
	*pose = -1;
	*plate = -1;
	if (seg < 0 || t >= sg->s[seg].t1)
		return NULL;
	const struct emu_seg *s = &sg->s[seg];
	*pose = s->pose;
	if (s->kind == ADIS_EMU_SEG_PLATE) {
		const double tau = (double)(t - s->t0) * 1e-9;
		const double total = (double)(s->t1 - s->t0) * 1e-9;
		if (tau >= s->ramp_s && tau <= total - s->ramp_s)
			*plate = s->plate;
	}
	return s;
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
	const struct emu_seg *s = emu_segment_place(sg, seg, t_ns, &out->pose, &out->plate);
	out->kind = s ? s->kind : ADIS_EMU_SEG_REST;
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
			*t0 = s->t0 + emu_s_to_ns(s->ramp_s);
			*t1 = s->t1 - emu_s_to_ns(s->ramp_s);
			memcpy(axis_nav, s->axis, 3 * sizeof(double));
			*rate_dps = s->rate / MPCAL_DEG2RAD;
			return 0;
		}
	}
	return -1;
}

void emu_segments_free(struct adis_emu_segments *sg)
{
	if (sg)
		free(sg->s);
	free(sg);
}
