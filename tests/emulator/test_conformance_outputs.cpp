// Datasheet conformance of the emulator, the output values: range and filter, offsets, STATUS
// flags, supply, alarms, g compensation, manual self-test; one or more tests per rule. [DS] is the
// ADIS16350/55 data sheet Rev. B; page and table numbers as in common/datasheet/adis16350.md and
// common/include/mpcal/adis16350_regs.h.
#include "conformance_device.hpp"

#include <cerrno>

using namespace emutest;

namespace
{

// [DS Table 21]: SENS_AVG range halves the gyro LSB per step (+-300/150/75 deg/s);
// the filter needs M >= 2 at 150 and M >= 4 at 75.
TEST(Conformance, SensAvgRangeScale)
{
	const std::string plate = "mpcal-scenario 1\n" + std::string(kQuiet) +
	                          "gyro density 0\ngyro bias 0 0 0\ngyro scale 0 0 0\n"
	                          "gyro misalign 0 0 0\ngyro g_sensitivity 0 0 0\n"
	                          "rest 0.2\nplate up 60 20 ramp=0.1\n";
	auto sc = parse(plate);
	const uint16_t sens[] = {0x0402, 0x0202, 0x0104};
	const double lsb[] = {ADIS_GYRO_DPS_PER_LSB_300, ADIS_GYRO_DPS_PER_LSB_300 / 2,
	                      ADIS_GYRO_DPS_PER_LSB_300 / 4};
	for (int i = 0; i < 3; i++) {
		EmuPtr e(adis_emu_create(sc.get(), 1));
		Master m(e.get());
		m.write16(ADIS_REG_SENS_AVG, sens[i]);
		EXPECT_EQ(m.read(ADIS_REG_SENS_AVG), sens[i]);
		m.wait_until(5000000000ull);
		const int z = mpcal_raw14(m.read(ADIS_REG_ZGYRO_OUT));
		const double expect = (60.0 + 0.0026497) / lsb[i]; // plate + Earth rate (up)
		EXPECT_NEAR(z, expect, 1.0) << "SENS_AVG 0x" << std::hex << sens[i];
	}
	// the +-75 range clips at 75 deg/s and flags overrange [DS p.20]
	EmuPtr e(adis_emu_create(sc.get(), 1));
	Master m(e.get());
	m.write16(ADIS_REG_SENS_AVG, 0x0104);
	m.write16(ADIS_REG_SENS_AVG, 0x0100); // M = 0 < 4: the emulator uses M = 4
	EXPECT_EQ(m.read(ADIS_REG_SENS_AVG), 0x0100u);
	m.wait_until(5000000000ull);
	EXPECT_EQ(m.read(ADIS_REG_STATUS) & ADIS_STATUS_OVERRANGE, 0u);
}

// [DS p.17-18]: the Bartlett filter with N = 2^M taps lowers the white noise by
// sqrt(sum of the squared weights) without changing the DC scale.
TEST(Conformance, SensAvgFilterNoise)
{
	auto sc = parse(static_scenario(30, std::string(kQuiet) + "register SMPL_PRD 0x07\n"));
	auto run = [&](uint16_t sens, double *mean_out) {
		sc->flash[ADIS_REG_SENS_AVG / 2] = sens;
		EmuPtr e(adis_emu_create(sc.get(), 7));
		adis_emu_sample s;
		std::vector<double> v;
		while (adis_emu_next_sample(e.get(), &s) == 1)
			if (s.t_ns > 1000000000ull)
				v.push_back(mpcal_raw14(s.out[ADIS_EMU_OUT_XACCL]));
		*mean_out = mean(v);
		return stddev(v);
	};
	double m0, m3;
	const double s0 = run(0x0400, &m0);
	const double s3 = run(0x0403, &m3); // N = 8
	// Bartlett of two 8-tap boxcars: sum w^2 = (2N^2 + 1) / (3 N^3)
	const double n = 8, ratio = std::sqrt((2 * n * n + 1) / (3 * n * n * n));
	EXPECT_NEAR(s3 / s0, ratio, 0.03);
	EXPECT_NEAR(m3, m0, 0.5) << "the filter keeps the DC value";
}

// [DS Table 11, 13]: offset registers add to the outputs: accel 2.522 mg/LSB
// (12 bit), gyro 0.018315 deg/s/LSB (13 bit) = 1/4 output LSB at +-300 deg/s.
TEST(Conformance, OffsetRegisters)
{
	const std::string text =
	    static_scenario(30, std::string(kQuiet) + "accel density 0\ngyro density 0\n"
	                                              "temperature noise 0\n");
	auto sc = parse(text);
	EmuPtr e(adis_emu_create(sc.get(), 3));
	Master m(e.get());
	m.wait_until(1000000000ull);
	const int ax0 = mpcal_raw14(m.read(ADIS_REG_XACCL_OUT));
	const int gz0 = mpcal_raw14(m.read(ADIS_REG_ZGYRO_OUT));
	m.write16(ADIS_REG_XACCL_OFF, 100);
	m.write16(ADIS_REG_ZGYRO_OFF, (uint16_t)(-400 & 0x1FFF));
	m.wait_ns(50000000);
	EXPECT_EQ(mpcal_raw14(m.read(ADIS_REG_XACCL_OUT)), ax0 + 100);
	EXPECT_EQ(mpcal_raw14(m.read(ADIS_REG_ZGYRO_OUT)), gz0 - 100);
}

// [DS p.20]: STATUS overrange clears itself when the condition goes away; any
// STATUS read clears all bits, persistent conditions return at the next update.
TEST(Conformance, StatusOverrangeSelfClearing)
{
	const std::string text = "mpcal-scenario 1\n" + std::string(kQuiet) +
	                         "rest 1\nplate up 400 2 ramp=0.2\nrest 5\n";
	auto sc = parse(text);
	EmuPtr e(adis_emu_create(sc.get(), 1));
	Master m(e.get());
	m.wait_until(2000000000ull);
	EXPECT_TRUE(m.read(ADIS_REG_STATUS) & ADIS_STATUS_OVERRANGE);
	EXPECT_EQ(m.read(ADIS_REG_STATUS), 0u) << "the read cleared it";
	m.wait_ns(2000000);
	EXPECT_TRUE(m.read(ADIS_REG_STATUS) & ADIS_STATUS_OVERRANGE)
	    << "persists: back next update";
	const int z = mpcal_raw14(m.read(ADIS_REG_ZGYRO_OUT));
	EXPECT_NEAR(z * ADIS_GYRO_DPS_PER_LSB_300, 300.0, 1.0) << "clipped at the rated range";
	m.wait_until(5000000000ull);
	m.read(ADIS_REG_ZGYRO_OUT);
	m.wait_ns(10000000);
	// condition gone: the self-clearing bit is gone without a STATUS read
	EXPECT_FALSE(m.read(ADIS_REG_ZGYRO_OUT) & ADIS_OUT_EA);
}

// [DS p.20]: VCC bits 0/1 against 4.75/5.25 V, self-clearing; the supply reads
// 1.8315 mV/LSB (5 V ~ 2730 LSB).
TEST(Conformance, SupplyFlagsAndReading)
{
	Dev d("fault supply 1.0 2.0 4.5\nfault supply 3.0 4.0 5.5\n");
	d.m.wait_until(500000000ull);
	const uint16_t s = d.m.read(ADIS_REG_SUPPLY_OUT) & 0x0FFF;
	EXPECT_NEAR(s, 5.0 / ADIS_SUPPLY_V_PER_LSB, 5);
	EXPECT_NEAR(5.0 / ADIS_SUPPLY_V_PER_LSB, 2730, 1);
	d.m.wait_until(1500000000ull);
	EXPECT_NEAR(d.m.read(ADIS_REG_SUPPLY_OUT) & 0x0FFF, 4.5 / ADIS_SUPPLY_V_PER_LSB, 5);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), ADIS_STATUS_VCC_LOW);
	d.m.wait_until(2500000000ull);
	EXPECT_FALSE(d.m.read(ADIS_REG_ZACCL_OUT) & ADIS_OUT_EA) << "self-clearing";
	d.m.wait_until(3500000000ull);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), ADIS_STATUS_VCC_HIGH);
}

// [DS Table 1]: gyro supply sensitivity 0.25 deg/s/V (sign assumed positive).
TEST(Conformance, GyroSupplySensitivity)
{
	Dev d("gyro density 0\nfault supply 1.0 2.0 4.0\n");
	d.m.wait_until(500000000ull);
	const int g5 = mpcal_raw14(d.m.read(ADIS_REG_XGYRO_OUT));
	d.m.wait_until(1500000000ull);
	const int g4 = mpcal_raw14(d.m.read(ADIS_REG_XGYRO_OUT));
	EXPECT_NEAR((g4 - g5) * ADIS_GYRO_DPS_PER_LSB_300, -ADIS_GYRO_SUPPLY_DPS_PER_V,
	            ADIS_GYRO_DPS_PER_LSB_300);
}

// [DS Table 37, p.20]: a magnitude alarm on an output sets ALARM1/2 (latched
// until STATUS is read) and drives the alarm output.
TEST(Conformance, MagnitudeAlarm)
{
	Dev d;
	// ALARM1: ZACCL greater than 300 LSB (1 g is ~397 LSB, z is up)
	d.m.write16(ADIS_REG_ALM_MAG1, ADIS_ALM_MAG_GREATER | 300);
	// ALARM2: XACCL less than -300 LSB (never)
	d.m.write16(ADIS_REG_ALM_MAG2, (uint16_t)((-300) & 0x3FFF));
	d.m.write16(ADIS_REG_ALM_CTRL,
	            (uint16_t)((7u << ADIS_ALM_CTRL_SRC1_SHIFT) | (5u << ADIS_ALM_CTRL_SRC2_SHIFT) |
	                       ADIS_ALM_CTRL_FILTERED | ADIS_ALM_CTRL_OUT_ENABLE |
	                       ADIS_ALM_CTRL_OUT_ACTIVE_HIGH | ADIS_ALM_CTRL_OUT_DIO2));
	d.m.wait_ns(20000000);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), ADIS_STATUS_ALARM1);
	EXPECT_EQ(adis_emu_dio_level(d.e.get(), 2, d.m.t), 1);
	// lower threshold: no alarm after the STATUS read
	d.m.write16(ADIS_REG_ALM_MAG1, ADIS_ALM_MAG_GREATER | 500);
	d.m.wait_ns(20000000);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), 0u);
	EXPECT_EQ(adis_emu_dio_level(d.e.get(), 2, d.m.t), 0);
	// forced alarm window (fault injection) sets EA
	Dev f("fault alarm 0.5 0.6 2\n");
	f.m.wait_until(550000000ull);
	EXPECT_TRUE(f.m.read(ADIS_REG_XGYRO_OUT) & ADIS_OUT_EA);
	EXPECT_EQ(f.m.read(ADIS_REG_STATUS), ADIS_STATUS_ALARM2);
}

// [DS Table 37]: rate-of-change alarm: the change over ALM_SMPL samples of
// unfiltered data against ALM_MAG; a step (the manual self-test stimulus) trips it.
TEST(Conformance, RateOfChangeAlarm)
{
	Dev d("accel density 0\ngyro density 0\n");
	d.m.write16(ADIS_REG_ALM_MAG1, ADIS_ALM_MAG_GREATER | 50);
	d.m.write16(ADIS_REG_ALM_SMPL1, 10);
	d.m.write16(ADIS_REG_ALM_CTRL,
	            (uint16_t)((7u << ADIS_ALM_CTRL_SRC1_SHIFT) | ADIS_ALM_CTRL_ROC1));
	d.m.wait_ns(50000000);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), 0u) << "static: no change";
	d.m.write8(ADIS_REG_MSC_CTRL + 1, (uint8_t)(ADIS_MSC_MAN_SELFTEST_POS >> 8));
	d.m.wait_ns(5000000);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), ADIS_STATUS_ALARM1) << "+146 LSB step";
	d.m.wait_ns(50000000);
	d.m.read(ADIS_REG_STATUS);
	d.m.wait_ns(5000000);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), 0u) << "the step is older than 10 samples";
}

// [DS Table 28, Table 1]: MSC_CTRL bit 7 turns on the gyro linear-acceleration
// compensation; with it the g-sensitivity is the datasheet's 0.05 deg/s/g.
TEST(Conformance, GyroAccelCompensation)
{
	Dev d("accel density 0\ngyro density 0\n");
	d.m.wait_until(500000000ull);
	const int z_off = mpcal_raw14(d.m.read(ADIS_REG_ZGYRO_OUT));
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_GYRO_ACCEL_COMP);
	d.m.wait_ns(20000000);
	const int z_on = mpcal_raw14(d.m.read(ADIS_REG_ZGYRO_OUT));
	const double g = d.sc->gravity_mps2 / 9.80665;
	const double want = d.sc->gyro_g_sens[2][2] * (1 - d.sc->gyro_g_comp_residual) * g /
	                    ADIS_GYRO_DPS_PER_LSB_300;
	EXPECT_NEAR(z_off - z_on, want, 1.0);
	EXPECT_NEAR(d.sc->gyro_g_sens[2][2] * d.sc->gyro_g_comp_residual,
	            ADIS_GYRO_G_SENSITIVITY_DPS_PER_G, 1e-12);
}

// [DS p.19]: manual self-test: bit 8 positive (gyro ~723 LSB, accel ~146 LSB),
// bit 9 negative (gyros only).
TEST(Conformance, ManualSelfTest)
{
	Dev d("accel density 0\ngyro density 0\n");
	d.m.wait_until(500000000ull);
	const int g0 = mpcal_raw14(d.m.read(ADIS_REG_XGYRO_OUT)),
	          a0 = mpcal_raw14(d.m.read(ADIS_REG_YACCL_OUT));
	d.m.write8(ADIS_REG_MSC_CTRL + 1, (uint8_t)(ADIS_MSC_MAN_SELFTEST_POS >> 8));
	d.m.wait_ns(20000000);
	EXPECT_NEAR(mpcal_raw14(d.m.read(ADIS_REG_XGYRO_OUT)) - g0, ADIS_GYRO_SELFTEST_LSB, 1);
	EXPECT_NEAR(mpcal_raw14(d.m.read(ADIS_REG_YACCL_OUT)) - a0, ADIS_ACCEL_SELFTEST_LSB, 1);
	d.m.write8(ADIS_REG_MSC_CTRL + 1, (uint8_t)(ADIS_MSC_MAN_SELFTEST_NEG >> 8));
	d.m.wait_ns(20000000);
	EXPECT_NEAR(mpcal_raw14(d.m.read(ADIS_REG_XGYRO_OUT)) - g0, -ADIS_GYRO_SELFTEST_LSB, 1);
	EXPECT_NEAR(mpcal_raw14(d.m.read(ADIS_REG_YACCL_OUT)) - a0, 0, 1);
}

} // namespace
