/* The fuzz input as a NUL-terminated string, for the parsers of text formats. */
#ifndef MPCAL_FUZZ_TEXT_H
#define MPCAL_FUZZ_TEXT_H

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* A malloc'ed copy of data with a NUL after it (NULL when out of memory). */
static inline char *fuzz_text(const uint8_t *data, size_t size)
{
	char *text = malloc(size + 1);
	if (text) {
		memcpy(text, data, size);
		text[size] = '\0';
	}
	return text;
}

#endif
