/* Built when libgpiod was not found at configure time: --drdy is refused with
 * a clear message, the timer fallback still works. */
#include <errno.h>
#include <stdio.h>

#include "adisd/drdy.h"

int adisd_gpiod_api_version(void)
{
	return 0;
}

int adisd_drdy_gpiod_open(struct adisd_drdy *out, const char *chip, unsigned int line, char *err,
                          size_t errlen)
{
	(void)out;
	snprintf(err, errlen, "adisd was built without libgpiod: cannot use data-ready %s:%u", chip,
	         line);
	return -ENOTSUP;
}

int adisd_gpio_reset_pulse(const char *chip, unsigned int line, int64_t pulse_ns, char *err,
                           size_t errlen)
{
	(void)pulse_ns;
	snprintf(err, errlen, "adisd was built without libgpiod: cannot pulse reset %s:%u", chip,
	         line);
	return -ENOTSUP;
}
