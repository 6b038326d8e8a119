// What a run of adisd that could not write all of its output left in its files,
// against a run with the same seed that lost nothing: every record and candump
// line the lossy run wrote is one the reference run wrote, in the same order and
// byte for byte (nothing invented, nothing torn); what is missing is one
// contiguous run per outage; in the recording each run is announced by an
// output-lost event (MPCAL_EV_OUTPUT_LOST) right before the first record after
// it, with the number of records in the run.
#pragma once

#include "read_recording.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <vector>

extern "C" {
#include "mpcal/can_layout.h"
#include "mpcal/candump.h"
#include "mpcal/recording.h"
}

namespace lostout
{

using Bytes = std::array<uint8_t, MPCAL_REC_RECORD_SIZE>;

// Every record in file order (the reader strict: a torn record is a failure).
inline std::vector<mpcal_rec_item> read_items(const std::string &path)
{
	return testrec::read_recording(path).items;
}

inline Bytes encode(const mpcal_sample &s)
{
	Bytes b;
	mpcal_rec_encode_sample(&s, b.data());
	return b;
}

struct RecordingGaps {
	size_t samples = 0;          // samples in the lossy file
	size_t outages = 0;          // output-lost events in it
	uint64_t announced = 0;      // the records they say were lost
	uint64_t missing = 0;        // records of the reference run not in the lossy file
	uint64_t missing_at_end = 0; // of which after its last sample
};

inline RecordingGaps compare_recordings(const std::string &ref_path, const std::string &lossy_path)
{
	RecordingGaps g;
	const std::vector<mpcal_rec_item> ref = read_items(ref_path),
	                                  lossy = read_items(lossy_path);
	std::map<uint32_t, size_t> at; // sequence number -> index in ref
	for (size_t i = 0; i < ref.size(); i++)
		if (ref[i].type == MPCAL_REC_SAMPLE)
			at[ref[i].u.sample.seq] = i;
	bool have_prev = false;
	size_t prev = 0;                         // index in ref of the last sample written
	const mpcal_rec_event *notice = nullptr; // output-lost event since then
	for (const mpcal_rec_item &it : lossy) {
		if (it.type == MPCAL_REC_EVENT) {
			if (it.u.event.code == MPCAL_EV_OUTPUT_LOST) {
				EXPECT_EQ(notice, nullptr) << "two output-lost events in a row";
				notice = &it.u.event;
				g.outages++;
				g.announced += it.u.event.value;
				EXPECT_NE(it.u.event.value2, 0u) << "the errno of the failed write";
			}
			continue;
		}
		const mpcal_sample &s = it.u.sample;
		auto f = at.find(s.seq);
		if (f == at.end()) {
			ADD_FAILURE()
			    << "sample seq " << s.seq << " is not one the reference run made";
			continue;
		}
		EXPECT_EQ(encode(s), encode(ref[f->second].u.sample))
		    << "sample seq " << s.seq << " differs from the reference run's";
		g.samples++;
		const size_t skipped = have_prev ? f->second - prev - 1 : 0;
		if (notice) {
			EXPECT_EQ(notice->seq, s.seq) << "the gap event names the next sample";
			EXPECT_EQ(notice->value, skipped) << "records lost before seq " << s.seq;
		} else if (have_prev) {
			// nothing lost without a notice (events between samples are not lost
			// either: the reference run's records in between must all be events
			// that the lossy run wrote too)
			EXPECT_EQ(s.seq, ref[prev].u.sample.seq + 1) << "a gap without a notice";
		}
		g.missing += skipped;
		notice = nullptr;
		prev = f->second;
		have_prev = true;
	}
	if (have_prev)
		for (size_t i = prev + 1; i < ref.size(); i++)
			g.missing_at_end += ref[i].type == MPCAL_REC_SAMPLE;
	return g;
}

inline std::vector<std::string> lines_of(const std::string &path)
{
	std::vector<std::string> v;
	FILE *f = fopen(path.c_str(), "rb");
	EXPECT_TRUE(f) << path;
	if (!f)
		return v;
	std::string text;
	char b[65536];
	size_t n;
	while ((n = fread(b, 1, sizeof(b), f)) > 0)
		text.append(b, n);
	fclose(f);
	EXPECT_TRUE(text.empty() || text.back() == '\n') << path << " ends inside a line";
	size_t at = 0;
	while (at < text.size()) {
		size_t e = text.find('\n', at);
		if (e == std::string::npos)
			e = text.size();
		v.push_back(text.substr(at, e - at));
		at = e + 1;
	}
	return v;
}

struct CandumpGaps {
	size_t lines = 0;         // in the lossy log
	size_t gaps = 0;          // contiguous runs of reference lines missing from it
	size_t missing = 0;       // lines in them (the run at the end included)
	unsigned file_errors = 0; // the largest HEALTH file-error count in the lossy log
};

// HEALTH page CAN_DROPS (any node) carries the daemon's file-error count in byte 7
// ([3..6] the CAN drops, [7] Health_FileErrors): the one byte that may differ
// between the two runs. The line with it cleared, and the count.
inline std::string without_file_errors(const std::string &l, unsigned *count)
{
	mpcal_candump_record r;
	mpcal_candump_error err;
	if (mpcal_candump_parse_line(l.data(), l.size(), &r, &err) != 1 ||
	    (r.frame.id & ~0x3Fu) != MPCAL_CAN_ID_HEALTH || r.frame.len != 8 ||
	    r.frame.data[2] != MPCAL_CAN_HP_CAN_DROPS)
		return l;
	*count = r.frame.data[7];
	r.frame.data[7] = 0;
	char b[MPCAL_CANDUMP_LINE_MAX];
	int n = mpcal_candump_format(b, sizeof(b), r.sec, r.usec, r.iface, &r.frame);
	return n > 0 ? std::string(b, (size_t)n - 1) : l;
}

inline CandumpGaps compare_candump(const std::string &ref_path, const std::string &lossy_path)
{
	CandumpGaps g;
	const std::vector<std::string> ref = lines_of(ref_path);
	std::vector<std::string> lossy = lines_of(lossy_path);
	for (std::string &l : lossy) {
		unsigned n = 0;
		l = without_file_errors(l, &n);
		g.file_errors = n > g.file_errors ? n : g.file_errors;
	}
	size_t j = 0;
	for (const std::string &l : lossy) {
		mpcal_candump_record rec;
		mpcal_candump_error err;
		EXPECT_EQ(mpcal_candump_parse_line(l.data(), l.size(), &rec, &err), 1)
		    << "line " << g.lines + 1 << " \"" << l << "\": " << err.reason;
		g.lines++;
		if (j < ref.size() && ref[j] == l) {
			j++;
			continue;
		}
		size_t k = j;
		while (k < ref.size() && ref[k] != l)
			k++;
		if (k == ref.size()) {
			ADD_FAILURE() << "line " << g.lines << " \"" << l
			              << "\" is not one the reference run wrote (in this order)";
			continue;
		}
		g.gaps++;
		g.missing += k - j;
		j = k + 1;
	}
	if (j < ref.size()) {
		g.gaps++;
		g.missing += ref.size() - j;
	}
	return g;
}

} // namespace lostout
