/* Input quoted for a message: what a user's file or command line holds is shown
 * without letting it act on the terminal, and without flooding it. */
#ifndef MPCAL_QUOTE_H
#define MPCAL_QUOTE_H

#include <stddef.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The longest part of a field a message shows. */
#define MPCAL_QUOTE_MAX_SHOWN 64u

/* Writes src (len bytes, NULs included) into dst as printable ASCII: a byte
 * outside 0x20..0x7E, a backslash and a double quote become \xHH, \\ and \"
 * (so escape sequences, a UTF-8 BOM and invalid UTF-8 are visible and inert),
 * and only the first max_shown bytes are shown, followed by "... (N bytes)".
 * Always NUL-terminated when cap > 0; returns dst. A cap of 4 * max_shown + 32
 * always holds the whole result. */
static inline const char *mpcal_quote(char *dst, size_t cap, const char *src, size_t len,
                                      size_t max_shown)
{
	static const char hex[] = "0123456789abcdef";
	size_t o = 0;
	if (cap == 0)
		return dst;
	const size_t shown = len < max_shown ? len : max_shown;
	for (size_t i = 0; i < shown; i++) {
		const unsigned char c = (unsigned char)src[i];
		char esc[4];
		size_t n = 0;
		if (c == '\\' || c == '"') {
			esc[n++] = '\\';
			esc[n++] = (char)c;
		} else if (c < 0x20 || c > 0x7E) {
			esc[n++] = '\\';
			esc[n++] = 'x';
			esc[n++] = hex[c >> 4];
			esc[n++] = hex[c & 15u];
		} else {
			esc[n++] = (char)c;
		}
		if (o + n >= cap)
			break;
		for (size_t k = 0; k < n; k++)
			dst[o++] = esc[k];
	}
	dst[o] = '\0';
	if (shown < len && o < cap)
		snprintf(dst + o, cap - o, "... (%zu bytes)", len);
	return dst;
}

#ifdef __cplusplus
}
#endif

#endif
