// Helpers for the emulator tests: a scenario from text, an SPI master that
// meets the datasheet timing of both modes unless told otherwise.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

extern "C" {
#include "mpcal/adis16350_emu.h"
#include "mpcal/adis16350_regs.h"
#include "mpcal/sample.h"
}

namespace emutest
{

struct ScenarioDeleter {
	void operator()(adis_emu_scenario *s) const
	{
		adis_emu_scenario_free(s);
	}
};
struct EmuDeleter {
	void operator()(adis_emu *e) const
	{
		adis_emu_destroy(e);
	}
};
using ScenarioPtr = std::unique_ptr<adis_emu_scenario, ScenarioDeleter>;
using EmuPtr = std::unique_ptr<adis_emu, EmuDeleter>;

inline ScenarioPtr parse(const std::string &text)
{
	adis_emu_scenario *sc = nullptr;
	char err[256];
	int rc = adis_emu_scenario_parse(text.c_str(), &sc, err, sizeof err);
	EXPECT_EQ(rc, 0) << err;
	return ScenarioPtr(sc);
}

inline ScenarioPtr load(const std::string &name)
{
	adis_emu_scenario *sc = nullptr;
	char err[256];
	const std::string path = std::string(MPCAL_SOURCE_DIR) + "/common/scenarios/" + name;
	int rc = adis_emu_scenario_load(path.c_str(), &sc, err, sizeof err);
	EXPECT_EQ(rc, 0) << err;
	return ScenarioPtr(sc);
}

// A static unit, white noise only, for register-level tests.
inline std::string static_scenario(double seconds, const std::string &extra = "")
{
	return "mpcal-scenario 1\n" + extra + "\nrest " + std::to_string(seconds) + "\n";
}

// SPI master on board time. The default timing (300 kHz, 110 us CS high) meets
// both the normal-mode limits (160 us period, 75 us stall) and the fast ones.
struct Master {
	adis_emu *e;
	uint64_t t = ADIS_POWERUP_NS + 1000;
	uint32_t sclk = 300000;
	uint64_t cs_high_ns = 110000;
	uint64_t delay_after_ns = 0;

	explicit Master(adis_emu *em) : e(em)
	{
	}

	uint64_t frame_ns() const
	{
		return (16000000000ull + sclk - 1) / sclk + delay_after_ns;
	}
	uint16_t frame(uint16_t mosi)
	{
		const uint64_t fall = t, rise = t + frame_ns();
		const uint16_t r = adis_emu_frame(e, fall, rise, sclk, mosi);
		t = rise + cs_high_ns;
		return r;
	}
	// read one register: its command, then a harmless read of SMPL_PRD that
	// clocks the reply out
	uint16_t read(uint8_t addr)
	{
		frame(adis_read_cmd(addr));
		return frame(adis_read_cmd(ADIS_REG_SMPL_PRD));
	}
	void write8(uint8_t baddr, uint8_t v)
	{
		frame(adis_write_cmd(baddr, v));
	}
	void write16(uint8_t addr, uint16_t v)
	{
		write8(addr, (uint8_t)(v & 0xFF));
		write8((uint8_t)(addr + 1), (uint8_t)(v >> 8));
	}
	void wait_ns(uint64_t ns)
	{
		t += ns;
	}
	void wait_until(uint64_t ns)
	{
		if (ns > t)
			t = ns;
	}
	// A short stall after a long frame: the first frame holds CS low hold_ns
	// longer, the second falls early_ns sooner than the default pacing.
	// Returns the second frame's MISO.
	uint16_t frame_after_long_frame(uint64_t hold_ns, uint64_t early_ns,
	                                uint16_t first_mosi = 0)
	{
		delay_after_ns = hold_ns;
		frame(first_mosi);
		delay_after_ns = 0;
		t -= early_ns;
		return frame(0);
	}
	void set_fast()
	{
		sclk = 2000000;
		cs_high_ns = 32000;
	}
	// the next data-ready edge after now, and move there
	uint64_t next_drdy()
	{
		uint64_t edge = 0;
		EXPECT_EQ(adis_emu_drdy_next_edge(e, t, &edge), 0);
		wait_until(edge + 1000);
		return edge;
	}
};

inline double mean(const std::vector<double> &v)
{
	double s = 0;
	for (double x : v)
		s += x;
	return s / (double)v.size();
}
inline double stddev(const std::vector<double> &v)
{
	const double m = mean(v);
	double s = 0;
	for (double x : v)
		s += (x - m) * (x - m);
	return std::sqrt(s / (double)(v.size() - 1));
}

} // namespace emutest
