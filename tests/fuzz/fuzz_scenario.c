/* libFuzzer target: the emulator's scenario language, then the truth at a few
 * instants of what parsed (kinematics over every segment kind it built). */
#include <stdint.h>
#include <stdlib.h>

#include "fuzz_text.h"
#include "mpcal/adis16350_emu.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	char *text = fuzz_text(data, size);
	if (!text)
		return 0;
	struct adis_emu_scenario *sc = NULL;
	char err[256];
	if (adis_emu_scenario_parse(text, &sc, err, sizeof err) == 0 && sc) {
		const uint64_t end = adis_emu_scenario_duration_ns(sc);
		struct adis_emu_truth truth;
		for (int k = 0; k <= 8; k++)
			adis_emu_scenario_truth_at(sc, end / 8u * (uint64_t)k, &truth);
		adis_emu_scenario_free(sc);
	}
	free(text);
	return 0;
}
