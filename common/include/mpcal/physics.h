/* Physical constants and the normal-gravity model, one place each. */
#ifndef MPCAL_PHYSICS_H
#define MPCAL_PHYSICS_H

#include <math.h>

/* Standard gravity, the "g" of the ADIS16350 data sheet: CGPM 1901, exact. */
#define MPCAL_STANDARD_GRAVITY_MPS2 9.80665

/* Earth rotation rate, WGS 84 (NIMA TR8350.2, 3rd ed., Table 3.1). */
#define MPCAL_EARTH_RATE_RADPS 7.292115e-5

/* WGS 84 ellipsoid (NIMA TR8350.2, Tables 3.1 and 3.3). */
#define MPCAL_WGS84_A_M     6378137.0
#define MPCAL_WGS84_F       (1.0 / 298.257223563)
#define MPCAL_WGS84_GAMMA_E 9.7803253359     /* normal gravity at the equator, m/s2 */
#define MPCAL_WGS84_K       0.00193185265241 /* Somigliana constant */
#define MPCAL_WGS84_E2      0.00669437999013 /* first eccentricity squared */
#define MPCAL_WGS84_M       0.00344978650684 /* omega^2 a^2 b / GM */

#define MPCAL_PI      3.14159265358979323846
#define MPCAL_DEG2RAD (MPCAL_PI / 180.0)

/* Normal gravity at geodetic latitude and ellipsoidal height: Somigliana's closed
 * formula on the WGS 84 ellipsoid with the second-order height correction of
 * NIMA TR8350.2 eq. 4-3. Valid for heights of a few kilometres. */
static inline double mpcal_normal_gravity(double latitude_deg, double height_m)
{
	const double s = sin(latitude_deg * MPCAL_DEG2RAD);
	const double s2 = s * s;
	const double gamma0 =
	    MPCAL_WGS84_GAMMA_E * (1.0 + MPCAL_WGS84_K * s2) / sqrt(1.0 - MPCAL_WGS84_E2 * s2);
	const double a = MPCAL_WGS84_A_M, f = MPCAL_WGS84_F, m = MPCAL_WGS84_M;
	return gamma0 * (1.0 - 2.0 / a * (1.0 + f + m - 2.0 * f * s2) * height_m +
	                 3.0 / (a * a) * height_m * height_m);
}

#endif
