/* Reading a whole text file (a scenario, an SPI trace) into memory. */
#ifndef MPCAL_TEXT_FILE_H
#define MPCAL_TEXT_FILE_H

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mpcal/user_file.h"

/* Reads the file at path into a NUL-terminated buffer (*text, freed by the
 * caller) of *len bytes. The path is opened as mpcal_open_user_file opens it
 * (never blocking; a FIFO, directory or device is refused). Returns 0, or a
 * negated errno with the reason in why: the open's; -ENOMEM; -EFBIG if the file
 * is larger than max_bytes; -EIO on a read error; -EINVAL if it holds a NUL byte
 * (not a text file) or is not a regular file. *text is NULL on error. */
static inline int mpcal_read_text_file(const char *path, size_t max_bytes, char **text, size_t *len,
                                       char *why, size_t whylen)
{
	*text = NULL;
	*len = 0;
	char open_why[96];
	FILE *f = mpcal_fopen_user_file(path, false, open_why, sizeof open_why);
	if (!f) {
		const int e = errno;
		snprintf(why, whylen, "cannot open: %s", open_why);
		return -e;
	}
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
		if (rc == -EFBIG)
			snprintf(why, whylen, "larger than %zu MiB", max_bytes >> 20);
		else
			snprintf(why, whylen, "%s",
			         rc == -ENOMEM ? "out of memory"
			         : rc == -EIO  ? "read error"
			                       : "not a text file (contains NUL bytes)");
		return rc;
	}
	buf[n] = '\0';
	*text = buf;
	*len = n;
	return 0;
}

#endif
