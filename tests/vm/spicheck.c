/* spicheck: an ordinary spidev + libgpiod client run in the VM against
 * spidev_cuse, independent of adisd. It proves the harness before adisd is
 * involved: the spidev ioctls set and read back, a register write and
 * read-back through SPI_IOC_MESSAGE, the emulator's timing rules reaching
 * through the ioctl layer (CS held low across two words is a stall
 * violation), and data-ready edges arriving at the configured sample rate
 * through gpio-sim.
 *
 * usage: spicheck /dev/spidev0.0 gpiochipN LINE
 * Prints one line per check; exit 0 when all pass.
 */
#include <errno.h>
#include <fcntl.h>
#include <gpiod.h>
#include <linux/spi/spidev.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <time.h>
#include <unistd.h>

#include "mpcal/adis16350_regs.h"

#define SCLK_HZ 1000000u
/* 16 clocks at 1 MHz + 15 us + the core's 10 us CS high = 41 us >= tDATARATE (fast mode). */
#define DELAY_US 15u

static int failures;

static void result(const char *name, int ok, const char *detail)
{
	printf("%s %s%s%s\n", ok ? "ok  " : "FAIL", name, detail ? ": " : "", detail ? detail : "");
	if (!ok)
		failures++;
}

/* n frames, one transfer each; cs_change between them unless hold_cs. */
static int xfer(int fd, const uint16_t *tx, uint16_t *rx, unsigned n, int hold_cs)
{
	struct spi_ioc_transfer x[8];
	uint8_t tb[16], rb[16];
	memset(x, 0, sizeof x);
	for (unsigned i = 0; i < n; i++) {
		tb[2 * i] = (uint8_t)(tx[i] >> 8);
		tb[2 * i + 1] = (uint8_t)tx[i];
		x[i].tx_buf = (uint64_t)(uintptr_t)&tb[2 * i];
		x[i].rx_buf = (uint64_t)(uintptr_t)&rb[2 * i];
		x[i].len = 2;
		x[i].speed_hz = SCLK_HZ;
		x[i].bits_per_word = 8;
		x[i].delay_usecs = DELAY_US;
		x[i].cs_change = (uint8_t)(!hold_cs && i + 1 < n);
	}
	int rc = ioctl(fd, SPI_IOC_MESSAGE(n), x);
	if (rc != (int)(2 * n))
		return -1;
	for (unsigned i = 0; i < n; i++)
		rx[i] = (uint16_t)((rb[2 * i] << 8) | rb[2 * i + 1]);
	return 0;
}

static int read_reg(int fd, uint8_t addr, uint16_t *val)
{
	uint16_t tx[2] = {adis_read_cmd(addr), 0}, rx[2];
	if (xfer(fd, tx, rx, 2, 0))
		return -1;
	*val = rx[1];
	return 0;
}

static double now_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec / 1e9;
}

int main(int argc, char **argv)
{
	if (argc != 4) {
		fprintf(stderr, "usage: spicheck /dev/spidevB.C gpiochipN LINE\n");
		return 2;
	}
	char buf[160];
	int fd = open(argv[1], O_RDWR);
	result("open spidev", fd >= 0, fd < 0 ? strerror(errno) : argv[1]);
	if (fd < 0)
		return 1;

	uint8_t mode = SPI_MODE_3, bits = 8, rmode = 0, rbits = 0;
	uint32_t speed = SCLK_HZ, rspeed = 0;
	int ok = ioctl(fd, SPI_IOC_WR_MODE, &mode) == 0 &&
	         ioctl(fd, SPI_IOC_RD_MODE, &rmode) == 0 && rmode == SPI_MODE_3;
	result("SPI_IOC_WR/RD_MODE 3", ok, NULL);
	ok = ioctl(fd, SPI_IOC_WR_BITS_PER_WORD, &bits) == 0 &&
	     ioctl(fd, SPI_IOC_RD_BITS_PER_WORD, &rbits) == 0 && rbits == 8;
	result("SPI_IOC_WR/RD_BITS_PER_WORD 8", ok, NULL);
	ok = ioctl(fd, SPI_IOC_WR_MAX_SPEED_HZ, &speed) == 0 &&
	     ioctl(fd, SPI_IOC_RD_MAX_SPEED_HZ, &rspeed) == 0 && rspeed == SCLK_HZ;
	result("SPI_IOC_WR/RD_MAX_SPEED_HZ", ok, NULL);
	uint8_t bad = 7;
	result("bits per word 7 refused",
	       ioctl(fd, SPI_IOC_WR_BITS_PER_WORD, &bad) < 0 && errno == EINVAL, NULL);
	result("unknown ioctl refused", ioctl(fd, _IO('k', 99)) < 0 && errno == ENOTTY, NULL);

	/* The part ignores SPI until its power-on time has passed. */
	struct timespec pw = {0, (long)ADIS_POWERUP_NS + 50000000L};
	nanosleep(&pw, NULL);

	/* A write then read-back of an offset register (byte writes, pipelined read). */
	uint16_t tx[3] = {adis_write_cmd(ADIS_REG_XACCL_OFF, 0x5A),
	                  adis_read_cmd(ADIS_REG_XACCL_OFF), 0};
	uint16_t rx[3] = {0, 0, 0};
	ok = xfer(fd, tx, rx, 3, 0) == 0;
	snprintf(buf, sizeof buf, "wrote 0x5A, read 0x%04x", rx[2]);
	result("XACCL_OFF write + read-back", ok && (rx[2] & 0xFFu) == 0x5A, buf);
	tx[0] = adis_write_cmd(ADIS_REG_XACCL_OFF, 0x00);
	xfer(fd, tx, rx, 1, 0);

	uint16_t status = 0;
	ok = read_reg(fd, ADIS_REG_STATUS, &status) == 0;
	snprintf(buf, sizeof buf, "STATUS 0x%04x", status);
	result("STATUS clean after well-timed frames", ok && !(status & ADIS_STATUS_SPI_FAIL), buf);

	/* CS held low across two words: the SPI core does not raise CS between
	 * transfers without cs_change, so the second word has no stall time. */
	tx[0] = adis_read_cmd(ADIS_REG_SMPL_PRD);
	tx[1] = adis_read_cmd(ADIS_REG_SMPL_PRD);
	xfer(fd, tx, rx, 2, 1);
	ok = read_reg(fd, ADIS_REG_STATUS, &status) == 0;
	snprintf(buf, sizeof buf, "STATUS 0x%04x", status);
	result("CS held low across words flags SPI_FAIL", ok && (status & ADIS_STATUS_SPI_FAIL),
	       buf);

	uint16_t smpl = 0;
	read_reg(fd, ADIS_REG_SMPL_PRD, &smpl);
	double period = ((smpl & ADIS_SMPL_PRD_NS_MASK) + 1u) *
	                ((smpl & ADIS_SMPL_PRD_SLOW_TB) ? ADIS_TB_SLOW_S : ADIS_TB_FAST_S);

	/* Data-ready on DIO1, active high: edges on the gpio-sim line. */
	struct gpiod_chip *chip = gpiod_chip_open_by_name(argv[2]);
	struct gpiod_line *line = chip ? gpiod_chip_get_line(chip, (unsigned)atoi(argv[3])) : NULL;
	ok = line && gpiod_line_request_rising_edge_events(line, "spicheck") == 0;
	result("gpiod rising-edge request", ok, argv[2]);
	if (!ok)
		return 1;
	tx[0] = adis_write_cmd(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
	xfer(fd, tx, rx, 1, 0);
	enum { N = 41 };
	struct timespec t[N];
	int got = 0;
	double t0 = now_s();
	while (got < N && now_s() - t0 < 5.0) {
		struct timespec to = {1, 0};
		if (gpiod_line_event_wait(line, &to) != 1)
			break;
		struct gpiod_line_event ev;
		if (gpiod_line_event_read(line, &ev) == 0 &&
		    ev.event_type == GPIOD_LINE_EVENT_RISING_EDGE)
			t[got++] = ev.ts;
		/* Read the outputs, as a driver would, so every sample is consumed. */
		uint16_t o;
		read_reg(fd, ADIS_REG_ZACCL_OUT, &o);
	}
	double mean = 0;
	if (got == N) {
		double a = (double)t[0].tv_sec + (double)t[0].tv_nsec / 1e9;
		double b = (double)t[N - 1].tv_sec + (double)t[N - 1].tv_nsec / 1e9;
		mean = (b - a) / (N - 1);
	}
	snprintf(buf, sizeof buf,
	         "%d edges, mean interval %.4f ms, expected %.4f ms (SMPL_PRD 0x%04x)", got,
	         mean * 1e3, period * 1e3, smpl);
	result("data-ready edges at the sample rate",
	       got == N && mean > period * 0.98 && mean < period * 1.02, buf);

	/* Data-ready off again: no more edges. */
	tx[0] = adis_write_cmd(ADIS_REG_MSC_CTRL, 0);
	xfer(fd, tx, rx, 1, 0);
	struct timespec settle = {0, 20000000L};
	nanosleep(&settle, NULL);
	while (1) {
		struct timespec zero = {0, 0};
		struct gpiod_line_event ev;
		if (gpiod_line_event_wait(line, &zero) != 1 || gpiod_line_event_read(line, &ev))
			break;
	}
	struct timespec to = {0, 200000000L};
	result("no edges with data-ready disabled", gpiod_line_event_wait(line, &to) == 0, NULL);

	gpiod_chip_close(chip);
	close(fd);
	printf("spicheck: %d failed\n", failures);
	return failures ? 1 : 0;
}
