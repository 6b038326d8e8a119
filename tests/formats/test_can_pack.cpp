// CAN packer: frame order and ids, byte layout, scales, rounding, saturation,
// "not available", FD layout, health pages, bus-load bit counts.
#include <gtest/gtest.h>

#include <climits>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "mpcal/adis16350_regs.h"
#include "mpcal/can_layout.h"
#include "util.hpp"

using fmt_test::Lcg;

namespace
{

mpcal_can_config cfg_node(uint8_t node)
{
	mpcal_can_config c;
	mpcal_can_config_default(&c);
	c.node_id = node;
	return c;
}

int16_t le16s(const uint8_t *p)
{
	return static_cast<int16_t>(static_cast<uint16_t>(p[0] | (p[1] << 8)));
}
uint32_t le32(const uint8_t *p)
{
	return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
	       (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}

mpcal_sample plain(uint32_t seq)
{
	mpcal_sample s;
	std::memset(&s, 0, sizeof(s));
	s.seq = seq;
	s.t_ns = 0x0123456789ABCDEFull;
	s.present = MPCAL_P_ACCEL | MPCAL_P_GYRO | MPCAL_P_RAW(MPCAL_RAW_TEMP_X) |
	            MPCAL_P_RAW(MPCAL_RAW_TEMP_Y) | MPCAL_P_RAW(MPCAL_RAW_TEMP_Z);
	return s;
}

} // namespace

TEST(CanScales, IntegerConstantsMatchTheDatasheet)
{
	// sample.h and can_layout.h restate datasheet scales as exact integers;
	// they must be the adis16350_regs.h numbers.
	EXPECT_DOUBLE_EQ(MPCAL_ACCEL_UNITS_PER_LSB, ADIS_ACCEL_G_PER_LSB * MPCAL_ACCEL_UNITS_PER_G);
	EXPECT_DOUBLE_EQ(MPCAL_GYRO_UNITS_PER_LSB_300,
	                 ADIS_GYRO_DPS_PER_LSB_300 * MPCAL_GYRO_UNITS_PER_DPS);
	EXPECT_DOUBLE_EQ(MPCAL_GYRO_UNITS_PER_LSB_150 * 2.0, MPCAL_GYRO_UNITS_PER_LSB_300);
	EXPECT_DOUBLE_EQ(MPCAL_GYRO_UNITS_PER_LSB_75 * 4.0, MPCAL_GYRO_UNITS_PER_LSB_300);
	EXPECT_DOUBLE_EQ(MPCAL_CAN_ACCEL_UNITS_PER_BIT,
	                 MPCAL_CAN_ACCEL_G_PER_BIT * MPCAL_ACCEL_UNITS_PER_G);
	EXPECT_DOUBLE_EQ(MPCAL_CAN_GYRO_UNITS_PER_BIT,
	                 MPCAL_CAN_GYRO_DPS_PER_BIT * MPCAL_GYRO_UNITS_PER_DPS);
	EXPECT_DOUBLE_EQ(MPCAL_CAN_KF_ACC_UNITS_PER_BIT,
	                 MPCAL_CAN_KF_ACC_MPS2_PER_BIT * MPCAL_KF_UNITS_PER_SI);
	EXPECT_DOUBLE_EQ(MPCAL_CAN_KF_VEL_UNITS_PER_BIT,
	                 MPCAL_CAN_KF_VEL_MPS_PER_BIT * MPCAL_KF_UNITS_PER_SI);
	EXPECT_DOUBLE_EQ(MPCAL_CAN_KF_POS_UNITS_PER_BIT,
	                 MPCAL_CAN_KF_POS_M_PER_BIT * MPCAL_KF_UNITS_PER_SI);
	// Wire resolution finer than one sensor LSB at every range (so raw counts
	// can be rebuilt exactly).
	EXPECT_LT(MPCAL_CAN_ACCEL_UNITS_PER_BIT, MPCAL_ACCEL_UNITS_PER_LSB);
	EXPECT_LT(MPCAL_CAN_GYRO_UNITS_PER_BIT, MPCAL_GYRO_UNITS_PER_LSB_75);
	EXPECT_EQ(mpcal_gyro_units_per_lsb(ADIS_SENS_AVG_DEFAULT), MPCAL_GYRO_UNITS_PER_LSB_300);
	EXPECT_EQ(mpcal_gyro_units_per_lsb(0x0102), MPCAL_GYRO_UNITS_PER_LSB_75);
	EXPECT_EQ(mpcal_gyro_units_per_lsb(0x0302), 0);
}

TEST(CanScales, RawWordHelpers)
{
	EXPECT_EQ(mpcal_raw14(0x9FFF), 8191);
	EXPECT_EQ(mpcal_raw14(0xE000), -8192);
	EXPECT_EQ(mpcal_raw14(0x7FFF), -1);
	EXPECT_EQ(mpcal_raw12s(0x87FF), 2047);
	EXPECT_EQ(mpcal_raw12s(0x8800), -2048);
	EXPECT_EQ(mpcal_raw12u(0xCFFF), 4095);
}

TEST(CanConfig, Validation)
{
	mpcal_can_config c = cfg_node(1);
	EXPECT_EQ(mpcal_can_config_check(&c), 0);
	c.node_id = 0;
	EXPECT_EQ(mpcal_can_config_check(&c), MPCAL_CAN_E_CONFIG);
	c.node_id = 64;
	EXPECT_EQ(mpcal_can_config_check(&c), MPCAL_CAN_E_CONFIG);
	c.node_id = 63;
	EXPECT_EQ(mpcal_can_config_check(&c), 0);
	c.timeref_every = 0;
	EXPECT_EQ(mpcal_can_config_check(&c), MPCAL_CAN_E_CONFIG);
	c.timeref_every = 256;
	EXPECT_EQ(mpcal_can_config_check(&c), MPCAL_CAN_E_CONFIG);
	c.timeref_every = 255;
	c.mode = 7;
	EXPECT_EQ(mpcal_can_config_check(&c), MPCAL_CAN_E_CONFIG);
	EXPECT_EQ(mpcal_can_config_check(nullptr), MPCAL_CAN_E_CONFIG);
	EXPECT_STRNE(mpcal_can_strerror(MPCAL_CAN_E_CONFIG),
	             mpcal_can_strerror(MPCAL_CAN_E_LENGTH));

	mpcal_sample s = plain(0);
	mpcal_can_frame out[8];
	EXPECT_EQ(mpcal_can_pack_sample(&s, &c, out, 8), 0u); // invalid config: nothing
}

TEST(CanPack, FrameOrderIdsAndBytes)
{
	mpcal_can_config c = cfg_node(5);
	mpcal_sample s = plain(0x12345550); // seq % 200 == 0 -> time reference first
	ASSERT_EQ(0x12345550u % 200u, 0u);
	s.accel[0] = 1000000; // 1 g -> 2000
	s.accel[1] = -250;    // -0.5 bit -> -1 (half away from zero)
	s.accel[2] = 249;     // -> 0
	s.gyro[0] = 12345678; // 12.345678 deg/s -> 1235
	s.gyro[1] = -5000;    // -> -1
	s.gyro[2] = 0;
	s.raw[MPCAL_RAW_TEMP_X] = fmt_test::word12(0);    // 25.00 C
	s.raw[MPCAL_RAW_TEMP_Y] = fmt_test::word12(100);  // 25 + 14.53 C
	s.raw[MPCAL_RAW_TEMP_Z] = fmt_test::word12(-100); // 25 - 14.53 C
	s.flags = MPCAL_SF_RESAMPLED | MPCAL_SF_EA | MPCAL_SF_ACCEL_CAL;

	mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
	ASSERT_EQ(mpcal_can_pack_sample(&s, &c, f, 4), 0u) << "too small: nothing written";
	size_t n = mpcal_can_pack_sample(&s, &c, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
	ASSERT_EQ(n, 5u);
	const uint32_t ids[] = {0x485, 0x4C5, 0x385, 0x185, 0x285};
	for (size_t i = 0; i < n; i++) {
		EXPECT_EQ(f[i].id, ids[i]) << i;
		EXPECT_EQ(f[i].len, 8) << i;
		EXPECT_EQ(f[i].flags, 0) << i;
		EXPECT_EQ(f[i].data[0], 0x50) << "counter = seq[7:0]";
	}
	const uint8_t st = MPCAL_CAN_ST_RESAMPLED | MPCAL_CAN_ST_EA;
	// TIMEREF: seq[23:8], t[31:0]
	EXPECT_EQ(f[0].data[1], st);
	EXPECT_EQ(f[0].data[2], 0x55);
	EXPECT_EQ(f[0].data[3], 0x34);
	EXPECT_EQ(le32(&f[0].data[4]), 0x89ABCDEFu);
	// EPOCH: page 0, seq[31:24], t[63:32]
	EXPECT_EQ(f[1].data[2], MPCAL_CAN_HP_EPOCH);
	EXPECT_EQ(f[1].data[3], 0x12);
	EXPECT_EQ(le32(&f[1].data[4]), 0x01234567u);
	// TEMP
	EXPECT_EQ(f[2].data[1], st);
	EXPECT_EQ(le16s(&f[2].data[2]), 2500);
	EXPECT_EQ(le16s(&f[2].data[4]), 2500 + 1453);
	EXPECT_EQ(le16s(&f[2].data[6]), 2500 - 1453);
	// ACCEL, calibrated
	EXPECT_EQ(f[3].data[1], st | MPCAL_CAN_ST_CAL);
	EXPECT_EQ(le16s(&f[3].data[2]), 2000);
	EXPECT_EQ(le16s(&f[3].data[4]), -1);
	EXPECT_EQ(le16s(&f[3].data[6]), 0);
	// GYRO, nominal
	EXPECT_EQ(f[4].data[1], st);
	EXPECT_EQ(le16s(&f[4].data[2]), 1235);
	EXPECT_EQ(le16s(&f[4].data[4]), -1);
	EXPECT_EQ(le16s(&f[4].data[6]), 0);

	// Not a time-reference sample, temperature decimated
	c.temp_every = 4;
	s.seq = 0x12345551;
	n = mpcal_can_pack_sample(&s, &c, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
	ASSERT_EQ(n, 2u);
	EXPECT_EQ(f[0].id, 0x185u);
	EXPECT_EQ(f[0].data[0], 0x51);
	s.seq = 0x12345554;
	EXPECT_EQ(mpcal_can_pack_sample(&s, &c, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE), 3u);
	c.temp_every = 0;
	EXPECT_EQ(mpcal_can_pack_sample(&s, &c, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE), 2u);
}

TEST(CanPack, SaturationAndNotAvailable)
{
	mpcal_can_config c = cfg_node(1);
	c.temp_every = 0;
	mpcal_sample s = plain(1);
	mpcal_can_frame f[8];

	struct Case {
		int32_t v;
		int16_t wire;
		bool sat;
	} cases[] = {
	    {32767 * 500, 32767, false},       // exactly the top of the range
	    {32767 * 500 + 249, 32767, false}, // rounds down to the top
	    {32767 * 500 + 250, 32767, true},  // would round to 32768
	    {-32767 * 500 - 249, -32767, false},
	    {-32767 * 500 - 250, -32767, true}, // -32768 is reserved for "n/a"
	    {INT32_MAX, 32767, true},
	    {INT32_MIN, -32767, true},
	};
	for (const Case &k : cases) {
		s.accel[0] = s.accel[1] = s.accel[2] = 0;
		s.accel[1] = k.v;
		ASSERT_EQ(mpcal_can_pack_sample(&s, &c, f, 8), 2u);
		EXPECT_EQ(le16s(&f[0].data[4]), k.wire) << k.v;
		EXPECT_EQ((f[0].data[1] & MPCAL_CAN_ST_SAT) != 0, k.sat) << k.v;
		EXPECT_EQ(f[1].data[1] & MPCAL_CAN_ST_SAT, 0) << "SAT is per frame";
	}
	// Gyro top of range: 327.67 deg/s
	s.accel[1] = 0;
	s.gyro[2] = 400000000; // 400 deg/s
	ASSERT_EQ(mpcal_can_pack_sample(&s, &c, f, 8), 2u);
	EXPECT_EQ(le16s(&f[1].data[6]), 32767);
	EXPECT_NE(f[1].data[1] & MPCAL_CAN_ST_SAT, 0);
	EXPECT_EQ(f[0].data[1] & MPCAL_CAN_ST_SAT, 0);

	// Values not present travel as -32768
	s.present = 0;
	ASSERT_EQ(mpcal_can_pack_sample(&s, &c, f, 8), 2u);
	for (int k = 0; k < 2; k++)
		for (int i = 0; i < 3; i++)
			EXPECT_EQ(le16s(&f[k].data[2 + 2 * i]), -32768);
}

TEST(CanPack, TemperatureIsExactForEveryRawValue)
{
	// One 12-bit LSB is 14.53 wire units, so the wire value identifies the
	// raw count; the decoder's inverse must give it back for all 4096 values.
	mpcal_can_config c = cfg_node(1);
	mpcal_can_decoder *d = new mpcal_can_decoder;
	for (int32_t r = -2048; r <= 2047; r++) {
		mpcal_sample s = plain(static_cast<uint32_t>(r + 2048));
		s.t_ns = 5000000ull * s.seq;
		s.raw[MPCAL_RAW_TEMP_X] = fmt_test::word12(r);
		s.raw[MPCAL_RAW_TEMP_Y] = fmt_test::word12(-r - 1);
		s.raw[MPCAL_RAW_TEMP_Z] = fmt_test::word12(r);
		mpcal_can_frame f[8];
		size_t n = mpcal_can_pack_sample(&s, &c, f, 8);
		if (r == -2048)
			mpcal_can_decoder_init(d, &c, 5000000); // a given period: no waiting
		for (size_t i = 0; i < n; i++)
			ASSERT_EQ(mpcal_can_decoder_push(d, &f[i]), 0);
		mpcal_sample o;
		ASSERT_EQ(mpcal_can_decoder_pop(d, &o, nullptr), 1) << r;
		EXPECT_EQ(o.raw[MPCAL_RAW_TEMP_X], static_cast<uint16_t>(r & 0xFFF)) << r;
		EXPECT_EQ(o.raw[MPCAL_RAW_TEMP_Y], static_cast<uint16_t>((-r - 1) & 0xFFF)) << r;
		EXPECT_EQ(mpcal_raw12s(o.raw[MPCAL_RAW_TEMP_Z]), r);
	}
	delete d;
}

TEST(CanPack, KalmanFrames)
{
	mpcal_can_config c = cfg_node(2);
	c.temp_every = 0;
	c.send_kf = true;
	mpcal_sample s = plain(3);
	s.present |= MPCAL_P_KF_ALL;
	s.flags |= MPCAL_SF_KF_ON | MPCAL_SF_KF_SAT;
	s.kf_acc[0] = 9806650;  // 9.80665 m/s2 -> 9807
	s.kf_vel[1] = -123456;  // -0.123456 m/s -> -1235
	s.kf_pos[2] = 40000000; // 40 m -> saturates at 32.767 m
	mpcal_can_frame f[8];
	size_t n = mpcal_can_pack_sample(&s, &c, f, 8);
	ASSERT_EQ(n, 5u);
	EXPECT_EQ(f[0].id, 0x1C2u);
	EXPECT_EQ(f[1].id, 0x2C2u);
	EXPECT_EQ(f[2].id, 0x3C2u);
	EXPECT_EQ(f[3].id, 0x182u);
	EXPECT_EQ(f[4].id, 0x282u);
	EXPECT_EQ(le16s(&f[0].data[2]), 9807);
	EXPECT_EQ(le16s(&f[1].data[4]), -1235);
	EXPECT_EQ(le16s(&f[2].data[6]), 32767);
	EXPECT_NE(f[2].data[1] & MPCAL_CAN_ST_SAT, 0);
	EXPECT_EQ(f[1].data[1] & MPCAL_CAN_ST_SAT, 0);
	for (size_t i = 0; i < n; i++)
		EXPECT_NE(f[i].data[1] & MPCAL_CAN_ST_KF_SAT, 0);
	// Only what is present is sent
	s.present &= ~MPCAL_P_KF_VEL;
	EXPECT_EQ(mpcal_can_pack_sample(&s, &c, f, 8), 4u);
}

TEST(CanPack, FdLayout)
{
	mpcal_can_config c = cfg_node(1);
	c.mode = MPCAL_CAN_FDMODE;
	mpcal_sample s = plain(0xA1B2C3D4);
	s.t_ns = 0x1122334455667788ull;
	s.accel[2] = -1000000;
	s.gyro[0] = 300000000;
	s.raw[MPCAL_RAW_TEMP_Z] = fmt_test::word12(7);
	s.flags = MPCAL_SF_GYRO_CAL | MPCAL_SF_GAP;
	mpcal_can_frame f[2];
	ASSERT_EQ(mpcal_can_pack_sample(&s, &c, f, 0), 0u);
	ASSERT_EQ(mpcal_can_pack_sample(&s, &c, f, 2), 1u);
	EXPECT_EQ(f[0].id, 0x141u);
	EXPECT_EQ(f[0].len, MPCAL_CAN_FD_LEN);
	EXPECT_EQ(f[0].flags, MPCAL_CANF_FD | MPCAL_CANF_BRS);
	EXPECT_EQ(f[0].data[0], 0xD4);
	EXPECT_EQ(f[0].data[1], MPCAL_CAN_ST_GAP | MPCAL_CAN_ST_CAL);
	EXPECT_EQ(f[0].data[2], 0xC3);
	EXPECT_EQ(f[0].data[3], 0xB2);
	EXPECT_EQ(f[0].data[4], 0xA1);
	EXPECT_EQ(f[0].data[5], MPCAL_CAN_FD_GYRO_CAL);
	EXPECT_EQ(le32(&f[0].data[6]), 0x55667788u);
	EXPECT_EQ(le32(&f[0].data[10]), 0x11223344u);
	EXPECT_EQ(le16s(&f[0].data[18]), -2000);
	EXPECT_EQ(le16s(&f[0].data[20]), 30000);
	EXPECT_EQ(le16s(&f[0].data[30]), 2500 + 102); // 7 * 14.53 = 101.71
	s.present |= MPCAL_P_KF_POS | MPCAL_P_RAW(MPCAL_RAW_SUPPLY);
	s.raw[MPCAL_RAW_SUPPLY] = 0x8AAA;
	s.kf_pos[0] = -1500; // -1.5 mm -> -2 (half away from zero)
	c.fd_brs = false;
	ASSERT_EQ(mpcal_can_pack_sample(&s, &c, f, 1), 1u);
	EXPECT_EQ(f[0].len, MPCAL_CAN_FD_LEN_KF);
	EXPECT_EQ(f[0].flags, MPCAL_CANF_FD);
	EXPECT_EQ(f[0].data[5] & MPCAL_CAN_FD_HAS_KF, MPCAL_CAN_FD_HAS_KF);
	EXPECT_EQ(le16s(&f[0].data[44]), -2);
	EXPECT_EQ(le16s(&f[0].data[32]), -32768) << "KF_ACC not present";
	EXPECT_EQ(f[0].data[50], 0xAA);
	EXPECT_EQ(f[0].data[51], 0x8A);
	EXPECT_EQ(f[0].data[52], 0xFF) << "aux not present";
}

TEST(CanPack, HealthPages)
{
	mpcal_can_config c = cfg_node(9);
	mpcal_can_health h = fmt_test::make_health(
	    {0x01020304, 2, 0xFFFFFFFF, 4, 5, 6, 7, 8, 9, 0x8AAB, 0x0010, 0x0007, 0x0402, 0x06});
	mpcal_can_frame f[16];
	EXPECT_EQ(mpcal_can_pack_health(&h, 77, 0, &c, f, 10), 0u);
	ASSERT_EQ(mpcal_can_pack_health(&h, 77, MPCAL_CAN_ST_EA | MPCAL_CAN_ST_SAT, &c, f, 16),
	          11u);
	for (unsigned i = 0; i < 11; i++) {
		EXPECT_EQ(f[i].id, 0x4C9u);
		EXPECT_EQ(f[i].data[0], 77);
		EXPECT_EQ(f[i].data[1], MPCAL_CAN_ST_EA) << "SAT/CAL never on health frames";
		EXPECT_EQ(f[i].data[2], i + 1);
	}
	EXPECT_EQ(le32(&f[0].data[3]), 0x01020304u);
	EXPECT_EQ(le32(&f[2].data[3]), 0xFFFFFFFFu);
	EXPECT_EQ(le32(&f[8].data[3]), 9u);
	EXPECT_EQ(f[9].data[3], 0xAB);
	EXPECT_EQ(f[9].data[4], 0x8A);
	EXPECT_EQ(f[9].data[5], 0x10);
	EXPECT_EQ(f[10].data[3], 0x07);
	EXPECT_EQ(f[10].data[5], 0x02);
	EXPECT_EQ(f[10].data[6], 0x04);
	EXPECT_EQ(f[10].data[7], 0x06);
	EXPECT_EQ(mpcal_can_pack_health_page(&h, MPCAL_CAN_HP_EPOCH, 0, 0, &c, f), 0u);
	EXPECT_EQ(mpcal_can_pack_health_page(&h, MPCAL_CAN_HP_COUNT, 0, 0, &c, f), 0u);
}

TEST(CanBusLoad, FrameBitCounts)
{
	mpcal_can_frame f;
	std::memset(&f, 0, sizeof(f));
	f.len = 8;
	auto b = mpcal_can_frame_bits(&f, false);
	EXPECT_EQ(b.nominal_bits, 111u); // facts 3.3
	EXPECT_EQ(mpcal_can_frame_bits(&f, true).nominal_bits, 135u);
	f.flags = MPCAL_CANF_EFF;
	EXPECT_EQ(mpcal_can_frame_bits(&f, false).nominal_bits, 131u);
	EXPECT_EQ(mpcal_can_frame_bits(&f, true).nominal_bits, 160u);
	f.flags = 0;
	f.len = 0;
	EXPECT_EQ(mpcal_can_frame_bits(&f, false).nominal_bits, 47u);
	EXPECT_EQ(mpcal_can_frame_bits(&f, true).nominal_bits, 55u);
	// FD, 16 bytes, BRS: 29 arbitration-rate bits; data phase 1+4+128+4+17+6+1
	f.flags = MPCAL_CANF_FD | MPCAL_CANF_BRS;
	f.len = 16;
	b = mpcal_can_frame_bits(&f, false);
	EXPECT_EQ(b.nominal_bits, 29u);
	EXPECT_EQ(b.data_bits, 161u);
	// 500k/2M, 200 frames/s: 2.77 % as in the facts table
	double load = 200.0 * (b.nominal_bits / 500e3 + b.data_bits / 2e6);
	EXPECT_NEAR(load, 0.0277, 0.0002);
	// FD with 32 bytes: CRC-21, 7 fixed stuff bits
	f.len = 32;
	b = mpcal_can_frame_bits(&f, false);
	EXPECT_EQ(b.data_bits, 1u + 4u + 256u + 4u + 21u + 7u + 1u);
	// FD without BRS: everything at the nominal rate
	f.flags = MPCAL_CANF_FD;
	b = mpcal_can_frame_bits(&f, false);
	EXPECT_EQ(b.data_bits, 0u);
	EXPECT_EQ(b.nominal_bits, 29u + 294u);
}

TEST(CanBusLoad, ReadmeTableIsCurrent)
{
	// The README's table, row by row, must be what mpcal-can-busload prints
	// for the current layout.
	std::ifstream in(std::string(MPCAL_SOURCE_DIR) + "/common/formats/README.md");
	ASSERT_TRUE(in.good());
	std::vector<std::string> table;
	std::string line;
	bool inside = false;
	while (std::getline(in, line)) {
		if (line.rfind("| layout | frames/s |", 0) == 0)
			inside = true;
		else if (inside && line.empty())
			break;
		else if (inside && line.rfind("|---", 0) != 0)
			table.push_back(line);
	}
	ASSERT_EQ(table.size(), mpcal_can_load_table_rows());
	for (size_t i = 0; i < table.size(); i++) {
		char want[512];
		ASSERT_EQ(mpcal_can_load_table_row(i, 200, 11.0, want, sizeof(want)), 0);
		EXPECT_EQ(table[i], want);
	}
	char small[8];
	EXPECT_EQ(mpcal_can_load_table_row(0, 200, 11.0, small, sizeof(small)), 0);
	EXPECT_EQ(std::strlen(small), sizeof(small) - 1) << "cut, never past the buffer";
	EXPECT_EQ(mpcal_can_load_table_row(table.size(), 200, 11.0, small, sizeof(small)),
	          MPCAL_CAN_E_CONFIG);
	// The facts' figure for 2 standard frames at 500k (8.9-10.8 %) plus our
	// time reference and health pages.
	mpcal_can_config c = cfg_node(1);
	c.temp_every = 0;
	mpcal_can_load l;
	ASSERT_EQ(mpcal_can_bus_load(&c, 200, 0.0, false, &l), 0);
	EXPECT_NEAR(mpcal_can_load_fraction(&l, false, 500e3, 0), 0.0888 + 2 * 111 / 500e3, 1e-4);
	EXPECT_NEAR(mpcal_can_load_fraction(&l, true, 500e3, 0), 0.108 + 2 * 135 / 500e3, 1e-4);
	c.node_id = 0;
	EXPECT_EQ(mpcal_can_bus_load(&c, 200, 0.0, false, &l), MPCAL_CAN_E_CONFIG);
}
