// Equal blocks of memory for the static-pose detector's correlation-time samples
// (core/detect.cpp), recycled through a free list and carved from chunks of 2 MiB that
// the kernel may back with transparent huge pages (MADV_HUGEPAGE, which Debian's
// default "madvise" mode honours). The kept blocks are the detector's largest fresh
// memory (up to 96 blocks of 4 s: 1.8 MB at 200 Hz for the accelerometer), and touching
// it one 4 KiB page at a time cost a page fault of 2.2 us per page on a KVM machine,
// about 1 ms of the detector's thread for a ten-minute session; a huge page is one
// fault. Where the kernel gives no huge page the chunk's pages fault as any others.
#pragma once

#include <cstddef>
#include <vector>

namespace mpcal
{

class BlockPool
{
      public:
	explicit BlockPool(size_t block_bytes);
	~BlockPool();
	BlockPool(const BlockPool &) = delete;
	BlockPool &operator=(const BlockPool &) = delete;

	// A block of block_bytes, aligned for double; throws std::bad_alloc.
	void *take();
	// A block from take(), to be taken again.
	void give(void *block);

      private:
	size_t block_bytes_;
	size_t chunk_bytes_;
	std::vector<void *> chunks_;
	char *next_ = nullptr, *chunk_end_ = nullptr; // the unused rest of the last chunk
	std::vector<void *> free_;
};

} // namespace mpcal
