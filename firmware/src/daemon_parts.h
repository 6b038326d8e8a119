/* What the daemon's source files (setup.c, pipeline.c, run.c, stats_report.c)
 * share beyond the public adisd/daemon.h: helpers one of them defines and
 * another calls. Not installed, not for tests. */
#ifndef ADISD_DAEMON_PARTS_H
#define ADISD_DAEMON_PARTS_H

#include "adisd/daemon.h"

/* setup.c: "CHIP:LINE" of a GPIO option. 0 or -1. */
int adisd_parse_gpio(const char *spec, char *chip, size_t chiplen, unsigned *line);
/* setup.c: the Kalman filter for sample interval dt_ns from the [filter]
 * options; reset_state = false keeps the state and changes only the model. */
int adisd_kf_setup(struct adisd *d, int64_t dt_ns, bool reset_state);

/* pipeline.c: the time written to the outputs (virtual board time on the
 * emulator, CLOCK_REALTIME on hardware). */
int64_t adisd_log_time(const struct adisd *d);
/* pipeline.c: one event record in the native recording (if any); _full with
 * value2. 0, or the writer's error (the record dropped and counted). */
void adisd_rec_event(struct adisd *d, uint16_t code, uint32_t value, const char *text);
int adisd_rec_event_full(struct adisd *d, uint16_t code, uint32_t value, uint32_t value2,
                         const char *text);

/* outputs.c: opens the native recording (--log) on d->opt.log_path. 0 or -errno
 * with the reason in err. */
int adisd_recording_open(struct adisd *d, char *err, size_t errlen);
/* outputs.c: the recording's pending records to its file. */
void adisd_flush_recording(struct adisd *d);
/* outputs.c: the recording's STOP event, the last flush (once; teardown calls
 * it for a run nobody finished). */
void adisd_finish_outputs(struct adisd *d);
/* outputs.c: flush every sink, the recording and the SPI trace; failures
 * counted, logged and handled as on_write_error says. */
void adisd_flush_outputs(struct adisd *d);

#endif
