// adisd recordings and candump logs of its CAN stream, through the formats library
// (common/formats): the recording reader and the CAN reassembler give the same
// struct mpcal_sample, turned here into a Series in g and deg/s.
#include "core/errors.hpp"
#include "core/input.hpp"

#include "mpcal/adis16350_regs.h"
#include "mpcal/can_layout.h"
#include "mpcal/candump.h"
#include "mpcal/recording.h"
#include "mpcal/sample.h"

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

// Accumulates samples. The fit needs datasheet-nominal values: a stream that adisd
// already calibrated is taken back to nominal from the raw words when they are
// there, and refused otherwise.
struct Collector {
	Series s;
	uint64_t t0 = 0;
	bool first = true;
	size_t calibrated_refused = 0, dropped = 0;
	bool any_gyro = false, any_temp = false;
	bool keep_calibrated = false;
	size_t calibrated_kept = 0;

	void add(const mpcal_sample &x)
	{
		Eigen::Vector3d a;
		const bool raw_acc = (x.present & MPCAL_P_RAW(MPCAL_RAW_ACCEL_X)) &&
		                     (x.present & MPCAL_P_RAW(MPCAL_RAW_ACCEL_Y)) &&
		                     (x.present & MPCAL_P_RAW(MPCAL_RAW_ACCEL_Z));
		if ((x.present & MPCAL_P_ACCEL) &&
		    (!(x.flags & MPCAL_SF_ACCEL_CAL) || keep_calibrated)) {
			calibrated_kept += (x.flags & MPCAL_SF_ACCEL_CAL) != 0;
			for (int k = 0; k < 3; ++k)
				a[k] = x.accel[k] / static_cast<double>(MPCAL_ACCEL_UNITS_PER_G);
		} else if (raw_acc && !(x.flags & MPCAL_SF_RAW_REBUILT)) {
			for (int k = 0; k < 3; ++k)
				a[k] = mpcal_raw14(x.raw[MPCAL_RAW_ACCEL_X + k]) *
				       ADIS_ACCEL_G_PER_LSB;
		} else {
			if (x.present & MPCAL_P_ACCEL)
				++calibrated_refused;
			else
				++dropped;
			return;
		}
		if (first) {
			t0 = x.t_ns;
			first = false;
		}
		s.t.push_back(static_cast<double>(x.t_ns - t0) * 1e-9);
		s.acc.push_back(a);
		Eigen::Vector3d g = Eigen::Vector3d::Constant(NAN);
		if ((x.present & MPCAL_P_GYRO) && !(x.flags & MPCAL_SF_GYRO_CAL)) {
			for (int k = 0; k < 3; ++k)
				g[k] = x.gyro[k] / static_cast<double>(MPCAL_GYRO_UNITS_PER_DPS);
			any_gyro = true;
		}
		s.gyr.push_back(g);
		double temp = NAN;
		if ((x.present & MPCAL_P_RAW(MPCAL_RAW_TEMP_X)) &&
		    (x.present & MPCAL_P_RAW(MPCAL_RAW_TEMP_Z))) {
			temp = 0;
			for (int k = 0; k < 3; ++k)
				temp +=
				    ADIS_TEMP_C_AT_ZERO +
				    mpcal_raw12s(x.raw[MPCAL_RAW_TEMP_X + k]) * ADIS_TEMP_C_PER_LSB;
			temp /= 3.0;
			any_temp = true;
		}
		s.temp.push_back(temp);
	}

	Series finish(const std::string &path, const char *format)
	{
		if (s.acc.empty() && calibrated_refused)
			throw InputError(
			    path + ": the stream carries only calibrated accelerometer values "
			           "(adisd applied a calibration) and no raw words: record with "
			           "the calibration off to fit a new one");
		// Columns that never held data are dropped; holes inside are refused.
		if (!any_gyro)
			s.gyr.clear();
		else
			for (size_t i = 0; i < s.gyr.size(); ++i)
				if (std::isnan(s.gyr[i][0]))
					throw InputError(path + ": sample " + std::to_string(i) +
					                 " has no gyro values while others do");
		if (!any_temp)
			s.temp.clear();
		else {
			// Temperature frames may come less often than samples: hold the last one.
			double last = NAN;
			for (auto &t : s.temp) {
				if (std::isnan(t))
					t = last;
				else
					last = t;
			}
			double firstv = NAN;
			for (double t : s.temp)
				if (!std::isnan(t)) {
					firstv = t;
					break;
				}
			for (auto &t : s.temp)
				if (std::isnan(t))
					t = firstv;
		}
		s.source = path;
		s.format = format;
		if (calibrated_kept && calibrated_kept != s.acc.size())
			throw InputError(path +
			                 ": the stream mixes calibrated and nominal samples");
		s.accel_calibrated = calibrated_kept > 0;
		s.accel_unit = AccelUnit::G;
		s.gyro_unit = GyroUnit::DPS;
		// Time must increase: a duplicate or reordered stamp is a broken file.
		for (size_t i = 1; i < s.t.size(); ++i)
			if (!(s.t[i] > s.t[i - 1]))
				throw InputError(path + ": sample " + std::to_string(i) +
				                 " does not advance in time");
		finish_series(s, 0.0);
		return std::move(s);
	}
};

} // namespace

Series read_recording(const std::string &path, const InputOptions &o)
{
	check_no_unit_options(path, o);
	auto f = open_or_throw(path);
	mpcal_rec_reader r;
	int rc = mpcal_rec_reader_open_file(&r, f.get());
	if (rc < 0)
		throw InputError(path + ": " + r.message);
	Collector c;
	c.keep_calibrated = o.keep_calibrated;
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
	mpcal_can_config cfg;
	mpcal_can_config_default(&cfg);
	cfg.node_id = static_cast<uint8_t>(o.can_node);
	// The decoder is about 60 KiB: keep it off the stack.
	auto dec = std::make_unique<mpcal_can_decoder>();
	mpcal_can_decoder_init(dec.get(), &cfg, 0);
	Collector c;
	c.keep_calibrated = o.keep_calibrated;
	mpcal_candump_record rec;
	mpcal_candump_error err;
	mpcal_sample smp;
	int rc;
	while ((rc = mpcal_candump_read(&rd, &rec, &err)) != 0) {
		if (rc < 0)
			throw InputError(path + ":" + std::to_string(err.line) + ": " + err.reason);
		mpcal_can_decoder_push(dec.get(), &rec.frame);
		while (mpcal_can_decoder_pop(dec.get(), &smp, nullptr) == 1)
			c.add(smp);
	}
	mpcal_can_decoder_flush(dec.get());
	while (mpcal_can_decoder_pop(dec.get(), &smp, nullptr) == 1)
		c.add(smp);
	if (dec->stats.samples == 0)
		throw InputError(
		    path + ": no adisd samples for CAN node " + std::to_string(o.can_node) + " (" +
		    std::to_string(dec->stats.frames) + " frames, " +
		    std::to_string(dec->stats.foreign) + " foreign); check --can-node");
	Series s = c.finish(path, "candump");
	s.gaps += dec->stats.gaps;
	return s;
}

} // namespace mpcal
