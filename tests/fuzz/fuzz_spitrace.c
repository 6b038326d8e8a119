/* libFuzzer target: the recorded-SPI-trace parser, then a replay of what parsed
 * through the replay bus (the transfers sent back as recorded). */
#include <stdint.h>
#include <stdlib.h>

#include "fuzz_text.h"
#include "mpcal/spi_bus.h"
#include "mpcal/spi_trace.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	char *text = fuzz_text(data, size);
	if (!text)
		return 0;
	struct mpcal_spi_trace *tr = NULL;
	char err[256];
	if (mpcal_spi_trace_parse(text, "fuzz", &tr, err, sizeof err) == 0) {
		struct mpcal_spi_replay *rp = mpcal_spi_replay_open(tr, MPCAL_REPLAY_QUIET);
		if (rp) {
			struct mpcal_spi_bus bus;
			mpcal_spi_replay_bus(rp, &bus);
			for (size_t i = 0; i < tr->n_transfers; i++) {
				const struct mpcal_spi_trace_transfer *x = &tr->transfers[i];
				uint16_t rx[MPCAL_SPI_MAX_FRAMES];
				if (mpcal_spi_transfer(&bus, x->n ? tr->tx + x->first : NULL, rx,
				                       x->n, &x->timing) < 0)
					break;
			}
			bus.ops->close(bus.ctx); /* frees tr too */
		} else {
			mpcal_spi_trace_free(tr);
		}
	}
	free(text);
	return 0;
}
