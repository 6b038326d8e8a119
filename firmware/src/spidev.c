/* spidev backend (see adisd/spidev.h). */
#include "adisd/spidev.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

static int real_ioctl(int fd, unsigned long request, void *arg)
{
	return ioctl(fd, request, arg);
}

/* SPI_IOC_MESSAGE(n) for a frame count known only at run time: the macro's
 * char[n * size] type would be a variable-length array. */
static unsigned long spi_message_request(size_t n)
{
	return (unsigned long)_IOC(_IOC_WRITE, SPI_IOC_MAGIC, 0, SPI_MSGSIZE(n));
}

static int do_ioctl(struct adisd_spidev *d, unsigned long req, void *arg)
{
	int rc = d->ioctl_fn(d->fd, req, arg);
	return rc < 0 ? -errno : rc;
}

int adisd_spidev_init_fd(struct adisd_spidev *d, int fd, adisd_ioctl_fn fn, uint32_t max_speed_hz,
                         char *err, size_t errlen)
{
	memset(d, 0, sizeof(*d));
	d->fd = fd;
	d->ioctl_fn = fn ? fn : real_ioctl;
	uint8_t mode = SPI_MODE_3, bits = 8, rd8 = 0;
	uint32_t speed = max_speed_hz, rd32 = 0;
	int rc;
	if ((rc = do_ioctl(d, SPI_IOC_WR_MODE, &mode)) < 0 ||
	    (rc = do_ioctl(d, SPI_IOC_RD_MODE, &rd8)) < 0) {
		snprintf(err, errlen, "spidev: cannot set SPI mode 3: %s", strerror(-rc));
		return rc;
	}
	if ((rd8 & (SPI_CPOL | SPI_CPHA)) != SPI_MODE_3) {
		snprintf(err, errlen, "spidev: driver reports mode 0x%02x after setting mode 3",
		         rd8);
		return -EINVAL;
	}
	/* 8-bit words with 2-byte transfers: the wire format equals 16-bit words
	 * MSB first, and spi-bcm2835 (Raspberry Pi) only supports 8. */
	if ((rc = do_ioctl(d, SPI_IOC_WR_BITS_PER_WORD, &bits)) < 0) {
		snprintf(err, errlen, "spidev: cannot set 8 bits per word: %s", strerror(-rc));
		return rc;
	}
	if ((rc = do_ioctl(d, SPI_IOC_WR_MAX_SPEED_HZ, &speed)) < 0 ||
	    (rc = do_ioctl(d, SPI_IOC_RD_MAX_SPEED_HZ, &rd32)) < 0) {
		snprintf(err, errlen, "spidev: cannot set %u Hz: %s", (unsigned)max_speed_hz,
		         strerror(-rc));
		return rc;
	}
	d->max_speed_hz = rd32;
	return 0;
}

int adisd_spidev_open(struct adisd_spidev *d, const char *path, uint32_t max_speed_hz, char *err,
                      size_t errlen)
{
	int fd = open(path, O_RDWR | O_CLOEXEC);
	if (fd < 0) {
		int e = errno;
		snprintf(err, errlen, "cannot open %s: %s", path, strerror(e));
		return -e;
	}
	int rc = adisd_spidev_init_fd(d, fd, NULL, max_speed_hz, err, errlen);
	if (rc < 0)
		close(fd);
	return rc;
}

int adisd_spidev_reopen(struct adisd_spidev *d, const char *path, uint32_t max_speed_hz, char *err,
                        size_t errlen)
{
	/* A device that went away (USB-SPI bridge unplugged, driver rebound) leaves
	 * the old fd dead for good: only a fresh open can reach the new one. */
	const uint64_t ioctls = d->ioctls;
	if (d->fd >= 0)
		close(d->fd);
	d->fd = -1;
	int rc = adisd_spidev_open(d, path, max_speed_hz, err, errlen);
	if (rc < 0)
		d->fd = -1;
	d->ioctls = ioctls;
	return rc;
}

static void fill(struct spi_ioc_transfer *x, const uint8_t *tx, uint8_t *rx,
                 const struct mpcal_spi_timing *t, uint16_t delay_us, int cs_change)
{
	memset(x, 0, sizeof(*x));
	x->tx_buf = (uint64_t)(uintptr_t)tx;
	x->rx_buf = (uint64_t)(uintptr_t)rx;
	x->len = 2;
	x->speed_hz = t->sclk_hz;
	x->bits_per_word = 8;
	x->delay_usecs = delay_us;
	x->cs_change = (uint8_t)cs_change;
}

static int spidev_transfer(void *ctx, const uint16_t *tx, uint16_t *rx, size_t n,
                           const struct mpcal_spi_timing *t)
{
	struct adisd_spidev *d = ctx;
	if (n == 0 || n > MPCAL_SPI_MAX_FRAMES)
		return -EINVAL;
	for (size_t i = 0; i < n; i++) {
		d->tx[2 * i] = (uint8_t)(tx[i] >> 8);
		d->tx[2 * i + 1] = (uint8_t)(tx[i] & 0xFFu);
	}
	uint32_t delay = t->delay_after_us > 0xFFFFu ? 0xFFFFu : t->delay_after_us;
	int rc;
	if (t->cs_high_us <= ADISD_SPIDEV_KERNEL_CS_HIGH_US) {
		/* One message: the whole sample costs one system call. */
		for (size_t i = 0; i < n; i++)
			fill(&d->xfer[i], &d->tx[2 * i], &d->rx[2 * i], t, (uint16_t)delay,
			     i + 1 < n);
		d->ioctls++;
		rc = do_ioctl(d, spi_message_request(n), d->xfer);
		if (rc < 0)
			return rc;
		if ((size_t)rc != 2 * n)
			return -EIO;
	} else {
		/* The kernel cannot hold CS high longer than its default within a
		 * message, so each frame is its own message and the CS-high time is
		 * a sleep between them (it can only come out longer, never shorter). */
		for (size_t i = 0; i < n; i++) {
			fill(&d->xfer[i], &d->tx[2 * i], &d->rx[2 * i], t, (uint16_t)delay, 0);
			d->ioctls++;
			rc = do_ioctl(d, SPI_IOC_MESSAGE(1), &d->xfer[i]);
			if (rc < 0)
				return rc;
			if (rc != 2)
				return -EIO;
			if (i + 1 < n) {
				struct timespec ts = {0, (long)t->cs_high_us * 1000L};
				while (nanosleep(&ts, &ts) != 0 && errno == EINTR)
					;
			}
		}
	}
	for (size_t i = 0; i < n; i++)
		rx[i] = (uint16_t)(((uint16_t)d->rx[2 * i] << 8) | d->rx[2 * i + 1]);
	return 0;
}

static void spidev_close(void *ctx)
{
	struct adisd_spidev *d = ctx;
	if (d->fd >= 0)
		close(d->fd);
	d->fd = -1;
}

static const struct mpcal_spi_bus_ops spidev_ops = {spidev_transfer, spidev_close};

void adisd_spidev_bus(struct adisd_spidev *d, struct mpcal_spi_bus *out)
{
	out->ops = &spidev_ops;
	out->ctx = d;
}
