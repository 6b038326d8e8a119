// Reads an adisd native recording (common/formats/recording.h) back for a test: its
// header, samples and events. A file that cannot be opened, or whose last record
// is cut short, is a test failure; `opened` says whether there was anything to read.
#pragma once

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

extern "C" {
#include "mpcal/recording.h"
}

namespace testrec
{

struct Recording {
	bool opened = false;
	mpcal_rec_header header{};
	std::vector<mpcal_sample> samples;
	std::vector<mpcal_rec_event> events;
	std::vector<mpcal_rec_item> items; // both, in file order
};

inline Recording read_recording(const std::string &path)
{
	Recording out;
	FILE *f = fopen(path.c_str(), "rb");
	EXPECT_TRUE(f) << path;
	if (!f)
		return out;
	mpcal_rec_reader rd;
	int rc = mpcal_rec_reader_open_file(&rd, f);
	EXPECT_EQ(rc, 0) << path << ": " << rd.message;
	if (rc == 0) {
		out.opened = true;
		out.header = rd.header;
		mpcal_rec_item it;
		while ((rc = mpcal_rec_read(&rd, &it)) == 1) {
			out.items.push_back(it);
			if (it.type == MPCAL_REC_SAMPLE)
				out.samples.push_back(it.u.sample);
			else
				out.events.push_back(it.u.event);
		}
		EXPECT_EQ(rc, 0) << path << ": " << rd.message; // no truncated record
	}
	fclose(f);
	return out;
}

} // namespace testrec
