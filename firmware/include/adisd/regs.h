/* mpcal/adis16350_regs.h for adisd's C files. Its adis_write_cmd trips
 * -Wsign-conversion under -fsanitize=undefined (GCC 12 promotes the shifted
 * uint16_t to int); until the header casts it, the warning is off for the
 * include only. */
#ifndef ADISD_REGS_H
#define ADISD_REGS_H

#if defined(__GNUC__) && !defined(__cplusplus)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wsign-conversion"
#endif
#include "mpcal/adis16350_regs.h"
#if defined(__GNUC__) && !defined(__cplusplus)
#pragma GCC diagnostic pop
#endif

#endif
