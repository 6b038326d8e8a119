/* The calibration of eq. 10 (Artese & Trecroci), applied on board in fixed point.
 *
 * mpcal writes l = M f + b with M = [1+sx 0 0; -t_yz 1+sy 0; t_zx -t_zy 1+sz],
 * l the sensor output in the input unit after the nominal count conversion
 * (g for the accelerometer, deg/s for the gyro) and f the true quantity. adisd
 * inverts it: f = M^-1 (l - b). M^-1 is computed once at load time (double) and
 * kept as Q30; per sample, with l in sample units (1e-6 g, 1e-6 deg/s, see
 * mpcal/sample.h) formed exactly from the raw count:
 *   d_j = l_j - b_j(T)                       (int64, sample units)
 *   f_i = round(sum_j Minv(T)_ij d_j / 2^30)  (6 products, lower triangle)
 * then saturated to int32 (counted, MPCAL_SF_CAL_SAT). Without temperature terms
 * b(T) = b and Minv(T) = Minv. With them, b_j(T) = b_j + kb_j dT_j + kb2_j dT_j^2
 * and row i of Minv(T) is row i of Minv times 1 - (ks_i dT_i + ks2_i dT_i^2)/(1+s_i),
 * evaluated every ADISD_CALIB_TEMP_EVERY samples from the filtered temperature, so
 * that the per-sample work is the same with and without the model. The optional
 * temperature terms are a polynomial around
 * reference_c in the temperature of the file's "sensor": "mean" (the mean of the
 * three gyro sensors, what mpcal fits) or "axis" (each axis its own sensor, the
 * default of a file without "sensor"). The temperature words are low-pass filtered
 * (y += (x - y)/64 per sensor sample, 0.3 s at 204.8 SPS, in Q16 temperature LSB)
 * before the polynomial; outside range_c widened by margin_c the samples are
 * flagged (MPCAL_SF_TEMP_RANGE) and the terms are applied at the nearer edge, never
 * extrapolated further. The file is the one `mpcal fit` writes (host/README.md, "Calibration
 * file"); firmware/README.md ("Calibration file") lists what adisd reads and
 * checks. */
#ifndef ADISD_CALIB_H
#define ADISD_CALIB_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "mpcal/sample.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The temperature terms are evaluated on the first sample with temperatures and
 * then every this many samples (156 ms at 204.8 SPS, half the temperature filter's
 * time constant): even in the warm-up (Fig. 8: several degrees in two minutes) the
 * filtered temperature moves by about a hundredth of a degree in that time, which
 * at the data sheet's 4 mg/C and 600 ppm/C is tens of ug and a few ppm, far below a
 * sample's noise; evaluating them per sample would cost as much as the rest of the
 * calibration. */
#define ADISD_CALIB_TEMP_EVERY 32u

struct adisd_calib_triad {
	bool calibrated;          /* from a file, else nominal datasheet scale */
	bool temp;                /* temperature terms present */
	int32_t units_per_lsb;    /* nominal count conversion (exact) */
	int32_t minv_q30[3][3];   /* lower triangle used */
	int64_t bias_units[3];    /* b in sample units */
	int32_t kb_q12[3];        /* bias tempco, sample units per temperature LSB, Q12 */
	int32_t ks_q36[3];        /* ks/(1+s) per temperature LSB, Q36 */
	int32_t t0_q8;            /* reference temperature in temperature LSB (0 = 25 C), Q8 */
	bool temp_quadratic;      /* the second-order terms below apply */
	bool temp_mean;           /* every axis uses the mean of the three sensors */
	int32_t kb2_q20[3];       /* bias, sample units per temperature LSB^2, Q20 */
	int32_t ks2_q44[3];       /* ks2/(1+s) per temperature LSB^2, Q44 */
	int32_t tlo_q16, thi_q16; /* range_c widened by margin_c, temperature LSB, Q16 */
	/* what the samples get: b and M^-1 (or the gyro frame's K^-1) with the
	 * temperature terms of the latest evaluation; b held within the grammar's bias
	 * limit, so that the bounds of the per-sample products hold as without them */
	int64_t bias_now[3];
	int32_t minv_now_q30[3][3];
	/* as read, for the log and --check-config */
	double bias[3], scale[3], misalign[3];
};

/* The gyroscope's full misalignment to the accelerometer's axes and its
 * g-sensitivity (file version 2, the gyroscope's "cross_axis" and "g_sensitivity"):
 * with them the gyro is w = K^-1 (l - b - G f), K = eq. 1's M plus the upper
 * triangle, f the calibrated accelerometer output of the same sample. K^-1 is
 * computed at load time (double) and kept as Q30: per sample 9 products for K^-1
 * and 9 for G f, in place of the triad's 6. */
struct adisd_calib_gyro_frame {
	bool full;                  /* applies instead of the gyro triad's lower triangle */
	bool g_sens;                /* G present */
	int32_t kinv_q30[3][3];     /* full K^-1 */
	int32_t kinv_now_q30[3][3]; /* with the temperature's scale terms (see the triad) */
	int32_t g_q26[3][3];        /* G in deg/s per g = sample unit per sample unit, Q26 */
	double cross[3];            /* as read: u_xy, u_xz, u_yz */
};

struct adisd_calib {
	char id[64]; /* "created/crc32" of the file, "" when nominal */
	struct adisd_calib_triad accel, gyro;
	struct adisd_calib_gyro_frame gyro_frame;
	/* the temperature filter's state (reset by a load): Q16 temperature LSB */
	int32_t temp_q16[3];
	bool temp_primed;
	uint32_t temp_countdown; /* samples until the terms are evaluated again */
	bool temp_out;           /* the latest evaluation was outside the range + margin */
	uint32_t temp_sat;       /* saturations of the latest evaluation, counted per sample */
};

/* Nominal datasheet conversion only (no file). */
void adisd_calib_nominal(struct adisd_calib *c, int32_t gyro_units_per_lsb);
/* Parses and checks a calibration file; on failure *c is untouched and err says
 * why (file:line:column for syntax, the key for content). */
int adisd_calib_load(const char *path, int32_t gyro_units_per_lsb, struct adisd_calib *c, char *err,
                     size_t errlen);
int adisd_calib_parse(const char *text, size_t len, const char *name, int32_t gyro_units_per_lsb,
                      struct adisd_calib *c, char *err, size_t errlen);

/* Fills s->accel and s->gyro from s->raw; sets the CAL/TEMP_COMP/CAL_SAT/TEMP_RANGE
 * flags and the MPCAL_P_ACCEL/GYRO bits. *sat counts saturations. Advances the
 * temperature filter. */
void adisd_calib_apply(struct adisd_calib *c, struct mpcal_sample *s, uint32_t *sat);

#ifdef __cplusplus
}
#endif
#endif
