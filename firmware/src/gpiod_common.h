/* Shared by the two libgpiod backends: chip name to path. */
#ifndef ADISD_GPIOD_COMMON_H
#define ADISD_GPIOD_COMMON_H

#include <stdio.h>
#include <string.h>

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

#endif
