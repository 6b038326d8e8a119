// A regular file read through windows mapped into memory rather than copied by read():
// the kernel's copy of every byte is a tenth of the time of reading a text session. The
// window slides over the file, so the memory it takes does not grow with the file. A
// file cut short while a window of it is mapped would end the process with SIGBUS at
// the next access: the handler names the file and ends the process with the exit code
// of an I/O error instead.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace mpcal
{

class MappedWindow
{
      public:
	// fd a regular file of size bytes (its size when opened), path for messages.
	MappedWindow(int fd, uint64_t size, const std::string &path);
	~MappedWindow();
	MappedWindow(const MappedWindow &) = delete;
	MappedWindow &operator=(const MappedWindow &) = delete;

	// Maps the window that starts at the file's byte `from` (unmapping the last one):
	// [begin, end) holds at least the file's bytes from `from` up to min(from + min_bytes,
	// size). at_end: the window reaches the end of the file. False when mmap fails
	// (errno says why).
	bool map_from(uint64_t from, size_t min_bytes);
	const char *begin() const
	{
		return begin_;
	}
	const char *end() const
	{
		return end_;
	}
	bool at_end() const
	{
		return at_end_;
	}
	uint64_t file_size() const
	{
		return size_;
	}
	// The file has grown to size bytes since (a log still being written).
	void set_size(uint64_t size)
	{
		size_ = size;
	}
	// The file's offset of a byte of the window.
	uint64_t offset_of(const char *p) const
	{
		return base_ + static_cast<uint64_t>(p - map_);
	}

      private:
	void unmap();
	int fd_;
	uint64_t size_;
	std::string path_;
	char *map_ = nullptr;
	size_t map_len_ = 0;
	uint64_t base_ = 0; // the file offset of map_
	const char *begin_ = nullptr, *end_ = nullptr;
	bool at_end_ = false;
	int guard_ = -1; // the SIGBUS handler's slot of this mapping
};

} // namespace mpcal
