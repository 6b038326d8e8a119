/* CRC-32 (the zlib/PNG one) of the formats library (common/formats/crc32.c):
 * the native recording's record check, and adisd's calibration id. */
#ifndef MPCAL_CRC32_H
#define MPCAL_CRC32_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

uint32_t mpcal_crc32(const void *data, size_t len);

#ifdef __cplusplus
}
#endif

#endif
