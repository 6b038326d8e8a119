/* The daemon's output files between samples: flushing the recording, the CAN
 * sinks and the SPI trace recorder; a failed write counted (file_errors, the
 * HEALTH page), logged once per outage with the file's path and errno, and
 * once more when writing works again with what was lost; the recording's
 * output-lost event that marks the gap; the on_write_error policy (stop ends
 * the run; continue retries at the next flush, every ADISD_FLUSH_EVERY output
 * samples: one write per file, never more); the end of the outputs and whether
 * the run lost data (exit status MPCAL_EXIT_IOERR). */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "daemon_parts.h"
#include "mpcal/spi_trace.h"

static void on_write_error(struct adisd *d)
{
	if (d->opt.stop_on_write_error && !d->output_stop) {
		adisd_log(ADISD_LOG_ERR, "on_write_error = stop: ending the run");
		d->output_stop = true;
		if (d->exit_code == 0)
			d->exit_code = MPCAL_EXIT_IOERR;
	}
}

/* After a flush of o: new failures counted and the outage's start logged, or
 * its end when a write went through again. */
static void report_output(struct adisd *d, struct adisd_output_file *o, const char *units)
{
	if (o->failures != o->reported_failures) {
		adisd_ev_count(&d->ev, ADISD_EV_LOG_ERROR, o->failures - o->reported_failures);
		o->reported_failures = o->failures;
		if (!o->outage_logged) {
			adisd_log(ADISD_LOG_ERR,
			          "writing the %s %s failed: %s (errno %d); its %s are counted as "
			          "lost until a write succeeds%s",
			          o->what, o->path, strerror(o->outage_errno), o->outage_errno,
			          units,
			          d->opt.stop_on_write_error ? "" : " (retried at every flush)");
			o->outage_logged = true;
		}
		on_write_error(d);
	} else if (o->outage_logged && o->last_write_ok) {
		adisd_log(ADISD_LOG_NOTICE,
		          "writing the %s %s works again after %llu failed writes (%s): %llu %s "
		          "lost",
		          o->what, o->path, (unsigned long long)o->outage_failures,
		          strerror(o->outage_errno), (unsigned long long)o->outage_lost, units);
		adisd_output_outage_over(o);
	}
}

/* The records of a failed flush are gone; the writer starts again with an
 * output-lost event (replaced at each further failure by one with the
 * outage's total), so the first record that reaches the file again says how
 * many before it did not. The header, if it never reached the file, stays. */
static void recording_lost(struct adisd *d)
{
	struct adisd_output_file *o = &d->rec_out;
	if (d->rec_gap_pending) {
		/* the previous notice is replaced, not data lost */
		o->lost--;
		o->outage_lost--;
	}
	size_t keep = o->bytes == 0 ? MPCAL_REC_HEADER_SIZE : 0;
	if (d->recw.used > keep)
		d->recw.used = keep;
	char text[100];
	snprintf(text, sizeof(text), "records lost: %s", strerror(o->outage_errno));
	uint32_t n = o->outage_lost > UINT32_MAX ? UINT32_MAX : (uint32_t)o->outage_lost;
	d->rec_gap_pending =
	    adisd_rec_event_full(d, MPCAL_EV_OUTPUT_LOST, n, (uint32_t)o->outage_errno, text) == 0;
	if (d->rec_gap_pending)
		d->rec_gap_made++;
}

static int rec_sink(void *ctx, const void *data, size_t len)
{
	struct adisd *d = ctx;
	size_t hdr = d->rec_out.bytes == 0 ? MPCAL_REC_HEADER_SIZE : 0;
	uint64_t units = len > hdr ? (len - hdr) / MPCAL_REC_RECORD_SIZE : 0;
	return adisd_output_write(&d->rec_out, data, len, units);
}

int adisd_recording_open(struct adisd *d, char *err, size_t errlen)
{
	int rc = adisd_output_open(&d->rec_out, "recording", d->opt.log_path, d->write_hook,
	                           d->write_hook_ctx, err, errlen);
	if (rc < 0)
		return rc;
	if (mpcal_rec_writer_init(&d->recw, d->recbuf, sizeof(d->recbuf), rec_sink, d) < 0) {
		snprintf(err, errlen, "recording writer rejected its buffer");
		adisd_output_close(&d->rec_out);
		return -EINVAL;
	}
	d->rec_on = true;
	return 0;
}

void adisd_flush_recording(struct adisd *d)
{
	if (!d->rec_on)
		return;
	if (mpcal_rec_writer_flush(&d->recw) < 0) {
		recording_lost(d);
	} else if (d->rec_out.last_write_ok && d->rec_gap_pending) {
		d->rec_gap_pending = false;
		d->rec_gap_written++;
	}
	report_output(d, &d->rec_out, "records");
}

static void flush_spi_trace(struct adisd *d)
{
	int rc = mpcal_spi_recorder_flush(d->spirec);
	if (rc < 0) {
		adisd_ev_count(&d->ev, ADISD_EV_LOG_ERROR, 1);
		d->spitrace_failures++;
		d->spitrace_errno = -rc;
		if (!d->spitrace_failing)
			adisd_log(ADISD_LOG_ERR,
			          "writing the SPI trace %s failed: %s (errno %d); transfers are "
			          "missing from it until a write succeeds",
			          d->opt.record_spi, strerror(-rc), -rc);
		d->spitrace_failing = true;
		on_write_error(d);
	} else if (d->spitrace_failing) {
		adisd_log(ADISD_LOG_NOTICE, "writing the SPI trace %s works again",
		          d->opt.record_spi);
		d->spitrace_failing = false;
	}
}

void adisd_flush_outputs(struct adisd *d)
{
	for (unsigned s = 0; s < d->n_sinks; s++) {
		struct adisd_can_sink *k = &d->sinks[s];
		int rc = k->ops->flush(k->ctx);
		if (k->ctx == &d->cf)
			report_output(d, &d->cf.out, "lines");
		else if (rc < 0)
			adisd_ev(&d->ev, ADISD_EV_LOG_ERROR, 1, s, adisd_now(&d->clk));
	}
	adisd_flush_recording(d);
	if (d->spirec)
		flush_spi_trace(d);
	d->since_flush = 0;
}

void adisd_finish_outputs(struct adisd *d)
{
	if (d->outputs_closed)
		return;
	d->outputs_closed = true;
	if (d->rec_on)
		adisd_rec_event(d, MPCAL_EV_STOP, 0, NULL);
	adisd_flush_outputs(d);
	adisd_ev_drain(&d->ev);
}

int adisd_finish_run(struct adisd *d, int rc)
{
	adisd_finish_outputs(d);
	return rc == 0 && adisd_output_data_lost(d) ? MPCAL_EXIT_IOERR : rc;
}

bool adisd_output_data_lost(const struct adisd *d)
{
	return d->ev.total[ADISD_EV_LOG_ERROR] != 0 || d->rec_out.lost != 0 || d->cf.out.lost != 0;
}
