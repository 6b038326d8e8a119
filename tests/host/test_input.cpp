// Text/CSV sessions: layouts, the number grammar, units and time, the file reader, and
// every kind of malformed input with its message.
#include "core/detect.hpp"
#include "core/errors.hpp"
#include "core/input.hpp"
#include "core/plain_line.hpp"
#include "core/quote.hpp"
#include "core/text_input.hpp"

#include "temp_path.hpp"

extern "C" {
#include "mpcal/adis16350_regs.h"
#include "mpcal/physics.h"
}

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <gtest/gtest.h>
#include <random>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>
#include <vector>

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

std::string write_temp(const std::string &text, const char *name)
{
	const std::string path = per_process_temp_path(name);
	FILE *f = std::fopen(path.c_str(), "wb");
	EXPECT_TRUE(f != nullptr);
	std::fwrite(text.data(), 1, text.size(), f);
	std::fclose(f);
	return path;
}

struct Outcome {
	std::string error;
	Series s;
};

// The file reader on the text, written to a temporary file.
Outcome read_file(const std::string &text, TextInputOptions t = {}, UnitOptions u = {})
{
	const std::string path = write_temp(text, "mpcal_file.csv");
	Outcome o;
	try {
		o.s = read_text(path, t, resolve_units(u));
	} catch (const InputError &e) {
		o.error = e.what();
	}
	std::remove(path.c_str());
	return o;
}

// The memory parser under the file's name.
Outcome parse_ref(const std::string &text, TextInputOptions t = {}, UnitOptions u = {})
{
	const std::string path = per_process_temp_path("mpcal_file.csv");
	Outcome o;
	try {
		o.s = parse_text(text.data(), text.size(), path, t, resolve_units(u));
	} catch (const InputError &e) {
		o.error = e.what();
	}
	return o;
}

template <class T> bool same_bits(const std::vector<T> &a, const std::vector<T> &b)
{
	return a.size() == b.size() &&
	       (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

// The file reader gives exactly what the memory parser gives: the same error message,
// or the same samples bit for bit.
void expect_same(const std::string &text, TextInputOptions t = {}, UnitOptions u = {})
{
	const Outcome a = read_file(text, t, u), b = parse_ref(text, t, u);
	EXPECT_EQ(a.error, b.error);
	if (!a.error.empty() || !b.error.empty())
		return;
	EXPECT_EQ(a.s.size(), b.s.size());
	EXPECT_TRUE(same_bits(a.s.t, b.s.t));
	EXPECT_TRUE(same_bits(a.s.acc, b.s.acc));
	EXPECT_TRUE(same_bits(a.s.gyr, b.s.gyr));
	EXPECT_TRUE(same_bits(a.s.temp, b.s.temp));
	EXPECT_EQ(a.s.skipped_lines, b.s.skipped_lines);
	EXPECT_EQ(a.s.gaps, b.s.gaps);
}

// Lines of one width, t < 10 s.
std::string fixed_lines(int n)
{
	std::string s;
	char b[128];
	for (int i = 0; i < n; ++i) {
		std::snprintf(b, sizeof b, "%.6f,%.6f,%.6f,%.6f\n", i * 0.005,
		              0.5 + 0.001 * (i % 7), 0.25, 0.75);
		s += b;
	}
	return s;
}

// A session of 30 lines whose line 5 has `field` as its third field.
std::string with_field(const std::string &field, const char *sep = ",")
{
	std::string s;
	char b[128];
	for (int i = 0; i < 30; ++i) {
		std::snprintf(b, sizeof b, "%.3f%s0.5%s%s%s0.75\n", i * 0.005, sep, sep,
		              i == 4 ? field.c_str() : "0.25", sep);
		s += b;
	}
	return s;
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

// With commas between the fields a blank does not split one: a unit after a time name
// ("time [ms]"), a text with blanks, an array of blank-separated numbers in a skipped
// column; a used column holding two numbers is not a number.
TEST(TextInput, CommaSeparatedFieldsMayHoldBlanks)
{
	std::string text = "time [ms], note, ax, ay, az, cov\n";
	for (int i = 0; i < 15; ++i)
		text += std::to_string(5 * i) + " , a b c, 0.0" + std::to_string(i) +
		        ",-0.02 , 1, 0 0 0\n";
	const Series s = parse(text);
	ASSERT_EQ(s.size(), 15u);
	EXPECT_DOUBLE_EQ(s.t[2], 0.010);
	EXPECT_DOUBLE_EQ(s.acc[2][0], 0.02);
	const Outcome bad = parse_ref("t,ax,ay,az\n0,1 2,0,1\n");
	EXPECT_NE(bad.error.find(":2: field 2 is not a number: '1 2'"), std::string::npos)
	    << bad.error;
	// blanks alone still separate when the first line has no comma
	const Series b = parse("t ax ay az\n" + lines(15, "%g %g %g %g\n"));
	EXPECT_EQ(b.size(), 15u);
}

TEST(TextInput, NumbersRoundExactlyLikeStrtod)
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

TEST(TextInput, RateJitterAndGapsFromTheMedianStep)
{
	// A 200 Hz clock with steps jittered by up to +-50 %, lost samples (a 20 ms step),
	// steps just under the gap threshold (max(5 periods, 0.1 s)) and real holes of
	// 0.15 s: the rate is the median step's, only the holes are gaps.
	for (int n : {300, 9000, 200000}) {
		std::string text;
		char b[96];
		double t = 0;
		int gaps = 0;
		std::mt19937 rng(7);
		std::uniform_real_distribution<double> U(-0.5, 0.5);
		for (int i = 0; i < n; ++i) {
			double step = 0.005 * (1.0 + U(rng));
			if (i % 997 == 996)
				step = (++gaps, 0.15);
			else if (i % 89 == 0)
				step = 0.02;
			else if (i % 1499 == 0)
				step = 0.099;
			t += step;
			std::snprintf(b, sizeof b, "%.6f,0.01,-0.02,1\n", t);
			text += b;
		}
		const Series s = parse(text);
		EXPECT_NEAR(s.rate_hz, 200.0, 2.0) << n;
		EXPECT_EQ(s.gaps, static_cast<size_t>(gaps)) << n;
		EXPECT_NEAR(s.gap_s, 0.15 * gaps, 1e-6) << n;
		EXPECT_NEAR(s.jitter_s, 0.005 * 0.5 * 1.4826 / 2, 0.0004) << n; // uniform's MAD
		EXPECT_GT(s.max_step_s, n > 1500 ? 0.098 : 0.019) << n;
		if (gaps) {
			EXPECT_NEAR(s.gap_list[0].step, 0.15, 1e-6) << n;
		}
	}
	EXPECT_DOUBLE_EQ(gap_threshold_s(0.005), 0.1);
	EXPECT_DOUBLE_EQ(gap_threshold_s(0.1), 0.5);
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
	// More than two of the 2 MiB mapped windows (and the 1 MiB read window of a pipe),
	// lines of the short and the general path, CRLF among them, the last line without
	// a newline.
	std::string text = "t ax ay az\n";
	char b[96];
	for (int i = 0; i < 120000; ++i) {
		if (i % 997 == 0)
			text += "# a comment\n";
		std::snprintf(b, sizeof b,
		              i % 101 == 0 ? "%.6f  %.9e %.9f %.9f\r\n" : "%.6f %.9f %.9f %.9f\n",
		              i / 200.0, std::sin(i * 0.1), 0.5, -0.25);
		text += b;
	}
	text.pop_back();
	const std::string path = per_process_temp_path("mpcal_big.txt");
	FILE *f = std::fopen(path.c_str(), "w");
	std::fwrite(text.data(), 1, text.size(), f);
	std::fclose(f);
	const Series a = read_text(path, {}, resolve_units({}));
	const Series m = parse(text);
	ASSERT_EQ(a.size(), 120000u);
	ASSERT_EQ(a.size(), m.size());
	for (size_t i = 0; i < a.size(); ++i) {
		ASSERT_EQ(a.acc[i], m.acc[i]) << i;
		ASSERT_EQ(a.t[i], m.t[i]) << i;
	}
	EXPECT_EQ(sniff_format(path), InputFormat::Text);
	std::remove(path.c_str());
}

TEST(Input, PipeNeedsAnExplicitFormatAndLosesNothing)
{
	// Sniffing would consume the start of a pipe: the reader opening it again lost the
	// first 8 KiB. Now a pipe needs --format, and then every sample arrives.
	const std::string path = per_process_temp_path("mpcal_fifo");
	std::remove(path.c_str());
	ASSERT_EQ(::mkfifo(path.c_str(), 0600), 0);
	std::string text = "t,ax,ay,az\n";
	char b[96];
	for (int i = 0; i < 5000; ++i) {
		std::snprintf(b, sizeof b, "%.6f,0.010000,-0.020000,1.000000\n", i / 200.0);
		text += b;
	}
	InputOptions o;
	try {
		read_input(path, o);
		ADD_FAILURE() << "sniffed a pipe";
	} catch (const UsageError &e) {
		EXPECT_NE(std::string(e.what()).find("--format"), std::string::npos) << e.what();
	}
	std::thread writer([&] {
		FILE *f = std::fopen(path.c_str(), "wb");
		if (f) {
			std::fwrite(text.data(), 1, text.size(), f);
			std::fclose(f);
		}
	});
	o.format = InputFormat::Text;
	const Series s = read_input(path, o);
	writer.join();
	EXPECT_EQ(s.size(), 5000u);
	EXPECT_DOUBLE_EQ(s.t[0], 0.0);
	std::remove(path.c_str());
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

TEST(Input, TooLongALineIsNotATextSession)
{
	const Outcome o = read_file(fixed_lines(3) + std::string((1 << 20) + 10, '1') + "\n");
	EXPECT_NE(o.error.find(": line 4 is longer than 1 MiB"), std::string::npos) << o.error;
}

TEST(Input, FileReaderLayoutsAndLineEndingsGiveTheMemoryParsersSamples)
{
	const std::string plain = fixed_lines(300);
	auto edit = [](std::string s, const std::string &from, const std::string &to) {
		for (size_t i = s.find(from); i != std::string::npos;
		     i = s.find(from, i + to.size()))
			s.replace(i, from.size(), to);
		return s;
	};
	expect_same(plain);
	expect_same("t,ax,ay,az\n" + plain);
	expect_same("# comment\n\nt ax ay az\n" + edit(plain, ",", " "));
	expect_same(edit(plain, "\n", "\r\n"));      // CRLF
	expect_same(edit(plain, ",", "\t"));         // tabs
	expect_same(edit(plain, ",", "  "));         // runs of spaces
	expect_same(edit(plain, ",", ", "));         // comma and space
	expect_same(edit(plain, ",", ";"));          // semicolons
	expect_same(edit(plain, ",0.25", ",-0.25")); // negative fields
	expect_same(" " + edit(plain, "\n", " \n")); // leading and trailing blanks
	std::string no_nl = plain;
	no_nl.pop_back(); // no newline at the end of the file
	expect_same(no_nl);
	expect_same(std::string(4000, '#') + "\n% more\n" + plain); // comments first
	TextInputOptions seven;
	seven.columns = "t,ax,ay,az,gx,gy,gz,temp";
	expect_same(edit(plain, "\n", ",12.345678,-23.456789,34.567890,25.5\n"), seven);
	UnitOptions u;
	u.accel_unit = "counts";
	u.accel_offset = 32768;
	u.accel_lsb = 0.002;
	expect_same(edit(plain, "0.250000", "32768"), {}, u);
	TextInputOptions skip;
	skip.skip_bad_lines = true;
	expect_same(edit(plain, "0.250000", "x"));
	expect_same(plain + "1.5,0.5,x,0.75\n" + fixed_lines(3), skip);
}

// ---- The number grammar (host/README.md, Input): which fields are numbers, and that
// their value is strtod's, bit for bit.

TEST(NumberGrammar, AcceptedFormsHaveStrtodsValue)
{
	const char *nums[] = {
	    "0", "-0", "-0.0", "+0", "5.", ".5", "-.5", "+.5", "1.5", "+1.5", "-1.5",
	    // exponents
	    "1e5", "1E5", "1e+5", "1e-5", "1.5E-3", "-2.5e-3", "+2.5e+03", ".5e1", "5.e-1", "1e0",
	    "1e000000000000000000005", "0e999999", "1e22", "1e23", "1e-22", "1e-23",
	    // near the ends of the double range: the largest, subnormals, the smallest
	    "1.7976931348623157e308", "2.2250738585072014e-308", "2.2250738585072011e-308",
	    "1e-310", "4.9e-324", "2.4703282292062328e-324",
	    // decimals of every length, and halfway cases
	    "0.1", "0.3", "4.35", "0.000001", "-0.000001", "1234567.", "00.5", "-00000000.00000001",
	    "0.12345678", "0.123456789", "12345678.12345678", "123456789012345", "1234567890123456",
	    "999999999999999.9", "9007199254740993", "9007199254740992.0",
	    "9007199254740993.0000000000000001", "1.0000000000000001",
	    // long digit strings: more digits than a double holds
	    "00000000000000000001.5", "1.000000000000000000001", "123456789012345678901234567890",
	    "123456789012345678901234567890e-10",
	    "0.1000000000000000055511151231257827021181583404541015625",
	    "3.14159265358979323846264338327950288419716939937510582097494459230781640628"};
	for (const char *sep : {",", " ", "\t", ", "})
		for (const char *num : nums) {
			SCOPED_TRACE(std::string(num) + " with '" + sep + "'");
			const Outcome o = parse_ref(with_field(num, sep));
			ASSERT_EQ(o.error, "");
			const double want = std::strtod(num, nullptr);
			EXPECT_EQ(std::memcmp(&o.s.acc[4][1], &want, sizeof want), 0)
			    << o.s.acc[4][1];
			// The same number last on its line, and before a CRLF.
			const Outcome last = parse_ref(with_field("0.25", sep) + "1" + sep + "0" +
			                               sep + "0" + sep + num + "\r\n");
			ASSERT_EQ(last.error, "");
			EXPECT_EQ(std::memcmp(&last.s.acc.back()[2], &want, sizeof want), 0);
		}
}

// Plain decimals of every length up to 20 digits, the point anywhere, either sign
// (the reader's short path for them ends at 19 digits and at 2^53), each strtod's
// value bit for bit.
TEST(NumberGrammar, PlainDecimalsOfEveryLengthHaveStrtodsValue)
{
	std::mt19937_64 rng(7);
	std::string text;
	std::vector<double> want;
	for (int i = 0; i < 4000; ++i) {
		const int nd = 1 + i % 20;
		std::string d;
		for (int k = 0; k < nd; ++k)
			d += static_cast<char>('0' + rng() % 10);
		if (i % 7 == 0) // mantissas just around 2^53
			d = std::to_string((uint64_t{1} << 53) - 2 + rng() % 5);
		const size_t dot = rng() % (d.size() + 2);
		if (dot <= d.size())
			d.insert(dot, ".");
		if (d == ".")
			d = "0.";
		const char *sign[] = {"", "-", "+"};
		d = sign[rng() % 3] + d;
		want.push_back(std::strtod(d.c_str(), nullptr));
		text += std::to_string(i) + "," + d + ",0,1\n";
	}
	const Series s = parse(text);
	ASSERT_EQ(s.size(), want.size());
	for (size_t i = 0; i < want.size(); ++i)
		ASSERT_EQ(std::memcmp(&s.acc[i][0], &want[i], sizeof(double)), 0)
		    << "line " << i + 1 << ": " << s.acc[i][0] << " vs " << want[i];
}

// The reader's short path for plain lines (core/plain_line.hpp) against its general
// path: each line also written with a blank after every comma, which only the general
// path takes, over random numbers of every form the grammar accepts (signs, a leading
// '+', '.5', '5.', exponents, mantissas of up to 30 digits, CRLF ends). Both give the
// same samples bit for bit, each strtod's value, and the short path takes the lines of
// plain decimals.
TEST(NumberGrammar, ShortPathGivesTheGeneralPathsValues)
{
	std::mt19937_64 rng(11);
	std::uniform_real_distribution<double> U(0, 1);
	const auto digits = [&](int n) {
		std::string d;
		for (int k = 0; k < n; ++k)
			d += static_cast<char>('0' + rng() % 10);
		return d;
	};
	const auto number = [&](int kind) {
		const char *sign[] = {"", "-", "+"};
		char b[64];
		const double v = U(rng) * std::pow(10.0, static_cast<int>(rng() % 9) - 4);
		switch (kind) {
		case 0: // what loggers write
			std::snprintf(b, sizeof b, "%.*f", static_cast<int>(rng() % 10), v);
			return sign[rng() % 3] + std::string(b);
		case 1: { // the point anywhere, leading zeros, up to 20 digits
			std::string d = digits(1 + static_cast<int>(rng() % 20));
			d.insert(rng() % (d.size() + 1), ".");
			return sign[rng() % 3] + (d == "." ? std::string("0.") : d);
		}
		case 2: // a point first or last
			return sign[rng() % 3] +
			       (rng() % 2 ? "." + digits(1 + static_cast<int>(rng() % 9))
			                  : digits(1 + static_cast<int>(rng() % 9)) + ".");
		case 3: // exponents
			std::snprintf(b, sizeof b, rng() % 2 ? "%.9e" : "%.3E", v);
			return sign[rng() % 3] + std::string(b);
		case 4: // more digits than a double holds
			return sign[rng() % 3] + digits(1 + static_cast<int>(rng() % 3)) + "." +
			       digits(15 + static_cast<int>(rng() % 15));
		default:
			std::snprintf(b, sizeof b, "%.17g", v);
			return sign[rng() % 3] + std::string(b);
		}
	};
	std::string plain = "t,ax,ay,az\n", spaced = plain;
	std::vector<double> want;
	size_t short_path = 0, plain_lines = 0;
	for (int i = 0; i < 6000; ++i) {
		char t[32];
		std::snprintf(t, sizeof t, "%.6f", 100.0 + i * 0.005);
		std::string f[3];
		bool all_plain = true;
		for (auto &x : f) {
			const int kind = rng() % 2 ? 0 : static_cast<int>(rng() % 6);
			x = number(kind);
			all_plain &= kind == 0 || kind == 2;
			want.push_back(std::strtod(x.c_str(), nullptr));
		}
		const char *end = i % 3 == 0 ? "\r\n" : "\n";
		const std::string line = std::string(t) + "," + f[0] + "," + f[1] + "," + f[2];
		plain += line + end;
		spaced += std::string(t) + ", " + f[0] + ", " + f[1] + ", " + f[2] + end;
		// the short path on the line alone, in a padded buffer as the reader's window
		const std::string buf = line + end + std::string(16, '5');
		const int role[] = {0, 1, 2, 3};
		double v[kColumnRoles];
		const bool took = parse_plain_line(buf.data(), buf.data() + line.size(),
		                                   buf.data() + buf.size(), role, 4, true, v);
		short_path += took;
		plain_lines += all_plain;
		if (all_plain) {
			EXPECT_TRUE(took) << line;
		}
		if (took) {
			for (int k = 0; k < 3; ++k)
				ASSERT_EQ(std::memcmp(&v[k + 1], &want[want.size() - 3 + k],
				                      sizeof(double)),
				          0)
				    << line;
		}
	}
	EXPECT_GT(plain_lines, 1000u);
	EXPECT_GE(short_path, plain_lines);
	const Outcome a = parse_ref(plain), b = parse_ref(spaced);
	ASSERT_EQ(a.error, "");
	ASSERT_EQ(b.error, "");
	ASSERT_EQ(a.s.size(), 6000u);
	EXPECT_TRUE(same_bits(a.s.t, b.s.t));
	EXPECT_TRUE(same_bits(a.s.acc, b.s.acc));
	for (size_t i = 0; i < a.s.size(); ++i)
		for (int k = 0; k < 3; ++k)
			ASSERT_EQ(std::memcmp(&a.s.acc[i][k], &want[3 * i + static_cast<size_t>(k)],
			                      sizeof(double)),
			          0)
			    << "line " << i + 2;
	// the file reader, through its window, the same
	expect_same(plain);
	// numbers that are not finite are refused by either path with the same message
	for (const char *bad : {"nan", "inf", "-inf", "+infinity", "NaN", "1e999", "-1e400"}) {
		const std::string p = "t,ax,ay,az\n" + lines(20) + "0.5,0.25," + bad + ",1\n",
		                  q = "t,ax,ay,az\n" + lines(20) + "0.5, 0.25, " + bad + ", 1\n";
		const std::string ea = parse_ref(p).error, eb = parse_ref(q).error;
		EXPECT_NE(ea.find("is not a finite number"), std::string::npos)
		    << bad << ": " << ea;
		EXPECT_EQ(ea, eb);
	}
}

// Lines the reader takes at their start (plain fields, then a newline or CRLF) among
// the lines it leaves to the general path: comments, empty lines, trailing blanks, a
// doubled CR, a text column first. The same samples as the session with a blank after
// every comma, and the same line numbers in messages.
TEST(NumberGrammar, PlainLinesAmongOthers)
{
	const char *tails[] = {"\n",   "\r\n",       " \n",        "\t\r\n",      "\r\r\n",
	                       "\n\n", "\n# note\n", "\n% note\n", "\n// note\n", "\n   \n"};
	std::string plain = "name,t,ax,ay,az\n", spaced = plain;
	for (int i = 0; i < 400; ++i) {
		char l[128], m[128];
		std::snprintf(l, sizeof l, "s%d,%.6f,%.6f,-%.6f,%.5f", i % 7, 100 + i * 0.005,
		              0.001 * i, 0.5 + 0.0003 * i, 1.0 - 0.0001 * i);
		std::snprintf(m, sizeof m, "s%d, %.6f, %.6f, -%.6f, %.5f", i % 7, 100 + i * 0.005,
		              0.001 * i, 0.5 + 0.0003 * i, 1.0 - 0.0001 * i);
		plain += std::string(l) + tails[i % 10];
		spaced += std::string(m) + tails[i % 10];
	}
	TextInputOptions t;
	t.columns = "_,t,ax,ay,az";
	const Outcome a = parse_ref(plain, t), b = parse_ref(spaced, t);
	ASSERT_EQ(a.error, "");
	ASSERT_EQ(b.error, "");
	ASSERT_EQ(a.s.size(), 400u);
	EXPECT_TRUE(same_bits(a.s.t, b.s.t));
	EXPECT_TRUE(same_bits(a.s.acc, b.s.acc));
	expect_same(plain, t);
	// a time that goes back, on a plain line after a comment: the same line number
	const std::string back = plain + "s1,100.5,0.1,0.2,0.3\n";
	const std::string e = parse_ref(back, t).error;
	EXPECT_NE(
	    e.find(":" + std::to_string(std::count(back.begin(), back.end(), '\n')) + ": time"),
	    std::string::npos)
	    << e;
	EXPECT_EQ(e, parse_ref(spaced + "s1, 100.5, 0.1, 0.2, 0.3\n", t).error);
}

// What the short path takes and what it leaves to the general path.
TEST(NumberGrammar, ShortPathTakesOnlyPlainLines)
{
	const auto take = [](const std::string &line, bool delimited = true, int fields = 4,
	                     std::vector<int> role = {0, 1, 2, 3}) {
		double v[kColumnRoles];
		for (const bool padded : {false, true}) {
			const std::string buf = line + "\n" + (padded ? std::string(16, '7') : "");
			const bool took =
			    parse_plain_line(buf.data(), buf.data() + line.size(),
			                     buf.data() + (padded ? buf.size() : line.size()),
			                     role.data(), fields, delimited, v);
			if (!took)
				return false;
		}
		return true;
	};
	EXPECT_TRUE(take("0.005000,-0.378122,0.008256,0.889997"));
	EXPECT_TRUE(take("1;-2.;+.5;3"));
	EXPECT_TRUE(take("1 2\t3,4", false));
	EXPECT_TRUE(take("1,abc,2,3,4", true, 5, {0, -1, 1, 2, 3}));
	EXPECT_TRUE(take("12345678.1234567,123456789012345,0.000000000000000001,9007199254740992"));
	for (const char *line : {"1,2,3",
	                         "1,2,3,4,5",
	                         "1,2,3,4,",
	                         ",1,2,3,4",
	                         "1,,2,3",
	                         "1 ,2,3,4",
	                         "1, 2,3,4",
	                         "1 2 3 4",
	                         "1,2,3,4e0",
	                         "1,2,3,\"4\"",
	                         "1,2,3,4x",
	                         "1,2,3,-",
	                         "1,2,3,.",
	                         "1,2,3,nan",
	                         "1,2,3,inf",
	                         "1,2,3,12345678901234567890",
	                         "1,2,3,9007199254740993",
	                         "1,2,3,1.5.2",
	                         "1,2,3,+-1",
	                         "1,2,3,4\r5"})
		EXPECT_FALSE(take(line)) << line;
	EXPECT_FALSE(take("1,a b,2,3,4", true, 5, {0, -1, 1, 2, 3}));
	EXPECT_FALSE(take("1,\"a\",2,3,4", true, 5, {0, -1, 1, 2, 3}));
	EXPECT_FALSE(take("1  2 3 4", false)); // two blanks: the general path's
}

TEST(NumberGrammar, WhatIsNotANumber)
{
	// A malformed field, a sign or exponent without digits, C's hex floats, thousands
	// separators, a second sign, glued fields, units.
	const char *bad[] = {"x",       "1.2.3",  "--1",   "1-2",      "-",       ".",
	                     "+",       "1e",     "1e+",   "1e-",      "e5",      ".e5",
	                     "1e5.5",   "0x10",   "1..5",  "+-1",      "++1",     "-+1",
	                     "1.5-",    "-1.5.",  "1_000", "\xc2\xb5", "0.2x0.7", "0.2-0.7",
	                     "0.2:0.7", "1e400x", "5g",    "1d5"};
	for (const char *f : bad) {
		const std::string m = parse_ref(with_field(f)).error;
		const std::string token = std::string(f).substr(0, std::strcspn(f, " "));
		// quoted: the micro sign shows as its bytes
		EXPECT_NE(m.find(":5: field 3 is not a number: '" + quote(token) + "'"),
		          std::string::npos)
		    << f << ": " << m;
		TextInputOptions skip;
		skip.skip_bad_lines = true;
		const Outcome o = parse_ref(with_field(f), skip);
		EXPECT_EQ(o.error, "") << f;
		EXPECT_EQ(o.s.size(), 29u) << f;
		EXPECT_EQ(o.s.skipped_lines, 1u) << f;
	}
}

TEST(NumberGrammar, NaNInfinityAndOutOfRangeAreNotFinite)
{
	// Beyond the double range either way (1e400, 5e-400) counts as infinite.
	for (const char *f :
	     {"nan", "NaN", "-nan", "nan(1)", "inf", "-inf", "+inf", "Infinity", "INF", "1e400",
	      "-1e400", "1.7976931348623159e308", "5e-400", "2.4703282292062327e-324"}) {
		const std::string m = parse_ref(with_field(f)).error;
		EXPECT_NE(m.find(":5: field 3 is not a finite number: '" + std::string(f) + "'"),
		          std::string::npos)
		    << f << ": " << m;
	}
}

TEST(NumberGrammar, SeparatorsBlanksAndEmptyFields)
{
	// ',' and ';' separate, with optional blanks around them; blanks alone separate too;
	// a ',' or ';' with nothing after it before the next one or the line's end leaves an
	// empty field.
	EXPECT_EQ(parse_ref(with_field("0.25 ")).error, "");
	EXPECT_EQ(parse_ref(with_field("0.25 \t")).error, "");
	auto error_has = [](const std::string &text, const std::string &what) {
		const std::string m = parse_ref(text).error;
		EXPECT_NE(m.find(what), std::string::npos) << what << ": " << m;
	};
	error_has(with_field("0.25,"), ":5: empty field 4");
	error_has(with_field("0.25 ; "), ":5: empty field 4");
	error_has(fixed_lines(12) + "1.5,0.5,0.25,0.75,\n", ":13: empty field 5");
	error_has(with_field("1;2"), ":5: expected 4 fields, got 5");
	// between commas a blank does not separate: two numbers there are no number
	for (const char *two : {"1 2", "0.2\r0.7", "0.2\t0.7"})
		error_has(with_field(two), ":5: field 3 is not a number: '" + quote(two) + "'");
	for (const char *two : {"1 2", "0.2\t0.7"})
		error_has(with_field(two, " "), ":5: expected 4 fields, got 5");
}

namespace
{

// A message fit for a terminal: no raw control byte, no flood.
void expect_quoted(const std::string &m, const std::string &what)
{
	EXPECT_FALSE(m.empty()) << what;
	for (const char c : m)
		EXPECT_FALSE(static_cast<unsigned char>(c) < 0x20 || c == 0x7F)
		    << what << ": raw control byte in: " << m;
	EXPECT_LT(m.size(), 600u) << what;
}

} // namespace

TEST(QuotedMessages, TextFieldsAndHeaderNamesAreQuotedAndCut)
{
	const std::string esc = "\x1b]0;owned\x07\x1b[2J";
	const std::string longf(5000, '7');
	const std::string longx = std::string(5000, 'x');
	std::string m = error_of<InputError>("t,ax,ay,az\n0,1," + esc + ",1\n");
	expect_quoted(m, "escape in a field");
	EXPECT_NE(m.find("'\\x1b]0'"), std::string::npos) << m; // ";" ends the field
	m = error_of<InputError>("t,ax,ay,az\n0,1," + longx + ",1\n");
	expect_quoted(m, "5000-character field");
	EXPECT_NE(m.find("... (5000 bytes)"), std::string::npos) << m;
	m = error_of<InputError>("t,ax,ay,az\n0,1," + longf + "e999999,1\n");
	expect_quoted(m, "5000-digit number");
	m = error_of<InputError>("t,ax," + esc + ",az\n0,1,1,1\n");
	expect_quoted(m, "escape in a header name");
	m = error_of<InputError>("t,ax," + longx + ",az\n0,1,1,1\n");
	expect_quoted(m, "5000-character header name");
	m = error_of<UsageError>("0,1,1,1\n", [&] {
		TextInputOptions t;
		t.columns = "t,ax,ay," + esc;
		return t;
	}());
	expect_quoted(m, "escape in --columns");
	try {
		parse_format(esc + longx);
		ADD_FAILURE();
	} catch (const UsageError &e) {
		expect_quoted(e.what(), "--format");
	}
}

TEST(QuotedMessages, CandumpLinesAreQuotedAndCut)
{
	const std::string esc = "\x1b[2J\x1b]0;owned\x07";
	const std::vector<std::string> bad = {
	    "(0000000001.000000) can0 18" + esc + "#00\n",
	    "(0000000001.000000) can0 181#0011" + esc + "\n",
	    "(0000000001.000000) can0 181#" + std::string(5000, 'A') + "\n",
	    "(0000000001." + std::string(5000, '1') + ") can0 181#00\n",
	};
	for (const std::string &line : bad) {
		const std::string path = write_temp(line, "mpcal_quote.log");
		InputOptions o;
		o.format = InputFormat::Candump;
		o.strict = true;
		try {
			read_input(path, o);
			ADD_FAILURE() << line.substr(0, 40);
		} catch (const InputError &e) {
			expect_quoted(e.what(), line.substr(0, 40));
		}
		std::remove(path.c_str());
	}
}

TEST(TextInput, AUtf8ByteOrderMarkBeforeTheHeaderIsSkipped)
{
	const Series s = parse("\xEF\xBB\xBFt,ax,ay,az\n" + lines(20));
	EXPECT_EQ(s.size(), 20u);
	// elsewhere it is not a header name, and shows as its bytes
	const std::string m = error_of<InputError>("t,\xEF\xBB\xBF"
	                                           "ax,ay,az\n" +
	                                           lines(20));
	EXPECT_NE(m.find("'\\xef\\xbb\\xbfax'"), std::string::npos) << m;
}

TEST(Input, SessionPathsAreOpenedWithoutBlockingAndRefusedByKind)
{
	// A FIFO with no writer: sniffing refuses it at once; a directory or a device is
	// refused by its kind, with or without --format.
	const std::string fifo = per_process_temp_path("mpcal_nowriter");
	std::remove(fifo.c_str());
	ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
	EXPECT_THROW(read_input(fifo, {}), UsageError);
	for (const InputFormat f :
	     {InputFormat::Auto, InputFormat::Text, InputFormat::Candump, InputFormat::Recording})
		for (const char *p : {"/tmp", "/dev/null"}) {
			InputOptions o;
			o.format = f;
			try {
				read_input(p, o);
				ADD_FAILURE() << p;
			} catch (const Error &e) {
				EXPECT_EQ(e.code(), kExitNoInput) << p << ": " << e.what();
				EXPECT_NE(std::string(e.what()).find(", not a regular file"),
				          std::string::npos)
				    << e.what();
			}
		}
	// with --format a FIFO is read as a stream once its writer comes
	std::thread writer([&] {
		FILE *f = std::fopen(fifo.c_str(), "wb");
		if (f) {
			std::fputs("(0000000001.000000) can0 123#00\n", f);
			std::fclose(f);
		}
	});
	InputOptions o;
	o.format = InputFormat::Candump;
	try {
		read_input(fifo, o);
		ADD_FAILURE();
	} catch (const InputError &e) {
		EXPECT_NE(std::string(e.what()).find("no adisd samples"), std::string::npos)
		    << e.what();
	}
	writer.join();
	std::remove(fifo.c_str());
}

// A session that starts still for 30 s, then poses 60 s apart: the head keeps the
// initial rest whole and stops soon after it, not at kHeadSamples.
TEST(DetectInput, TheHeadEndsWithTheInitialRest)
{
	std::mt19937 rng(7);
	std::normal_distribution<double> noise(0.0, 1e-3);
	std::string text = "t,ax,ay,az\n";
	char b[160];
	const double fs = 200.0;
	// still (x, y, z) for the given seconds, then a 2 s rotation about x by 90 deg
	double t = 0, angle = 0;
	const auto still = [&](double seconds) {
		for (int i = 0; i < static_cast<int>(seconds * fs); ++i, t += 1.0 / fs) {
			std::snprintf(b, sizeof b, "%.6f,%.6f,%.6f,%.6f\n", t, noise(rng),
			              std::sin(angle) + noise(rng), std::cos(angle) + noise(rng));
			text += b;
		}
	};
	const auto turn = [&]() {
		for (int i = 0; i < static_cast<int>(2 * fs); ++i, t += 1.0 / fs) {
			angle += M_PI / 2 / (2 * fs);
			std::snprintf(b, sizeof b, "%.6f,%.6f,%.6f,%.6f\n", t, noise(rng),
			              std::sin(angle) + noise(rng), std::cos(angle) + noise(rng));
			text += b;
		}
	};
	still(30);
	for (int k = 0; k < 2; ++k) {
		turn();
		still(60);
	}
	const std::string path = write_temp(text, "mpcal_head.csv");
	const DetectedInput r = detect_input(path, InputOptions{}, DetectOptions{});
	std::remove(path.c_str());
	ASSERT_FALSE(r.detection.intervals.empty());
	const Interval &rest = r.detection.intervals.front();
	EXPECT_LT(rest.t0, DetectedInput::kRestLatestStartS);
	EXPECT_GT(rest.t1 - rest.t0, 25.0);
	// all of the rest, and not the 30,000 samples of the session
	EXPECT_GE(r.head.t.size(), rest.i1);
	EXPECT_EQ(r.head.acc.size(), r.head.t.size());
	EXPECT_LT(r.head.t.size(), static_cast<size_t>(33 * fs));
	EXPECT_GT(r.series.samples, static_cast<size_t>(150 * fs));
	EXPECT_EQ(r.detection.kept_static(), 3u);
}

// The detector takes the session's name and units from the reader, which fills them in
// after the detector is made: the data sheet's noise in m/s2 for a session in m/s2, and
// the file named in the detector's errors.
TEST(DetectInput, TheDetectorTakesTheReadersNameAndUnits)
{
	std::mt19937 rng(3);
	std::normal_distribution<double> noise(0.0, 0.02);
	std::string text = "t,ax,ay,az\n";
	char b[160];
	for (int i = 0; i < 200 * 30; ++i) {
		std::snprintf(b, sizeof b, "%.3f,%.5f,%.5f,%.5f\n", i * 0.005, noise(rng),
		              noise(rng), 9.80665 + noise(rng));
		text += b;
	}
	const std::string path = write_temp(text, "mpcal_mps2.csv");
	InputOptions o;
	o.units.accel_unit = "m/s2";
	DetectOptions d;
	d.noise = NoiseReference::Datasheet;
	const DetectedInput r = detect_input(path, o, d);
	EXPECT_NE(r.detection.reference.find("0.0181 m/s2/sqrt(Hz)"), std::string::npos)
	    << r.detection.reference;
	EXPECT_NEAR(r.detection.accel_ref_std[0],
	            ADIS_ACCEL_NOISE_DENSITY_G_RTHZ * MPCAL_STANDARD_GRAVITY_MPS2 * 10.0, 1e-12);
	std::remove(path.c_str());

	const std::string short_path = write_temp(lines(60), "mpcal_short.csv");
	try {
		detect_input(short_path, InputOptions{}, DetectOptions{});
		ADD_FAILURE() << "no error";
	} catch (const InputError &e) {
		EXPECT_EQ(std::string(e.what()),
		          short_path + ": 60 samples is shorter than one 0.5 s detector window");
	}
	std::remove(short_path.c_str());
}

// Lines from..to of a still session "t,0.001,0.002,1.0" at 200 Hz, appended to path.
void append_still_lines(const std::string &path, int from, int to)
{
	FILE *f = std::fopen(path.c_str(), "ab");
	ASSERT_TRUE(f != nullptr);
	for (int i = from; i < to; ++i)
		std::fprintf(f, "%.3f,0.001,0.002,1.0\n", i * 0.005);
	std::fclose(f);
}

// A file cut short while a window of it is mapped: the process ends with the I/O
// error's exit code and names the file, instead of dying of SIGBUS.
TEST(InputDeathTest, AFileCutShortWhileReadNamesItself)
{
	GTEST_FLAG_SET(death_test_style, "threadsafe");
	const std::string path = per_process_temp_path("mpcal_cut.csv");
	std::remove(path.c_str());
	append_still_lines(path, 0, 400000);
	struct Cutter : SampleSink {
		std::string path;
		size_t n = 0;
		void add(const SessionSample &) override
		{
			if (++n == 1000 && ::truncate(path.c_str(), 0) != 0)
				std::abort();
		}
	};
	EXPECT_EXIT(
	    {
		    Series meta;
		    Cutter cut;
		    cut.path = path;
		    stream_text(path, TextInputOptions{}, resolve_units({}), meta, cut);
		    std::exit(0); // not reached: the rest of the window is gone
	    },
	    testing::ExitedWithCode(kExitIoErr),
	    "mpcal: .*mpcal_cut.csv: the file was cut short while it was read");
	std::remove(path.c_str());
}

// A log still being written grows while it is read: the lines written meanwhile are
// read too, through the mapped window as through a pipe's reads.
TEST(Input, AFileThatGrowsWhileReadIsReadToItsNewEnd)
{
	const std::string path = per_process_temp_path("mpcal_grow.csv");
	const int first = 30000;
	std::remove(path.c_str());
	append_still_lines(path, 0, first);
	struct Appender : SampleSink {
		std::string path;
		size_t n = 0;
		void add(const SessionSample &) override
		{
			if (++n != first - 5)
				return;
			append_still_lines(path, first, first + 100);
		}
	};
	Series meta;
	Appender grow;
	grow.path = path;
	stream_text(path, TextInputOptions{}, resolve_units({}), meta, grow);
	EXPECT_EQ(grow.n, static_cast<size_t>(first + 100));
	std::remove(path.c_str());
}

// A regular file whose size says 0 may still hold text (a file of /proc): it is read,
// not taken for empty.
TEST(Input, ARegularFileOfSizeZeroIsReadForWhatItHolds)
{
	struct stat st {
	};
	ASSERT_EQ(::stat("/proc/self/status", &st), 0);
	if (!S_ISREG(st.st_mode) || st.st_size != 0)
		GTEST_SKIP() << "/proc/self/status is not a regular file of size 0 here";
	try {
		read_text("/proc/self/status", TextInputOptions{}, resolve_units({}));
		ADD_FAILURE() << "no error";
	} catch (const InputError &e) {
		const std::string m = e.what();
		EXPECT_NE(m.find("header"), std::string::npos) << m; // its first line was read
		EXPECT_EQ(m.find("no samples"), std::string::npos) << m;
	}
}
