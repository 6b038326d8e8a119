/* The ADIS16350 driver: start-up (power-on wait, software reset, presence
 * check, configuration, optional self-test, read-back) and the per-sample
 * pipelined read with ND/EA checks on every word. It knows the sensor and the
 * SPI bus, nothing about the daemon: no logging, no allocation; every outcome is
 * a return code the caller counts. */
#ifndef ADISD_ADIS_H
#define ADISD_ADIS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "adisd/clock.h"
#include "mpcal/spi_bus.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The output registers read each sample, in bus order. AUX_ADC is not read:
 * nothing is wired to it on the calibration fixture. */
enum adis_channel {
	ADIS_CH_SUPPLY,
	ADIS_CH_XGYRO,
	ADIS_CH_YGYRO,
	ADIS_CH_ZGYRO,
	ADIS_CH_XACCL,
	ADIS_CH_YACCL,
	ADIS_CH_ZACCL,
	ADIS_CH_XTEMP,
	ADIS_CH_YTEMP,
	ADIS_CH_ZTEMP,
	ADIS_NCH
};
#define ADIS_SAMPLE_FRAMES (ADIS_NCH + 1) /* N registers cost N+1 frames (pipelining) */

struct adis_config {
	uint8_t smpl_prd; /* SMPL_PRD value, ADIS_SMPL_PRD_200HZ by default */
	uint8_t range;    /* ADIS_SENS_RANGE_300/150/75 */
	uint8_t filter_m; /* SENS_AVG bits [2:0], 0..6 */
	bool drdy_dio2;   /* data-ready on DIO2 instead of DIO1 */
	bool selftest;    /* run the internal self-test at start-up */
	uint32_t sclk_fast_hz;
	uint32_t sclk_slow_hz;
	uint32_t cs_high_fast_us; /* what the bus really gives between frames */
	int64_t powerup_wait_ns;  /* before the first frame after power-on */
	int64_t reset_wait_ns;    /* after the software reset */
};
void adis_config_defaults(struct adis_config *c);
/* 0, or -EINVAL with a message (range/filter combination of [DS Table 21]). */
int adis_config_validate(const struct adis_config *c, char *err, size_t errlen);

/* Start-up outcome, for the message and the counters. */
enum adis_start_result {
	ADIS_START_OK = 0,
	ADIS_START_SPI_ERROR,     /* the bus returned an error */
	ADIS_START_ABSENT,        /* write/read-back failed: nothing answers */
	ADIS_START_SUPPLY,        /* supply reading implausible */
	ADIS_START_READBACK,      /* a configured register reads back different */
	ADIS_START_SELFTEST_FAIL, /* self-test ran and reported failure */
	ADIS_START_SELFTEST_HANG, /* self-test bit never cleared */
};
const char *adis_start_result_str(enum adis_start_result r);

struct adis_startup_info {
	uint16_t supply_raw;      /* SUPPLY_OUT data bits */
	uint16_t status;          /* STATUS after start-up (cleared by the read) */
	uint16_t selftest_status; /* STATUS after the self-test, 0 if not run */
	uint16_t readback[3];     /* SMPL_PRD, SENS_AVG, MSC_CTRL */
	uint16_t expected[3];
	uint16_t flash_count; /* ENDURANCE */
	int err;              /* negative errno of a failed transfer */
};

struct adis_dev {
	struct mpcal_spi_bus bus;
	const struct adisd_clock *clk;
	struct adis_config cfg;
	struct mpcal_spi_timing t_slow, t_fast, t_sample;
	uint16_t tx[ADIS_SAMPLE_FRAMES];
	uint16_t rx[ADIS_SAMPLE_FRAMES];
	uint16_t supply_min_lsb, supply_max_lsb; /* datasheet supply limits in LSB */
	bool powered_on_wait_done;
};

/* Frame timing that meets the period and stall limits of [DS Table 2]. */
void adis_timing_for(uint32_t sclk_hz, uint32_t period_ns, uint32_t cs_high_us,
                     struct mpcal_spi_timing *t);
bool adis_smpl_prd_is_fast(uint8_t smpl_prd);
/* Sample period from SMPL_PRD [DS p.17], in ns (rounded). */
int64_t adis_sample_period_ns(uint8_t smpl_prd);

void adis_init(struct adis_dev *d, struct mpcal_spi_bus bus, const struct adisd_clock *clk,
               const struct adis_config *cfg);
enum adis_start_result adis_start(struct adis_dev *d, struct adis_startup_info *info);

/* Register access for start-up and tests (slow, safe timing unless fast). */
int adis_write_reg(struct adis_dev *d, uint8_t addr, uint16_t value, bool upper_first);
int adis_read_regs(struct adis_dev *d, const uint8_t *addrs, size_t n, uint16_t *out);

/* One sample. */
enum adis_read_result {
	ADIS_READ_OK = 0,
	ADIS_READ_STALE,     /* ND clear: the sensor made no new sample since the last read */
	ADIS_READ_ALL_ONES,  /* every word 0xFFFF: MISO pulled up, sensor gone */
	ADIS_READ_ALL_ZEROS, /* every word 0x0000: MISO held low, sensor unpowered */
	ADIS_READ_SPI_ERROR, /* the bus failed */
	ADIS_READ_TORN,      /* ND set again inside the read: an update happened mid-sequence */
};
const char *adis_read_result_str(enum adis_read_result r);

struct adis_raw {
	uint16_t word[ADIS_NCH]; /* as received: ND, EA and data bits */
	uint16_t status;         /* STATUS, read only when some word had EA */
	bool ea;
};

enum adis_read_result adis_read_sample(struct adis_dev *d, struct adis_raw *out, int *err);
/* Reads STATUS (clears it) with the current timing. */
int adis_read_status(struct adis_dev *d, uint16_t *status);

#ifdef __cplusplus
}
#endif
#endif
