// candump -l writer and parser: golden lines, round trips, error cases, and
// cross-checks with can-utils' log2asc and python3-can when they are present.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "mpcal/can_layout.h"
#include "mpcal/candump.h"
#include "temp_path.hpp"
#include "util.hpp"

namespace
{

mpcal_can_frame frame(uint32_t id, std::vector<uint8_t> data, uint8_t flags = 0)
{
	mpcal_can_frame f;
	std::memset(&f, 0, sizeof(f));
	f.id = id;
	f.flags = flags;
	f.len = static_cast<uint8_t>(data.size());
	if (!data.empty())
		std::memcpy(f.data, data.data(), data.size());
	return f;
}

std::string fmt(uint64_t sec, uint32_t usec, const char *iface, const mpcal_can_frame &f)
{
	char buf[MPCAL_CANDUMP_LINE_MAX];
	int n = mpcal_candump_format(buf, sizeof(buf), sec, usec, iface, &f);
	if (n < 0)
		return "<error>";
	EXPECT_EQ(static_cast<size_t>(n), std::strlen(buf));
	return std::string(buf, static_cast<size_t>(n));
}

std::vector<uint8_t> seq_bytes(size_t n, uint8_t start = 0)
{
	std::vector<uint8_t> v(n);
	for (size_t i = 0; i < n; i++)
		v[i] = static_cast<uint8_t>(start + i);
	return v;
}

void expect_frame_eq(const mpcal_can_frame &a, const mpcal_can_frame &b)
{
	EXPECT_EQ(a.id, b.id);
	EXPECT_EQ(a.len, b.len);
	EXPECT_EQ(a.flags, b.flags);
	EXPECT_EQ(a.len8_dlc, b.len8_dlc);
	EXPECT_EQ(0, std::memcmp(a.data, b.data, a.len));
}

struct Golden {
	mpcal_can_frame f;
	uint64_t sec;
	uint32_t usec;
	const char *iface;
	const char *line;
};

std::vector<Golden> goldens()
{
	std::vector<uint8_t> d64 = seq_bytes(64);
	return {
	    {frame(0x181, {0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08}), 1700000000, 123,
	     "can0", "(1700000000.000123) can0 181#0102030405060708\n"},
	    {frame(0x7FF, {0xAB, 0xCD}), 5, 999999, "vcan0",
	     "(0000000005.999999) vcan0 7FF#ABCD\n"},
	    {frame(0x000, {}), 0, 0, "can1", "(0000000000.000000) can1 000#\n"},
	    {frame(0x12345678, {0xDE, 0xAD}, MPCAL_CANF_EFF), 1, 5, "can0",
	     "(0000000001.000005) can0 12345678#DEAD\n"},
	    {frame(0x00000123, {}, MPCAL_CANF_EFF), 12345678901ull, 1, "can0",
	     "(12345678901.000001) can0 00000123#\n"},
	    {frame(0x123, {}, MPCAL_CANF_RTR), 2, 0, "can0", "(0000000002.000000) can0 123#R\n"},
	    {frame(0x123, {0, 0, 0, 0}, MPCAL_CANF_RTR), 2, 0, "can0",
	     "(0000000002.000000) can0 123#R4\n"},
	    {frame(0x004, {0, 0, 0, 0, 0, 0, 0, 0}, MPCAL_CANF_ERR), 3, 0, "can0",
	     "(0000000003.000000) can0 20000004#0000000000000000\n"},
	    {frame(0x141, seq_bytes(12, 0xF0), MPCAL_CANF_FD | MPCAL_CANF_BRS), 4, 40, "can0",
	     "(0000000004.000040) can0 141##1F0F1F2F3F4F5F6F7F8F9FAFB\n"},
	    {frame(0x141, {}, MPCAL_CANF_FD), 4, 41, "can0", "(0000000004.000041) can0 141##0\n"},
	    {frame(0x141, {0x11}, MPCAL_CANF_FD | MPCAL_CANF_BRS | MPCAL_CANF_FDF), 4, 42, "can0",
	     "(0000000004.000042) can0 141##511\n"},
	    {frame(0x1ABCDEF0, {0x22}, MPCAL_CANF_FD | MPCAL_CANF_EFF | MPCAL_CANF_ESI), 4, 43,
	     "can0", "(0000000004.000043) can0 1ABCDEF0##222\n"},
	    {frame(0x141, d64, MPCAL_CANF_FD | MPCAL_CANF_BRS), 4, 44, "can0",
	     "(0000000004.000044) can0 141##1"
	     "000102030405060708090A0B0C0D0E0F101112131415161718191A1B1C1D1E1F"
	     "202122232425262728292A2B2C2D2E2F303132333435363738393A3B3C3D3E3F\n"},
	};
}

} // namespace

TEST(CandumpWriter, GoldenLines)
{
	for (const Golden &g : goldens())
		EXPECT_EQ(fmt(g.sec, g.usec, g.iface, g.f), g.line);
	// len8_dlc (newer candump): "_C" after 8 data bytes of a classic frame
	mpcal_can_frame f = frame(0x123, seq_bytes(8, 0x11));
	f.len8_dlc = 0xC;
	EXPECT_EQ(fmt(1, 2, "can0", f), "(0000000001.000002) can0 123#1112131415161718_C\n");
	// microseconds helper
	char buf[MPCAL_CANDUMP_LINE_MAX];
	ASSERT_GT(mpcal_candump_format_us(buf, sizeof(buf), 1700000000123456ull, "can0", &f), 0);
	EXPECT_EQ(std::string(buf).substr(0, 20), "(1700000000.123456) ");
}

TEST(CandumpWriter, RejectsWhatCandumpCannotWrite)
{
	char buf[MPCAL_CANDUMP_LINE_MAX];
	mpcal_can_frame f = frame(0x800, {}); // > 11 bits without EFF
	EXPECT_EQ(mpcal_candump_format(buf, sizeof(buf), 0, 0, "can0", &f), -1);
	f = frame(0x20000000, {}, MPCAL_CANF_EFF);
	EXPECT_EQ(mpcal_candump_format(buf, sizeof(buf), 0, 0, "can0", &f), -1);
	f = frame(0x100, seq_bytes(9));
	EXPECT_EQ(mpcal_candump_format(buf, sizeof(buf), 0, 0, "can0", &f), -1);
	f = frame(0x100, seq_bytes(9), MPCAL_CANF_FD); // 9 is no FD length
	EXPECT_EQ(mpcal_candump_format(buf, sizeof(buf), 0, 0, "can0", &f), -1);
	f = frame(0x100, {});
	EXPECT_EQ(mpcal_candump_format(buf, sizeof(buf), 0, 1000000, "can0", &f), -1);
	EXPECT_EQ(mpcal_candump_format(buf, sizeof(buf), 0, 0, "", &f), -1);
	EXPECT_EQ(mpcal_candump_format(buf, sizeof(buf), 0, 0, "a very long iface", &f), -1);
	EXPECT_EQ(mpcal_candump_format(buf, sizeof(buf), 0, 0, "can 0", &f), -1);
	EXPECT_EQ(mpcal_candump_format(buf, 10, 0, 0, "can0", &f), -1) << "buffer too small";
	EXPECT_EQ(mpcal_candump_format(buf, 30, 0, 0, "can0", &f), -1) << "no room for the NUL";
	EXPECT_EQ(mpcal_candump_format(buf, 31, 0, 0, "can0", &f), 30);
}

TEST(CandumpParser, GoldenLinesRoundTrip)
{
	for (const Golden &g : goldens()) {
		SCOPED_TRACE(g.line);
		mpcal_candump_record r;
		mpcal_candump_error e;
		ASSERT_EQ(mpcal_candump_parse_line(g.line, std::strlen(g.line), &r, &e), 1)
		    << e.reason;
		EXPECT_EQ(r.sec, g.sec);
		EXPECT_EQ(r.usec, g.usec);
		EXPECT_STREQ(r.iface, g.iface);
		EXPECT_EQ(r.dir, 0);
		expect_frame_eq(r.frame, g.f);
		EXPECT_EQ(fmt(r.sec, r.usec, r.iface, r.frame), g.line);
	}
}

TEST(CandumpParser, AcceptsWhatParseCanframeAccepts)
{
	mpcal_candump_record r;
	mpcal_candump_error e;
	auto ok = [&](const char *line) {
		int rc = mpcal_candump_parse_line(line, std::strlen(line), &r, &e);
		EXPECT_EQ(rc, 1) << line << ": " << e.reason;
		return rc == 1;
	};
	ASSERT_TRUE(ok("(1.000001) can0 1ab#de.ad.be.ef"));
	EXPECT_EQ(r.frame.id, 0x1ABu);
	EXPECT_EQ(r.frame.len, 4);
	EXPECT_EQ(r.frame.data[3], 0xEF);
	ASSERT_TRUE(ok("(1.000001)    can0 123#00\r\n")); // candump pads iface names
	EXPECT_STREQ(r.iface, "can0");
	for (int nib = 0; nib < 16; nib++) { // any flags nibble
		char line[64];
		std::snprintf(line, sizeof(line), "(1.000001) can0 123##%X0011", nib);
		ASSERT_TRUE(ok(line));
		EXPECT_TRUE(r.frame.flags & MPCAL_CANF_FD);
		EXPECT_EQ((r.frame.flags & MPCAL_CANF_BRS) != 0, (nib & 1) != 0);
		EXPECT_EQ((r.frame.flags & MPCAL_CANF_ESI) != 0, (nib & 2) != 0);
		EXPECT_EQ((r.frame.flags & MPCAL_CANF_FDF) != 0, (nib & 4) != 0);
		EXPECT_EQ(r.frame.len, 2);
	}
	ASSERT_TRUE(ok("(1.000001) can0 123#11 R"));
	EXPECT_EQ(r.dir, 'R');
	ASSERT_TRUE(ok("(1.000001) can0 123#11 T"));
	EXPECT_EQ(r.dir, 'T');
	ASSERT_TRUE(ok("(1700000000.123456789) can0 123#")); // candump -N (ns)
	EXPECT_EQ(r.usec, 123456u);
	ASSERT_TRUE(ok("(1.000001) can0 123#r"));
	EXPECT_TRUE(r.frame.flags & MPCAL_CANF_RTR);
	ASSERT_TRUE(ok("(1.000001) can0 1FFFFFFF#"));
	EXPECT_EQ(r.frame.flags, MPCAL_CANF_EFF);
	ASSERT_TRUE(ok("(1.000001) can0 123#1122334455667788_9"));
	EXPECT_EQ(r.frame.len8_dlc, 9);
}

TEST(CandumpParser, IgnoresLinesCanplayerIgnores)
{
	mpcal_candump_record r;
	mpcal_candump_error e;
	for (const char *line :
	     {"", "\n", "DROPCOUNT: dropped 3 CAN frames on 'can0' socket (total drops 3)",
	      "# comment", " (1.000001) can0 123#", "can0 123#00"})
		EXPECT_EQ(mpcal_candump_parse_line(line, std::strlen(line), &r, &e), 0) << line;
}

TEST(CandumpParser, RejectsMalformedLinesWithAReason)
{
	struct Bad {
		const char *line;
		const char *reason_part;
	} bad[] = {
	    {"(", "seconds"},
	    {"(1700000000) can0 123#", "'.'"},
	    {"(1700000000.12345) can0 123#", "6 (us) or 9 (ns)"},
	    {"(1700000000.1234567890) can0 123#", "longer than 9"},
	    {"(1700000000.123456 can0 123#", "')'"},
	    {"(1700000000.123456)can0 123#", "space after the timestamp"},
	    {"(1700000000.123456) ", "interface"},
	    {"(1700000000.123456) can0", "missing CAN frame"},
	    {"(1700000000.123456) can0 ", "missing CAN frame"},
	    {"(1700000000.123456) averyveryverylongname 123#", "interface name longer"},
	    {"(1700000000.123456) can0 1234#00", "3 (11-bit) or 8 (29-bit)"},
	    {"(1700000000.123456) can0 800#00", "above 7FF"},
	    {"(1700000000.123456) can0 40000000#", "29-bit range"},
	    {"(1700000000.123456) can0 12G#00", "identifier"},
	    {"(1700000000.123456) can0 123", "missing '#'"},
	    {"(1700000000.123456) can0 123#0", "odd number"},
	    {"(1700000000.123456) can0 123#0G", "invalid character 'G'"},
	    {"(1700000000.123456) can0 123#112233445566778899", "more than 8"},
	    {"(1700000000.123456) can0 123##", "flags nibble"},
	    {"(1700000000.123456) can0 123##X00", "one hex digit"},
	    {"(1700000000.123456) can0 123##1001122334455667788", "not a valid CAN FD length"},
	    {"(1700000000.123456) can0 123#R9", "0..8"},
	    {"(1700000000.123456) can0 123#R12", "after the remote"},
	    {"(1700000000.123456) can0 123#00 X", "unexpected text"},
	    {"(1700000000.123456) can0 123#00 R extra", "unexpected text"},
	    {"(1700000000.123456) can0 123#1122_9", "8 data bytes"},
	    {"(1700000000.123456) can0 123#1122334455667788_3", "9..F"},
	    {"(1700000000.123456) can0 20000004##000", "error frame"},
	    {"(99999999999999999999.000000) can0 123#", "overflow"},
	    {"(1700000000.123456) ca\x01n0 123#", "control character"},
	};
	for (const Bad &b : bad) {
		mpcal_candump_record r;
		mpcal_candump_error e;
		EXPECT_EQ(mpcal_candump_parse_line(b.line, std::strlen(b.line), &r, &e), -1)
		    << b.line;
		EXPECT_NE(std::string(e.reason).find(b.reason_part), std::string::npos)
		    << b.line << " -> " << e.reason;
		EXPECT_LE(e.column, std::strlen(b.line));
	}
	// 64 FD bytes is the maximum
	std::string l = "(1.000001) can0 123##1" + std::string(130, '0');
	mpcal_candump_record r;
	mpcal_candump_error e;
	EXPECT_EQ(mpcal_candump_parse_line(l.c_str(), l.size(), &r, &e), -1);
	EXPECT_NE(std::string(e.reason).find("more than 64"), std::string::npos) << e.reason;
}

TEST(CandumpReader, LineNumbersAndRecovery)
{
	const char *text = "(0000000001.000000) can0 181#0011223344556677\n"
	                   "DROPCOUNT: dropped 1 CAN frame on 'can0' socket (total drops 1)\n"
	                   "(0000000001.000100) can0 181#00112233445566\n"
	                   "(0000000001.000200) can0 18#00\n"
	                   "(0000000001.000300) can0 281#00\n"
	                   "(0000000001.000400) can0 381#00"; // no final newline
	FILE *fp = tmpfile();
	ASSERT_NE(fp, nullptr);
	std::fputs(text, fp);
	std::rewind(fp);
	mpcal_candump_reader rd;
	mpcal_candump_reader_init(&rd, fp);
	mpcal_candump_record r;
	mpcal_candump_error e;
	ASSERT_EQ(mpcal_candump_read(&rd, &r, &e), 1);
	EXPECT_EQ(r.frame.id, 0x181u);
	EXPECT_EQ(rd.line_start, 0u);
	EXPECT_EQ(rd.offset, 46u) << "the bytes consumed";
	ASSERT_EQ(mpcal_candump_read(&rd, &r, &e), 1);
	EXPECT_EQ(r.frame.len, 7);
	EXPECT_EQ(rd.line_no, 3u);
	EXPECT_EQ(rd.ignored, 1u);
	EXPECT_EQ(rd.line_start, 110u) << "where the line returned starts";
	ASSERT_EQ(mpcal_candump_read(&rd, &r, &e), -1);
	EXPECT_EQ(e.line, 4u);
	EXPECT_EQ(e.column, 25u);
	EXPECT_EQ(rd.line_start, 154u) << "and the line reported";
	EXPECT_EQ(rd.offset, 185u);
	ASSERT_EQ(mpcal_candump_read(&rd, &r, &e), 1) << "continues after an error";
	EXPECT_EQ(r.frame.id, 0x281u);
	ASSERT_EQ(mpcal_candump_read(&rd, &r, &e), 1);
	EXPECT_EQ(r.frame.id, 0x381u);
	EXPECT_EQ(mpcal_candump_read(&rd, &r, &e), 0);
	EXPECT_EQ(rd.offset, 248u) << "a last line without its newline";
	std::fclose(fp);

	// over-long line and NUL byte
	fp = tmpfile();
	std::string longline = "(0000000001.000000) can0 123#" + std::string(400, '0') + "\n";
	std::fputs(longline.c_str(), fp);
	std::fputs("(0000000001.000000) can0 123#00\n", fp);
	std::fwrite("(0000000001.000000) can0 12\0#00\n", 1, 32, fp);
	std::rewind(fp);
	mpcal_candump_reader_init(&rd, fp);
	ASSERT_EQ(mpcal_candump_read(&rd, &r, &e), -1);
	EXPECT_EQ(e.line, 1u);
	EXPECT_NE(std::string(e.reason).find("longer than"), std::string::npos);
	ASSERT_EQ(mpcal_candump_read(&rd, &r, &e), 1);
	EXPECT_EQ(rd.line_no, 2u);
	ASSERT_EQ(mpcal_candump_read(&rd, &r, &e), -1);
	EXPECT_EQ(e.line, 3u);
	EXPECT_NE(std::string(e.reason).find("NUL"), std::string::npos);
	EXPECT_EQ(mpcal_candump_read(&rd, &r, &e), 0);
	std::fclose(fp);
}

TEST(CandumpReader, AnOverLongLineIsReportedAtOnceAndSkippedInBoundedSteps)
{
	// 1 MiB of NUL bytes without a line end, then a good line: the first error comes
	// after reading one line's worth, the rest is skipped 64 KiB per call, and the
	// good line after it is read
	FILE *fp = tmpfile();
	const std::string nuls(1u << 20, '\0');
	std::fwrite(nuls.data(), 1, nuls.size(), fp);
	std::fputs("\n(0000000002.000000) can0 123#00\n", fp);
	std::rewind(fp);
	mpcal_candump_reader rd;
	mpcal_candump_reader_init(&rd, fp);
	mpcal_candump_record r;
	mpcal_candump_error e;
	ASSERT_EQ(mpcal_candump_read(&rd, &r, &e), -1);
	EXPECT_EQ(e.line, 1u);
	EXPECT_NE(std::string(e.reason).find("longer than 256 bytes"), std::string::npos)
	    << e.reason;
	EXPECT_LE(std::ftell(fp), 256 + 1 + 4096) << "read no further than one line and a buffer";
	int errors = 1, rc;
	while ((rc = mpcal_candump_read(&rd, &r, &e)) == -1) {
		errors++;
		EXPECT_NE(std::string(e.reason).find("no end of line within another 65536 bytes"),
		          std::string::npos)
		    << e.reason;
	}
	EXPECT_EQ(errors, 1 + 15) << "1 MiB in 64 KiB steps, the last one ending the line";
	ASSERT_EQ(rc, 1);
	EXPECT_EQ(r.frame.id, 0x123u);
	EXPECT_EQ(rd.line_no, 2u);
	EXPECT_EQ(rd.line_start, (1u << 20) + 1u) << "the good line starts after the NULs";
	EXPECT_EQ(mpcal_candump_read(&rd, &r, &e), 0);
	EXPECT_EQ(rd.offset, (1u << 20) + 1u + 32u) << "every byte counted";
	std::fclose(fp);
}

TEST(CandumpWriter, AdisdStreamThroughFileAndBack)
{
	// The packer's frames, written as a candump log and read back, decode to
	// the same frames.
	mpcal_can_config cfg;
	mpcal_can_config_default(&cfg);
	cfg.send_kf = true;
	fmt_test::Lcg rng(9);
	FILE *fp = tmpfile();
	ASSERT_NE(fp, nullptr);
	std::vector<mpcal_can_frame> sent;
	for (uint32_t k = 0; k < 400; k++) {
		mpcal_sample s = fmt_test::native_sample(k, 5000000ull * k, rng);
		s.present |= MPCAL_P_KF_ACC;
		mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
		size_t n = mpcal_can_pack_sample(&s, &cfg, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
		for (size_t i = 0; i < n; i++) {
			ASSERT_EQ(mpcal_candump_write(fp, 1700000000000000ull + 5000ull * k + i,
			                              "can0", &f[i]),
			          0);
			sent.push_back(f[i]);
		}
	}
	std::rewind(fp);
	mpcal_candump_reader rd;
	mpcal_candump_reader_init(&rd, fp);
	mpcal_candump_record r;
	mpcal_candump_error e;
	size_t i = 0;
	int rc;
	while ((rc = mpcal_candump_read(&rd, &r, &e)) == 1) {
		ASSERT_LT(i, sent.size());
		expect_frame_eq(r.frame, sent[i]);
		i++;
	}
	EXPECT_EQ(rc, 0) << e.reason;
	EXPECT_EQ(i, sent.size());
	std::fclose(fp);
}

// ---- cross-checks with independent parsers

namespace
{

std::string tmp_path(const char *name)
{
	return per_process_temp_path(std::string("mpcal_fmt_") + name);
}

bool have_program(const char *prog)
{
	std::string cmd = std::string("command -v ") + prog + " >/dev/null 2>&1";
	return std::system(cmd.c_str()) == 0;
}

std::string run(const std::string &cmd, int &status)
{
	std::string out;
	FILE *p = popen(cmd.c_str(), "r");
	if (!p) {
		status = -1;
		return out;
	}
	char buf[4096];
	size_t n;
	while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0)
		out.append(buf, n);
	status = pclose(p);
	return out;
}

std::vector<mpcal_can_frame> cross_frames()
{
	std::vector<mpcal_can_frame> v;
	for (const Golden &g : goldens())
		if (!(g.f.flags & MPCAL_CANF_ERR))
			v.push_back(g.f);
	mpcal_can_config cfg;
	mpcal_can_config_default(&cfg);
	fmt_test::Lcg rng(4);
	mpcal_sample s = fmt_test::native_sample(0, 0, rng);
	mpcal_can_frame f[8];
	size_t n = mpcal_can_pack_sample(&s, &cfg, f, 8);
	v.insert(v.end(), f, f + n);
	cfg.mode = MPCAL_CAN_FDMODE;
	n = mpcal_can_pack_sample(&s, &cfg, f, 8);
	v.insert(v.end(), f, f + n);
	return v;
}

std::string write_log(const std::vector<mpcal_can_frame> &frames, const char *name)
{
	std::string path = tmp_path(name);
	FILE *fp = std::fopen(path.c_str(), "w");
	EXPECT_NE(fp, nullptr);
	for (size_t i = 0; i < frames.size(); i++)
		EXPECT_EQ(
		    mpcal_candump_write(fp, 1700000000000000ull + 1000ull * i, "can0", &frames[i]),
		    0);
	std::fclose(fp);
	return path;
}

} // namespace

TEST(CandumpCrossCheck, Log2ascAndAsc2logAgreeByteForByte)
{
#if !MPCAL_FORMATS_HOST_TOOLS
	GTEST_SKIP() << "cross build: host tools are not run under qemu";
#endif
	if (!have_program("log2asc") || !have_program("asc2log"))
		GTEST_SKIP() << "log2asc/asc2log (can-utils) not installed";
	std::vector<mpcal_can_frame> frames = cross_frames();
	std::string log = write_log(frames, "x.log");
	std::string asc = tmp_path("x.asc");
	int st;
	run("log2asc -I " + log + " -O " + asc + " can0 2>&1", st);
	ASSERT_EQ(st, 0) << "log2asc rejected our log";
	FILE *fp = std::fopen(asc.c_str(), "r");
	ASSERT_NE(fp, nullptr);
	char line[1024];
	std::vector<std::string> body;
	while (std::fgets(line, sizeof(line), fp))
		if (std::strncmp(line, "   ", 3) == 0)
			body.push_back(line);
	std::fclose(fp);
	ASSERT_EQ(body.size(), frames.size());
	for (size_t i = 0; i < frames.size(); i++) {
		const mpcal_can_frame &f = frames[i];
		std::istringstream in(body[i]);
		std::string t, a, b, c, d;
		in >> t >> a;
		char idbuf[16];
		if (f.flags & MPCAL_CANF_EFF)
			std::snprintf(idbuf, sizeof(idbuf), "%Xx", f.id);
		else
			std::snprintf(idbuf, sizeof(idbuf), "%X", f.id);
		std::vector<unsigned> data;
		if (a == "CANFD") {
			// t CANFD ch Rx id brs esi dlc len data...
			std::string ch, dir, id;
			unsigned brs, esi, dlc, len;
			in >> ch >> dir >> id >> brs >> esi >> std::hex >> dlc >> std::dec >> len;
			ASSERT_TRUE(f.flags & MPCAL_CANF_FD) << body[i];
			EXPECT_EQ(id, idbuf) << body[i];
			EXPECT_EQ(brs != 0, (f.flags & MPCAL_CANF_BRS) != 0) << body[i];
			EXPECT_EQ(esi != 0, (f.flags & MPCAL_CANF_ESI) != 0) << body[i];
			EXPECT_EQ(len, f.len) << body[i];
			for (unsigned k = 0; k < len; k++) {
				unsigned x;
				in >> std::hex >> x;
				data.push_back(x);
			}
		} else {
			// t ch id Rx d|r len data...
			std::string id, dir, kind;
			unsigned len;
			in >> id >> dir >> kind >> len;
			ASSERT_FALSE(f.flags & MPCAL_CANF_FD) << body[i];
			EXPECT_EQ(id, idbuf) << body[i];
			EXPECT_EQ(kind, (f.flags & MPCAL_CANF_RTR) ? "r" : "d") << body[i];
			EXPECT_EQ(len, f.len) << body[i];
			if (!(f.flags & MPCAL_CANF_RTR)) {
				for (unsigned k = 0; k < len; k++) {
					unsigned x;
					in >> std::hex >> x;
					data.push_back(x);
				}
			}
		}
		if (!(f.flags & MPCAL_CANF_RTR)) {
			ASSERT_EQ(data.size(), f.len) << body[i];
			for (unsigned k = 0; k < f.len; k++) {
				EXPECT_EQ(data[k], f.data[k]) << body[i];
			}
		}
	}

	// And back: asc2log prints frames with can-utils' own lib.c
	// sprint_canframe, so its frame field must equal ours byte for byte.
	// (Its timestamps come from the ASC date header, so only the time
	// differences and the field widths are compared.)
	std::string back = tmp_path("back.log");
	run("asc2log -I " + asc + " -O " + back + " 2>&1", st);
	ASSERT_EQ(st, 0) << "asc2log failed";
	std::vector<std::string> ours, theirs;
	for (const std::string *path : {&log, &back}) {
		FILE *lf = std::fopen(path->c_str(), "r");
		ASSERT_NE(lf, nullptr);
		while (std::fgets(line, sizeof(line), lf))
			(path == &log ? ours : theirs).push_back(line);
		std::fclose(lf);
	}
	ASSERT_EQ(theirs.size(), ours.size());
	uint64_t t0_ours = 0, t0_theirs = 0;
	for (size_t i = 0; i < ours.size(); i++) {
		std::istringstream a(ours[i]), b(theirs[i]);
		std::string ta, ia, fa, tb, ib, fb;
		a >> ta >> ia >> fa;
		b >> tb >> ib >> fb;
		if (frames[i].flags & MPCAL_CANF_FDF) {
			// ASC has no FDF bit: compare with the frame as it comes back
			mpcal_can_frame g = frames[i];
			g.flags = static_cast<uint8_t>(g.flags & ~MPCAL_CANF_FDF);
			std::istringstream c(fmt(0, 0, "can0", g));
			std::string skip;
			c >> skip >> skip >> fa;
		}
		EXPECT_EQ(fb, fa) << "can-utils formats this frame differently";
		EXPECT_EQ(ib, ia);
		ASSERT_EQ(ta.size(), 19u) << ta; // (SSSSSSSSSS.UUUUUU)
		ASSERT_EQ(tb.size(), 19u) << tb;
		uint64_t ua =
		    std::stoull(ta.substr(1, 10)) * 1000000ull + std::stoull(ta.substr(12, 6));
		uint64_t ub =
		    std::stoull(tb.substr(1, 10)) * 1000000ull + std::stoull(tb.substr(12, 6));
		if (i == 0) {
			t0_ours = ua;
			t0_theirs = ub;
		}
		EXPECT_EQ(ua - t0_ours, ub - t0_theirs) << ours[i] << theirs[i];
	}
	std::remove(back.c_str());
	std::remove(log.c_str());
	std::remove(asc.c_str());
}

TEST(CandumpCrossCheck, PythonCanReadsOurLog)
{
#if !MPCAL_FORMATS_HOST_TOOLS
	GTEST_SKIP() << "cross build: host tools are not run under qemu";
#endif
	// Debian's python3 first: python3-can is a Debian package, and a python3
	// from a version manager earlier in PATH does not see it.
	int st = -1;
	std::string py;
	for (const char *cand : {"/usr/bin/python3", "python3"}) {
		run(std::string(cand) + " -c 'import can' 2>/dev/null", st);
		if (st == 0) {
			py = cand;
			break;
		}
	}
	if (py.empty())
		GTEST_SKIP() << "python3-can not installed (Debian package python3-can)";
	std::vector<mpcal_can_frame> frames = cross_frames();
	std::string log = write_log(frames, "py.log");
	std::string script = tmp_path("read.py");
	FILE *fp = std::fopen(script.c_str(), "w");
	ASSERT_NE(fp, nullptr);
	std::fputs("import sys, can\n"
	           "for m in can.CanutilsLogReader(sys.argv[1]):\n"
	           "    print('%.6f %x %d %d %d %d %d %s' % (m.timestamp, m.arbitration_id,\n"
	           "          m.is_extended_id, m.is_remote_frame, m.is_fd, m.bitrate_switch,\n"
	           "          m.dlc, bytes(m.data).hex()))\n",
	           fp);
	std::fclose(fp);
	std::string out = run(py + " " + script + " " + log, st);
	ASSERT_EQ(st, 0) << out;
	std::istringstream in(out);
	std::string line;
	size_t i = 0;
	while (std::getline(in, line)) {
		ASSERT_LT(i, frames.size());
		const mpcal_can_frame &f = frames[i];
		std::ostringstream want;
		char ts[32];
		std::snprintf(ts, sizeof(ts), "%.6f",
		              1700000000.0 + 0.001 * static_cast<double>(i));
		want << ts << ' ' << std::hex << f.id << std::dec << ' '
		     << ((f.flags & MPCAL_CANF_EFF) ? 1 : 0) << ' '
		     << ((f.flags & MPCAL_CANF_RTR) ? 1 : 0) << ' '
		     << ((f.flags & MPCAL_CANF_FD) ? 1 : 0) << ' '
		     << ((f.flags & MPCAL_CANF_BRS) ? 1 : 0) << ' ' << static_cast<unsigned>(f.len)
		     << ' ';
		if (!(f.flags & MPCAL_CANF_RTR)) {
			for (unsigned k = 0; k < f.len; k++) {
				char h[3];
				std::snprintf(h, sizeof(h), "%02x", f.data[k]);
				want << h;
			}
		}
		EXPECT_EQ(line, want.str());
		i++;
	}
	EXPECT_EQ(i, frames.size());
	std::remove(log.c_str());
	std::remove(script.c_str());
}
