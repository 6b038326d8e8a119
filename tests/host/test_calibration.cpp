// mpcal's calibration reader against the calibration grammar (common/formats/README.md,
// "Calibration file"): the conformance corpus is classified as adisd classifies it,
// each way the two readers once disagreed is refused (or accepted) by name, and the
// grammar's numbers in mpcal/calib_grammar.h are the schema's.
#include "calib_corpus.hpp"
#include "core/calibration.hpp"
#include "core/errors.hpp"

#include "mpcal/calib_grammar.h"

#include <cmath>
#include <fstream>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

namespace
{

std::string corpus_file(const char *kind, const std::string &name)
{
	return std::string(MPCAL_TEST_DATA_DIR) + "/calibration/" + kind + "/" + name + ".json";
}

// The message of the InputError parse gives, "" when it accepts the text.
std::string refusal(const std::string &text, const std::string &name = "calibration.json")
{
	try {
		mpcal::Calibration::parse(text, name);
	} catch (const mpcal::InputError &e) {
		return e.what();
	}
	return "";
}

std::string refusal_of(const char *kind, const std::string &name)
{
	return refusal(calib_corpus::read(corpus_file(kind, name)), name);
}

bool contains(const std::string &s, const std::string &what)
{
	return s.find(what) != std::string::npos;
}

} // namespace

TEST(CalibrationReader, ConformanceCorpusIsClassifiedAsAdisdDoes)
{
	const auto valid = calib_corpus::files("valid"), invalid = calib_corpus::files("invalid");
	ASSERT_GE(valid.size(), 20u);
	ASSERT_GE(invalid.size(), 40u);
	for (const auto &f : valid)
		EXPECT_NO_THROW(mpcal::Calibration::load(f)) << f;
	for (const auto &f : invalid) {
		try {
			mpcal::Calibration::load(f);
			ADD_FAILURE() << f << " was accepted";
		} catch (const mpcal::InputError &e) {
			EXPECT_TRUE(contains(e.what(), f)) << e.what();
		} catch (const std::exception &e) {
			ADD_FAILURE() << f << ": not an InputError: " << e.what();
		}
	}
}

// Each way mpcal's reader once accepted what adisd refuses.
TEST(CalibrationReader, RefusesAByteOrderMark)
{
	EXPECT_TRUE(contains(refusal_of("invalid", "utf8_bom"), "byte-order mark"));
}

TEST(CalibrationReader, RefusesANulByteFollowedByGarbage)
{
	EXPECT_TRUE(contains(refusal_of("invalid", "nul_then_garbage"), "NUL byte"));
}

TEST(CalibrationReader, RefusesDuplicateKeys)
{
	EXPECT_TRUE(contains(refusal_of("invalid", "duplicate_top_key"), "duplicate key"));
	EXPECT_TRUE(contains(refusal_of("invalid", "duplicate_triad_key"), "duplicate key"));
}

TEST(CalibrationReader, RefusesAnEscapedKey)
{
	const std::string m = refusal_of("invalid", "escaped_key");
	EXPECT_TRUE(contains(m, "escape sequence in an object key")) << m;
	EXPECT_TRUE(contains(m, "line 2, column 3")) << m;
}

TEST(CalibrationReader, RefusesNestingDeeperThan16)
{
	EXPECT_TRUE(contains(refusal_of("invalid", "nesting_17_levels"), "nesting deeper than 16"));
	EXPECT_EQ(refusal_of("valid", "nesting_16_levels"), "");
}

TEST(CalibrationReader, RefusesMoreThan1024ValuesAndKeys)
{
	EXPECT_TRUE(contains(refusal_of("invalid", "more_than_1024_values"), "more than 1024"));
	// the count is adisd's: every value and every key one node, 1024 in all is fine
	const auto doc = [](size_t n) {
		// {"a": [0, ...]}: root, key, array: 3 nodes plus n numbers
		std::string t = "{\"a\":[";
		for (size_t i = 0; i < n; ++i)
			t += i ? ",0" : "0";
		return t + "]}";
	};
	EXPECT_TRUE(contains(refusal(doc(1021)), "top level") ||
	            contains(refusal(doc(1021)), "format"))
	    << refusal(doc(1021));
	EXPECT_TRUE(contains(refusal(doc(1022)), "more than 1024")) << refusal(doc(1022));
}

TEST(CalibrationReader, RefusesAnUnconvergedFit)
{
	EXPECT_TRUE(contains(refusal_of("invalid", "converged_false"), "converged is not true"));
}

TEST(CalibrationReader, RefusesAnAngleBeyond0Point2Rad)
{
	EXPECT_TRUE(contains(refusal_of("invalid", "angle_beyond_0.2"), "misalignment.yz"));
	EXPECT_EQ(refusal_of("valid", "angle_at_0.2"), "");
}

TEST(CalibrationReader, RefusesABiasBeyond5GOr300DegPerS)
{
	EXPECT_TRUE(contains(refusal_of("invalid", "bias_beyond_5_g"), "accelerometer.bias[2]"));
	EXPECT_TRUE(contains(refusal_of("invalid", "bias_beyond_5_g_in_m_s2"), "m/s2"));
	EXPECT_TRUE(contains(refusal_of("invalid", "bias_beyond_300_dps"), "gyroscope.bias[1]"));
	EXPECT_EQ(refusal_of("valid", "bias_at_5_g"), "");
	EXPECT_EQ(refusal_of("valid", "bias_at_300_dps"), "");
	// the limit in m/s2 is 5 * 9.80665 as a double, which the schema states
	EXPECT_EQ(refusal_of("valid", "bias_at_5_g_in_m_s2"), "");
	EXPECT_NE(refusal_of("invalid", "bias_beyond_5_g_by_1_ulp_in_m_s2"), "");
}

TEST(CalibrationReader, RefusesVersion2To32Plus1InsteadOfTruncatingIt)
{
	const std::string m = refusal_of("invalid", "version_2_to_the_32_plus_1");
	EXPECT_TRUE(contains(m, "version 4294967297 is not supported")) << m;
}

// And each way it refused what adisd accepts.
TEST(CalibrationReader, AcceptsVersionWritten1Point0)
{
	EXPECT_EQ(refusal_of("valid", "version_written_1.0"), "");
}

TEST(CalibrationReader, RefusesANumberBeyondADoubleAsInputNotInternalError)
{
	const std::string m = refusal_of("invalid", "covariance_1e999");
	EXPECT_TRUE(contains(m, "covariance_1e999: not a valid mpcal calibration file")) << m;
	EXPECT_TRUE(contains(m, "1e999")) << m;
	EXPECT_FALSE(contains(m, "[json.exception")) << m;
}

// Where the differential comparison with adisd's reader found the two apart.
TEST(CalibrationReader, ComparesStringValuesWithTheirEscapesDecoded)
{
	EXPECT_EQ(refusal_of("valid", "escapes_in_strings"), "");
	EXPECT_EQ(refusal_of("valid", "surrogate_pair_escape"), "");
	EXPECT_TRUE(contains(refusal_of("invalid", "lone_surrogate_escape"), "surrogate"));
}

TEST(CalibrationReader, TakesWholeNumbersWrittenWithAFraction)
{
	const auto c = mpcal::Calibration::load(corpus_file("valid", "poses_written_39.0"));
	EXPECT_EQ(c.accelerometer->poses, 39);
	EXPECT_NE(refusal_of("invalid", "poses_not_integer"), "");
}

TEST(CalibrationReader, RefusesNumbersLongerThan63Characters)
{
	EXPECT_EQ(refusal_of("valid", "number_63_characters"), "");
	EXPECT_TRUE(contains(refusal_of("invalid", "number_64_characters"), "longer than 63"));
}

TEST(CalibrationReader, ChecksTheTemperatureBlockAsAdisdAppliesIt)
{
	EXPECT_EQ(refusal_of("valid", "temperature_model"), "");
	EXPECT_EQ(refusal_of("valid", "temperature_at_the_limits"), "");
	EXPECT_NE(refusal_of("invalid", "temperature_incomplete"), "");
	EXPECT_NE(refusal_of("invalid", "temperature_not_an_object"), "");
	EXPECT_TRUE(contains(refusal_of("invalid", "reference_c_beyond_200"), "reference_c"));
	EXPECT_TRUE(contains(refusal_of("invalid", "bias_tempco_beyond_1"), "bias_tempco[1]"));
	EXPECT_TRUE(contains(refusal_of("invalid", "scale_tempco_beyond_0.1"), "scale_tempco[2]"));
}

TEST(CalibrationReader, RefusesAFileOf256KiB)
{
	std::string t = calib_corpus::read(corpus_file("valid", "base"));
	const std::string pad(MPCAL_CALIB_MAX_FILE_BYTES - 1 - t.size(), ' ');
	EXPECT_EQ(refusal(t + pad), "");
	EXPECT_TRUE(contains(refusal(t + pad + " "), "shorter than 262144"))
	    << refusal(t + pad + " ");
	const std::string path =
	    testing::TempDir() + "/mpcal_calib_" + std::to_string(::getpid()) + "_256k.json";
	std::ofstream(path, std::ios::binary) << t << pad << " ";
	EXPECT_THROW(mpcal::Calibration::load(path), mpcal::InputError);
}

// The grammar's numbers in the header both readers use are the schema's.
TEST(CalibrationGrammar, HeaderLimitsAreTheSchemas)
{
	std::ifstream f(std::string(MPCAL_SOURCE_DIR) + "/common/formats/calibration.schema.json");
	const nlohmann::json s = nlohmann::json::parse(f);
	const auto &d = s["$defs"];
	EXPECT_EQ(d["scale3"]["items"]["exclusiveMaximum"].get<double>(),
	          MPCAL_CALIB_MAX_ABS_SCALE);
	EXPECT_EQ(d["scale3"]["items"]["exclusiveMinimum"].get<double>(),
	          -MPCAL_CALIB_MAX_ABS_SCALE);
	EXPECT_EQ(d["angle"]["maximum"].get<double>(), MPCAL_CALIB_MAX_ABS_ANGLE);
	EXPECT_EQ(d["angle"]["minimum"].get<double>(), -MPCAL_CALIB_MAX_ABS_ANGLE);
	const auto limit = [&](const char *def, double v) {
		EXPECT_EQ(d[def]["items"]["maximum"].get<double>(), v) << def;
		EXPECT_EQ(d[def]["items"]["minimum"].get<double>(), -v) << def;
	};
	limit("bias_g", MPCAL_CALIB_MAX_ABS_BIAS_G * mpcal_calib_unit_from_base(0, 0));
	limit("bias_ms2", MPCAL_CALIB_MAX_ABS_BIAS_G * mpcal_calib_unit_from_base(0, 1));
	limit("bias_dps", MPCAL_CALIB_MAX_ABS_BIAS_DPS * mpcal_calib_unit_from_base(1, 0));
	limit("bias_rads", MPCAL_CALIB_MAX_ABS_BIAS_DPS * mpcal_calib_unit_from_base(1, 1));
	limit("tempco_g", MPCAL_CALIB_MAX_ABS_BIAS_TEMPCO * mpcal_calib_unit_from_base(0, 0));
	limit("tempco_ms2", MPCAL_CALIB_MAX_ABS_BIAS_TEMPCO * mpcal_calib_unit_from_base(0, 1));
	limit("tempco_dps", MPCAL_CALIB_MAX_ABS_BIAS_TEMPCO * mpcal_calib_unit_from_base(1, 0));
	limit("tempco_rads", MPCAL_CALIB_MAX_ABS_BIAS_TEMPCO * mpcal_calib_unit_from_base(1, 1));
	const auto &t = d["temperature"]["properties"];
	EXPECT_EQ(t["reference_c"]["maximum"].get<double>(), MPCAL_CALIB_MAX_ABS_REFERENCE_C);
	EXPECT_EQ(t["reference_c"]["minimum"].get<double>(), -MPCAL_CALIB_MAX_ABS_REFERENCE_C);
	EXPECT_EQ(t["scale_tempco"]["items"]["maximum"].get<double>(),
	          MPCAL_CALIB_MAX_ABS_SCALE_TEMPCO);
	// the limits JSON Schema cannot state are in its description, in words
	const std::string desc = s["description"];
	EXPECT_TRUE(contains(desc, "256 KiB")) << desc;
	EXPECT_TRUE(contains(desc, "deeper than " + std::to_string(MPCAL_CALIB_MAX_DEPTH)));
	EXPECT_TRUE(contains(desc, "more than " + std::to_string(MPCAL_CALIB_MAX_NODES)));
	EXPECT_TRUE(contains(desc, "more than " + std::to_string(MPCAL_CALIB_MAX_NUMBER_CHARS)));
	EXPECT_EQ(MPCAL_CALIB_MAX_FILE_BYTES, 256 * 1024);
}

TEST(CalibrationReader, TakesTheBiasScaleModelOnlyWithItsAnglesZero)
{
	const mpcal::Calibration c =
	    mpcal::Calibration::load(corpus_file("valid", "accelerometer_model_bias_scale"));
	ASSERT_TRUE(c.accelerometer);
	EXPECT_EQ(c.accelerometer->model, "bias-scale");
	EXPECT_EQ(c.accelerometer->p[mpcal::TYZ], 0.0);
	EXPECT_TRUE(contains(refusal_of("invalid", "bias_scale_with_an_angle"),
	                     "must be 0 for the bias-scale model"));
}

TEST(CalibrationReader, ReadsFitBiasStabilityOnlyAsANonNegativeNumber)
{
	// an unknown key to adisd: a value of another type is ignored, never refused
	const mpcal::Calibration odd =
	    mpcal::Calibration::load(corpus_file("valid", "bias_stability_of_any_type_ignored"));
	EXPECT_TRUE(std::isnan(odd.accelerometer->bias_stability));
	EXPECT_TRUE(std::isnan(odd.gyroscope->bias_stability));
	nlohmann::ordered_json j =
	    nlohmann::ordered_json::parse(calib_corpus::read(corpus_file("valid", "base")));
	j["accelerometer"]["fit"]["bias_stability"] = 2.5e-4;
	const mpcal::Calibration c = mpcal::Calibration::from_json(j, "x.json");
	EXPECT_EQ(c.accelerometer->bias_stability, 2.5e-4);
}

TEST(CalibrationUnits, ConvertsEveryFigureInTheBiasUnitWithTheGrammarsFactors)
{
	const mpcal::Calibration g = mpcal::Calibration::load(corpus_file("valid", "base"));
	ASSERT_TRUE(g.accelerometer && g.gyroscope);
	const mpcal::Calibration si = g.in_units(mpcal::AccelUnit::MPS2, mpcal::GyroUnit::RADPS);
	const mpcal::TriadCalibration &a = *g.accelerometer, &b = *si.accelerometer;
	EXPECT_EQ(b.input_unit, "m/s2");
	EXPECT_EQ(b.output_unit, "m/s2");
	EXPECT_EQ(si.gyroscope->input_unit, "rad/s");
	const double k = MPCAL_CALIB_MPS2_PER_G;
	for (int i = 0; i < 9; ++i) {
		const double f = i < 3 ? k : 1.0;
		EXPECT_EQ(b.p[i], a.p[i] * f) << i;
		EXPECT_EQ(b.sigma[i], a.sigma[i] * f) << i;
		for (int j = 0; j < 9; ++j)
			EXPECT_DOUBLE_EQ(b.cov(i, j), a.cov(i, j) * f * (j < 3 ? k : 1.0))
			    << i << j;
	}
	EXPECT_DOUBLE_EQ(b.rms_residual, a.rms_residual * k);
	EXPECT_DOUBLE_EQ(si.gyroscope->p[0], g.gyroscope->p[0] * MPCAL_CALIB_RADS_PER_DPS);
	EXPECT_EQ(si.gyroscope->p[3], g.gyroscope->p[3]);
	// and back: what adisd does on load (the inverse constants)
	const mpcal::Calibration back = si.in_units(mpcal::AccelUnit::G, mpcal::GyroUnit::DPS);
	for (int i = 0; i < 3; ++i)
		EXPECT_NEAR(back.accelerometer->p[i], a.p[i], 1e-16);
	// the converted file is still one the grammar takes
	EXPECT_NO_THROW(mpcal::Calibration::from_json(si.to_json(), "si.json"));
	EXPECT_THROW(g.accelerometer->in_unit(false, "deg/s"), mpcal::UsageError);
}
