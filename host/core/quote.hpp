// Input shown in a message: through mpcal_quote (common/include/mpcal/quote.h), so an
// escape sequence, a BOM or invalid UTF-8 is visible and inert and a long field is cut
// with its length.
#pragma once

#include "mpcal/quote.h"

#include <string>
#include <string_view>

namespace mpcal
{

// The bytes of s as printable ASCII, at most max_shown of them shown.
inline std::string quote(std::string_view s, size_t max_shown = MPCAL_QUOTE_MAX_SHOWN)
{
	std::string out(4 * max_shown + 32, '\0');
	mpcal_quote(out.data(), out.size(), s.data(), s.size(), max_shown);
	out.resize(std::char_traits<char>::length(out.c_str()));
	return out;
}

// A whole message made safe for a terminal: control bytes other than newline and tab
// (and DEL) become \xHH; everything else, the quoting of its parts included, is kept.
// The last line of defence for messages whose parts were not quoted where they were
// made.
inline std::string terminal_safe(std::string_view msg)
{
	static const char hex[] = "0123456789abcdef";
	std::string out;
	out.reserve(msg.size());
	for (const char ch : msg) {
		const auto c = static_cast<unsigned char>(ch);
		if ((c < 0x20 && c != '\n' && c != '\t') || c == 0x7F) {
			out += "\\x";
			out += hex[c >> 4];
			out += hex[c & 15u];
		} else {
			out += ch;
		}
	}
	return out;
}

} // namespace mpcal
