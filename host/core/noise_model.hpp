// The noise of a sensor's axes as the fit and the checks use it: white noise, a
// first-order Gauss-Markov bias (the covariance model of bias instability) and a bias
// random walk, with the covariance they give to the mean of a dwell and between the
// means of two dwells of one session.
#pragma once

#include <cmath>
#include <string>

namespace mpcal
{

// One axis. Units are the data's: u is g, m/s2, deg/s, rad/s or counts.
// The white density follows the Allan convention (sigma_Allan(T) = white / sqrt(T)
// for white noise alone), which is Kalibr's continuous-time noise density; a data
// sheet's one-sided density over the Nyquist band is sqrt(2) times larger.
struct AxisNoise {
	double white = NAN;      // u/sqrt(Hz)
	double bias_sigma = NAN; // Gauss-Markov stationary sigma, u
	double bias_tau_s = NAN; // its correlation time, s
	double random_walk =
	    NAN; // u/sqrt(s): the bias after t seconds has sigma random_walk*sqrt(t)
	// As measured (mpcal noise, noise.json): the standard uncertainty of each term
	// above (NaN: not measured), and the flicker floor of the Allan deviation, B =
	// min sigma_Allan / 0.664 (IEEE Std 952-1997, C.4), at the cluster time of that
	// minimum. NaN terms were not resolved by the data.
	double white_sigma = NAN, bias_sigma_sigma = NAN, bias_tau_s_sigma = NAN,
	       random_walk_sigma = NAN;
	double flicker = NAN, flicker_sigma = NAN, flicker_tau_s = NAN; // u, u, s
	bool has_white() const
	{
		return std::isfinite(white) && white > 0;
	}
	bool has_bias() const
	{
		return std::isfinite(bias_sigma) && bias_sigma > 0 && std::isfinite(bias_tau_s) &&
		       bias_tau_s > 0;
	}
	bool has_random_walk() const
	{
		return std::isfinite(random_walk) && random_walk > 0;
	}
};

// Variance of the mean of one axis over a dwell [t0, t1] (seconds from the session's
// start, which is where the random walk starts from zero; the constant bias absorbs
// its value there).
inline double dwell_mean_variance(const AxisNoise &n, double t0, double t1)
{
	const double T = t1 - t0;
	double v = 0;
	if (std::isfinite(n.white))
		v += n.white * n.white / T;
	if (n.has_bias()) {
		const double x = T / n.bias_tau_s;
		// (1/T^2) int int sigma^2 exp(-|s-t|/tau) ds dt
		v += n.bias_sigma * n.bias_sigma * 2.0 / (x * x) * (x - 1.0 + std::exp(-x));
	}
	if (n.has_random_walk())
		v += n.random_walk * n.random_walk * (t0 + T / 3.0);
	return v;
}

// Covariance of the means of one axis over two disjoint dwells [a0, a1] before
// [b0, b1] (white noise does not correlate them).
inline double dwell_mean_covariance(const AxisNoise &n, double a0, double a1, double b0, double b1)
{
	double c = 0;
	if (n.has_bias()) {
		const double ta = (a1 - a0) / n.bias_tau_s, tb = (b1 - b0) / n.bias_tau_s;
		c += n.bias_sigma * n.bias_sigma * (1.0 - std::exp(-ta)) / ta *
		     (1.0 - std::exp(-tb)) / tb * std::exp(-(b0 - a1) / n.bias_tau_s);
	}
	if (n.has_random_walk()) // E[w(s) w(t)] = K^2 min(s, t): the earlier dwell's mean time
		c += n.random_walk * n.random_walk * 0.5 * (a0 + a1);
	return c;
}

struct TriadNoise {
	AxisNoise axis[3];
	// a bias instability or a random walk on some axis
	bool wanders() const
	{
		for (const AxisNoise &a : axis)
			if (a.has_bias() || a.has_random_walk())
				return true;
		return false;
	}
};

// Where a noise model came from, said in the report and written to the file.
enum class NoiseSource { Measured, Given, Datasheet, WhiteOnly };

struct NoiseModel {
	TriadNoise accel, gyro;
	bool has_gyro = false;
	NoiseSource source = NoiseSource::WhiteOnly;
	std::string
	    origin; // free text: "initial rest 0-60 s", the file given, "ADIS16350 data sheet"
	// The units the values are in, as a noise file names them ("g", "m/s2", "deg/s",
	// "rad/s"); empty: the data's own (a model measured or built for them).
	std::string accel_unit, gyro_unit;
};

} // namespace mpcal
