/* The spidev backend of struct mpcal_spi_bus: SPI mode 3, 8-bit words, one
 * 2-byte spi_ioc_transfer per 16-bit frame, cs_change on every frame except the
 * last, delay_usecs after each frame so the frame period meets the sensor's
 * limit. The kernel keeps CS high for its default cs_change_delay (10 us)
 * between frames and spidev cannot change that; when the caller asks for a
 * longer CS-high time (normal mode, 75 us stall) the transfer is split into one
 * ioctl per frame with a sleep in between.
 *
 * All ioctls go through a function pointer so a test can capture the exact
 * spi_ioc_transfer arrays without a device. */
#ifndef ADISD_SPIDEV_H
#define ADISD_SPIDEV_H

#include <linux/spi/spidev.h>
#include <stddef.h>
#include <stdint.h>

#include "mpcal/spi_bus.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The CS-high time the kernel's SPI core inserts when cs_change is set and no
 * cs_change_delay is given (drivers/spi/spi.c, _spi_transfer_cs_change_delay). */
#define ADISD_SPIDEV_KERNEL_CS_HIGH_US 10u

typedef int (*adisd_ioctl_fn)(int fd, unsigned long request, void *arg);

struct adisd_spidev {
	int fd;
	adisd_ioctl_fn ioctl_fn;
	uint32_t max_speed_hz; /* read back from the driver */
	uint64_t ioctls;       /* SPI_IOC_MESSAGE calls issued */
	struct spi_ioc_transfer xfer[MPCAL_SPI_MAX_FRAMES];
	uint8_t tx[2 * MPCAL_SPI_MAX_FRAMES];
	uint8_t rx[2 * MPCAL_SPI_MAX_FRAMES];
};

/* Configures an open fd (mode 3, 8 bits, max speed) through fn; fn NULL means
 * the real ioctl(2). 0 or a negative errno. */
int adisd_spidev_init_fd(struct adisd_spidev *d, int fd, adisd_ioctl_fn fn, uint32_t max_speed_hz,
                         char *err, size_t errlen);
/* Opens path and configures it. */
int adisd_spidev_open(struct adisd_spidev *d, const char *path, uint32_t max_speed_hz, char *err,
                      size_t errlen);
/* Closes the fd and opens path again, keeping the counters; after a failed
 * reopen fd is -1 and transfers fail until a later reopen succeeds. */
int adisd_spidev_reopen(struct adisd_spidev *d, const char *path, uint32_t max_speed_hz, char *err,
                        size_t errlen);
void adisd_spidev_bus(struct adisd_spidev *d, struct mpcal_spi_bus *out);

#ifdef __cplusplus
}
#endif
#endif
