// Text/CSV sessions: layouts, the fast number parser, units and time, and every
// kind of malformed input with its message.
#include "core/errors.hpp"
#include "core/input.hpp"
#include "core/text_input.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <gtest/gtest.h>
#include <random>
#include <sys/stat.h>
#include <thread>
#include <unistd.h>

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

// The file reader, made to split even a small file into two halves parsed at once.
// Named after the process: test runs of several build trees share the temp folder.
std::string temp_path(const char *name)
{
	return testing::TempDir() + "/" + std::to_string(::getpid()) + "_" + name;
}

std::string write_temp(const std::string &text, const char *name)
{
	const std::string path = temp_path(name);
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

Outcome read_split(const std::string &text, TextInputOptions t = {}, UnitOptions u = {},
                   unsigned chunks = 2)
{
	const std::string path = write_temp(text, "mpcal_split.csv");
	t.threads = 2;
	t.parallel_min_bytes = 0;
	t.parallel_chunks = chunks;
	Outcome o;
	try {
		o.s = read_text(path, t, resolve_units(u));
	} catch (const InputError &e) {
		o.error = e.what();
	}
	std::remove(path.c_str());
	return o;
}

// The memory parser (one pass, general path only) under the file's name: the reference.
Outcome parse_ref(const std::string &text, TextInputOptions t = {}, UnitOptions u = {})
{
	const std::string path = temp_path("mpcal_split.csv");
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

// The chunked file reader gives exactly what the one-pass memory parser gives: the same
// error message (line numbers included), or the same samples bit for bit; in 2 chunks
// (the seam tests below place errors at its one seam), 3 and 16 (which thread takes
// which chunk then varies from run to run).
void expect_same(const std::string &text, TextInputOptions t = {}, UnitOptions u = {})
{
	const Outcome b = parse_ref(text, t, u);
	for (unsigned chunks : {2u, 3u, 16u}) {
		const Outcome a = read_split(text, t, u, chunks);
		EXPECT_EQ(a.error, b.error) << chunks << " chunks";
		if (!a.error.empty() || !b.error.empty())
			continue;
		EXPECT_EQ(a.s.size(), b.s.size());
		EXPECT_TRUE(same_bits(a.s.t, b.s.t));
		EXPECT_TRUE(same_bits(a.s.acc, b.s.acc));
		EXPECT_TRUE(same_bits(a.s.gyr, b.s.gyr));
		EXPECT_TRUE(same_bits(a.s.temp, b.s.temp));
		EXPECT_EQ(a.s.skipped_lines, b.s.skipped_lines);
		EXPECT_EQ(a.s.gaps, b.s.gaps);
	}
}

// Where the reader splits a file in 2 chunks: after the first newline at or after byte
// size/2 - 1.
size_t split_of(const std::string &text)
{
	return text.find('\n', text.size() / 2 - 1) + 1;
}

size_t line_of(const std::string &text, size_t offset) // 1-based line at a byte offset
{
	return static_cast<size_t>(
	           std::count(text.begin(), text.begin() + static_cast<long>(offset), '\n')) +
	       1;
}

// Lines of one width (t < 10 s), so that replacing a line by one of the same length
// leaves the split where it was.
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

// Replaces the line starting at byte offset `at` by `line`, padded with trailing spaces
// to the old length (the parser ignores trailing blanks).
std::string replace_line(std::string text, size_t at, std::string line)
{
	const size_t end = text.find('\n', at);
	EXPECT_LE(line.size(), end - at);
	line.resize(end - at, ' ');
	return text.replace(at, end - at, line);
}

size_t start_of_line_before(const std::string &text, size_t at)
{
	return text.rfind('\n', at - 2) + 1;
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

TEST(TextInput, RateAndGapsFromTheMedianStep)
{
	// Long sessions take the counting path of the median, short ones the full selection;
	// both give the rate from the median step and count the steps over 1.5 of it.
	for (int n : {300, 9000}) {
		std::string text;
		char b[96];
		double t = 0;
		int gaps = 0;
		for (int i = 0; i < n; ++i) {
			// A jittered 200 Hz clock, a 3-sample hole every 997 samples, and a few
			// steps just under the gap threshold (1.5 periods) that are not gaps.
			t += i % 997 == 996 ? (++gaps, 0.02) : i % 89 == 0 ? 0.0074 : 0.005;
			std::snprintf(b, sizeof b, "%.4f,0.01,-0.02,1\n", t);
			text += b;
		}
		const Series s = parse(text);
		EXPECT_NEAR(s.rate_hz, 200.0, 1e-6) << n;
		EXPECT_EQ(s.gaps, static_cast<size_t>(gaps)) << n;
	}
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
	const std::string path = temp_path("mpcal_big.txt");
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
	std::remove(path.c_str());
}

TEST(Input, PipeNeedsAnExplicitFormatAndLosesNothing)
{
	// Sniffing would consume the start of a pipe: the reader opening it again lost the
	// first 8 KiB. Now a pipe needs --format, and then every sample arrives.
	const std::string path = temp_path("mpcal_fifo");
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

// ---- The two-thread file reader: same results and messages as the one-pass parser.

TEST(SplitReader, ErrorsExactlyAtTheSeamHaveTheirLineNumbers)
{
	const std::string base = "t,ax,ay,az\n" + fixed_lines(400);
	const size_t split = split_of(base);
	ASSERT_GT(split, base.size() / 3);
	const std::string bad[] = {
	    "1.000000,0.5,x,0.75",        // garbage
	    "1.000000,0.5,1e999,0.75",    // not finite
	    "1.000000,0.5,,0.75",         // empty field
	    "1.000000,0.5,0.25",          // truncated
	    "1.000000,0.5,0.25,0.75,1,2", // too many fields
	    "1.000000,nan,0.25,0.75",     // NaN
	};
	// The second half's first line, the first half's last, the line after the seam, and
	// the first data line.
	const size_t where[] = {split, start_of_line_before(base, split),
	                        base.find('\n', split) + 1, 11};
	for (const auto &b : bad)
		for (size_t at : where) {
			const std::string text = replace_line(base, at, b);
			ASSERT_EQ(split_of(text), split);
			const Outcome a = read_split(text);
			const std::string want = ":" + std::to_string(line_of(text, at)) + ": ";
			EXPECT_NE(a.error.find(want), std::string::npos)
			    << a.error << " want " << want;
			expect_same(text);
			TextInputOptions skip;
			skip.skip_bad_lines = true;
			expect_same(text, skip);
			EXPECT_EQ(read_split(text, skip).s.skipped_lines, 1u) << b;
		}
}

TEST(SplitReader, TimeOrderIsCheckedAcrossTheSeam)
{
	const std::string base = fixed_lines(400);
	const size_t split = split_of(base);
	const size_t prev = start_of_line_before(base, split);
	// The second half's first time equals the first half's last.
	std::string text = base;
	text.replace(split, 8, base.substr(prev, 8));
	const Outcome a = read_split(text);
	EXPECT_NE(
	    a.error.find("does not increase (line " + std::to_string(line_of(text, prev)) + " had"),
	    std::string::npos)
	    << a.error;
	EXPECT_NE(a.error.find(":" + std::to_string(line_of(text, split)) + ": "),
	          std::string::npos)
	    << a.error;
	expect_same(text);
	// The same after a skipped bad line that opens the second half.
	TextInputOptions skip;
	skip.skip_bad_lines = true;
	std::string t2 = replace_line(base, split, "bad");
	const size_t next = base.find('\n', split) + 1;
	t2.replace(next, 8, base.substr(prev, 8));
	expect_same(t2, skip);
	EXPECT_NE(read_split(t2, skip).error.find("does not increase"), std::string::npos);
	// Backwards inside the second half: both line numbers are absolute.
	std::string t3 = base;
	const size_t late = base.find('\n', split + 200) + 1;
	t3.replace(late, 8, "0.000000");
	expect_same(t3);
	EXPECT_NE(read_split(t3).error.find(":" + std::to_string(line_of(t3, late)) + ": "),
	          std::string::npos);
}

TEST(SplitReader, TheFirstHalfsErrorWinsOverTheSecondsEvenWhenSkipped)
{
	const std::string base = fixed_lines(400);
	const size_t split = split_of(base);
	std::string text = replace_line(base, 0, "0.000000,0.5,x,0.75");
	text = replace_line(text, split, "0.000000,0.5,y,0.75");
	const Outcome a = read_split(text);
	EXPECT_NE(a.error.find(":1: field 3 is not a number: 'x'"), std::string::npos) << a.error;
	expect_same(text);
	TextInputOptions skip;
	skip.skip_bad_lines = true;
	expect_same(text, skip);
	EXPECT_EQ(read_split(text, skip).s.skipped_lines, 2u);
}

TEST(SplitReader, LayoutsAndLineEndingsGiveTheSameSamples)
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
	std::string commented = plain;
	commented.insert(split_of(plain), "# a comment right at the seam\n\n% and more\n");
	expect_same(commented);
	// Only comments in the first half: the layout is known too late for a second thread.
	std::string late = std::string(4000, '#') + "\n" + plain.substr(0, 2000);
	expect_same(late);
	// Seven columns with temperature: lines longer than the SIMD path's 64 bytes.
	TextInputOptions seven;
	seven.columns = "t,ax,ay,az,gx,gy,gz,temp";
	expect_same(edit(plain, "\n", ",12.345678,-23.456789,34.567890,25.5\n"), seven);
	// Raw counts with an offset.
	UnitOptions u;
	u.accel_unit = "counts";
	u.accel_offset = 32768;
	u.accel_lsb = 0.002;
	expect_same(edit(plain, "0.250000", "32768"), {}, u);
	// A file under the threshold is read in one pass, with the same result.
	TextInputOptions one;
	one.parallel_min_bytes = UINT64_MAX;
	const std::string path = write_temp(plain, "mpcal_one.csv");
	EXPECT_TRUE(same_bits(read_text(path, one, resolve_units({})).acc, parse_ref(plain).s.acc));
	std::remove(path.c_str());
}

TEST(SplitReader, FastPathsRoundExactlyLikeStrtod)
{
	std::vector<std::string> nums = {"0",
	                                 "-0",
	                                 "-0.0",
	                                 "5.",
	                                 ".5",
	                                 "-.5",
	                                 "1.5",
	                                 "+1.5",
	                                 "1e5",
	                                 "1.5E-3",
	                                 "0.1",
	                                 "0.3",
	                                 "123456789012345",
	                                 "1234567890123456",
	                                 "12345678.1234567",
	                                 "123456789.123456",
	                                 "0.123456789",
	                                 "0.12345678",
	                                 "87654321.8765432",
	                                 "9007199254740993",
	                                 "9007199254740992.0",
	                                 "2.2250738585072014e-308",
	                                 "00000000000000000001.5",
	                                 "1.000000000000000000001",
	                                 "999999999999999.9",
	                                 "-99999999.9999999",
	                                 "4.35",
	                                 "0.000001",
	                                 "-0.000001",
	                                 "1234567.",
	                                 "00.5",
	                                 "-00000000.00000001",
	                                 "12345678.12345678",
	                                 "99999999.99999999",
	                                 "-9999999.99999999",
	                                 "1.0000000000000001"};
	std::mt19937_64 rng(7);
	std::uniform_real_distribution<double> U(-20, 20);
	std::uniform_int_distribution<int> E(-30, 30);
	const char *fmts[] = {"%.6f", "%.17g", "%.9e", "%.3f", "%.15g", "%.4e", "%.8f", "%.1f"};
	char b[64];
	for (int i = 0; i < 4000; ++i) {
		std::snprintf(b, sizeof b, fmts[i % 8], U(rng) * std::pow(10.0, E(rng) / 10));
		nums.push_back(b);
	}
	for (const char *sep : {",", " "}) {
		std::string text;
		for (size_t i = 0; i < nums.size(); ++i)
			text += std::to_string(i) + sep + nums[i] + sep + "0" + sep +
			        nums[nums.size() - 1 - i] + "\n";
		const Outcome o = read_split(text, {}, {}, 8);
		ASSERT_EQ(o.error, "");
		ASSERT_EQ(o.s.size(), nums.size());
		for (size_t i = 0; i < nums.size(); ++i) {
			const double w = std::strtod(nums[i].c_str(), nullptr);
			const double z = std::strtod(nums[nums.size() - 1 - i].c_str(), nullptr);
			ASSERT_EQ(std::memcmp(&o.s.acc[i][0], &w, sizeof w), 0)
			    << nums[i] << " -> " << o.s.acc[i][0];
			ASSERT_EQ(std::memcmp(&o.s.acc[i][2], &z, sizeof z), 0)
			    << nums[nums.size() - 1 - i] << " -> " << o.s.acc[i][2];
		}
	}
}

TEST(SplitReader, MalformedNumbersAnywhereGiveTheOnePassMessages)
{
	// Not padded, so each bad line meets the fast paths first, on the lines around the
	// seam (both halves) and the first line.
	const std::string base = fixed_lines(300);
	const char *bad[] = {"1.2.3",
	                     "--1",
	                     "1-2",
	                     "-",
	                     ".",
	                     "1e",
	                     "0x10",
	                     "inf",
	                     "1,,2",
	                     "1 ,2",
	                     "12345678901234567890123",
	                     "5e-400",
	                     "1e400",
	                     "1\r2",
	                     "\xc2\xb5",
	                     "1.5-",
	                     "-1.5.",
	                     "1..5",
	                     "+-1",
	                     "1e+",
	                     "0.5 0.5",
	                     "0.5\t"};
	const size_t split = split_of(base);
	std::vector<size_t> at = {0};
	for (size_t p = start_of_line_before(base, start_of_line_before(base, split)), k = 0; k < 5;
	     ++k, p = base.find('\n', p) + 1)
		at.push_back(p);
	const char *joined[] = {"0.2x0.7",  "0.2-0.7",    "0.2:0.7",
	                        "0.2\r0.7", "0.2\r\r0.7", "0.2,\r0.7"};
	auto each = [&](const char *f, const char *before, const char *after) {
		for (size_t a : at) {
			const size_t end = base.find('\n', a);
			std::string text = base;
			text.replace(a + 9, end - a - 9,
			             before + std::string(f) + after); // keeps its time
			expect_same(text);
			TextInputOptions skip;
			skip.skip_bad_lines = true;
			expect_same(text, skip);
		}
	};
	for (const char *f : bad) {
		each(f, "", ",0.2,0.7");
		each(f, "0.2,0.7,", "");
	}
	for (const char *f : joined) { // one bad field that a lax parser would take for two
		each(f, "0.5,", "");
		each(f, "", ",0.5");
	}
}
