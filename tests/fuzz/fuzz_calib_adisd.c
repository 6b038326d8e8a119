/* libFuzzer target: adisd's calibration-file reader (its JSON parser and the
 * fixed-point coefficients derived from what it accepts). */
#include <stdint.h>

#include "adisd/calib.h"
#include "mpcal/sample.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct adisd_calib c;
	char err[256];
	adisd_calib_parse((const char *)data, size, "fuzz.json", MPCAL_GYRO_UNITS_PER_LSB_300, &c,
	                  err, sizeof err);
	return 0;
}
