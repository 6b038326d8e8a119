/* Characterisation of the 200 Hz resampler (not a test): passband, delay and
 * noise cost, measured by running the fixed-point resampler on synthetic
 * 204.8 Hz input with the sensor clock 35 ppm off the board clock and 2 us rms
 * data-ready jitter, as on the emulator.
 *   bench_resampler [cubic|linear]
 * Passband: a sine of frequency f in, the output fitted at f by least squares
 * on the grid: gain (dB) and phase delay (us) against the ideal sine sampled at
 * the grid times. Noise: white noise in, output/input variance. Error: rms of
 * output minus ideal, relative to the amplitude. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "adisd/resampler.h"

#define NS 40960 /* 200 s */
#define PI 3.14159265358979323846

static struct mpcal_sample out[NS];

static double gauss(unsigned long long *s)
{
	/* Box-Muller on a 64-bit LCG: deterministic */
	*s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
	double u1 = ((double)(*s >> 11) + 1.0) / 9007199254740993.0;
	*s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
	double u2 = (double)(*s >> 11) / 9007199254740992.0;
	return sqrt(-2 * log(u1)) * cos(2 * PI * u2);
}

/* mode 0: sine of f, amplitude a; mode 1: white noise sigma a */
static unsigned run(enum adisd_rs_kind kind, int mode, double f, double a, double *var_in)
{
	struct adisd_resampler r;
	const double p_nom = 4882800.0, p_true = p_nom / (1 + 35e-6);
	adisd_rs_init(&r, kind, (int64_t)p_nom);
	unsigned long long seed = 42, jseed = 7;
	unsigned n = 0;
	double s2 = 0;
	for (int k = 0; k < NS; k++) {
		double t_true = 1e9 + k * p_true;
		struct mpcal_sample s;
		memset(&s, 0, sizeof(s));
		s.t_ns = (uint64_t)llround(t_true + 2000.0 * gauss(&jseed));
		double v = mode == 0 ? a * sin(2 * PI * f * t_true * 1e-9) : a * gauss(&seed);
		s2 += v * v;
		s.accel[0] = (int32_t)lround(v);
		s.present = MPCAL_P_ACCEL;
		struct mpcal_sample o[4];
		unsigned m = adisd_rs_push(&r, (uint64_t)k, &s, o, 4);
		for (unsigned i = 0; i < m && n < NS; i++)
			out[n++] = o[i];
	}
	if (var_in)
		*var_in = s2 / NS;
	return n;
}

int main(int argc, char **argv)
{
	enum adisd_rs_kind kind =
	    argc > 1 && !strcmp(argv[1], "linear") ? ADISD_RS_LINEAR : ADISD_RS_CUBIC;
	printf("resampler %s, input 204.8 Hz (+35 ppm), 2 us rms edge jitter, output 200.000 Hz\n",
	       kind == ADISD_RS_LINEAR ? "linear" : "cubic (4-point Lagrange)");
	printf("%8s %10s %12s %12s\n", "f (Hz)", "gain (dB)", "delay (us)", "err rms/A");
	const double fs[] = {0.1, 1, 2, 5, 10, 20, 30, 40, 50, 60, 70, 80, 90, 95};
	const double a = 1e6;
	for (size_t i = 0; i < sizeof(fs) / sizeof(fs[0]); i++) {
		double f = fs[i];
		unsigned n = run(kind, 0, f, a, NULL);
		/* skip the PLL acquisition (first 2 s) */
		double ss = 0, sc = 0, cc = 0, ys = 0, yc = 0, e2 = 0;
		unsigned m = 0;
		for (unsigned k = 400; k < n; k++) {
			double t = (double)out[k].t_ns * 1e-9, y = out[k].accel[0];
			double sn = sin(2 * PI * f * t), cs = cos(2 * PI * f * t);
			ss += sn * sn, cc += cs * cs, sc += sn * cs, ys += y * sn, yc += y * cs;
			e2 += (y - a * sn) * (y - a * sn);
			m++;
		}
		double det = ss * cc - sc * sc;
		double bs = (ys * cc - yc * sc) / det, bc = (yc * ss - ys * sc) / det;
		double gain = sqrt(bs * bs + bc * bc) / a;
		double phase = atan2(bc, bs); /* y = g sin(wt + phase): delay = -phase/w */
		printf("%8.1f %10.4f %12.3f %12.2e\n", f, 20 * log10(gain),
		       -phase / (2 * PI * f) * 1e6, sqrt(e2 / m) / a);
	}
	double vin;
	unsigned n = run(kind, 1, 0, 1e5, &vin);
	double s2 = 0;
	for (unsigned k = 400; k < n; k++)
		s2 += (double)out[k].accel[0] * out[k].accel[0];
	double vout = s2 / (n - 400);
	printf("white noise: output/input variance %.4f (%.2f dB); per-sample rms x %.4f\n",
	       vout / vin, 10 * log10(vout / vin), sqrt(vout / vin));
	return 0;
}
