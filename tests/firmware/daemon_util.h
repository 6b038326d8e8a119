// Runs the whole daemon (adisd_core) in-process on the emulator or a trace and
// collects what it wrote: the native recording and the candump log.
#pragma once

#include "read_recording.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <unistd.h>
#include <utility>
#include <vector>

extern "C" {
#include "adisd/daemon.h"
#include "mpcal/candump.h"
#include "mpcal/recording.h"
}

namespace fwtest
{

inline std::string tmp_path(const char *stem)
{
	char p[128];
	snprintf(p, sizeof(p), "/tmp/adisd_test_%d_%s", (int)getpid(), stem);
	return p;
}

inline std::string scenario_file(const std::string &body, const char *stem = "scn")
{
	std::string path = tmp_path(stem) + ".scn";
	FILE *f = fopen(path.c_str(), "w");
	fprintf(
	    f,
	    "mpcal-scenario 1\nname test\nsite 39.36 200\nclock_ppm 35\nregister SMPL_PRD 0x07\n"
	    "temperature warmup 0 0\n%s",
	    body.c_str());
	fclose(f);
	return path;
}

struct Result {
	int rc = -1;
	std::unique_ptr<adisd> d;
	std::vector<mpcal_sample> samples; // from the recording
	std::vector<mpcal_rec_event> events;
	mpcal_rec_header header{};
	std::string can_log;
	bool stop_requested_after_run = false; // the signal flag as adisd_run left it
};

// Runs adisd with the options (defaults + tweak), optionally a bus wrapper
// and a hook called after setup (to add sinks).
inline Result run(std::function<void(adisd_options &)> tweak,
                  int (*wrap)(void *, const mpcal_spi_bus *, mpcal_spi_bus *) = nullptr,
                  void *wrap_ctx = nullptr, std::function<void(adisd &)> after_setup = {})
{
	Result r;
	adisd_options o;
	adisd_options_defaults(&o);
	o.log_level = 4;
	o.mlockall = false; // the test process is not the daemon
	std::string rec = tmp_path("rec"), can = tmp_path("can");
	snprintf(o.log_path, sizeof(o.log_path), "%s", rec.c_str());
	snprintf(o.can_log, sizeof(o.can_log), "%s", can.c_str());
	tweak(o);
	adisd_stop_requested = 0;
	adisd_reload_requested = 0;
	adisd_stats_requested = 0;
	r.d.reset(new adisd{});
	r.d->wrap_bus = wrap;
	r.d->wrap_ctx = wrap_ctx;
	r.rc = adisd_setup(r.d.get(), &o);
	if (r.rc == 0) {
		if (after_setup)
			after_setup(*r.d);
		r.rc = adisd_run(r.d.get());
		r.stop_requested_after_run = adisd_stop_requested != 0;
	}
	adisd_teardown(r.d.get());
	adisd_stop_requested = 0;
	// A run that never got the sensor up has no recording (or an empty one).
	FILE *probe = fopen(rec.c_str(), "rb");
	bool have = probe && fgetc(probe) != EOF;
	if (probe)
		fclose(probe);
	if (have) {
		testrec::Recording file = testrec::read_recording(rec);
		r.header = file.header;
		r.samples = std::move(file.samples);
		r.events = std::move(file.events);
	} else
		EXPECT_NE(r.rc, 0) << "a successful run must write its recording";
	FILE *f = fopen(can.c_str(), "r");
	if (f) {
		char buf[4096];
		size_t n;
		while ((n = fread(buf, 1, sizeof(buf), f)) > 0)
			r.can_log.append(buf, n);
		fclose(f);
	}
	unlink(rec.c_str());
	unlink(can.c_str());
	return r;
}

inline uint64_t ev(const Result &r, adisd_event e)
{
	return r.d->ev.total[e];
}

} // namespace fwtest
