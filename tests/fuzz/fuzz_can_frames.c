/* libFuzzer target: raw CAN frames into adisd's CAN decoder, without the
 * candump text layer, so that the reassembly, the time references and the
 * period arithmetic are reached directly. Every sample that comes out is
 * checked against the decoder's order promise (can_order_check.h).
 *
 * Input: one byte of setup (bit 0: learn the node id; bits 1-2: nominal period
 * 0 = default, 1 = 5 ms, 2 = the next 8 bytes, little-endian, 3 = 4882812 ns),
 * then frames. A frame is a kind byte: low 4 bits 0..8 name one of adisd's
 * messages for node 1 (ACCEL, GYRO, TEMP, TIMEREF, HEALTH, KF_ACC, KF_VEL,
 * KF_POS, FD_SAMPLE) sent in its proper shape (8 bytes classic; FD 64 bytes if
 * bit 4, else 32), bit 5 a damaged shape (a length byte and a flags byte
 * follow); 9..15 any frame (two id bytes, a length byte and a flags byte
 * follow). The payload bytes come next, zeros past the end of the input.
 * tests/fuzz/make_can_frames_seeds.py writes seeds in this form from candump
 * logs. */
#include <stdint.h>
#include <string.h>

#include "can_order_check.h"
#include "mpcal/can_layout.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static struct mpcal_can_decoder decoder; /* not on the stack */

struct input {
	const uint8_t *p;
	size_t left;
};

static uint8_t next_byte(struct input *in)
{
	if (!in->left)
		return 0;
	in->left--;
	return *in->p++;
}

static const uint32_t kind_ids[] = {
    MPCAL_CAN_ID_ACCEL,   MPCAL_CAN_ID_GYRO,   MPCAL_CAN_ID_TEMP,
    MPCAL_CAN_ID_TIMEREF, MPCAL_CAN_ID_HEALTH, MPCAL_CAN_ID_KF_ACC,
    MPCAL_CAN_ID_KF_VEL,  MPCAL_CAN_ID_KF_POS, MPCAL_CAN_ID_FD_SAMPLE};
#define KINDS (sizeof(kind_ids) / sizeof(kind_ids[0]))

static void read_frame(struct input *in, struct mpcal_can_frame *f)
{
	memset(f, 0, sizeof(*f));
	uint8_t kind = next_byte(in);
	unsigned k = kind & 0x0Fu;
	if (k < KINDS) {
		f->id = kind_ids[k] + 1u;
		bool fd = kind_ids[k] == MPCAL_CAN_ID_FD_SAMPLE;
		f->flags = fd ? MPCAL_CANF_FD : 0;
		f->len = fd ? ((kind & 0x10u) ? MPCAL_CAN_FD_LEN_KF : MPCAL_CAN_FD_LEN) : 8u;
	} else {
		f->id = (((uint32_t)next_byte(in) << 8) | next_byte(in)) & 0x7FFu;
	}
	if (k >= KINDS || (kind & 0x20u)) {
		f->len = (uint8_t)(next_byte(in) % 65u);
		f->flags = (uint8_t)(next_byte(in) & 0x7Fu);
	}
	for (unsigned i = 0; i < f->len; i++)
		f->data[i] = next_byte(in);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
	struct input in = {data, size};
	uint8_t setup = next_byte(&in);
	struct mpcal_can_config cfg;
	mpcal_can_config_default(&cfg);
	if (setup & 1u)
		cfg.node_id = 0;
	uint64_t period = 0;
	switch ((setup >> 1) & 3u) {
	case 1:
		period = 5000000u;
		break;
	case 2:
		for (unsigned i = 0; i < 8; i++)
			period |= (uint64_t)next_byte(&in) << (8 * i);
		break;
	case 3:
		period = 4882812u;
		break;
	default:
		break;
	}
	mpcal_can_decoder_init(&decoder, &cfg, period);
	struct can_order_check check = {0};
	while (in.left) {
		struct mpcal_can_frame f;
		read_frame(&in, &f);
		mpcal_can_decoder_push(&decoder, &f);
		can_order_check_pop_all(&check, &decoder);
	}
	mpcal_can_decoder_flush(&decoder);
	can_order_check_end(&check, &decoder);
	return 0;
}
