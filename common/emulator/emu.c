/* The ADIS16350 device model around its samples: the internal sample clock,
 * the register file with flash, GLOB_CMD and the busy states, the SPI frame
 * protocol with the timing rules, data-ready and the DIO lines. One sample is
 * produced in sampling.c. Assumptions where the data sheet is silent are listed
 * in README.md. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "emu_device.h"
#include "mpcal/physics.h"

/* --- small helpers */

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
	emu_filters_flush(e);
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
			emu_produce_sample(e, ts);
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
		emu_filters_flush(e);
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
		const unsigned n = emu_filter_taps(nv);
		if (n != e->filt_n)
			emu_filters_flush(e);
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
		emu_produce_sample(e, ts);
		if (ts > e->now)
			e->now = ts;
		*out = e->cur;
		return 1;
	}
}
