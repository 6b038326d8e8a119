/* The sample loop (see adisd/daemon.h). */
#include "adisd/daemon.h"

#include <errno.h>
#include <inttypes.h>
#include <limits.h>
#include <math.h>
#include <sched.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include "mpcal/adis16350_emu.h"
#include "mpcal/adis16350_regs.h"
#include "mpcal/spi_trace.h"

volatile sig_atomic_t adisd_stop_requested;
volatile sig_atomic_t adisd_reload_requested;
volatile sig_atomic_t adisd_stats_requested;

static void on_signal(int sig)
{
	if (sig == SIGHUP)
		adisd_reload_requested = 1;
	else if (sig == SIGUSR1)
		adisd_stats_requested = 1;
	else
		adisd_stop_requested = 1;
}

void adisd_install_signal_handlers(void)
{
	struct sigaction sa;
	memset(&sa, 0, sizeof(sa));
	sa.sa_handler = on_signal;
	sigemptyset(&sa.sa_mask);
	/* No SA_RESTART: a blocked data-ready wait returns EINTR so the loop
	 * sees the flag at once. */
	sa.sa_flags = 0;
	sigaction(SIGTERM, &sa, NULL);
	sigaction(SIGINT, &sa, NULL);
	sigaction(SIGHUP, &sa, NULL);
	sigaction(SIGUSR1, &sa, NULL);
}

/* --- emulator data-ready */

static int emu_drdy_wait(void *ctx, int64_t timeout_ns, struct adisd_drdy_event *ev)
{
	struct adisd_emu_drdy *x = ctx;
	uint64_t now = (uint64_t)x->v->t_ns, e1, after = x->last_edge, newest = 0;
	uint32_t n = 0;
	/* Edges that passed while the loop was busy, oldest first, as the
	 * kernel's event FIFO (16 deep) would hold them. */
	while (after < now && n < 16 && adis_emu_drdy_next_edge(x->emu, after, &e1) == 0 &&
	       e1 <= now) {
		newest = e1;
		after = e1;
		n++;
	}
	if (n > 0) {
		x->last_edge = newest;
		x->seqno += n;
		ev->t_ns = (int64_t)newest;
		/* a full FIFO lost edges we did not count: then time decides */
		ev->seqno = n == 16 ? ADISD_SEQNO_UNKNOWN : x->seqno;
		ev->queued = n - 1;
		return 1;
	}
	uint64_t from = after > now ? after : now;
	if (adis_emu_drdy_next_edge(x->emu, from, &e1) != 0)
		return -ENODATA; /* no edge before the scenario ends */
	if (timeout_ns < 0)
		timeout_ns = 0;
	if (e1 > now + (uint64_t)timeout_ns) {
		x->v->t_ns = (int64_t)(now + (uint64_t)timeout_ns);
		return 0;
	}
	x->v->t_ns = (int64_t)e1;
	x->last_edge = e1;
	x->seqno++;
	ev->t_ns = (int64_t)e1;
	ev->seqno = x->seqno;
	ev->queued = 0;
	return 1;
}

static void nop_close(void *ctx)
{
	(void)ctx;
}

static const struct adisd_drdy_ops emu_drdy_ops = {emu_drdy_wait, nop_close};

/* --- replay: data-ready from the trace's events, time from its transfers */

static int replay_drdy_wait(void *ctx, int64_t timeout_ns, struct adisd_drdy_event *ev)
{
	(void)timeout_ns;
	struct adisd_replay_drdy *x = ctx;
	while (x->next_event < x->tr->n_events) {
		const struct mpcal_spi_trace_event *e = &x->tr->events[x->next_event++];
		int64_t t = (int64_t)e->t_ns;
		if (!strcmp(e->name, "drdy")) {
			if (t > x->v->t_ns)
				x->v->t_ns = t;
			ev->t_ns = t;
			if (e->value < 0) {
				ev->seqno = ADISD_SEQNO_UNKNOWN;
				ev->queued = (uint32_t)(-1 - e->value);
			} else {
				ev->seqno = (uint64_t)e->value >> 8;
				ev->queued = (uint32_t)(e->value & 0xFF);
			}
			return 1;
		}
		if (!strcmp(e->name, "drdy_timeout")) {
			if (t > x->v->t_ns)
				x->v->t_ns = t;
			return 0;
		}
	}
	return -ENODATA;
}

static const struct adisd_drdy_ops replay_drdy_ops = {replay_drdy_wait, nop_close};

struct replay_timed {
	struct mpcal_spi_bus inner;
	struct mpcal_spi_replay *rp;
	struct adisd_vclock *v;
};
static struct replay_timed replay_timed_ctx;

static int replay_timed_transfer(void *ctx, const uint16_t *tx, uint16_t *rx, size_t n,
                                 const struct mpcal_spi_timing *t)
{
	struct replay_timed *r = ctx;
	int rc = mpcal_spi_transfer(&r->inner, tx, rx, n, t);
	size_t pos = mpcal_spi_replay_position(r->rp);
	const struct mpcal_spi_trace *tr = mpcal_spi_replay_trace(r->rp);
	if (rc == 0 && pos > 0 && pos <= tr->n_transfers) {
		const struct mpcal_spi_trace_transfer *x = &tr->transfers[pos - 1];
		int64_t end = (int64_t)(x->t_ns + x->dur_ns);
		if (end > r->v->t_ns)
			r->v->t_ns = end;
		if (x->rc < 0)
			return x->rc; /* the recorded backend failed here */
	}
	return rc;
}

static void replay_timed_close(void *ctx)
{
	struct replay_timed *r = ctx;
	r->inner.ops->close(r->inner.ctx);
}

static const struct mpcal_spi_bus_ops replay_timed_ops = {replay_timed_transfer,
                                                          replay_timed_close};

static uint64_t rec_now(void *ctx)
{
	return (uint64_t)adisd_now((const struct adisd_clock *)ctx);
}

/* --- helpers */

static int64_t period_ns(const struct adisd *d)
{
	return adisd_rs_period_ns(&d->rs);
}

static int64_t log_time(const struct adisd *d)
{
	if (d->virtual_time)
		return adisd_now(&d->clk);
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * 1000000000LL + (int64_t)ts.tv_nsec;
}

static void rec_event(struct adisd *d, uint16_t code, uint32_t value, const char *text)
{
	if (!d->rec_fp)
		return;
	struct mpcal_rec_event e;
	memset(&e, 0, sizeof(e));
	e.code = code;
	e.seq = d->rs.seq_next;
	e.t_ns = (uint64_t)adisd_now(&d->clk);
	e.value = value;
	if (text) {
		size_t n = strlen(text);
		if (n >= sizeof(e.text))
			n = sizeof(e.text) - 1;
		memcpy(e.text, text, n);
	}
	if (mpcal_rec_writer_event(&d->recw, &e) == MPCAL_REC_E_FULL)
		adisd_ev(&d->ev, ADISD_EV_REC_DROP, 1, 0, (int64_t)e.t_ns);
}

static const char *resolve_scenario(const char *name, char *buf, size_t len)
{
	static const char *const dirs[] = {ADISD_SCENARIO_DIR_SRC, ADISD_SCENARIO_DIR_INSTALL};
	static const char *const exts[] = {"", ".scn", ".txt", ".scenario"};
	if (access(name, R_OK) == 0)
		return name;
	if (strchr(name, '/'))
		return name;
	for (size_t i = 0; i < sizeof(dirs) / sizeof(dirs[0]); i++)
		for (size_t k = 0; k < sizeof(exts) / sizeof(exts[0]); k++) {
			snprintf(buf, len, "%s/%s%s", dirs[i], name, exts[k]);
			if (access(buf, R_OK) == 0)
				return buf;
		}
	return name;
}

static int parse_gpio(const char *spec, char *chip, size_t chiplen, unsigned *line)
{
	const char *colon = strrchr(spec, ':');
	if (!colon || (size_t)(colon - spec) >= chiplen)
		return -1;
	memcpy(chip, spec, (size_t)(colon - spec));
	chip[colon - spec] = '\0';
	char *end;
	unsigned long l = strtoul(colon + 1, &end, 10);
	if (*end || l > 65535)
		return -1;
	*line = (unsigned)l;
	return 0;
}

static void kf_design_from_options(const struct adisd *d, struct kf_design *des, int64_t dt_ns)
{
	kf_design_default(des, (double)dt_ns * 1e-9);
	if (d->opt.kf_accel_noise_g_rthz > 0)
		des->noise_density_g_rthz = d->opt.kf_accel_noise_g_rthz;
	if (d->opt.kf_model_noise > 0)
		des->accel_rw_g2_per_s = d->opt.kf_model_noise;
}

static int kf_setup(struct adisd *d, int64_t dt_ns, bool reset_state)
{
	struct kf_design des;
	struct kf_params par;
	kf_design_from_options(d, &des, dt_ns);
	if (kf_params_from_design(&par, &des) < 0)
		return -1;
	if (reset_state) {
		d->kf_par = par;
		return kf_fixed_init(&d->kf, &d->kf_par);
	}
	/* Same filter, true interval: the state is kept (it is normalised by
	 * dt), only the model and the unit conversion change. */
	d->kf_par = par;
	return kf_fixed_set_params(&d->kf, &d->kf_par);
}

/* --- set-up */

int adisd_setup(struct adisd *d, const struct adisd_options *o)
{
	char err[400];
	int rc;
	d->opt = *o;
	adisd_log_set_level(o->log_level);
	d->period_nominal_ns = adis_sample_period_ns(o->adis.smpl_prd);
	bool emu = !strncmp(o->sensor, "emu:", 4);
	d->virtual_time = emu || o->replay_spi[0];
	if (d->virtual_time)
		adisd_clock_virtual(&d->clk, &d->vclk);
	else
		adisd_clock_monotonic(&d->clk);

	/* Sensor bus */
	if (o->replay_spi[0]) {
		struct mpcal_spi_trace *tr;
		if (mpcal_spi_trace_load(o->replay_spi, &tr, err, sizeof(err)) < 0) {
			adisd_log(ADISD_LOG_ERR, "%s", err);
			return ADISD_EXIT_NOINPUT;
		}
		d->replay = mpcal_spi_replay_open(tr, 0);
		if (!d->replay) {
			mpcal_spi_trace_free(tr);
			adisd_log(ADISD_LOG_ERR, "cannot replay %s", o->replay_spi);
			return ADISD_EXIT_SOFTWARE;
		}
		replay_timed_ctx.rp = d->replay;
		replay_timed_ctx.v = &d->vclk;
		mpcal_spi_replay_bus(d->replay, &replay_timed_ctx.inner);
		d->base_bus.ops = &replay_timed_ops;
		d->base_bus.ctx = &replay_timed_ctx;
		d->replay_drdy.tr = mpcal_spi_replay_trace(d->replay);
		d->replay_drdy.v = &d->vclk;
		d->drdy.ops = &replay_drdy_ops;
		d->drdy.ctx = &d->replay_drdy;
		d->drdy.is_timer = false;
	} else if (emu) {
		char path[ADISD_PATH_MAX + 32];
		const char *p = resolve_scenario(o->sensor + 4, path, sizeof(path));
		if (adis_emu_scenario_load(p, &d->scenario, err, sizeof(err)) < 0) {
			adisd_log(ADISD_LOG_ERR, "scenario %s: %s", p, err);
			return ADISD_EXIT_NOINPUT;
		}
		d->emu = adis_emu_create(d->scenario, o->emu_seed);
		if (!d->emu) {
			adisd_log(ADISD_LOG_ERR, "cannot create the emulator");
			return ADISD_EXIT_SOFTWARE;
		}
		d->vclk.t_ns = 0; /* emulator time 0 = power-on */
		/* int64_t and uint64_t may alias: the emulator bus and the daemon
		 * share one virtual time line. */
		if (adis_emu_spi_bus_open(&d->base_bus, d->emu, (uint64_t *)&d->vclk.t_ns) < 0) {
			adisd_log(ADISD_LOG_ERR, "cannot open the emulator bus");
			return ADISD_EXIT_SOFTWARE;
		}
		d->emu_drdy.emu = d->emu;
		d->emu_drdy.v = &d->vclk;
		if (strcmp(o->drdy, "timer")) {
			d->drdy.ops = &emu_drdy_ops;
			d->drdy.ctx = &d->emu_drdy;
			d->drdy.is_timer = false;
		}
	} else {
		const char *dev = o->sensor + 7;
		rc = adisd_spidev_open(&d->spidev, dev, o->adis.sclk_fast_hz, err, sizeof(err));
		if (rc < 0) {
			adisd_log(ADISD_LOG_ERR, "%s", err);
			return ADISD_EXIT_UNAVAILABLE;
		}
		adisd_spidev_bus(&d->spidev, &d->base_bus);
		if (o->drdy[0] && strcmp(o->drdy, "timer")) {
			char chip[64];
			unsigned line;
			if (parse_gpio(o->drdy, chip, sizeof(chip), &line) < 0) {
				adisd_log(ADISD_LOG_ERR, "data-ready \"%s\": CHIP:LINE expected",
				          o->drdy);
				return ADISD_EXIT_USAGE;
			}
			rc = adisd_drdy_gpiod_open(&d->drdy, chip, line, err, sizeof(err));
			if (rc < 0) {
				adisd_log(ADISD_LOG_ERR, "%s", err);
				return ADISD_EXIT_UNAVAILABLE;
			}
		}
	}
	if (!d->drdy.ops) {
		/* No data-ready line: poll at twice the sensor rate, ND decides. */
		adisd_drdy_timer_init(&d->drdy, &d->drdy_timer, &d->clk, d->period_nominal_ns / 2);
		adisd_log(ADISD_LOG_NOTICE,
		          "no data-ready line: polling every %.3f ms, ND qualifies "
		          "each read; time stamps are uncertain by that much",
		          (double)d->period_nominal_ns / 2e6);
	}
	d->bus = d->base_bus;
	if (d->wrap_bus) {
		if (d->wrap_bus(d->wrap_ctx, &d->bus, &d->test_bus) < 0)
			return ADISD_EXIT_SOFTWARE;
		d->bus = d->test_bus;
	}
	if (o->record_spi[0]) {
		char comment[ADISD_PATH_MAX + 96];
		snprintf(comment, sizeof(comment), "%s recording by adisd %s: --sensor %s",
		         emu ? "emulator" : "hardware", ADISD_VERSION, o->sensor);
		d->spirec =
		    mpcal_spi_recorder_open(o->record_spi, &d->bus, rec_now, &d->clk, comment);
		if (!d->spirec) {
			adisd_log(ADISD_LOG_ERR, "cannot create %s: %s", o->record_spi,
			          strerror(errno));
			return ADISD_EXIT_IOERR;
		}
		mpcal_spi_recorder_bus(d->spirec, &d->bus);
	}

	/* Driver, processing */
	adis_init(&d->dev, d->bus, &d->clk, &o->adis);
	if (o->debug_frame_period_us) {
		adis_timing_for(d->dev.t_sample.sclk_hz, o->debug_frame_period_us * 1000u,
		                d->dev.t_sample.cs_high_us, &d->dev.t_sample);
		adisd_log(ADISD_LOG_WARNING,
		          "[debug] frame_period_us = %u: sample reads ignore the "
		          "datasheet timing",
		          (unsigned)o->debug_frame_period_us);
	}
	int32_t gyro_upl = mpcal_gyro_units_per_lsb((uint16_t)((unsigned)o->adis.range << 8));
	adisd_calib_nominal(&d->calib, gyro_upl);
	if (o->calib_path[0]) {
		if (adisd_calib_load(o->calib_path, gyro_upl, &d->calib, err, sizeof(err)) < 0) {
			adisd_log(ADISD_LOG_ERR, "%s", err);
			return ADISD_EXIT_DATAERR;
		}
		adisd_log(ADISD_LOG_INFO,
		          "calibration %s: accel b = [%g %g %g] g, s = [%g %g %g], "
		          "theta = [%g %g %g] rad%s",
		          d->calib.id, d->calib.accel.bias[0], d->calib.accel.bias[1],
		          d->calib.accel.bias[2], d->calib.accel.scale[0], d->calib.accel.scale[1],
		          d->calib.accel.scale[2], d->calib.accel.misalign[0],
		          d->calib.accel.misalign[1], d->calib.accel.misalign[2],
		          d->calib.gyro.calibrated ? "; gyro calibrated too" : "");
	}
	d->kf_on = o->kf_enabled;
	if (d->kf_on &&
	    kf_setup(d, o->rate_native ? d->period_nominal_ns : ADISD_GRID_NS, true) < 0) {
		adisd_log(ADISD_LOG_ERR, "the Kalman filter parameters do not fit its fixed-point "
		                         "formats (see [filter])");
		return ADISD_EXIT_CONFIG;
	}
	adisd_rs_init(&d->rs, o->resampler, d->period_nominal_ns);
	if (o->duration_ns > 0) {
		if (o->rate_native)
			d->out_target = (uint64_t)((o->duration_ns + d->period_nominal_ns / 2) /
			                           d->period_nominal_ns);
		else
			d->out_target = (uint64_t)(o->duration_ns / ADISD_GRID_NS);
	}

	/* Outputs */
	mpcal_can_config_default(&d->cancfg);
	d->cancfg.node_id = (uint8_t)o->can_node;
	d->cancfg.mode = o->can_fd ? MPCAL_CAN_FDMODE : MPCAL_CAN_CLASSIC;
	d->cancfg.fd_brs = o->can_brs;
	d->cancfg.send_kf = o->can_send_kf;
	d->cancfg.temp_every = (uint16_t)o->can_temp_every;
	d->cancfg.timeref_every = (uint16_t)o->can_timeref_every;
	if (mpcal_can_config_check(&d->cancfg) < 0) {
		adisd_log(ADISD_LOG_ERR,
		          "CAN settings rejected by the layout (node, timeref_every)");
		return ADISD_EXIT_CONFIG;
	}
	if (o->can_iface[0]) {
		rc = adisd_socketcan_open(&d->sc, o->can_iface, o->can_fd, &d->sinks[d->n_sinks],
		                          err, sizeof(err));
		if (rc < 0) {
			adisd_log(ADISD_LOG_ERR, "%s", err);
			return ADISD_EXIT_UNAVAILABLE;
		}
		d->n_sinks++;
	}
	if (o->can_log[0]) {
		const char *iface = o->can_log_iface[0] ? o->can_log_iface
		                    : o->can_iface[0]   ? o->can_iface
		                                        : "can0";
		rc = adisd_candump_file_open(&d->cf, o->can_log, iface, &d->sinks[d->n_sinks], err,
		                             sizeof(err));
		if (rc < 0) {
			adisd_log(ADISD_LOG_ERR, "%s", err);
			return ADISD_EXIT_IOERR;
		}
		d->n_sinks++;
	}
	if (o->log_path[0]) {
		d->rec_fp = fopen(o->log_path, "wbe");
		if (!d->rec_fp) {
			adisd_log(ADISD_LOG_ERR, "cannot create %s: %s", o->log_path,
			          strerror(errno));
			return ADISD_EXIT_IOERR;
		}
		if (mpcal_rec_writer_init(&d->recw, d->recbuf, sizeof(d->recbuf),
		                          mpcal_rec_sink_stdio, d->rec_fp) < 0) {
			adisd_log(ADISD_LOG_ERR, "recording writer rejected its buffer");
			return ADISD_EXIT_SOFTWARE;
		}
	}
	return 0;
}

/* --- sensor start-up and recovery */

static void drain_drdy(struct adisd *d)
{
	struct adisd_drdy_event ev;
	/* Only a kernel event FIFO holds edges from before the configuration;
	 * the emulator and a replay report edges from now on. */
	if (d->drdy.is_timer || d->virtual_time)
		return;
	for (int i = 0; i < 64; i++)
		if (adisd_drdy_wait(&d->drdy, 0, &ev) != 1)
			break;
}

/* Fixed-size header fields: cut long values (a long scenario path) cleanly. */
static void copy_trunc(char *dst, size_t cap, const char *src)
{
	size_t n = strlen(src);
	if (n >= cap)
		n = cap - 1;
	memcpy(dst, src, n);
	dst[n] = '\0';
}

static void write_rec_header(struct adisd *d)
{
	struct mpcal_rec_header *h = &d->rec_hdr;
	memset(h, 0, sizeof(*h));
	h->flags = (uint16_t)((d->opt.rate_native ? 0u : MPCAL_REC_HF_RESAMPLED) |
	                      (d->kf_on ? MPCAL_REC_HF_KF_ON : 0u) |
	                      (d->calib.id[0] ? MPCAL_REC_HF_CALIBRATED : 0u));
	h->start_t_ns = (uint64_t)adisd_now(&d->clk);
	if (!d->virtual_time)
		h->start_realtime_ns = (uint64_t)log_time(d);
	h->smpl_prd = d->start_info.readback[0];
	h->sens_avg = d->start_info.readback[1];
	h->msc_ctrl = d->start_info.readback[2];
	h->gyro_range_dps = d->opt.adis.range == ADIS_SENS_RANGE_75    ? 75
	                    : d->opt.adis.range == ADIS_SENS_RANGE_150 ? 150
	                                                               : 300;
	h->sensor_rate_nominal_uhz = (uint32_t)(1000000000000000LL / d->period_nominal_ns);
	h->output_rate_uhz = d->opt.rate_native ? h->sensor_rate_nominal_uhz : 200000000u;
	snprintf(h->firmware_version, sizeof(h->firmware_version), "adisd %s", ADISD_VERSION);
	copy_trunc(h->calibration_id, sizeof(h->calibration_id), d->calib.id);
	copy_trunc(h->source, sizeof(h->source), d->opt.replay_spi[0] ? "replay" : d->opt.sensor);
	if (mpcal_rec_writer_header(&d->recw, h) < 0 || mpcal_rec_writer_flush(&d->recw) < 0)
		adisd_ev(&d->ev, ADISD_EV_LOG_ERROR, 1, 0, adisd_now(&d->clk));
	rec_event(d, MPCAL_EV_START, 0, d->opt.sensor);
	if (d->calib.id[0])
		rec_event(d, MPCAL_EV_CALIB_LOADED, 0, d->calib.id);
}

int adisd_start_sensor(struct adisd *d, bool reinit)
{
	int64_t backoff = d->opt.backoff_min_ns;
	char err[200];
	for (uint32_t attempt = 1;; attempt++) {
		if (adisd_stop_requested)
			return ADISD_EXIT_OK;
		if (d->opt.reset_gpio[0] && !d->virtual_time) {
			char chip[64];
			unsigned line;
			if (parse_gpio(d->opt.reset_gpio, chip, sizeof(chip), &line) == 0 &&
			    adisd_gpio_reset_pulse(chip, line, 1000000, err, sizeof(err)) < 0)
				adisd_log(ADISD_LOG_WARNING, "%s", err);
		}
		enum adis_start_result r = adis_start(&d->dev, &d->start_info);
		int64_t now = adisd_now(&d->clk);
		if (r == ADIS_START_OK) {
			const struct adis_startup_info *si = &d->start_info;
			adisd_ev_clear(&d->ev, ADISD_EV_START_FAIL, now);
			adisd_ev_clear(&d->ev, ADISD_EV_SELFTEST, now);
			adisd_log(
			    ADISD_LOG_INFO,
			    "sensor %s: supply %.3f V, SMPL_PRD 0x%04x SENS_AVG 0x%04x MSC_CTRL "
			    "0x%04x, self-test %s, flash writes %u, %.3f Hz nominal",
			    reinit ? "re-initialised" : "up",
			    (double)si->supply_raw * ADIS_SUPPLY_V_PER_LSB, si->readback[0],
			    si->readback[1], si->readback[2],
			    d->opt.adis.selftest ? "passed" : "not run", si->flash_count,
			    1e9 / (double)d->period_nominal_ns);
			d->emu_drdy.last_edge = (uint64_t)now;
			drain_drdy(d);
			d->bad_reads = 0;
			d->timeouts_in_row = 0;
			return 0;
		}
		adisd_ev(&d->ev, ADISD_EV_START_FAIL, 1, (int64_t)r, now);
		if (r == ADIS_START_SELFTEST_FAIL || r == ADIS_START_SELFTEST_HANG)
			adisd_ev(&d->ev, ADISD_EV_SELFTEST, 1, d->start_info.selftest_status, now);
		if (attempt == 1 || (attempt & (attempt - 1)) == 0)
			adisd_log(ADISD_LOG_ERR,
			          "sensor start-up attempt %u: %s (STATUS 0x%04x, supply raw %u, "
			          "read back 0x%04x/0x%04x/0x%04x%s%s); retrying in %.3f s",
			          attempt, adis_start_result_str(r), d->start_info.selftest_status,
			          d->start_info.supply_raw, d->start_info.readback[0],
			          d->start_info.readback[1], d->start_info.readback[2],
			          d->start_info.err ? ", " : "",
			          d->start_info.err ? strerror(-d->start_info.err) : "",
			          (double)backoff * 1e-9);
		if (d->replay && mpcal_spi_replay_error(d->replay)) {
			adisd_log(ADISD_LOG_ERR, "replay departed from the trace: %s",
			          mpcal_spi_replay_error(d->replay));
			return ADISD_EXIT_SOFTWARE;
		}
		if (d->opt.max_start_attempts && attempt >= d->opt.max_start_attempts) {
			adisd_log(ADISD_LOG_ERR, "sensor unavailable after %u attempts", attempt);
			return ADISD_EXIT_UNAVAILABLE;
		}
		if (d->emu) {
			/* The emulator's script ends: nothing more will ever answer. */
			uint64_t end = adis_emu_scenario_duration_ns(d->scenario);
			if ((uint64_t)now >= end) {
				adisd_log(ADISD_LOG_ERR,
				          "scenario ended while the sensor was down");
				return ADISD_EXIT_UNAVAILABLE;
			}
		}
		adisd_sleep_for(&d->clk, backoff);
		backoff = backoff * 2 > d->opt.backoff_max_ns ? d->opt.backoff_max_ns : backoff * 2;
		if (d->start_info.err && !strncmp(d->opt.sensor, "spidev:", 7) && !d->replay) {
			/* The transport failed, not the sensor: the device node may have gone
			 * and come back, which the old fd never sees. */
			if (adisd_spidev_reopen(&d->spidev, d->opt.sensor + 7,
			                        d->opt.adis.sclk_fast_hz, err, sizeof(err)) < 0 &&
			    (attempt == 1 || (attempt & (attempt - 1)) == 0))
				adisd_log(ADISD_LOG_ERR, "%s", err);
		}
	}
}

static int reinit(struct adisd *d, enum adisd_event why, int64_t value)
{
	int64_t now = adisd_now(&d->clk);
	adisd_ev(&d->ev, ADISD_EV_REINIT, 1, (int64_t)why, now);
	adisd_log(ADISD_LOG_WARNING, "re-initialising the sensor after: %s (value %lld)",
	          adisd_event_name(why), (long long)value);
	adisd_ev_drain(&d->ev);
	rec_event(d, MPCAL_EV_SENSOR_FAULT, (uint32_t)why, adisd_event_name(why));
	/* A re-initialisation that did not bring back a single good sample is
	 * followed by a longer wait before the next one (doubling, capped). */
	if (d->reinit_without_sample) {
		adisd_sleep_for(&d->clk, d->reinit_backoff_ns);
		d->reinit_backoff_ns = d->reinit_backoff_ns * 2 > d->opt.backoff_max_ns
		                           ? d->opt.backoff_max_ns
		                           : d->reinit_backoff_ns * 2;
	} else {
		d->reinit_backoff_ns = d->opt.backoff_min_ns;
	}
	d->reinit_without_sample = true;
	adisd_rs_restart(&d->rs);
	if (d->kf_on)
		kf_fixed_init(&d->kf, &d->kf_par);
	d->period_measured = false;
	int rc = adisd_start_sensor(d, true);
	if (rc == 0) {
		d->recovered_pending = true;
		d->reinit_attempt++;
		rec_event(d, MPCAL_EV_RECOVERY, d->reinit_attempt, NULL);
		adisd_ev_clear(&d->ev, ADISD_EV_REINIT, adisd_now(&d->clk));
	}
	return rc;
}

/* --- per sample */

static void decode_status(struct adisd *d, uint16_t st, int64_t t)
{
	d->cnt.status_reads++;
	for (unsigned b = 0; b < 16; b++)
		if (st & (1u << b))
			d->cnt.status_bits[b]++;
	if (st & (ADIS_STATUS_ALARM1 | ADIS_STATUS_ALARM2))
		adisd_ev(&d->ev, ADISD_EV_ALARM, 1, st, t);
	else
		adisd_ev_clear(&d->ev, ADISD_EV_ALARM, t);
	if (st & ADIS_STATUS_OVERRANGE)
		adisd_ev(&d->ev, ADISD_EV_OVERRANGE, 1, st, t);
	else
		adisd_ev_clear(&d->ev, ADISD_EV_OVERRANGE, t);
	if (st & (ADIS_STATUS_VCC_HIGH | ADIS_STATUS_VCC_LOW))
		adisd_ev(&d->ev, ADISD_EV_SUPPLY, 1, st, t);
	else
		adisd_ev_clear(&d->ev, ADISD_EV_SUPPLY, t);
	if (st & ADIS_STATUS_SPI_FAIL)
		adisd_ev(&d->ev, ADISD_EV_SPI_COMM, 1, st, t);
	if (st & ADIS_STATUS_FLASH_FAIL)
		adisd_ev(&d->ev, ADISD_EV_FLASH, 1, st, t);
	if (st & 0xFC20u)
		adisd_ev(&d->ev, ADISD_EV_SELFTEST, 1, st, t);
}

static void clear_sensor_faults(struct adisd *d, int64_t t)
{
	static const enum adisd_event evs[] = {
	    ADISD_EV_SPI_ERROR,    ADISD_EV_ALL_ONES,  ADISD_EV_ALL_ZEROS, ADISD_EV_STALE,
	    ADISD_EV_DRDY_TIMEOUT, ADISD_EV_LATE_READ, ADISD_EV_MISSED};
	for (size_t i = 0; i < sizeof(evs) / sizeof(evs[0]); i++)
		adisd_ev_clear(&d->ev, evs[i], t);
}

static void send_frames(struct adisd *d, const struct mpcal_can_frame *f, size_t n, int64_t t)
{
	for (unsigned s = 0; s < d->n_sinks; s++) {
		struct adisd_can_sink *k = &d->sinks[s];
		for (size_t i = 0; i < n; i++) {
			int rc = k->ops->send(k->ctx, &f[i], t);
			if (rc == 0) {
				d->cnt.frames++;
				continue;
			}
			/* events carry board time like all others (t is the log's clock) */
			if (rc == -ENOBUFS)
				adisd_ev(&d->ev, ADISD_EV_CAN_DROP, 1, (int64_t)s,
				         adisd_now(&d->clk));
			else
				adisd_ev(&d->ev, ADISD_EV_CAN_ERROR, 1, rc, adisd_now(&d->clk));
			/* Whatever the cause (full queue, interface down), the frame is
			 * lost: the bus must learn of it from the health frames. */
			d->health.can_drops++;
		}
	}
}

static void update_health(struct adisd *d, const struct mpcal_sample *s)
{
	struct mpcal_can_health *h = &d->health;
	h->missed_samples = (uint32_t)d->ev.total[ADISD_EV_MISSED];
	h->spi_errors =
	    (uint32_t)(d->ev.total[ADISD_EV_SPI_ERROR] + d->ev.total[ADISD_EV_ALL_ONES] +
	               d->ev.total[ADISD_EV_ALL_ZEROS]);
	h->resyncs = (uint32_t)d->rs.st.phase_clamped;
	h->recoveries = (uint32_t)d->ev.total[ADISD_EV_REINIT];
	h->drdy_timeouts = (uint32_t)d->ev.total[ADISD_EV_DRDY_TIMEOUT];
	h->alarm_samples = (uint32_t)d->ev.total[ADISD_EV_EA];
	h->stale_samples = (uint32_t)d->ev.total[ADISD_EV_STALE];
	h->kf_saturations = (uint32_t)d->ev.total[ADISD_EV_KF_SAT];
	h->supply_raw = s->raw[MPCAL_RAW_SUPPLY];
	if (s->present & MPCAL_P_STATUS)
		h->last_status = s->status;
	h->smpl_prd = d->start_info.readback[0];
	h->sens_avg = d->start_info.readback[1];
	h->msc_ctrl_lo = (uint8_t)(d->start_info.readback[2] & 0xFFu);
}

static void emit(struct adisd *d, const struct mpcal_sample *o, int64_t edge_ns,
                 int64_t host_read_end)
{
	struct mpcal_can_frame fr[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE + 1];
	int64_t t = log_time(d);
	struct mpcal_sample rec_o;
	if (d->recovered_pending) {
		/* The first output after a re-initialisation says so, whichever
		 * sensor samples it was made from. */
		rec_o = *o;
		rec_o.flags |= MPCAL_SF_RECOVERED;
		o = &rec_o;
		d->recovered_pending = false;
	}
	size_t n = mpcal_can_pack_sample(o, &d->cancfg, fr, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
	if (d->opt.can_health_every) {
		/* One counter page per sample, spread over the first pages of
		 * each health period, so the bus never sees a burst. */
		uint32_t ph = o->seq % d->opt.can_health_every;
		if (ph + 1 < MPCAL_CAN_HP_COUNT) {
			update_health(d, o);
			n += mpcal_can_pack_health_page(&d->health, ph + 1, o->seq,
			                                mpcal_can_status(o), &d->cancfg, &fr[n]);
		}
	}
	send_frames(d, fr, n, t);
	if (d->rec_fp && mpcal_rec_writer_sample(&d->recw, o) == MPCAL_REC_E_FULL)
		adisd_ev(&d->ev, ADISD_EV_REC_DROP, 1, 0, adisd_now(&d->clk));
	/* Latency from the data-ready edge to the last frame queued: on the
	 * virtual clock the bus time is virtual and the CPU time is measured. */
	int64_t lat;
	if (d->virtual_time)
		lat = adisd_now(&d->clk) - edge_ns + (adisd_host_mono_ns() - host_read_end);
	else
		lat = adisd_host_mono_ns() - edge_ns;
	adisd_hist_add(&d->timing.latency, lat);
	adisd_hist_add(&d->timing.age, adisd_now(&d->clk) - (int64_t)o->t_ns);
	d->cnt.samples_out++;
	d->since_flush++;
	if (!d->seq0_set) {
		d->seq0 = o->seq;
		d->seq0_set = true;
	}
	if (d->out_target && (uint64_t)(o->seq - d->seq0) + 1u >= d->out_target)
		adisd_stop_requested = 1;
}

/* The Kalman filter runs on the output stream: on the 200.000 Hz grid its
 * sample interval is exactly 5 ms, with --rate native it is the sensor's
 * (measured) period. Filtering after the resampler rather than before also
 * means the resampler interpolates the calibrated values only. */
void adisd_filter_sample(struct adisd *d, struct mpcal_sample *s, int64_t edge_ns)
{
	if (!d->kf_on)
		return;
	kf_fixed_update(&d->kf, s->accel, NULL);
	const uint32_t kf_flags = d->kf.flags;
	uint32_t f = kf_fixed_state_micro_si(&d->kf, s->kf_acc, s->kf_vel, s->kf_pos);
	s->kf_sat = (uint16_t)((kf_flags | f) & 0x1FFu);
	s->present |= MPCAL_P_KF_ALL;
	s->flags |= MPCAL_SF_KF_ON;
	if (s->kf_sat || (kf_flags & (KF_FLAG_COV | KF_FLAG_ARITH)))
		s->flags |= MPCAL_SF_KF_SAT;
	/* Counted per sample with a state at its limit (the filter's own
	 * arithmetic saturations included); logged once per episode. */
	if (s->kf_sat || d->kf.sat_count != d->kf_sat_prev) {
		adisd_ev(&d->ev, ADISD_EV_KF_SAT, 1, s->kf_sat, edge_ns);
		d->kf_sat_prev = d->kf.sat_count;
	} else {
		adisd_ev_clear(&d->ev, ADISD_EV_KF_SAT, edge_ns);
	}
}

void adisd_decode_sample(struct adisd *d, const struct adis_raw *raw, int64_t edge_ns,
                         uint64_t missed, struct mpcal_sample *s)
{
	memset(s, 0, sizeof(*s));
	s->t_ns = (uint64_t)edge_ns;
	for (unsigned i = 0; i < ADIS_NCH; i++)
		s->raw[i] = raw->word[i]; /* ADIS_CH_* is register order, as MPCAL_RAW_* */
	s->present = MPCAL_P_RAW_ALL & ~MPCAL_P_RAW(MPCAL_RAW_AUX_ADC);
	if (raw->ea) {
		s->flags |= MPCAL_SF_EA;
		s->status = raw->status;
		s->present |= MPCAL_P_STATUS;
		adisd_ev(&d->ev, ADISD_EV_EA, 1, raw->status, edge_ns);
		decode_status(d, raw->status, edge_ns);
	} else {
		adisd_ev_clear(&d->ev, ADISD_EV_EA, edge_ns);
		adisd_ev_clear(&d->ev, ADISD_EV_ALARM, edge_ns);
		adisd_ev_clear(&d->ev, ADISD_EV_OVERRANGE, edge_ns);
		adisd_ev_clear(&d->ev, ADISD_EV_SUPPLY, edge_ns);
	}
	if (missed)
		s->flags |= MPCAL_SF_GAP;
	uint32_t sat = 0;
	adisd_calib_apply(&d->calib, s, &sat);
	if (sat)
		adisd_ev(&d->ev, ADISD_EV_CAL_SAT, sat, 0, edge_ns);
}

void adisd_process_sample(struct adisd *d, const struct adis_raw *raw, int64_t edge_ns,
                          uint64_t missed, int64_t host_read_end)
{
	struct mpcal_sample s;
	adisd_decode_sample(d, raw, edge_ns, missed, &s);
	if (d->opt.rate_native) {
		adisd_rs_push(&d->rs, d->k, &s, NULL, 0); /* clock tracking only */
		s.seq = (uint32_t)d->k;
		adisd_filter_sample(d, &s, edge_ns);
		emit(d, &s, edge_ns, host_read_end);
	} else {
		struct mpcal_sample out[4];
		uint64_t skipped = d->rs.st.skipped;
		unsigned n = adisd_rs_push(&d->rs, d->k, &s, out, 4);
		if (d->rs.st.skipped != skipped)
			adisd_ev(&d->ev, ADISD_EV_RS_SKIP, d->rs.st.skipped - skipped, 0, edge_ns);
		for (unsigned i = 0; i < n; i++) {
			adisd_filter_sample(d, &out[i], edge_ns);
			emit(d, &out[i], edge_ns, host_read_end);
		}
		if (n)
			adisd_ev_clear(&d->ev, ADISD_EV_RS_SKIP, edge_ns);
	}
}

/* --- between samples */

static void flush_outputs(struct adisd *d)
{
	for (unsigned s = 0; s < d->n_sinks; s++)
		if (d->sinks[s].ops->flush(d->sinks[s].ctx) < 0)
			adisd_ev(&d->ev, ADISD_EV_LOG_ERROR, 1, s, adisd_now(&d->clk));
	if (d->rec_fp) {
		if (mpcal_rec_writer_flush(&d->recw) < 0 || fflush(d->rec_fp) != 0)
			adisd_ev(&d->ev, ADISD_EV_LOG_ERROR, 1, 9, adisd_now(&d->clk));
	}
	d->since_flush = 0;
}

static void reload_calibration(struct adisd *d)
{
	char err[400];
	struct adisd_calib nc;
	int64_t t = adisd_now(&d->clk);
	if (!d->opt.calib_path[0]) {
		adisd_log(ADISD_LOG_NOTICE, "SIGHUP: no calibration file configured");
		return;
	}
	int32_t gyro_upl = d->calib.gyro.units_per_lsb;
	/* Parse into a copy: the sample loop keeps the old one until the new
	 * one is complete and checked, so no sample is lost or half-calibrated. */
	if (adisd_calib_load(d->opt.calib_path, gyro_upl, &nc, err, sizeof(err)) < 0) {
		adisd_ev(&d->ev, ADISD_EV_CALIB_REJECT, 1, 0, t);
		adisd_log(ADISD_LOG_ERR, "SIGHUP: %s; keeping calibration %s", err,
		          d->calib.id[0] ? d->calib.id : "(nominal)");
		return;
	}
	d->calib = nc;
	adisd_ev(&d->ev, ADISD_EV_CALIB_RELOAD, 1, 0, t);
	adisd_ev_clear(&d->ev, ADISD_EV_CALIB_RELOAD, t);
	adisd_log(ADISD_LOG_INFO, "SIGHUP: calibration %s loaded", nc.id);
	rec_event(d, MPCAL_EV_CALIB_LOADED, 0, nc.id);
}

static void between_samples(struct adisd *d)
{
	if (!d->period_measured && d->rs.n_track >= 256u) {
		/* Once per start. At the sensor rate (--rate native) the tracked
		 * period replaces the nominal one as the filter's sample interval;
		 * on the 200 Hz grid the filter's interval is exactly 5 ms anyway. */
		int64_t p = period_ns(d);
		bool kf_dt = d->kf_on && d->opt.rate_native && kf_setup(d, p, false) == 0;
		adisd_log(ADISD_LOG_INFO,
		          "sensor period measured: %.3f us (nominal %.3f us, %+.1f ppm)%s",
		          (double)d->rs.period_q8 / 256e3, (double)d->period_nominal_ns * 1e-3,
		          ((double)d->rs.period_q8 / 256.0 / (double)d->period_nominal_ns - 1) *
		              1e6,
		          kf_dt ? "; Kalman filter dt updated" : "");
		d->period_measured = true;
	}
	if (adisd_reload_requested) {
		adisd_reload_requested = 0;
		reload_calibration(d);
	}
	if (d->since_flush >= ADISD_FLUSH_EVERY)
		flush_outputs(d);
	adisd_ev_drain(&d->ev);
	if (adisd_stats_requested) {
		adisd_stats_requested = 0;
		adisd_print_stats(d, stderr);
	}
}

static void realtime_setup(struct adisd *d)
{
	if (d->opt.cpu >= 0) {
		cpu_set_t set;
		CPU_ZERO(&set);
		CPU_SET((unsigned)d->opt.cpu, &set);
		if (sched_setaffinity(0, sizeof(set), &set) < 0)
			adisd_log(ADISD_LOG_WARNING, "cannot pin to CPU %d: %s", d->opt.cpu,
			          strerror(errno));
	}
	if (d->opt.sched_fifo_priority > 0) {
		struct sched_param sp = {.sched_priority = d->opt.sched_fifo_priority};
		if (sched_setscheduler(0, SCHED_FIFO, &sp) < 0)
			adisd_log(ADISD_LOG_WARNING,
			          "cannot use SCHED_FIFO %d: %s (needs "
			          "CAP_SYS_NICE or LimitRTPRIO)",
			          d->opt.sched_fifo_priority, strerror(errno));
	}
	if (d->opt.mlockall && !d->replay) {
		/* MCL_ONFAULT (Linux 4.4): lock every page the daemon touches, and
		 * only those, instead of pulling all of libc's and libm's text into
		 * RAM (that alone is 2.8 MiB). The sample loop's pages are touched
		 * by the first samples and stay resident from then on. */
		int flags = MCL_CURRENT | MCL_FUTURE;
#ifdef MCL_ONFAULT
		flags |= MCL_ONFAULT;
#endif
		if (mlockall(flags) < 0)
			adisd_log(ADISD_LOG_WARNING,
			          "mlockall: %s (needs CAP_IPC_LOCK or "
			          "LimitMEMLOCK)",
			          strerror(errno));
		/* Touch the stack the loop will use so no page fault happens later. */
		volatile char stack[64 * 1024];
		for (size_t i = 0; i < sizeof(stack); i += 4096)
			stack[i] = 0;
	}
}

int adisd_run(struct adisd *d)
{
	int rc = adisd_start_sensor(d, false);
	if (rc)
		return rc;
	if (adisd_stop_requested)
		return 0;
	if (d->rec_fp)
		write_rec_header(d);
	realtime_setup(d);
	adisd_ev_drain(&d->ev);
	bool after_reinit = false;
	while (!adisd_stop_requested) {
		int64_t p = period_ns(d);
		struct adisd_drdy_event ev;
		int w = adisd_drdy_wait(&d->drdy, p * (int64_t)d->opt.drdy_timeout_periods, &ev);
		if (d->spirec) {
			if (w == 1) {
				int64_t v = ev.seqno == ADISD_SEQNO_UNKNOWN
				                ? -1 - (int64_t)ev.queued
				                : (int64_t)(ev.seqno << 8 |
				                            (ev.queued > 255 ? 255 : ev.queued));
				mpcal_spi_recorder_event(d->spirec, (uint64_t)ev.t_ns, "drdy", v);
			} else if (w == 0) {
				mpcal_spi_recorder_event(d->spirec, (uint64_t)adisd_now(&d->clk),
				                         "drdy_timeout", 0);
			}
		}
		if (w == -EINTR)
			continue;
		if (w == -ENODATA) {
			adisd_log(ADISD_LOG_NOTICE, "%s ended",
			          d->replay ? "replayed trace" : "emulator scenario");
			break;
		}
		if (w < 0) {
			adisd_log(ADISD_LOG_ERR, "data-ready wait failed: %s", strerror(-w));
			d->exit_code = ADISD_EXIT_IOERR;
			break;
		}
		if (w == 0) {
			int64_t now = adisd_now(&d->clk);
			adisd_ev(&d->ev, ADISD_EV_DRDY_TIMEOUT, 1, now, now);
			if (++d->timeouts_in_row >= d->opt.fault_threshold) {
				if ((rc = reinit(d, ADISD_EV_DRDY_TIMEOUT, d->timeouts_in_row)))
					return rc;
				after_reinit = true;
			}
			between_samples(d);
			continue;
		}
		d->timeouts_in_row = 0;
		d->cnt.edges++;
		int64_t now0 = adisd_now(&d->clk);
		struct adis_raw raw;
		int err = 0;
		enum adis_read_result r = adis_read_sample(&d->dev, &raw, &err);
		int64_t now1 = adisd_now(&d->clk);
		int64_t host_end = adisd_host_mono_ns();
		adisd_hist_add(&d->timing.bus_time, now1 - now0);
		d->last_read_end_ns = now1;
		if (r == ADIS_READ_STALE && d->drdy.is_timer) {
			d->cnt.stale_timer++;
			between_samples(d);
			continue;
		}
		/* Sensor sample index: missed samples from the edge counter and
		 * from the time since the last edge, whichever says more. */
		uint64_t missed = 0, steps = 1;
		if (d->have_last_edge) {
			int64_t gap = ev.t_ns - d->last_edge_ns;
			/* Timer ticks are half a period apart, so a read can come
			 * 1.5 periods after the previous one without a sample lost:
			 * round from a quarter period there. */
			const int64_t pn = d->period_nominal_ns; /* counting steps needs no
			                                          * better than 1 %; the tracked
			                                          * period could be fooled */
			int64_t nsteps = (gap + (d->drdy.is_timer ? pn / 4 : pn / 2)) / pn;
			if (nsteps < 1)
				nsteps = 1;
			steps = (uint64_t)nsteps;
			if (ev.seqno != ADISD_SEQNO_UNKNOWN &&
			    d->last_seqno != ADISD_SEQNO_UNKNOWN && ev.seqno > d->last_seqno &&
			    ev.seqno - d->last_seqno > steps && !after_reinit)
				steps = ev.seqno - d->last_seqno;
			if (!after_reinit && steps > 1)
				missed = steps - 1;
			if (steps == 1 && !d->drdy.is_timer)
				adisd_timing_jitter(&d->timing, gap - p);
		}
		d->have_last_edge = true;
		d->last_edge_ns = ev.t_ns;
		d->last_seqno = ev.seqno;
		d->k += d->cnt.edges == 1 ? 0 : steps;
		after_reinit = false;
		if (missed)
			adisd_ev(&d->ev, ADISD_EV_MISSED, missed, (int64_t)d->k, ev.t_ns);

		if (r != ADIS_READ_OK) {
			enum adisd_event e = r == ADIS_READ_ALL_ONES    ? ADISD_EV_ALL_ONES
			                     : r == ADIS_READ_ALL_ZEROS ? ADISD_EV_ALL_ZEROS
			                     : r == ADIS_READ_STALE     ? ADISD_EV_STALE
			                     : r == ADIS_READ_TORN      ? ADISD_EV_LATE_READ
			                                                : ADISD_EV_SPI_ERROR;
			adisd_ev(&d->ev, e, 1, r == ADIS_READ_SPI_ERROR ? err : (int64_t)d->k,
			         ev.t_ns);
			if (r == ADIS_READ_TORN)
				d->cnt.torn++;
			if (d->replay && mpcal_spi_replay_error(d->replay)) {
				adisd_log(ADISD_LOG_ERR, "replay departed from the trace: %s",
				          mpcal_spi_replay_error(d->replay));
				d->exit_code = ADISD_EXIT_SOFTWARE;
				break;
			}
			if (r == ADIS_READ_SPI_ERROR && err == -ENODATA && d->replay) {
				adisd_log(ADISD_LOG_NOTICE, "replayed trace ended");
				break;
			}
			/* Stale and torn reads are timing events, not a sensor fault. */
			if (e != ADISD_EV_STALE && e != ADISD_EV_LATE_READ &&
			    ++d->bad_reads >= d->opt.fault_threshold) {
				if ((rc = reinit(d, e, d->bad_reads)))
					return rc;
				after_reinit = true;
			}
			between_samples(d);
			continue;
		}
		d->bad_reads = 0;
		d->reinit_without_sample = false;
		d->cnt.samples_read++;
		clear_sensor_faults(d, ev.t_ns);
		if (ev.queued)
			adisd_ev(&d->ev, ADISD_EV_MISSED, 0, ev.queued, ev.t_ns);
		adisd_process_sample(d, &raw, ev.t_ns, missed, host_end);
		between_samples(d);
	}
	return d->exit_code;
}

void adisd_print_stats(const struct adisd *d, FILE *fp)
{
	const struct adisd_timing *t = &d->timing;
	fprintf(fp,
	        "<6>adisd: counters: edges %" PRIu64 ", samples read %" PRIu64
	        ", samples out %" PRIu64 ", frames %" PRIu64 ", timer idle reads %" PRIu64 "\n",
	        d->cnt.edges, d->cnt.samples_read, d->cnt.samples_out, d->cnt.frames,
	        d->cnt.stale_timer);
	fprintf(fp, "<6>adisd: events:");
	for (unsigned e = 0; e < ADISD_EV_COUNT; e++)
		fprintf(fp, " %s %" PRIu64, adisd_event_name((enum adisd_event)e), d->ev.total[e]);
	fprintf(fp, "\n");
	fprintf(fp,
	        "<6>adisd: resampler: in %" PRIu64 ", out %" PRIu64 ", skipped %" PRIu64
	        ", phase clamps %" PRIu64 ", period %.3f us\n",
	        d->rs.st.in, d->rs.st.out, d->rs.st.skipped, d->rs.st.phase_clamped,
	        (double)d->rs.period_q8 / 256e3);
	const struct adisd_hist *l = &t->latency, *b = &t->bus_time;
	fprintf(fp,
	        "<6>adisd: edge-to-frame latency (%s): n %" PRIu64 ", min %.1f us, p50 %.1f us, "
	        "p99 %.1f us, p99.9 %.1f us, max %.1f us\n",
	        d->virtual_time ? "virtual bus time + measured CPU time" : "monotonic", l->n,
	        (double)l->min * 1e-3, (double)adisd_hist_quantile(l, 0.5) * 1e-3,
	        (double)adisd_hist_quantile(l, 0.99) * 1e-3,
	        (double)adisd_hist_quantile(l, 0.999) * 1e-3, (double)l->max * 1e-3);
	const struct adisd_hist *g = &t->age;
	fprintf(
	    fp,
	    "<6>adisd: output age when queued (time stamp to frame): min %.1f us, mean %.1f us, "
	    "max %.1f us\n",
	    (double)g->min * 1e-3, g->n ? (double)g->sum / (double)g->n * 1e-3 : 0.0,
	    (double)g->max * 1e-3);
	fprintf(fp,
	        "<6>adisd: SPI bus time per sample: n %" PRIu64 ", min %.1f us, mean %.1f us, "
	        "max %.1f us (%u frames; datasheet minimum %u x %.0f us = %.0f us)\n",
	        b->n, (double)b->min * 1e-3, b->n ? (double)b->sum / (double)b->n * 1e-3 : 0.0,
	        (double)b->max * 1e-3, ADIS_SAMPLE_FRAMES, ADIS_SAMPLE_FRAMES,
	        ADIS_FAST_TDATARATE_NS * 1e-3, ADIS_SAMPLE_FRAMES * ADIS_FAST_TDATARATE_NS * 1e-3);
	double jm = t->jit_n ? (double)t->jit_sum / (double)t->jit_n : 0.0;
	double jr = t->jit_n ? sqrt((double)t->jit_sum2 / (double)t->jit_n) : 0.0;
	fprintf(fp,
	        "<6>adisd: data-ready interval jitter: n %" PRIu64 ", mean %.3f us, rms %.1f us, "
	        "max |dev| %.1f us; missed samples %" PRIu64 "\n",
	        t->jit_n, jm * 1e-3, jr, (double)t->jit_max_abs_ns * 1e-3,
	        d->ev.total[ADISD_EV_MISSED]);
	for (unsigned s = 0; s < d->n_sinks; s++) {
		const struct adisd_can_stats *cs = d->sinks[s].stats;
		fprintf(fp,
		        "<6>adisd: CAN sink %u: sent %" PRIu64 ", dropped %" PRIu64
		        ", errors %" PRIu64 "\n",
		        s, cs->sent, cs->dropped, cs->errors);
	}
	if (d->rec_fp)
		fprintf(fp, "<6>adisd: recording: %" PRIu64 " records, %" PRIu64 " dropped\n",
		        d->recw.records, d->recw.dropped);
	fflush(fp);
}

void adisd_teardown(struct adisd *d)
{
	if (d->rec_fp) {
		rec_event(d, MPCAL_EV_STOP, 0, NULL);
		flush_outputs(d);
		fclose(d->rec_fp);
		d->rec_fp = NULL;
	}
	for (unsigned s = 0; s < d->n_sinks; s++)
		d->sinks[s].ops->close(d->sinks[s].ctx);
	d->n_sinks = 0;
	adisd_ev_drain(&d->ev);
	if (d->spirec) {
		mpcal_spi_recorder_close(d->spirec); /* closes only the recorder */
		d->spirec = NULL;
	}
	if (d->bus.ops && d->wrap_bus && d->test_bus.ops && d->test_bus.ops->close)
		d->test_bus.ops->close(d->test_bus.ctx);
	if (d->base_bus.ops && d->base_bus.ops->close)
		d->base_bus.ops->close(d->base_bus.ctx);
	d->base_bus.ops = NULL;
	if (d->drdy.ops && d->drdy.ops->close)
		d->drdy.ops->close(d->drdy.ctx);
	d->drdy.ops = NULL;
	if (d->emu)
		adis_emu_destroy(d->emu);
	d->emu = NULL;
	if (d->scenario)
		adis_emu_scenario_free(d->scenario);
	d->scenario = NULL;
}
