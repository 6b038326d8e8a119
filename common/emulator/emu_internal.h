/* Internals shared by the emulator's translation units (not installed). */
#ifndef MPCAL_EMU_INTERNAL_H
#define MPCAL_EMU_INTERNAL_H

#include <stdint.h>
#include <stdio.h>

#include "mpcal/adis16350_emu.h"

#define EMU_LABEL_LEN 32

/* One piece of the fixture script. Orientation r_nb maps body to the local-level
 * ENU frame. MOVE turns about a body-fixed axis with a minimum-jerk angle
 * profile; PLATE turns about a nav-fixed axis with minimum-jerk ramps around a
 * constant-rate middle part. */
struct emu_seg {
	enum adis_emu_seg_kind kind;
	uint64_t t0, t1;   /* board ns */
	double r0[3][3];   /* orientation at t0 */
	double r1[3][3];   /* orientation at t1 */
	double axis[3];    /* MOVE: body frame; PLATE: nav frame; unit vectors */
	double angle;      /* MOVE: total angle, rad */
	double rate;       /* PLATE: constant rate, rad/s */
	double ramp_s;     /* PLATE: ramp duration at each end */
	double rpy_deg[3]; /* REST: the orientation as given */
	int pose, plate;
	char label[EMU_LABEL_LEN];
};

struct adis_emu_segments {
	int n, cap;
	struct emu_seg *s;
	int n_poses, n_plates;
	double cur[3][3]; /* orientation at the end of the script (while building) */
	double cur_rpy[3];
	int have_motion;
};

/* The script under construction: segments are appended at its end, starting
 * where the previous one ended. */
struct adis_emu_segments *emu_segments_new(void);
struct emu_seg *emu_segments_push(struct adis_emu_segments *sg);
void emu_segments_free(struct adis_emu_segments *sg);
uint64_t emu_s_to_ns(double s);

/* Plate angle, rate and acceleration tau seconds into a PLATE segment. */
void emu_plate_profile(const struct emu_seg *s, double tau, double *phi, double *dphi,
                       double *ddphi);

/* Kinematics of the fixture at t: orientation, body rate and angular
 * acceleration relative to the ground (rad/s, rad/s^2). *cursor caches the
 * segment index for monotonic queries (start at 0). */
void emu_fixture_eval(const struct adis_emu_segments *sg, uint64_t t_ns, int *cursor,
                      double r_nb[3][3], double w_b[3], double a_b[3], int *seg_index);

/* The pose and the plate (-1: none) at t in segment seg (-1: none), the plate
 * only in its constant-rate part; returns the segment if t lies in it. */
const struct emu_seg *emu_segment_place(const struct adis_emu_segments *sg, int seg, uint64_t t,
                                        int *pose, int *plate);

/* Specific force (g) and total rate (deg/s) at the sensor from the kinematics. */
void emu_sensor_inputs(const struct adis_emu_scenario *sc, const double r_nb[3][3],
                       const double w_b[3], const double a_b[3], double f_g[3], double w_dps[3]);

/* Ambient temperature at t with a cursor for monotonic queries. */
double emu_ambient_c(const struct adis_emu_scenario *sc, double t_s, int *cursor);
void emu_temperatures(const struct adis_emu_scenario *sc, double t_s, int *cursor,
                      double temp_c[3]);

/* Eq. 10 plus S2 and temperature terms, one temperature per axis. */
void emu_triad_model(const struct adis_emu_triad_errors *p, const double x[3],
                     const double temp_c[3], double out[3]);

/* JSON truth writer shared by the scenario and the emulator versions. */
int emu_write_truth_json(FILE *f, const struct adis_emu_scenario *sc, const struct adis_emu *e);

/* rotation helpers */
void emu_rpy_to_r(const double rpy_deg[3], double r[3][3]);
void emu_r_to_rpy(const double r[3][3], double rpy_deg[3]);
void emu_axis_angle_r(const double axis[3], double angle, double r[3][3]);
void emu_r_to_axis_angle(const double r[3][3], double axis[3], double *angle);
void emu_matmul(const double a[3][3], const double b[3][3], double out[3][3]);

/* Deterministic random numbers: xoshiro256** seeded by splitmix64. */
struct emu_rng {
	uint64_t s[4];
	double spare;
	int has_spare;
};
void emu_rng_seed(struct emu_rng *r, uint64_t seed);
double emu_rng_uniform(struct emu_rng *r); /* [0, 1) */
double emu_rng_gauss(struct emu_rng *r);   /* N(0, 1) */

/* Accessors of the emulator for the truth writer. */
uint64_t emu_seed(const struct adis_emu *e);

#endif
