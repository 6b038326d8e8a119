/* ADIS16350 driver (see adisd/adis.h). Datasheet numbers come from
 * mpcal/adis16350_regs.h only. */
#include "adisd/adis.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "mpcal/adis16350_regs.h"

static const uint8_t sample_regs[ADIS_NCH] = {
    ADIS_REG_SUPPLY_OUT, ADIS_REG_XGYRO_OUT, ADIS_REG_YGYRO_OUT, ADIS_REG_ZGYRO_OUT,
    ADIS_REG_XACCL_OUT,  ADIS_REG_YACCL_OUT, ADIS_REG_ZACCL_OUT, ADIS_REG_XTEMP_OUT,
    ADIS_REG_YTEMP_OUT,  ADIS_REG_ZTEMP_OUT,
};

/* Presence check patterns written to AUX_DAC (volatile, 12 bits, no effect on
 * the analog output until a DAC-latch command, [DS Table 23]). Two
 * complementary patterns so neither a stuck-high nor a stuck-low MISO, nor a
 * bus that echoes MOSI, can pass. */
static const uint16_t presence_patterns[2] = {0x0A5Cu, 0x05A3u};
#define AUX_DAC_MASK 0x0FFFu

void adis_config_defaults(struct adis_config *c)
{
	memset(c, 0, sizeof(*c));
	c->smpl_prd = ADIS_SMPL_PRD_200HZ;
	c->range = ADIS_SENS_RANGE_300;
	c->filter_m = (uint8_t)(ADIS_SENS_AVG_DEFAULT & ADIS_SENS_FILTER_MASK);
	c->drdy_dio2 = false;
	c->selftest = true;
	c->sclk_fast_hz = ADIS_FAST_SCLK_MAX_HZ;
	c->sclk_slow_hz = ADIS_NORMAL_SCLK_MAX_HZ;
	c->cs_high_fast_us = 10;
	c->powerup_wait_ns = (int64_t)ADIS_POWERUP_NS;
	c->reset_wait_ns = (int64_t)ADIS_RESET_NS;
}

int adis_config_validate(const struct adis_config *c, char *err, size_t errlen)
{
	if ((c->smpl_prd & ADIS_SMPL_PRD_NS_MASK) == 0 && !(c->smpl_prd & ADIS_SMPL_PRD_SLOW_TB)) {
		snprintf(err, errlen, "SMPL_PRD 0x%02x: NS = 0 is below the datasheet minimum 0x01",
		         c->smpl_prd);
		return -EINVAL;
	}
	if (c->filter_m > ADIS_SENS_FILTER_M_MAX) {
		snprintf(err, errlen, "filter M = %u: the sensor allows 0..%u", c->filter_m,
		         ADIS_SENS_FILTER_M_MAX);
		return -EINVAL;
	}
	if (c->range == ADIS_SENS_RANGE_150 && c->filter_m < 2) {
		snprintf(err, errlen, "range 150 deg/s needs filter M >= 2 (got %u)", c->filter_m);
		return -EINVAL;
	}
	if (c->range == ADIS_SENS_RANGE_75 && c->filter_m < 4) {
		snprintf(err, errlen, "range 75 deg/s needs filter M >= 4 (got %u)", c->filter_m);
		return -EINVAL;
	}
	if (c->range != ADIS_SENS_RANGE_300 && c->range != ADIS_SENS_RANGE_150 &&
	    c->range != ADIS_SENS_RANGE_75) {
		snprintf(err, errlen, "unknown gyro range code %u", c->range);
		return -EINVAL;
	}
	uint32_t fmax =
	    adis_smpl_prd_is_fast(c->smpl_prd) ? ADIS_FAST_SCLK_MAX_HZ : ADIS_NORMAL_SCLK_MAX_HZ;
	if (c->sclk_fast_hz < ADIS_SCLK_MIN_HZ || c->sclk_fast_hz > fmax) {
		snprintf(err, errlen, "SPI clock %u Hz outside %u..%u Hz for this sample rate",
		         (unsigned)c->sclk_fast_hz, ADIS_SCLK_MIN_HZ, (unsigned)fmax);
		return -EINVAL;
	}
	return 0;
}

bool adis_smpl_prd_is_fast(uint8_t smpl_prd)
{
	return !(smpl_prd & ADIS_SMPL_PRD_SLOW_TB) &&
	       (smpl_prd & ADIS_SMPL_PRD_NS_MASK) <= ADIS_FAST_MODE_MAX_SMPL_PRD;
}

int64_t adis_sample_period_ns(uint8_t smpl_prd)
{
	double tb = (smpl_prd & ADIS_SMPL_PRD_SLOW_TB) ? ADIS_TB_SLOW_S : ADIS_TB_FAST_S;
	double ts = tb * (double)((smpl_prd & ADIS_SMPL_PRD_NS_MASK) + 1u);
	return (int64_t)(ts * 1e9 + 0.5);
}

void adis_timing_for(uint32_t sclk_hz, uint32_t period_ns, uint32_t cs_high_us,
                     struct mpcal_spi_timing *t)
{
	/* 16 clocks, rounded up to whole microseconds. */
	uint32_t frame_us = (uint32_t)((16000000ull + sclk_hz - 1u) / sclk_hz);
	uint32_t period_us = (period_ns + 999u) / 1000u;
	t->sclk_hz = sclk_hz;
	t->cs_high_us = cs_high_us;
	t->delay_after_us =
	    period_us > frame_us + cs_high_us ? period_us - frame_us - cs_high_us : 0u;
}

void adis_init(struct adis_dev *d, struct mpcal_spi_bus bus, const struct adisd_clock *clk,
               const struct adis_config *cfg)
{
	memset(d, 0, sizeof(*d));
	d->bus = bus;
	d->clk = clk;
	d->cfg = *cfg;
	/* Start-up traffic must work whatever SMPL_PRD the flash holds, so it
	 * uses the normal-mode limits; the CS-high time carries the stall. */
	uint32_t stall_us = (ADIS_NORMAL_TDATASTALL_NS + 999u) / 1000u;
	adis_timing_for(cfg->sclk_slow_hz, ADIS_NORMAL_TDATARATE_NS, stall_us, &d->t_slow);
	uint32_t cs_fast = cfg->cs_high_fast_us;
	uint32_t fstall_us = (ADIS_FAST_TDATASTALL_NS + 999u) / 1000u;
	if (cs_fast < fstall_us)
		cs_fast = fstall_us;
	adis_timing_for(cfg->sclk_fast_hz, ADIS_FAST_TDATARATE_NS, cs_fast, &d->t_fast);
	d->t_sample = adis_smpl_prd_is_fast(cfg->smpl_prd) ? d->t_fast : d->t_slow;
	d->supply_min_lsb = (uint16_t)(ADIS_SUPPLY_MIN_V / ADIS_SUPPLY_V_PER_LSB + 0.5);
	d->supply_max_lsb = (uint16_t)(ADIS_SUPPLY_MAX_V / ADIS_SUPPLY_V_PER_LSB + 0.5);
	for (size_t i = 0; i < ADIS_NCH; i++)
		d->tx[i] = adis_read_cmd(sample_regs[i]);
	/* The last frame only clocks out the reply; its command reads the flash
	 * counter, which has no side effect. */
	d->tx[ADIS_NCH] = adis_read_cmd(ADIS_REG_ENDURANCE);
}

int adis_write_reg(struct adis_dev *d, uint8_t addr, uint16_t value, bool upper_first)
{
	uint16_t tx[2], rx[2];
	uint16_t lo = adis_write_cmd(addr, (uint8_t)(value & 0xFFu));
	uint16_t hi = adis_write_cmd((uint8_t)(addr + 1u), (uint8_t)(value >> 8));
	tx[0] = upper_first ? hi : lo;
	tx[1] = upper_first ? lo : hi;
	return mpcal_spi_transfer(&d->bus, tx, rx, 2, &d->t_slow);
}

static int write_byte(struct adis_dev *d, uint8_t byte_addr, uint8_t value)
{
	uint16_t tx = adis_write_cmd(byte_addr, value), rx;
	return mpcal_spi_transfer(&d->bus, &tx, &rx, 1, &d->t_slow);
}

int adis_read_regs(struct adis_dev *d, const uint8_t *addrs, size_t n, uint16_t *out)
{
	uint16_t tx[MPCAL_SPI_MAX_FRAMES], rx[MPCAL_SPI_MAX_FRAMES];
	if (n + 1 > MPCAL_SPI_MAX_FRAMES)
		return -EINVAL;
	for (size_t i = 0; i < n; i++)
		tx[i] = adis_read_cmd(addrs[i]);
	tx[n] = adis_read_cmd(ADIS_REG_ENDURANCE);
	int rc = mpcal_spi_transfer(&d->bus, tx, rx, n + 1, &d->t_slow);
	if (rc < 0)
		return rc;
	for (size_t i = 0; i < n; i++)
		out[i] = rx[i + 1];
	return 0;
}

int adis_read_status(struct adis_dev *d, uint16_t *status)
{
	uint16_t tx[2] = {adis_read_cmd(ADIS_REG_STATUS), adis_read_cmd(ADIS_REG_ENDURANCE)};
	uint16_t rx[2];
	int rc = mpcal_spi_transfer(&d->bus, tx, rx, 2, &d->t_sample);
	if (rc < 0)
		return rc;
	*status = rx[1];
	return 0;
}

const char *adis_start_result_str(enum adis_start_result r)
{
	switch (r) {
	case ADIS_START_OK:
		return "ok";
	case ADIS_START_SPI_ERROR:
		return "SPI transfer failed";
	case ADIS_START_ABSENT:
		return "no sensor answers (AUX_DAC write/read-back failed)";
	case ADIS_START_SUPPLY:
		return "supply reading implausible";
	case ADIS_START_READBACK:
		return "configured register reads back different";
	case ADIS_START_SELFTEST_FAIL:
		return "self-test failed";
	case ADIS_START_SELFTEST_HANG:
		return "self-test did not complete";
	}
	return "?";
}

const char *adis_read_result_str(enum adis_read_result r)
{
	switch (r) {
	case ADIS_READ_OK:
		return "ok";
	case ADIS_READ_STALE:
		return "no new data (ND clear)";
	case ADIS_READ_ALL_ONES:
		return "sensor reads all ones";
	case ADIS_READ_ALL_ZEROS:
		return "sensor reads all zeros";
	case ADIS_READ_SPI_ERROR:
		return "SPI error";
	case ADIS_READ_TORN:
		return "sample updated during the read";
	}
	return "?";
}

#define TRY(expr)                                                                                  \
	do {                                                                                       \
		int rc_ = (expr);                                                                  \
		if (rc_ < 0) {                                                                     \
			info->err = rc_;                                                           \
			return ADIS_START_SPI_ERROR;                                               \
		}                                                                                  \
	} while (0)

enum adis_start_result adis_start(struct adis_dev *d, struct adis_startup_info *info)
{
	memset(info, 0, sizeof(*info));
	if (!d->powered_on_wait_done) {
		/* The sensor may have been powered together with the board. */
		adisd_sleep_for(d->clk, d->cfg.powerup_wait_ns);
		d->powered_on_wait_done = true;
	}
	TRY(write_byte(d, ADIS_REG_GLOB_CMD, ADIS_CMD_SW_RESET));
	adisd_sleep_for(d->clk, d->cfg.reset_wait_ns);

	/* Presence: the part has no product ID, so prove a register holds what
	 * was written, with two complementary patterns, then restore it. */
	const uint8_t dac = ADIS_REG_AUX_DAC;
	for (size_t i = 0; i < 2; i++) {
		uint16_t v;
		TRY(adis_write_reg(d, dac, presence_patterns[i], false));
		TRY(adis_read_regs(d, &dac, 1, &v));
		if ((v & AUX_DAC_MASK) != presence_patterns[i])
			return ADIS_START_ABSENT;
	}
	TRY(adis_write_reg(d, dac, 0, false));

	/* Configuration. SMPL_PRD first, so the rest of start-up could run at the
	 * fast clock; it does not, to keep start-up timing independent of it. */
	uint16_t msc = ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH |
	               (d->cfg.drdy_dio2 ? ADIS_MSC_DRDY_DIO2 : 0u);
	uint16_t sens = (uint16_t)(((unsigned)d->cfg.range << ADIS_SENS_RANGE_SHIFT) |
	                           ((unsigned)d->cfg.filter_m & ADIS_SENS_FILTER_MASK));
	TRY(adis_write_reg(d, ADIS_REG_SMPL_PRD, d->cfg.smpl_prd, false));
	TRY(adis_write_reg(d, ADIS_REG_SENS_AVG, sens, true)); /* upper byte first [DS Table 21] */
	TRY(adis_write_reg(d, ADIS_REG_MSC_CTRL, msc, false));

	/* Supply: the outputs are valid once the first sample after the reset
	 * completes (ND set); wait up to 20 sample periods for it. */
	uint8_t idregs[2] = {ADIS_REG_SUPPLY_OUT, ADIS_REG_ENDURANCE};
	uint16_t idv[2] = {0, 0};
	int64_t per = adis_sample_period_ns(d->cfg.smpl_prd);
	for (int tries = 0; tries < 20; tries++) {
		adisd_sleep_for(d->clk, per);
		TRY(adis_read_regs(d, idregs, 2, idv));
		if (idv[0] & ADIS_OUT_ND)
			break;
	}
	info->supply_raw = (uint16_t)(idv[0] & ADIS_OUT_MASK12);
	info->flash_count = idv[1];
	/* A plausible reading is within the datasheet supply range with a
	 * generous margin; outside the strict range only the STATUS flags count. */
	if (info->supply_raw < d->supply_min_lsb / 2u ||
	    info->supply_raw > d->supply_max_lsb + d->supply_max_lsb / 4u)
		return ADIS_START_SUPPLY;

	if (d->cfg.selftest) {
		/* Internal self-test: MSC_CTRL bit 10 (upper byte bit 2). */
		TRY(write_byte(d, (uint8_t)(ADIS_REG_MSC_CTRL + 1u),
		               (uint8_t)((msc | ADIS_MSC_INT_SELFTEST) >> 8)));
		adisd_sleep_for(d->clk, (int64_t)ADIS_SELFTEST_NS);
		const uint8_t mreg = ADIS_REG_MSC_CTRL;
		uint16_t m = ADIS_MSC_INT_SELFTEST;
		for (int tries = 0; tries < 10; tries++) {
			TRY(adis_read_regs(d, &mreg, 1, &m));
			if (!(m & ADIS_MSC_INT_SELFTEST))
				break;
			adisd_sleep_for(d->clk, (int64_t)ADIS_SELFTEST_NS / 4);
		}
		if (m & ADIS_MSC_INT_SELFTEST)
			return ADIS_START_SELFTEST_HANG;
		const uint8_t sreg = ADIS_REG_STATUS;
		TRY(adis_read_regs(d, &sreg, 1, &info->selftest_status));
		if (info->selftest_status & (ADIS_STATUS_SELFTEST_ERR | ADIS_STATUS_XGYRO_ST_FAIL |
		                             ADIS_STATUS_YGYRO_ST_FAIL | ADIS_STATUS_ZGYRO_ST_FAIL |
		                             ADIS_STATUS_XACCL_ST_FAIL | ADIS_STATUS_YACCL_ST_FAIL |
		                             ADIS_STATUS_ZACCL_ST_FAIL))
			return ADIS_START_SELFTEST_FAIL;
	}

	const uint8_t rb[3] = {ADIS_REG_SMPL_PRD, ADIS_REG_SENS_AVG, ADIS_REG_MSC_CTRL};
	TRY(adis_read_regs(d, rb, 3, info->readback));
	info->expected[0] = d->cfg.smpl_prd;
	info->expected[1] = sens;
	info->expected[2] = msc;
	/* Compare only the documented bits: the rest are unused [DS Tables 21, 28]. */
	const uint16_t masks[3] = {0x00FFu, ADIS_SENS_RANGE_MASK | ADIS_SENS_FILTER_MASK, 0x07C7u};
	for (size_t i = 0; i < 3; i++)
		if ((info->readback[i] & masks[i]) != (info->expected[i] & masks[i]))
			return ADIS_START_READBACK;
	/* Clear whatever start-up left in STATUS so the first EA is real. */
	const uint8_t sreg = ADIS_REG_STATUS;
	TRY(adis_read_regs(d, &sreg, 1, &info->status));
	return ADIS_START_OK;
}

enum adis_read_result adis_read_sample(struct adis_dev *d, struct adis_raw *out, int *err)
{
	int rc = mpcal_spi_transfer(&d->bus, d->tx, d->rx, ADIS_SAMPLE_FRAMES, &d->t_sample);
	if (rc < 0) {
		*err = rc;
		return ADIS_READ_SPI_ERROR;
	}
	uint16_t all_and = 0xFFFFu, all_or = 0;
	for (size_t i = 1; i < ADIS_SAMPLE_FRAMES; i++) {
		all_and &= d->rx[i];
		all_or |= d->rx[i];
	}
	if (all_and == 0xFFFFu)
		return ADIS_READ_ALL_ONES;
	if (all_or == 0)
		return ADIS_READ_ALL_ZEROS;
	bool ea = false;
	for (size_t i = 0; i < ADIS_NCH; i++) {
		out->word[i] = d->rx[i + 1];
		ea = ea || (out->word[i] & ADIS_OUT_EA);
	}
	/* ND: the sensor sets it in every output register when a sample
	 * completes and a read clears it per register, so a fresh sample has ND
	 * on every word and a repeated read has it on none. A mixture means the
	 * sample changed in the middle of the read sequence: the words belong to
	 * two samples. */
	/* Bits 13:12 of the 12-bit registers are unused and read 0 [DS p.14]:
	 * set, they show a line stuck high part-way through the read. */
	bool stuck = false;
	static const unsigned w12[] = {ADIS_CH_SUPPLY, ADIS_CH_XTEMP, ADIS_CH_YTEMP, ADIS_CH_ZTEMP};
	for (size_t i = 0; i < sizeof(w12) / sizeof(w12[0]); i++)
		if (out->word[w12[i]] & 0x3000u)
			stuck = true;
	if (stuck)
		return ADIS_READ_ALL_ONES;
	unsigned nd = 0;
	for (size_t i = 0; i < ADIS_NCH; i++)
		nd += (out->word[i] & ADIS_OUT_ND) ? 1u : 0u;
	if (nd == 0)
		return ADIS_READ_STALE;
	if (nd != ADIS_NCH)
		return ADIS_READ_TORN;
	out->ea = ea;
	out->status = 0;
	if (ea) {
		rc = adis_read_status(d, &out->status);
		if (rc < 0) {
			*err = rc;
			return ADIS_READ_SPI_ERROR;
		}
		/* STATUS bits 7:6 are unused [DS Table 17]. */
		if (out->status & 0x00C0u)
			return out->status == 0xFFFFu ? ADIS_READ_ALL_ONES : ADIS_READ_SPI_ERROR;
	}
	return ADIS_READ_OK;
}
