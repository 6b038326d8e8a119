// Datasheet conformance of the emulator, registers, the SPI read/write protocol and the ND/EA bits
// of the output words; one or more tests per rule. [DS] is the ADIS16350/55 data sheet Rev. B; page
// and table numbers as in common/datasheet/adis16350.md and common/include/mpcal/adis16350_regs.h.
#include "conformance_device.hpp"

#include <cerrno>

using namespace emutest;

namespace
{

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

} // namespace
