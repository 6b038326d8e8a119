/* libFuzzer target: a candump -l log through the line reader and the adisd CAN
 * decoder, as mpcal reads one. Every input must end in frames, clean errors or
 * samples that keep the decoder's order promise (can_order_check.h); a crash,
 * a sanitizer report, a broken promise or a hang is a finding. */
#include <stdint.h>
#include <stdio.h>

#include "can_order_check.h"
#include "mpcal/can_layout.h"
#include "mpcal/candump.h"
#include "mpcal/sample.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static struct mpcal_can_decoder decoder; /* about 118 KiB: not on the stack */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	FILE *f = fmemopen((void *)(uintptr_t)data, size, "rb");
	if (!f)
		return 0;
	struct mpcal_candump_reader reader;
	mpcal_candump_reader_init(&reader, f);
	struct mpcal_can_config cfg;
	mpcal_can_config_default(&cfg);
	mpcal_can_decoder_init(&decoder, &cfg, 0);
	struct mpcal_candump_record rec;
	struct mpcal_candump_error err;
	struct can_order_check check = {0};
	int rc;
	unsigned errors = 0;
	while ((rc = mpcal_candump_read(&reader, &rec, &err)) != 0 && errors < 1000) {
		if (rc < 0) {
			errors++;
			continue;
		}
		mpcal_can_decoder_push(&decoder, &rec.frame);
		can_order_check_pop_all(&check, &decoder);
	}
	mpcal_can_decoder_flush(&decoder);
	can_order_check_end(&check, &decoder);
	fclose(f);
	/* a lone line, as the reader's own parser sees it */
	mpcal_candump_parse_line((const char *)data, size, &rec, &err);
	return 0;
}
