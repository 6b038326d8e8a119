// SPI trace recorder and replay: a recording of the emulator replays
// identically, and any departure from it fails loudly, naming the frame.
#include "emu_test_util.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

extern "C" {
#include "mpcal/spi_trace.h"
}

using namespace emutest;

namespace
{

uint64_t clock_of(void *ctx)
{
	return *static_cast<uint64_t *>(ctx);
}

std::string tmp_path(const char *name)
{
	return std::string(MPCAL_BINARY_DIR) + "/emu_spitrace_" + name + "_" +
	       std::to_string((long)getpid()) + ".trace";
}

std::string slurp(const std::string &p)
{
	std::ifstream f(p);
	std::stringstream ss;
	ss << f.rdbuf();
	return ss.str();
}

const mpcal_spi_timing kFast = {2000000, 0, 32};

// A small driver: configure, then pipelined reads paced by data-ready.
struct Driver {
	mpcal_spi_bus bus;
	uint64_t *now;
	adis_emu *e; // for data-ready while recording; null on replay
	std::vector<uint16_t> got;
	int run(const std::vector<uint16_t> *edges_in, std::vector<uint16_t> *mutate = nullptr,
	        size_t mutate_at = 0)
	{
		const uint16_t cfg[] = {
		    adis_write_cmd(ADIS_REG_SMPL_PRD, 0x07),
		    adis_write_cmd(ADIS_REG_MSC_CTRL,
		                   ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH),
		    adis_read_cmd(ADIS_REG_SMPL_PRD), adis_read_cmd(ADIS_REG_MSC_CTRL), 0};
		uint16_t rx[MPCAL_SPI_MAX_FRAMES];
		const mpcal_spi_timing slow = {300000, 0, 110};
		int rc = mpcal_spi_transfer(&bus, cfg, rx, 5, &slow);
		if (rc)
			return rc;
		got.insert(got.end(), rx, rx + 5);
		(void)edges_in;
		for (size_t s = 0; s < 50; s++) {
			if (e) {
				uint64_t edge;
				if (adis_emu_drdy_next_edge(e, *now, &edge))
					return -ETIMEDOUT;
				*now = edge + 20000;
			}
			std::vector<uint16_t> tx;
			for (uint8_t a = ADIS_REG_XGYRO_OUT; a <= ADIS_REG_ZACCL_OUT;
			     a = (uint8_t)(a + 2))
				tx.push_back(adis_read_cmd(a));
			tx.push_back(0);
			if (mutate && s == mutate_at)
				tx = *mutate;
			rc = mpcal_spi_transfer(&bus, tx.data(), rx, tx.size(), &kFast);
			if (rc)
				return rc;
			got.insert(got.end(), rx, rx + tx.size());
		}
		return 0;
	}
};

struct Recording {
	std::string path;
	std::vector<uint16_t> words;
	size_t transfers = 0;
};

Recording record(const char *name)
{
	Recording r;
	r.path = tmp_path(name);
	auto sc = load("static9000.scn");
	EmuPtr e(adis_emu_create(sc.get(), 9));
	uint64_t now = ADIS_POWERUP_NS + 1000;
	mpcal_spi_bus inner;
	EXPECT_EQ(adis_emu_spi_bus_open(&inner, e.get(), &now), 0);
	mpcal_spi_recorder *rec = mpcal_spi_recorder_open(
	    r.path.c_str(), &inner, clock_of, &now,
	    "emulator recording (static9000.scn, seed 9)\nregenerate: emu_spitrace_test");
	EXPECT_NE(rec, nullptr);
	Driver d{{}, &now, e.get(), {}};
	mpcal_spi_recorder_bus(rec, &d.bus);
	EXPECT_EQ(mpcal_spi_recorder_event(rec, now, "drdy", 1), 0);
	EXPECT_EQ(d.run(nullptr), 0);
	d.bus.ops->close(d.bus.ctx);
	inner.ops->close(inner.ctx);
	r.words = d.got;
	r.transfers = 51;
	return r;
}

mpcal_spi_replay *open_replay(const std::string &path, unsigned flags)
{
	mpcal_spi_trace *tr = nullptr;
	char err[256];
	EXPECT_EQ(mpcal_spi_trace_load(path.c_str(), &tr, err, sizeof err), 0) << err;
	return mpcal_spi_replay_open(tr, flags);
}

TEST(SpiTrace, RecordsEveryTransfer)
{
	Recording r = record("rec");
	mpcal_spi_trace *tr = nullptr;
	char err[256];
	ASSERT_EQ(mpcal_spi_trace_load(r.path.c_str(), &tr, err, sizeof err), 0) << err;
	EXPECT_EQ(tr->version, 1);
	EXPECT_EQ(tr->n_transfers, r.transfers);
	EXPECT_EQ(tr->n_frames, r.words.size());
	for (size_t i = 0; i < tr->n_frames; i++)
		EXPECT_EQ(tr->rx[i], r.words[i]) << "frame " << i;
	EXPECT_NE(std::string(tr->comment).find("emulator recording"), std::string::npos);
	ASSERT_EQ(tr->n_events, 1u);
	EXPECT_STREQ(tr->events[0].name, "drdy");
	EXPECT_EQ(tr->transfers[0].timing.sclk_hz, 300000u);
	EXPECT_EQ(tr->transfers[1].timing.sclk_hz, 2000000u);
	EXPECT_EQ(tr->transfers[1].timing.cs_high_us, 32u);
	// times increase and the duration is what the virtual clock advanced
	for (size_t i = 1; i < tr->n_transfers; i++)
		EXPECT_GT(tr->transfers[i].t_ns, tr->transfers[i - 1].t_ns);
	EXPECT_EQ(tr->transfers[1].dur_ns, 7u * (8000 + 32000)) << "7 frames of 40 us";
	// the sensor replied: the second config read returns SMPL_PRD = 7
	EXPECT_EQ(tr->rx[3], 0x0007u);
	// data words carry ND
	EXPECT_TRUE(tr->rx[tr->transfers[1].first + 1] & ADIS_OUT_ND);
	mpcal_spi_trace_free(tr);
	std::remove(r.path.c_str());
}

TEST(SpiTrace, ReplayAnswersFromTheTrace)
{
	Recording r = record("replay");
	mpcal_spi_replay *rp = open_replay(r.path, 0);
	ASSERT_NE(rp, nullptr);
	uint64_t now = 0;
	Driver d{{}, &now, nullptr, {}};
	mpcal_spi_replay_bus(rp, &d.bus);
	uint64_t t;
	ASSERT_EQ(mpcal_spi_replay_next_time(rp, &t), 0);
	EXPECT_EQ(t, ADIS_POWERUP_NS + 1000);
	EXPECT_EQ(d.run(nullptr), 0);
	EXPECT_EQ(d.got, r.words);
	EXPECT_EQ(mpcal_spi_replay_position(rp), r.transfers);
	EXPECT_EQ(mpcal_spi_replay_error(rp), nullptr);
	// one transfer more than recorded
	uint16_t tx = 0, rx;
	EXPECT_EQ(mpcal_spi_transfer(&d.bus, &tx, &rx, 1, &kFast), -ENODATA);
	EXPECT_NE(std::string(mpcal_spi_replay_error(rp)).find("ended"), std::string::npos);
	EXPECT_EQ(mpcal_spi_replay_next_time(rp, &t), -1);
	d.bus.ops->close(d.bus.ctx);
	std::remove(r.path.c_str());
}

TEST(SpiTrace, ReplayDetectsADepartingFrame)
{
	Recording r = record("depart");
	mpcal_spi_replay *rp = open_replay(r.path, MPCAL_REPLAY_QUIET);
	uint64_t now = 0;
	Driver d{{}, &now, nullptr, {}};
	mpcal_spi_replay_bus(rp, &d.bus);
	// transfer 3 (sample 2) reads STATUS instead of ZACCL in its 6th word
	std::vector<uint16_t> bad;
	for (uint8_t a = ADIS_REG_XGYRO_OUT; a <= ADIS_REG_ZACCL_OUT; a = (uint8_t)(a + 2))
		bad.push_back(adis_read_cmd(a));
	bad.push_back(0);
	bad[5] = adis_read_cmd(ADIS_REG_STATUS);
	EXPECT_EQ(d.run(nullptr, &bad, 2), -EPROTO);
	const std::string msg = mpcal_spi_replay_error(rp);
	// frames: 5 config + 2 x 7 + 5 = frame 24
	EXPECT_NE(msg.find("frame 24 (transfer 3, word 5"), std::string::npos) << msg;
	EXPECT_NE(msg.find("expected tx 0x0e00, got 0x3c00"), std::string::npos) << msg;
	// it stays failed
	uint16_t tx = 0, rx;
	EXPECT_EQ(mpcal_spi_transfer(&d.bus, &tx, &rx, 1, &kFast), -EPROTO);
	d.bus.ops->close(d.bus.ctx);

	// a different frame count
	rp = open_replay(r.path, MPCAL_REPLAY_QUIET);
	mpcal_spi_replay_bus(rp, &d.bus);
	bad.pop_back();
	bad[5] = adis_read_cmd(ADIS_REG_ZACCL_OUT);
	EXPECT_EQ(d.run(nullptr, &bad, 0), -EPROTO);
	EXPECT_NE(std::string(mpcal_spi_replay_error(rp)).find("expected 7 frames, got 6"),
	          std::string::npos)
	    << mpcal_spi_replay_error(rp);
	d.bus.ops->close(d.bus.ctx);
	std::remove(r.path.c_str());
}

TEST(SpiTrace, ReplayChecksTimingUnlessTold)
{
	Recording r = record("timing");
	const uint16_t cfg[] = {
	    adis_write_cmd(ADIS_REG_SMPL_PRD, 0x07),
	    adis_write_cmd(ADIS_REG_MSC_CTRL, ADIS_MSC_DRDY_ENABLE | ADIS_MSC_DRDY_ACTIVE_HIGH),
	    adis_read_cmd(ADIS_REG_SMPL_PRD), adis_read_cmd(ADIS_REG_MSC_CTRL), 0};
	const mpcal_spi_timing other = {1000000, 0, 110};
	uint16_t rx[8];
	mpcal_spi_bus bus;
	mpcal_spi_replay *rp = open_replay(r.path, MPCAL_REPLAY_QUIET);
	mpcal_spi_replay_bus(rp, &bus);
	EXPECT_EQ(mpcal_spi_transfer(&bus, cfg, rx, 5, &other), -EPROTO);
	EXPECT_NE(std::string(mpcal_spi_replay_error(rp)).find("expected timing sclk 300000 Hz"),
	          std::string::npos);
	bus.ops->close(bus.ctx);
	rp = open_replay(r.path, MPCAL_REPLAY_QUIET | MPCAL_REPLAY_IGNORE_TIMING);
	mpcal_spi_replay_bus(rp, &bus);
	EXPECT_EQ(mpcal_spi_transfer(&bus, cfg, rx, 5, &other), 0);
	EXPECT_EQ(rx[3], 0x0007u);
	bus.ops->close(bus.ctx);
	std::remove(r.path.c_str());
}

// An inner backend's error is recorded and replayed as such.
int failing_transfer(void *, const uint16_t *, uint16_t *rx, size_t n, const mpcal_spi_timing *)
{
	for (size_t i = 0; i < n; i++)
		rx[i] = 0xDEAD;
	return -EIO;
}
void no_close(void *)
{
}
const mpcal_spi_bus_ops failing_ops = {failing_transfer, no_close};

TEST(SpiTrace, RecordsBackendErrors)
{
	const std::string path = tmp_path("err");
	uint64_t now = 5;
	mpcal_spi_bus inner = {&failing_ops, nullptr};
	mpcal_spi_recorder *rec =
	    mpcal_spi_recorder_open(path.c_str(), &inner, clock_of, &now, nullptr);
	ASSERT_NE(rec, nullptr);
	mpcal_spi_bus bus;
	mpcal_spi_recorder_bus(rec, &bus);
	uint16_t tx[2] = {0x3C00, 0}, rx[2];
	EXPECT_EQ(mpcal_spi_transfer(&bus, tx, rx, 2, &kFast), -EIO);
	EXPECT_EQ(mpcal_spi_recorder_close(rec), 0);
	EXPECT_NE(slurp(path).find("X 5 0 2000000 0 32 -5 2 3c00:dead 0000:dead"),
	          std::string::npos)
	    << slurp(path);
	mpcal_spi_replay *rp = open_replay(path, 0);
	mpcal_spi_replay_bus(rp, &bus);
	EXPECT_EQ(mpcal_spi_transfer(&bus, tx, rx, 2, &kFast), -EIO);
	EXPECT_EQ(rx[0], 0xDEAD);
	bus.ops->close(bus.ctx);
	std::remove(path.c_str());
}

TEST(SpiTrace, RejectsBadTraces)
{
	struct {
		const char *text, *msg;
	} cases[] = {
	    {"", "t:1: empty file"},
	    {"hello\n", "t:1: not an SPI trace"},
	    {"mpcal-spitrace 2\n", "t:1: trace format version 2 is not supported"},
	    {"mpcal-spitrace 1\nX 1 2 3\n", "t:2: transfer: expected"},
	    {"mpcal-spitrace 1\nX 10 0 2000000 0 32 0 1 zzzz:0000\n", "t:2: transfer: word 0"},
	    {"mpcal-spitrace 1\nX 10 0 2000000 0 32 0 1 0000:0000 0000:0000\n",
	     "t:2: transfer: more"},
	    {"mpcal-spitrace 1\nX 10 0 2000000 0 32 0 1 0000:0000\nX 9 0 2000000 0 32 0 1 "
	     "0000:0000\n",
	     "t:3: transfer time goes backwards"},
	    {"mpcal-spitrace 1\nQ\n", "t:2: unknown record"},
	    {"mpcal-spitrace 1\nE 5 drdy\n", "t:2: event: bad value"},
	};
	for (auto &c : cases) {
		mpcal_spi_trace *tr = nullptr;
		char err[256] = "";
		EXPECT_NE(mpcal_spi_trace_parse(c.text, "t", &tr, err, sizeof err), 0) << c.text;
		EXPECT_EQ(tr, nullptr);
		EXPECT_NE(std::string(err).find(c.msg), std::string::npos) << err;
	}
	mpcal_spi_trace *tr = nullptr;
	char err[256];
	EXPECT_NE(mpcal_spi_trace_load("/nonexistent/x.trace", &tr, err, sizeof err), 0);
	EXPECT_NE(std::string(err).find("/nonexistent/x.trace:0: cannot open"), std::string::npos);
	// a minimal valid one, CRLF and comments allowed
	ASSERT_EQ(mpcal_spi_trace_parse("mpcal-spitrace 1\r\n# c\r\nX 1 2 3 4 5 0 1 abcd:1234\r\n",
	                                "t", &tr, err, sizeof err),
	          0)
	    << err;
	EXPECT_EQ(tr->n_frames, 1u);
	EXPECT_EQ(tr->tx[0], 0xabcd);
	EXPECT_EQ(tr->rx[0], 0x1234);
	mpcal_spi_trace_free(tr);
}

} // namespace

TEST(SpiTrace, ReplaysAZeroFrameTransfer)
{
	// A trace whose only transfer carries no frame has no frame array at all: the
	// replay must answer it without offsetting into the missing array.
	mpcal_spi_trace *tr = nullptr;
	char err[256];
	ASSERT_EQ(mpcal_spi_trace_parse("mpcal-spitrace 1\nX 1000 10 2000000 0 32 0 0\n", "zero",
	                                &tr, err, sizeof err),
	          0)
	    << err;
	ASSERT_EQ(tr->n_transfers, 1u);
	EXPECT_EQ(tr->n_frames, 0u);
	mpcal_spi_replay *rp = mpcal_spi_replay_open(tr, MPCAL_REPLAY_QUIET);
	ASSERT_NE(rp, nullptr);
	mpcal_spi_bus bus;
	mpcal_spi_replay_bus(rp, &bus);
	uint16_t rx = 0xBEEF;
	EXPECT_EQ(mpcal_spi_transfer(&bus, nullptr, &rx, 0, &kFast), 0);
	EXPECT_EQ(rx, 0xBEEFu) << "nothing written for no frame";
	EXPECT_EQ(mpcal_spi_replay_position(rp), 1u);
	EXPECT_EQ(mpcal_spi_replay_error(rp), nullptr);
	bus.ops->close(bus.ctx);
}

TEST(SpiTrace, AFifoIsRefusedWithoutBlocking)
{
	char dir[] = "/tmp/spitrace_fifo_XXXXXX";
	ASSERT_NE(mkdtemp(dir), nullptr);
	const std::string fifo = std::string(dir) + "/x.trace";
	ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
	mpcal_spi_trace *tr = nullptr;
	char err[256] = "";
	EXPECT_LT(mpcal_spi_trace_load(fifo.c_str(), &tr, err, sizeof err), 0);
	EXPECT_EQ(tr, nullptr);
	EXPECT_NE(std::string(err).find("a FIFO"), std::string::npos) << err;
	unlink(fifo.c_str());
	rmdir(dir);
}
