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
/* pipeline.c: one event record in the native recording (if any). */
void adisd_rec_event(struct adisd *d, uint16_t code, uint32_t value, const char *text);
/* pipeline.c: flush every sink and the recording. */
void adisd_flush_outputs(struct adisd *d);

#endif
