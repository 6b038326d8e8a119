/* adisd's CAN packer: samples into frames, at the byte offsets can_signals.h
 * names. The signal table is in can_signals.c, the reassembler in
 * can_decoder.c, the bus-load arithmetic in busload.c. Description: README.md,
 * section "CAN". */
#include "mpcal/can_layout.h"

#include <string.h>

#include "can_internal.h"
#include "can_signals.h"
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

/* The packers' own copies of the exported checks and conversions, so that
 * they inline into the per-sample path (an exported function of a
 * position-independent build may be interposed and is called, never inlined). */
static inline int config_check(const struct mpcal_can_config *cfg);
static inline uint8_t status_of(const struct mpcal_sample *s);
static inline int16_t temp_to_wire(uint16_t raw_word);

int mpcal_can_config_check(const struct mpcal_can_config *cfg)
{
	return config_check(cfg);
}

static inline int config_check(const struct mpcal_can_config *cfg)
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
	return status_of(s);
}

static inline uint8_t status_of(const struct mpcal_sample *s)
{
	return mpcal_can_flags_to_bits(s->flags, mpcal_can_status_map, MPCAL_CAN_STATUS_MAP_N);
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
	return temp_to_wire(raw_word);
}

static inline int16_t temp_to_wire(uint16_t raw_word)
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
	f->data[MPCAL_CAN_AT_COUNTER] = (uint8_t)(seq & 0xFFu);
	f->data[MPCAL_CAN_AT_STATUS] = status;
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
		int16_t w =
		    (s->present & MPCAL_P_RAW(idx)) ? temp_to_wire(s->raw[idx]) : MPCAL_CAN_WIRE_NA;
		mpcal_put_le16s(&f->data[off + 2 * i], w);
	}
}

static void pack_fd(const struct mpcal_sample *s, const struct mpcal_can_config *cfg,
                    struct mpcal_can_frame *f)
{
	bool kf = (s->present & MPCAL_P_KF_ALL) != 0;
	bool sat = false;
	frame_init(f, kf ? MPCAL_CAN_ID_FD_SAMPLE_KF : MPCAL_CAN_ID_FD_SAMPLE, cfg,
	           kf ? MPCAL_CAN_FD_LEN_KF : MPCAL_CAN_FD_LEN, s->seq, 0);
	f->flags = (uint8_t)(MPCAL_CANF_FD | (cfg->fd_brs ? MPCAL_CANF_BRS : 0u));
	f->data[MPCAL_CAN_AT_FD_SEQ_HI] = (uint8_t)((s->seq >> 8) & 0xFFu);
	f->data[MPCAL_CAN_AT_FD_SEQ_HI + 1] = (uint8_t)((s->seq >> 16) & 0xFFu);
	f->data[MPCAL_CAN_AT_FD_SEQ_HI + 2] = (uint8_t)((s->seq >> 24) & 0xFFu);
	f->data[MPCAL_CAN_AT_FD_CONTENT] =
	    (uint8_t)(mpcal_can_flags_to_bits(s->flags, mpcal_can_fd_content_map,
	                                      MPCAL_CAN_FD_CONTENT_MAP_N) |
	              (kf ? MPCAL_CAN_FD_HAS_KF : 0u));
	mpcal_put_le64(&f->data[MPCAL_CAN_AT_FD_TIME], s->t_ns);
	put_triplet(f, MPCAL_CAN_AT_FD_ACCEL, s->accel, MPCAL_CAN_ACCEL_UNITS_PER_BIT,
	            (s->present & MPCAL_P_ACCEL) != 0, &sat);
	put_triplet(f, MPCAL_CAN_AT_FD_GYRO, s->gyro, MPCAL_CAN_GYRO_UNITS_PER_BIT,
	            (s->present & MPCAL_P_GYRO) != 0, &sat);
	put_temps(f, MPCAL_CAN_AT_FD_TEMP, s);
	if (kf) {
		put_triplet(f, MPCAL_CAN_AT_FD_KF_ACC, s->kf_acc, MPCAL_CAN_KF_ACC_UNITS_PER_BIT,
		            (s->present & MPCAL_P_KF_ACC) != 0, &sat);
		put_triplet(f, MPCAL_CAN_AT_FD_KF_VEL, s->kf_vel, MPCAL_CAN_KF_VEL_UNITS_PER_BIT,
		            (s->present & MPCAL_P_KF_VEL) != 0, &sat);
		put_triplet(f, MPCAL_CAN_AT_FD_KF_POS, s->kf_pos, MPCAL_CAN_KF_POS_UNITS_PER_BIT,
		            (s->present & MPCAL_P_KF_POS) != 0, &sat);
		mpcal_put_le16(&f->data[MPCAL_CAN_AT_FD_SUPPLY],
		               (s->present & MPCAL_P_RAW(MPCAL_RAW_SUPPLY))
		                   ? s->raw[MPCAL_RAW_SUPPLY]
		                   : MPCAL_CAN_RAW_NA);
		mpcal_put_le16(&f->data[MPCAL_CAN_AT_FD_AUX_ADC],
		               (s->present & MPCAL_P_RAW(MPCAL_RAW_AUX_ADC))
		                   ? s->raw[MPCAL_RAW_AUX_ADC]
		                   : MPCAL_CAN_RAW_NA);
		mpcal_put_le16(&f->data[MPCAL_CAN_AT_FD_STATUS_REG],
		               (s->present & MPCAL_P_STATUS) ? s->status : 0u);
		mpcal_put_le16(&f->data[MPCAL_CAN_AT_FD_KF_SAT], s->kf_sat);
	}
	uint8_t st = status_of(s);
	if (sat)
		st |= MPCAL_CAN_ST_SAT;
	if (s->flags & (MPCAL_SF_ACCEL_CAL | MPCAL_SF_GYRO_CAL))
		st |= MPCAL_CAN_ST_CAL;
	f->data[MPCAL_CAN_AT_STATUS] = st;
}

size_t mpcal_can_pack_timeref(uint32_t seq, uint64_t t_ns, uint8_t status,
                              const struct mpcal_can_config *cfg, struct mpcal_can_frame *out,
                              size_t max)
{
	if (config_check(cfg) != 0 || max < 2 || !out)
		return 0;
	status &= (uint8_t) ~(MPCAL_CAN_ST_SAT | MPCAL_CAN_ST_CAL);
	frame_init(&out[0], MPCAL_CAN_ID_TIMEREF, cfg, 8, seq, status);
	mpcal_put_le16(&out[0].data[MPCAL_CAN_AT_TR_SEQ_MID], (uint16_t)((seq >> 8) & 0xFFFFu));
	mpcal_put_le32(&out[0].data[MPCAL_CAN_AT_TR_TIME_LO], (uint32_t)(t_ns & 0xFFFFFFFFu));
	frame_init(&out[1], MPCAL_CAN_ID_HEALTH, cfg, 8, seq, status);
	out[1].data[MPCAL_CAN_AT_HP_PAGE] = MPCAL_CAN_HP_EPOCH;
	out[1].data[MPCAL_CAN_AT_EPOCH_SEQ_HI] = (uint8_t)(seq >> 24);
	mpcal_put_le32(&out[1].data[MPCAL_CAN_AT_EPOCH_TIME], (uint32_t)(t_ns >> 32));
	return 2;
}

/* ACCEL, GYRO, KF_*: a triplet in wire units; SAT and CAL in the status */
static inline void triplet_frame(struct mpcal_can_frame *f, uint32_t base,
                                 const struct mpcal_can_config *cfg, uint32_t seq, uint8_t st,
                                 const int32_t v[3], int32_t upb, bool present, uint8_t cal)
{
	bool sat = false;
	frame_init(f, base, cfg, 8, seq, st);
	put_triplet(f, MPCAL_CAN_AT_XYZ, v, upb, present, &sat);
	f->data[MPCAL_CAN_AT_STATUS] = (uint8_t)(st | (sat ? MPCAL_CAN_ST_SAT : 0u) | cal);
}

size_t mpcal_can_pack_sample(const struct mpcal_sample *s, const struct mpcal_can_config *cfg,
                             struct mpcal_can_frame *out, size_t max)
{
	if (!s || !out || config_check(cfg) != 0)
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
	const uint8_t st = status_of(s);
	const uint32_t seq = s->seq;
	size_t n = 0;
	if (timeref)
		n += mpcal_can_pack_timeref(seq, s->t_ns, st, cfg, out, max);
	if (temp) {
		frame_init(&out[n], MPCAL_CAN_ID_TEMP, cfg, 8, seq, st);
		put_temps(&out[n++], MPCAL_CAN_AT_XYZ, s);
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
	if (!h || !out || config_check(cfg) != 0)
		return 0;
	if (page < MPCAL_CAN_HP_MISSED || page >= MPCAL_CAN_HP_COUNT)
		return 0;
	status &= (uint8_t) ~(MPCAL_CAN_ST_SAT | MPCAL_CAN_ST_CAL);
	frame_init(out, MPCAL_CAN_ID_HEALTH, cfg, 8, seq, status);
	out->data[MPCAL_CAN_AT_HP_PAGE] = (uint8_t)page;
	size_t i;
	for (const size_t end = mpcal_can_health_page_fields(page, &i); i < end; i++) {
		const struct mpcal_can_health_field *hf = &mpcal_can_health_fields[i];
		const uint8_t *member = (const uint8_t *)h + hf->member;
		uint8_t *p = &out->data[MPCAL_CAN_AT_HP_FIELDS + hf->at];
		if (hf->bytes == 4) {
			uint32_t v;
			memcpy(&v, member, sizeof v);
			mpcal_put_le32(p, v);
		} else if (hf->bytes == 2) {
			uint16_t v;
			memcpy(&v, member, sizeof v);
			mpcal_put_le16(p, v);
		} else {
			*p = *member;
		}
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
