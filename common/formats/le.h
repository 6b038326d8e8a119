/* Little-endian byte access, private to the formats library: every wire and
 * file format here is little-endian regardless of the host. */
#ifndef MPCAL_FORMATS_LE_H
#define MPCAL_FORMATS_LE_H

#include <stdint.h>
#include <string.h>

/* On a little-endian host a field is one unaligned store or load (memcpy
 * compiles to it); elsewhere byte by byte. */
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define MPCAL_LE_HOST 1
#endif

static inline void mpcal_put_le16(uint8_t *p, uint16_t v)
{
#ifdef MPCAL_LE_HOST
	memcpy(p, &v, sizeof v);
#else
	p[0] = (uint8_t)(v & 0xFFu);
	p[1] = (uint8_t)(v >> 8);
#endif
}

static inline void mpcal_put_le32(uint8_t *p, uint32_t v)
{
#ifdef MPCAL_LE_HOST
	memcpy(p, &v, sizeof v);
#else
	for (unsigned i = 0; i < 4; i++)
		p[i] = (uint8_t)((v >> (8u * i)) & 0xFFu);
#endif
}

static inline void mpcal_put_le64(uint8_t *p, uint64_t v)
{
#ifdef MPCAL_LE_HOST
	memcpy(p, &v, sizeof v);
#else
	for (unsigned i = 0; i < 8; i++)
		p[i] = (uint8_t)((v >> (8u * i)) & 0xFFu);
#endif
}

static inline uint16_t mpcal_get_le16(const uint8_t *p)
{
#ifdef MPCAL_LE_HOST
	uint16_t v;
	memcpy(&v, p, sizeof v);
	return v;
#else
	return (uint16_t)(p[0] | (uint16_t)(p[1] << 8));
#endif
}

static inline uint32_t mpcal_get_le32(const uint8_t *p)
{
#ifdef MPCAL_LE_HOST
	uint32_t v;
	memcpy(&v, p, sizeof v);
	return v;
#else
	uint32_t v = 0;
	for (unsigned i = 0; i < 4; i++)
		v |= (uint32_t)p[i] << (8u * i);
	return v;
#endif
}

static inline uint64_t mpcal_get_le64(const uint8_t *p)
{
#ifdef MPCAL_LE_HOST
	uint64_t v;
	memcpy(&v, p, sizeof v);
	return v;
#else
	uint64_t v = 0;
	for (unsigned i = 0; i < 8; i++)
		v |= (uint64_t)p[i] << (8u * i);
	return v;
#endif
}

static inline void mpcal_put_le16s(uint8_t *p, int16_t v)
{
	mpcal_put_le16(p, (uint16_t)v);
}

static inline int16_t mpcal_get_le16s(const uint8_t *p)
{
	return (int16_t)mpcal_get_le16(p);
}

#endif
