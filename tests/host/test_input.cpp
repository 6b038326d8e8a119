// Text/CSV sessions: layouts, the fast number parser, units and time, and every
// kind of malformed input with its message.
#include "core/errors.hpp"
#include "core/input.hpp"
#include "core/text_input.hpp"

#include <cstdio>
#include <cstring>
#include <gtest/gtest.h>
#include <random>

using namespace mpcal;

namespace
{

Series parse(const std::string &text, TextInputOptions t = {}, UnitOptions u = {})
{
	return parse_text(text.data(), text.size(), "mem", t, resolve_units(u));
}

std::string lines(int n, const char *fmt = "%g,%g,%g,%g\n")
{
	std::string s;
	char b[128];
	for (int i = 0; i < n; ++i) {
		std::snprintf(b, sizeof b, fmt, i * 0.005, 0.01 * i, -0.02, 1.0);
		s += b;
	}
	return s;
}

template <class E>
std::string error_of(const std::string &text, TextInputOptions t = {}, UnitOptions u = {})
{
	try {
		parse(text, t, u);
	} catch (const E &e) {
		return e.what();
	}
	return "";
}

} // namespace

TEST(TextInput, CommaSeparatedWithHeaderAndComments)
{
	const Series s = parse("# a comment\nt,ax,ay,az\n" + lines(20));
	ASSERT_EQ(s.size(), 20u);
	EXPECT_DOUBLE_EQ(s.acc[3][0], 0.03);
	EXPECT_DOUBLE_EQ(s.acc[3][2], 1.0);
	EXPECT_NEAR(s.rate_hz, 200.0, 1e-6);
	EXPECT_FALSE(s.has_gyro());
}

TEST(TextInput, WhitespaceSeparatedWithoutHeaderIsImuTksLayout)
{
	const Series s = parse(lines(20, "%g  %g\t%g %g\r\n"));
	ASSERT_EQ(s.size(), 20u);
	EXPECT_DOUBLE_EQ(s.acc[5][0], 0.05);
}

TEST(TextInput, DeclaredColumnsWithSkippedFieldGyroAndTemperature)
{
	TextInputOptions t;
	t.columns = "t,_,gx,gy,gz,ax,ay,az,temp";
	std::string text;
	for (int i = 0; i < 12; ++i)
		text += std::to_string(i * 0.01) + ",99," + "1,2,3,0.1,0.2,0.9,25.5\n";
	const Series s = parse(text, t);
	ASSERT_TRUE(s.has_gyro());
	ASSERT_TRUE(s.has_temp());
	EXPECT_DOUBLE_EQ(s.gyr[0][2], 3.0);
	EXPECT_DOUBLE_EQ(s.acc[0][1], 0.2);
	EXPECT_DOUBLE_EQ(s.temp[4], 25.5);
	EXPECT_NEAR(s.rate_hz, 100.0, 1e-6);
}

TEST(TextInput, HeaderNamesTheColumns)
{
	const Series s = parse("time,gyro_x,gyro_y,gyro_z,acc_x,acc_y,acc_z\n" +
	                       lines(15, "%g,1,2,3,%g,%g,%g\n"));
	ASSERT_TRUE(s.has_gyro());
	EXPECT_DOUBLE_EQ(s.gyr[2][1], 2.0);
	EXPECT_DOUBLE_EQ(s.acc[2][0], 0.02);
}

TEST(TextInput, FastNumberParserRoundsExactlyLikeStrtod)
{
	std::mt19937_64 rng(1);
	std::uniform_real_distribution<double> U(-20, 20);
	std::uniform_int_distribution<int> E(-30, 30);
	const char *fmts[] = {"%.6f", "%.17g", "%.9e", "%.3f", "%.15g", "%.4e"};
	std::string text;
	std::vector<double> want;
	char b[64];
	for (int i = 0; i < 3000; ++i) {
		const double v = U(rng) * std::pow(10.0, E(rng) / 10);
		std::snprintf(b, sizeof b, fmts[i % 6], v);
		want.push_back(std::strtod(b, nullptr));
		text += std::to_string(i) + " " + b + " 0 1\n";
	}
	const Series s = parse(text);
	ASSERT_EQ(s.size(), want.size());
	for (size_t i = 0; i < want.size(); ++i)
		ASSERT_EQ(std::memcmp(&s.acc[i][0], &want[i], sizeof(double)), 0)
		    << "line " << i + 1 << ": " << s.acc[i][0] << " vs " << want[i];
}

TEST(TextInput, RawCountsWithOffsetAreConvertedNominally)
{
	UnitOptions u;
	u.accel_unit = "counts";
	u.accel_offset = 32768;
	u.accel_lsb = 0.002;
	const Series s = parse(lines(12, "%g %g 32768 33268\n"), {}, u);
	EXPECT_NEAR(s.acc[0][2], 1.0, 1e-12); // (33268 - 32768) * 0.002 g
	EXPECT_NEAR(s.acc[0][1], 0.0, 1e-12);
	EXPECT_EQ(s.accel_unit, AccelUnit::G);
}

TEST(TextInput, TimeUnitAndRate)
{
	TextInputOptions t;
	t.time_scale = 1e-3;
	std::string ms;
	for (int i = 0; i < 12; ++i)
		ms += std::to_string(i * 5) + ",0,0,1\n";
	const Series s = parse(ms, t);
	EXPECT_NEAR(s.rate_hz, 200.0, 1e-9) << "time column in ms";
	EXPECT_NE(error_of<InputError>(ms).find("--time-unit"), std::string::npos);
	TextInputOptions r;
	r.columns = "ax,ay,az";
	r.rate_hz = 50;
	const Series q =
	    parse("0 0 1\n0 0 1\n0 0 1\n0 0 1\n0 0 1\n0 0 1\n0 0 1\n0 0 1\n0 0 1\n0 0 1\n", r);
	EXPECT_DOUBLE_EQ(q.t[4], 4.0 / 50.0);
	std::string twelve;
	for (int i = 0; i < 12; ++i)
		twelve += "0 0 1\n";
	EXPECT_NE(error_of<UsageError>(twelve,
	                               [] {
		                               TextInputOptions x;
		                               x.columns = "ax,ay,az";
		                               return x;
	                               }())
	              .find("--rate"),
	          std::string::npos);
}

TEST(BadInput, NaNFieldIsAnErrorWithTheLineNumber)
{
	// header = line 1, samples 0..9 = lines 2..11, the NaN = line 12
	std::string text = "t,ax,ay,az\n" + lines(10) + "0.0499,nan,0,1\n" + lines(20);
	const std::string m = error_of<InputError>(text);
	EXPECT_NE(m.find("mem:12:"), std::string::npos) << m;
	EXPECT_NE(m.find("not a finite number"), std::string::npos) << m;
}

TEST(BadInput, TruncatedLineIsAnErrorOrSkippedOnRequest)
{
	std::string text = lines(30) + "0.15,0.01,0.02\n";
	const std::string m = error_of<InputError>(text);
	EXPECT_NE(m.find("mem:31:"), std::string::npos) << m;
	EXPECT_NE(m.find("truncated"), std::string::npos) << m;
	TextInputOptions t;
	t.skip_bad_lines = true;
	const Series s = parse(text, t);
	EXPECT_EQ(s.size(), 30u);
	EXPECT_EQ(s.skipped_lines, 1u);
}

TEST(BadInput, GarbageFieldAndEmptyField)
{
	EXPECT_NE(error_of<InputError>(lines(12) + "1.0,0.1,x,1\n").find("not a number: 'x'"),
	          std::string::npos);
	EXPECT_NE(error_of<InputError>(lines(12) + "1.0,0.1,,1\n").find("empty field"),
	          std::string::npos);
	EXPECT_NE(error_of<InputError>(lines(12) + "1.0,0.1,0.2e,1\n").find("not a number"),
	          std::string::npos);
}

TEST(BadInput, EmptyFileAndHeaderOnly)
{
	EXPECT_NE(error_of<InputError>("").find("no samples"), std::string::npos);
	EXPECT_NE(error_of<InputError>("t,ax,ay,az\n# nothing\n").find("no samples"),
	          std::string::npos);
	EXPECT_NE(error_of<InputError>(lines(3)).find("only 3 samples"), std::string::npos);
}

TEST(BadInput, TimeGoingBackwards)
{
	std::string text = lines(20) + "0.01,0,0,1\n";
	const std::string m = error_of<InputError>(text);
	EXPECT_NE(m.find("does not increase"), std::string::npos) << m;
}

TEST(BadInput, BadColumnDeclarations)
{
	auto bad = [](const char *spec) {
		try {
			parse_columns(spec);
		} catch (const UsageError &e) {
			return std::string(e.what());
		}
		return std::string();
	};
	EXPECT_NE(bad("t,ax,ay").find("ax, ay, az"), std::string::npos);
	EXPECT_NE(bad("t,ax,ay,az,gx").find("gx, gy, gz"), std::string::npos);
	EXPECT_NE(bad("t,ax,ay,az,ax").find("twice"), std::string::npos);
	EXPECT_NE(bad("t,ax,ay,az,foo").find("unknown column"), std::string::npos);
}

TEST(BadInput, MissingFileAndDirectory)
{
	try {
		read_text("/nonexistent/x.csv", {}, resolve_units({}));
		FAIL();
	} catch (const Error &e) {
		EXPECT_EQ(e.code(), kExitNoInput);
	}
	try {
		read_text("/tmp", {}, resolve_units({}));
		FAIL();
	} catch (const Error &e) {
		EXPECT_EQ(e.code(), kExitNoInput);
	}
}

TEST(Input, FileReaderMatchesTheMemoryParserAcrossBufferBoundaries)
{
	// More than the 1 MiB read window, last line without a newline.
	std::string text = "t ax ay az\n";
	char b[96];
	for (int i = 0; i < 40000; ++i) {
		std::snprintf(b, sizeof b, "%.6f %.9f %.9f %.9f\n", i / 200.0, std::sin(i * 0.1),
		              0.5, -0.25);
		text += b;
	}
	text.pop_back();
	const std::string path = testing::TempDir() + "/mpcal_big.txt";
	FILE *f = std::fopen(path.c_str(), "w");
	std::fwrite(text.data(), 1, text.size(), f);
	std::fclose(f);
	const Series a = read_text(path, {}, resolve_units({}));
	const Series m = parse(text);
	ASSERT_EQ(a.size(), 40000u);
	ASSERT_EQ(a.size(), m.size());
	for (size_t i = 0; i < a.size(); ++i)
		ASSERT_EQ(a.acc[i], m.acc[i]) << i;
	EXPECT_EQ(sniff_format(path), InputFormat::Text);
}

TEST(Units, GravityInTheInputUnit)
{
	EXPECT_DOUBLE_EQ(gravity_in_unit(9.80665, AccelUnit::G), 1.0);
	EXPECT_DOUBLE_EQ(gravity_in_unit(9.80665, AccelUnit::MPS2), 9.80665);
	GravityOptions g;
	g.latitude_deg = 45.0;
	const Gravity lg = resolve_gravity(g);
	EXPECT_NEAR(lg.mps2, 9.80620, 1e-4); // WGS 84 normal gravity at 45 deg, sea level
	EXPECT_LT(gravity_in_unit(lg.mps2, AccelUnit::G), 1.0);
	GravityOptions bad;
	bad.gravity_mps2 = 1.0; // someone gave g in g
	EXPECT_THROW(resolve_gravity(bad), UsageError);
	EXPECT_TRUE(resolve_gravity({}).assumed);
	UnitOptions u;
	u.accel_unit = "furlongs";
	EXPECT_THROW(resolve_units(u), UsageError);
}
