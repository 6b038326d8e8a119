// adisd recordings and candump logs of its CAN stream, through the formats library
// (common/formats): the recording reader and the CAN reassembler give the same
// struct mpcal_sample, collected into a Series by core/sample_collector.
#include "core/errors.hpp"
#include "core/input.hpp"
#include "core/sample_collector.hpp"

#include "mpcal/candump.h"
#include "mpcal/recording.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <memory>

namespace mpcal
{

namespace
{

struct FileCloser {
	void operator()(FILE *f) const
	{
		std::fclose(f);
	}
};

std::unique_ptr<FILE, FileCloser> open_or_throw(const std::string &path)
{
	FILE *f = std::fopen(path.c_str(), "rb");
	if (!f)
		throw Error(kExitNoInput, path + ": " + std::strerror(errno));
	return std::unique_ptr<FILE, FileCloser>(f);
}

// Binary formats carry their own units: refuse declarations that would contradict
// them rather than silently ignoring them.
void check_no_unit_options(const std::string &path, const InputOptions &o)
{
	if (o.units.accel_unit != "g" || o.units.gyro_unit != "deg/s" || o.units.accel_lsb ||
	    o.units.gyro_lsb || !o.text.columns.empty())
		throw UsageError(path +
		                 ": recordings and CAN logs carry their own units (g, deg/s); "
		                 "--accel-unit, --gyro-unit, --*-lsb and --columns are for text "
		                 "input only");
}

} // namespace

Series read_recording(const std::string &path, const InputOptions &o)
{
	check_no_unit_options(path, o);
	auto f = open_or_throw(path);
	mpcal_rec_reader r;
	int rc = mpcal_rec_reader_open_file(&r, f.get());
	if (rc < 0)
		throw InputError(path + ": " + r.message);
	SampleCollector c(o.keep_calibrated);
	mpcal_rec_item it;
	size_t gaps = 0;
	while ((rc = mpcal_rec_read(&r, &it)) == 1) {
		if (it.type == MPCAL_REC_SAMPLE)
			c.add(it.u.sample);
		else if (it.type == MPCAL_REC_EVENT && it.u.event.code == MPCAL_EV_GAP)
			++gaps;
	}
	if (rc < 0)
		throw InputError(path + ": " + r.message);
	Series s = c.finish(path, "recording");
	s.gaps += gaps;
	return s;
}

Series read_candump(const std::string &path, const InputOptions &o)
{
	check_no_unit_options(path, o);
	auto f = open_or_throw(path);
	mpcal_candump_reader rd;
	mpcal_candump_reader_init(&rd, f.get());
	CanSampleStream stream(o.can_node, o.keep_calibrated);
	mpcal_candump_record rec;
	mpcal_candump_error err;
	int rc;
	while ((rc = mpcal_candump_read(&rd, &rec, &err)) != 0) {
		if (rc < 0)
			throw InputError(path + ":" + std::to_string(err.line) + ": " + err.reason);
		stream.push(rec.frame);
	}
	return stream.finish(path);
}

} // namespace mpcal
