/* The calibration model of eq. 10 of Artese & Trecroci, the one definition used by
 * the emulator (to make a sensor with known errors), adisd (to turn a calibration
 * file into its fixed-point coefficients) and mpcal (to fit and apply it):
 *
 *   measured l = M f + b,   M = | 1+sx       0          0    |
 *                               | -theta_yz  1+sy       0    |
 *                               | theta_zx   -theta_zy  1+sz |
 *
 * b the bias, s the scale-factor errors, theta = (theta_yz, theta_zx, theta_zy) the
 * non-orthogonality angles in radians, with the paper's signs. The gyroscope's eq. 1
 * is written in the same form. M is lower triangular, so the calibrated value
 * f = M^-1 (l - b) is a forward substitution, not a general inverse.
 *
 * Double precision, C11 and C++17. The operations are written in the order every
 * caller depends on for bit-identical results (calibration files, emulator
 * sessions): do not reassociate them.
 */
#ifndef MPCAL_CALIB_MODEL_H
#define MPCAL_CALIB_MODEL_H

#ifdef __cplusplus
extern "C" {
#endif

enum mpcal_eq10_angle { MPCAL_EQ10_YZ = 0, MPCAL_EQ10_ZX = 1, MPCAL_EQ10_ZY = 2 };

/* out = M x for the matrix with diagonal `diag` (1 + s, or a diagonal the caller
 * has made temperature dependent) and the angles theta. out may be x. */
static inline void mpcal_eq10_times_m(const double diag[3], const double theta[3],
                                      const double x[3], double out[3])
{
	const double x0 = x[0], x1 = x[1], x2 = x[2];
	out[0] = diag[0] * x0;
	out[1] = -theta[MPCAL_EQ10_YZ] * x0 + diag[1] * x1;
	out[2] = theta[MPCAL_EQ10_ZX] * x0 - theta[MPCAL_EQ10_ZY] * x1 + diag[2] * x2;
}

/* l = M f + b. l may be f. */
static inline void mpcal_eq10_forward(const double bias[3], const double scale[3],
                                      const double theta[3], const double f[3], double l[3])
{
	const double diag[3] = {1.0 + scale[0], 1.0 + scale[1], 1.0 + scale[2]};
	mpcal_eq10_times_m(diag, theta, f, l);
	for (int k = 0; k < 3; k++)
		l[k] += bias[k];
}

/* f = M^-1 (l - b) by forward substitution. f may be l. */
static inline void mpcal_eq10_inverse(const double bias[3], const double scale[3],
                                      const double theta[3], const double l[3], double f[3])
{
	const double d0 = l[0] - bias[0], d1 = l[1] - bias[1], d2 = l[2] - bias[2];
	f[0] = d0 / (1.0 + scale[0]);
	f[1] = (d1 + theta[MPCAL_EQ10_YZ] * f[0]) / (1.0 + scale[1]);
	f[2] = (d2 - theta[MPCAL_EQ10_ZX] * f[0] + theta[MPCAL_EQ10_ZY] * f[1]) / (1.0 + scale[2]);
}

/* The matrix M^-1 (row-major), column k being the inverse applied to the unit vector
 * e_k with no bias: the same numbers as the forward substitution of a sample, for a
 * caller that multiplies by the matrix in another arithmetic (adisd, fixed point). */
static inline void mpcal_eq10_inverse_matrix(const double scale[3], const double theta[3],
                                             double minv[3][3])
{
	static const double no_bias[3] = {0.0, 0.0, 0.0};
	for (int k = 0; k < 3; k++) {
		const double e[3] = {k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0};
		double col[3];
		mpcal_eq10_inverse(no_bias, scale, theta, e, col);
		for (int r = 0; r < 3; r++)
			minv[r][k] = col[r];
	}
}

#ifdef __cplusplus
}
#endif

#endif /* MPCAL_CALIB_MODEL_H */
