// Helpers shared by the formats tests: deterministic samples and field-wise
// comparison (the structs have tail padding, so no memcmp).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>

#include "mpcal/can_layout.h"
#include "mpcal/sample.h"

namespace fmt_test
{

// Small deterministic generator so failures reproduce.
struct Lcg {
	uint64_t s;
	explicit Lcg(uint64_t seed) : s(seed)
	{
	}
	uint32_t next()
	{
		s = s * 6364136223846793005ull + 1442695040888963407ull;
		return static_cast<uint32_t>(s >> 33);
	}
	int32_t range(int32_t lo, int32_t hi) // inclusive
	{
		uint64_t span = static_cast<uint64_t>(static_cast<int64_t>(hi) - lo) + 1u;
		return static_cast<int32_t>(lo + static_cast<int64_t>(next() % span));
	}
};

inline uint16_t word14(int32_t v, bool nd = true, bool ea = false)
{
	return static_cast<uint16_t>((static_cast<uint32_t>(v) & 0x3FFFu) | (nd ? 0x8000u : 0u) |
	                             (ea ? 0x4000u : 0u));
}
inline uint16_t word12(int32_t v, bool nd = true)
{
	return static_cast<uint16_t>((static_cast<uint32_t>(v) & 0x0FFFu) | (nd ? 0x8000u : 0u));
}

// A native, nominal-scale sample as adisd would produce it from raw counts.
inline mpcal_sample native_sample(uint32_t seq, uint64_t t_ns, Lcg &rng,
                                  int32_t gyro_upl = MPCAL_GYRO_UNITS_PER_LSB_300)
{
	mpcal_sample s;
	std::memset(&s, 0, sizeof(s));
	s.seq = seq;
	s.t_ns = t_ns;
	s.raw[MPCAL_RAW_SUPPLY] = word12(2730);
	for (int i = 0; i < 3; i++) {
		int32_t g = rng.range(-4000, 4000); // within +-327 deg/s at +-300
		if (gyro_upl != MPCAL_GYRO_UNITS_PER_LSB_300)
			g = rng.range(-8191, 8191);
		int32_t a = rng.range(-6000, 6000); // within +-16 g
		int32_t t = rng.range(-2048, 2047);
		s.raw[MPCAL_RAW_GYRO_X + i] = word14(g);
		s.raw[MPCAL_RAW_ACCEL_X + i] = word14(a);
		s.raw[MPCAL_RAW_TEMP_X + i] = word12(t);
		s.gyro[i] = g * gyro_upl;
		s.accel[i] = a * MPCAL_ACCEL_UNITS_PER_LSB;
	}
	s.raw[MPCAL_RAW_AUX_ADC] = word12(1234);
	s.present = MPCAL_P_RAW_ALL | MPCAL_P_ACCEL | MPCAL_P_GYRO;
	return s;
}

inline void expect_sample_eq(const mpcal_sample &a, const mpcal_sample &b)
{
	EXPECT_EQ(a.t_ns, b.t_ns);
	EXPECT_EQ(a.seq, b.seq);
	EXPECT_EQ(a.flags, b.flags);
	EXPECT_EQ(a.present, b.present);
	EXPECT_EQ(a.status, b.status);
	EXPECT_EQ(a.kf_sat, b.kf_sat);
	for (int i = 0; i < MPCAL_RAW_COUNT; i++)
		EXPECT_EQ(a.raw[i], b.raw[i]) << "raw[" << i << "]";
	for (int i = 0; i < 3; i++) {
		EXPECT_EQ(a.accel[i], b.accel[i]) << i;
		EXPECT_EQ(a.gyro[i], b.gyro[i]) << i;
		EXPECT_EQ(a.kf_acc[i], b.kf_acc[i]) << i;
		EXPECT_EQ(a.kf_vel[i], b.kf_vel[i]) << i;
		EXPECT_EQ(a.kf_pos[i], b.kf_pos[i]) << i;
	}
}

// HEALTH counters from the values of its fields, in the struct's order.
inline mpcal_can_health make_health(const uint32_t (&v)[14])
{
	mpcal_can_health h;
	std::memset(&h, 0, sizeof(h));
	h.missed_samples = v[0];
	h.spi_errors = v[1];
	h.can_drops = v[2];
	h.resyncs = v[3];
	h.recoveries = v[4];
	h.drdy_timeouts = v[5];
	h.alarm_samples = v[6];
	h.stale_samples = v[7];
	h.kf_saturations = v[8];
	h.supply_raw = static_cast<uint16_t>(v[9]);
	h.last_status = static_cast<uint16_t>(v[10]);
	h.smpl_prd = static_cast<uint16_t>(v[11]);
	h.sens_avg = static_cast<uint16_t>(v[12]);
	h.msc_ctrl_lo = static_cast<uint8_t>(v[13]);
	return h;
}

} // namespace fmt_test
