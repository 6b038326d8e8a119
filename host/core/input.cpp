#include "core/input.hpp"

#include "core/errors.hpp"
#include "core/quote.hpp"
#include "core/user_file.hpp"

#include <cerrno>
#include <cstring>
#include <sys/stat.h>
#include <unistd.h>

namespace mpcal
{

InputFormat parse_format(const std::string &s)
{
	if (s == "auto")
		return InputFormat::Auto;
	if (s == "text" || s == "csv")
		return InputFormat::Text;
	if (s == "candump")
		return InputFormat::Candump;
	if (s == "recording" || s == "adisrec")
		return InputFormat::Recording;
	throw UsageError("unknown --format '" + quote(s) + "' (auto, text, candump, recording)");
}

InputFormat sniff_format(const std::string &path)
{
	// Sniffing reads the start of the input: from a pipe that would be gone for the
	// reader, which opens it again and would silently miss the first 8 KiB.
	struct stat st {
	};
	if (::stat(path.c_str(), &st) == 0 && S_ISFIFO(st.st_mode))
		throw UsageError(path + ": a FIFO or pipe, so its format cannot be sniffed without "
		                        "consuming it: give --format text, candump or recording");
	const UniqueFd fd = open_user_input(path, false); // refuses directories and devices
	char b[256] = {0};
	ssize_t got;
	do
		got = ::read(fd.get(), b, sizeof b);
	while (got < 0 && errno == EINTR);
	if (got < 0)
		throw Error(kExitNoInput, path + ": " + std::strerror(errno));
	const size_t n = static_cast<size_t>(got);
	if (n >= 8 && std::memcmp(b, "MPCALREC", 8) == 0)
		return InputFormat::Recording;
	// candump -l: "(0000000000.000000) can0 123#..."; skip leading blank lines.
	size_t i = 0;
	while (i < n && (b[i] == '\n' || b[i] == '\r' || b[i] == ' '))
		++i;
	if (i < n && b[i] == '(') {
		size_t j = i + 1;
		while (j < n && ((b[j] >= '0' && b[j] <= '9') || b[j] == '.'))
			++j;
		if (j < n && b[j] == ')')
			return InputFormat::Candump;
	}
	return InputFormat::Text;
}

Series read_input(const std::string &path, const InputOptions &o)
{
	InputFormat f = o.format == InputFormat::Auto ? sniff_format(path) : o.format;
	switch (f) {
	case InputFormat::Recording:
	case InputFormat::Candump:
		return f == InputFormat::Recording ? read_recording(path, o)
		                                   : read_candump(path, o);
	case InputFormat::Text:
	case InputFormat::Auto:
		break;
	}
	return read_text(path, o.text, resolve_units(o.units));
}

} // namespace mpcal
