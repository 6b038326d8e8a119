/* Per-sample cost of the formats code in adisd's sample loop: packing one
 * sample into CAN frames, formatting them as candump lines, and encoding one
 * recording record. Run under callgrind with two sample counts and divide the
 * difference (see common/formats/README.md, "Cost in the sample loop"):
 *
 *   valgrind --tool=callgrind --callgrind-out-file=/dev/null bench_formats MODE N
 *
 * MODE: none (sample generation only, the baseline) | pack | pack-fd |
 * candump (pack + format every frame) | record | decode (candump, then parse
 * every line and reassemble: the host's candump input; subtract candump). The checksum printed at
 * the end keeps the compiler from removing the work. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mpcal/can_layout.h"
#include "mpcal/candump.h"
#include "mpcal/recording.h"

static struct mpcal_sample make(uint32_t k)
{
	struct mpcal_sample s;
	memset(&s, 0, sizeof(s));
	s.seq = k;
	s.t_ns = 1000000000ull + 5000000ull * k;
	s.present = MPCAL_P_RAW_ALL | MPCAL_P_ACCEL | MPCAL_P_GYRO;
	s.flags = MPCAL_SF_RESAMPLED | MPCAL_SF_ACCEL_CAL | MPCAL_SF_GYRO_CAL;
	for (int i = 0; i < 3; i++) {
		s.accel[i] = (int32_t)((k * 7919u + (unsigned)i * 104729u) % 2000000u) - 1000000;
		s.gyro[i] = (int32_t)((k * 15485863u + (unsigned)i) % 600000000u) - 300000000;
		s.raw[MPCAL_RAW_TEMP_X + i] = (uint16_t)(0x8000u | ((k + (unsigned)i) & 0xFFFu));
	}
	return s;
}

int main(int argc, char **argv)
{
	if (argc != 3) {
		fprintf(stderr, "usage: %s none|pack|pack-fd|candump|record|decode N\n", argv[0]);
		return 2;
	}
	const char *mode = argv[1];
	unsigned long n = strtoul(argv[2], NULL, 10);
	struct mpcal_can_config cfg;
	mpcal_can_config_default(&cfg);
	if (strcmp(mode, "pack-fd") == 0)
		cfg.mode = MPCAL_CAN_FDMODE;
	uint32_t sum = 0;
	static uint8_t recbuf[MPCAL_REC_HEADER_SIZE + 64 * MPCAL_REC_RECORD_SIZE];
	struct mpcal_rec_writer w;
	struct mpcal_rec_header h;
	memset(&h, 0, sizeof(h));
	h.gyro_range_dps = 300;
	h.output_rate_uhz = 200000000u;
	mpcal_rec_writer_init(&w, recbuf, sizeof(recbuf), NULL, NULL);
	mpcal_rec_writer_header(&w, &h);
	static struct mpcal_can_decoder decoder;
	struct mpcal_can_decoder *dec = &decoder;
	mpcal_can_decoder_init(dec, &cfg, 0);
	for (unsigned long k = 0; k < n; k++) {
		struct mpcal_sample s = make((uint32_t)k);
		if (strcmp(mode, "none") == 0) {
			sum += (uint32_t)s.accel[0];
			continue;
		}
		if (strcmp(mode, "record") == 0) {
			if (mpcal_rec_writer_sample(&w, &s) == MPCAL_REC_E_FULL) {
				w.used = MPCAL_REC_HEADER_SIZE; /* drop the bytes: only the encoding
				                                   is timed */
				mpcal_rec_writer_sample(&w, &s);
			}
			sum += recbuf[w.used - 1];
			continue;
		}
		struct mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
		size_t m = mpcal_can_pack_sample(&s, &cfg, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
		for (size_t i = 0; i < m; i++) {
			sum += f[i].data[2];
			if (strcmp(mode, "candump") == 0 || strcmp(mode, "decode") == 0) {
				char line[MPCAL_CANDUMP_LINE_MAX];
				int len = mpcal_candump_format_us(line, sizeof(line),
				                                  s.t_ns / 1000u, "can0", &f[i]);
				sum += (uint32_t)len;
				if (strcmp(mode, "decode") == 0) {
					struct mpcal_candump_record r;
					struct mpcal_candump_error e;
					if (mpcal_candump_parse_line(line, (size_t)len, &r, &e) ==
					    1)
						mpcal_can_decoder_push(dec, &r.frame);
					struct mpcal_sample o;
					while (mpcal_can_decoder_pop(dec, &o, NULL) == 1)
						sum += o.seq;
				}
			}
		}
	}
	printf("%s %lu samples, checksum %u\n", mode, n, sum);
	return 0;
}
