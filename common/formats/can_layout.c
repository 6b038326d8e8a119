/* adisd's CAN layout: the layout table, the packer and the bus-load arithmetic.
 * The reassembler is in can_decoder.c. Description: README.md, section "CAN". */
#include "mpcal/can_layout.h"

#include <string.h>

#include "can_internal.h"
#include "le.h"

void mpcal_can_config_default(struct mpcal_can_config *cfg)
{
	memset(cfg, 0, sizeof(*cfg));
	cfg->node_id = MPCAL_CAN_NODE_DEFAULT;
	cfg->mode = MPCAL_CAN_CLASSIC;
	cfg->fd_brs = true;
	cfg->send_kf = false;
	cfg->temp_every = 1;
	cfg->timeref_every = 200;
}

int mpcal_can_config_check(const struct mpcal_can_config *cfg)
{
	if (!cfg)
		return MPCAL_CAN_E_CONFIG;
	if (cfg->node_id < MPCAL_CAN_NODE_MIN || cfg->node_id > MPCAL_CAN_NODE_MAX)
		return MPCAL_CAN_E_CONFIG;
	if (cfg->mode != MPCAL_CAN_CLASSIC && cfg->mode != MPCAL_CAN_FDMODE)
		return MPCAL_CAN_E_CONFIG;
	/* The decoder extends the 8-bit counter between time references, so a
	 * reference must come at least every 255 samples. */
	if (cfg->timeref_every < 1 || cfg->timeref_every > 255)
		return MPCAL_CAN_E_CONFIG;
	return 0;
}

const char *mpcal_can_strerror(int err)
{
	switch (err) {
	case 0:
		return "no error";
	case MPCAL_CAN_E_CONFIG:
		return "invalid CAN configuration (node id 1..63, timeref_every 1..255)";
	case MPCAL_CAN_E_LENGTH:
		return "frame length does not match the layout";
	case MPCAL_CAN_E_FLAGS:
		return "frame type (classic/FD, RTR, extended id) does not match the layout";
	case MPCAL_CAN_E_PAGE:
		return "unknown HEALTH page";
	default:
		return "unknown CAN layout error";
	}
}

uint8_t mpcal_can_status(const struct mpcal_sample *s)
{
	/* each status bit is one sample flag moved into place, without branches */
	const uint32_t f = s->flags;
#define MPCAL_ST_BIT(sf, st) ((f & (sf)) ? (st) : 0u)
	return (uint8_t)(MPCAL_ST_BIT(MPCAL_SF_EA, MPCAL_CAN_ST_EA) |
	                 MPCAL_ST_BIT(MPCAL_SF_GAP, MPCAL_CAN_ST_GAP) |
	                 MPCAL_ST_BIT(MPCAL_SF_RESAMPLED, MPCAL_CAN_ST_RESAMPLED) |
	                 MPCAL_ST_BIT(MPCAL_SF_KF_SAT, MPCAL_CAN_ST_KF_SAT) |
	                 MPCAL_ST_BIT(MPCAL_SF_STALE, MPCAL_CAN_ST_STALE) |
	                 MPCAL_ST_BIT(MPCAL_SF_RECOVERED, MPCAL_CAN_ST_RECOVERED));
#undef MPCAL_ST_BIT
}

/* Round half away from zero, then clamp: INT16_MIN is kept free as the "not
 * available" marker. Inlined into the packers, where units_per_bit is a
 * constant and the division becomes a multiplication. */
static inline int16_t to_wire(int32_t v, int32_t units_per_bit, bool *sat)
{
	/* |v| <= 2^31 and the half-unit add fit in 32 unsigned bits */
	const uint32_t a = v < 0 ? 0u - (uint32_t)v : (uint32_t)v;
	int64_t q = (int64_t)((a + (uint32_t)units_per_bit / 2u) / (uint32_t)units_per_bit);
	if (v < 0)
		q = -q;
	if (q > MPCAL_CAN_WIRE_MAX) {
		*sat = true;
		return MPCAL_CAN_WIRE_MAX;
	}
	if (q < -MPCAL_CAN_WIRE_MAX) {
		*sat = true;
		return -MPCAL_CAN_WIRE_MAX;
	}
	return (int16_t)q;
}

int16_t mpcal_can_to_wire(int32_t v, int32_t units_per_bit, bool *sat)
{
	return to_wire(v, units_per_bit, sat);
}

int16_t mpcal_can_temp_to_wire(uint16_t raw_word)
{
	/* 0.01 degC absolute: 2500 + raw * 14.53, rounded half away from zero.
	 * |raw| <= 2048 keeps this inside int16. */
	int32_t r = mpcal_raw12s(raw_word);
	int32_t a = r < 0 ? -r : r;
	int32_t q = (a * MPCAL_CAN_TEMP_CENTI_PER_LSB_X100 + 50) / 100;
	return (int16_t)(MPCAL_CAN_TEMP_CENTI_AT_ZERO + (r < 0 ? -q : q));
}

uint16_t mpcal_can_temp_from_wire(int16_t w)
{
	/* Inverse of mpcal_can_temp_to_wire: one LSB is 14.53 wire units, so the
	 * rounding above is undone exactly. */
	int32_t d = ((int32_t)w - MPCAL_CAN_TEMP_CENTI_AT_ZERO) * 100;
	int32_t a = d < 0 ? -d : d;
	int32_t q = (a + MPCAL_CAN_TEMP_CENTI_PER_LSB_X100 / 2) / MPCAL_CAN_TEMP_CENTI_PER_LSB_X100;
	int32_t r = d < 0 ? -q : q;
	return (uint16_t)((uint32_t)r & 0x0FFFu);
}

static void frame_init(struct mpcal_can_frame *f, uint32_t base, const struct mpcal_can_config *cfg,
                       uint8_t len, uint32_t seq, uint8_t status)
{
	memset(f, 0, sizeof(*f));
	f->id = base + cfg->node_id;
	f->len = len;
	f->data[0] = (uint8_t)(seq & 0xFFu);
	f->data[1] = status;
}

static inline void put_triplet(struct mpcal_can_frame *f, size_t off, const int32_t v[3],
                               int32_t upb, bool present, bool *sat)
{
	for (size_t i = 0; i < 3; i++) {
		int16_t w = present ? to_wire(v[i], upb, sat) : MPCAL_CAN_WIRE_NA;
		mpcal_put_le16s(&f->data[off + 2 * i], w);
	}
}

static bool temp_present(const struct mpcal_sample *s)
{
	return (s->present & (MPCAL_P_RAW(MPCAL_RAW_TEMP_X) | MPCAL_P_RAW(MPCAL_RAW_TEMP_Y) |
	                      MPCAL_P_RAW(MPCAL_RAW_TEMP_Z))) != 0;
}

static void put_temps(struct mpcal_can_frame *f, size_t off, const struct mpcal_sample *s)
{
	for (size_t i = 0; i < 3; i++) {
		unsigned idx = (unsigned)MPCAL_RAW_TEMP_X + (unsigned)i;
		int16_t w = (s->present & MPCAL_P_RAW(idx)) ? mpcal_can_temp_to_wire(s->raw[idx])
		                                            : MPCAL_CAN_WIRE_NA;
		mpcal_put_le16s(&f->data[off + 2 * i], w);
	}
}

static void pack_fd(const struct mpcal_sample *s, const struct mpcal_can_config *cfg,
                    struct mpcal_can_frame *f)
{
	bool kf = (s->present & MPCAL_P_KF_ALL) != 0;
	bool sat = false;
	uint8_t content = 0;
	frame_init(f, MPCAL_CAN_ID_FD_SAMPLE, cfg, kf ? MPCAL_CAN_FD_LEN_KF : MPCAL_CAN_FD_LEN,
	           s->seq, 0);
	f->flags = (uint8_t)(MPCAL_CANF_FD | (cfg->fd_brs ? MPCAL_CANF_BRS : 0u));
	f->data[2] = (uint8_t)((s->seq >> 8) & 0xFFu);
	f->data[3] = (uint8_t)((s->seq >> 16) & 0xFFu);
	f->data[4] = (uint8_t)((s->seq >> 24) & 0xFFu);
	if (s->flags & MPCAL_SF_ACCEL_CAL)
		content |= MPCAL_CAN_FD_ACCEL_CAL;
	if (s->flags & MPCAL_SF_GYRO_CAL)
		content |= MPCAL_CAN_FD_GYRO_CAL;
	if (kf)
		content |= MPCAL_CAN_FD_HAS_KF;
	if (s->flags & MPCAL_SF_KF_ON)
		content |= MPCAL_CAN_FD_KF_ON;
	if (s->flags & MPCAL_SF_TEMP_COMP)
		content |= MPCAL_CAN_FD_TEMP_COMP;
	if (s->flags & MPCAL_SF_CAL_SAT)
		content |= MPCAL_CAN_FD_CAL_SAT;
	f->data[5] = content;
	mpcal_put_le64(&f->data[6], s->t_ns);
	put_triplet(f, 14, s->accel, MPCAL_CAN_ACCEL_UNITS_PER_BIT,
	            (s->present & MPCAL_P_ACCEL) != 0, &sat);
	put_triplet(f, 20, s->gyro, MPCAL_CAN_GYRO_UNITS_PER_BIT, (s->present & MPCAL_P_GYRO) != 0,
	            &sat);
	put_temps(f, 26, s);
	if (kf) {
		put_triplet(f, 32, s->kf_acc, MPCAL_CAN_KF_ACC_UNITS_PER_BIT,
		            (s->present & MPCAL_P_KF_ACC) != 0, &sat);
		put_triplet(f, 38, s->kf_vel, MPCAL_CAN_KF_VEL_UNITS_PER_BIT,
		            (s->present & MPCAL_P_KF_VEL) != 0, &sat);
		put_triplet(f, 44, s->kf_pos, MPCAL_CAN_KF_POS_UNITS_PER_BIT,
		            (s->present & MPCAL_P_KF_POS) != 0, &sat);
		mpcal_put_le16(&f->data[50], (s->present & MPCAL_P_RAW(MPCAL_RAW_SUPPLY))
		                                 ? s->raw[MPCAL_RAW_SUPPLY]
		                                 : MPCAL_CAN_RAW_NA);
		mpcal_put_le16(&f->data[52], (s->present & MPCAL_P_RAW(MPCAL_RAW_AUX_ADC))
		                                 ? s->raw[MPCAL_RAW_AUX_ADC]
		                                 : MPCAL_CAN_RAW_NA);
		mpcal_put_le16(&f->data[54], (s->present & MPCAL_P_STATUS) ? s->status : 0u);
		mpcal_put_le16(&f->data[56], s->kf_sat);
	}
	uint8_t st = mpcal_can_status(s);
	if (sat)
		st |= MPCAL_CAN_ST_SAT;
	if (s->flags & (MPCAL_SF_ACCEL_CAL | MPCAL_SF_GYRO_CAL))
		st |= MPCAL_CAN_ST_CAL;
	f->data[1] = st;
}

size_t mpcal_can_pack_timeref(uint32_t seq, uint64_t t_ns, uint8_t status,
                              const struct mpcal_can_config *cfg, struct mpcal_can_frame *out,
                              size_t max)
{
	if (mpcal_can_config_check(cfg) != 0 || max < 2 || !out)
		return 0;
	status &= (uint8_t) ~(MPCAL_CAN_ST_SAT | MPCAL_CAN_ST_CAL);
	frame_init(&out[0], MPCAL_CAN_ID_TIMEREF, cfg, 8, seq, status);
	mpcal_put_le16(&out[0].data[2], (uint16_t)((seq >> 8) & 0xFFFFu));
	mpcal_put_le32(&out[0].data[4], (uint32_t)(t_ns & 0xFFFFFFFFu));
	frame_init(&out[1], MPCAL_CAN_ID_HEALTH, cfg, 8, seq, status);
	out[1].data[2] = MPCAL_CAN_HP_EPOCH;
	out[1].data[3] = (uint8_t)(seq >> 24);
	mpcal_put_le32(&out[1].data[4], (uint32_t)(t_ns >> 32));
	return 2;
}

/* ACCEL, GYRO, KF_*: a triplet in wire units; SAT and CAL in the status */
static inline void triplet_frame(struct mpcal_can_frame *f, uint32_t base,
                                 const struct mpcal_can_config *cfg, uint32_t seq, uint8_t st,
                                 const int32_t v[3], int32_t upb, bool present, uint8_t cal)
{
	bool sat = false;
	frame_init(f, base, cfg, 8, seq, st);
	put_triplet(f, 2, v, upb, present, &sat);
	f->data[1] = (uint8_t)(st | (sat ? MPCAL_CAN_ST_SAT : 0u) | cal);
}

size_t mpcal_can_pack_sample(const struct mpcal_sample *s, const struct mpcal_can_config *cfg,
                             struct mpcal_can_frame *out, size_t max)
{
	if (!s || !out || mpcal_can_config_check(cfg) != 0)
		return 0;
	if (cfg->mode == MPCAL_CAN_FDMODE) {
		if (max < 1)
			return 0;
		pack_fd(s, cfg, out);
		return 1;
	}
	const bool timeref = s->seq % cfg->timeref_every == 0;
	const bool temp = cfg->temp_every && s->seq % cfg->temp_every == 0 && temp_present(s);
	const uint32_t kf = cfg->send_kf ? (s->present & MPCAL_P_KF_ALL) : 0u;
	const size_t need = 2u + (timeref ? 2u : 0u) + (temp ? 1u : 0u) +
	                    ((kf & MPCAL_P_KF_ACC) ? 1u : 0u) + ((kf & MPCAL_P_KF_VEL) ? 1u : 0u) +
	                    ((kf & MPCAL_P_KF_POS) ? 1u : 0u);
	if (max < need)
		return 0;
	const uint8_t st = mpcal_can_status(s);
	const uint32_t seq = s->seq;
	size_t n = 0;
	if (timeref)
		n += mpcal_can_pack_timeref(seq, s->t_ns, st, cfg, out, max);
	if (temp) {
		frame_init(&out[n], MPCAL_CAN_ID_TEMP, cfg, 8, seq, st);
		put_temps(&out[n++], 2, s);
	}
	if (kf & MPCAL_P_KF_ACC)
		triplet_frame(&out[n++], MPCAL_CAN_ID_KF_ACC, cfg, seq, st, s->kf_acc,
		              MPCAL_CAN_KF_ACC_UNITS_PER_BIT, true, 0);
	if (kf & MPCAL_P_KF_VEL)
		triplet_frame(&out[n++], MPCAL_CAN_ID_KF_VEL, cfg, seq, st, s->kf_vel,
		              MPCAL_CAN_KF_VEL_UNITS_PER_BIT, true, 0);
	if (kf & MPCAL_P_KF_POS)
		triplet_frame(&out[n++], MPCAL_CAN_ID_KF_POS, cfg, seq, st, s->kf_pos,
		              MPCAL_CAN_KF_POS_UNITS_PER_BIT, true, 0);
	triplet_frame(&out[n++], MPCAL_CAN_ID_ACCEL, cfg, seq, st, s->accel,
	              MPCAL_CAN_ACCEL_UNITS_PER_BIT, (s->present & MPCAL_P_ACCEL) != 0,
	              (s->flags & MPCAL_SF_ACCEL_CAL) ? MPCAL_CAN_ST_CAL : 0u);
	triplet_frame(&out[n++], MPCAL_CAN_ID_GYRO, cfg, seq, st, s->gyro,
	              MPCAL_CAN_GYRO_UNITS_PER_BIT, (s->present & MPCAL_P_GYRO) != 0,
	              (s->flags & MPCAL_SF_GYRO_CAL) ? MPCAL_CAN_ST_CAL : 0u);
	return n;
}

size_t mpcal_can_pack_health_page(const struct mpcal_can_health *h, unsigned page, uint32_t seq,
                                  uint8_t status, const struct mpcal_can_config *cfg,
                                  struct mpcal_can_frame *out)
{
	if (!h || !out || mpcal_can_config_check(cfg) != 0)
		return 0;
	if (page < MPCAL_CAN_HP_MISSED || page >= MPCAL_CAN_HP_COUNT)
		return 0;
	status &= (uint8_t) ~(MPCAL_CAN_ST_SAT | MPCAL_CAN_ST_CAL);
	frame_init(out, MPCAL_CAN_ID_HEALTH, cfg, 8, seq, status);
	out->data[2] = (uint8_t)page;
	uint8_t *p = &out->data[3];
	switch (page) {
	case MPCAL_CAN_HP_MISSED:
		mpcal_put_le32(p, h->missed_samples);
		break;
	case MPCAL_CAN_HP_SPI_ERRORS:
		mpcal_put_le32(p, h->spi_errors);
		break;
	case MPCAL_CAN_HP_CAN_DROPS:
		mpcal_put_le32(p, h->can_drops);
		break;
	case MPCAL_CAN_HP_RESYNCS:
		mpcal_put_le32(p, h->resyncs);
		break;
	case MPCAL_CAN_HP_RECOVERIES:
		mpcal_put_le32(p, h->recoveries);
		break;
	case MPCAL_CAN_HP_DRDY_TIMEOUTS:
		mpcal_put_le32(p, h->drdy_timeouts);
		break;
	case MPCAL_CAN_HP_ALARMS:
		mpcal_put_le32(p, h->alarm_samples);
		break;
	case MPCAL_CAN_HP_STALE:
		mpcal_put_le32(p, h->stale_samples);
		break;
	case MPCAL_CAN_HP_KF_SAT:
		mpcal_put_le32(p, h->kf_saturations);
		break;
	case MPCAL_CAN_HP_SUPPLY:
		mpcal_put_le16(p, h->supply_raw);
		mpcal_put_le16(p + 2, h->last_status);
		break;
	case MPCAL_CAN_HP_CONFIG:
		mpcal_put_le16(p, h->smpl_prd);
		mpcal_put_le16(p + 2, h->sens_avg);
		p[4] = h->msc_ctrl_lo;
		break;
	default:
		return 0;
	}
	return 1;
}

size_t mpcal_can_pack_health(const struct mpcal_can_health *h, uint32_t seq, uint8_t status,
                             const struct mpcal_can_config *cfg, struct mpcal_can_frame *out,
                             size_t max)
{
	const size_t pages = MPCAL_CAN_HP_COUNT - MPCAL_CAN_HP_MISSED;
	if (max < pages)
		return 0;
	size_t n = 0;
	for (unsigned p = MPCAL_CAN_HP_MISSED; p < MPCAL_CAN_HP_COUNT; p++) {
		size_t k = mpcal_can_pack_health_page(h, p, seq, status, cfg, &out[n]);
		if (k == 0)
			return 0;
		n += k;
	}
	return n;
}

/* ---- Layout table. Physical ranges are those the DBC states: int16 fields
 * use -32767..32767 (-32768 is "not available"). */
#define S16(name, bit, factor, unit)                                                               \
	{                                                                                          \
		name, bit, 16, true, factor, 0.0, -32767.0 * (factor), 32767.0 * (factor), unit,   \
		    -1                                                                             \
	}
#define U8(name, bit, mux)                                                                         \
	{                                                                                          \
		name, bit, 8, false, 1.0, 0.0, 0.0, 255.0, "", mux                                 \
	}
#define U16(name, bit, mux)                                                                        \
	{                                                                                          \
		name, bit, 16, false, 1.0, 0.0, 0.0, 65535.0, "", mux                              \
	}
#define U32(name, bit, unit, mux)                                                                  \
	{                                                                                          \
		name, bit, 32, false, 1.0, 0.0, 0.0, 4294967295.0, unit, mux                       \
	}

static const struct mpcal_can_signal sig_accel[] = {
    U8("Accel_Counter", 0, -1),
    U8("Accel_Status", 8, -1),
    S16("Accel_X", 16, MPCAL_CAN_ACCEL_G_PER_BIT, "g"),
    S16("Accel_Y", 32, MPCAL_CAN_ACCEL_G_PER_BIT, "g"),
    S16("Accel_Z", 48, MPCAL_CAN_ACCEL_G_PER_BIT, "g"),
};
static const struct mpcal_can_signal sig_gyro[] = {
    U8("Gyro_Counter", 0, -1),
    U8("Gyro_Status", 8, -1),
    S16("Gyro_X", 16, MPCAL_CAN_GYRO_DPS_PER_BIT, "deg/s"),
    S16("Gyro_Y", 32, MPCAL_CAN_GYRO_DPS_PER_BIT, "deg/s"),
    S16("Gyro_Z", 48, MPCAL_CAN_GYRO_DPS_PER_BIT, "deg/s"),
};
static const struct mpcal_can_signal sig_temp[] = {
    U8("Temp_Counter", 0, -1),
    U8("Temp_Status", 8, -1),
    S16("Temp_X", 16, MPCAL_CAN_TEMP_C_PER_BIT, "degC"),
    S16("Temp_Y", 32, MPCAL_CAN_TEMP_C_PER_BIT, "degC"),
    S16("Temp_Z", 48, MPCAL_CAN_TEMP_C_PER_BIT, "degC"),
};
static const struct mpcal_can_signal sig_timeref[] = {
    U8("TimeRef_Counter", 0, -1),
    U8("TimeRef_Status", 8, -1),
    U16("TimeRef_SeqMid", 16, -1),
    U32("TimeRef_TimeLo", 32, "ns", -1),
};
static const struct mpcal_can_signal sig_kf_acc[] = {
    U8("KfAcc_Counter", 0, -1),
    U8("KfAcc_Status", 8, -1),
    S16("KfAcc_X", 16, MPCAL_CAN_KF_ACC_MPS2_PER_BIT, "m/s2"),
    S16("KfAcc_Y", 32, MPCAL_CAN_KF_ACC_MPS2_PER_BIT, "m/s2"),
    S16("KfAcc_Z", 48, MPCAL_CAN_KF_ACC_MPS2_PER_BIT, "m/s2"),
};
static const struct mpcal_can_signal sig_kf_vel[] = {
    U8("KfVel_Counter", 0, -1),
    U8("KfVel_Status", 8, -1),
    S16("KfVel_X", 16, MPCAL_CAN_KF_VEL_MPS_PER_BIT, "m/s"),
    S16("KfVel_Y", 32, MPCAL_CAN_KF_VEL_MPS_PER_BIT, "m/s"),
    S16("KfVel_Z", 48, MPCAL_CAN_KF_VEL_MPS_PER_BIT, "m/s"),
};
static const struct mpcal_can_signal sig_kf_pos[] = {
    U8("KfPos_Counter", 0, -1),
    U8("KfPos_Status", 8, -1),
    S16("KfPos_X", 16, MPCAL_CAN_KF_POS_M_PER_BIT, "m"),
    S16("KfPos_Y", 32, MPCAL_CAN_KF_POS_M_PER_BIT, "m"),
    S16("KfPos_Z", 48, MPCAL_CAN_KF_POS_M_PER_BIT, "m"),
};
static const struct mpcal_can_signal sig_health[] = {
    U8("Health_Counter", 0, -1),
    U8("Health_Status", 8, -1),
    U8("Health_Page", 16, -2),
    U8("Epoch_SeqHi", 24, MPCAL_CAN_HP_EPOCH),
    U32("Epoch_TimeHi", 32, "", MPCAL_CAN_HP_EPOCH),
    U32("Health_MissedSamples", 24, "", MPCAL_CAN_HP_MISSED),
    U32("Health_SpiErrors", 24, "", MPCAL_CAN_HP_SPI_ERRORS),
    U32("Health_CanDrops", 24, "", MPCAL_CAN_HP_CAN_DROPS),
    U32("Health_Resyncs", 24, "", MPCAL_CAN_HP_RESYNCS),
    U32("Health_Recoveries", 24, "", MPCAL_CAN_HP_RECOVERIES),
    U32("Health_DrdyTimeouts", 24, "", MPCAL_CAN_HP_DRDY_TIMEOUTS),
    U32("Health_AlarmSamples", 24, "", MPCAL_CAN_HP_ALARMS),
    U32("Health_StaleSamples", 24, "", MPCAL_CAN_HP_STALE),
    U32("Health_KfSaturations", 24, "", MPCAL_CAN_HP_KF_SAT),
    U16("Health_SupplyRaw", 24, MPCAL_CAN_HP_SUPPLY),
    U16("Health_StatusReg", 40, MPCAL_CAN_HP_SUPPLY),
    U16("Health_SmplPrd", 24, MPCAL_CAN_HP_CONFIG),
    U16("Health_SensAvg", 40, MPCAL_CAN_HP_CONFIG),
    U8("Health_MscCtrlLo", 56, MPCAL_CAN_HP_CONFIG),
};
static const struct mpcal_can_signal sig_fd[] = {
    U8("Fd_Counter", 0, -1),
    U8("Fd_Status", 8, -1),
    {"Fd_SeqHi", 16, 24, false, 1.0, 0.0, 0.0, 16777215.0, "", -1},
    U8("Fd_Content", 40, -1),
    {"Fd_Time", 48, 64, false, 1.0, 0.0, 0.0, 18446744073709551615.0, "ns", -1},
    S16("Fd_Accel_X", 112, MPCAL_CAN_ACCEL_G_PER_BIT, "g"),
    S16("Fd_Accel_Y", 128, MPCAL_CAN_ACCEL_G_PER_BIT, "g"),
    S16("Fd_Accel_Z", 144, MPCAL_CAN_ACCEL_G_PER_BIT, "g"),
    S16("Fd_Gyro_X", 160, MPCAL_CAN_GYRO_DPS_PER_BIT, "deg/s"),
    S16("Fd_Gyro_Y", 176, MPCAL_CAN_GYRO_DPS_PER_BIT, "deg/s"),
    S16("Fd_Gyro_Z", 192, MPCAL_CAN_GYRO_DPS_PER_BIT, "deg/s"),
    S16("Fd_Temp_X", 208, MPCAL_CAN_TEMP_C_PER_BIT, "degC"),
    S16("Fd_Temp_Y", 224, MPCAL_CAN_TEMP_C_PER_BIT, "degC"),
    S16("Fd_Temp_Z", 240, MPCAL_CAN_TEMP_C_PER_BIT, "degC"),
    S16("Fd_KfAcc_X", 256, MPCAL_CAN_KF_ACC_MPS2_PER_BIT, "m/s2"),
    S16("Fd_KfAcc_Y", 272, MPCAL_CAN_KF_ACC_MPS2_PER_BIT, "m/s2"),
    S16("Fd_KfAcc_Z", 288, MPCAL_CAN_KF_ACC_MPS2_PER_BIT, "m/s2"),
    S16("Fd_KfVel_X", 304, MPCAL_CAN_KF_VEL_MPS_PER_BIT, "m/s"),
    S16("Fd_KfVel_Y", 320, MPCAL_CAN_KF_VEL_MPS_PER_BIT, "m/s"),
    S16("Fd_KfVel_Z", 336, MPCAL_CAN_KF_VEL_MPS_PER_BIT, "m/s"),
    S16("Fd_KfPos_X", 352, MPCAL_CAN_KF_POS_M_PER_BIT, "m"),
    S16("Fd_KfPos_Y", 368, MPCAL_CAN_KF_POS_M_PER_BIT, "m"),
    S16("Fd_KfPos_Z", 384, MPCAL_CAN_KF_POS_M_PER_BIT, "m"),
    U16("Fd_SupplyRaw", 400, -1),
    U16("Fd_AuxAdcRaw", 416, -1),
    U16("Fd_StatusReg", 432, -1),
    U16("Fd_KfSat", 448, -1),
};

#define MSG(name, id, len, fd, sigs)                                                               \
	{                                                                                          \
		name, id, len, fd, sigs, sizeof(sigs) / sizeof(sigs[0])                            \
	}
static const struct mpcal_can_message layout[] = {
    MSG("ADISD_ACCEL", MPCAL_CAN_ID_ACCEL, 8, false, sig_accel),
    MSG("ADISD_GYRO", MPCAL_CAN_ID_GYRO, 8, false, sig_gyro),
    MSG("ADISD_TEMP", MPCAL_CAN_ID_TEMP, 8, false, sig_temp),
    MSG("ADISD_TIMEREF", MPCAL_CAN_ID_TIMEREF, 8, false, sig_timeref),
    MSG("ADISD_KF_ACC", MPCAL_CAN_ID_KF_ACC, 8, false, sig_kf_acc),
    MSG("ADISD_KF_VEL", MPCAL_CAN_ID_KF_VEL, 8, false, sig_kf_vel),
    MSG("ADISD_KF_POS", MPCAL_CAN_ID_KF_POS, 8, false, sig_kf_pos),
    MSG("ADISD_HEALTH", MPCAL_CAN_ID_HEALTH, 8, false, sig_health),
    MSG("ADISD_FD_SAMPLE", MPCAL_CAN_ID_FD_SAMPLE, 64, true, sig_fd),
};

const struct mpcal_can_message *mpcal_can_layout(size_t *count)
{
	if (count)
		*count = sizeof(layout) / sizeof(layout[0]);
	return layout;
}

/* ---- Bits on the wire. */
struct mpcal_can_bits mpcal_can_frame_bits(const struct mpcal_can_frame *f, bool worst)
{
	struct mpcal_can_bits b = {0, 0};
	uint32_t n = f->len;
	bool eff = (f->flags & MPCAL_CANF_EFF) != 0;
	if (!(f->flags & MPCAL_CANF_FD)) {
		if (f->flags & MPCAL_CANF_RTR)
			n = 0; /* a remote frame carries no data */
		/* SOF, id, control, data, CRC are stuffed; CRC delimiter, ACK, EOF and
		 * the 3-bit intermission are not. Stuffable bits: 34 + 8n (std),
		 * 54 + 8n (ext); at most one stuff bit per 4 after the first. */
		uint32_t stuffable = (eff ? 54u : 34u) + 8u * n;
		b.nominal_bits = stuffable + 13u;
		if (worst)
			b.nominal_bits += (stuffable - 1u) / 4u;
		return b;
	}
	/* CAN FD (ISO 11898-1:2015): arbitration phase SOF + id + RRS + IDE + FDF
	 * + res + BRS (17 std, 36 ext), and after the CRC delimiter ACK, ACK
	 * delimiter, EOF and intermission (12). Data phase: ESI, DLC, data,
	 * stuff count (4), CRC (17 up to 16 bytes, else 21), one fixed stuff bit
	 * per 4 bits of stuff count + CRC (rounded up), CRC delimiter. */
	uint32_t arb = eff ? 36u : 17u;
	uint32_t crc = n <= 16 ? 17u : 21u;
	uint32_t fixed_stuff = (4u + crc + 3u) / 4u;
	uint32_t data = 1u + 4u + 8u * n + 4u + crc + fixed_stuff + 1u;
	uint32_t nominal = arb + 12u;
	if (worst) {
		/* Dynamic stuffing runs from SOF to the end of the data field. */
		uint32_t dyn_arb = (arb - 1u) / 4u;
		uint32_t dyn_all = (arb + 5u + 8u * n - 1u) / 4u;
		nominal += dyn_arb;
		data += dyn_all - dyn_arb;
	}
	if (f->flags & MPCAL_CANF_BRS) {
		b.nominal_bits = nominal;
		b.data_bits = data;
	} else {
		b.nominal_bits = nominal + data;
	}
	return b;
}

int mpcal_can_bus_load(const struct mpcal_can_config *cfg, unsigned rate_hz,
                       double health_pages_per_s, bool with_kf, struct mpcal_can_load *out)
{
	if (mpcal_can_config_check(cfg) != 0 || !out || rate_hz == 0 || health_pages_per_s < 0)
		return MPCAL_CAN_E_CONFIG;
	memset(out, 0, sizeof(*out));
	for (unsigned k = 0; k < rate_hz; k++) {
		struct mpcal_sample s;
		memset(&s, 0, sizeof(s));
		s.seq = k;
		s.present = MPCAL_P_ACCEL | MPCAL_P_GYRO | MPCAL_P_RAW_ALL;
		if (with_kf)
			s.present |= MPCAL_P_KF_ALL;
		struct mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
		size_t n = mpcal_can_pack_sample(&s, cfg, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
		for (size_t i = 0; i < n; i++)
			for (unsigned w = 0; w < 2; w++) {
				struct mpcal_can_bits b = mpcal_can_frame_bits(&f[i], w != 0);
				out->nominal_bits_per_s[w] += b.nominal_bits;
				out->data_bits_per_s[w] += b.data_bits;
			}
		out->frames_per_s += (double)n;
	}
	struct mpcal_can_health h;
	memset(&h, 0, sizeof(h));
	struct mpcal_can_frame hf;
	mpcal_can_pack_health_page(&h, MPCAL_CAN_HP_MISSED, 0, 0, cfg, &hf);
	for (unsigned w = 0; w < 2; w++) {
		struct mpcal_can_bits b = mpcal_can_frame_bits(&hf, w != 0);
		out->nominal_bits_per_s[w] += health_pages_per_s * b.nominal_bits;
	}
	out->frames_per_s += health_pages_per_s;
	return 0;
}

double mpcal_can_load_fraction(const struct mpcal_can_load *l, bool worst, double nominal_bitrate,
                               double data_bitrate)
{
	unsigned w = worst ? 1u : 0u;
	double t = l->nominal_bits_per_s[w] / nominal_bitrate;
	if (l->data_bits_per_s[w] > 0)
		t += l->data_bits_per_s[w] / data_bitrate;
	return t;
}
