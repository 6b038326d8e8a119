// The ADIS16350 driver against the emulator, frame level: start-up, presence
// check, self-test, read-back, per-sample ND/EA handling, bus time.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

extern "C" {
#include "adisd/adis.h"
#include "mpcal/adis16350_emu.h"
#include "mpcal/adis16350_regs.h"
#include "mpcal/sample.h"
}

namespace
{

struct Bench {
	adis_emu_scenario *sc = nullptr;
	adis_emu *emu = nullptr;
	adisd_vclock v{0};
	adisd_clock clk;
	mpcal_spi_bus bus;
	adis_dev dev;
	adis_config cfg;
	explicit Bench(const std::string &faults = "")
	{
		std::string text =
		    "mpcal-scenario 1\nname t\nsite 39.36 200\nregister SMPL_PRD 0x07\n" + faults +
		    "rest 20 label=static\n";
		char err[300];
		EXPECT_EQ(adis_emu_scenario_parse(text.c_str(), &sc, err, sizeof(err)), 0) << err;
		emu = adis_emu_create(sc, 7);
		adisd_clock_virtual(&clk, &v);
		EXPECT_EQ(adis_emu_spi_bus_open(&bus, emu, (uint64_t *)&v.t_ns), 0);
		adis_config_defaults(&cfg);
	}
	void init()
	{
		adis_init(&dev, bus, &clk, &cfg);
	}
	// Initialises the driver and starts the unit.
	adis_start_result start()
	{
		init();
		adis_startup_info info;
		return adis_start(&dev, &info);
	}
	// Reads the sample of the next data-ready edge.
	adis_read_result read_at_edge(adis_raw *raw)
	{
		to_edge();
		int e = 0;
		return adis_read_sample(&dev, raw, &e);
	}
	~Bench()
	{
		bus.ops->close(bus.ctx);
		adis_emu_destroy(emu);
		adis_emu_scenario_free(sc);
	}
	// Advance to the next data-ready edge.
	void to_edge()
	{
		uint64_t e;
		ASSERT_EQ(adis_emu_drdy_next_edge(emu, (uint64_t)v.t_ns, &e), 0);
		v.t_ns = (int64_t)e;
	}
};

TEST(Driver, TimingMeetsTheFastModeLimitsExactly)
{
	mpcal_spi_timing t;
	adis_timing_for(2000000, ADIS_FAST_TDATARATE_NS, 10, &t);
	EXPECT_EQ(t.delay_after_us, 22u); // 8 us of clocks + 22 + 10 = 40 us period
	adis_timing_for(300000, ADIS_NORMAL_TDATARATE_NS, 75, &t);
	EXPECT_GE(54u + t.delay_after_us + t.cs_high_us, 160u);
	EXPECT_EQ(adis_sample_period_ns(0x07), 4882800); // 8 x 0.61035 ms
	EXPECT_TRUE(adis_smpl_prd_is_fast(0x09));
	EXPECT_FALSE(adis_smpl_prd_is_fast(0x0A));
	EXPECT_FALSE(adis_smpl_prd_is_fast(0x81));
}

TEST(Driver, StartsConfiguresAndReadsBack)
{
	Bench b;
	b.cfg.filter_m = 3;
	b.cfg.range = ADIS_SENS_RANGE_150;
	b.init();
	adis_startup_info info;
	ASSERT_EQ(adis_start(&b.dev, &info), ADIS_START_OK)
	    << adis_start_result_str(adis_start(&b.dev, &info));
	EXPECT_EQ(info.readback[0], 0x0007);
	EXPECT_EQ(info.readback[1], 0x0203);
	EXPECT_EQ(info.readback[2], ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH);
	EXPECT_NEAR(info.supply_raw * ADIS_SUPPLY_V_PER_LSB, 5.0, 0.05);
	EXPECT_EQ(adis_emu_peek_reg(b.emu, ADIS_REG_AUX_DAC), 0); // presence pattern restored
	adis_emu_stats st;
	adis_emu_get_stats(b.emu, &st);
	EXPECT_EQ(st.timing_violations, 0u);
	EXPECT_EQ(st.selftests, 1u);
}

TEST(Driver, SampleReadIsElevenFramesAtTheDatasheetMinimum)
{
	Bench b;
	ASSERT_EQ(b.start(), ADIS_START_OK);
	for (int i = 0; i < 50; i++) {
		b.to_edge();
		int64_t t0 = b.v.t_ns;
		adis_raw raw;
		int e = 0;
		ASSERT_EQ(adis_read_sample(&b.dev, &raw, &e), ADIS_READ_OK);
		// (N+1) frames at the 40 us fast-mode period
		EXPECT_EQ(b.v.t_ns - t0, (int64_t)ADIS_SAMPLE_FRAMES * ADIS_FAST_TDATARATE_NS);
		EXPECT_FALSE(raw.ea);
		for (int c = 0; c < ADIS_NCH; c++)
			EXPECT_TRUE(raw.word[c] & ADIS_OUT_ND);
		// a static unit: about 1 g on some axis
		double g2 = 0;
		for (int a = 0; a < 3; a++) {
			double g = mpcal_raw14(raw.word[ADIS_CH_XACCL + a]) * ADIS_ACCEL_G_PER_LSB;
			g2 += g * g;
		}
		EXPECT_NEAR(std::sqrt(g2), 1.0, 0.1);
	}
	adis_emu_stats st;
	adis_emu_get_stats(b.emu, &st);
	EXPECT_EQ(st.timing_violations, 0u);
}

TEST(Driver, SecondReadOfTheSameSampleIsStale)
{
	Bench b;
	ASSERT_EQ(b.start(), ADIS_START_OK);
	adis_raw raw;
	ASSERT_EQ(b.read_at_edge(&raw), ADIS_READ_OK);
	int e = 0;
	EXPECT_EQ(adis_read_sample(&b.dev, &raw, &e), ADIS_READ_STALE);
}

TEST(Driver, ReadAcrossASampleUpdateIsTorn)
{
	Bench b;
	ASSERT_EQ(b.start(), ADIS_START_OK);
	adis_raw raw;
	ASSERT_EQ(b.read_at_edge(&raw), ADIS_READ_OK);
	uint64_t next;
	ASSERT_EQ(adis_emu_drdy_next_edge(b.emu, (uint64_t)b.v.t_ns, &next), 0);
	b.v.t_ns = (int64_t)next - 200000; // the update lands 200 us into the read
	int e = 0;
	EXPECT_EQ(adis_read_sample(&b.dev, &raw, &e), ADIS_READ_TORN);
}

TEST(Driver, DisconnectedSensorFailsThePresenceCheck)
{
	for (const char *kind : {"disconnect_ones", "disconnect_zeros"}) {
		Bench b(std::string("fault ") + kind + " 0 10\n");
		EXPECT_EQ(b.start(), ADIS_START_ABSENT) << kind;
	}
}

TEST(Driver, DisconnectDuringAcquisitionReadsAllOnesOrZeros)
{
	Bench b("fault disconnect_ones 1.0 2.0\nfault disconnect_zeros 3.0 4.0\n");
	ASSERT_EQ(b.start(), ADIS_START_OK);
	adis_raw raw;
	int e = 0;
	b.v.t_ns = 1500000000;
	EXPECT_EQ(adis_read_sample(&b.dev, &raw, &e), ADIS_READ_ALL_ONES);
	b.v.t_ns = 3500000000;
	EXPECT_EQ(adis_read_sample(&b.dev, &raw, &e), ADIS_READ_ALL_ZEROS);
}

TEST(Driver, SelfTestFailureIsReportedWithTheFailingAxes)
{
	Bench b("fault selftest_fail 0 10 all\n");
	b.init();
	adis_startup_info info;
	EXPECT_EQ(adis_start(&b.dev, &info), ADIS_START_SELFTEST_FAIL);
	EXPECT_TRUE(info.selftest_status & ADIS_STATUS_SELFTEST_ERR);
	EXPECT_EQ(info.selftest_status & 0xFC00u, 0xFC00u);
	b.cfg.selftest = false; // without the self-test the same unit starts
	b.init();
	EXPECT_EQ(adis_start(&b.dev, &info), ADIS_START_OK);
}

TEST(Driver, AlarmSetsEaAndStatusIsRead)
{
	Bench b("fault alarm 1.0 2.0 1\n");
	ASSERT_EQ(b.start(), ADIS_START_OK);
	b.v.t_ns = 1200000000;
	adis_raw raw;
	ASSERT_EQ(b.read_at_edge(&raw), ADIS_READ_OK);
	EXPECT_TRUE(raw.ea);
	EXPECT_TRUE(raw.status & ADIS_STATUS_ALARM1);
}

TEST(Driver, RejectsInvalidConfigurations)
{
	adis_config c;
	char err[200];
	adis_config_defaults(&c);
	EXPECT_EQ(adis_config_validate(&c, err, sizeof(err)), 0);
	c.range = ADIS_SENS_RANGE_150;
	c.filter_m = 1;
	EXPECT_LT(adis_config_validate(&c, err, sizeof(err)), 0);
	adis_config_defaults(&c);
	c.sclk_fast_hz = 3000000;
	EXPECT_LT(adis_config_validate(&c, err, sizeof(err)), 0);
	adis_config_defaults(&c);
	c.smpl_prd = 0;
	EXPECT_LT(adis_config_validate(&c, err, sizeof(err)), 0);
}

} // namespace
