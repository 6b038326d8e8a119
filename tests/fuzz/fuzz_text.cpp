// libFuzzer target: mpcal's text / CSV session reader (host/core/text_input.cpp)
// from memory. The first byte picks one of the option sets a user would give
// (columns from a header or the default, explicit columns with a rate and a
// skipped field, raw counts, --skip-bad-lines); the rest is the text. Bad input is
// an InputError; any other exception escapes and is a finding.
#include "core/errors.hpp"
#include "core/text_input.hpp"

#include <cstddef>
#include <cstdint>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

namespace
{

struct OptionSet {
	mpcal::TextInputOptions text;
	mpcal::UnitOptions units;
};

OptionSet option_set(unsigned which)
{
	OptionSet o;
	switch (which % 5) {
	case 0: // columns from a header line, else t,ax,ay,az
		break;
	case 1:
		o.text.columns = "t,ax,ay,az,gx,gy,gz,temp";
		o.text.time_scale = 1e-3;
		break;
	case 2:
		o.text.columns = "_,ax,ay,az,gx,gy,gz";
		o.text.rate_hz = 200.0;
		o.units.accel_unit = "m/s2";
		o.units.gyro_unit = "rad/s";
		break;
	case 3: // imu_tk's raw counts
		o.units.accel_unit = "counts";
		o.units.accel_offset = 32768;
		o.units.accel_lsb = 0.000244140625;
		break;
	default:
		o.text.skip_bad_lines = true;
		break;
	}
	return o;
}

} // namespace

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	if (size == 0)
		return 0;
	const OptionSet o = option_set(data[0]);
	try {
		mpcal::parse_text(reinterpret_cast<const char *>(data) + 1, size - 1, "fuzz.csv",
		                  o.text, mpcal::resolve_units(o.units));
	} catch (const mpcal::Error &) {
		// bad input (65) or a usage error such as a session without time column or
		// --rate (64): the messages mpcal prints; anything else escaping is a finding
	}
	return 0;
}
