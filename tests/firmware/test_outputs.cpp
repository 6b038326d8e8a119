// adisd's output files when the disk fills: a write that fails part way is cut
// back to the last whole record or line; the daemon counts every failure, logs
// the file and errno once per outage, marks each gap in the recording with an
// output-lost event, stops or streams on as on_write_error says, and ends with
// exit status 74. The full disk is injected through the daemon's write hook (an
// end-to-end run on a real full tmpfs is in tests/e2e). Also: a FIFO at an
// output path is refused by name at start-up instead of blocking it.
#include "daemon_util.h"
#include "lost_output.hpp"
#include "run_command.hpp"

#include <cerrno>
#include <csignal>
#include <cstring>
#include <functional>
#include <string>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>
#include <utility>
#include <vector>

extern "C" {
#include "adisd/output_file.h"
#include "mpcal/exit_codes.h"
}

using namespace fwtest;

namespace
{

// write(2) on a disk that is full for some of the calls: [from, to) by call
// index over all output files; the first call of each window writes half its
// bytes (the disk fills in the middle of it), the others fail with ENOSPC.
struct DiskFull {
	uint64_t calls = 0;
	std::vector<std::pair<uint64_t, uint64_t>> full;
};

ssize_t disk_full_write(void *ctx, int fd, const void *buf, size_t len)
{
	auto *df = (DiskFull *)ctx;
	const uint64_t k = df->calls++;
	for (const auto &w : df->full)
		if (k >= w.first && k < w.second) {
			if (k == w.first && len > 1)
				return write(fd, buf, len / 2);
			errno = ENOSPC;
			return -1;
		}
	return write(fd, buf, len);
}

struct Outputs {
	int rc = -1;
	std::unique_ptr<adisd> d;
	std::string rec, can, log;
};

// adisd on the emulator (rest, 20 s, seed 1) writing both files, run as main()
// runs it; the log and the summary captured.
Outputs run_daemon(const std::string &stem, DiskFull *df, bool stop,
                   const std::function<void(adisd_options &)> &more = {})
{
	Outputs r;
	adisd_options o;
	adisd_options_defaults(&o);
	o.log_level = ADISD_LOG_NOTICE;
	o.mlockall = false;
	o.duration_ns = 20000000000LL;
	o.stop_on_write_error = stop;
	const std::string src = "emu:" + scenario_file("rest 30 label=static\n", "outputs");
	snprintf(o.sensor, sizeof(o.sensor), "%s", src.c_str());
	r.rec = tmp_path((stem + ".rec").c_str());
	r.can = tmp_path((stem + ".can").c_str());
	snprintf(o.log_path, sizeof(o.log_path), "%s", r.rec.c_str());
	snprintf(o.can_log, sizeof(o.can_log), "%s", r.can.c_str());
	if (more)
		more(o);
	FILE *lf = tmpfile();
	adisd_log_set_stream(lf);
	adisd_stop_requested = 0;
	r.d.reset(new adisd{});
	if (df) {
		r.d->write_hook = disk_full_write;
		r.d->write_hook_ctx = df;
	}
	int rc = adisd_setup(r.d.get(), &o);
	if (rc == 0)
		rc = adisd_run(r.d.get());
	r.rc = adisd_finish_run(r.d.get(), rc);
	adisd_print_stats(r.d.get(), lf);
	adisd_teardown(r.d.get());
	adisd_log_set_stream(stderr);
	rewind(lf);
	char b[4096];
	size_t n;
	while ((n = fread(b, 1, sizeof(b), lf)) > 0)
		r.log.append(b, n);
	fclose(lf);
	return r;
}

void remove_files(const Outputs &r)
{
	unlink(r.rec.c_str());
	unlink(r.can.c_str());
}

bool has(const std::string &log, const std::string &what)
{
	return log.find(what) != std::string::npos;
}

TEST(OutputFile, FailedWriteIsCutBackToTheLastWholeUnit)
{
	const std::string path = tmp_path("unit.txt");
	DiskFull df;
	df.full = {{1, 3}}; // the second write: half of it, then ENOSPC
	adisd_output_file o;
	char err[200];
	ASSERT_EQ(adisd_output_open(&o, "test file", path.c_str(), disk_full_write, &df, err,
	                            sizeof(err)),
	          0)
	    << err;
	EXPECT_EQ(adisd_output_write(&o, "one\n", 4, 1), 0);
	EXPECT_EQ(adisd_output_write(&o, "two\nthree\n", 10, 2), -ENOSPC);
	EXPECT_FALSE(o.last_write_ok);
	EXPECT_TRUE(adisd_output_failing(&o));
	EXPECT_EQ(adisd_output_write(&o, "four\n", 5, 1), 0);
	adisd_output_close(&o);
	EXPECT_EQ(testcmd::read_file(path), "one\nfour\n"); // nothing torn in the middle
	EXPECT_EQ(o.bytes, 9u);
	EXPECT_EQ(o.units, 2u);
	EXPECT_EQ(o.lost, 2u);
	EXPECT_EQ(o.failures, 1u);
	EXPECT_EQ(o.last_errno, ENOSPC);
	unlink(path.c_str());
}

TEST(DiskFull, ContinuePolicyLosesOneContiguousRunPerOutageAndSaysSo)
{
	Outputs ref = run_daemon("ref", nullptr, false);
	ASSERT_EQ(ref.rc, 0) << ref.log;
	DiskFull df;
	df.full = {{40, 60}, {150, 170}}; // two outages of ten flushes
	Outputs r = run_daemon("full", &df, false);
	EXPECT_EQ(r.rc, MPCAL_EXIT_IOERR) << r.log;
	const adisd &d = *r.d;
	EXPECT_EQ(d.cnt.samples_out, ref.d->cnt.samples_out) << "CAN streaming went on";
	EXPECT_FALSE(d.output_stop);

	// the recording: what is in it was made, what is not is announced
	lostout::RecordingGaps g = lostout::compare_recordings(ref.rec, r.rec);
	EXPECT_EQ(g.outages, 2u);
	EXPECT_GT(g.missing, 0u);
	EXPECT_EQ(g.announced, g.missing);
	EXPECT_EQ(g.missing_at_end, 0u);
	EXPECT_EQ(d.rec_out.lost, g.missing);
	EXPECT_EQ(d.rec_out.units - d.rec_gap_written, g.samples + 2u /* START, STOP */);
	EXPECT_EQ(d.recw.records - d.rec_gap_made,
	          d.rec_out.units - d.rec_gap_written + d.rec_out.lost); // made = written + lost

	// the candump log: whole lines, each one the reference run wrote
	lostout::CandumpGaps c = lostout::compare_candump(ref.can, r.can);
	EXPECT_EQ(c.gaps, 2u);
	EXPECT_EQ(c.missing, d.cf.out.lost);
	EXPECT_EQ(c.lines, d.cf.out.units);
	EXPECT_EQ(d.cf.stats.sent, d.cf.out.units + d.cf.out.lost);

	// counted, in the HEALTH frames too, and logged with path and errno
	const uint64_t failures = d.rec_out.failures + d.cf.out.failures;
	EXPECT_GE(failures, 4u);
	EXPECT_EQ(d.ev.total[ADISD_EV_LOG_ERROR], failures);
	EXPECT_EQ(d.health.file_errors, failures > 255 ? 255u : failures);
	EXPECT_GT(c.file_errors, 0u);
	EXPECT_TRUE(has(r.log, "writing the recording " + r.rec +
	                           " failed: No space left on device (errno 28)"))
	    << r.log;
	EXPECT_TRUE(has(r.log, "writing the candump log " + r.can + " failed")) << r.log;
	EXPECT_TRUE(has(r.log, "writing the candump log " + r.can + " works again")) << r.log;
	EXPECT_FALSE(has(r.log, "writing an output file failed")) << "no line without the file";
	// the summary tells what reached the disk
	EXPECT_TRUE(has(r.log, std::to_string(d.rec_out.lost) + " lost to ")) << r.log;
	EXPECT_TRUE(has(r.log, "candump log: " + std::to_string(d.cf.stats.sent) + " lines, " +
	                           std::to_string(d.cf.out.units) + " written"))
	    << r.log;
	remove_files(ref);
	remove_files(r);
}

TEST(DiskFull, StopPolicyEndsTheRunWithTheDataLossStatus)
{
	Outputs ref = run_daemon("ref", nullptr, true);
	ASSERT_EQ(ref.rc, 0) << ref.log;
	DiskFull df;
	df.full = {{40, UINT64_MAX}}; // full from then on
	Outputs r = run_daemon("stop", &df, true);
	EXPECT_EQ(r.rc, MPCAL_EXIT_IOERR) << r.log;
	EXPECT_TRUE(r.d->output_stop);
	EXPECT_LT(r.d->cnt.samples_out, ref.d->cnt.samples_out / 2) << "the run ended early";
	EXPECT_TRUE(has(r.log, "on_write_error = stop: ending the run")) << r.log;
	lostout::RecordingGaps g = lostout::compare_recordings(ref.rec, r.rec);
	EXPECT_GT(g.samples, 0u);
	EXPECT_EQ(g.outages, 0u) << "nothing was written after the outage began";
	lostout::CandumpGaps c = lostout::compare_candump(ref.can, r.can);
	EXPECT_EQ(c.gaps, 1u); // the end
	EXPECT_GT(c.lines, 0u);
	remove_files(ref);
	remove_files(r);
}

TEST(DiskFull, ContinuePolicyRetriesOncePerFlushAtMost)
{
	DiskFull df;
	df.full = {{0, UINT64_MAX}}; // never writable
	Outputs r = run_daemon("never", &df, false);
	EXPECT_EQ(r.rc, MPCAL_EXIT_IOERR);
	// two files, one write attempt each per flush (the first one split in two)
	const uint64_t flushes = r.d->cnt.samples_out / ADISD_FLUSH_EVERY + 3;
	EXPECT_LE(df.calls, 2 * flushes + 1);
	EXPECT_EQ(r.d->rec_out.bytes, 0u);
	EXPECT_EQ(r.d->cf.out.bytes, 0u);
	remove_files(r);
}

// A real failing device: every write to /dev/full fails with ENOSPC, and a
// character device cannot be cut back (nothing to cut).
TEST(DiskFull, CandumpLogOnDevFullLosesEveryLineAndSaysSo)
{
	Outputs r = run_daemon("devfull", nullptr, false, [](adisd_options &o) {
		snprintf(o.can_log, sizeof(o.can_log), "/dev/full");
	});
	EXPECT_EQ(r.rc, MPCAL_EXIT_IOERR) << r.log;
	EXPECT_GT(r.d->cf.stats.sent, 0u);
	EXPECT_EQ(r.d->cf.out.lost, r.d->cf.stats.sent);
	EXPECT_EQ(r.d->cf.out.units, 0u);
	EXPECT_EQ(r.d->rec_out.lost, 0u) << "the recording is not affected";
	EXPECT_TRUE(has(r.log, "writing the candump log /dev/full failed: No space left on device"))
	    << r.log;
	remove_files(r);
}

// A file-size limit (RLIMIT_FSIZE, EFBIG) stops all three files at the same size,
// the SPI trace recorder's stdio stream included.
TEST(DiskFull, AFileSizeLimitIsAWriteFailureOfEveryOutput)
{
	const std::string trace = tmp_path("limit.trace");
	struct rlimit old;
	ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
	void (*old_handler)(int) = signal(SIGXFSZ, SIG_IGN);
	struct rlimit lim = old;
	lim.rlim_cur = 256 * 1024;
	ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &lim), 0);
	Outputs r = run_daemon("limit", nullptr, false, [&](adisd_options &o) {
		snprintf(o.record_spi, sizeof(o.record_spi), "%s", trace.c_str());
	});
	setrlimit(RLIMIT_FSIZE, &old);
	signal(SIGXFSZ, old_handler);
	EXPECT_EQ(r.rc, MPCAL_EXIT_IOERR) << r.log;
	EXPECT_GT(r.d->rec_out.failures, 0u);
	EXPECT_GT(r.d->cf.out.failures, 0u);
	EXPECT_GT(r.d->spitrace_failures, 0u);
	EXPECT_EQ(r.d->ev.total[ADISD_EV_LOG_ERROR],
	          r.d->rec_out.failures + r.d->cf.out.failures + r.d->spitrace_failures);
	EXPECT_TRUE(has(r.log, "writing the SPI trace " + trace + " failed: File too large"))
	    << r.log;
	EXPECT_TRUE(has(r.log, "writing the recording " + r.rec + " failed: File too large"))
	    << r.log;
	EXPECT_TRUE(has(r.log, "SPI trace: ")) << r.log;
	EXPECT_LE(lostout::lines_of(r.can).size(), r.d->cf.out.units);
	lostout::read_items(r.rec); // whole records only
	unlink(trace.c_str());
	remove_files(r);
}

// --- a FIFO at an output path: refused at once with its kind named

void fifo_refused(void (*set)(adisd_options &, const char *), const char *what)
{
	const std::string fifo = tmp_path("out.fifo");
	unlink(fifo.c_str());
	ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
	adisd_options o;
	adisd_options_defaults(&o);
	o.mlockall = false;
	const std::string src = "emu:" + scenario_file("rest 5 label=static\n", "fifo");
	snprintf(o.sensor, sizeof(o.sensor), "%s", src.c_str());
	set(o, fifo.c_str());
	FILE *lf = tmpfile();
	adisd_log_set_stream(lf);
	auto d = std::make_unique<adisd>();
	EXPECT_EQ(adisd_setup(d.get(), &o), MPCAL_EXIT_IOERR) << what;
	adisd_teardown(d.get());
	adisd_log_set_stream(stderr);
	rewind(lf);
	char b[1024] = {0};
	(void)!fread(b, 1, sizeof(b) - 1, lf);
	fclose(lf);
	EXPECT_TRUE(has(b, fifo)) << what << ": " << b;
	EXPECT_TRUE(has(b, "a FIFO")) << what << ": " << b;
	unlink(fifo.c_str());
}

TEST(Outputs, FifoAtAnOutputPathIsRefusedByKindWithoutBlocking)
{
	fifo_refused([](adisd_options &o,
	                const char *p) { snprintf(o.log_path, sizeof(o.log_path), "%s", p); },
	             "--log");
	fifo_refused([](adisd_options &o,
	                const char *p) { snprintf(o.can_log, sizeof(o.can_log), "%s", p); },
	             "--can-log");
	fifo_refused([](adisd_options &o,
	                const char *p) { snprintf(o.record_spi, sizeof(o.record_spi), "%s", p); },
	             "--record-spi");
}

} // namespace
