// Calibration file reader and the fixed-point eq. 10 inversion, against a
// double-precision reference; every malformed file gives a clear error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

#include "calib_corpus.hpp"
#include "calib_json.hpp"

extern "C" {
#include "adisd/calib.h"
#include "adisd/json.h"
#include "mpcal/adis16350_regs.h"
#include "mpcal/sample.h"
}

namespace
{

std::string calib_json(const std::string &acc_extra = "", const std::string &in_unit = "g",
                       const std::string &top_extra = "", const std::string &gyro = "")
{
	return std::string("{\"format\": \"mpcal-calibration\", \"version\": 1,\n"
	                   " \"created\": \"2026-12-13T12:00:00Z\", \"sensor\": {\"model\": "
	                   "\"ADIS16350\"},\n"
	                   " \"accelerometer\": {\"model\": \"eq10\", \"input_unit\": \"") +
	       in_unit + "\", \"output_unit\": \"" + in_unit +
	       "\",\n"
	       "   \"bias\": [0.0123, -0.0211, 0.0305], \"scale\": [0.011, -0.0075, 0.0042],\n"
	       "   \"misalignment\": {\"yz\": 0.0031, \"zx\": -0.0022, \"zy\": 0.0045},\n" +
	       uncertainty_json() + acc_extra + "}" + gyro + top_extra + "}\n";
}

int parse(const std::string &s, adisd_calib *c, std::string *err)
{
	char e[400] = "";
	int rc = adisd_calib_parse(s.data(), s.size(), "test.json", MPCAL_GYRO_UNITS_PER_LSB_300, c,
	                           e, sizeof(e));
	*err = e;
	return rc;
}

// f = M^-1 (l - b) in double, l in g.
void reference(const double b[3], const double s[3], const double th[3], const int raw[3],
               double f[3])
{
	double l[3];
	for (int i = 0; i < 3; i++)
		l[i] = raw[i] * ADIS_ACCEL_G_PER_LSB - b[i];
	f[0] = l[0] / (1 + s[0]);
	f[1] = (l[1] + th[0] * f[0]) / (1 + s[1]);
	f[2] = (l[2] - th[1] * f[0] + th[2] * f[1]) / (1 + s[2]);
}

uint16_t word14(int v)
{
	return (uint16_t)(ADIS_OUT_ND | ((unsigned)v & 0x3FFFu));
}

TEST(Calib, AppliesEq10InverseWithinOneMicroG)
{
	adisd_calib c;
	std::string err;
	ASSERT_EQ(parse(calib_json(), &c, &err), 0) << err;
	EXPECT_TRUE(c.accel.calibrated);
	EXPECT_FALSE(c.gyro.calibrated);
	EXPECT_NE(std::string(c.id).find("2026-12-13T12:00:00Z/"), std::string::npos);
	const double b[3] = {0.0123, -0.0211, 0.0305}, s[3] = {0.011, -0.0075, 0.0042},
	             th[3] = {0.0031, -0.0022, 0.0045};
	const int cases[][3] = {{0, 0, 397}, {8191, -8192, 0}, {-397, 12, 5}, {1234, -4321, 2222}};
	for (const auto &raw : cases) {
		mpcal_sample smp;
		std::memset(&smp, 0, sizeof(smp));
		for (int i = 0; i < 3; i++)
			smp.raw[MPCAL_RAW_ACCEL_X + i] = word14(raw[i]);
		smp.present = MPCAL_P_RAW_ALL;
		uint32_t sat = 0;
		adisd_calib_apply(&c, &smp, &sat);
		EXPECT_EQ(sat, 0u);
		double f[3];
		reference(b, s, th, raw, f);
		for (int i = 0; i < 3; i++)
			EXPECT_NEAR(smp.accel[i], f[i] * 1e6, 1.0) << "axis " << i;
		EXPECT_TRUE(smp.flags & MPCAL_SF_ACCEL_CAL);
		EXPECT_FALSE(smp.flags & MPCAL_SF_GYRO_CAL);
		// The gyro stays at the nominal datasheet scale, exactly.
		EXPECT_EQ(smp.gyro[0], 0);
	}
}

TEST(Calib, NominalConversionIsExact)
{
	adisd_calib c;
	adisd_calib_nominal(&c, MPCAL_GYRO_UNITS_PER_LSB_150);
	mpcal_sample smp;
	std::memset(&smp, 0, sizeof(smp));
	smp.raw[MPCAL_RAW_ACCEL_X] = word14(-8192);
	smp.raw[MPCAL_RAW_GYRO_Z] = word14(8191);
	uint32_t sat = 0;
	adisd_calib_apply(&c, &smp, &sat);
	EXPECT_EQ(smp.accel[0], -8192 * MPCAL_ACCEL_UNITS_PER_LSB);
	EXPECT_EQ(smp.gyro[2], 8191 * MPCAL_GYRO_UNITS_PER_LSB_150);
	EXPECT_FALSE(smp.flags & (MPCAL_SF_ACCEL_CAL | MPCAL_SF_GYRO_CAL));
}

TEST(Calib, TemperatureTermsFirstOrder)
{
	std::string t =
	    ",\n \"temperature\": {\"reference_c\": 25.0, \"bias_tempco\": [0.004, 0.004, 0.004],"
	    " \"scale_tempco\": [1e-4, 1e-4, 1e-4]}";
	adisd_calib c;
	std::string err;
	ASSERT_EQ(parse(calib_json(t), &c, &err), 0) << err;
	mpcal_sample smp;
	std::memset(&smp, 0, sizeof(smp));
	int raw[3] = {100, -200, 397};
	for (int i = 0; i < 3; i++) {
		smp.raw[MPCAL_RAW_ACCEL_X + i] = word14(raw[i]);
		smp.raw[MPCAL_RAW_TEMP_X + i] = (uint16_t)(ADIS_OUT_ND | 69u); // +10.0 C
	}
	smp.present = MPCAL_P_RAW_ALL;
	uint32_t sat = 0;
	adisd_calib_apply(&c, &smp, &sat);
	EXPECT_TRUE(smp.flags & MPCAL_SF_TEMP_COMP);
	const double s[3] = {0.011, -0.0075, 0.0042}, th[3] = {0.0031, -0.0022, 0.0045};
	double dT = 69 * ADIS_TEMP_C_PER_LSB,
	       b[3] = {0.0123 + 0.004 * dT, -0.0211 + 0.004 * dT, 0.0305 + 0.004 * dT};
	double f[3];
	reference(b, s, th, raw, f);
	for (int i = 0; i < 3; i++) {
		double fi = f[i] * (1 - 1e-4 * dT / (1 + s[i])); // first order in ks dT
		EXPECT_NEAR(smp.accel[i], fi * 1e6, 2.0) << "axis " << i;
	}
}

TEST(Calib, GyroInRadiansPerSecondIsConverted)
{
	std::string g = ",\n \"gyroscope\": {\"model\": \"eq10\", \"input_unit\": \"rad/s\", "
	                "\"output_unit\": \"rad/s\","
	                " \"bias\": [0.01, 0, 0], \"scale\": [0, 0, 0], \"misalignment\": {\"yz\": "
	                "0, \"zx\": 0, \"zy\": 0},\n" +
	                uncertainty_json() + "}";
	adisd_calib c;
	std::string err;
	ASSERT_EQ(parse(calib_json("", "g", "", g), &c, &err), 0) << err;
	EXPECT_TRUE(c.gyro.calibrated);
	mpcal_sample smp;
	std::memset(&smp, 0, sizeof(smp));
	uint32_t sat = 0;
	adisd_calib_apply(&c, &smp, &sat);
	EXPECT_NEAR(smp.gyro[0], -0.01 * 180 / M_PI * 1e6, 1.0);
}

// The gyroscope's version-2 blocks: w = K^-1 (l - b - G f), K the full 3x3, f the
// calibrated accelerometer of the same sample, against the double formula.
TEST(Calib, GyroFullMisalignmentAndGSensitivityWithinOneMicroDegreePerSecond)
{
	const std::string g =
	    ",\n \"gyroscope\": {\"model\": \"eq1\", \"input_unit\": \"deg/s\", "
	    "\"output_unit\": \"deg/s\", \"bias\": [0.35, -0.52, 0.18], \"scale\": [0.004, -0.003, "
	    "0.006], \"misalignment\": {\"yz\": 0.0007, \"zx\": -0.0004, \"zy\": 0.0009},\n" +
	    uncertainty_json() +
	    ", \"cross_axis\": {\"xy\": 0.0012, \"xz\": -0.0021, \"yz\": 0.0004}, "
	    "\"g_sensitivity\": {\"per_g\": [[0.2, 0.01, 0], [0, 0.19, -0.02], [0.005, 0, 0.21]]}}";
	std::string text = calib_json("", "g", "", g);
	text.replace(text.find("\"version\": 1"), 12, "\"version\": 2");
	adisd_calib c;
	std::string err;
	ASSERT_EQ(parse(text, &c, &err), 0) << err;
	ASSERT_TRUE(c.gyro_frame.full);
	ASSERT_TRUE(c.gyro_frame.g_sens);
	const double K[3][3] = {
	    {1.004, 0.0012, -0.0021}, {-0.0007, 0.997, 0.0004}, {-0.0004, -0.0009, 1.006}};
	const double G[3][3] = {{0.2, 0.01, 0}, {0, 0.19, -0.02}, {0.005, 0, 0.21}};
	const double b[3] = {0.35, -0.52, 0.18};
	const int cases[][6] = {{0, 0, 397, 0, 0, 0},
	                        {8191, -8192, 0, 4000, -4000, 100},
	                        {-397, 12, 5, -8000, 3, 8191},
	                        {1234, -4321, 2222, 100, 200, -300}};
	for (const auto &raw : cases) {
		mpcal_sample smp;
		std::memset(&smp, 0, sizeof(smp));
		for (int i = 0; i < 3; i++) {
			smp.raw[MPCAL_RAW_ACCEL_X + i] = word14(raw[i]);
			smp.raw[MPCAL_RAW_GYRO_X + i] = word14(raw[3 + i]);
		}
		smp.present = MPCAL_P_RAW_ALL;
		uint32_t sat = 0;
		adisd_calib_apply(&c, &smp, &sat);
		EXPECT_EQ(sat, 0u);
		double d[3];
		for (int j = 0; j < 3; j++) {
			d[j] = raw[3 + j] * ADIS_GYRO_DPS_PER_LSB_300 - b[j];
			for (int k = 0; k < 3; k++)
				d[j] -=
				    G[j][k] * smp.accel[k] * 1e-6; // adisd's calibrated accel, g
		}
		// solve K w = d by Cramer's rule
		const auto det3 = [](const double m[3][3]) {
			return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
			       m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
			       m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
		};
		for (int i = 0; i < 3; i++) {
			double Ki[3][3];
			std::memcpy(Ki, K, sizeof Ki);
			for (int r = 0; r < 3; r++)
				Ki[r][i] = d[r];
			EXPECT_NEAR(smp.gyro[i], det3(Ki) / det3(K) * 1e6, 1.5) << "axis " << i;
		}
		EXPECT_TRUE(smp.flags & MPCAL_SF_GYRO_CAL);
	}
	// with the gyroscope's temperature terms too: both apply, the bias term before K^-1
	std::string with_temp = text;
	with_temp.insert(with_temp.find(", \"cross_axis\""),
	                 ", \"temperature\": {\"reference_c\": 25, \"bias_tempco\": [0.01, -0.02, "
	                 "0.005], \"scale_tempco\": [0, 0, 0]}");
	adisd_calib ct;
	ASSERT_EQ(parse(with_temp, &ct, &err), 0) << err;
	ASSERT_TRUE(ct.gyro.temp && ct.gyro_frame.full);
	mpcal_sample plain, warm;
	std::memset(&plain, 0, sizeof(plain));
	for (int i = 0; i < 3; i++) {
		plain.raw[MPCAL_RAW_ACCEL_X + i] = word14(cases[1][i]);
		plain.raw[MPCAL_RAW_GYRO_X + i] = word14(cases[1][3 + i]);
		plain.raw[MPCAL_RAW_TEMP_X + i] = (uint16_t)(ADIS_OUT_ND | 69u); // +10.0 C
	}
	plain.present = MPCAL_P_RAW_ALL;
	warm = plain;
	uint32_t sat = 0;
	adisd_calib_apply(&c, &plain, &sat);
	adisd_calib_apply(&ct, &warm, &sat);
	EXPECT_TRUE(warm.flags & MPCAL_SF_TEMP_COMP);
	const double dT = 69 * ADIS_TEMP_C_PER_LSB, kb[3] = {0.01, -0.02, 0.005};
	for (int i = 0; i < 3; i++) // K^-1 is within 0.7 % of the identity
		EXPECT_NEAR(warm.gyro[i] - plain.gyro[i], -kb[i] * dT * 1e6 / K[i][i],
		            0.01 * std::fabs(kb[i] * dT * 1e6) + 2)
		    << "axis " << i;
}

// As mpcal writes it: the mean of the three sensors, quadratic, the words filtered,
// outside the range + margin flagged and held at the edge.
TEST(Calib, TemperatureModelMeanSensorQuadraticFilteredAndRange)
{
	const std::string t =
	    ",\n \"temperature\": {\"model\": \"quadratic\", \"sensor\": \"mean\", "
	    "\"reference_c\": 30.0, \"bias_tempco\": [0.004, -0.003, 0.002], \"scale_tempco\": "
	    "[1e-4, -1e-4, 5e-5], \"bias_tempco2\": [2e-5, 0, -1e-5], \"scale_tempco2\": [1e-6, "
	    "0, 0], \"range_c\": [20.0, 40.0], \"margin_c\": 2.0}";
	std::string text = calib_json(t);
	text.replace(text.find("\"version\": 1"), 12, "\"version\": 2");
	adisd_calib c;
	std::string err;
	ASSERT_EQ(parse(text, &c, &err), 0) << err;
	const double s[3] = {0.011, -0.0075, 0.0042}, th[3] = {0.0031, -0.0022, 0.0045};
	const double b0[3] = {0.0123, -0.0211, 0.0305}, kb[3] = {0.004, -0.003, 0.002},
	             kb2[3] = {2e-5, 0, -1e-5}, ks[3] = {1e-4, -1e-4, 5e-5}, ks2[3] = {1e-6, 0, 0};
	const int raw[3] = {100, -200, 397};
	// three sensor words whose mean is T; returns the calibrated sample after n samples
	auto run = [&](const int words[3], int n, mpcal_sample *out) {
		for (int k = 0; k < n; k++) {
			std::memset(out, 0, sizeof(*out));
			for (int i = 0; i < 3; i++) {
				out->raw[MPCAL_RAW_ACCEL_X + i] = word14(raw[i]);
				out->raw[MPCAL_RAW_TEMP_X + i] =
				    (uint16_t)(ADIS_OUT_ND | ((unsigned)words[i] & 0xFFFu));
			}
			out->present = MPCAL_P_RAW_ALL;
			uint32_t sat = 0;
			adisd_calib_apply(&c, out, &sat);
			EXPECT_EQ(sat, 0u);
		}
	};
	auto expect_at = [&](const mpcal_sample &smp, double T) {
		const double d = T - 30.0;
		double b[3], f[3];
		for (int i = 0; i < 3; i++)
			b[i] = b0[i] + kb[i] * d + kb2[i] * d * d;
		reference(b, s, th, raw, f);
		for (int i = 0; i < 3; i++)
			EXPECT_NEAR(smp.accel[i],
			            f[i] * (1 - (ks[i] * d + ks2[i] * d * d) / (1 + s[i])) * 1e6,
			            3.0)
			    << "axis " << i << " at " << T << " C";
	};
	// sensors 0, +1.2 and +2.0 C apart, mean 35 C (10 C = 68.8 LSB above 25)
	const int w35[3] = {62, 70, 76};
	const double T35 = 25 + (62 + 70 + 76) / 3.0 * ADIS_TEMP_C_PER_LSB;
	mpcal_sample smp;
	run(w35, 1, &smp);
	EXPECT_TRUE(smp.flags & MPCAL_SF_TEMP_COMP);
	EXPECT_FALSE(smp.flags & MPCAL_SF_TEMP_RANGE);
	expect_at(smp, T35);
	// a step of the words: the filter follows with its time constant of 64 samples
	const int w25[3] = {-7, 1, 7};
	const double T25 = 25 + (-7 + 1 + 7) / 3.0 * ADIS_TEMP_C_PER_LSB;
	run(w25, 64, &smp);
	expect_at(smp, T25 + (T35 - T25) * std::pow(63.0 / 64.0, 64));
	run(w25, 2000, &smp);
	expect_at(smp, T25);
	// 50 C: beyond 40 + 2, flagged, applied as at 42 C
	const int w50[3] = {172, 172, 172};
	run(w50, 2000, &smp);
	EXPECT_TRUE(smp.flags & MPCAL_SF_TEMP_RANGE);
	expect_at(smp, 25 + std::round((42.0 - 25) / ADIS_TEMP_C_PER_LSB * 65536) / 65536 *
	                        ADIS_TEMP_C_PER_LSB);
	// 41 C: within the margin, not flagged
	const int w41[3] = {110, 110, 110};
	run(w41, 2000, &smp);
	EXPECT_FALSE(smp.flags & MPCAL_SF_TEMP_RANGE);
	expect_at(smp, 25 + 110 * ADIS_TEMP_C_PER_LSB);
}

// The temperature terms are evaluated on the first sample with temperatures and then
// every ADISD_CALIB_TEMP_EVERY samples: between evaluations a sample gets the terms of
// the latest one, whatever the temperature words do meanwhile.
TEST(Calib, TemperatureTermsAreEvaluatedEveryFewSamples)
{
	const std::string t =
	    ",\n \"temperature\": {\"reference_c\": 25.0, \"bias_tempco\": [0.004, 0.004, 0.004],"
	    " \"scale_tempco\": [1e-4, 1e-4, 1e-4]}";
	adisd_calib c;
	std::string err;
	ASSERT_EQ(parse(calib_json(t), &c, &err), 0) << err;
	auto sample = [&](unsigned word) {
		mpcal_sample smp;
		std::memset(&smp, 0, sizeof(smp));
		for (int i = 0; i < 3; i++) {
			smp.raw[MPCAL_RAW_ACCEL_X + i] = word14(100);
			smp.raw[MPCAL_RAW_TEMP_X + i] = (uint16_t)(ADIS_OUT_ND | word);
		}
		smp.present = MPCAL_P_RAW_ALL;
		uint32_t sat = 0;
		adisd_calib_apply(&c, &smp, &sat);
		EXPECT_EQ(sat, 0u);
		return smp.accel[0];
	};
	const int32_t at25 = sample(0); // evaluated: the filter starts at the first word
	// +10 C from the second sample on: held until the next evaluation
	for (unsigned k = 1; k < ADISD_CALIB_TEMP_EVERY; k++)
		EXPECT_EQ(sample(69), at25) << "sample " << k;
	const int32_t next = sample(69);
	// the filter's output after ADISD_CALIB_TEMP_EVERY samples of +10 C, 4 mg/C
	const double dT =
	    69 * ADIS_TEMP_C_PER_LSB * (1 - std::pow(63.0 / 64.0, ADISD_CALIB_TEMP_EVERY));
	EXPECT_NEAR(at25 - next, 0.004 * dT * 1e6 / 1.011, 0.02 * 0.004 * dT * 1e6 + 2);
	for (unsigned k = 1; k < ADISD_CALIB_TEMP_EVERY; k++)
		EXPECT_EQ(sample(69), next) << "sample " << k;
	EXPECT_LT(sample(69), next);
	// a reload starts the filter and the schedule anew
	ASSERT_EQ(parse(calib_json(t), &c, &err), 0) << err;
	EXPECT_EQ(sample(0), at25);
}

// A bias that the temperature terms carry beyond the grammar's 5 g limit is held at
// it: counted as a saturation in every sample that gets it, and flagged.
TEST(Calib, TemperatureBiasBeyondTheLimitIsHeldAndCounted)
{
	std::string text = calib_json(",\n \"temperature\": {\"reference_c\": 25.0, "
	                              "\"bias_tempco\": [0.9, 0, 0], \"scale_tempco\": [0, 0, 0]}");
	const std::string b0 = "\"bias\": [0.0123";
	text.replace(text.find(b0), b0.size(), "\"bias\": [4.9");
	adisd_calib c;
	std::string err;
	ASSERT_EQ(parse(text, &c, &err), 0) << err;
	for (int n = 0; n < 3; n++) {
		mpcal_sample smp;
		std::memset(&smp, 0, sizeof(smp));
		for (int i = 0; i < 3; i++)
			smp.raw[MPCAL_RAW_TEMP_X + i] = (uint16_t)(ADIS_OUT_ND | 69u); // +10 C
		smp.present = MPCAL_P_RAW_ALL;
		uint32_t sat = 0;
		adisd_calib_apply(&c, &smp, &sat);
		EXPECT_GE(sat, 1u) << "sample " << n;
		EXPECT_TRUE(smp.flags & MPCAL_SF_CAL_SAT) << "sample " << n;
		// raw 0: f_x = -(5 g) / (1 + s_x)
		EXPECT_NEAR(smp.accel[0], -5e6 / 1.011, 2.0) << "sample " << n;
	}
}

TEST(Calib, GyroModelIsEq1AsMpcalWritesIt)
{
	// mpcal names the gyro's model "eq1" (eq. 1 in the eq. 10 form); adisd takes it
	// and "eq10" for the gyroscope, and only "eq10" for the accelerometer.
	auto gyro = [](const char *model) {
		return std::string(",\n \"gyroscope\": {\"model\": \"") + model +
		       "\", \"input_unit\": \"deg/s\", \"output_unit\": \"deg/s\","
		       " \"bias\": [0.5, 0, 0], \"scale\": [0, 0, 0], \"misalignment\": {\"yz\": "
		       "0, \"zx\": 0, \"zy\": 0},\n" +
		       uncertainty_json() + "}";
	};
	for (const char *m : {"eq1", "eq10"}) {
		adisd_calib c;
		std::string err;
		ASSERT_EQ(parse(calib_json("", "g", "", gyro(m)), &c, &err), 0) << m << ": " << err;
		EXPECT_TRUE(c.gyro.calibrated) << m;
	}
	adisd_calib c;
	std::string err;
	EXPECT_LT(parse(calib_json("", "g", "", gyro("eq2")), &c, &err), 0);
	EXPECT_NE(err.find("gyroscope.model"), std::string::npos) << err;
	std::string acc_eq1 = calib_json();
	acc_eq1.replace(acc_eq1.find("\"eq10\""), 6, "\"eq1\"");
	EXPECT_LT(parse(acc_eq1, &c, &err), 0);
	EXPECT_NE(err.find("accelerometer.model"), std::string::npos) << err;
}

// A file in m/s2 is converted at load: the same coefficients as the file in g
// (1 g = 9.80665 m/s2), so the same calibrated samples.
TEST(Calib, AccelerometerInMetresPerSecondSquaredIsConvertedAtLoad)
{
	std::string si = calib_json("", "m/s2");
	char b[160];
	std::snprintf(b, sizeof b, "[%.17g, %.17g, %.17g]", 0.0123 * 9.80665, -0.0211 * 9.80665,
	              0.0305 * 9.80665);
	si.replace(si.find("[0.0123, -0.0211, 0.0305]"), 25, b);
	adisd_calib g, m;
	std::string err;
	ASSERT_EQ(parse(calib_json(), &g, &err), 0) << err;
	ASSERT_EQ(parse(si, &m, &err), 0) << err;
	for (int i = 0; i < 3; i++) {
		EXPECT_NEAR(static_cast<double>(m.accel.bias_units[i]),
		            static_cast<double>(g.accel.bias_units[i]), 1.0)
		    << i;
		for (int j = 0; j < 3; j++)
			EXPECT_EQ(m.accel.minv_q30[i][j], g.accel.minv_q30[i][j]);
	}
}

// "bias-scale": eq. 10 with the angles zero, applied as eq. 10; an angle refuses it.
TEST(Calib, BiasScaleModelIsAppliedAsEq10WithItsAnglesZero)
{
	std::string bs = calib_json();
	bs.replace(bs.find("\"eq10\""), 6, "\"bias-scale\"");
	const std::string angles = "{\"yz\": 0.0031, \"zx\": -0.0022, \"zy\": 0.0045}";
	adisd_calib c;
	std::string err;
	EXPECT_LT(parse(bs, &c, &err), 0);
	EXPECT_NE(err.find("must be 0 for the bias-scale model"), std::string::npos) << err;
	bs.replace(bs.find(angles), angles.size(), "{\"yz\": 0, \"zx\": 0.0, \"zy\": -0.0}");
	ASSERT_EQ(parse(bs, &c, &err), 0) << err;
	EXPECT_TRUE(c.accel.calibrated);
	EXPECT_EQ(c.accel.minv_q30[1][0], 0);
	EXPECT_EQ(c.accel.minv_q30[2][0], 0);
	EXPECT_EQ(c.accel.minv_q30[2][1], 0);
	mpcal_sample smp;
	std::memset(&smp, 0, sizeof(smp));
	const int raw[3] = {400, -300, 3900};
	for (int i = 0; i < 3; i++)
		smp.raw[MPCAL_RAW_ACCEL_X + i] = word14(raw[i]);
	uint32_t sat = 0;
	adisd_calib_apply(&c, &smp, &sat);
	const double bias[3] = {0.0123, -0.0211, 0.0305}, scale[3] = {0.011, -0.0075, 0.0042},
	             zero[3] = {0, 0, 0};
	double f[3];
	reference(bias, scale, zero, raw, f);
	for (int i = 0; i < 3; i++)
		EXPECT_NEAR(smp.accel[i], f[i] * 1e6, 2.0) << i;
}

struct Bad {
	const char *name;
	std::string text;
	const char *expect; // substring of the message
};

TEST(Calib, RejectsBadFilesWithAClearMessage)
{
	std::string good = calib_json();
	auto replace = [&](const std::string &from, const std::string &to) {
		std::string s = good;
		size_t p = s.find(from);
		EXPECT_NE(p, std::string::npos) << from;
		return s.replace(p, from.size(), to);
	};
	const Bad bad[] = {
	    {"empty object", "{}", "format"},
	    {"not an object", "[1,2]", "top level"},
	    {"truncated", good.substr(0, good.size() / 2), "line"},
	    {"NaN literal", replace("0.0123", "NaN"), "unexpected character"},
	    {"trailing garbage", good + "x", "trailing"},
	    {"wrong format", replace("mpcal-calibration", "other"), "format"},
	    {"version 3", replace("\"version\": 1", "\"version\": 3"), "version"},
	    {"wrong unit", calib_json("", "m/s^2"), "input_unit \"m/s^2\""},
	    {"no fit", replace("\"fit\"", "\"fitted\""), "accelerometer.fit"},
	    {"no covariance", replace("\"covariance\"", "\"cov\""), "accelerometer.covariance"},
	    {"scale at the limit", replace("0.011", "-0.5"), "implausible"},
	    {"BOM", "\xEF\xBB\xBF" + good, "byte-order mark"},
	    {"NUL then garbage", good + std::string(1, '\0') + "x", "NUL byte"},
	    {"invalid UTF-8", replace("ADIS16350", "ADIS\xff"), "invalid UTF-8"},
	    {"escaped key", replace("\"format\"", "\"\\u0066ormat\""), "escape sequence"},
	    {"1e999", replace("0.0123", "1e999"), "range of a double"},
	    {"no sensor", replace("\"sensor\"", "\"sensors\""), "\"sensor\""},
	    {"output unit differs", replace("\"output_unit\": \"g\"", "\"output_unit\": \"mg\""),
	     "output_unit"},
	    {"two biases",
	     replace("\"bias\": [0.0123, -0.0211, 0.0305]", "\"bias\": [0.0123, -0.0211]"),
	     "accelerometer.bias"},
	    {"string in scale", replace("0.011", "\"x\""), "accelerometer.scale[0]"},
	    {"implausible scale", replace("0.011", "0.9"), "implausible"},
	    {"implausible bias (counts?)", replace("0.0123", "12.3"), "implausible"},
	    {"no misalignment", replace("\"misalignment\"", "\"misalign\""), "misalignment"},
	    {"unconverged", replace("\"converged\": true", "\"converged\": false"), "converged"},
	    {"duplicate key", replace("\"version\": 1", "\"version\": 1, \"version\": 1"),
	     "duplicate"},
	    {"no triads", "{\"format\": \"mpcal-calibration\", \"version\": 1}", "neither"},
	    {"bad model", replace("\"eq10\"", "\"eq11\""), "model"},
	    {"control char", replace("ADIS16350", "ADIS\x01"), "control character"},
	};
	for (const Bad &b : bad) {
		adisd_calib c;
		std::memset(&c, 0x5A, sizeof(c));
		adisd_calib before = c;
		std::string err;
		EXPECT_LT(parse(b.text, &c, &err), 0) << b.name;
		EXPECT_NE(err.find(b.expect), std::string::npos) << b.name << ": " << err;
		EXPECT_NE(err.find("test.json"), std::string::npos) << b.name << ": " << err;
		EXPECT_EQ(std::memcmp(&c, &before, sizeof(c)), 0) << b.name << ": output touched";
	}
}

TEST(Calib, LoadReportsMissingAndEmptyFiles)
{
	adisd_calib c;
	char err[300];
	EXPECT_LT(adisd_calib_load("/nonexistent/calib.json", 73260, &c, err, sizeof(err)), 0);
	EXPECT_NE(std::string(err).find("cannot open"), std::string::npos) << err;
	char path[] = "/tmp/adisd_calib_XXXXXX";
	int fd = mkstemp(path);
	ASSERT_GE(fd, 0);
	close(fd);
	EXPECT_LT(adisd_calib_load(path, 73260, &c, err, sizeof(err)), 0);
	EXPECT_NE(std::string(err).find("empty"), std::string::npos) << err;
	unlink(path);
}

TEST(Json, ParsesNestingAndReportsPositions)
{
	static adisd_json j;
	char err[200];
	const char *t = "{\"a\": [1, 2.5e3, -0.0, {\"b\": null}], \"c\": \"x\\\"y\", \"d\": true}";
	ASSERT_EQ(adisd_json_parse(&j, t, std::strlen(t), err, sizeof(err)), 0) << err;
	int32_t a = adisd_json_get(&j, 0, "a");
	ASSERT_GE(a, 0);
	EXPECT_EQ(j.nodes[a].n_children, 4u);
	EXPECT_DOUBLE_EQ(j.nodes[adisd_json_at(&j, a, 1)].number, 2500.0);
	char s[16];
	adisd_json_str_copy(&j, adisd_json_get(&j, 0, "c"), s, sizeof(s));
	EXPECT_STREQ(s, "x\"y");
	const char *bad = "{\n  \"a\": 01\n}";
	EXPECT_LT(adisd_json_parse(&j, bad, std::strlen(bad), err, sizeof(err)), 0);
	EXPECT_NE(std::string(err).find("line 2"), std::string::npos) << err;
	std::string deep(ADISD_JSON_MAX_DEPTH + 2, '[');
	EXPECT_LT(adisd_json_parse(&j, deep.data(), deep.size(), err, sizeof(err)), 0);
	EXPECT_NE(std::string(err).find("deep"), std::string::npos) << err;
}

} // namespace

// The conformance corpus (tests/data/calibration, made by make_corpus.py): adisd
// takes every valid file and refuses every invalid one with a message, as mpcal does.
TEST(Calib, ConformanceCorpusIsClassifiedAsTheGrammarSays)
{
	const auto valid = calib_corpus::files("valid"), invalid = calib_corpus::files("invalid");
	ASSERT_GE(valid.size(), 20u);
	ASSERT_GE(invalid.size(), 40u);
	for (const auto &f : valid) {
		adisd_calib c;
		char err[256] = "";
		EXPECT_EQ(
		    adisd_calib_load(f.c_str(), MPCAL_GYRO_UNITS_PER_LSB_300, &c, err, sizeof err),
		    0)
		    << f << ": " << err;
	}
	for (const auto &f : invalid) {
		adisd_calib c;
		char err[256] = "";
		EXPECT_LT(
		    adisd_calib_load(f.c_str(), MPCAL_GYRO_UNITS_PER_LSB_300, &c, err, sizeof err),
		    0)
		    << f << " was accepted";
		EXPECT_NE(err[0], '\0') << f;
	}
}

TEST(Calib, AFifoAtTheCalibrationPathIsRefusedWithoutBlocking)
{
	char dir[] = "/tmp/adisd_calib_fifo_XXXXXX";
	ASSERT_NE(mkdtemp(dir), nullptr);
	const std::string fifo = std::string(dir) + "/calibration.json";
	ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
	adisd_calib c;
	char err[256] = "";
	// a blocking open would wait for a writer forever
	EXPECT_LT(adisd_calib_load(fifo.c_str(), MPCAL_GYRO_UNITS_PER_LSB_300, &c, err, sizeof err),
	          0);
	EXPECT_NE(std::string(err).find("a FIFO, not a regular file"), std::string::npos) << err;
	unlink(fifo.c_str());
	rmdir(dir);
}
