/* float32 twin of kf_fixed.c: the same equations, for the comparison tables. */
#include "mpcal/kf_float.h"

#include <math.h>
#include <string.h>

#include "mpcal/physics.h"

int kf_float_init(struct kf_float *kf, const struct kf_design *d)
{
	memset(kf, 0, sizeof(*kf));
	if (!(d->dt_s > 0.0) || !isfinite(d->dt_s))
		return -1;
	const double ug = MPCAL_STANDARD_GRAVITY_MPS2 * 1e-6;
	const double sr = d->noise_density_g_rthz * 1e6 * sqrt(d->noise_bandwidth_hz);
	const double q = d->accel_rw_g2_per_s * 1e12 * d->dt_s;
	const double sa = d->sigma0_acc_g * 1e6;
	const double sv = d->sigma0_vel_mps / (ug * d->dt_s);
	const double sp = d->sigma0_pos_m / (ug * d->dt_s * d->dt_s);
	if (!(sr > 0.0) || !(q >= 0.0) || !(sa >= 0.0) || !(sv >= 0.0) || !(sp >= 0.0) ||
	    !isfinite(sr) || !isfinite(q) || !isfinite(sa) || !isfinite(sv) || !isfinite(sp))
		return -1;
	kf->r = (float)(sr * sr);
	kf->q = (float)q;
	kf->paa = (float)(sa * sa);
	kf->pvv = (float)(sv * sv);
	kf->ppp = (float)(sp * sp);
	return 0;
}

void kf_float_update(struct kf_float *kf, const float accel_ug[3], struct kf_float_out *out)
{
	const float paa = kf->paa, pva = kf->pva, ppa = kf->ppa;
	const float ppp = kf->ppp + 2.0f * kf->ppv + kf->pvv;
	const float ppv = kf->ppv + kf->pvv + ppa + pva;
	const float pvv = kf->pvv + 2.0f * pva + paa;
	const float wp = ppa + pva, wv = pva + paa, wa = paa + kf->q;
	const float s = wa + kf->r;
	const float inv = 1.0f / s;
	const float ka = wa * inv, kv = wv * inv, kp = wp * inv;
	const float alpha = kf->r * inv;
	kf->paa = wa * alpha;
	kf->pva = wv * alpha;
	kf->ppa = wp * alpha;
	kf->pvv = pvv - kv * wv;
	kf->ppv = ppv - kp * wv;
	kf->ppp = ppp - kp * wp;
	kf->k[0] = kp;
	kf->k[1] = kv;
	kf->k[2] = ka;
	for (int i = 0; i < 3; i++) {
		const float a = kf->a[i];
		const float p = kf->p[i] + kf->v[i];
		const float v = kf->v[i] + a;
		const float y = accel_ug[i] - a;
		kf->a[i] = a + ka * y;
		kf->v[i] = v + kv * y;
		kf->p[i] = p + kp * y;
	}
	if (out) {
		for (int i = 0; i < 3; i++) {
			out->acc[i] = kf->a[i];
			out->vel[i] = kf->v[i];
			out->pos[i] = kf->p[i];
		}
	}
}
