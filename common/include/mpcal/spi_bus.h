/* The SPI bus interface every ADIS16350 backend implements: spidev, the
 * emulator, the trace recorder (which wraps another bus) and trace replay.
 *
 * A transfer is a run of 16-bit frames. For each frame the backend lowers CS,
 * clocks 16 bits at sclk_hz (MSB first, SPI mode 3), waits delay_after_us with
 * CS still low, then raises CS and keeps it high for at least cs_high_us
 * before the next frame. rx[i] is what the sensor shifted out during frame i
 * (for a read command that is the reply to frame i-1: the ADIS16350 pipelines).
 */
#ifndef MPCAL_SPI_BUS_H
#define MPCAL_SPI_BUS_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

struct mpcal_spi_timing {
	uint32_t sclk_hz;
	uint32_t delay_after_us; /* CS low after the 16th clock */
	uint32_t cs_high_us;     /* CS high between frames */
};

/* Upper bound on frames per transfer, so no backend has to allocate per call. */
#define MPCAL_SPI_MAX_FRAMES 64u

struct mpcal_spi_bus_ops {
	/* 0 on success, a negative errno on failure (the frames are then undefined). */
	int (*transfer)(void *ctx, const uint16_t *tx, uint16_t *rx, size_t n,
	                const struct mpcal_spi_timing *timing);
	void (*close)(void *ctx);
};

struct mpcal_spi_bus {
	const struct mpcal_spi_bus_ops *ops;
	void *ctx;
};

static inline int mpcal_spi_transfer(const struct mpcal_spi_bus *bus, const uint16_t *tx,
                                     uint16_t *rx, size_t n, const struct mpcal_spi_timing *t)
{
	return bus->ops->transfer(bus->ctx, tx, rx, n, t);
}

#ifdef __cplusplus
}
#endif
#endif
