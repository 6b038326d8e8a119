// adisd --sensor emu:paper39 --duration 500 --can-log X --log Y, run as a
// process. Both outputs decode (candump: can-utils format + the CAN layout
// decoder; recording: the MPCALREC reader) to the same samples: same sequence
// numbers and times, values equal within the CAN wire quantisation; no
// sequence gap; exactly duration x 200 samples; every time stamp on the
// 200.000 Hz grid.
#include "read_recording.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

extern "C" {
#include "mpcal/can_layout.h"
#include "mpcal/candump.h"
#include "mpcal/recording.h"
}

namespace
{

constexpr double kDuration = 500.0; // s; the scenario lasts about 550 s
constexpr uint64_t kGrid = 5000000;

struct Outputs {
	std::string dir, can, rec;
	int rc = -1;
};

Outputs run_adisd()
{
	Outputs o;
	o.dir = std::string(MPCAL_BINARY_DIR) + "/tests/e2e/out_" + std::to_string(getpid());
	std::string mk = "mkdir -p '" + o.dir + "'";
	EXPECT_EQ(std::system(mk.c_str()), 0);
	o.can = o.dir + "/paper39.log";
	o.rec = o.dir + "/paper39.rec";
	std::string cmd = std::string(MPCAL_TEST_LAUNCHER) + " '" + ADISD_EXE +
	                  "' --sensor emu:paper39 --duration " + std::to_string(kDuration) +
	                  " --can-log '" + o.can + "' --log '" + o.rec + "' 2> '" + o.dir +
	                  "/stderr.txt'";
	int st = std::system(cmd.c_str());
	o.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
	return o;
}

std::vector<mpcal_sample> read_can(const std::string &path, uint64_t *gaps)
{
	std::vector<mpcal_sample> v;
	FILE *f = fopen(path.c_str(), "r");
	EXPECT_TRUE(f);
	if (!f)
		return v;
	auto rd = std::make_unique<mpcal_candump_reader>();
	auto dec = std::make_unique<mpcal_can_decoder>();
	mpcal_candump_reader_init(rd.get(), f);
	mpcal_can_decoder_init(dec.get(), nullptr, 0);
	mpcal_candump_record rec;
	mpcal_candump_error err;
	int rc;
	mpcal_sample s;
	uint32_t missing;
	*gaps = 0;
	while ((rc = mpcal_candump_read(rd.get(), &rec, &err)) != 0) {
		EXPECT_EQ(rc, 1) << "line " << err.line << ": " << err.reason;
		if (rc != 1)
			break;
		EXPECT_STREQ(rec.iface, "can0");
		EXPECT_EQ(mpcal_can_decoder_push(dec.get(), &rec.frame), 0);
		while (mpcal_can_decoder_pop(dec.get(), &s, &missing) == 1) {
			*gaps += missing;
			v.push_back(s);
		}
	}
	mpcal_can_decoder_flush(dec.get());
	while (mpcal_can_decoder_pop(dec.get(), &s, &missing) == 1) {
		*gaps += missing;
		v.push_back(s);
	}
	EXPECT_EQ(dec->stats.malformed, 0u);
	EXPECT_EQ(dec->stats.incomplete, 0u);
	fclose(f);
	return v;
}

TEST(EndToEnd, Paper39CandumpAndRecordingAgree)
{
	Outputs o = run_adisd();
	ASSERT_EQ(o.rc, 0) << "see " << o.dir << "/stderr.txt";
	const testrec::Recording file = testrec::read_recording(o.rec);
	const mpcal_rec_header &h = file.header;
	const std::vector<mpcal_sample> &rec = file.samples;
	uint64_t can_gaps = 0;
	std::vector<mpcal_sample> can = read_can(o.can, &can_gaps);

	const size_t want = (size_t)(kDuration * 200.0);
	ASSERT_EQ(rec.size(), want);
	ASSERT_EQ(can.size(), want);
	EXPECT_EQ(can_gaps, 0u);
	EXPECT_EQ(h.output_rate_uhz, 200000000u);
	EXPECT_STREQ(h.source, "emu:paper39");
	EXPECT_EQ(h.smpl_prd, 0x0007);

	for (size_t i = 0; i < want; i++) {
		const mpcal_sample &r = rec[i], &c = can[i];
		// the 200.000 Hz grid in board time, no gap
		ASSERT_EQ(r.t_ns % kGrid, 0u) << i;
		if (i) {
			ASSERT_EQ(r.seq, rec[i - 1].seq + 1) << i;
			ASSERT_EQ(r.t_ns - rec[i - 1].t_ns, kGrid) << i;
		}
		ASSERT_TRUE(r.flags & MPCAL_SF_RESAMPLED);
		ASSERT_FALSE(r.flags & (MPCAL_SF_GAP | MPCAL_SF_STALE));
		// the same sample from the CAN stream
		ASSERT_EQ(c.seq, r.seq) << i;
		ASSERT_EQ(c.t_ns, r.t_ns) << i;
		for (int a = 0; a < 3; a++) {
			ASSERT_NEAR(c.accel[a], r.accel[a], MPCAL_CAN_ACCEL_UNITS_PER_BIT / 2) << i;
			ASSERT_NEAR(c.gyro[a], r.gyro[a], MPCAL_CAN_GYRO_UNITS_PER_BIT / 2) << i;
		}
		ASSERT_EQ(c.flags & (MPCAL_SF_EA | MPCAL_SF_RESAMPLED | MPCAL_SF_GAP),
		          r.flags & (MPCAL_SF_EA | MPCAL_SF_RESAMPLED | MPCAL_SF_GAP))
		    << i;
	}
	// A static pose of the session reads about 1 g.
	const mpcal_sample &m = rec[want / 2];
	double g2 = 0;
	for (int a = 0; a < 3; a++)
		g2 += (m.accel[a] * 1e-6) * (m.accel[a] * 1e-6);
	EXPECT_NEAR(std::sqrt(g2), 1.0, 0.2);
	std::string rm = "rm -rf '" + o.dir + "'";
	EXPECT_EQ(std::system(rm.c_str()), 0);
}

} // namespace
