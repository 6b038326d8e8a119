// The device the conformance tests talk to: a quiet static scenario (no bias
// instability), the emulator and an SPI master at the datasheet timing.
#pragma once

#include "emu_test_util.hpp"

namespace emutest
{

inline const char *const kQuiet = "accel bias_instability 0 1\ngyro bias_instability 0 1\n";

struct Dev {
	ScenarioPtr sc;
	EmuPtr e;
	Master m;
	explicit Dev(const std::string &extra = "", double seconds = 60, uint64_t seed = 1)
	    : sc(parse(static_scenario(seconds, std::string(kQuiet) + extra))),
	      e(adis_emu_create(sc.get(), seed)), m(e.get())
	{
	}
	adis_emu_stats stats() const
	{
		adis_emu_stats s;
		adis_emu_get_stats(e.get(), &s);
		return s;
	}
};

} // namespace emutest
