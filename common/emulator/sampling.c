/* One internal sample of the emulated ADIS16350, as its named stages: the
 * fixture's true inputs, the unit's errors, noise, the manual self-test
 * stimulus, analog saturation, the Bartlett filter, offsets and quantisation,
 * STATUS, and the output update with alarms and data-ready. */
#include <math.h>
#include <string.h>

#include "emu_device.h"
#include "mpcal/physics.h"
#include "mpcal/sample.h"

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

unsigned emu_filter_taps(uint16_t sens)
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

void emu_filters_flush(struct adis_emu *e)
{
	for (int c = 0; c < 6; c++)
		e->filt[c].primed = 0;
	e->filt_n = emu_filter_taps(e->reg[ADIS_REG_SENS_AVG / 2]);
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
		*val = filtered ? mpcal_raw14(e->reg[ADIS_REG_XGYRO_OUT / 2 + i]) : unf[i];
	} else if (src <= 0xA) {
		*val = mpcal_raw12s(e->reg[ADIS_REG_XTEMP_OUT / 2 + (src - 8)]);
	} else {
		*val = e->reg[ADIS_REG_AUX_ADC / 2];
	}
	return 1;
}

static int alarm_threshold(unsigned src, uint16_t mag)
{
	if (src >= 2 && src <= 7)
		return mpcal_raw14(mag);
	if (src >= 8 && src <= 0xA)
		return mpcal_raw12s(mag);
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

/* --- the stages of one sample */

/* What the fixture imposes on the sensor at t: the kinematics through the
 * lever arm and the Earth rate, and the axis temperatures. */
struct true_inputs {
	double f_g[3];    /* specific force, g */
	double w_dps[3];  /* total rate, deg/s */
	double temp_c[3]; /* per-axis temperature, C */
	int segment;
};

static void fixture_inputs(struct adis_emu *e, uint64_t t, struct true_inputs *in)
{
	const struct adis_emu_scenario *sc = e->sc;
	double r[3][3], w[3], a[3];
	emu_fixture_eval(sc->seg, t, &e->seg_cursor, r, w, a, &in->segment);
	const double g = sc->gravity_mps2, *l = sc->lever_arm_m;
	if (w[0] == 0 && w[1] == 0 && w[2] == 0 && a[0] == 0 && a[1] == 0 && a[2] == 0) {
		for (int k = 0; k < 3; k++)
			in->f_g[k] = r[2][k] * g / MPCAL_STANDARD_GRAVITY_MPS2;
	} else {
		const double wl[3] = {w[1] * l[2] - w[2] * l[1], w[2] * l[0] - w[0] * l[2],
		                      w[0] * l[1] - w[1] * l[0]};
		for (int k = 0; k < 3; k++) {
			const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
			const double cen = w[k1] * wl[k2] - w[k2] * wl[k1];
			const double tg = a[k1] * l[k2] - a[k2] * l[k1];
			in->f_g[k] = (r[2][k] * g + cen + tg) / MPCAL_STANDARD_GRAVITY_MPS2;
		}
	}
	for (int k = 0; k < 3; k++)
		in->w_dps[k] =
		    (w[k] + r[0][k] * e->we_n[0] + r[1][k] * e->we_n[1] + r[2][k] * e->we_n[2]) /
		    MPCAL_DEG2RAD;
	emu_temperatures(sc, (double)t * 1e-9, &e->amb_cursor, in->temp_c);
}

/* The unit's analog reading of the true inputs, noise-free: eq. 10 with the
 * temperature terms, the gyro's g-sensitivity (reduced when MSC_CTRL turns the
 * compensation on) and its supply sensitivity. */
static void unit_errors(const struct adis_emu_scenario *sc, uint16_t msc, double vcc,
                        const struct true_inputs *in, double lw[3], double la[3])
{
	emu_triad_model(&sc->accel, in->f_g, in->temp_c, la);
	emu_triad_model(&sc->gyro, in->w_dps, in->temp_c, lw);
	const double gk = (msc & ADIS_MSC_GYRO_ACCEL_COMP) ? sc->gyro_g_comp_residual : 1.0;
	const double *f_g = in->f_g;
	for (int i = 0; i < 3; i++)
		lw[i] += gk * (sc->gyro_g_sens[i][0] * f_g[0] + sc->gyro_g_sens[i][1] * f_g[1] +
		               sc->gyro_g_sens[i][2] * f_g[2]);
	for (int i = 0; i < 3; i++)
		lw[i] += ADIS_GYRO_SUPPLY_DPS_PER_V * (vcc - ADIS_SUPPLY_NOMINAL_V);
}

/* White noise at the configured one-sided density over the sample Nyquist band,
 * the Gauss-Markov bias instability and the bias random walk, gyro first. The
 * order of the random draws is part of the emulator's determinism. */
static void add_noise(struct adis_emu *e, double lw[3], double la[3])
{
	const struct adis_emu_scenario *sc = e->sc;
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
}

/* Manual self-test stimulus [DS p.19]: gyros both signs, accels positive only. */
static void add_selftest_stimulus(uint16_t msc, double lw[3], double la[3])
{
	if (!(msc & (ADIS_MSC_MAN_SELFTEST_POS | ADIS_MSC_MAN_SELFTEST_NEG)))
		return;
	const int sg = ((msc & ADIS_MSC_MAN_SELFTEST_POS) ? 1 : 0) -
	               ((msc & ADIS_MSC_MAN_SELFTEST_NEG) ? 1 : 0);
	for (int k = 0; k < 3; k++) {
		lw[k] += sg * ADIS_GYRO_SELFTEST_LSB * ADIS_GYRO_DPS_PER_LSB_300;
		if (msc & ADIS_MSC_MAN_SELFTEST_POS)
			la[k] += ADIS_ACCEL_SELFTEST_LSB * ADIS_ACCEL_G_PER_LSB;
	}
}

/* Analog clipping at the rated range; returns whether any sensor was beyond it. */
static int saturate(uint16_t sens, double lw[3], double la[3])
{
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
	return over;
}

/* The Bartlett filter of each channel: filtered[0..2] gyro, [3..5] accel. */
static void filter(struct adis_emu *e, const double lw[3], const double la[3], double filtered[6])
{
	for (int k = 0; k < 3; k++) {
		filtered[k] = filt_step(&e->filt[k], e->filt_n, lw[k]);
		filtered[3 + k] = filt_step(&e->filt[3 + k], e->filt_n, la[k]);
	}
	memcpy(e->last_filtered, filtered, sizeof e->last_filtered);
}

/* Offset registers and rounding to the output LSB: code[] from the filtered
 * values (the output registers), unf[] from the unfiltered ones (the alarms'
 * unfiltered source). */
static void quantise(const struct adis_emu *e, uint16_t sens, const double filtered[6],
                     const double lw[3], const double la[3], int code[6], int unf[6])
{
	const double glsb = gyro_lsb_dps(sens);
	for (int k = 0; k < 3; k++) {
		const double goff =
		    mpcal_sign_extend(e->reg[ADIS_REG_XGYRO_OFF / 2 + k], ADIS_GYRO_OFF_BITS) *
		    ADIS_GYRO_OFF_DPS_PER_LSB;
		const double aoff =
		    mpcal_sign_extend(e->reg[ADIS_REG_XACCL_OFF / 2 + k], ADIS_ACCEL_OFF_BITS) *
		    ADIS_ACCEL_OFF_G_PER_LSB;
		code[k] = to_code14(filtered[k] + goff, glsb);
		code[3 + k] = to_code14(filtered[3 + k] + aoff, ADIS_ACCEL_G_PER_LSB);
		unf[k] = to_code14(lw[k] + goff, glsb);
		unf[3 + k] = to_code14(la[k] + aoff, ADIS_ACCEL_G_PER_LSB);
	}
}

/* Temperature sensor codes, with the read-out noise (draws after the sensor noise). */
static void read_temperatures(struct adis_emu *e, const double temp_c[3], int tcode[3])
{
	for (int k = 0; k < 3; k++) {
		double tv = temp_c[k];
		if (e->sc->temp_noise_c > 0)
			tv += e->sc->temp_noise_c * emu_rng_gauss(&e->rng);
		tcode[k] = (int)lrint((tv - ADIS_TEMP_C_AT_ZERO) / ADIS_TEMP_C_PER_LSB);
	}
}

/* The supply as SUPPLY_OUT measures it (the last draw of a sample). */
static double read_supply(struct adis_emu *e, double vcc)
{
	const double nv = e->sc->supply_noise_v;
	return vcc + (nv > 0 ? nv * emu_rng_gauss(&e->rng) : 0.0);
}

/* The self-clearing STATUS conditions [DS p.20]. */
static void update_status(struct adis_emu *e, int over, double vcc)
{
	e->status &=
	    (uint16_t) ~(ADIS_STATUS_OVERRANGE | ADIS_STATUS_VCC_HIGH | ADIS_STATUS_VCC_LOW);
	if (over)
		e->status |= ADIS_STATUS_OVERRANGE;
	if (vcc > ADIS_SUPPLY_MAX_V)
		e->status |= ADIS_STATUS_VCC_HIGH;
	if (vcc < ADIS_SUPPLY_MIN_V)
		e->status |= ADIS_STATUS_VCC_LOW;
}

/* The output update: registers, alarms, ND, and the data-ready pulse. */
static void publish_outputs(struct adis_emu *e, uint64_t t, uint16_t msc, const int code[6],
                            const int tcode[3], double vcc_read, const int unf[6])
{
	uint16_t *o = &e->reg[ADIS_REG_SUPPLY_OUT / 2];
	o[ADIS_EMU_OUT_SUPPLY] = (uint16_t)clampi(lrint(vcc_read / ADIS_SUPPLY_V_PER_LSB), 0, 4095);
	for (int k = 0; k < 3; k++) {
		o[ADIS_EMU_OUT_XGYRO + k] = word14(code[k]);
		o[ADIS_EMU_OUT_XACCL + k] = word14(code[3 + k]);
		o[ADIS_EMU_OUT_XTEMP + k] = word12s(tcode[k]);
	}
	o[ADIS_EMU_OUT_AUX_ADC] =
	    (uint16_t)clampi(lrint(e->sc->aux_adc_v / ADIS_AUX_ADC_V_PER_LSB), 0, 4095);
	eval_alarms(e, unf, t);
	if (e->have_update && !e->touched)
		e->st.samples_unread++;
	e->have_update = 1;
	e->touched = 0;
	e->nd = (uint16_t)((1u << NOUT) - 1u);
	const uint16_t ea = e->status ? ADIS_OUT_EA : 0;
	for (int i = 0; i < NOUT; i++)
		e->cur.out[i] = (uint16_t)(o[i] | ADIS_OUT_ND | ea);
	if ((msc & ADIS_MSC_DRDY_ENABLE) && !drdy_blocked(e, t, NULL)) {
		e->last_pulse_ns = t;
		e->pulsed = 1;
		e->st.drdy_pulses++;
	}
}

/* The sample's time, truth and place in the script (pose, plate part). */
static void describe_sample(struct adis_emu *e, uint64_t t, const struct true_inputs *in)
{
	struct adis_emu_sample *s = &e->cur;
	s->t_ns = t;
	s->index = e->sample_count - 1;
	memcpy(s->true_f_g, in->f_g, sizeof in->f_g);
	memcpy(s->true_w_dps, in->w_dps, sizeof in->w_dps);
	memcpy(s->temp_c, in->temp_c, sizeof in->temp_c);
	s->segment = in->segment;
	emu_segment_place(e->sc->seg, in->segment, t, &s->pose, &s->plate);
}

void emu_produce_sample(struct adis_emu *e, uint64_t t)
{
	const uint16_t msc = e->reg[ADIS_REG_MSC_CTRL / 2];
	const uint16_t sens = e->reg[ADIS_REG_SENS_AVG / 2];
	struct true_inputs in;
	fixture_inputs(e, t, &in);
	const double vcc = supply_at(e, t);
	double lw[3], la[3]; /* gyro deg/s, accel g, at the analog stages */
	unit_errors(e->sc, msc, vcc, &in, lw, la);
	add_noise(e, lw, la);
	add_selftest_stimulus(msc, lw, la);
	const int over = saturate(sens, lw, la);
	double filtered[6];
	filter(e, lw, la, filtered);
	int code[6], unf[6], tcode[3];
	quantise(e, sens, filtered, lw, la, code, unf);
	read_temperatures(e, in.temp_c, tcode);
	const double vcc_read = read_supply(e, vcc);
	e->sample_count++;
	e->st.samples++;
	if (e->busy == B_PAN) {
		for (int k = 0; k < 3; k++)
			e->pan_sum[k] += lw[k];
		e->pan_n++;
	}
	update_status(e, over, vcc);
	/* while a command runs, samples go on internally but the outputs stay */
	if (e->busy == B_NONE)
		publish_outputs(e, t, msc, code, tcode, vcc_read, unf);
	describe_sample(e, t, &in);
}
