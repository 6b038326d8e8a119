// Datasheet conformance of the emulator, start-up, the SPI timing limits, the sample clock,
// data-ready and the DIO lines; one or more tests per rule. [DS] is the ADIS16350/55 data sheet
// Rev. B; page and table numbers as in common/datasheet/adis16350.md and
// common/include/mpcal/adis16350_regs.h.
#include "conformance_device.hpp"

#include <cerrno>

using namespace emutest;

namespace
{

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
	EXPECT_EQ(d.m.frame_after_long_frame(40000, 24000, adis_read_cmd(ADIS_REG_SENS_AVG)),
	          ADIS_EMU_CORRUPT(ADIS_SENS_AVG_DEFAULT));
	EXPECT_EQ(d.stats().stall_violations, 1u);
	EXPECT_EQ(d.stats().period_violations, 1u);
	// stall exactly 9 us after a long frame: legal
	d.m.frame_after_long_frame(40000, 23000);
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
	d.m.frame_after_long_frame(100000, 36000);
	EXPECT_EQ(d.stats().stall_violations, 1u);
	EXPECT_EQ(d.stats().period_violations, 1u);
	// 75 us stall: legal
	d.m.frame_after_long_frame(100000, 35000);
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

} // namespace
