// Datasheet conformance of the emulator, the device as a whole: fault windows, SPI path against the
// physics path, determinism, the bus interface; one or more tests per rule. [DS] is the
// ADIS16350/55 data sheet Rev. B; page and table numbers as in common/datasheet/adis16350.md and
// common/include/mpcal/adis16350_regs.h.
#include "conformance_device.hpp"

#include <cerrno>
#include <cstring>

using namespace emutest;

namespace
{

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
	EXPECT_NEAR(mpcal_raw14(m.read(ADIS_REG_ZACCL_OUT)) * ADIS_ACCEL_G_PER_LSB, 0.97, 0.05);
	m.write8(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE);
	uint64_t edge;
	EXPECT_EQ(adis_emu_drdy_next_edge(e.get(), m.t, &edge), -1);
}

} // namespace
