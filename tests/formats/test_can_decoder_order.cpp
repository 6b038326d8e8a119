// CAN reassembler: the order guarantee with FD and classic frames of one node
// mixed.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "can_stream.hpp"
#include "mpcal/can_layout.h"
#include "util.hpp"

using fmt_test::Dec;
using fmt_test::Lcg;

namespace
{

mpcal_can_config cfg_of(uint8_t mode)
{
	mpcal_can_config c;
	mpcal_can_config_default(&c);
	c.mode = mode;
	return c;
}

std::vector<mpcal_can_frame> pack(uint32_t seq, uint8_t mode, Lcg &rng)
{
	mpcal_sample s = fmt_test::native_sample(seq, 1000000000ull + 5000000ull * seq, rng);
	mpcal_can_config c = cfg_of(mode);
	mpcal_can_frame f[MPCAL_CAN_MAX_FRAMES_PER_SAMPLE];
	size_t n = mpcal_can_pack_sample(&s, &c, f, MPCAL_CAN_MAX_FRAMES_PER_SAMPLE);
	return std::vector<mpcal_can_frame>(f, f + n);
}

} // namespace

TEST(CanDecoderOrder, FdSampleAfterAHeldClassicSampleWaitsItsTurn)
{
	Lcg rng(1);
	Dec dec(cfg_of(MPCAL_CAN_CLASSIC), 5000000);
	for (auto &f : pack(1, MPCAL_CAN_CLASSIC, rng))
		dec.push(f);
	for (auto &f : pack(4, MPCAL_CAN_FDMODE, rng))
		dec.push(f);
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), 2u);
	EXPECT_EQ(dec.out.samples[0].seq, 1u);
	EXPECT_EQ(dec.out.gaps[0], 0u);
	EXPECT_EQ(dec.out.samples[1].seq, 4u);
	EXPECT_EQ(dec.out.gaps[1], 2u);
}

TEST(CanDecoderOrder, ClassicSamplesWithinTheWindowOfAnFdSampleComeOut)
{
	Lcg rng(1);
	Dec dec(cfg_of(MPCAL_CAN_CLASSIC), 5000000);
	for (auto &f : pack(1, MPCAL_CAN_CLASSIC, rng))
		dec.push(f);
	for (auto &f : pack(4, MPCAL_CAN_FDMODE, rng))
		dec.push(f);
	for (uint32_t s = 2; s <= 3; s++)
		for (auto &f : pack(s, MPCAL_CAN_CLASSIC, rng))
			dec.push(f);
	dec.flush();
	ASSERT_EQ(dec.out.samples.size(), 4u);
	for (uint32_t i = 0; i < 4; i++) {
		EXPECT_EQ(dec.out.samples[i].seq, i + 1) << i;
		EXPECT_EQ(dec.out.gaps[i], 0u) << i;
	}
}
