/* libFuzzer target: adisd's INI configuration, then the cross-field checks. */
#include <stdint.h>
#include <stdio.h>

#include "adisd/config.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	FILE *f = fmemopen((void *)(uintptr_t)data, size, "r");
	if (!f)
		return 0;
	struct adisd_options o;
	adisd_options_defaults(&o);
	char err[300];
	if (adisd_options_read_ini(&o, f, "fuzz.conf", err, sizeof err) == 0)
		adisd_options_validate(&o, err, sizeof err);
	fclose(f);
	return 0;
}
