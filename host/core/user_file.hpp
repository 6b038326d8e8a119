// Paths a user gave to mpcal, opened without blocking and refused by kind before
// anything is read or written: a FIFO, a directory or a device at an input or output
// path must neither hang mpcal at the open nor fail later with a puzzling error.
// Inputs are regular files; a session input may also be a FIFO or a pipe when the
// caller allows a stream (mpcal reads one when --format says what it holds). Outputs
// are regular files (created or truncated), character devices (/dev/null), or a FIFO
// that a reader already holds open: mpcal never waits for a reader to appear.
#pragma once

#include <cstdio>
#include <memory>
#include <string>

namespace mpcal
{

struct FileCloser {
	void operator()(std::FILE *f) const
	{
		std::fclose(f);
	}
};
using UniqueFile = std::unique_ptr<std::FILE, FileCloser>;

// A descriptor closed on every way out.
class UniqueFd
{
      public:
	explicit UniqueFd(int fd = -1) : fd_(fd)
	{
	}
	UniqueFd(UniqueFd &&o) noexcept : fd_(o.release())
	{
	}
	UniqueFd &operator=(UniqueFd &&o) noexcept;
	UniqueFd(const UniqueFd &) = delete;
	UniqueFd &operator=(const UniqueFd &) = delete;
	~UniqueFd();
	int get() const
	{
		return fd_;
	}
	int release()
	{
		const int f = fd_;
		fd_ = -1;
		return f;
	}

      private:
	int fd_;
};

// Opens an input for reading: a regular file, or with allow_stream also a FIFO or pipe
// (opened without blocking, then waited on until its writer is there, and read
// blocking). Throws Error(kExitNoInput) with the reason or the kind refused.
UniqueFd open_user_input(const std::string &path, bool allow_stream);
UniqueFile fopen_user_input(const std::string &path, bool allow_stream);
// The whole of a regular file (a calibration file).
std::string read_user_file(const std::string &path, size_t max_bytes = SIZE_MAX);

// Opens an output for writing (see above). Throws Error(kExitCantCreate).
UniqueFile fopen_user_output(const std::string &path);
// Writes text to path (fopen_user_output); Error(kExitIoErr) when the write fails.
void write_user_file(const std::string &path, const std::string &text);
// The same, but a regular file is replaced whole: written to path.tmp and renamed,
// so a reader (adisd reloading on SIGHUP) never sees half of it. A FIFO or character
// device at path is written in place.
void replace_user_file(const std::string &path, const std::string &text);

} // namespace mpcal
