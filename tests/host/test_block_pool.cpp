// The detector's pool of equal blocks (core/block_pool.hpp): blocks apart and aligned,
// reused once given back, across chunks, and blocks larger than a chunk's huge page.
#include "core/block_pool.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <set>
#include <vector>

using namespace mpcal;

TEST(BlockPool, BlocksApartAlignedAndGivenBackForReuse)
{
	for (const size_t bytes : {size_t{24}, size_t{19200}, size_t{38400}, size_t{3} << 20}) {
		SCOPED_TRACE(bytes);
		BlockPool pool(bytes);
		// more blocks than one 2 MiB chunk holds for all but the largest
		std::vector<char *> taken;
		const size_t n = std::max<size_t>(3, (size_t{5} << 20) / bytes);
		for (size_t i = 0; i < n && i < 4000; ++i) {
			auto *b = static_cast<char *>(pool.take());
			ASSERT_EQ(reinterpret_cast<uintptr_t>(b) % alignof(double), 0u);
			std::memset(b, static_cast<int>(i & 0xFF), bytes); // all of it writable
			taken.push_back(b);
		}
		// no two overlap: each still holds what was written into it
		for (size_t i = 0; i < taken.size(); ++i)
			for (const size_t at : {size_t{0}, bytes - 1})
				ASSERT_EQ(static_cast<unsigned char>(taken[i][at]), i & 0xFF) << i;
		std::set<char *> given(taken.begin(), taken.begin() + 2);
		pool.give(taken[0]);
		pool.give(taken[1]);
		pool.give(nullptr); // nothing
		std::set<char *> again{static_cast<char *>(pool.take()),
		                       static_cast<char *>(pool.take())};
		EXPECT_EQ(again, given); // the blocks given back, before any new memory
	}
}
