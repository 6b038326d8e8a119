/* struct mpcal_spi_bus on top of the emulator: turns a transfer into frames on
 * a virtual clock, so the firmware runs against the emulator faster than real
 * time. */
#include <errno.h>
#include <stdlib.h>

#include "mpcal/adis16350_emu.h"

struct emu_bus {
	struct adis_emu *e;
	uint64_t *now;
};

static int emu_bus_transfer(void *ctx, const uint16_t *tx, uint16_t *rx, size_t n,
                            const struct mpcal_spi_timing *t)
{
	struct emu_bus *b = ctx;
	if (!tx || !t || n > MPCAL_SPI_MAX_FRAMES)
		return -EINVAL;
	if (t->sclk_hz == 0)
		return -EINVAL;
	/* 16 clocks, rounded up to whole ns */
	const uint64_t clocks_ns = (16000000000ull + t->sclk_hz - 1u) / t->sclk_hz;
	uint64_t now = *b->now;
	for (size_t i = 0; i < n; i++) {
		const uint64_t fall = now;
		const uint64_t rise = fall + clocks_ns + (uint64_t)t->delay_after_us * 1000u;
		const uint16_t w = adis_emu_frame(b->e, fall, rise, t->sclk_hz, tx[i]);
		if (rx)
			rx[i] = w;
		now = rise + (uint64_t)t->cs_high_us * 1000u;
	}
	*b->now = now;
	return 0;
}

static void emu_bus_close(void *ctx)
{
	free(ctx);
}

static const struct mpcal_spi_bus_ops emu_bus_ops = {
    .transfer = emu_bus_transfer,
    .close = emu_bus_close,
};

int adis_emu_spi_bus_open(struct mpcal_spi_bus *out, struct adis_emu *e, uint64_t *virtual_now_ns)
{
	if (!out || !e || !virtual_now_ns)
		return -EINVAL;
	struct emu_bus *b = malloc(sizeof *b);
	if (!b)
		return -ENOMEM;
	b->e = e;
	b->now = virtual_now_ns;
	out->ops = &emu_bus_ops;
	out->ctx = b;
	return 0;
}
