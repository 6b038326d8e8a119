/* The ADIS16350 device model: internal sample clock, physics per sample, the
 * Bartlett filter, output registers with ND/EA, STATUS, GLOB_CMD state machine,
 * SPI frame protocol with the timing rules, data-ready and the DIO lines.
 * Assumptions where the data sheet is silent are listed in README.md. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "emu_internal.h"
#include "mpcal/physics.h"

#define NOUT       ADIS_EMU_OUT_COUNT
#define FILT_MAX   64u
#define ALARM_HIST 256u

enum busy {
	B_NONE,
	B_STARTUP,  /* power-on: SPI dead, no samples */
	B_RESET,    /* software or RST pin reset: same */
	B_SLEEP,    /* SLP_CNT sleep: no samples, a CS pulse wakes */
	B_WAKE,     /* sleep recovery: SPI dead, no samples */
	B_SELFTEST, /* internal self-test: samples frozen, SPI answers */
	B_FLASH,    /* flash update: same */
	B_PAN,      /* precision autonull: same, gyro averaged */
};

struct filt {
	double x[FILT_MAX], y1[FILT_MAX];
	double s1, s2;
	unsigned idx;
	int primed;
};

struct adis_emu {
	const struct adis_emu_scenario *sc;
	uint64_t seed;
	struct emu_rng rng;
	uint16_t reg[32]; /* word registers; outputs hold data bits only */
	uint16_t flash[32];
	uint16_t nd;     /* bit i: output i holds unread data */
	int touched;     /* an output register was read since the last update */
	int have_update; /* an update happened since power-on/reset */
	uint16_t status;
	uint16_t pending; /* MISO word of the next frame */
	int alarm_cond;   /* alarm condition at the last sample (for the alarm output) */
	/* sample grid: sample k (k >= 1) at grid_t0 + k * period_ns */
	int grid_on;
	uint64_t grid_t0, grid_k;
	double period_ns, ts_nominal_s;
	uint64_t last_pulse_ns;
	int pulsed;
	/* busy state */
	enum busy busy;
	uint64_t busy_end;
	uint64_t busy_start;
	double pan_sum[3];
	uint64_t pan_n;
	/* frames */
	int have_prev;
	uint64_t prev_fall, prev_rise;
	uint64_t now;
	/* physics */
	int seg_cursor, amb_cursor;
	double we_n[3];
	double gm[6], rw[6];
	struct filt filt[6];
	unsigned filt_n;
	double last_filtered[6]; /* analog, filtered, before offsets */
	int16_t alarm_hist[2][ALARM_HIST];
	unsigned alarm_src[2]; /* source of each history, 0 = none yet */
	unsigned alarm_idx;
	uint64_t sample_count;
	struct adis_emu_sample cur;
	struct adis_emu_stats st;
};

/* --- small helpers */

static int16_t sext(uint16_t v, unsigned bits)
{
	const uint16_t m = (uint16_t)(1u << (bits - 1));
	v = (uint16_t)(v & ((1u << bits) - 1u));
	return (int16_t)((int)(v ^ m) - (int)m);
}

static int clampi(long v, int lo, int hi)
{
	return v < lo ? lo : v > hi ? hi : (int)v;
}

static unsigned sens_range_code(uint16_t sens)
{
	const unsigned r = (sens & ADIS_SENS_RANGE_MASK) >> ADIS_SENS_RANGE_SHIFT;
	/* the highest set bit selects; 000 is not a documented setting: treat as 300 */
	if (r & ADIS_SENS_RANGE_300 || r == 0)
		return ADIS_SENS_RANGE_300;
	if (r & ADIS_SENS_RANGE_150)
		return ADIS_SENS_RANGE_150;
	return ADIS_SENS_RANGE_75;
}

static double gyro_lsb_dps(uint16_t sens)
{
	const unsigned r = sens_range_code(sens);
	return r == ADIS_SENS_RANGE_300   ? ADIS_GYRO_DPS_PER_LSB_300
	       : r == ADIS_SENS_RANGE_150 ? ADIS_GYRO_DPS_PER_LSB_300 / 2.0
	                                  : ADIS_GYRO_DPS_PER_LSB_300 / 4.0;
}

static double gyro_rated_dps(uint16_t sens)
{
	const unsigned r = sens_range_code(sens);
	return r == ADIS_SENS_RANGE_300   ? ADIS_GYRO_RATED_DPS_300
	       : r == ADIS_SENS_RANGE_150 ? ADIS_GYRO_RATED_DPS_300 / 2.0
	                                  : ADIS_GYRO_RATED_DPS_300 / 4.0;
}

static unsigned filter_taps(uint16_t sens)
{
	unsigned m = sens & ADIS_SENS_FILTER_MASK;
	if (m > ADIS_SENS_FILTER_M_MAX)
		m = ADIS_SENS_FILTER_M_MAX;
	const unsigned r = sens_range_code(sens);
	if (r == ADIS_SENS_RANGE_150 && m < ADIS_SENS_MIN_M_150)
		m = ADIS_SENS_MIN_M_150;
	if (r == ADIS_SENS_RANGE_75 && m < ADIS_SENS_MIN_M_75)
		m = ADIS_SENS_MIN_M_75;
	return 1u << m;
}

static int fast_mode(const struct adis_emu *e)
{
	return (e->reg[ADIS_REG_SMPL_PRD / 2] & 0xFFu) <= ADIS_FAST_MODE_MAX_SMPL_PRD;
}

static double ts_nominal_s(uint16_t smpl)
{
	const double tb = (smpl & ADIS_SMPL_PRD_SLOW_TB) ? ADIS_TB_SLOW_S : ADIS_TB_FAST_S;
	/* NS = 0 is below the data sheet's minimum of 0x01; the kernel can write it:
	 * the emulator then samples at the base rate */
	return tb * (double)((smpl & ADIS_SMPL_PRD_NS_MASK) + 1u);
}

static void update_period(struct adis_emu *e)
{
	e->ts_nominal_s = ts_nominal_s(e->reg[ADIS_REG_SMPL_PRD / 2]);
	/* a fast sensor oscillator makes shorter periods in board time */
	e->period_ns = e->ts_nominal_s * 1e9 / (1.0 + e->sc->clock_ppm * 1e-6);
}

static uint64_t grid_time(const struct adis_emu *e, uint64_t k)
{
	return e->grid_t0 + (uint64_t)llround((double)k * e->period_ns);
}

static int fault_active(const struct adis_emu *e, enum adis_emu_fault_kind kind, uint64_t t,
                        const struct adis_emu_fault **which)
{
	for (int i = 0; i < e->sc->n_faults; i++) {
		const struct adis_emu_fault *f = &e->sc->faults[i];
		if (f->kind == kind && t >= f->t0_ns && t < f->t1_ns) {
			if (which)
				*which = f;
			return 1;
		}
	}
	return 0;
}

static double supply_at(const struct adis_emu *e, uint64_t t)
{
	const struct adis_emu_fault *f;
	if (fault_active(e, ADIS_EMU_FAULT_SUPPLY, t, &f))
		return f->value;
	return e->sc->supply_v;
}

static int drdy_blocked(const struct adis_emu *e, uint64_t t, uint64_t *until)
{
	for (int i = 0; i < e->sc->n_faults; i++) {
		const struct adis_emu_fault *f = &e->sc->faults[i];
		const int stops = f->kind == ADIS_EMU_FAULT_DRDY_STOP ||
		                  ((f->kind == ADIS_EMU_FAULT_DISCONNECT_ONES ||
		                    f->kind == ADIS_EMU_FAULT_DISCONNECT_ZEROS) &&
		                   (f->mask & 1u));
		if (stops && t >= f->t0_ns && t < f->t1_ns) {
			if (until)
				*until = f->t1_ns;
			return 1;
		}
	}
	return 0;
}

/* --- filter */

static void filters_flush(struct adis_emu *e)
{
	for (int c = 0; c < 6; c++)
		e->filt[c].primed = 0;
	e->filt_n = filter_taps(e->reg[ADIS_REG_SENS_AVG / 2]);
}

/* Bartlett window = two cascaded N-tap moving averages [DS p.17]. */
static double filt_step(struct filt *f, unsigned n, double x)
{
	if (!f->primed) {
		/* flushed taps are refilled with the first new sample (no start transient) */
		for (unsigned i = 0; i < FILT_MAX; i++) {
			f->x[i] = x;
			f->y1[i] = x;
		}
		f->s1 = x * (double)n;
		f->s2 = x * (double)n;
		f->idx = 0;
		f->primed = 1;
		return x;
	}
	const unsigned i = f->idx;
	const unsigned old = (i + FILT_MAX - n) % FILT_MAX;
	f->s1 += x - f->x[old];
	f->x[i] = x;
	const double y1 = f->s1 / (double)n;
	f->s2 += y1 - f->y1[old];
	f->y1[i] = y1;
	f->idx = (i + 1) % FILT_MAX;
	return f->s2 / (double)n;
}

/* --- registers */

static void load_from_flash(struct adis_emu *e)
{
	memset(e->reg, 0, sizeof e->reg);
	static const uint8_t nv[] = {ADIS_REG_ENDURANCE, ADIS_REG_XGYRO_OFF, ADIS_REG_YGYRO_OFF,
	                             ADIS_REG_ZGYRO_OFF, ADIS_REG_XACCL_OFF, ADIS_REG_YACCL_OFF,
	                             ADIS_REG_ZACCL_OFF, ADIS_REG_ALM_MAG1,  ADIS_REG_ALM_MAG2,
	                             ADIS_REG_ALM_SMPL1, ADIS_REG_ALM_SMPL2, ADIS_REG_ALM_CTRL,
	                             ADIS_REG_SMPL_PRD,  ADIS_REG_SENS_AVG,  ADIS_REG_MSC_CTRL};
	for (size_t i = 0; i < sizeof nv; i++)
		e->reg[nv[i] / 2] = e->flash[nv[i] / 2];
	e->reg[ADIS_REG_MSC_CTRL / 2] &= 0x00FFu; /* upper byte volatile */
	update_period(e);
	filters_flush(e);
}

static void start_busy(struct adis_emu *e, enum busy b, uint64_t t, uint64_t dur)
{
	e->busy = b;
	e->busy_start = t;
	e->busy_end = t + dur;
	if (b == B_STARTUP || b == B_RESET || b == B_SLEEP || b == B_WAKE)
		e->grid_on = 0;
}

static void do_reset(struct adis_emu *e, uint64_t t)
{
	load_from_flash(e);
	e->nd = 0;
	e->touched = 0;
	e->have_update = 0;
	e->status = 0;
	e->pending = ADIS_EMU_NO_REPLY;
	e->pulsed = 0;
	e->alarm_cond = 0;
	e->alarm_src[0] = e->alarm_src[1] = 0;
	e->have_prev = 0;
	start_busy(e, B_RESET, t, ADIS_RESET_NS);
}

static void flash_update(struct adis_emu *e, uint64_t t)
{
	start_busy(e, B_FLASH, t, ADIS_FLASH_UPDATE_NS);
}

static void finish_flash(struct adis_emu *e)
{
	const uint64_t t0 = e->busy_start, t1 = e->busy_end;
	const double v0 = supply_at(e, t0), v1 = supply_at(e, t1 - 1);
	const int bad_supply = v0 < ADIS_SUPPLY_MIN_V || v0 > ADIS_SUPPLY_MAX_V ||
	                       v1 < ADIS_SUPPLY_MIN_V || v1 > ADIS_SUPPLY_MAX_V;
	if (bad_supply || fault_active(e, ADIS_EMU_FAULT_FLASH_FAIL, t0, NULL)) {
		e->status |= ADIS_STATUS_FLASH_FAIL;
		return;
	}
	for (unsigned w = ADIS_REG_XGYRO_OFF / 2; w <= ADIS_REG_ALM_CTRL / 2; w++)
		e->flash[w] = e->reg[w];
	e->flash[ADIS_REG_SMPL_PRD / 2] = e->reg[ADIS_REG_SMPL_PRD / 2];
	e->flash[ADIS_REG_SENS_AVG / 2] = e->reg[ADIS_REG_SENS_AVG / 2];
	e->flash[ADIS_REG_MSC_CTRL / 2] = (uint16_t)(e->reg[ADIS_REG_MSC_CTRL / 2] & 0x00FFu);
	e->reg[0] = (uint16_t)((e->reg[0] + 1u) % ADIS_FLASH_ENDURANCE_WRAP);
	e->flash[0] = e->reg[0];
	e->st.flash_updates++;
}

static void set_gyro_offsets_from(struct adis_emu *e, const double mean_dps[3])
{
	for (int k = 0; k < 3; k++) {
		/* the current offset is already in the output; the new one replaces it */
		const long c = lrint(-mean_dps[k] / ADIS_GYRO_OFF_DPS_PER_LSB);
		const int v = clampi(c, -(1 << (ADIS_GYRO_OFF_BITS - 1)),
		                     (1 << (ADIS_GYRO_OFF_BITS - 1)) - 1);
		e->reg[ADIS_REG_XGYRO_OFF / 2 + k] =
		    (uint16_t)((unsigned)v & ((1u << ADIS_GYRO_OFF_BITS) - 1u));
	}
}

static void finish_busy(struct adis_emu *e)
{
	const enum busy b = e->busy;
	const uint64_t t = e->busy_end;
	e->busy = B_NONE;
	switch (b) {
	case B_NONE:
		break;
	case B_STARTUP:
	case B_RESET:
	case B_WAKE:
		e->grid_on = 1;
		e->grid_t0 = t;
		e->grid_k = 0;
		break;
	case B_SLEEP:
		e->reg[ADIS_REG_SLP_CNT / 2] = 0;
		start_busy(e, B_WAKE, t, ADIS_SLEEP_RECOVERY_NS);
		break;
	case B_SELFTEST: {
		const struct adis_emu_fault *f = NULL;
		uint16_t fail = 0;
		if (fault_active(e, ADIS_EMU_FAULT_SELFTEST_FAIL, e->busy_start, &f))
			fail = (uint16_t)(f->mask & 0xFC00u);
		if (fail)
			e->status |= (uint16_t)(fail | ADIS_STATUS_SELFTEST_ERR);
		e->reg[ADIS_REG_MSC_CTRL / 2] &= (uint16_t)~ADIS_MSC_INT_SELFTEST;
		break;
	}
	case B_FLASH:
		finish_flash(e);
		break;
	case B_PAN: {
		double m[3] = {0, 0, 0};
		if (e->pan_n)
			for (int k = 0; k < 3; k++)
				m[k] = e->pan_sum[k] / (double)e->pan_n;
		set_gyro_offsets_from(e, m);
		flash_update(e, t);
		break;
	}
	}
}

/* --- physics: one internal sample */

static int to_code14(double v, double lsb)
{
	return clampi(lrint(v / lsb), -8192, 8191);
}

static uint16_t word14(int c)
{
	return (uint16_t)((unsigned)c & ADIS_OUT_MASK14);
}

static uint16_t word12s(int c)
{
	return (uint16_t)((unsigned)clampi(c, -2048, 2047) & ADIS_OUT_MASK12);
}

static int alarm_source_value(const struct adis_emu *e, unsigned src, const int *unf, int filtered,
                              int *val)
{
	if (src == 0 || src > 0xB)
		return 0;
	if (src == 1) {
		*val = e->reg[ADIS_REG_SUPPLY_OUT / 2];
	} else if (src <= 7) {
		const unsigned i = src - 2; /* 0..2 gyro, 3..5 accel */
		*val = filtered ? sext(e->reg[ADIS_REG_XGYRO_OUT / 2 + i], 14) : unf[i];
	} else if (src <= 0xA) {
		*val = sext(e->reg[ADIS_REG_XTEMP_OUT / 2 + (src - 8)], 12);
	} else {
		*val = e->reg[ADIS_REG_AUX_ADC / 2];
	}
	return 1;
}

static int alarm_threshold(unsigned src, uint16_t mag)
{
	if (src >= 2 && src <= 7)
		return sext(mag, 14);
	if (src >= 8 && src <= 0xA)
		return sext(mag, 12);
	return mag & 0x3FFF;
}

static void eval_alarms(struct adis_emu *e, const int *unf, uint64_t t)
{
	const uint16_t ctrl = e->reg[ADIS_REG_ALM_CTRL / 2];
	const int filtered = (ctrl & ADIS_ALM_CTRL_FILTERED) != 0;
	int cond = 0;
	e->alarm_idx = (e->alarm_idx + 1) % ALARM_HIST;
	for (unsigned j = 0; j < 2; j++) {
		const unsigned src =
		    (ctrl >> (j ? ADIS_ALM_CTRL_SRC2_SHIFT : ADIS_ALM_CTRL_SRC1_SHIFT)) & 0xFu;
		int v;
		if (!alarm_source_value(e, src, unf, filtered, &v))
			continue;
		if (src != e->alarm_src[j]) {
			/* a new source starts with a flat history: no false rate of change */
			for (unsigned i = 0; i < ALARM_HIST; i++)
				e->alarm_hist[j][i] = (int16_t)v;
			e->alarm_src[j] = src;
		}
		e->alarm_hist[j][e->alarm_idx] = (int16_t)v;
		const uint16_t mag = e->reg[(j ? ADIS_REG_ALM_MAG2 : ADIS_REG_ALM_MAG1) / 2];
		const int thr = alarm_threshold(src, mag);
		const int roc = (ctrl & (j ? ADIS_ALM_CTRL_ROC2 : ADIS_ALM_CTRL_ROC1)) != 0;
		int x = v;
		if (roc) {
			unsigned n =
			    e->reg[(j ? ADIS_REG_ALM_SMPL2 : ADIS_REG_ALM_SMPL1) / 2] & 0xFFu;
			if (n == 0)
				n = 1;
			x = v - e->alarm_hist[j][(e->alarm_idx + ALARM_HIST - n) % ALARM_HIST];
		}
		const int hit = (mag & ADIS_ALM_MAG_GREATER) ? x > thr : x < thr;
		if (hit) {
			e->status |= j ? ADIS_STATUS_ALARM2 : ADIS_STATUS_ALARM1;
			cond = 1;
		}
	}
	const struct adis_emu_fault *f;
	if (fault_active(e, ADIS_EMU_FAULT_ALARM, t, &f)) {
		e->status |= f->value > 1.5 ? ADIS_STATUS_ALARM2 : ADIS_STATUS_ALARM1;
		cond = 1;
	}
	e->alarm_cond = cond;
}

static void produce_sample(struct adis_emu *e, uint64_t t)
{
	const struct adis_emu_scenario *sc = e->sc;
	struct adis_emu_sample *s = &e->cur;
	const int update = e->busy == B_NONE;
	double r[3][3], w[3], a[3];
	int seg;
	emu_fixture_eval(sc->seg, t, &e->seg_cursor, r, w, a, &seg);

	/* true inputs at the sensor point */
	const double g = sc->gravity_mps2, *l = sc->lever_arm_m;
	double f_g[3], w_dps[3];
	if (w[0] == 0 && w[1] == 0 && w[2] == 0 && a[0] == 0 && a[1] == 0 && a[2] == 0) {
		for (int k = 0; k < 3; k++)
			f_g[k] = r[2][k] * g / MPCAL_STANDARD_GRAVITY_MPS2;
	} else {
		const double wl[3] = {w[1] * l[2] - w[2] * l[1], w[2] * l[0] - w[0] * l[2],
		                      w[0] * l[1] - w[1] * l[0]};
		for (int k = 0; k < 3; k++) {
			const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
			const double cen = w[k1] * wl[k2] - w[k2] * wl[k1];
			const double tg = a[k1] * l[k2] - a[k2] * l[k1];
			f_g[k] = (r[2][k] * g + cen + tg) / MPCAL_STANDARD_GRAVITY_MPS2;
		}
	}
	for (int k = 0; k < 3; k++)
		w_dps[k] =
		    (w[k] + r[0][k] * e->we_n[0] + r[1][k] * e->we_n[1] + r[2][k] * e->we_n[2]) /
		    MPCAL_DEG2RAD;
	const double t_s = (double)t * 1e-9;
	double temp[3];
	emu_temperatures(sc, t_s, &e->amb_cursor, temp);

	/* unit errors */
	double la[3], lw[3];
	emu_triad_model(&sc->accel, f_g, temp, la);
	emu_triad_model(&sc->gyro, w_dps, temp, lw);
	const uint16_t msc = e->reg[ADIS_REG_MSC_CTRL / 2];
	const double gk = (msc & ADIS_MSC_GYRO_ACCEL_COMP) ? sc->gyro_g_comp_residual : 1.0;
	for (int i = 0; i < 3; i++)
		lw[i] += gk * (sc->gyro_g_sens[i][0] * f_g[0] + sc->gyro_g_sens[i][1] * f_g[1] +
		               sc->gyro_g_sens[i][2] * f_g[2]);

	const double vcc = supply_at(e, t);
	for (int i = 0; i < 3; i++)
		lw[i] += ADIS_GYRO_SUPPLY_DPS_PER_V * (vcc - ADIS_SUPPLY_NOMINAL_V);

	/* noise: white at the configured one-sided density over the sample Nyquist band,
	 * Gauss-Markov bias instability, bias random walk */
	const double ts = e->ts_nominal_s, fs = 1.0 / ts;
	const struct adis_emu_noise *nz[2] = {&sc->gyro_noise, &sc->accel_noise};
	double *val[2] = {lw, la};
	for (int c = 0; c < 2; c++) {
		const struct adis_emu_noise *n = nz[c];
		double *v = val[c], *gm = &e->gm[3 * c], *rw = &e->rw[3 * c];
		if (n->density > 0) {
			const double sd = n->density * sqrt(0.5 * fs);
			for (int k = 0; k < 3; k++)
				v[k] += sd * emu_rng_gauss(&e->rng);
		}
		if (n->bias_instability > 0) {
			const double phi = exp(-ts / n->bias_tau_s);
			const double q = n->bias_instability * sqrt(1.0 - phi * phi);
			for (int k = 0; k < 3; k++) {
				v[k] += gm[k];
				gm[k] = phi * gm[k] + q * emu_rng_gauss(&e->rng);
			}
		}
		if (n->random_walk > 0) {
			const double q = n->random_walk * sqrt(ts);
			for (int k = 0; k < 3; k++) {
				v[k] += rw[k];
				rw[k] += q * emu_rng_gauss(&e->rng);
			}
		}
	}

	/* manual self-test stimulus [DS p.19]: gyros both signs, accels positive only */
	const uint16_t sens = e->reg[ADIS_REG_SENS_AVG / 2];
	if (msc & (ADIS_MSC_MAN_SELFTEST_POS | ADIS_MSC_MAN_SELFTEST_NEG)) {
		const int sg = ((msc & ADIS_MSC_MAN_SELFTEST_POS) ? 1 : 0) -
		               ((msc & ADIS_MSC_MAN_SELFTEST_NEG) ? 1 : 0);
		for (int k = 0; k < 3; k++) {
			lw[k] += sg * ADIS_GYRO_SELFTEST_LSB * ADIS_GYRO_DPS_PER_LSB_300;
			if (msc & ADIS_MSC_MAN_SELFTEST_POS)
				la[k] += ADIS_ACCEL_SELFTEST_LSB * ADIS_ACCEL_G_PER_LSB;
		}
	}

	/* analog saturation at the rated range */
	int over = 0;
	const double grange = gyro_rated_dps(sens);
	for (int k = 0; k < 3; k++) {
		if (fabs(lw[k]) > grange) {
			lw[k] = copysign(grange, lw[k]);
			over = 1;
		}
		if (fabs(la[k]) > ADIS_ACCEL_RANGE_G) {
			la[k] = copysign(ADIS_ACCEL_RANGE_G, la[k]);
			over = 1;
		}
	}

	/* digital filter, offsets, quantisation */
	const double glsb = gyro_lsb_dps(sens);
	int unf[6], code[6];
	for (int k = 0; k < 3; k++) {
		const double goff = sext(e->reg[ADIS_REG_XGYRO_OFF / 2 + k], ADIS_GYRO_OFF_BITS) *
		                    ADIS_GYRO_OFF_DPS_PER_LSB;
		const double aoff = sext(e->reg[ADIS_REG_XACCL_OFF / 2 + k], ADIS_ACCEL_OFF_BITS) *
		                    ADIS_ACCEL_OFF_G_PER_LSB;
		const double yg = filt_step(&e->filt[k], e->filt_n, lw[k]);
		const double ya = filt_step(&e->filt[3 + k], e->filt_n, la[k]);
		e->last_filtered[k] = yg;
		e->last_filtered[3 + k] = ya;
		code[k] = to_code14(yg + goff, glsb);
		code[3 + k] = to_code14(ya + aoff, ADIS_ACCEL_G_PER_LSB);
		unf[k] = to_code14(lw[k] + goff, glsb);
		unf[3 + k] = to_code14(la[k] + aoff, ADIS_ACCEL_G_PER_LSB);
	}
	int tcode[3];
	for (int k = 0; k < 3; k++) {
		double tv = temp[k];
		if (sc->temp_noise_c > 0)
			tv += sc->temp_noise_c * emu_rng_gauss(&e->rng);
		tcode[k] = (int)lrint((tv - ADIS_TEMP_C_AT_ZERO) / ADIS_TEMP_C_PER_LSB);
	}
	const double vcc_read =
	    vcc + (sc->supply_noise_v > 0 ? sc->supply_noise_v * emu_rng_gauss(&e->rng) : 0.0);
	e->sample_count++;
	e->st.samples++;

	if (e->busy == B_PAN) {
		for (int k = 0; k < 3; k++)
			e->pan_sum[k] += lw[k];
		e->pan_n++;
	}

	/* self-clearing STATUS conditions [DS p.20] */
	e->status &=
	    (uint16_t) ~(ADIS_STATUS_OVERRANGE | ADIS_STATUS_VCC_HIGH | ADIS_STATUS_VCC_LOW);
	if (over)
		e->status |= ADIS_STATUS_OVERRANGE;
	if (vcc > ADIS_SUPPLY_MAX_V)
		e->status |= ADIS_STATUS_VCC_HIGH;
	if (vcc < ADIS_SUPPLY_MIN_V)
		e->status |= ADIS_STATUS_VCC_LOW;

	if (update) {
		uint16_t *o = &e->reg[ADIS_REG_SUPPLY_OUT / 2];
		o[ADIS_EMU_OUT_SUPPLY] =
		    (uint16_t)clampi(lrint(vcc_read / ADIS_SUPPLY_V_PER_LSB), 0, 4095);
		for (int k = 0; k < 3; k++) {
			o[ADIS_EMU_OUT_XGYRO + k] = word14(code[k]);
			o[ADIS_EMU_OUT_XACCL + k] = word14(code[3 + k]);
			o[ADIS_EMU_OUT_XTEMP + k] = word12s(tcode[k]);
		}
		o[ADIS_EMU_OUT_AUX_ADC] =
		    (uint16_t)clampi(lrint(sc->aux_adc_v / ADIS_AUX_ADC_V_PER_LSB), 0, 4095);
		eval_alarms(e, unf, t);
		if (e->have_update && !e->touched)
			e->st.samples_unread++;
		e->have_update = 1;
		e->touched = 0;
		e->nd = (uint16_t)((1u << NOUT) - 1u);
		const uint16_t ea = e->status ? ADIS_OUT_EA : 0;
		for (int i = 0; i < NOUT; i++)
			s->out[i] = (uint16_t)(o[i] | ADIS_OUT_ND | ea);
		if ((msc & ADIS_MSC_DRDY_ENABLE) && !drdy_blocked(e, t, NULL)) {
			e->last_pulse_ns = t;
			e->pulsed = 1;
			e->st.drdy_pulses++;
		}
	}
	s->t_ns = t;
	s->index = e->sample_count - 1;
	memcpy(s->true_f_g, f_g, sizeof f_g);
	memcpy(s->true_w_dps, w_dps, sizeof w_dps);
	memcpy(s->temp_c, temp, sizeof temp);
	s->segment = seg;
	s->pose = -1;
	s->plate = -1;
	if (seg >= 0 && t < sc->seg->s[seg].t1) {
		const struct emu_seg *sg = &sc->seg->s[seg];
		s->pose = sg->pose;
		if (sg->kind == ADIS_EMU_SEG_PLATE) {
			const double tau = (double)(t - sg->t0) * 1e-9;
			if (tau >= sg->ramp_s &&
			    tau <= (double)(sg->t1 - sg->t0) * 1e-9 - sg->ramp_s)
				s->plate = sg->plate;
		}
	}
}

/* Process every internal event (sample, end of a busy phase) up to and including t. */
static void advance_to(struct adis_emu *e, uint64_t t)
{
	for (;;) {
		const uint64_t ts = e->grid_on ? grid_time(e, e->grid_k + 1) : UINT64_MAX;
		const uint64_t tb = e->busy != B_NONE ? e->busy_end : UINT64_MAX;
		if (tb <= ts) {
			if (tb > t)
				break;
			finish_busy(e);
		} else {
			if (ts > t)
				break;
			e->grid_k++;
			produce_sample(e, ts);
		}
	}
	if (t > e->now)
		e->now = t;
}

/* --- public: lifetime */

struct adis_emu *adis_emu_create(const struct adis_emu_scenario *sc, uint64_t seed)
{
	if (!sc)
		return NULL;
	struct adis_emu *e = calloc(1, sizeof *e);
	if (!e)
		return NULL;
	e->sc = sc;
	e->seed = seed;
	emu_rng_seed(&e->rng, seed);
	memcpy(e->flash, sc->flash, sizeof e->flash);
	e->flash[0] = (uint16_t)(e->flash[0] % ADIS_FLASH_ENDURANCE_WRAP);
	const double phi = sc->latitude_deg * MPCAL_DEG2RAD;
	e->we_n[0] = 0.0;
	e->we_n[1] = MPCAL_EARTH_RATE_RADPS * cos(phi);
	e->we_n[2] = MPCAL_EARTH_RATE_RADPS * sin(phi);
	/* stationary start of the Gauss-Markov biases */
	for (int k = 0; k < 3; k++) {
		if (sc->gyro_noise.bias_instability > 0)
			e->gm[k] = sc->gyro_noise.bias_instability * emu_rng_gauss(&e->rng);
		if (sc->accel_noise.bias_instability > 0)
			e->gm[3 + k] = sc->accel_noise.bias_instability * emu_rng_gauss(&e->rng);
	}
	load_from_flash(e);
	e->pending = ADIS_EMU_NO_REPLY;
	start_busy(e, B_STARTUP, 0, ADIS_POWERUP_NS);
	return e;
}

void adis_emu_destroy(struct adis_emu *e)
{
	free(e);
}

const struct adis_emu_scenario *adis_emu_scenario_of(const struct adis_emu *e)
{
	return e->sc;
}

uint64_t emu_seed(const struct adis_emu *e)
{
	return e->seed;
}

void adis_emu_get_stats(const struct adis_emu *e, struct adis_emu_stats *out)
{
	*out = e->st;
}

uint16_t adis_emu_peek_reg(const struct adis_emu *e, uint8_t addr)
{
	const unsigned w = (addr & ADIS_SPI_ADDR_MASK) >> 1;
	if (w >= 1 && w <= NOUT)
		return (uint16_t)(e->reg[w] | ((e->nd >> (w - 1)) & 1u ? ADIS_OUT_ND : 0) |
		                  (e->status ? ADIS_OUT_EA : 0));
	if (w == ADIS_REG_STATUS / 2)
		return e->status;
	if (w == ADIS_REG_GLOB_CMD / 2 || w == ADIS_REG_RESERVED_18 / 2)
		return 0;
	return e->reg[w];
}

uint64_t adis_emu_busy_until(const struct adis_emu *e)
{
	return e->busy == B_NONE ? 0 : e->busy_end;
}

void adis_emu_hw_reset(struct adis_emu *e, uint64_t t_ns)
{
	advance_to(e, t_ns);
	do_reset(e, t_ns);
}

/* --- SPI */

static uint16_t read_reg(struct adis_emu *e, uint8_t addr)
{
	const unsigned w = (addr & ADIS_SPI_ADDR_MASK) >> 1;
	if (w >= 1 && w <= NOUT) {
		const uint16_t bit = (uint16_t)(1u << (w - 1));
		const uint16_t v = (uint16_t)(e->reg[w] | ((e->nd & bit) ? ADIS_OUT_ND : 0) |
		                              (e->status ? ADIS_OUT_EA : 0));
		e->nd &= (uint16_t)~bit;
		e->touched = 1;
		return v;
	}
	if (w == ADIS_REG_STATUS / 2) {
		const uint16_t v = e->status;
		e->status = 0; /* any STATUS read clears all flags [DS p.20] */
		return v;
	}
	if (w == ADIS_REG_GLOB_CMD / 2 || w == ADIS_REG_RESERVED_18 / 2)
		return 0;
	return e->reg[w];
}

static void glob_cmd(struct adis_emu *e, uint8_t v, uint64_t t)
{
	if (v & ADIS_CMD_SW_RESET) {
		e->st.commands++;
		do_reset(e, t);
		return;
	}
	if (e->busy != B_NONE)
		return; /* only a reset interrupts a running command */
	if (v & ADIS_CMD_DAC_LATCH)
		e->st.commands++; /* the DAC output is not modelled beyond its register */
	if (v & ADIS_CMD_PRECISION_AUTONULL) {
		e->st.commands++;
		e->pan_sum[0] = e->pan_sum[1] = e->pan_sum[2] = 0;
		e->pan_n = 0;
		start_busy(e, B_PAN, t, ADIS_PRECISION_AUTONULL_NS);
	} else if (v & ADIS_CMD_FACTORY_RESTORE) {
		e->st.commands++;
		for (unsigned w = ADIS_REG_XGYRO_OFF / 2; w <= ADIS_REG_ZACCL_OFF / 2; w++)
			e->reg[w] = 0;
		filters_flush(e);
		flash_update(e, t);
	} else if (v & ADIS_CMD_AUTONULL) {
		e->st.commands++;
		set_gyro_offsets_from(e, e->last_filtered);
		flash_update(e, t + ADIS_AUTONULL_NS);
	} else if (v & ADIS_CMD_FLASH_UPDATE) {
		e->st.commands++;
		flash_update(e, t);
	}
}

static void write_byte(struct adis_emu *e, uint8_t baddr, uint8_t v, uint64_t fall, uint64_t rise,
                       uint32_t sclk)
{
	const unsigned w = baddr >> 1;
	const int hi = baddr & 1;
	if (e->busy != B_NONE && !(w == ADIS_REG_GLOB_CMD / 2 && !hi && (v & ADIS_CMD_SW_RESET)))
		return; /* writes are ignored while a command runs, except a reset */
	uint16_t mask;
	switch (w * 2) {
	case ADIS_REG_XGYRO_OFF:
	case ADIS_REG_YGYRO_OFF:
	case ADIS_REG_ZGYRO_OFF:
		mask = (1u << ADIS_GYRO_OFF_BITS) - 1u;
		break;
	case ADIS_REG_XACCL_OFF:
	case ADIS_REG_YACCL_OFF:
	case ADIS_REG_ZACCL_OFF:
		mask = (1u << ADIS_ACCEL_OFF_BITS) - 1u;
		break;
	case ADIS_REG_ALM_MAG1:
	case ADIS_REG_ALM_MAG2:
		mask = 0xBFFFu;
		break;
	case ADIS_REG_ALM_SMPL1:
	case ADIS_REG_ALM_SMPL2:
	case ADIS_REG_SMPL_PRD:
	case ADIS_REG_SLP_CNT:
		mask = 0x00FFu;
		break;
	case ADIS_REG_ALM_CTRL:
		mask = 0xFFD7u;
		break;
	case ADIS_REG_AUX_DAC:
		mask = 0x0FFFu;
		break;
	case ADIS_REG_GPIO_CTRL:
		mask = 0x0303u;
		break;
	case ADIS_REG_MSC_CTRL:
		mask = 0x07C7u;
		break;
	case ADIS_REG_SENS_AVG:
		mask = 0x0707u;
		break;
	case ADIS_REG_GLOB_CMD:
		if (!hi)
			glob_cmd(e, v, rise);
		return;
	default:
		return; /* read-only and reserved addresses ignore writes */
	}
	const uint16_t old = e->reg[w];
	uint16_t nv =
	    hi ? (uint16_t)((old & 0x00FFu) | ((unsigned)v << 8)) : (uint16_t)((old & 0xFF00u) | v);
	nv &= mask;
	e->reg[w] = nv;
	switch (w * 2) {
	case ADIS_REG_SMPL_PRD:
		if (nv != old) {
			/* the new period starts at the last sample */
			if (e->grid_on) {
				e->grid_t0 = grid_time(e, e->grid_k);
				e->grid_k = 0;
			}
			update_period(e);
		}
		break;
	case ADIS_REG_SENS_AVG: {
		const unsigned n = filter_taps(nv);
		if (n != e->filt_n)
			filters_flush(e);
		break;
	}
	case ADIS_REG_MSC_CTRL:
		if ((nv & ADIS_MSC_INT_SELFTEST) && !(old & ADIS_MSC_INT_SELFTEST)) {
			e->st.selftests++;
			start_busy(e, B_SELFTEST, rise, ADIS_SELFTEST_NS);
		}
		break;
	case ADIS_REG_SLP_CNT:
		if (!hi && v) {
			/* CS must rise soon after the 16th clock or the part stays awake [DS p.16]
			 */
			const uint64_t clk_end = fall + (uint64_t)(16.0e9 / (double)sclk);
			const uint64_t lim =
			    fast_mode(e) ? ADIS_SLP_WAKE_CS_FAST_NS : ADIS_SLP_WAKE_CS_NORMAL_NS;
			if (rise <= clk_end + lim)
				start_busy(e, B_SLEEP, rise,
				           (uint64_t)llround(v * ADIS_SLP_CNT_S_PER_LSB * 1e9));
		}
		break;
	default:
		break;
	}
}

uint16_t adis_emu_frame(struct adis_emu *e, uint64_t fall, uint64_t rise, uint32_t sclk_hz,
                        uint16_t mosi)
{
	advance_to(e, fall);
	e->st.frames++;
	const struct adis_emu_fault *f;
	if (fault_active(e, ADIS_EMU_FAULT_DISCONNECT_ONES, fall, &f) ||
	    fault_active(e, ADIS_EMU_FAULT_DISCONNECT_ZEROS, fall, &f)) {
		/* the sensor sees nothing; MISO floats to the stuck level */
		e->st.frames_ignored++;
		e->pending = ADIS_EMU_NO_REPLY;
		advance_to(e, rise);
		return f->kind == ADIS_EMU_FAULT_DISCONNECT_ONES ? 0xFFFFu : 0x0000u;
	}
	if (e->busy == B_STARTUP || e->busy == B_RESET || e->busy == B_WAKE || e->busy == B_SLEEP) {
		if (e->busy == B_SLEEP) {
			/* a CS pulse wakes the part early [DS p.16] */
			e->reg[ADIS_REG_SLP_CNT / 2] = 0;
			start_busy(e, B_WAKE, rise, ADIS_SLEEP_RECOVERY_NS);
		}
		e->st.frames_ignored++;
		e->pending = ADIS_EMU_NO_REPLY;
		e->have_prev = 0;
		advance_to(e, rise);
		return ADIS_EMU_NO_REPLY;
	}
	const int fast = fast_mode(e);
	const uint64_t stall_min = fast ? ADIS_FAST_TDATASTALL_NS : ADIS_NORMAL_TDATASTALL_NS;
	const uint64_t rate_min = fast ? ADIS_FAST_TDATARATE_NS : ADIS_NORMAL_TDATARATE_NS;
	const uint32_t sclk_max = fast ? ADIS_FAST_SCLK_MAX_HZ : ADIS_NORMAL_SCLK_MAX_HZ;
	int bad = 0;
	if (e->have_prev) {
		if (fall < e->prev_rise + stall_min) {
			e->st.stall_violations++;
			bad = 1;
		}
		if (fall < e->prev_fall + rate_min) {
			e->st.period_violations++;
			bad = 1;
		}
	}
	if (sclk_hz < ADIS_SCLK_MIN_HZ || sclk_hz > sclk_max || rise < fall ||
	    (double)(rise - fall) * (double)sclk_hz < 16.0e9 - 0.5) {
		e->st.sclk_violations++;
		bad = 1;
	}
	e->have_prev = 1;
	e->prev_fall = fall;
	e->prev_rise = rise;
	if (bad) {
		e->st.timing_violations++;
		e->status |= ADIS_STATUS_SPI_FAIL;
		const uint16_t miso = ADIS_EMU_CORRUPT(e->pending);
		e->pending = ADIS_EMU_NO_REPLY;
		advance_to(e, rise);
		return miso;
	}
	const uint16_t miso = e->pending;
	e->pending = ADIS_EMU_NO_REPLY;
	advance_to(e, rise);
	const uint8_t addr = (uint8_t)((mosi >> ADIS_SPI_ADDR_SHIFT) & ADIS_SPI_ADDR_MASK);
	if (mosi & ADIS_SPI_WRITE_BIT) {
		e->st.writes++;
		write_byte(e, addr, (uint8_t)(mosi & 0xFFu), fall, rise, sclk_hz);
	} else {
		e->st.reads++;
		e->pending = read_reg(e, addr);
	}
	return miso;
}

/* --- data-ready and DIO */

int adis_emu_drdy_next_edge(struct adis_emu *e, uint64_t after, uint64_t *edge)
{
	if (!(e->reg[ADIS_REG_MSC_CTRL / 2] & ADIS_MSC_DRDY_ENABLE))
		return -1;
	uint64_t g0 = e->grid_t0, k0 = e->grid_k, blocked = 0;
	const double p = e->period_ns;
	switch (e->busy) {
	case B_STARTUP:
	case B_RESET:
	case B_WAKE:
		g0 = e->busy_end;
		k0 = 0;
		break;
	case B_SLEEP:
		g0 = e->busy_end + ADIS_SLEEP_RECOVERY_NS;
		k0 = 0;
		break;
	case B_SELFTEST:
	case B_FLASH:
		blocked = e->busy_end;
		break;
	case B_PAN:
		blocked = e->busy_end + ADIS_FLASH_UPDATE_NS;
		break;
	case B_NONE:
		if (!e->grid_on)
			return -1;
		break;
	}
	const uint64_t end = adis_emu_scenario_duration_ns(e->sc);
	uint64_t x = after;
	for (int iter = 0; iter < 1000; iter++) {
		uint64_t k = k0 + 1;
		if (x > g0) {
			const double kk = floor((double)(x - g0) / p);
			if (kk + 1.0 > (double)k)
				k = (uint64_t)kk + 1u;
		}
		while (g0 + (uint64_t)llround((double)k * p) <= x)
			k++;
		while (k > k0 + 1 && g0 + (uint64_t)llround((double)(k - 1) * p) > x)
			k--;
		const uint64_t t = g0 + (uint64_t)llround((double)k * p);
		uint64_t until;
		if (t > end)
			return -1;
		if (t < blocked) {
			x = blocked - 1;
			continue;
		}
		if (drdy_blocked(e, t, &until)) {
			x = until - 1;
			continue;
		}
		*edge = t;
		return 0;
	}
	return -1;
}

int adis_emu_dio_level(struct adis_emu *e, int dio, uint64_t t)
{
	if (dio != 1 && dio != 2)
		return -1;
	advance_to(e, t);
	const uint16_t msc = e->reg[ADIS_REG_MSC_CTRL / 2];
	const int is2 = dio == 2;
	/* priority: data-ready, then the alarm output, then GPIO_CTRL [DS p.18] */
	if ((msc & ADIS_MSC_DRDY_ENABLE) && ((msc & ADIS_MSC_DRDY_DIO2) != 0) == is2) {
		/* pulse width is not in the data sheet: active for half a sample period */
		const int active = e->pulsed && t >= e->last_pulse_ns &&
		                   (double)(t - e->last_pulse_ns) < 0.5 * e->period_ns;
		return (msc & ADIS_MSC_DRDY_ACTIVE_HIGH) ? active : !active;
	}
	const uint16_t alm = e->reg[ADIS_REG_ALM_CTRL / 2];
	if ((alm & ADIS_ALM_CTRL_OUT_ENABLE) && ((alm & ADIS_ALM_CTRL_OUT_DIO2) != 0) == is2) {
		const int active = e->alarm_cond;
		return (alm & ADIS_ALM_CTRL_OUT_ACTIVE_HIGH) ? active : !active;
	}
	const uint16_t gp = e->reg[ADIS_REG_GPIO_CTRL / 2];
	if (gp & (is2 ? ADIS_GPIO_DIO2_OUTPUT : ADIS_GPIO_DIO1_OUTPUT))
		return (gp & (is2 ? ADIS_GPIO_DIO2_LEVEL : ADIS_GPIO_DIO1_LEVEL)) != 0;
	return 0;
}

/* --- fast path */

int adis_emu_next_sample(struct adis_emu *e, struct adis_emu_sample *out)
{
	const uint64_t end = adis_emu_scenario_duration_ns(e->sc);
	for (;;) {
		const uint64_t ts = e->grid_on ? grid_time(e, e->grid_k + 1) : UINT64_MAX;
		const uint64_t tb = e->busy != B_NONE ? e->busy_end : UINT64_MAX;
		if (tb <= ts) {
			if (tb == UINT64_MAX)
				return 0;
			finish_busy(e);
			continue;
		}
		if (ts > end)
			return 0;
		e->grid_k++;
		produce_sample(e, ts);
		if (ts > e->now)
			e->now = ts;
		*out = e->cur;
		return 1;
	}
}
