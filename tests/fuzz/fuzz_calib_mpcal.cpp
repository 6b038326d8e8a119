// libFuzzer target: mpcal's calibration-file reader (host/core/calibration.cpp and
// calibration_json.cpp). A file it refuses is an InputError; any other exception
// escapes and is a finding.
#include "core/calibration.hpp"
#include "core/errors.hpp"

#include <cstddef>
#include <cstdint>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	try {
		mpcal::Calibration::parse(
		    std::string_view(reinterpret_cast<const char *>(data), size), "fuzz.json");
	} catch (const mpcal::InputError &) {
	}
	return 0;
}
