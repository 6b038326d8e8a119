/* Whole-unit writes to an output file (see adisd/output_file.h). A write that
 * fails part way (the disk fills in the middle of a buffer) is undone with
 * ftruncate to the file's previous end, rather than finished later with a
 * newline: a reader then never meets a torn record or line, and the gap is a
 * clean run of missing sequence numbers. */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "adisd/output_file.h"
#include "mpcal/user_file.h"

static ssize_t plain_write(void *ctx, int fd, const void *buf, size_t len)
{
	(void)ctx;
	return write(fd, buf, len);
}

int adisd_output_open(struct adisd_output_file *o, const char *what, const char *path,
                      adisd_write_fn write_fn, void *write_ctx, char *err, size_t errlen)
{
	memset(o, 0, sizeof(*o));
	o->what = what;
	o->path = path;
	o->write = write_fn ? write_fn : plain_write;
	o->write_ctx = write_ctx;
	char why[96];
	o->fd = mpcal_open_user_file(path, true, why, sizeof(why));
	if (o->fd < 0) {
		int e = errno;
		snprintf(err, errlen, "cannot create the %s %s: %s", what, path, why);
		return -e;
	}
	return 0;
}

static int failed(struct adisd_output_file *o, int e, uint64_t units)
{
	/* Back to the last whole unit. On a character device (/dev/null) there
	 * is nothing to cut, and a full /dev/null does not exist. */
	if (ftruncate(o->fd, (off_t)o->bytes) == 0)
		(void)lseek(o->fd, (off_t)o->bytes, SEEK_SET);
	o->failures++;
	o->outage_failures++;
	o->last_errno = e;
	o->outage_errno = e;
	o->last_write_ok = false;
	adisd_output_discard(o, units);
	return -e;
}

int adisd_output_write(struct adisd_output_file *o, const void *buf, size_t len, uint64_t units)
{
	const char *p = buf;
	size_t done = 0;
	while (done < len) {
		ssize_t n = o->write(o->write_ctx, o->fd, p + done, len - done);
		if (n < 0 && errno == EINTR)
			continue;
		if (n <= 0)
			return failed(o, n < 0 && errno ? errno : ENOSPC, units);
		done += (size_t)n;
	}
	o->bytes += len;
	o->units += units;
	o->last_write_ok = true;
	return 0;
}

void adisd_output_discard(struct adisd_output_file *o, uint64_t units)
{
	o->lost += units;
	o->outage_lost += units;
}

void adisd_output_outage_over(struct adisd_output_file *o)
{
	o->outage_lost = 0;
	o->outage_failures = 0;
	o->outage_errno = 0;
	o->outage_logged = false;
}

void adisd_output_close(struct adisd_output_file *o)
{
	if (o->fd >= 0 && o->path)
		close(o->fd);
	o->fd = -1;
	o->path = NULL;
}
