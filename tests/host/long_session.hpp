// A calibration session of any length in any of mpcal's input formats, written sample
// by sample (nothing held in memory): a still start of 10 s, then the paper's 39
// orientations in turn, 20 s each with 2 s moves between them, at 200 Hz, ADIS16350
// nominal counts with the data sheet's white noise, as adisd's native stream would
// carry them (raw words and their scaling). For the benchmarks of long inputs
// (mpcal_make_long_session) and the tests that read every format.
#pragma once

#include "synth.hpp"

#include "mpcal/adis16350_regs.h"
#include "mpcal/can_layout.h"
#include "mpcal/candump.h"
#include "mpcal/recording.h"
#include "mpcal/sample.h"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace long_session
{

struct Rng {
	uint64_t s = 0x9E3779B97F4A7C15ull;
	double uniform()
	{
		s ^= s << 13;
		s ^= s >> 7;
		s ^= s << 17;
		return static_cast<double>(s >> 11) * (1.0 / 9007199254740992.0);
	}
	double gauss()
	{
		const double u = uniform() + 1e-300, v = uniform();
		return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * v);
	}
};

inline uint16_t word14(int counts)
{
	return static_cast<uint16_t>(0x8000u | (static_cast<unsigned>(counts) & 0x3FFFu));
}

// fmt: text, candump or recording; returns the number of samples written.
inline uint64_t write(const std::string &fmt, FILE *f, double hours)
{
	const double fs = 200.0, rest = 10.0, dwell = 20.0, move = 2.0;
	const uint64_t n = static_cast<uint64_t>(hours * 3600.0 * fs);
	const std::vector<Eigen::Vector3d> dirs = synth::paper39();
	const double acc_sd = ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * std::sqrt(fs / 2.0);
	const double gyr_sd = ADIS_GYRO_NOISE_DENSITY_DPS_RTHZ * std::sqrt(fs / 2.0);
	const Eigen::Vector3d gyro_bias(0.4, -0.3, 0.2);
	Rng rng;

	mpcal_can_config cfg;
	mpcal_can_config_default(&cfg);
	std::vector<uint8_t> recbuf(1 << 20);
	mpcal_rec_writer w;
	if (fmt == "recording") {
		mpcal_rec_writer_init(&w, recbuf.data(), recbuf.size(), mpcal_rec_sink_stdio, f);
		mpcal_rec_header h;
		std::memset(&h, 0, sizeof h);
		h.gyro_range_dps = 300;
		h.smpl_prd = 0x0007;
		h.sensor_rate_nominal_uhz = 204800000u;
		h.output_rate_uhz = 200000000u;
		std::strcpy(h.firmware_version, "mpcal_make_long_session");
		std::strcpy(h.source, "synthetic");
		mpcal_rec_writer_header(&w, &h);
	} else if (fmt == "text") {
		std::fputs("t,ax,ay,az,gx,gy,gz\n", f);
	}
	const double cycle = dwell + move;
	for (uint64_t i = 0; i < n; ++i) {
		const double t = static_cast<double>(i) / fs;
		Eigen::Vector3d up = dirs[0], rate = Eigen::Vector3d::Zero();
		if (t >= rest) {
			const double u = t - rest;
			const uint64_t k = static_cast<uint64_t>(u / cycle);
			const double in = u - static_cast<double>(k) * cycle;
			const Eigen::Vector3d &a = dirs[k % dirs.size()],
			                      &b = dirs[(k + 1) % dirs.size()];
			if (in < dwell) {
				up = a;
			} else {
				const double x = (in - dwell) / move;
				up = ((1 - x) * a + x * b).normalized();
				rate = Eigen::Vector3d(30.0, -20.0, 10.0);
			}
		}
		Eigen::Vector3d acc, gyr;
		for (int k = 0; k < 3; ++k) {
			acc[k] = up[k] + acc_sd * rng.gauss();
			gyr[k] = gyro_bias[k] + rate[k] + gyr_sd * rng.gauss();
		}
		if (fmt == "text") {
			std::fprintf(f, "%.3f,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f\n", t, acc[0], acc[1],
			             acc[2], gyr[0], gyr[1], gyr[2]);
			continue;
		}
		mpcal_sample s{};
		s.seq = static_cast<uint32_t>(i);
		s.t_ns = 1000000000ull + i * 5000000ull;
		s.present = MPCAL_P_ACCEL | MPCAL_P_GYRO | MPCAL_P_RAW(MPCAL_RAW_ACCEL_X) |
		            MPCAL_P_RAW(MPCAL_RAW_ACCEL_Y) | MPCAL_P_RAW(MPCAL_RAW_ACCEL_Z) |
		            MPCAL_P_RAW(MPCAL_RAW_GYRO_X) | MPCAL_P_RAW(MPCAL_RAW_GYRO_Y) |
		            MPCAL_P_RAW(MPCAL_RAW_GYRO_Z);
		for (int k = 0; k < 3; ++k) {
			const int ca = static_cast<int>(std::lround(acc[k] / ADIS_ACCEL_G_PER_LSB));
			const int cg =
			    static_cast<int>(std::lround(gyr[k] / ADIS_GYRO_DPS_PER_LSB_300));
			s.raw[MPCAL_RAW_ACCEL_X + k] = word14(ca);
			s.raw[MPCAL_RAW_GYRO_X + k] = word14(cg);
			s.accel[k] = ca * MPCAL_ACCEL_UNITS_PER_LSB;
			s.gyro[k] = cg * MPCAL_GYRO_UNITS_PER_LSB_300;
		}
		if (fmt == "recording") {
			if (mpcal_rec_writer_sample(&w, &s) == MPCAL_REC_E_FULL) {
				mpcal_rec_writer_flush(&w);
				mpcal_rec_writer_sample(&w, &s);
			}
			if (w.used > recbuf.size() / 2)
				mpcal_rec_writer_flush(&w);
			continue;
		}
		mpcal_can_frame fr[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
		const size_t m =
		    mpcal_can_pack_sample(&s, &cfg, fr, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
		for (size_t k = 0; k < m; ++k)
			mpcal_candump_write(f, s.t_ns / 1000, "can0", &fr[k]);
	}
	if (fmt == "recording")
		mpcal_rec_writer_flush(&w);
	return n;
}

} // namespace long_session
