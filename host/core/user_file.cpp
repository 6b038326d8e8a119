#include "core/user_file.hpp"
#include <algorithm>

#include "core/errors.hpp"

#include "mpcal/user_file.h"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

namespace mpcal
{

UniqueFd &UniqueFd::operator=(UniqueFd &&o) noexcept
{
	if (this != &o) {
		if (fd_ >= 0)
			::close(fd_);
		fd_ = o.release();
	}
	return *this;
}

UniqueFd::~UniqueFd()
{
	if (fd_ >= 0)
		::close(fd_);
}

namespace
{

bool clear_nonblock(int fd)
{
	const int fl = ::fcntl(fd, F_GETFL);
	return fl >= 0 && ::fcntl(fd, F_SETFL, fl & ~O_NONBLOCK) == 0;
}

std::string errno_text()
{
	return std::strerror(errno);
}

UniqueFile to_file(UniqueFd fd, const char *mode, const std::string &path, ExitCode code)
{
	std::FILE *f = ::fdopen(fd.get(), mode);
	if (!f)
		throw Error(code, path + ": " + errno_text());
	fd.release();
	return UniqueFile(f);
}

} // namespace

UniqueFd open_user_input(const std::string &path, bool allow_stream)
{
	UniqueFd fd(::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC));
	if (fd.get() < 0)
		throw Error(kExitNoInput, path + ": " + errno_text());
	struct stat st {
	};
	if (::fstat(fd.get(), &st) != 0)
		throw Error(kExitNoInput, path + ": " + errno_text());
	const bool stream = allow_stream && S_ISFIFO(st.st_mode);
	if (!S_ISREG(st.st_mode) && !stream)
		throw Error(kExitNoInput,
		            path + ": " + mpcal_file_kind(st.st_mode) + ", not a regular file");
	if (stream) {
		// The open did not wait for a writer; the reading does, as a pipe's
		// reader does. Until a writer comes, a read would see an end of file.
		pollfd p{fd.get(), POLLIN, 0};
		while (::poll(&p, 1, -1) < 0)
			if (errno != EINTR)
				throw Error(kExitNoInput, path + ": " + errno_text());
	}
	if (!clear_nonblock(fd.get()))
		throw Error(kExitNoInput, path + ": " + errno_text());
	return fd;
}

UniqueFile fopen_user_input(const std::string &path, bool allow_stream)
{
	return to_file(open_user_input(path, allow_stream), "rb", path, kExitNoInput);
}

std::string read_user_file(const std::string &path, size_t max_bytes)
{
	const UniqueFd fd = open_user_input(path, false);
	std::string text;
	char buf[1 << 16];
	while (text.size() < max_bytes) {
		const ssize_t r =
		    ::read(fd.get(), buf, std::min(sizeof buf, max_bytes - text.size()));
		if (r < 0 && errno == EINTR)
			continue;
		if (r < 0)
			throw Error(kExitNoInput, path + ": read: " + errno_text());
		if (r == 0)
			break;
		text.append(buf, static_cast<size_t>(r));
	}
	return text;
}

UniqueFile fopen_user_output(const std::string &path)
{
	// What must never be truncated or written is refused before the open.
	struct stat st {
	};
	if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode) && !S_ISCHR(st.st_mode) &&
	    !S_ISFIFO(st.st_mode))
		throw Error(kExitCantCreate,
		            path + ": " + mpcal_file_kind(st.st_mode) + ", not a regular file");
	UniqueFd fd(
	    ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NONBLOCK | O_CLOEXEC, 0666));
	if (fd.get() < 0) {
		if (errno == ENXIO)
			throw Error(kExitCantCreate,
			            path +
			                ": a FIFO that no reader holds open (mpcal does not wait "
			                "for one)");
		throw Error(kExitCantCreate, path + ": " + errno_text());
	}
	if (::fstat(fd.get(), &st) != 0 || !clear_nonblock(fd.get()))
		throw Error(kExitCantCreate, path + ": " + errno_text());
	if (!S_ISREG(st.st_mode) && !S_ISCHR(st.st_mode) && !S_ISFIFO(st.st_mode))
		throw Error(kExitCantCreate,
		            path + ": " + mpcal_file_kind(st.st_mode) + ", not a regular file");
	return to_file(std::move(fd), "wb", path, kExitCantCreate);
}

void write_user_file(const std::string &path, const std::string &text)
{
	UniqueFile f = fopen_user_output(path);
	const bool ok = std::fwrite(text.data(), 1, text.size(), f.get()) == text.size();
	if (std::fclose(f.release()) != 0 || !ok)
		throw Error(kExitIoErr, path + ": write failed: " + errno_text());
}

void replace_user_file(const std::string &path, const std::string &text)
{
	struct stat st {
	};
	if (::stat(path.c_str(), &st) == 0 && (S_ISFIFO(st.st_mode) || S_ISCHR(st.st_mode))) {
		write_user_file(path, text); // renaming over it would replace the device
		return;
	}
	const std::string tmp = path + ".tmp";
	write_user_file(tmp, text);
	if (std::rename(tmp.c_str(), path.c_str()) != 0)
		throw Error(kExitCantCreate, path + ": rename: " + errno_text());
}

} // namespace mpcal
