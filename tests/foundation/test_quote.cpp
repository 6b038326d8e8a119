// Quoting input for messages (mpcal/quote.h): nothing a file holds reaches the
// terminal as a control byte, and a long field is cut with its length.
#include <gtest/gtest.h>

#include <string>

#include "mpcal/quote.h"

namespace
{

std::string quoted(const std::string &in, size_t max_shown = MPCAL_QUOTE_MAX_SHOWN,
                   size_t cap = 4 * MPCAL_QUOTE_MAX_SHOWN + 32)
{
	std::string out(cap, '\x7f');
	mpcal_quote(&out[0], cap, in.data(), in.size(), max_shown);
	return out.substr(0, out.find('\0'));
}

TEST(Quote, PrintableAsciiPassesUnchanged)
{
	EXPECT_EQ(quoted("accel_x, 1.5 g"), "accel_x, 1.5 g");
	EXPECT_EQ(quoted(""), "");
}

TEST(Quote, ControlBytesBomQuotesAndBackslashesAreEscaped)
{
	EXPECT_EQ(quoted("\x1b[2Jx"), "\\x1b[2Jx");
	EXPECT_EQ(quoted("\xef\xbb\xbft"), "\\xef\\xbb\\xbft");
	EXPECT_EQ(quoted(std::string("a\0b", 3)), "a\\x00b");
	EXPECT_EQ(quoted("say \"hi\" \\ now\r\n"), "say \\\"hi\\\" \\\\ now\\x0d\\x0a");
	EXPECT_EQ(quoted("\x7f\x80\xff"), "\\x7f\\x80\\xff");
}

TEST(Quote, ALongFieldIsCutWithItsLength)
{
	EXPECT_EQ(quoted(std::string(5000, 'x')), std::string(64, 'x') + "... (5000 bytes)");
	EXPECT_EQ(quoted(std::string(64, 'y')), std::string(64, 'y'));
	EXPECT_EQ(quoted("abcdef", 3), "abc... (6 bytes)");
}

TEST(Quote, TheWorstCaseFitsTheDocumentedCapacity)
{
	const std::string worst(5000, '\x01');
	const std::string q = quoted(worst);
	EXPECT_EQ(q.substr(0, 8), "\\x01\\x01");
	EXPECT_NE(q.find("... (5000 bytes)"), std::string::npos) << q;
}

TEST(Quote, ASmallBufferIsNeverOverrunAndAlwaysTerminated)
{
	for (size_t cap = 1; cap < 24; cap++) {
		std::string out(cap + 8, '#');
		mpcal_quote(&out[0], cap, "\x1b\x1b\x1b\x1b\x1b\x1b", 6, 64);
		EXPECT_EQ(out.find('\0'), out.find('\0', 0)) << cap;
		EXPECT_LT(out.find('\0'), cap) << cap;
		EXPECT_EQ(out.substr(cap), std::string(8, '#')) << cap;
		// only whole escapes
		const std::string shown = out.substr(0, out.find('\0'));
		EXPECT_EQ(shown.size() % 4, 0u) << shown;
	}
}

} // namespace
