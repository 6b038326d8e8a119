/* What the configuration's three files share: the key table (config_keys.c), the
 * INI reader (config_file.c) and the command line and checks (config.c). */
#ifndef ADISD_CONFIG_INTERNAL_H
#define ADISD_CONFIG_INTERNAL_H

#include "adisd/config.h"
#include "mpcal/quote.h"

/* One key: 0 ok, -1 bad value (why in *why), -2 unknown key. */
int adisd_config_set_key(struct adisd_options *o, const char *sec, const char *key, const char *v,
                         const char **why);
/* A decimal number in [lo, hi] (no sign, blank or leading zero): 0 or -1. */
int adisd_config_parse_u32(const char *v, uint32_t lo, uint32_t hi, uint32_t *out);
/* v into dst if it fits: 0 or -1. */
int adisd_config_copy_str(char *dst, size_t cap, const char *v);
/* What a value that failed looks like to a reader who meant a number ("" if nothing). */
const char *adisd_config_number_hint(const char *v);

/* A user's text in a message: control bytes escaped, long fields cut. */
struct adisd_quoted {
	char s[4 * MPCAL_QUOTE_MAX_SHOWN + 32];
};
struct adisd_quoted adisd_config_quote(const char *v);

#endif
