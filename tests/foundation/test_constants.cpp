// The shared constants: the normal-gravity formula against published WGS 84
// values, and the SPI command words against the data sheet's own examples.
#include <gtest/gtest.h>

extern "C" {
#include "mpcal/adis16350_regs.h"
#include "mpcal/physics.h"
}

TEST(NormalGravity, MatchesWgs84AtEquatorAndPoles)
{
	// NIMA TR8350.2 Table 3.4: gamma_e = 9.7803253359, gamma_p = 9.8321849378 m/s2.
	EXPECT_NEAR(mpcal_normal_gravity(0.0, 0.0), 9.7803253359, 1e-9);
	EXPECT_NEAR(mpcal_normal_gravity(90.0, 0.0), 9.8321849378, 1e-9);
	EXPECT_NEAR(mpcal_normal_gravity(-90.0, 0.0), 9.8321849378, 1e-9);
}

TEST(NormalGravity, MidLatitudeAndFreeAirGradient)
{
	// 45 deg: WGS 84 series form (TR8350.2 eq. 4-2 expanded to sin^4):
	// 9.7803253359 (1 + 0.00527904 sin^2 + 0.00002327 sin^4) = 9.80619778 m/s2.
	EXPECT_NEAR(mpcal_normal_gravity(45.0, 0.0),
	            9.7803253359 * (1 + 0.0052790414 * 0.5 + 0.0000232718 * 0.25), 2e-7);
	// Free-air gradient about -3.086e-6 s^-2 near the surface.
	const double grad =
	    (mpcal_normal_gravity(39.3, 100.0) - mpcal_normal_gravity(39.3, 0.0)) / 100.0;
	EXPECT_NEAR(grad, -3.086e-6, 0.01e-6);
	// Rende (the paper's site), 39.36 N, about 200 m: local g differs from standard g by
	// ~1.3e-3 relative.
	EXPECT_LT(mpcal_normal_gravity(39.36, 200.0), MPCAL_STANDARD_GRAVITY_MPS2);
}

TEST(AdisCommands, WordsMatchTheDatasheetExamples)
{
	// [DS p.13]: DIN = 0xBE10 starts a precision autonull (write 0x10 to 0x3E).
	EXPECT_EQ(adis_write_cmd(ADIS_REG_GLOB_CMD, ADIS_CMD_PRECISION_AUTONULL), 0xBE10);
	// Write 0x07 to SMPL_PRD's low byte: 0xB607 (204.8 SPS, the data sheet's example).
	EXPECT_EQ(adis_write_cmd(ADIS_REG_SMPL_PRD, ADIS_SMPL_PRD_200HZ), 0xB607);
	// Read ZACCL_OUT: address in bits 13:8, don't-care low byte.
	EXPECT_EQ(adis_read_cmd(ADIS_REG_ZACCL_OUT), 0x0E00);
	// Addresses wider than 6 bits cannot leak into the write bit.
	EXPECT_EQ(adis_read_cmd(0xFF) & ADIS_SPI_WRITE_BIT, 0);
}

TEST(AdisTiming, SampleRateFromSmplPrd)
{
	// TS = TB * (NS + 1) [DS p.17]: 0x07 gives 204.8 SPS in fast mode.
	const double rate = 1.0 / (ADIS_TB_FAST_S * (ADIS_SMPL_PRD_200HZ + 1));
	EXPECT_NEAR(rate, 204.8, 0.01);
	EXPECT_LE(ADIS_SMPL_PRD_200HZ, ADIS_FAST_MODE_MAX_SMPL_PRD);
}
