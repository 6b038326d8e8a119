/* adisd's sample loop and everything it owns: the sensor bus (spidev, emulator,
 * trace replay, optionally wrapped by the trace recorder), the data-ready
 * source, the driver, calibration, Kalman filter, resampler, CAN sinks and the
 * native recording, the counters and timing statistics. Set-up and teardown
 * are in setup.c, the per-sample pipeline in pipeline.c, the loop and the
 * sensor's recovery in run.c, the statistics printer in stats_report.c, the
 * emulator and replay sources in virtual_sensor.c.
 *
 * Per data-ready edge: read the sample (N+1 frames), check it, decode,
 * calibrate, filter (sensor rate, true interval), resample to the 200 Hz grid
 * (or not, --rate native), pack, send, record. Logging, file flushing, the
 * calibration reload and statistics printing happen after the frames of a
 * sample are out, never between an edge and its frames. */
#ifndef ADISD_DAEMON_H
#define ADISD_DAEMON_H

#include <signal.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>

#include "adisd/adis.h"
#include "adisd/calib.h"
#include "adisd/can_sink.h"
#include "adisd/clock.h"
#include "adisd/config.h"
#include "adisd/drdy.h"
#include "adisd/log.h"
#include "adisd/output_file.h"
#include "adisd/resampler.h"
#include "adisd/spidev.h"
#include "adisd/stats.h"
#include "adisd/virtual_sensor.h"
#include "mpcal/can_layout.h"
#include "mpcal/kf_fixed.h"
#include "mpcal/recording.h"
#include "mpcal/sample.h"

#ifdef __cplusplus
extern "C" {
#endif

struct adis_emu;
struct adis_emu_scenario;
struct mpcal_spi_recorder;
struct mpcal_spi_replay;

#define ADISD_REC_BUF     (256u + 64u * 128u) /* 64 records between flushes */
#define ADISD_FLUSH_EVERY 32u                 /* output samples between file flushes */

/* Set by the signal handlers (or by tests), read by the loop between samples.
 * A timed run (--duration) ends by its own condition, not through these. */
extern volatile sig_atomic_t adisd_stop_requested;
extern volatile sig_atomic_t adisd_reload_requested;
extern volatile sig_atomic_t adisd_stats_requested;
void adisd_install_signal_handlers(void);

struct adisd_counters {
	uint64_t edges;        /* data-ready edges handled */
	uint64_t samples_read; /* good sensor samples */
	uint64_t samples_out;  /* output samples emitted */
	uint64_t frames;       /* CAN frames queued (per sink) */
	uint64_t stale_timer;  /* timer ticks without new data (expected) */
	uint64_t torn;         /* reads with mixed ND bits */
	uint64_t status_reads;
	uint64_t status_bits[16];
};

struct adisd {
	struct adisd_options opt;
	/* time */
	struct adisd_clock clk;
	struct adisd_vclock vclk;
	bool virtual_time;
	/* sensor */
	struct mpcal_spi_bus base_bus; /* spidev / emulator / replay */
	struct mpcal_spi_bus bus;      /* what the driver uses (maybe the recorder) */
	struct mpcal_spi_bus test_bus; /* set by wrap_bus */
	struct adisd_spidev spidev;
	struct adis_emu_scenario *scenario;
	struct adis_emu *emu;
	struct mpcal_spi_recorder *spirec;
	struct mpcal_spi_replay *replay;
	struct adisd_drdy drdy;
	struct adisd_drdy_timer drdy_timer;
	struct adisd_emu_drdy emu_drdy;
	struct adisd_replay_source replay_src;
	struct adis_dev dev;
	struct adis_startup_info start_info;
	int64_t period_nominal_ns;
	/* test hook: wrap the sensor bus (fault injection); set before setup */
	int (*wrap_bus)(void *ctx, const struct mpcal_spi_bus *inner, struct mpcal_spi_bus *out);
	void *wrap_ctx;
	/* test hook: the write(2) of the recording and the candump log (a full
	 * disk injected); set before setup */
	adisd_write_fn write_hook;
	void *write_hook_ctx;
	/* processing */
	struct adisd_calib calib;
	struct kf_fixed kf;
	struct kf_params kf_par;
	bool kf_on, period_measured;
	struct adisd_resampler rs;
	/* outputs */
	struct mpcal_can_config cancfg;
	struct adisd_socketcan sc;
	struct adisd_candump_file cf;
	struct adisd_can_sink sinks[2];
	unsigned n_sinks;
	bool rec_on;
	struct adisd_output_file rec_out;
	bool rec_gap_pending;     /* the writer's buffer starts with an output-lost event */
	uint64_t rec_gap_made;    /* output-lost events appended */
	uint64_t rec_gap_written; /* and written */
	struct mpcal_rec_writer recw;
	uint8_t recbuf[ADISD_REC_BUF];
	struct mpcal_rec_header rec_hdr;
	/* loop state */
	uint64_t k; /* sensor sample index (counts missed samples) */
	bool have_last_edge;
	int64_t last_edge_ns;
	uint64_t last_seqno;
	int64_t last_read_end_ns;
	uint32_t bad_reads, timeouts_in_row;
	bool recovered_pending;
	uint32_t reinit_attempt;
	bool reinit_without_sample;
	int64_t reinit_backoff_ns;
	uint64_t out_target; /* stop after this many output sequence numbers, 0 = never */
	uint32_t seq0;       /* first output sequence number */
	uint32_t seq_last;   /* latest output sequence number */
	bool seq0_set;
	uint32_t native_seq;
	uint64_t since_flush;
	int exit_code;
	bool output_stop;    /* a write failed and on_write_error = stop */
	bool outputs_closed; /* the recording's STOP event written, files flushed */
	uint64_t spitrace_failures;
	int spitrace_errno;
	bool spitrace_failing;
	/* bookkeeping */
	struct adisd_events ev;
	struct adisd_counters cnt;
	struct adisd_timing timing;
	uint32_t cal_sat, kf_sat_prev;
	struct mpcal_can_health health;
};

/* Opens everything the options ask for. 0, or an MPCAL_EXIT_* code with the
 * reason logged. */
int adisd_setup(struct adisd *d, const struct adisd_options *o);
/* Runs until stopped, the duration is reached, the scenario/trace ends, or
 * the sensor cannot be brought up. Returns the exit code. */
int adisd_run(struct adisd *d);
/* After adisd_run (or a failed set-up) returned rc: the recording's STOP
 * event and the last flush of every file, before the summary so that it says
 * what reached the disk. Returns the exit status: rc, or MPCAL_EXIT_IOERR when
 * rc is 0 and some output data never reached its file. */
int adisd_finish_run(struct adisd *d, int rc);
/* Some output data never reached its file. */
bool adisd_output_data_lost(const struct adisd *d);
/* Flushes and closes every output and the sensor. */
void adisd_teardown(struct adisd *d);
void adisd_print_stats(const struct adisd *d, FILE *fp);
/* The stages of adisd_process_sample, exposed for the benchmark: the sample
 * from the register words (EA/STATUS decoded, events counted) with the
 * calibration applied; the Kalman filter on one output sample. */
void adisd_decode_sample(struct adisd *d, const struct adis_raw *raw, int64_t edge_ns,
                         uint64_t missed, struct mpcal_sample *s);
void adisd_filter_sample(struct adisd *d, struct mpcal_sample *s, int64_t edge_ns);
/* One good sensor sample through the whole pipeline: decode, calibration,
 * resampler, Kalman filter, CAN packing, sinks, recording (the loop calls it;
 * exposed for the instruction-count benchmark). */
void adisd_process_sample(struct adisd *d, const struct adis_raw *raw, int64_t edge_ns,
                          uint64_t missed, int64_t host_read_end);
/* Sensor start-up with the configured retries and backoff (also used to
 * re-initialise). 0 or MPCAL_EXIT_UNAVAILABLE. */
int adisd_start_sensor(struct adisd *d, bool reinit);

#ifdef __cplusplus
}
#endif
#endif
