#include "core/block_pool.hpp"

#include <cstdint>
#include <new>
#include <sys/mman.h>

namespace mpcal
{

namespace
{

constexpr size_t kHugePage = size_t(2) << 20;

// A mapping of bytes (a multiple of kHugePage) aligned to kHugePage, so that every
// huge page of it can be one; nullptr when there is no memory.
void *map_aligned(size_t bytes)
{
	void *m = ::mmap(nullptr, bytes + kHugePage, PROT_READ | PROT_WRITE,
	                 MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
	if (m == MAP_FAILED)
		return nullptr;
	const auto at = reinterpret_cast<uintptr_t>(m);
	const uintptr_t aligned = (at + kHugePage - 1) & ~(uintptr_t{kHugePage} - 1);
	if (aligned > at)
		::munmap(m, aligned - at);
	if (const uintptr_t tail = at + kHugePage - aligned)
		::munmap(reinterpret_cast<void *>(aligned + bytes), tail);
#ifdef MADV_HUGEPAGE
	// advice only: without it (THP off) the pages fault one by one as elsewhere
	(void)::madvise(reinterpret_cast<void *>(aligned), bytes, MADV_HUGEPAGE);
#endif
	return reinterpret_cast<void *>(aligned);
}

} // namespace

BlockPool::BlockPool(size_t block_bytes)
    : block_bytes_((block_bytes + 63) / 64 * 64),
      chunk_bytes_((block_bytes_ + kHugePage - 1) / kHugePage * kHugePage)
{
}

BlockPool::~BlockPool()
{
	for (void *c : chunks_)
		::munmap(c, chunk_bytes_);
}

void *BlockPool::take()
{
	if (!free_.empty()) {
		void *b = free_.back();
		free_.pop_back();
		return b;
	}
	if (static_cast<size_t>(chunk_end_ - next_) < block_bytes_) {
		chunks_.reserve(chunks_.size() + 1);
		// every block may come back at once: give() then never allocates
		free_.reserve((chunks_.size() + 1) * (chunk_bytes_ / block_bytes_));
		void *c = map_aligned(chunk_bytes_);
		if (!c)
			throw std::bad_alloc();
		chunks_.push_back(c);
		next_ = static_cast<char *>(c);
		chunk_end_ = next_ + chunk_bytes_;
	}
	void *b = next_;
	next_ += block_bytes_;
	return b;
}

void BlockPool::give(void *block)
{
	if (block)
		free_.push_back(block);
}

} // namespace mpcal
