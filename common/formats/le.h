/* Little-endian byte access, private to the formats library: every wire and
 * file format here is little-endian regardless of the host.
 *
 * mpcal_put_le16/32/64(p, v) store v at p, mpcal_get_le16/32/64(p) load it;
 * mpcal_put_le16s/mpcal_get_le16s the same for int16. */
#ifndef MPCAL_FORMATS_LE_H
#define MPCAL_FORMATS_LE_H

#include <stdint.h>
#include <string.h>

/* On a little-endian host a field is one unaligned store or load (memcpy
 * compiles to it); elsewhere byte by byte. */
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
#define MPCAL_LE_HOST 1
#endif

static inline void mpcal_le_store_bytes(uint8_t *p, uint64_t v, unsigned bytes)
{
	for (unsigned i = 0; i < bytes; i++)
		p[i] = (uint8_t)((v >> (8u * i)) & 0xFFu);
}

static inline uint64_t mpcal_le_load_bytes(const uint8_t *p, unsigned bytes)
{
	uint64_t v = 0;
	for (unsigned i = 0; i < bytes; i++)
		v |= (uint64_t)p[i] << (8u * i);
	return v;
}

#ifdef MPCAL_LE_HOST
#define MPCAL_LE_STORE(p, v)      memcpy((p), &(v), sizeof(v))
#define MPCAL_LE_LOAD(p, v, bits) memcpy(&(v), (p), sizeof(v))
#else
#define MPCAL_LE_STORE(p, v)      mpcal_le_store_bytes((p), (v), sizeof(v))
#define MPCAL_LE_LOAD(p, v, bits) ((v) = (uint##bits##_t)mpcal_le_load_bytes((p), sizeof(v)))
#endif

/* mpcal_put_leN and mpcal_get_leN for one width. */
#define MPCAL_LE_ACCESSORS(bits)                                                                   \
	static inline void mpcal_put_le##bits(uint8_t *p, uint##bits##_t v)                        \
	{                                                                                          \
		MPCAL_LE_STORE(p, v);                                                              \
	}                                                                                          \
	static inline uint##bits##_t mpcal_get_le##bits(const uint8_t *p)                          \
	{                                                                                          \
		uint##bits##_t v;                                                                  \
		MPCAL_LE_LOAD(p, v, bits);                                                         \
		return v;                                                                          \
	}
MPCAL_LE_ACCESSORS(16)
MPCAL_LE_ACCESSORS(32)
MPCAL_LE_ACCESSORS(64)
#undef MPCAL_LE_ACCESSORS

static inline void mpcal_put_le16s(uint8_t *p, int16_t v)
{
	mpcal_put_le16(p, (uint16_t)v);
}

static inline int16_t mpcal_get_le16s(const uint8_t *p)
{
	return (int16_t)mpcal_get_le16(p);
}

#endif
