// INI file and command line: defaults, overrides, and errors that name the
// file, the line and the key.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

extern "C" {
#include "adisd/config.h"
#include "mpcal/adis16350_regs.h"
}

namespace
{

std::string write_tmp(const std::string &text)
{
	char path[] = "/tmp/adisd_conf_XXXXXX";
	int fd = mkstemp(path);
	EXPECT_GE(fd, 0);
	EXPECT_EQ(write(fd, text.data(), text.size()), (ssize_t)text.size());
	close(fd);
	return path;
}

int parse_args(adisd_options *o, std::vector<std::string> args)
{
	std::vector<char *> argv;
	args.insert(args.begin(), "adisd");
	for (auto &a : args)
		argv.push_back(&a[0]);
	argv.push_back(nullptr);
	adisd_options_defaults(o);
	return adisd_options_parse(o, (int)args.size(), argv.data());
}

TEST(Config, ShippedDefaultConfigParses)
{
	adisd_options o;
	adisd_options_defaults(&o);
	char err[300];
	std::string path = std::string(MPCAL_SOURCE_DIR) + "/firmware/packaging/adisd.conf";
	ASSERT_EQ(adisd_options_load_ini(&o, path.c_str(), err, sizeof(err)), 0) << err;
	EXPECT_STREQ(o.sensor, "spidev:/dev/spidev0.0");
	EXPECT_EQ(o.adis.smpl_prd, ADIS_SMPL_PRD_200HZ);
	EXPECT_EQ(o.adis.filter_m, 2);
	EXPECT_FALSE(o.rate_native);
	EXPECT_EQ(adisd_options_validate(&o, err, sizeof(err)), 0) << err;
}

TEST(Config, CommandLineOverridesTheFile)
{
	std::string f =
	    write_tmp("[sensor]\nsource = spidev:/dev/spidev1.0\n[output]\nrate = native\n"
	              "[run]\nduration = 2.5\n");
	adisd_options o;
	ASSERT_EQ(parse_args(&o, {"--config", f, "--sensor", "emu:paper39", "--rate", "200",
	                          "--can-log", "x.log", "--drdy", "gpiochip2:17"}),
	          -1);
	EXPECT_STREQ(o.sensor, "emu:paper39");
	EXPECT_FALSE(o.rate_native);
	EXPECT_EQ(o.duration_ns, 2500000000LL);
	EXPECT_STREQ(o.can_log, "x.log");
	EXPECT_STREQ(o.drdy, "gpiochip2:17");
	unlink(f.c_str());
}

TEST(Config, ErrorsNameFileLineAndKey)
{
	struct Case {
		std::string text;
		std::string expect;
	} cases[] = {
	    {"[sensor]\nsource = emu:x\nbogus = 1\n",
	     ":3: unknown key \"bogus\" in section [sensor]"},
	    {"[sensor]\ngyro_range = 200\n", ":2: [sensor] gyro_range = \"200\": 300, 150 or 75"},
	    {"[output]\nrate = 204.8\n", ":2: [output] rate"},
	    {"[output]\ncan_node = 64\n", "1..63"},
	    {"[sensor]\nfilter_taps = 3\n", "filter_taps"},
	    {"[sensor]\nreset_wait_ms = 100\n", "reset_wait_ms"},
	    {"[realtime]\nmlockall = maybe\n", "yes or no"},
	    {"this is not ini\n", ":1:"},
	};
	for (const auto &c : cases) {
		std::string f = write_tmp(c.text);
		adisd_options o;
		adisd_options_defaults(&o);
		char err[300] = "";
		EXPECT_EQ(adisd_options_load_ini(&o, f.c_str(), err, sizeof(err)),
		          MPCAL_EXIT_CONFIG)
		    << c.text;
		EXPECT_NE(std::string(err).find(f), std::string::npos) << err;
		EXPECT_NE(std::string(err).find(c.expect), std::string::npos) << err;
		unlink(f.c_str());
	}
}

TEST(Config, CrossFieldChecks)
{
	adisd_options o;
	char err[300];
	adisd_options_defaults(&o);
	EXPECT_EQ(adisd_options_validate(&o, err, sizeof(err)), MPCAL_EXIT_USAGE); // no sensor
	snprintf(o.sensor, sizeof(o.sensor), "emu:x");
	o.adis.range = ADIS_SENS_RANGE_75;
	o.adis.filter_m = 2;
	EXPECT_EQ(adisd_options_validate(&o, err, sizeof(err)), MPCAL_EXIT_CONFIG);
	EXPECT_NE(std::string(err).find("M >= 4"), std::string::npos) << err;
	adisd_options_defaults(&o);
	snprintf(o.sensor, sizeof(o.sensor), "emu:x");
	o.adis.smpl_prd = 0x0A; // 148.9 Hz cannot make a 200 Hz grid
	EXPECT_EQ(adisd_options_validate(&o, err, sizeof(err)), MPCAL_EXIT_CONFIG);
	EXPECT_NE(std::string(err).find("--rate native"), std::string::npos) << err;
	o.rate_native = true;
	o.adis.sclk_fast_hz = 300000;
	EXPECT_EQ(adisd_options_validate(&o, err, sizeof(err)), 0) << err;
}

TEST(Config, BadCommandLines)
{
	adisd_options o;
	EXPECT_EQ(parse_args(&o, {"--sensor", "usb:/dev/x"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--rate", "100"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--drdy", "gpiochip0"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--duration", "-1"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "stray"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--config", "/nonexistent/adisd.conf"}), MPCAL_EXIT_CONFIG);
	EXPECT_EQ(parse_args(&o, {"--replay-spi", "a", "--record-spi", "b"}), MPCAL_EXIT_USAGE);
}

std::string load_error(const std::string &text, int *rc = nullptr)
{
	std::string f = write_tmp(text);
	adisd_options o;
	adisd_options_defaults(&o);
	char err[300] = "";
	const int r = adisd_options_load_ini(&o, f.c_str(), err, sizeof(err));
	if (rc)
		*rc = r;
	unlink(f.c_str());
	const std::string e = err;
	const size_t at = e.find(f);
	return at == std::string::npos ? e : e.substr(at + f.size());
}

TEST(Config, TheFirstBadLineIsNamedWithItsOwnMessage)
{
	// two bad values: the first one's line and message, not the first line with the
	// last message
	EXPECT_EQ(load_error("[output]\ncan_node = 64\nrate = 100\n"),
	          ":2: [output] can_node = \"64\": 1..63 expected");
	// a syntax error before a bad value: the syntax error is the first problem
	EXPECT_EQ(load_error("[output]\nnot a key value line\nrate = 100\n").substr(0, 16),
	          ":2: syntax error");
	// a bad value before a syntax error
	EXPECT_EQ(load_error("[output]\nrate = 100\nnot a key value line\n"),
	          ":2: [output] rate = \"100\": 200 or native expected");
}

TEST(Config, ALongLineIsRefusedAsLongNotAsASyntaxError)
{
	const std::string dir = "/tmp/" + std::string(170, 'd');
	const std::string ok = "[output]\nlog = " + dir + "/x.adisrec\n"; // 193 characters
	int rc = -1;
	EXPECT_EQ(load_error(ok, &rc), "");
	EXPECT_EQ(rc, 0);
	const std::string path = "/tmp/" + std::string(235, 'd') + "/x.adisrec"; // 244 characters
	const std::string msg = load_error("[output]\nrate = 200\nlog = " + path + "\n", &rc);
	EXPECT_EQ(rc, MPCAL_EXIT_CONFIG);
	EXPECT_EQ(msg, ":3: line longer than 197 characters, the most one takes") << msg;
	// the same path is fine on the command line
	adisd_options o;
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--log", path}), -1);
	EXPECT_EQ(std::string(o.log_path), path);
}

TEST(Config, NumbersAreDecimalWithoutSignOrLeadingZero)
{
	int rc = 0;
	// 010 would be octal 8 to strtoull's base 0
	EXPECT_NE(load_error("[output]\ncan_node = 010\n", &rc).find("decimal"), std::string::npos);
	EXPECT_EQ(rc, MPCAL_EXIT_CONFIG);
	EXPECT_NE(load_error("[output]\ncan_node = +5\n", &rc).find("1..63"), std::string::npos);
	EXPECT_EQ(rc, MPCAL_EXIT_CONFIG);
	EXPECT_EQ(load_error("[output]\ncan_node = 10\n", &rc), "");
	EXPECT_EQ(rc, 0);
	// a register value may be hexadecimal with an explicit 0x
	EXPECT_EQ(load_error("[sensor]\nsmpl_prd = 0x07\n", &rc), "");
	EXPECT_EQ(rc, 0);
	EXPECT_EQ(load_error("[sensor]\nsmpl_prd = 7\n", &rc), "");
	EXPECT_EQ(rc, 0);
	EXPECT_EQ(load_error("[sensor]\nsmpl_prd = 0x\n", &rc).substr(0, 3), ":2:");
	adisd_options o;
	// " -1" became 18446744073709551615
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--seed", " -1"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--seed", "-1"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--seed", "18446744073709551615"}), -1);
	EXPECT_EQ(o.emu_seed, UINT64_MAX);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--seed", "18446744073709551616"}),
	          MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--duration", " 2"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--duration", "inf"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--duration", ".5"}), -1);
	EXPECT_EQ(o.duration_ns, 500000000);
}

TEST(Config, ADurationThatGivesNoSampleIsAnErrorNotForever)
{
	adisd_options o;
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--duration", "0"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--duration", "1e-10"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--duration", "0.004"}), MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--duration", "0.005"}), -1);
	EXPECT_EQ(o.duration_ns, 5000000);
	int rc = 0;
	EXPECT_NE(load_error("[run]\nduration = 0\n", &rc).find("until stopped"),
	          std::string::npos);
	EXPECT_EQ(rc, MPCAL_EXIT_CONFIG);
	// no key: until stopped
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x"}), -1);
	EXPECT_EQ(o.duration_ns, 0);
}

TEST(Config, InterfaceNamesAreCheckedAsTheKernelChecksThem)
{
	int rc = 0;
	EXPECT_NE(load_error("[output]\ncan_log_iface = a b\n", &rc).find("interface name"),
	          std::string::npos);
	EXPECT_EQ(rc, MPCAL_EXIT_CONFIG);
	for (const char *bad : {"a b", "can/0", "can:0", "..", "0123456789abcdef"}) {
		adisd_options o;
		EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--can", bad}), MPCAL_EXIT_USAGE)
		    << bad;
	}
	adisd_options o;
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--can", "vcan0"}), -1);
	EXPECT_STREQ(o.can_iface, "vcan0");
	EXPECT_EQ(load_error("[output]\ncan_log_iface = can1\n", &rc), "");
	EXPECT_EQ(rc, 0);
}

TEST(Config, TheWriteErrorPolicyIsStopOrContinue)
{
	adisd_options o;
	ASSERT_EQ(parse_args(&o, {"--sensor", "emu:x"}), -1);
	EXPECT_FALSE(o.stop_on_write_error) << "the CAN stream goes on by default";
	ASSERT_EQ(parse_args(&o, {"--sensor", "emu:x", "--on-write-error", "stop"}), -1);
	EXPECT_TRUE(o.stop_on_write_error);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--on-write-error", "retry"}),
	          MPCAL_EXIT_USAGE);
	int rc = 0;
	EXPECT_EQ(load_error("[output]\non_write_error = stop\n", &rc), "");
	EXPECT_EQ(rc, 0);
	EXPECT_NE(load_error("[output]\non_write_error = Stop\n", &rc).find("stop or continue"),
	          std::string::npos);
	EXPECT_EQ(rc, MPCAL_EXIT_CONFIG);
}

TEST(Config, TwoOutputsOnOnePathAreRefused)
{
	adisd_options o;
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--log", "x", "--can-log", "x"}),
	          MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--log", "x", "--can-log", "./x"}),
	          MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--log", "/tmp/c.json", "--calib",
	                          "/tmp/../tmp/c.json"}),
	          MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--record-spi", "t", "--can-log", "t"}),
	          MPCAL_EXIT_USAGE);
	EXPECT_EQ(parse_args(&o, {"--sensor", "emu:x", "--log", "x.adisrec", "--can-log", "x.log"}),
	          -1);
	char err[300];
	adisd_options_defaults(&o);
	snprintf(o.sensor, sizeof o.sensor, "emu:x");
	snprintf(o.log_path, sizeof o.log_path, "same");
	snprintf(o.can_log, sizeof o.can_log, "same");
	EXPECT_EQ(adisd_options_validate(&o, err, sizeof err), MPCAL_EXIT_USAGE);
	EXPECT_NE(std::string(err).find("the same file \"same\""), std::string::npos) << err;
}

TEST(Config, MessagesQuoteTheInputSafely)
{
	// an escape sequence in a value is shown escaped, not sent to the terminal
	const std::string msg = load_error("[output]\nrate = \x1b[2J\n");
	EXPECT_EQ(msg, ":2: [output] rate = \"\\x1b[2J\": 200 or native expected") << msg;
	EXPECT_EQ(msg.find('\x1b'), std::string::npos);
	// a UTF-8 BOM inside a key is visible
	EXPECT_EQ(load_error("[output]\n\xef\xbb\xbfrate = 200\n"),
	          ":2: unknown key \"\\xef\\xbb\\xbfrate\" in section [output]");
	// a 5000-character argument is cut, with its length
	adisd_options o;
	testing::internal::CaptureStderr();
	EXPECT_EQ(parse_args(&o, {"--sensor", std::string(5000, 'x')}), MPCAL_EXIT_USAGE);
	const std::string err = testing::internal::GetCapturedStderr();
	EXPECT_NE(err.find(std::string(64, 'x') + "... (5000 bytes)"), std::string::npos) << err;
	EXPECT_LT(err.size(), 400u) << err;
}

TEST(Config, AFifoOrADirectoryIsRefusedWithoutBlocking)
{
	char dir[] = "/tmp/adisd_fifo_XXXXXX";
	ASSERT_NE(mkdtemp(dir), nullptr);
	const std::string fifo = std::string(dir) + "/adisd.conf";
	ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
	adisd_options o;
	adisd_options_defaults(&o);
	char err[300] = "";
	// with no writer, a blocking open would never return
	EXPECT_EQ(adisd_options_load_ini(&o, fifo.c_str(), err, sizeof err), MPCAL_EXIT_CONFIG);
	EXPECT_NE(std::string(err).find("a FIFO, not a regular file"), std::string::npos) << err;
	EXPECT_EQ(adisd_options_load_ini(&o, dir, err, sizeof err), MPCAL_EXIT_CONFIG);
	EXPECT_NE(std::string(err).find("a directory"), std::string::npos) << err;
	unlink(fifo.c_str());
	rmdir(dir);
}

} // namespace
