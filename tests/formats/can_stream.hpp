// Packed sample streams and a reassembler that collects what it emits, for
// the CAN decoder tests.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <memory>
#include <vector>

#include "mpcal/can_layout.h"
#include "util.hpp"

namespace fmt_test
{

// adisd's default CAN configuration (node 1), classic or FD.
inline mpcal_can_config can_config(uint8_t mode = MPCAL_CAN_CLASSIC)
{
	mpcal_can_config c;
	mpcal_can_config_default(&c);
	c.mode = mode;
	return c;
}

struct Stream {
	std::vector<mpcal_sample> samples;
	std::vector<mpcal_can_frame> frames;
	std::vector<uint32_t> frame_seq; // sample each frame belongs to
};

// n native 200 Hz samples from seq0, packed.
inline Stream make_stream(uint32_t seq0, uint32_t n, const mpcal_can_config &cfg,
                          uint64_t t0 = 1000000000ull, uint64_t period_ns = 5000000ull,
                          uint64_t seed = 1)
{
	Stream st;
	Lcg rng(seed);
	for (uint32_t k = 0; k < n; k++) {
		mpcal_sample s = fmt_test::native_sample(seq0 + k, t0 + k * period_ns, rng);
		st.samples.push_back(s);
		mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
		size_t m = mpcal_can_pack_sample(&s, &cfg, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
		EXPECT_GT(m, 0u);
		for (size_t i = 0; i < m; i++) {
			st.frames.push_back(f[i]);
			st.frame_seq.push_back(s.seq);
		}
	}
	return st;
}

struct Decoded {
	std::vector<mpcal_sample> samples;
	std::vector<uint32_t> gaps;
};

struct Dec {
	std::unique_ptr<mpcal_can_decoder> d{new mpcal_can_decoder};
	Decoded out;
	Dec(const mpcal_can_config &cfg, uint64_t period = 0)
	{
		mpcal_can_decoder_init(d.get(), &cfg, period);
	}
	void push(const mpcal_can_frame &f)
	{
		mpcal_can_decoder_push(d.get(), &f);
		pop();
	}
	void pop()
	{
		mpcal_sample s;
		uint32_t gap;
		while (mpcal_can_decoder_pop(d.get(), &s, &gap)) {
			out.samples.push_back(s);
			out.gaps.push_back(gap);
		}
	}
	void flush()
	{
		mpcal_can_decoder_flush(d.get());
		pop();
	}
	// The whole stream, then the end of it.
	void decode(const std::vector<mpcal_can_frame> &frames)
	{
		for (auto &f : frames)
			push(f);
		flush();
	}
	// The frames of a stream that keep(sample, frame) lets through.
	void decode_only(const Stream &st,
	                 const std::function<bool(uint32_t, const mpcal_can_frame &)> &keep)
	{
		for (size_t i = 0; i < st.frames.size(); i++)
			if (keep(st.frame_seq[i], st.frames[i]))
				push(st.frames[i]);
		flush();
	}
	const mpcal_can_decoder_stats &stats() const
	{
		return d->stats;
	}
};

} // namespace fmt_test
