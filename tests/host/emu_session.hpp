// Sessions from the ADIS16350 emulator's physics path (common/emulator), decoded
// with the datasheet-nominal scales exactly as adisd's nominal stream would be.
#pragma once

#include "core/model.hpp"
#include "core/noise_model.hpp"
#include "core/series.hpp"

#include "mpcal/adis16350_emu.h"
#include "mpcal/sample.h"

#include <memory>
#include <stdexcept>
#include <string>

namespace emu
{

struct ScenarioDeleter {
	void operator()(adis_emu_scenario *s) const
	{
		adis_emu_scenario_free(s);
	}
};
using Scenario = std::unique_ptr<adis_emu_scenario, ScenarioDeleter>;

inline Scenario load(const std::string &path)
{
	adis_emu_scenario *sc = nullptr;
	char err[256];
	if (adis_emu_scenario_load(path.c_str(), &sc, err, sizeof err) != 0)
		throw std::runtime_error(err);
	return Scenario(sc);
}

// A triad's nine eq. 10 parameters in mpcal's order (bias, scale, angles).
inline mpcal::Vec9 triad_truth(const adis_emu_triad_errors &t)
{
	mpcal::Vec9 p;
	for (int k = 0; k < 3; ++k) {
		p[k] = t.bias[k];
		p[3 + k] = t.scale[k];
		p[6 + k] = t.misalign[k];
	}
	return p;
}

inline mpcal::Vec9 accel_truth(const adis_emu_scenario &sc)
{
	return triad_truth(sc.accel);
}

inline mpcal::Vec9 gyro_truth(const adis_emu_scenario &sc)
{
	return triad_truth(sc.gyro);
}

// A triad's temperature model as mpcal fits it, in the mean of the three temperature
// sensors: the emulator's axis i sees T_mean + (offset_i - mean offset), its
// coefficients from ADIS_TEMP_C_AT_ZERO. p: eq. 10's nine at reference_c; kb, ks: the
// bias and scale coefficients per C.
struct TemperatureTruth {
	mpcal::Vec9 p;
	Eigen::Vector3d kb, ks;
};
inline TemperatureTruth temperature_truth(const adis_emu_scenario &sc,
                                          const adis_emu_triad_errors &t, double reference_c)
{
	TemperatureTruth r{triad_truth(t), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
	const double mo =
	    (sc.temp_axis_offset_c[0] + sc.temp_axis_offset_c[1] + sc.temp_axis_offset_c[2]) / 3.0;
	for (int i = 0; i < 3; ++i) {
		const double d = reference_c + sc.temp_axis_offset_c[i] - mo - ADIS_TEMP_C_AT_ZERO;
		r.p[i] += t.bias_tempco[i] * d;
		r.p[3 + i] += t.scale_tempco[i] * d;
		r.kb[i] = t.bias_tempco[i];
		r.ks[i] = t.scale_tempco[i];
	}
	return r;
}

// A triad's configured bias wander (the Gauss-Markov bias instability and the random
// walk) as mpcal's noise model carries it, the same on the three axes.
inline mpcal::TriadNoise wander(const adis_emu_noise &n)
{
	mpcal::TriadNoise w;
	for (auto &a : w.axis) {
		a.bias_sigma = n.bias_instability;
		a.bias_tau_s = n.bias_tau_s;
		a.random_walk = n.random_walk;
	}
	return w;
}

// temperature: also the mean of the three temperature words (deg C), as adisd's
// streams carry it.
inline mpcal::Series run(const adis_emu_scenario &sc, uint64_t seed, bool temperature = false)
{
	adis_emu *e = adis_emu_create(&sc, seed);
	if (!e)
		throw std::runtime_error("adis_emu_create failed");
	mpcal::Series s;
	s.source = std::string("emu:") + sc.name;
	s.format = "emulator";
	adis_emu_sample x;
	const double gyro_lsb = ADIS_GYRO_DPS_PER_LSB_300; // SENS_AVG range bits 100
	while (adis_emu_next_sample(e, &x) == 1) {
		s.t.push_back(static_cast<double>(x.t_ns) * 1e-9);
		Eigen::Vector3d a, g;
		for (int k = 0; k < 3; ++k) {
			a[k] = mpcal_raw14(x.out[ADIS_EMU_OUT_XACCL + k]) * ADIS_ACCEL_G_PER_LSB;
			g[k] = mpcal_raw14(x.out[ADIS_EMU_OUT_XGYRO + k]) * gyro_lsb;
		}
		s.acc.push_back(a);
		s.gyr.push_back(g);
		if (temperature) {
			double t = 0;
			for (int k = 0; k < 3; ++k)
				t += ADIS_TEMP_C_AT_ZERO +
				     mpcal_raw12s(x.out[ADIS_EMU_OUT_XTEMP + k]) *
				         ADIS_TEMP_C_PER_LSB;
			s.temp.push_back(t / 3.0);
		}
	}
	s.temp_present = temperature;
	adis_emu_destroy(e);
	s.accel_unit = mpcal::AccelUnit::G;
	s.gyro_unit = mpcal::GyroUnit::DPS;
	return s;
}

} // namespace emu
