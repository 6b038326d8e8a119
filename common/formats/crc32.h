/* CRC-32 of the recording format; private to the formats library. */
#ifndef MPCAL_FORMATS_CRC32_H
#define MPCAL_FORMATS_CRC32_H

#include <stddef.h>
#include <stdint.h>

uint32_t mpcal_crc32(const void *data, size_t len);

#endif
