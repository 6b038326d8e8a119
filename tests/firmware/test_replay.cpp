// Replays of the recorded SPI traces in tests/data through the whole daemon.
// The test decodes the trace itself (independently of the driver: register
// words by datasheet rules) and checks that every sample the daemon recorded
// is exactly the words of a sample read in the trace, at its data-ready time,
// with the datasheet-nominal scales applied exactly, and that the fault
// counters and recoveries match what the trace holds.
#include "daemon_util.h"

#include <map>

extern "C" {
#include "mpcal/adis16350_regs.h"
#include "mpcal/spi_trace.h"
}

using namespace fwtest;

namespace
{

struct Expected {
	std::map<uint64_t, std::vector<uint16_t>> samples; // drdy time -> 10 words
	uint64_t ones = 0, zeros = 0, ea = 0;
};

// A sample read is the 11-frame transfer that starts with the SUPPLY_OUT read;
// the words come back one frame late. It is a good sample if no word is
// stuck, every word has ND, the unused bits of the 12-bit words are clear, and
// (with EA) the STATUS read after it is sane.
Expected decode_trace(const mpcal_spi_trace *tr)
{
	Expected ex;
	for (size_t i = 0; i < tr->n_transfers; i++) {
		const mpcal_spi_trace_transfer &t = tr->transfers[i];
		if (t.n != 11 || tr->tx[t.first] != 0x0200 || t.rc != 0)
			continue;
		std::vector<uint16_t> w(tr->rx + t.first + 1, tr->rx + t.first + 11);
		bool ones = true, zeros = true, nd = true, unused = false, ea = false;
		for (size_t k = 0; k < 10; k++) {
			ones = ones && w[k] == 0xFFFF;
			zeros = zeros && w[k] == 0x0000;
			nd = nd && (w[k] & 0x8000);
			ea = ea || (w[k] & 0x4000);
		}
		for (size_t k : {0, 7, 8, 9})
			unused = unused || (w[k] & 0x3000);
		if (ones || unused) {
			ex.ones++;
			continue;
		}
		if (zeros) {
			ex.zeros++;
			continue;
		}
		if (!nd)
			continue;
		if (ea) {
			const mpcal_spi_trace_transfer &s = tr->transfers[i + 1];
			if (s.n != 2 || tr->tx[s.first] != 0x3C00 || (tr->rx[s.first + 1] & 0x00C0))
				continue;
			ex.ea++;
		}
		ex.samples[t.t_ns] = w;
	}
	return ex;
}

struct TraceCase {
	const char *file;
	const char *config; // extra INI (the recording's settings), or ""
	adisd_event fault;
	uint64_t fault_min;
	uint64_t reinits;
};

// By name: gtest would otherwise print the case's bytes, padding included, which
// nothing wrote (memcheck sees that read).
void PrintTo(const TraceCase &c, std::ostream *os)
{
	*os << c.file;
}

class Replay : public ::testing::TestWithParam<TraceCase>
{
};

TEST_P(Replay, DecodedSamplesMatchTheTraceExactly)
{
	const TraceCase &c = GetParam();
	std::string path = std::string(MPCAL_TEST_DATA_DIR) + "/" + c.file;
	mpcal_spi_trace *tr = nullptr;
	char err[300];
	ASSERT_EQ(mpcal_spi_trace_load(path.c_str(), &tr, err, sizeof(err)), 0) << err;
	// Honestly labelled: every trace says it is an emulator recording.
	ASSERT_TRUE(tr->comment);
	EXPECT_NE(std::string(tr->comment).find("emulator recording"), std::string::npos);
	Expected ex = decode_trace(tr);
	mpcal_spi_trace_free(tr);

	Result r = run([&](adisd_options &o) {
		snprintf(o.replay_spi, sizeof(o.replay_spi), "%s", path.c_str());
		o.rate_native = true; // the SPI traffic does not depend on the output rate
		if (c.config[0]) {
			std::string conf = std::string(MPCAL_TEST_DATA_DIR) + "/" + c.config;
			char e2[300];
			ASSERT_EQ(adisd_options_load_ini(&o, conf.c_str(), e2, sizeof(e2)), 0)
			    << e2;
		}
	});
	ASSERT_EQ(r.rc, 0) << c.file;
	ASSERT_EQ(r.samples.size(), ex.samples.size()) << c.file;
	for (const auto &s : r.samples) {
		auto it = ex.samples.find(s.t_ns);
		ASSERT_NE(it, ex.samples.end()) << c.file << ": no sample read at " << s.t_ns;
		for (int k = 0; k < 10; k++)
			EXPECT_EQ(s.raw[k], it->second[(size_t)k]) << c.file << " word " << k;
		for (int a = 0; a < 3; a++) {
			// datasheet scales, exactly: 2.522 mg and 0.07326 deg/s per LSB
			EXPECT_EQ(s.accel[a], mpcal_raw14(it->second[(size_t)(4 + a)]) * 2522);
			EXPECT_EQ(s.gyro[a], mpcal_raw14(it->second[(size_t)(1 + a)]) * 73260);
		}
		EXPECT_EQ((s.flags & MPCAL_SF_EA) != 0, (it->second[0] & 0x4000) != 0);
	}
	EXPECT_EQ(ev(r, ADISD_EV_ALL_ONES), ex.ones) << c.file;
	EXPECT_EQ(ev(r, ADISD_EV_ALL_ZEROS), ex.zeros) << c.file;
	EXPECT_EQ(ev(r, ADISD_EV_EA), ex.ea) << c.file;
	if (c.fault_min) {
		EXPECT_GE(ev(r, c.fault), c.fault_min) << c.file;
	}
	EXPECT_EQ(ev(r, ADISD_EV_REINIT), c.reinits) << c.file;
}

INSTANTIATE_TEST_SUITE_P(
    Traces, Replay,
    ::testing::Values(TraceCase{"powerup.trace", "", ADISD_EV_COUNT, 0, 0},
                      TraceCase{"steady_200hz.trace", "", ADISD_EV_COUNT, 0, 0},
                      TraceCase{"ea_alarm.trace", "", ADISD_EV_ALARM, 15, 0},
                      TraceCase{"selftest_fail.trace", "", ADISD_EV_SELFTEST, 1, 0},
                      TraceCase{"disconnect_ones.trace", "", ADISD_EV_ALL_ONES, 3, 1},
                      TraceCase{"disconnect_zeros.trace", "", ADISD_EV_ALL_ZEROS, 3, 1},
                      TraceCase{"drdy_stop.trace", "", ADISD_EV_DRDY_TIMEOUT, 3, 1},
                      TraceCase{"timing_violation.trace", "scenarios/timing.conf", ADISD_EV_EA, 1,
                                1}),
    [](const ::testing::TestParamInfo<TraceCase> &i) {
	    std::string n = i.param.file;
	    return n.substr(0, n.find('.'));
    });

TEST(Replay, SteadyTraceResampledLiesOnTheGrid)
{
	std::string path = std::string(MPCAL_TEST_DATA_DIR) + "/steady_200hz.trace";
	Result r = run([&](adisd_options &o) {
		snprintf(o.replay_spi, sizeof(o.replay_spi), "%s", path.c_str());
	});
	ASSERT_EQ(r.rc, 0);
	ASSERT_EQ(r.samples.size(), 100u); // recorded with --duration 0.5
	for (size_t i = 1; i < r.samples.size(); i++) {
		EXPECT_EQ(r.samples[i].seq, r.samples[i - 1].seq + 1);
		EXPECT_EQ(r.samples[i].t_ns % ADISD_GRID_NS, 0u);
	}
}

TEST(Replay, DepartureFromTheTraceFailsLoudly)
{
	std::string path = std::string(MPCAL_TEST_DATA_DIR) + "/steady_200hz.trace";
	Result r = run([&](adisd_options &o) {
		snprintf(o.replay_spi, sizeof(o.replay_spi), "%s", path.c_str());
		o.adis.filter_m = 4; // configures SENS_AVG differently from the recording
	});
	EXPECT_EQ(r.rc, MPCAL_EXIT_SOFTWARE);
	EXPECT_TRUE(r.samples.empty());
}

} // namespace
