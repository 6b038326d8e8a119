/* libFuzzer target: an adisd native recording (MPCALREC) through the streaming
 * reader, record by record, as mpcal reads one. */
#include <stdint.h>
#include <string.h>

#include "mpcal/recording.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

struct memory_source {
	const uint8_t *data;
	size_t size, pos;
};

static long read_memory(void *ctx, void *buf, size_t len)
{
	struct memory_source *m = ctx;
	const size_t n = len < m->size - m->pos ? len : m->size - m->pos;
	memcpy(buf, m->data + m->pos, n);
	m->pos += n;
	return (long)n;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct memory_source m = {data, size, 0};
	struct mpcal_rec_reader r;
	if (mpcal_rec_reader_open(&r, read_memory, &m) < 0)
		return 0;
	struct mpcal_rec_item it;
	unsigned errors = 0;
	int rc;
	while ((rc = mpcal_rec_read(&r, &it)) != 0 && errors < 1000)
		if (rc < 0)
			errors++;
	return 0;
}
