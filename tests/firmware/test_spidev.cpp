// The spidev backend issues exactly the ioctl traffic that the recorded traces
// describe. A fake ioctl layer stands in for /dev/spidevB.C: it checks every
// SPI_IOC_MESSAGE against the next recorded transfer (frame count, MOSI bytes,
// per-transfer speed, delay, cs_change, bits per word) and answers with the
// recorded MISO words. The daemon's own driver runs on top, so this is the
// whole start-up and acquisition path over spidev.
#include <gtest/gtest.h>

#include <cstring>
#include <linux/spi/spidev.h>
#include <string>
#include <vector>

extern "C" {
#include "adisd/adis.h"
#include "adisd/spidev.h"
#include "mpcal/spi_trace.h"
}

namespace
{

struct Fake {
	const mpcal_spi_trace *tr = nullptr;
	size_t xfer = 0;  // next trace transfer
	size_t frame = 0; // next frame inside it (split transfers)
	uint8_t mode = 0, bits = 0;
	uint32_t speed = 0;
	size_t messages = 0, setup_calls = 0;
	std::vector<std::string> errors;
	void fail(const std::string &s)
	{
		if (errors.size() < 10)
			errors.push_back(s);
	}
};
Fake *g_fake;

int fake_ioctl(int fd, unsigned long req, void *arg)
{
	Fake &f = *g_fake;
	EXPECT_EQ(fd, 42);
	if (req == SPI_IOC_WR_MODE) {
		f.mode = *(uint8_t *)arg;
		f.setup_calls++;
		return 0;
	}
	if (req == SPI_IOC_RD_MODE) {
		*(uint8_t *)arg = f.mode;
		return 0;
	}
	if (req == SPI_IOC_WR_BITS_PER_WORD) {
		f.bits = *(uint8_t *)arg;
		f.setup_calls++;
		return 0;
	}
	if (req == SPI_IOC_WR_MAX_SPEED_HZ) {
		f.speed = *(uint32_t *)arg;
		f.setup_calls++;
		return 0;
	}
	if (req == SPI_IOC_RD_MAX_SPEED_HZ) {
		*(uint32_t *)arg = f.speed;
		return 0;
	}
	if (_IOC_TYPE(req) != SPI_IOC_MAGIC || _IOC_NR(req) != 0 || _IOC_DIR(req) != _IOC_WRITE) {
		f.fail("unexpected ioctl request");
		errno = ENOTTY;
		return -1;
	}
	size_t n = _IOC_SIZE(req) / sizeof(spi_ioc_transfer);
	if (req != SPI_IOC_MESSAGE(n)) {
		f.fail("the request is not SPI_IOC_MESSAGE(" + std::to_string(n) + ")");
		errno = ENOTTY;
		return -1;
	}
	auto *x = (spi_ioc_transfer *)arg;
	f.messages++;
	if (f.xfer >= f.tr->n_transfers) {
		f.fail("message after the end of the trace");
		errno = EIO;
		return -1;
	}
	const mpcal_spi_trace_transfer &t = f.tr->transfers[f.xfer];
	// The kernel's CS-high time is 10 us: longer ones are split per frame.
	bool split = t.timing.cs_high_us > ADISD_SPIDEV_KERNEL_CS_HIGH_US;
	size_t want_n = split ? 1 : t.n;
	std::string where =
	    "transfer " + std::to_string(f.xfer) + " (line " + std::to_string(t.line) + ")";
	if (n != want_n) {
		f.fail(where + ": " + std::to_string(n) + " spi_ioc_transfer, want " +
		       std::to_string(want_n));
		errno = EINVAL;
		return -1;
	}
	for (size_t i = 0; i < n; i++) {
		size_t fr = split ? f.frame : i;
		uint16_t tx = f.tr->tx[t.first + fr], rx = f.tr->rx[t.first + fr];
		const uint8_t *tb = (const uint8_t *)(uintptr_t)x[i].tx_buf;
		uint8_t *rb = (uint8_t *)(uintptr_t)x[i].rx_buf;
		if (x[i].len != 2 || !tb || !rb) {
			f.fail(where + ": frame is not a 2-byte transfer");
			continue;
		}
		if (tb[0] != (tx >> 8) || tb[1] != (tx & 0xFF))
			f.fail(where + ": MOSI differs");
		if (x[i].speed_hz != t.timing.sclk_hz)
			f.fail(where + ": speed_hz " + std::to_string(x[i].speed_hz));
		if (x[i].delay_usecs != t.timing.delay_after_us)
			f.fail(where + ": delay_usecs " + std::to_string(x[i].delay_usecs));
		if (x[i].bits_per_word != 8)
			f.fail(where + ": bits_per_word");
		bool last = split || i + 1 == n;
		if (x[i].cs_change != (last ? 0 : 1))
			f.fail(where + ": cs_change " + std::to_string(x[i].cs_change) +
			       " on frame " + std::to_string(fr));
		if (x[i].word_delay_usecs || x[i].tx_nbits || x[i].rx_nbits)
			f.fail(where + ": fields that must be zero are set");
		rb[0] = (uint8_t)(rx >> 8);
		rb[1] = (uint8_t)(rx & 0xFF);
	}
	if (split && ++f.frame < t.n)
		return 2;
	f.frame = 0;
	f.xfer++;
	return (int)(2 * n);
}

mpcal_spi_trace *load(const char *name)
{
	mpcal_spi_trace *tr = nullptr;
	char err[300];
	std::string p = std::string(MPCAL_TEST_DATA_DIR) + "/" + name;
	EXPECT_EQ(mpcal_spi_trace_load(p.c_str(), &tr, err, sizeof(err)), 0) << err;
	return tr;
}

// The spidev backend on the fake device (fd 42, 2 MHz), answering from a trace.
struct FakeSpidev {
	Fake f;
	adisd_spidev sd;
	mpcal_spi_bus bus;
};

void open_fake_spidev(FakeSpidev &s, const mpcal_spi_trace *tr)
{
	s.f.tr = tr;
	g_fake = &s.f;
	char err[200];
	ASSERT_EQ(adisd_spidev_init_fd(&s.sd, 42, fake_ioctl, 2000000, err, sizeof(err)), 0) << err;
	adisd_spidev_bus(&s.sd, &s.bus);
}

int64_t now_of(void *ctx)
{
	return ((adisd_vclock *)ctx)->t_ns;
}

TEST(Spidev, SetsMode3EightBitsAndSpeed)
{
	FakeSpidev s;
	ASSERT_NO_FATAL_FAILURE(open_fake_spidev(s, nullptr));
	EXPECT_EQ(s.f.mode, SPI_MODE_3);
	EXPECT_EQ(s.f.bits, 8);
	EXPECT_EQ(s.sd.max_speed_hz, 2000000u);
}

// Every transfer of the trace, sent through the backend, gives exactly the
// recorded ioctl shape and the recorded answers.
void check_backend_against(const char *name)
{
	mpcal_spi_trace *tr = load(name);
	ASSERT_TRUE(tr);
	FakeSpidev s;
	ASSERT_NO_FATAL_FAILURE(open_fake_spidev(s, tr));
	Fake &f = s.f;
	adisd_spidev &sd = s.sd;
	mpcal_spi_bus &bus = s.bus;
	size_t expect_ioctls = 0;
	for (size_t i = 0; i < tr->n_transfers; i++) {
		const mpcal_spi_trace_transfer &t = tr->transfers[i];
		std::vector<uint16_t> rx(t.n);
		ASSERT_EQ(mpcal_spi_transfer(&bus, tr->tx + t.first, rx.data(), t.n, &t.timing), 0);
		for (uint32_t k = 0; k < t.n; k++)
			EXPECT_EQ(rx[k], tr->rx[t.first + k]) << name << " transfer " << i;
		expect_ioctls += t.timing.cs_high_us > ADISD_SPIDEV_KERNEL_CS_HIGH_US ? t.n : 1;
	}
	EXPECT_TRUE(f.errors.empty()) << name << ": " << f.errors[0];
	EXPECT_EQ(f.xfer, tr->n_transfers);
	EXPECT_EQ(f.messages, expect_ioctls);
	EXPECT_EQ(sd.ioctls, expect_ioctls);
	mpcal_spi_trace_free(tr);
}

TEST(Spidev, BackendMatchesEveryRecordedTrace)
{
	for (const char *n : {"powerup.trace", "steady_200hz.trace", "ea_alarm.trace",
	                      "disconnect_ones.trace", "timing_violation.trace"})
		check_backend_against(n);
}

TEST(Spidev, OneIoctlPerSampleInFastMode)
{
	mpcal_spi_trace *tr = load("steady_200hz.trace");
	ASSERT_TRUE(tr);
	size_t samples = 0;
	for (size_t i = 0; i < tr->n_transfers; i++)
		if (tr->transfers[i].n == ADIS_SAMPLE_FRAMES) {
			samples++;
			EXPECT_LE(tr->transfers[i].timing.cs_high_us,
			          ADISD_SPIDEV_KERNEL_CS_HIGH_US);
		}
	EXPECT_GT(samples, 100u);
	mpcal_spi_trace_free(tr);
}

// The driver itself, over spidev on the fake device, replays the recorded
// start-up and first samples frame for frame.
TEST(Spidev, DriverStartupOverSpidevIssuesTheRecordedTraffic)
{
	mpcal_spi_trace *tr = load("powerup.trace");
	ASSERT_TRUE(tr);
	FakeSpidev s;
	ASSERT_NO_FATAL_FAILURE(open_fake_spidev(s, tr));
	Fake &f = s.f;
	mpcal_spi_bus &bus = s.bus;
	adisd_vclock v{0};
	adisd_clock clk;
	adisd_clock_virtual(&clk, &v);
	adis_config cfg;
	adis_config_defaults(&cfg);
	adis_dev dev;
	adis_init(&dev, bus, &clk, &cfg);
	adis_startup_info info;
	ASSERT_EQ(adis_start(&dev, &info), ADIS_START_OK);
	size_t samples = 0;
	while (f.xfer < tr->n_transfers) {
		adis_raw raw;
		int e = 0;
		ASSERT_EQ(adis_read_sample(&dev, &raw, &e), ADIS_READ_OK);
		samples++;
	}
	EXPECT_TRUE(f.errors.empty()) << f.errors[0];
	EXPECT_EQ(samples, 4u);
	(void)now_of;
	mpcal_spi_trace_free(tr);
}

} // namespace
