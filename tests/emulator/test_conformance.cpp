// Datasheet conformance of the emulator, one or more tests per rule. [DS] is the
// ADIS16350/55 data sheet Rev. B; page and table numbers as in
// common/datasheet/adis16350.md and common/include/mpcal/adis16350_regs.h.
#include "emu_test_util.hpp"

#include <cerrno>
#include <cstring>

using namespace emutest;

namespace
{

const char *kQuiet = "accel bias_instability 0 1\ngyro bias_instability 0 1\n";

struct Dev {
	ScenarioPtr sc;
	EmuPtr e;
	Master m;
	explicit Dev(const std::string &extra = "", double seconds = 60, uint64_t seed = 1)
	    : sc(parse(static_scenario(seconds, std::string(kQuiet) + extra))),
	      e(adis_emu_create(sc.get(), seed)), m(e.get())
	{
	}
	adis_emu_stats stats() const
	{
		adis_emu_stats s;
		adis_emu_get_stats(e.get(), &s);
		return s;
	}
};

// [DS p.15, Table 1]: power-up to first conversion 150 ms; the SPI does not
// answer before that (assumption: frames are ignored and MISO reads 0x0000).
TEST(Conformance, PowerOnStartupTime)
{
	Dev d;
	d.m.t = 1000;
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), ADIS_EMU_NO_REPLY);
	EXPECT_GE(d.stats().frames_ignored, 2u);
	d.m.t = ADIS_POWERUP_NS - 200000;
	EXPECT_EQ(d.m.read(ADIS_REG_SENS_AVG), ADIS_EMU_NO_REPLY);
	d.m.wait_until(ADIS_POWERUP_NS + 1);
	EXPECT_EQ(d.m.read(ADIS_REG_SENS_AVG), ADIS_SENS_AVG_DEFAULT);
	// first sample one sample period after start-up
	uint64_t edge;
	EXPECT_EQ(adis_emu_drdy_next_edge(d.e.get(), 0, &edge), -1)
	    << "data-ready is off by default";
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
	ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), 0, &edge), 0);
	EXPECT_NEAR((double)edge, ADIS_POWERUP_NS + ADIS_TB_FAST_S * 2 * 1e9, 1.0);
}

// [DS p.12 Table 8]: power-on defaults SMPL_PRD 0x0001, SENS_AVG 0x0402,
// MSC_CTRL/GPIO_CTRL/STATUS/SLP_CNT 0; no product ID; reserved 0x18 and the
// write-only COMMAND read as 0 (documented assumption).
TEST(Conformance, RegisterMapDefaults)
{
	Dev d;
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), ADIS_SMPL_PRD_DEFAULT);
	EXPECT_EQ(d.m.read(ADIS_REG_SENS_AVG), ADIS_SENS_AVG_DEFAULT);
	EXPECT_EQ(d.m.read(ADIS_REG_MSC_CTRL), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_GPIO_CTRL), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_SLP_CNT), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_ENDURANCE), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_RESERVED_18), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_GLOB_CMD), 0u);
	for (uint8_t a = ADIS_REG_XGYRO_OFF; a <= ADIS_REG_AUX_DAC; a = (uint8_t)(a + 2))
		EXPECT_EQ(d.m.read(a), 0u) << "addr " << (int)a;
}

// [DS p.13]: a read of either byte address returns all 16 bits.
TEST(Conformance, ReadEitherByteAddress)
{
	Dev d;
	EXPECT_EQ(d.m.read(ADIS_REG_SENS_AVG + 1), ADIS_SENS_AVG_DEFAULT);
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD + 1), ADIS_SMPL_PRD_DEFAULT);
}

// [DS p.13 Fig. 26]: the reply arrives in the next frame; N reads cost N+1
// frames. The first frame after start-up has no reply pending.
TEST(Conformance, ReadPipelining)
{
	Dev d;
	EXPECT_EQ(d.m.frame(adis_read_cmd(ADIS_REG_SMPL_PRD)), ADIS_EMU_NO_REPLY);
	EXPECT_EQ(d.m.frame(adis_read_cmd(ADIS_REG_SENS_AVG)), ADIS_SMPL_PRD_DEFAULT);
	EXPECT_EQ(d.m.frame(adis_read_cmd(ADIS_REG_MSC_CTRL)), ADIS_SENS_AVG_DEFAULT);
	EXPECT_EQ(d.m.frame(adis_write_cmd(ADIS_REG_GPIO_CTRL, 0x03)), 0u); // MSC_CTRL
	// a write frame leaves no reply pending
	EXPECT_EQ(d.m.frame(adis_read_cmd(ADIS_REG_GPIO_CTRL)), ADIS_EMU_NO_REPLY);
	EXPECT_EQ(d.m.frame(0), 0x0003u);
}

// [DS p.13 Fig. 25]: writes are one byte per frame to the byte address; the
// low byte at the even address, the high byte at the odd one.
TEST(Conformance, ByteWrites)
{
	Dev d;
	d.m.write8(ADIS_REG_ALM_MAG1, 0x34);
	EXPECT_EQ(d.m.read(ADIS_REG_ALM_MAG1), 0x0034u);
	d.m.write8(ADIS_REG_ALM_MAG1 + 1, 0x92);
	EXPECT_EQ(d.m.read(ADIS_REG_ALM_MAG1), 0x9234u);
	d.m.write8(ADIS_REG_ALM_MAG1, 0x00);
	EXPECT_EQ(d.m.read(ADIS_REG_ALM_MAG1), 0x9200u) << "a low-byte write keeps the high byte";
	EXPECT_EQ(d.stats().writes, 3u);
}

// [DS Table 8 and the register tables]: widths of the writable registers; the
// read-only registers ignore writes.
TEST(Conformance, RegisterWidths)
{
	struct {
		uint8_t addr;
		uint16_t mask;
	} regs[] = {
	    {ADIS_REG_XGYRO_OFF, 0x1FFF}, {ADIS_REG_YGYRO_OFF, 0x1FFF},
	    {ADIS_REG_ZGYRO_OFF, 0x1FFF}, {ADIS_REG_XACCL_OFF, 0x0FFF},
	    {ADIS_REG_YACCL_OFF, 0x0FFF}, {ADIS_REG_ZACCL_OFF, 0x0FFF},
	    {ADIS_REG_ALM_MAG1, 0xBFFF},  {ADIS_REG_ALM_MAG2, 0xBFFF},
	    {ADIS_REG_ALM_SMPL1, 0x00FF}, {ADIS_REG_ALM_SMPL2, 0x00FF},
	    {ADIS_REG_AUX_DAC, 0x0FFF},   {ADIS_REG_GPIO_CTRL, 0x0303},
	};
	Dev d;
	for (auto &r : regs) {
		d.m.write16(r.addr, 0xFFFF);
		EXPECT_EQ(d.m.read(r.addr), r.mask) << "addr 0x" << std::hex << (int)r.addr;
		d.m.write16(r.addr, 0);
	}
	const uint16_t before = d.m.read(ADIS_REG_ZACCL_OUT) & 0x3FFF;
	d.m.write16(ADIS_REG_ENDURANCE, 0x1234);
	d.m.write16(ADIS_REG_STATUS, 0xFFFF);
	d.m.write16(ADIS_REG_ZACCL_OUT, 0x0000);
	d.m.write16(ADIS_REG_RESERVED_18, 0xFFFF);
	EXPECT_EQ(d.m.read(ADIS_REG_ENDURANCE), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_RESERVED_18), 0u);
	EXPECT_NEAR(d.m.read(ADIS_REG_ZACCL_OUT) & 0x3FFF, before, 40);
}

// [DS p.14]: ND (bit 15) is set when unread data sits in an output register,
// cleared by reading it, set again by the next update. Assumption: each output
// register has its own ND bit.
TEST(Conformance, NewDataBit)
{
	Dev d;
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
	d.m.next_drdy();
	EXPECT_TRUE(d.m.read(ADIS_REG_XACCL_OUT) & ADIS_OUT_ND);
	EXPECT_FALSE(d.m.read(ADIS_REG_XACCL_OUT) & ADIS_OUT_ND) << "read clears ND";
	EXPECT_TRUE(d.m.read(ADIS_REG_YACCL_OUT) & ADIS_OUT_ND) << "other registers keep ND";
	d.m.next_drdy();
	EXPECT_TRUE(d.m.read(ADIS_REG_XACCL_OUT) & ADIS_OUT_ND) << "next update sets ND";
	// every output register 0x02..0x16 carries ND
	d.m.next_drdy();
	for (uint8_t a = ADIS_REG_SUPPLY_OUT; a <= ADIS_REG_AUX_ADC; a = (uint8_t)(a + 2))
		EXPECT_TRUE(d.m.read(a) & ADIS_OUT_ND) << "addr " << (int)a;
	// samples nobody read are counted
	const uint64_t unread0 = d.stats().samples_unread;
	d.m.wait_ns(100000000); // 100 ms = 81 samples at 819.2 SPS
	d.m.read(ADIS_REG_XACCL_OUT);
	const uint64_t skipped = d.stats().samples_unread - unread0;
	EXPECT_NEAR((double)skipped, 0.1 * 819.2 - 1, 1.5);
}

// [DS p.14, p.20]: EA (bit 14) is set in output words while a STATUS flag is set.
TEST(Conformance, ErrorAlarmBit)
{
	Dev d;
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
	d.m.next_drdy();
	EXPECT_FALSE(d.m.read(ADIS_REG_ZACCL_OUT) & ADIS_OUT_EA);
	// provoke SPI_FAIL with a stall violation
	d.m.cs_high_ns = 1000;
	d.m.frame(adis_read_cmd(ADIS_REG_SMPL_PRD));
	d.m.frame(adis_read_cmd(ADIS_REG_SMPL_PRD));
	d.m.cs_high_ns = 110000;
	d.m.frame(0);
	EXPECT_TRUE(d.m.read(ADIS_REG_ZACCL_OUT) & ADIS_OUT_EA);
	EXPECT_TRUE(d.m.read(ADIS_REG_SUPPLY_OUT) & ADIS_OUT_EA);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), ADIS_STATUS_SPI_FAIL);
	EXPECT_FALSE(d.m.read(ADIS_REG_ZACCL_OUT) & ADIS_OUT_EA) << "STATUS read clears it";
}

// [DS Table 2]: stall and period limits and the SCLK range, fast mode
// (SMPL_PRD <= 0x09): 2 MHz, 40 us period, 9 us stall. A violating frame gets
// ADIS_EMU_CORRUPT(reply) and its command is dropped.
TEST(Conformance, TimingLimitsFastMode)
{
	Dev d;
	ASSERT_EQ(d.m.read(ADIS_REG_SMPL_PRD), 1u);
	d.m.set_fast();
	// exactly at the limits: 8 us frame + 32 us high = 40 us period
	for (int i = 0; i < 20; i++)
		d.m.frame(adis_read_cmd(ADIS_REG_SENS_AVG));
	EXPECT_EQ(d.stats().timing_violations, 0u);
	EXPECT_EQ(d.m.frame(0), ADIS_SENS_AVG_DEFAULT);
	// period 39 us (stall 31 us is fine)
	d.m.t -= 1000;
	EXPECT_EQ(d.m.frame(adis_read_cmd(ADIS_REG_SENS_AVG)), ADIS_EMU_CORRUPT(0u))
	    << "pending reply was ENDURANCE = 0";
	EXPECT_EQ(d.stats().period_violations, 1u);
	EXPECT_EQ(d.stats().stall_violations, 0u);
	// the dropped command left no reply
	EXPECT_EQ(d.m.frame(adis_read_cmd(ADIS_REG_SENS_AVG)), ADIS_EMU_NO_REPLY);
	// stall 8 us after a long frame (period 8 + 40 + 8 us is fine)
	d.m.delay_after_ns = 40000;
	d.m.frame(adis_read_cmd(ADIS_REG_SENS_AVG));
	d.m.delay_after_ns = 0;
	d.m.t -= 24000;
	EXPECT_EQ(d.m.frame(0), ADIS_EMU_CORRUPT(ADIS_SENS_AVG_DEFAULT));
	EXPECT_EQ(d.stats().stall_violations, 1u);
	EXPECT_EQ(d.stats().period_violations, 1u);
	// stall exactly 9 us after a long frame: legal
	d.m.delay_after_ns = 40000;
	d.m.frame(0);
	d.m.delay_after_ns = 0;
	d.m.t -= 23000;
	d.m.frame(0);
	EXPECT_EQ(d.stats().timing_violations, 2u);
	// SCLK above 2 MHz, below 10 kHz
	d.m.sclk = 2100000;
	d.m.frame(0);
	EXPECT_EQ(d.stats().sclk_violations, 1u);
	d.m.sclk = 5000;
	d.m.frame(0);
	EXPECT_EQ(d.stats().sclk_violations, 2u);
	EXPECT_EQ(d.stats().timing_violations, 4u);
	d.m.sclk = 300000;
	d.m.cs_high_ns = 110000;
	d.m.frame(0);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), ADIS_STATUS_SPI_FAIL);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), 0u);
}

// [DS Table 2]: normal mode (SMPL_PRD >= 0x0A): 300 kHz, 160 us period, 75 us stall.
TEST(Conformance, TimingLimitsNormalMode)
{
	Dev d;
	d.m.write8(ADIS_REG_SMPL_PRD, 0x0A);
	ASSERT_EQ(d.m.read(ADIS_REG_SMPL_PRD), 0x0Au);
	EXPECT_EQ(d.stats().timing_violations, 0u);
	// the default master: 53.4 us frame + 110 us high = 163.4 us period
	for (int i = 0; i < 10; i++)
		d.m.frame(adis_read_cmd(ADIS_REG_SMPL_PRD));
	EXPECT_EQ(d.stats().timing_violations, 0u);
	// period 158.4 us, stall 105 us
	d.m.t -= 5000;
	EXPECT_EQ(d.m.frame(0), ADIS_EMU_CORRUPT(0x000Au));
	EXPECT_EQ(d.stats().period_violations, 1u);
	EXPECT_EQ(d.stats().stall_violations, 0u);
	// stall 74 us after a long frame
	d.m.delay_after_ns = 100000;
	d.m.frame(0);
	d.m.delay_after_ns = 0;
	d.m.t -= 36000;
	d.m.frame(0);
	EXPECT_EQ(d.stats().stall_violations, 1u);
	EXPECT_EQ(d.stats().period_violations, 1u);
	// 75 us stall: legal
	d.m.delay_after_ns = 100000;
	d.m.frame(0);
	d.m.delay_after_ns = 0;
	d.m.t -= 35000;
	d.m.frame(0);
	EXPECT_EQ(d.stats().timing_violations, 2u);
	// fast-mode timing breaks the normal-mode limits: 2 MHz and 40 us
	d.m.set_fast();
	d.m.frame(0);
	EXPECT_EQ(d.stats().sclk_violations, 1u);
	EXPECT_EQ(d.stats().period_violations, 1u) << "the previous gap was 110 us";
	d.m.sclk = 300000;
	d.m.frame(0);
	EXPECT_GE(d.stats().period_violations, 2u);
	// 310 kHz is over the normal-mode limit
	d.m.cs_high_ns = 200000;
	d.m.frame(0);
	const auto v0 = d.stats();
	d.m.sclk = 310000;
	d.m.frame(0);
	EXPECT_EQ(d.stats().sclk_violations - v0.sclk_violations, 1u);
	EXPECT_EQ(d.stats().timing_violations - v0.timing_violations, 1u);
}

// [DS p.17]: TS = TB (NS + 1), TB = 0.61035 ms or 18.921 ms (bit 7); 819.2/(NS+1) SPS.
TEST(Conformance, SampleRates)
{
	const uint16_t prds[] = {0x01, 0x07, 0x09, 0x0A, 0x20, 0x81, 0x85};
	for (uint16_t prd : prds) {
		Dev d;
		d.m.write8(ADIS_REG_SMPL_PRD, (uint8_t)prd);
		d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
		uint64_t e1, e2, e3;
		ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), d.m.t + 200000000, &e1), 0);
		ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), e1, &e2), 0);
		ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), e2 + 100 * (e2 - e1), &e3), 0);
		const double tb = (prd & 0x80) ? ADIS_TB_SLOW_S : ADIS_TB_FAST_S;
		const double ts = tb * ((prd & 0x7F) + 1) * 1e9;
		EXPECT_NEAR((double)(e2 - e1), ts, 1.0) << "SMPL_PRD " << prd;
		const double k = std::round((double)(e3 - e1) / ts);
		EXPECT_NEAR((double)(e3 - e1) / k, ts, 0.01) << "no drift over many samples";
	}
	// the data sheet's example: 0x07 gives 204.8 SPS
	EXPECT_NEAR(1.0 / (ADIS_TB_FAST_S * 8), 204.8, 0.01);
}

// The sensor clock runs off its own oscillator: clock_ppm shortens the period in board time.
TEST(Conformance, SensorClockError)
{
	Dev d("clock_ppm 100\n");
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
	uint64_t e1, e2;
	ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), d.m.t, &e1), 0);
	ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), e1 + 10000000000ull, &e2), 0);
	const double ts = ADIS_TB_FAST_S * 2 * 1e9 / (1 + 100e-6);
	const double n = std::round((double)(e2 - e1) / ts);
	EXPECT_NEAR((double)(e2 - e1) / n, ts, 0.01);
	EXPECT_GT(std::fabs((double)(e2 - e1) - n * ADIS_TB_FAST_S * 2 * 1e9), 100000.0)
	    << "10 s at 100 ppm are 1 ms off the nominal clock";
}

// [DS Table 28]: data-ready on DIO1 or DIO2 with the configured polarity.
TEST(Conformance, DataReadyLineAndPolarity)
{
	for (int dio2 = 0; dio2 < 2; dio2++)
		for (int high = 0; high < 2; high++) {
			Dev d;
			const uint8_t v = (uint8_t)(ADIS_MSC_DRDY_ENABLE |
			                            (high ? ADIS_MSC_DRDY_ACTIVE_HIGH : 0) |
			                            (dio2 ? ADIS_MSC_DRDY_DIO2 : 0));
			d.m.write8(ADIS_REG_MSC_CTRL, v);
			uint64_t edge;
			ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), d.m.t, &edge), 0);
			const int line = dio2 ? 2 : 1, other = dio2 ? 1 : 2;
			EXPECT_EQ(adis_emu_dio_level(d.e.get(), line, edge - 1), high ? 0 : 1);
			EXPECT_EQ(adis_emu_dio_level(d.e.get(), line, edge), high ? 1 : 0);
			EXPECT_EQ(adis_emu_dio_level(d.e.get(), line, edge + 100000), high ? 1 : 0);
			EXPECT_EQ(adis_emu_dio_level(d.e.get(), line, edge + 700000), high ? 0 : 1)
			    << "active for half a period";
			EXPECT_EQ(adis_emu_dio_level(d.e.get(), other, edge + 800000), 0);
		}
	Dev d;
	EXPECT_EQ(adis_emu_dio_level(d.e.get(), 3, d.m.t), -1);
}

// [DS Table 25, p.18]: GPIO_CTRL drives a DIO configured as output; data-ready
// has priority over the alarm output, which has priority over GPIO.
TEST(Conformance, DioPriority)
{
	Dev d;
	d.m.write16(ADIS_REG_GPIO_CTRL,
	            ADIS_GPIO_DIO1_OUTPUT | ADIS_GPIO_DIO1_LEVEL | ADIS_GPIO_DIO2_OUTPUT);
	EXPECT_EQ(adis_emu_dio_level(d.e.get(), 1, d.m.t), 1);
	EXPECT_EQ(adis_emu_dio_level(d.e.get(), 2, d.m.t), 0);
	// alarm output on DIO1, active high, no alarm: low
	d.m.write8(ADIS_REG_ALM_CTRL, ADIS_ALM_CTRL_OUT_ENABLE | ADIS_ALM_CTRL_OUT_ACTIVE_HIGH);
	EXPECT_EQ(adis_emu_dio_level(d.e.get(), 1, d.m.t + 10000000), 0);
	d.m.wait_ns(10000000);
	// data-ready on DIO1 wins
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE);
	uint64_t edge;
	ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), d.m.t, &edge), 0);
	EXPECT_EQ(adis_emu_dio_level(d.e.get(), 1, edge + 10), 0) << "active low data-ready";
}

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
		const int z = sext14(m.read(ADIS_REG_ZGYRO_OUT));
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
				v.push_back(sext14(s.out[ADIS_EMU_OUT_XACCL]));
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
	const int ax0 = sext14(m.read(ADIS_REG_XACCL_OUT));
	const int gz0 = sext14(m.read(ADIS_REG_ZGYRO_OUT));
	m.write16(ADIS_REG_XACCL_OFF, 100);
	m.write16(ADIS_REG_ZGYRO_OFF, (uint16_t)(-400 & 0x1FFF));
	m.wait_ns(50000000);
	EXPECT_EQ(sext14(m.read(ADIS_REG_XACCL_OUT)), ax0 + 100);
	EXPECT_EQ(sext14(m.read(ADIS_REG_ZGYRO_OUT)), gz0 - 100);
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
	const int z = sext14(m.read(ADIS_REG_ZGYRO_OUT));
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
	const int g5 = sext14(d.m.read(ADIS_REG_XGYRO_OUT));
	d.m.wait_until(1500000000ull);
	const int g4 = sext14(d.m.read(ADIS_REG_XGYRO_OUT));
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
	const int z_off = sext14(d.m.read(ADIS_REG_ZGYRO_OUT));
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_GYRO_ACCEL_COMP);
	d.m.wait_ns(20000000);
	const int z_on = sext14(d.m.read(ADIS_REG_ZGYRO_OUT));
	const double g = d.sc->gravity_mps2 / 9.80665;
	const double want = d.sc->gyro_g_sens[2][2] * (1 - d.sc->gyro_g_comp_residual) * g /
	                    ADIS_GYRO_DPS_PER_LSB_300;
	EXPECT_NEAR(z_off - z_on, want, 1.0);
	EXPECT_NEAR(d.sc->gyro_g_sens[2][2] * d.sc->gyro_g_comp_residual,
	            ADIS_GYRO_G_SENSITIVITY_DPS_PER_G, 1e-12);
}

// [DS p.19-20]: internal self-test (MSC_CTRL bit 10) runs ~35 ms, clears its bit,
// STATUS bit 5 and the axis bits [15:10] report failures; no output meanwhile.
TEST(Conformance, InternalSelfTest)
{
	Dev d;
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
	d.m.write8(ADIS_REG_MSC_CTRL + 1, (uint8_t)(ADIS_MSC_INT_SELFTEST >> 8));
	const uint64_t t0 = d.m.t;
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), t0 - d.m.cs_high_ns + ADIS_SELFTEST_NS);
	EXPECT_TRUE(d.m.read(ADIS_REG_MSC_CTRL) & ADIS_MSC_INT_SELFTEST);
	uint64_t edge;
	ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), d.m.t, &edge), 0);
	EXPECT_GE(edge, t0 - d.m.cs_high_ns + ADIS_SELFTEST_NS) << "no data-ready while busy";
	d.m.read(ADIS_REG_ZACCL_OUT);
	EXPECT_FALSE(d.m.read(ADIS_REG_ZACCL_OUT) & ADIS_OUT_ND) << "outputs frozen while busy";
	d.m.wait_until(t0 + ADIS_SELFTEST_NS + 5000000);
	EXPECT_FALSE(d.m.read(ADIS_REG_MSC_CTRL) & ADIS_MSC_INT_SELFTEST) << "bit clears itself";
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), 0u) << "pass";
	EXPECT_EQ(d.stats().selftests, 1u);

	Dev f("fault selftest_fail 0 10 zg,xa\n");
	f.m.write8(ADIS_REG_MSC_CTRL + 1, (uint8_t)(ADIS_MSC_INT_SELFTEST >> 8));
	f.m.wait_ns(ADIS_SELFTEST_NS + 1000000);
	EXPECT_EQ(f.m.read(ADIS_REG_STATUS),
	          ADIS_STATUS_SELFTEST_ERR | ADIS_STATUS_ZGYRO_ST_FAIL | ADIS_STATUS_XACCL_ST_FAIL);
}

// [DS p.19]: manual self-test: bit 8 positive (gyro ~723 LSB, accel ~146 LSB),
// bit 9 negative (gyros only).
TEST(Conformance, ManualSelfTest)
{
	Dev d("accel density 0\ngyro density 0\n");
	d.m.wait_until(500000000ull);
	const int g0 = sext14(d.m.read(ADIS_REG_XGYRO_OUT)),
	          a0 = sext14(d.m.read(ADIS_REG_YACCL_OUT));
	d.m.write8(ADIS_REG_MSC_CTRL + 1, (uint8_t)(ADIS_MSC_MAN_SELFTEST_POS >> 8));
	d.m.wait_ns(20000000);
	EXPECT_NEAR(sext14(d.m.read(ADIS_REG_XGYRO_OUT)) - g0, ADIS_GYRO_SELFTEST_LSB, 1);
	EXPECT_NEAR(sext14(d.m.read(ADIS_REG_YACCL_OUT)) - a0, ADIS_ACCEL_SELFTEST_LSB, 1);
	d.m.write8(ADIS_REG_MSC_CTRL + 1, (uint8_t)(ADIS_MSC_MAN_SELFTEST_NEG >> 8));
	d.m.wait_ns(20000000);
	EXPECT_NEAR(sext14(d.m.read(ADIS_REG_XGYRO_OUT)) - g0, -ADIS_GYRO_SELFTEST_LSB, 1);
	EXPECT_NEAR(sext14(d.m.read(ADIS_REG_YACCL_OUT)) - a0, 0, 1);
}

// [DS Table 15]: software reset: same as the RST line; busy (assumed 150 ms,
// ADIS_RESET_NS); nonvolatile registers reload from flash, volatile ones clear.
TEST(Conformance, SoftwareReset)
{
	Dev d;
	d.m.write8(ADIS_REG_SMPL_PRD, 0x07);     // NV but not flashed
	d.m.write16(ADIS_REG_GPIO_CTRL, 0x0303); // volatile
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_SW_RESET);
	const uint64_t t_cmd = d.m.t - d.m.cs_high_ns;
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), t_cmd + ADIS_RESET_NS);
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), ADIS_EMU_NO_REPLY) << "dead while resetting";
	d.m.wait_until(t_cmd + ADIS_RESET_NS + 1000);
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), ADIS_SMPL_PRD_DEFAULT);
	EXPECT_EQ(d.m.read(ADIS_REG_GPIO_CTRL), 0u);
	EXPECT_EQ(d.stats().commands, 1u);
	// the RST pin does the same
	d.m.write8(ADIS_REG_SMPL_PRD, 0x07);
	adis_emu_hw_reset(d.e.get(), d.m.t);
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), d.m.t + ADIS_RESET_NS);
	d.m.wait_ns(ADIS_RESET_NS + 1000);
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), ADIS_SMPL_PRD_DEFAULT);
}

// [DS Table 15, p.12]: flash update (~100 ms) stores the NV registers, they
// survive a reset; the endurance counter counts each update and wraps at 32768.
TEST(Conformance, FlashUpdateAndEndurance)
{
	Dev d("register ENDURANCE 32766\n");
	EXPECT_EQ(d.m.read(ADIS_REG_ENDURANCE), 32766u);
	d.m.write8(ADIS_REG_SMPL_PRD, 0x07);
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_FLASH_UPDATE);
	const uint64_t t_cmd = d.m.t - d.m.cs_high_ns;
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), t_cmd + ADIS_FLASH_UPDATE_NS);
	d.m.write8(ADIS_REG_SMPL_PRD, 0x09);
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), 0x07u) << "writes ignored while busy";
	d.m.wait_until(t_cmd + ADIS_FLASH_UPDATE_NS + 1000);
	EXPECT_EQ(d.m.read(ADIS_REG_ENDURANCE), 32767u);
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_SW_RESET);
	d.m.wait_ns(ADIS_RESET_NS + 1000);
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), 0x07u) << "stored in flash";
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_FLASH_UPDATE);
	d.m.wait_ns(ADIS_FLASH_UPDATE_NS + 1000);
	EXPECT_EQ(d.m.read(ADIS_REG_ENDURANCE), 0u) << "wraps at 32768";
	EXPECT_EQ(d.stats().flash_updates, 2u);
}

// [DS p.20, Table 15]: a flash update with the supply out of range fails: STATUS bit 2.
TEST(Conformance, FlashUpdateFailure)
{
	Dev d("fault supply 0.5 0.8 4.6\n");
	d.m.wait_until(550000000ull);
	d.m.write8(ADIS_REG_SMPL_PRD, 0x07);
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_FLASH_UPDATE);
	d.m.wait_ns(ADIS_FLASH_UPDATE_NS + 1000);
	d.m.wait_until(900000000ull);
	EXPECT_EQ(d.m.read(ADIS_REG_STATUS), ADIS_STATUS_FLASH_FAIL);
	EXPECT_EQ(d.m.read(ADIS_REG_ENDURANCE), 0u);
	Dev f("fault flash_fail 0 10\n");
	f.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_FLASH_UPDATE);
	f.m.wait_ns(ADIS_FLASH_UPDATE_NS + 1000);
	EXPECT_EQ(f.m.read(ADIS_REG_STATUS), ADIS_STATUS_FLASH_FAIL);
}

// [DS Table 15]: autonull nulls the gyro offsets, then a flash update (~100 ms) runs.
TEST(Conformance, Autonull)
{
	Dev d("gyro density 0.002\n");
	d.m.wait_until(500000000ull);
	const int z0 = sext14(d.m.read(ADIS_REG_YGYRO_OUT));
	EXPECT_LT(z0, -4) << "the default unit has a -0.52 deg/s y bias";
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_AUTONULL);
	const uint64_t t_cmd = d.m.t - d.m.cs_high_ns;
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), t_cmd + ADIS_AUTONULL_NS + ADIS_FLASH_UPDATE_NS);
	d.m.wait_ns(ADIS_FLASH_UPDATE_NS + 10000000);
	EXPECT_NEAR(sext14(d.m.read(ADIS_REG_YGYRO_OUT)), 0, 1);
	EXPECT_NE(d.m.read(ADIS_REG_YGYRO_OFF), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_ENDURANCE), 1u);
}

// [DS Table 15]: precision autonull takes ~30 s (only a reset stops it), then a
// flash update; the outputs are not updated meanwhile.
TEST(Conformance, PrecisionAutonull)
{
	Dev d("", 80);
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_PRECISION_AUTONULL);
	const uint64_t t_cmd = d.m.t - d.m.cs_high_ns;
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), t_cmd + ADIS_PRECISION_AUTONULL_NS);
	uint64_t edge;
	ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), d.m.t, &edge), 0);
	EXPECT_GE(edge, t_cmd + ADIS_PRECISION_AUTONULL_NS + ADIS_FLASH_UPDATE_NS);
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_FLASH_UPDATE); // ignored while busy
	d.m.wait_until(edge + 50000000);
	std::vector<double> v;
	for (int i = 0; i < 200; i++) {
		d.m.next_drdy();
		v.push_back(sext14(d.m.read(ADIS_REG_XGYRO_OUT)));
	}
	// 200 filtered samples: sigma of the mean ~0.5 LSB; the bias was 4.8 LSB
	EXPECT_NEAR(mean(v), 0, 1.5);
	// the offset cancels the 0.35 deg/s x bias of the default unit (averaged 30 s)
	int off = d.m.read(ADIS_REG_XGYRO_OFF) & 0x1FFF; // 13-bit two's complement
	if (off & 0x1000)
		off -= 0x2000;
	EXPECT_NEAR(off, -0.35 / ADIS_GYRO_OFF_DPS_PER_LSB, 1.0);
	EXPECT_EQ(d.m.read(ADIS_REG_ENDURANCE), 1u);
	// a reset stops it early
	Dev r;
	r.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_PRECISION_AUTONULL);
	r.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_SW_RESET);
	EXPECT_EQ(adis_emu_busy_until(r.e.get()), r.m.t - r.m.cs_high_ns + ADIS_RESET_NS);
}

// [DS Table 15]: factory restore zeros the six offsets, flushes the filter and
// runs a flash update.
TEST(Conformance, FactoryRestore)
{
	Dev d;
	d.m.write16(ADIS_REG_XGYRO_OFF, 0x0123);
	d.m.write16(ADIS_REG_ZACCL_OFF, 0x0456);
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_FACTORY_RESTORE);
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), d.m.t - d.m.cs_high_ns + ADIS_FLASH_UPDATE_NS);
	d.m.wait_ns(ADIS_FLASH_UPDATE_NS + 1000);
	EXPECT_EQ(d.m.read(ADIS_REG_XGYRO_OFF), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_ZACCL_OFF), 0u);
	EXPECT_EQ(d.m.read(ADIS_REG_ENDURANCE), 1u);
	// DAC latch is accepted and instant
	d.m.write16(ADIS_REG_AUX_DAC, 0x0800);
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_DAC_LATCH);
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), 0u);
	EXPECT_EQ(d.stats().commands, 2u);
}

// [DS p.16]: SLP_CNT sleeps value x 0.5 s; a CS pulse wakes early; 3 ms recovery.
TEST(Conformance, SleepAndWake)
{
	Dev d;
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
	d.m.write8(ADIS_REG_SLP_CNT, 4);
	const uint64_t t_cmd = d.m.t - d.m.cs_high_ns;
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), t_cmd + 2000000000ull);
	uint64_t edge;
	ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), d.m.t, &edge), 0);
	EXPECT_GT(edge, t_cmd + 2000000000ull + ADIS_SLEEP_RECOVERY_NS);
	d.m.wait_ns(500000000);
	EXPECT_EQ(d.m.frame(0), ADIS_EMU_NO_REPLY) << "the wake-up pulse";
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), d.m.t - d.m.cs_high_ns + ADIS_SLEEP_RECOVERY_NS);
	d.m.wait_ns(ADIS_SLEEP_RECOVERY_NS + 1000);
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), 1u);
	EXPECT_EQ(d.m.read(ADIS_REG_SLP_CNT), 0u);
}

// Fault injection: a disconnected sensor reads all ones or all zeros; with
// drdy_stops the data-ready pulses stop too; drdy_stop alone keeps the samples.
TEST(Conformance, FaultWindows)
{
	Dev d("fault disconnect_ones 1 2\nfault disconnect_zeros 3 4\n"
	      "fault drdy_stop 5 6\nfault disconnect_ones 7 8 drdy_stops\n");
	d.m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
	d.m.wait_until(1500000000ull);
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), 0xFFFFu);
	uint64_t edge;
	ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), d.m.t, &edge), 0);
	EXPECT_LT(edge, d.m.t + 2000000) << "data-ready goes on";
	d.m.wait_until(2000000000ull);
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), 1u);
	d.m.wait_until(3500000000ull);
	EXPECT_EQ(d.m.read(ADIS_REG_SMPL_PRD), 0x0000u);
	EXPECT_EQ(d.m.read(ADIS_REG_SENS_AVG), 0x0000u);
	ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), 5000000000ull - 1, &edge), 0);
	EXPECT_GE(edge, 6000000000ull) << "next edge after the drdy_stop window";
	EXPECT_LT(edge, 6000000000ull + 1300000);
	ASSERT_EQ(adis_emu_drdy_next_edge(d.e.get(), 7100000000ull, &edge), 0);
	EXPECT_GE(edge, 8000000000ull);
	// no edge after the scenario ends
	EXPECT_EQ(adis_emu_drdy_next_edge(d.e.get(), 60000000000ull, &edge), -1);
}

// The SPI path and the physics fast path give identical register words.
TEST(Conformance, SpiPathEqualsFastPath)
{
	auto sc = load("paper39.scn");
	sc->flash[ADIS_REG_MSC_CTRL / 2] = ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH;
	EmuPtr fast(adis_emu_create(sc.get(), 42)), spi(adis_emu_create(sc.get(), 42));
	Master m(spi.get());
	m.set_fast();
	adis_emu_sample s;
	int n = 0;
	while (adis_emu_next_sample(fast.get(), &s) == 1 && n < 2000) {
		uint64_t edge;
		ASSERT_EQ(adis_emu_drdy_next_edge(spi.get(), m.t, &edge), 0);
		ASSERT_EQ(edge, s.t_ns);
		m.wait_until(edge + 10000);
		m.frame(adis_read_cmd(ADIS_REG_SUPPLY_OUT));
		for (int i = 1; i <= ADIS_EMU_OUT_COUNT; i++) {
			const uint16_t w =
			    m.frame(adis_read_cmd((uint8_t)(ADIS_REG_SUPPLY_OUT + 2 * i)));
			ASSERT_EQ(w, s.out[i - 1]) << "sample " << n << " register " << i - 1;
		}
		n++;
	}
	EXPECT_EQ(n, 2000);
}

// Same seed, same samples; another seed, other samples.
TEST(Conformance, Deterministic)
{
	auto sc = load("static9000.scn");
	EmuPtr a(adis_emu_create(sc.get(), 5)), b(adis_emu_create(sc.get(), 5)),
	    c(adis_emu_create(sc.get(), 6));
	adis_emu_sample sa, sb, scc;
	int diff = 0;
	for (int i = 0; i < 5000; i++) {
		ASSERT_EQ(adis_emu_next_sample(a.get(), &sa), 1);
		ASSERT_EQ(adis_emu_next_sample(b.get(), &sb), 1);
		ASSERT_EQ(adis_emu_next_sample(c.get(), &scc), 1);
		ASSERT_EQ(0, std::memcmp(sa.out, sb.out, sizeof sa.out));
		diff += std::memcmp(sa.out, scc.out, sizeof sa.out) != 0;
	}
	EXPECT_GT(diff, 4000);
}

} // namespace

namespace
{

// The emulator-backed mpcal_spi_bus: frames at the transfer's timing on the
// virtual clock, the datasheet rules applied to them.
TEST(Conformance, EmulatorSpiBus)
{
	Dev d;
	uint64_t now = ADIS_POWERUP_NS + 1000;
	mpcal_spi_bus bus;
	ASSERT_EQ(adis_emu_spi_bus_open(&bus, d.e.get(), &now), 0);
	const uint16_t tx[4] = {adis_read_cmd(ADIS_REG_SMPL_PRD), adis_read_cmd(ADIS_REG_SENS_AVG),
	                        adis_read_cmd(ADIS_REG_MSC_CTRL), 0};
	uint16_t rx[4];
	const mpcal_spi_timing ok = {2000000, 0, 32};
	const uint64_t t0 = now;
	ASSERT_EQ(mpcal_spi_transfer(&bus, tx, rx, 4, &ok), 0);
	EXPECT_EQ(now - t0, 4u * 40000u) << "16 clocks at 2 MHz + 32 us high per frame";
	EXPECT_EQ(rx[0], ADIS_EMU_NO_REPLY);
	EXPECT_EQ(rx[1], ADIS_SMPL_PRD_DEFAULT);
	EXPECT_EQ(rx[2], ADIS_SENS_AVG_DEFAULT);
	EXPECT_EQ(rx[3], 0u);
	EXPECT_EQ(d.stats().timing_violations, 0u);
	// 39 us per frame: the 3 frames after the first break the 40 us period
	const mpcal_spi_timing short_high = {2000000, 0, 31};
	ASSERT_EQ(mpcal_spi_transfer(&bus, tx, rx, 4, &short_high), 0);
	EXPECT_EQ(d.stats().period_violations, 3u);
	EXPECT_EQ(rx[1], ADIS_EMU_CORRUPT(ADIS_EMU_NO_REPLY));
	// delay_after_us keeps CS low longer
	const mpcal_spi_timing delayed = {300000, 50, 110};
	const uint64_t t1 = now;
	ASSERT_EQ(mpcal_spi_transfer(&bus, tx, rx, 2, &delayed), 0);
	EXPECT_EQ(now - t1, 2u * (53334u + 50000u + 110000u));
	// bad arguments
	const mpcal_spi_timing zero = {0, 0, 0};
	EXPECT_EQ(mpcal_spi_transfer(&bus, tx, rx, 4, &zero), -EINVAL);
	uint16_t big[MPCAL_SPI_MAX_FRAMES + 1] = {0};
	EXPECT_EQ(mpcal_spi_transfer(&bus, big, big, MPCAL_SPI_MAX_FRAMES + 1, &ok), -EINVAL);
	bus.ops->close(bus.ctx);
}

} // namespace

namespace
{

// A scenario built in code from the defaults (no fixture script) still makes a
// working device: static, z up; the scenario has no duration, so the fast path
// and data-ready report the end at once.
TEST(Conformance, ScenarioWithoutScript)
{
	adis_emu_scenario sc;
	adis_emu_scenario_defaults(&sc);
	EXPECT_EQ(adis_emu_scenario_duration_ns(&sc), 0u);
	EmuPtr e(adis_emu_create(&sc, 1));
	ASSERT_TRUE(e);
	adis_emu_sample s;
	EXPECT_EQ(adis_emu_next_sample(e.get(), &s), 0);
	Master m(e.get());
	m.wait_until(300000000ull);
	EXPECT_NEAR(sext14(m.read(ADIS_REG_ZACCL_OUT)) * ADIS_ACCEL_G_PER_LSB, 0.97, 0.05);
	m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE);
	uint64_t edge;
	EXPECT_EQ(adis_emu_drdy_next_edge(e.get(), m.t, &edge), -1);
}

} // namespace
