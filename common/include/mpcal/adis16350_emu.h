/* ADIS16350 emulator: a register-accurate model of the sensor on a scripted
 * calibration fixture.
 *
 * Two ways in:
 *  - the SPI frame level (adis_emu_frame, adis_emu_drdy_next_edge, adis_emu_dio_level,
 *    and the struct mpcal_spi_bus of adis_emu_spi_bus_open) for the firmware and its tests;
 *  - the physics-only fast path (adis_emu_next_sample) for Monte Carlo and host tests.
 * Both produce the same register words for the same scenario and seed.
 *
 * Time is board time in ns, 0 = power-on. Every call that takes a time must be made
 * in nondecreasing time order (adis_emu_drdy_next_edge is the exception: it only
 * looks ahead and changes nothing). The model, its assumptions where the data
 * sheet is silent, and the scenario file format are documented in
 * common/emulator/README.md.
 */
#ifndef MPCAL_ADIS16350_EMU_H
#define MPCAL_ADIS16350_EMU_H

#include <stddef.h>
#include <stdint.h>

#include "mpcal/adis16350_regs.h"
#include "mpcal/spi_bus.h"

#ifdef __cplusplus
extern "C" {
#endif

/* --- Scenario: everything a run needs except the seed. The struct is public so
 * that Monte Carlo code can load a scenario and then vary the unit's errors or
 * the noise before creating an emulator; the fixture script stays opaque. */

#define ADIS_EMU_MAX_AMBIENT_POINTS 32
#define ADIS_EMU_MAX_FAULTS         32
#define ADIS_EMU_NAME_LEN           64

/* One sensor triad's true errors, eq. 1/2/10 of Artese & Trecroci:
 *   l = M (f) + S2 (f.^2) + b,   M = [1+sx 0 0; -theta_yz 1+sy 0; theta_zx -theta_zy 1+sz]
 * Units: accel in g (standard gravity 9.80665), gyro in deg/s. */
struct adis_emu_triad_errors {
	double bias[3];         /* g or deg/s, at 25 C */
	double scale[3];        /* s of eq. 10 (diag of M is 1+s) */
	double misalign[3];     /* theta_yz, theta_zx, theta_zy, rad, eq. 10 signs */
	double nonlinear[3];    /* S2 diagonal: per g or per deg/s */
	double bias_tempco[3];  /* (g or deg/s) per deg C away from 25 C */
	double scale_tempco[3]; /* change of s per deg C away from 25 C */
};

/* Noise of one triad (same for all three axes). */
struct adis_emu_noise {
	double density;          /* white, one-sided, (g or deg/s)/sqrt(Hz) */
	double bias_instability; /* first-order Gauss-Markov bias: stationary sigma (g, deg/s) */
	double bias_tau_s;       /* its correlation time */
	double random_walk;      /* bias random walk, (g or deg/s)/sqrt(s) */
};

enum adis_emu_fault_kind {
	ADIS_EMU_FAULT_DISCONNECT_ONES,  /* MISO reads 0xFFFF, MOSI not seen */
	ADIS_EMU_FAULT_DISCONNECT_ZEROS, /* MISO reads 0x0000, MOSI not seen */
	ADIS_EMU_FAULT_DRDY_STOP,        /* samples go on, no data-ready pulses */
	ADIS_EMU_FAULT_SELFTEST_FAIL,    /* internal self-tests run in the window fail (mask) */
	ADIS_EMU_FAULT_ALARM,            /* ALARM1/ALARM2 flag forced (value 1 or 2) */
	ADIS_EMU_FAULT_SUPPLY,           /* supply voltage is `value` volts */
	ADIS_EMU_FAULT_FLASH_FAIL,       /* flash updates in the window fail */
};

struct adis_emu_fault {
	enum adis_emu_fault_kind kind;
	uint64_t t0_ns, t1_ns; /* active for t0 <= t < t1 */
	double value;          /* SUPPLY: volts; ALARM: 1 or 2 */
	uint16_t mask; /* SELFTEST_FAIL: STATUS axis bits [15:10]; DISCONNECT: 1 = drdy stops too */
};

struct adis_emu_segments; /* the fixture script, opaque */

struct adis_emu_scenario {
	int version;
	char name[ADIS_EMU_NAME_LEN];
	/* site */
	double latitude_deg, height_m;
	double gravity_mps2; /* from mpcal_normal_gravity unless the file overrides it */
	/* unit */
	struct adis_emu_triad_errors accel, gyro;
	double gyro_g_sens[3][3];    /* deg/s per g of specific force, MSC_CTRL bit 7 clear */
	double gyro_g_comp_residual; /* fraction of gyro_g_sens left with MSC_CTRL bit 7 set */
	struct adis_emu_noise accel_noise, gyro_noise;
	double lever_arm_m[3]; /* sensor position from the rotation centre, body frame */
	double clock_ppm;      /* sensor oscillator frequency error vs board time */
	double supply_v, supply_noise_v, aux_adc_v;
	/* temperature: T_i(t) = ambient(t) + axis_offset_i + rise * (1 - exp(-t / tau)) */
	int n_ambient;
	double ambient_t_s[ADIS_EMU_MAX_AMBIENT_POINTS], ambient_c[ADIS_EMU_MAX_AMBIENT_POINTS];
	double temp_axis_offset_c[3], warmup_rise_c, warmup_tau_s, temp_noise_c;
	/* flash contents at power-on (registers by word index addr/2) */
	uint16_t flash[32];
	/* faults */
	int n_faults;
	struct adis_emu_fault faults[ADIS_EMU_MAX_FAULTS];
	/* fixture */
	struct adis_emu_segments *seg;
};

/* 0 on success; otherwise negative, and err holds "file:line: reason". */
int adis_emu_scenario_load(const char *path, struct adis_emu_scenario **out, char *err,
                           size_t errlen);
int adis_emu_scenario_parse(const char *text, struct adis_emu_scenario **out, char *err,
                            size_t errlen);
void adis_emu_scenario_free(struct adis_emu_scenario *sc);
/* End of the fixture script (board time). */
uint64_t adis_emu_scenario_duration_ns(const struct adis_emu_scenario *sc);
/* The default unit (Table 1 accelerometer, datasheet noise), site, no fixture. */
void adis_emu_scenario_defaults(struct adis_emu_scenario *sc);

/* The fixture's truth at board time t: orientation (body to local-level ENU),
 * specific force (g) and angular rate (deg/s, Earth rate included) in the body
 * frame at the sensor point, and the segment kind/index. */
enum adis_emu_seg_kind { ADIS_EMU_SEG_REST, ADIS_EMU_SEG_MOVE, ADIS_EMU_SEG_PLATE };
struct adis_emu_truth {
	double r_nb[3][3];
	double f_g[3];
	double w_dps[3];
	double temp_c[3];
	int segment;
	enum adis_emu_seg_kind kind;
	int pose;  /* index of the static pose (rest/pose dwell), else -1 */
	int plate; /* index of the plate segment while at constant rate, else -1 */
};
int adis_emu_scenario_truth_at(const struct adis_emu_scenario *sc, uint64_t t_ns,
                               struct adis_emu_truth *out);
/* Number of static poses and plate segments, and their intervals. */
int adis_emu_scenario_pose_count(const struct adis_emu_scenario *sc);
int adis_emu_scenario_pose_interval(const struct adis_emu_scenario *sc, int pose, uint64_t *t0_ns,
                                    uint64_t *t1_ns);
int adis_emu_scenario_plate_count(const struct adis_emu_scenario *sc);
int adis_emu_scenario_plate_interval(const struct adis_emu_scenario *sc, int plate, uint64_t *t0_ns,
                                     uint64_t *t1_ns, double axis_nav[3], double *rate_dps);
/* Eq. 10 forward model of the unit at temperature temp_c (deg C), no noise; the
 * gyro model includes the g-sensitivity and the supply term at the scenario's
 * supply voltage. */
void adis_emu_accel_model(const struct adis_emu_scenario *sc, const double f_g[3], double temp_c,
                          double out_g[3]);
void adis_emu_gyro_model(const struct adis_emu_scenario *sc, const double w_dps[3],
                         const double f_g[3], int g_comp, double temp_c, double out_dps[3]);

/* Ground truth JSON: parameters, poses (interval, orientation, true f and w,
 * expected mean outputs), plate segments, temperature timeline (1 s steps). */
int adis_emu_scenario_write_truth(const struct adis_emu_scenario *sc, const char *path, char *err,
                                  size_t errlen);

/* --- Emulator */
struct adis_emu;

struct adis_emu *adis_emu_create(const struct adis_emu_scenario *sc, uint64_t seed);
void adis_emu_destroy(struct adis_emu *e);
const struct adis_emu_scenario *adis_emu_scenario_of(const struct adis_emu *e);

/* One 16-bit SPI frame: CS falls at t_cs_fall_ns, rises at t_cs_rise_ns. Returns
 * the MISO word (the reply to the previous frame's read command). Frames must come
 * in time order. A frame that breaks the stall, period or SCLK limits of the
 * current mode gets the corrupt answer ADIS_EMU_CORRUPT(word) and its command is
 * dropped; STATUS bit 3 is set and the violation counted. */
uint16_t adis_emu_frame(struct adis_emu *e, uint64_t t_cs_fall_ns, uint64_t t_cs_rise_ns,
                        uint32_t sclk_hz, uint16_t mosi);
/* The corrupt answer: a one-bit slip with the pulled-up line sampled first. */
#define ADIS_EMU_CORRUPT(w) ((uint16_t)(0x8000u | ((unsigned)(w) >> 1)))
/* The word shifted out when no read reply is pending (first frame, after a write,
 * after a dropped frame, while the part is starting up or resetting). */
#define ADIS_EMU_NO_REPLY 0x0000u

/* Next data-ready active edge strictly after after_ns: 0 and *edge_ns, or -1 if
 * none comes before the scenario ends with the current register settings. Pure
 * look-ahead: changes nothing. */
int adis_emu_drdy_next_edge(struct adis_emu *e, uint64_t after_ns, uint64_t *edge_ns);
/* Level (0/1) the sensor drives on DIO1 or DIO2 at t_ns; an input line reads 0.
 * Returns -1 for a bad dio number. */
int adis_emu_dio_level(struct adis_emu *e, int dio, uint64_t t_ns);
/* Pulse the RST pin at t_ns: same as a software reset. */
void adis_emu_hw_reset(struct adis_emu *e, uint64_t t_ns);

struct adis_emu_stats {
	uint64_t frames;
	uint64_t reads, writes;
	uint64_t frames_ignored;    /* part starting up / resetting / asleep / disconnected */
	uint64_t timing_violations; /* all of the below */
	uint64_t stall_violations;  /* CS high shorter than tDATASTALL */
	uint64_t period_violations; /* CS fall to CS fall shorter than tDATARATE */
	uint64_t sclk_violations;   /* SCLK outside the mode's range, or CS low < 16 clocks */
	uint64_t samples;           /* internal samples produced */
	uint64_t samples_unread;    /* overwritten before any output register was read */
	uint64_t drdy_pulses;       /* data-ready pulses driven */
	uint64_t flash_updates;
	uint64_t commands; /* GLOB_CMD commands accepted */
	uint64_t selftests;
};
void adis_emu_get_stats(const struct adis_emu *e, struct adis_emu_stats *out);

/* Direct register access for tests and tools (no SPI timing, no side effects). */
uint16_t adis_emu_peek_reg(const struct adis_emu *e, uint8_t addr);
/* Busy until (board ns); 0 when idle. */
uint64_t adis_emu_busy_until(const struct adis_emu *e);

/* --- Physics-only fast path */
enum adis_emu_out_index {
	ADIS_EMU_OUT_SUPPLY,
	ADIS_EMU_OUT_XGYRO,
	ADIS_EMU_OUT_YGYRO,
	ADIS_EMU_OUT_ZGYRO,
	ADIS_EMU_OUT_XACCL,
	ADIS_EMU_OUT_YACCL,
	ADIS_EMU_OUT_ZACCL,
	ADIS_EMU_OUT_XTEMP,
	ADIS_EMU_OUT_YTEMP,
	ADIS_EMU_OUT_ZTEMP,
	ADIS_EMU_OUT_AUX_ADC,
	ADIS_EMU_OUT_COUNT
};

struct adis_emu_sample {
	uint64_t t_ns;                    /* board time of the register update */
	uint64_t index;                   /* 0, 1, ... since power-on */
	uint16_t out[ADIS_EMU_OUT_COUNT]; /* register words 0x02..0x16 as read right after
	                                     the update (ND set, EA per STATUS) */
	double true_f_g[3];               /* true specific force at the sensor, body frame, g */
	double true_w_dps[3];             /* true angular rate incl. Earth rate, deg/s */
	double temp_c[3];                 /* true gyro temperatures */
	int pose, plate, segment;
};
/* Advance to the next internal sample and return it: 1, or 0 after the scenario end. */
int adis_emu_next_sample(struct adis_emu *e, struct adis_emu_sample *out);

/* Ground truth of a run: the scenario truth plus the seed and counters. */
int adis_emu_write_truth(const struct adis_emu *e, const char *path);

/* --- An mpcal_spi_bus backed by the emulator. Each frame gets CS fall at *now,
 * CS rise after 16 clocks + delay_after_us, next CS fall cs_high_us later; *now
 * ends at the last CS rise + cs_high_us. The caller owns e and now. */
int adis_emu_spi_bus_open(struct mpcal_spi_bus *out, struct adis_emu *e, uint64_t *virtual_now_ns);

#ifdef __cplusplus
}
#endif
#endif
