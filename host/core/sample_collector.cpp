#include "core/sample_collector.hpp"

#include "core/errors.hpp"
#include "core/text_input.hpp"

#include "mpcal/adis16350_regs.h"

#include <algorithm>
#include <cmath>

namespace mpcal
{

void SampleCollector::add(const mpcal_sample &x)
{
	Eigen::Vector3d a;
	const bool raw_acc = (x.present & MPCAL_P_RAW(MPCAL_RAW_ACCEL_X)) &&
	                     (x.present & MPCAL_P_RAW(MPCAL_RAW_ACCEL_Y)) &&
	                     (x.present & MPCAL_P_RAW(MPCAL_RAW_ACCEL_Z));
	if ((x.present & MPCAL_P_ACCEL) && (!(x.flags & MPCAL_SF_ACCEL_CAL) || keep_calibrated_)) {
		calibrated_kept_ += (x.flags & MPCAL_SF_ACCEL_CAL) != 0;
		for (int k = 0; k < 3; ++k)
			a[k] = x.accel[k] / static_cast<double>(MPCAL_ACCEL_UNITS_PER_G);
	} else if (raw_acc && !(x.flags & MPCAL_SF_RAW_REBUILT)) {
		for (int k = 0; k < 3; ++k)
			a[k] = mpcal_raw14(x.raw[MPCAL_RAW_ACCEL_X + k]) * ADIS_ACCEL_G_PER_LSB;
	} else {
		if (x.present & MPCAL_P_ACCEL)
			++calibrated_refused_;
		else if (x.flags & MPCAL_SF_INCOMPLETE)
			note_lost({x.seq, 1, true}); // its accelerometer frame was lost
		return; // no accelerometer values: nothing a session can use
	}
	if (first_) {
		t0_ = x.t_ns;
		first_ = false;
	}
	seq_.push_back(x.seq);
	s_.t.push_back(static_cast<double>(x.t_ns - t0_) * 1e-9);
	s_.acc.push_back(a);
	Eigen::Vector3d g = Eigen::Vector3d::Constant(NAN);
	if ((x.present & MPCAL_P_GYRO) && !(x.flags & MPCAL_SF_GYRO_CAL)) {
		for (int k = 0; k < 3; ++k)
			g[k] = x.gyro[k] / static_cast<double>(MPCAL_GYRO_UNITS_PER_DPS);
		any_gyro_ = true;
	}
	s_.gyr.push_back(g);
	double temp = NAN;
	if ((x.present & MPCAL_P_RAW(MPCAL_RAW_TEMP_X)) &&
	    (x.present & MPCAL_P_RAW(MPCAL_RAW_TEMP_Z))) {
		temp = 0;
		for (int k = 0; k < 3; ++k)
			temp += ADIS_TEMP_C_AT_ZERO +
			        mpcal_raw12s(x.raw[MPCAL_RAW_TEMP_X + k]) * ADIS_TEMP_C_PER_LSB;
		temp /= 3.0;
		any_temp_ = true;
	}
	s_.temp.push_back(temp);
}

void SampleCollector::note_lost(const LostSamples &l)
{
	s_.lost_samples += l.count;
	if (s_.lost.size() < Series::kMaxDamagedParts)
		s_.lost.push_back(l);
}

void SampleCollector::add_gap(uint32_t next, uint32_t count)
{
	if (count)
		note_lost({next - count, count, false});
}

void SampleCollector::drop_incomplete()
{
	size_t kept = 0;
	while (kept < s_.gyr.size() && !std::isnan(s_.gyr[kept][0]))
		++kept; // the samples before the first hole stay where they are
	for (size_t i = kept; i < s_.gyr.size(); ++i) {
		if (std::isnan(s_.gyr[i][0])) {
			note_lost({seq_[i], 1, true});
			continue;
		}
		s_.t[kept] = s_.t[i];
		s_.acc[kept] = s_.acc[i];
		s_.gyr[kept] = s_.gyr[i];
		s_.temp[kept] = s_.temp[i];
		++kept;
	}
	s_.t.resize(kept);
	s_.acc.resize(kept);
	s_.gyr.resize(kept);
	s_.temp.resize(kept);
}

Series SampleCollector::finish(const std::string &source, const char *format)
{
	if (s_.acc.empty() && calibrated_refused_)
		throw InputError(source +
		                 ": the stream carries only calibrated accelerometer values "
		                 "(adisd applied a calibration) and no raw words: record with "
		                 "the calibration off to fit a new one");
	// Columns that never held data are dropped; holes inside are refused (strict) or
	// dropped with their samples.
	if (!any_gyro_)
		s_.gyr.clear();
	else if (!strict_)
		drop_incomplete();
	else
		for (size_t i = 0; i < s_.gyr.size(); ++i)
			if (std::isnan(s_.gyr[i][0]))
				throw InputError(source + ": sample " + std::to_string(i) +
				                 " has no gyro values while others do");
	// in stream order (the gaps were noted as they came, the incomplete samples now)
	const uint32_t seq0 = seq_.empty() ? 0 : seq_[0];
	std::stable_sort(s_.lost.begin(), s_.lost.end(),
	                 [seq0](const LostSamples &a, const LostSamples &b) {
		                 return a.first_seq - seq0 < b.first_seq - seq0;
	                 });
	if (!any_temp_)
		s_.temp.clear();
	else {
		// Temperature frames may come less often than samples: hold the last one.
		double last = NAN;
		for (auto &t : s_.temp) {
			if (std::isnan(t))
				t = last;
			else
				last = t;
		}
		double firstv = NAN;
		for (double t : s_.temp)
			if (!std::isnan(t)) {
				firstv = t;
				break;
			}
		for (auto &t : s_.temp)
			if (std::isnan(t))
				t = firstv;
	}
	s_.source = source;
	s_.format = format;
	if (calibrated_kept_ && calibrated_kept_ != s_.acc.size())
		throw InputError(source + ": the stream mixes calibrated and nominal samples");
	s_.accel_calibrated = calibrated_kept_ > 0;
	s_.accel_unit = AccelUnit::G;
	s_.gyro_unit = GyroUnit::DPS;
	// Time must increase: a duplicate or reordered stamp is a broken file.
	for (size_t i = 1; i < s_.t.size(); ++i)
		if (!(s_.t[i] > s_.t[i - 1]))
			throw InputError(source + ": sample " + std::to_string(i) +
			                 " does not advance in time");
	finish_series(s_, 0.0);
	return std::move(s_);
}

Series SampleCollector::snapshot(const std::string &source, const char *format) const
{
	SampleCollector copy = *this;
	return copy.finish(source, format);
}

CanSampleStream::CanSampleStream(unsigned node, bool keep_calibrated, bool strict)
    : node_(node), decoder_(std::make_unique<mpcal_can_decoder>()),
      collector_(keep_calibrated, strict)
{
	mpcal_can_config cfg;
	mpcal_can_config_default(&cfg);
	cfg.node_id = static_cast<uint8_t>(node);
	mpcal_can_decoder_init(decoder_.get(), &cfg, 0);
}

void CanSampleStream::drain()
{
	mpcal_sample smp;
	uint32_t missing = 0;
	while (mpcal_can_decoder_pop(decoder_.get(), &smp, &missing) == 1) {
		collector_.add_gap(smp.seq, missing);
		collector_.add(smp);
	}
}

int CanSampleStream::push(const mpcal_can_frame &f)
{
	const int rc = mpcal_can_decoder_push(decoder_.get(), &f);
	drain();
	return rc;
}

Series CanSampleStream::snapshot(const std::string &source) const
{
	return collector_.snapshot(source, "candump");
}

Series CanSampleStream::finish(const std::string &source)
{
	mpcal_can_decoder_flush(decoder_.get());
	drain();
	const mpcal_can_decoder_stats &st = decoder_->stats;
	if (st.samples == 0)
		throw InputError(source + ": no adisd samples for CAN node " +
		                 std::to_string(node_) + " (" + std::to_string(st.frames) +
		                 " frames, " + std::to_string(st.foreign) +
		                 " foreign); check --can-node");
	Series s = collector_.finish(source, "candump");
	s.gaps += st.gaps;
	return s;
}

} // namespace mpcal
