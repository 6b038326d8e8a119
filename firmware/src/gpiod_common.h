/* Shared by the two libgpiod backends (gpiod_v1.c, gpiod_v2.c), which include it
 * after their own <gpiod.h>: chip names, opening a chip, the reset pulse's hold.
 * gpiod_chip_open and gpiod_chip_close are the same in both library versions. */
#ifndef ADISD_GPIOD_COMMON_H
#define ADISD_GPIOD_COMMON_H

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

/* "gpiochip0" or "0" or "/dev/gpiochip0" -> "/dev/gpiochip0". */
static inline void adisd_gpiochip_path(const char *chip, char *out, size_t outlen)
{
	if (chip[0] == '/')
		snprintf(out, outlen, "%s", chip);
	else if (chip[0] >= '0' && chip[0] <= '9')
		snprintf(out, outlen, "/dev/gpiochip%s", chip);
	else
		snprintf(out, outlen, "/dev/%s", chip);
}

/* The chip by name, its path in path; NULL with the message and *rc = -errno. */
static inline struct gpiod_chip *adisd_gpiochip_open(const char *chip, char *path, size_t pathlen,
                                                     char *err, size_t errlen, int *rc)
{
	adisd_gpiochip_path(chip, path, pathlen);
	struct gpiod_chip *c = gpiod_chip_open(path);
	if (!c) {
		const int e = errno;
		snprintf(err, errlen, "cannot open GPIO chip %s: %s", path, strerror(e));
		*rc = -e;
	}
	return c;
}

/* RST held low for pulse_ns, through signals. */
static inline void adisd_hold_reset(int64_t pulse_ns)
{
	struct timespec ts = {(time_t)(pulse_ns / 1000000000LL), (long)(pulse_ns % 1000000000LL)};
	while (nanosleep(&ts, &ts) != 0 && errno == EINTR)
		;
}

#endif
