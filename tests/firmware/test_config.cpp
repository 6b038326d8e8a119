// INI file and command line: defaults, overrides, and errors that name the
// file, the line and the key.
#include <gtest/gtest.h>

#include <cstdio>
#include <string>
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

} // namespace
