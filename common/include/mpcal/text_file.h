/* Reading a whole text file (a scenario, an SPI trace) into memory. */
#ifndef MPCAL_TEXT_FILE_H
#define MPCAL_TEXT_FILE_H

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Reads the file at path into a NUL-terminated buffer (*text, freed by the
 * caller) of *len bytes. Returns 0, or: the negated errno of fopen; -ENOMEM;
 * -EFBIG if the file is larger than max_bytes; -EIO on a read error; -EINVAL if
 * it holds a NUL byte (not a text file). *text is NULL on error. */
static inline int mpcal_read_text_file(const char *path, size_t max_bytes, char **text, size_t *len)
{
	*text = NULL;
	*len = 0;
	FILE *f = fopen(path, "rb");
	if (!f)
		return -errno;
	size_t cap = 1 << 16, n = 0;
	char *buf = malloc(cap);
	int rc = buf ? 0 : -ENOMEM;
	while (!rc) {
		if (n + 1 >= cap) {
			if (cap > max_bytes) {
				rc = -EFBIG;
				break;
			}
			char *nb = realloc(buf, cap * 2);
			if (!nb) {
				rc = -ENOMEM;
				break;
			}
			buf = nb;
			cap *= 2;
		}
		const size_t got = fread(buf + n, 1, cap - n - 1, f);
		n += got;
		if (got == 0)
			break;
	}
	if (!rc && ferror(f))
		rc = -EIO;
	fclose(f);
	if (!rc && memchr(buf, '\0', n))
		rc = -EINVAL;
	if (rc) {
		free(buf);
		return rc;
	}
	buf[n] = '\0';
	*text = buf;
	*len = n;
	return 0;
}

#endif
