// libFuzzer target: both calibration readers on one input, adisd's (firmware/src/
// calib.c, json.c) and mpcal's (host/core/calibration.cpp). They follow one grammar
// (common/formats/README.md, "Calibration file"), so they must accept and refuse
// the same files: a disagreement prints both verdicts and aborts, and is a finding.
#include "adisd/calib.h"
#include "core/calibration.hpp"
#include "core/errors.hpp"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	const char *text = reinterpret_cast<const char *>(data);
	adisd_calib c;
	char err[256] = "";
	const bool adisd = adisd_calib_parse(text, size, "fuzz.json", MPCAL_GYRO_UNITS_PER_LSB_300,
	                                     &c, err, sizeof err) == 0;
	std::string why;
	bool mpcal = true;
	try {
		mpcal::Calibration::parse(std::string_view(text, size), "fuzz.json");
	} catch (const mpcal::InputError &e) {
		mpcal = false;
		why = e.what();
	}
	if (adisd != mpcal) {
		std::fprintf(stderr,
		             "the calibration readers disagree: adisd %s%s%s, mpcal %s%s%s\n",
		             adisd ? "accepts" : "refuses (", adisd ? "" : err, adisd ? "" : ")",
		             mpcal ? "accepts" : "refuses (", why.c_str(), mpcal ? "" : ")");
		std::abort();
	}
	return 0;
}
