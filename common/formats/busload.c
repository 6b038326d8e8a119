/* Bus load of adisd's CAN stream: bits on the wire per frame (classic with
 * can-utils' worst-case stuffing, CAN FD per ISO 11898-1:2015), the traffic of
 * one second of the frames the packer really produces, and the rows of the
 * table in README.md ("Bus load"), which mpcal-can-busload prints and a test
 * compares with the README. */
#include <stdio.h>
#include <string.h>

#include "mpcal/can_layout.h"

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

/* The README's rows: stream configurations from the smallest to the largest. */
static const struct {
	const char *name;
	uint8_t mode;
	uint16_t temp_every;
	bool kf;
} table_rows[] = {
    {"classic: ACCEL+GYRO", MPCAL_CAN_CLASSIC, 0, false},
    {"classic: ACCEL+GYRO, TEMP every 20 samples", MPCAL_CAN_CLASSIC, 20, false},
    {"classic default: ACCEL+GYRO+TEMP every sample", MPCAL_CAN_CLASSIC, 1, false},
    {"classic default + KF_ACC/KF_VEL/KF_POS", MPCAL_CAN_CLASSIC, 1, true},
    {"FD: 32-byte FD_SAMPLE (BRS)", MPCAL_CAN_FDMODE, 1, false},
    {"FD: 64-byte FD_SAMPLE with KF (BRS)", MPCAL_CAN_FDMODE, 1, true},
};

size_t mpcal_can_load_table_rows(void)
{
	return sizeof(table_rows) / sizeof(table_rows[0]);
}

/* snprintf that appends at *used and never runs past size. */
static void append(char *buf, size_t size, size_t *used, const char *fmt, double a, double b)
{
	if (*used >= size)
		return;
	int n = snprintf(buf + *used, size - *used, fmt, a, b);
	if (n > 0)
		*used += (size_t)n;
}

int mpcal_can_load_table_row(size_t row, unsigned rate_hz, double health_pages_per_s, char *buf,
                             size_t size)
{
	static const double classic_rates[] = {125e3, 250e3, 500e3, 1e6};
	static const double fd_rates[][2] = {{500e3, 2e6}, {1e6, 5e6}};
	if (row >= mpcal_can_load_table_rows() || size == 0)
		return MPCAL_CAN_E_CONFIG;
	struct mpcal_can_config c;
	mpcal_can_config_default(&c);
	c.mode = table_rows[row].mode;
	c.temp_every = table_rows[row].temp_every;
	c.send_kf = table_rows[row].kf;
	struct mpcal_can_load l;
	int err = mpcal_can_bus_load(&c, rate_hz, health_pages_per_s, table_rows[row].kf, &l);
	if (err != 0)
		return err;
	int n = snprintf(buf, size, "| %s | %.0f |", table_rows[row].name, l.frames_per_s);
	size_t used = n > 0 ? (size_t)n : 0u;
	append(buf, size, &used, " %.1f–%.1f k |",
	       (l.nominal_bits_per_s[0] + l.data_bits_per_s[0]) / 1e3,
	       (l.nominal_bits_per_s[1] + l.data_bits_per_s[1]) / 1e3);
	if (c.mode == MPCAL_CAN_CLASSIC) {
		for (size_t r = 0; r < 4; r++)
			append(buf, size, &used, " %.1f–%.1f %% |",
			       100.0 * mpcal_can_load_fraction(&l, false, classic_rates[r], 0),
			       100.0 * mpcal_can_load_fraction(&l, true, classic_rates[r], 0));
		append(buf, size, &used, " – | – |", 0, 0);
	} else {
		append(buf, size, &used, " – | – | – | – |", 0, 0);
		for (size_t r = 0; r < 2; r++)
			append(buf, size, &used, " %.2f–%.2f %% |",
			       100.0 * mpcal_can_load_fraction(&l, false, fd_rates[r][0],
			                                       fd_rates[r][1]),
			       100.0 * mpcal_can_load_fraction(&l, true, fd_rates[r][0],
			                                       fd_rates[r][1]));
	}
	return 0;
}
