/* The same filter as mpcal/kf_fixed.h in float32, for comparison only (the
 * benchmarks and the README's precision table). Same dt-normalised units
 * (ug, ug*dt, ug*dt^2), same shared covariance and the same update equations,
 * only the number type differs. Not used by adisd. */
#ifndef MPCAL_KF_FLOAT_H
#define MPCAL_KF_FLOAT_H

#include "mpcal/kf_fixed.h"

#ifdef __cplusplus
extern "C" {
#endif

struct kf_float {
	float r, q;
	float a[3], v[3], p[3];
	/* shared covariance: acceleration column and velocity/position block */
	float paa, pva, ppa, pvv, ppv, ppp;
	float k[3]; /* K_p, K_v, K_a */
};

struct kf_float_out {
	float acc[3]; /* ug */
	float vel[3]; /* ug*dt */
	float pos[3]; /* ug*dt^2 */
};

/* Returns 0, or -1 for an invalid design (same checks as kf_params_from_design). */
int kf_float_init(struct kf_float *kf, const struct kf_design *d);
/* accel_ug: acceleration in micro-g. `out` may be NULL. */
void kf_float_update(struct kf_float *kf, const float accel_ug[3], struct kf_float_out *out);

#ifdef __cplusplus
}
#endif

#endif
