/* Opening a path that a user gave: never blocks, and refuses what is not a file.
 * A FIFO at the calibration path would otherwise stop adisd at start-up (and its
 * sample loop on a reload) until a writer appeared; a directory or a device is
 * refused with its kind named instead of failing later on the first read. */
#ifndef MPCAL_USER_FILE_H
#define MPCAL_USER_FILE_H

#include <errno.h>
#include <fcntl.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifdef __cplusplus
extern "C" {
#endif

static inline const char *mpcal_file_kind(mode_t m)
{
	return S_ISFIFO(m)   ? "a FIFO"
	       : S_ISDIR(m)  ? "a directory"
	       : S_ISCHR(m)  ? "a character device"
	       : S_ISBLK(m)  ? "a block device"
	       : S_ISSOCK(m) ? "a socket"
	                     : "not a regular file";
}

/* Opens path with O_NONBLOCK, then checks what it is: inputs must be regular
 * files; outputs regular files or character devices (/dev/null). The returned
 * descriptor is blocking again (for a regular file O_NONBLOCK means nothing, for
 * a device it would turn a full buffer into lost data). Returns the descriptor,
 * or -1 with errno set and the reason in why ("a FIFO", or strerror). */
static inline int mpcal_open_user_file(const char *path, bool for_writing, char *why, size_t whylen)
{
	const int flags = for_writing ? O_WRONLY | O_CREAT | O_TRUNC : O_RDONLY;
	const int fd = open(path, flags | O_NONBLOCK | O_CLOEXEC, 0666);
	if (fd < 0) {
		const int e = errno;
		struct stat st;
		/* ENXIO: a FIFO opened for writing that nobody reads (or a socket) */
		if (e == ENXIO && stat(path, &st) == 0)
			snprintf(why, whylen, "%s, not a regular file",
			         mpcal_file_kind(st.st_mode));
		else
			snprintf(why, whylen, "%s", strerror(e));
		errno = e;
		return -1;
	}
	struct stat st;
	if (fstat(fd, &st) < 0) {
		const int e = errno;
		snprintf(why, whylen, "%s", strerror(e));
		close(fd);
		errno = e;
		return -1;
	}
	if (!S_ISREG(st.st_mode) && !(for_writing && S_ISCHR(st.st_mode))) {
		snprintf(why, whylen, "%s, not a regular file", mpcal_file_kind(st.st_mode));
		close(fd);
		errno = EINVAL;
		return -1;
	}
	const int fl = fcntl(fd, F_GETFL);
	if (fl < 0 || fcntl(fd, F_SETFL, fl & ~O_NONBLOCK) < 0) {
		const int e = errno;
		snprintf(why, whylen, "%s", strerror(e));
		close(fd);
		errno = e;
		return -1;
	}
	return fd;
}

/* The same as a stdio stream ("rb" or "wb"). */
static inline FILE *mpcal_fopen_user_file(const char *path, bool for_writing, char *why,
                                          size_t whylen)
{
	const int fd = mpcal_open_user_file(path, for_writing, why, whylen);
	if (fd < 0)
		return NULL;
	FILE *f = fdopen(fd, for_writing ? "wb" : "rb");
	if (!f) {
		const int e = errno;
		snprintf(why, whylen, "%s", strerror(e));
		close(fd);
		errno = e;
	}
	return f;
}

#ifdef __cplusplus
}
#endif

#endif
