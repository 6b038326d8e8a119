// Datasheet conformance of the emulator, the commands and busy states: internal self-test, reset,
// flash update, autonull, factory restore, sleep; one or more tests per rule. [DS] is the
// ADIS16350/55 data sheet Rev. B; page and table numbers as in common/datasheet/adis16350.md and
// common/include/mpcal/adis16350_regs.h.
#include "conformance_device.hpp"

#include <cerrno>

using namespace emutest;

namespace
{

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
	const int z0 = mpcal_raw14(d.m.read(ADIS_REG_YGYRO_OUT));
	EXPECT_LT(z0, -4) << "the default unit has a -0.52 deg/s y bias";
	d.m.write8(ADIS_REG_GLOB_CMD, ADIS_CMD_AUTONULL);
	const uint64_t t_cmd = d.m.t - d.m.cs_high_ns;
	EXPECT_EQ(adis_emu_busy_until(d.e.get()), t_cmd + ADIS_AUTONULL_NS + ADIS_FLASH_UPDATE_NS);
	d.m.wait_ns(ADIS_FLASH_UPDATE_NS + 10000000);
	EXPECT_NEAR(mpcal_raw14(d.m.read(ADIS_REG_YGYRO_OUT)), 0, 1);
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
		v.push_back(mpcal_raw14(d.m.read(ADIS_REG_XGYRO_OUT)));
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

} // namespace
