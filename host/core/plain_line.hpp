// The text reader's short path (core/text_input.cpp) for the lines loggers write: every
// field a plain decimal ([+|-]digits[.digits], at most 19 digits, no exponent) or, in a
// skipped column, a bare word, one separator between fields and nothing else. Such a
// line's numbers need no general float parser: Clinger's fast path gives strtod's value
// bit for bit (a mantissa up to 2^53 and a power of ten up to 10^22 are exact doubles,
// so their one correctly rounded quotient is the correctly rounded value). Any other
// line (blanks around a separator, quotes, an exponent, a long mantissa, an empty or
// missing field, a field too many) is left to the reader's general path, which gives
// the same values and the errors.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace mpcal
{

// Exact powers of ten: 10^22 is the largest a double holds exactly.
constexpr double kExactPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                  1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                  1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

constexpr uint64_t kPow10Int[] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000};

#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
// Eight characters at once, the first in the lowest byte, each less '0' (a digit's
// byte holds its value).
inline uint64_t char_word(const char *q)
{
	uint64_t w;
	std::memcpy(&w, q, 8);
	return w ^ 0x3030303030303030u;
}

// The number of leading digits of a char_word (8: all are).
inline unsigned leading_digits(uint64_t x)
{
	// a byte is no digit when it or it + 6 is above 15; a carry out of a byte only
	// reaches bytes after the first that is no digit
	const uint64_t not_digit = ((x + 0x0606060606060606u) | x) & 0xF0F0F0F0F0F0F0F0u;
	return not_digit ? static_cast<unsigned>(__builtin_ctzll(not_digit)) >> 3 : 8;
}

// The value of the first n (up to 8) digits of a char_word.
inline uint32_t digits_value(uint64_t x, unsigned n)
{
	// the n digits into the top bytes, zeros (leading zeros) below them; two shifts,
	// as n = 0 shifts by all 64 bits
	const unsigned half_shift = 32 - 4 * n;
	uint64_t d = (x << half_shift) << half_shift;
	d = d * 10 + (d >> 8); // pairs of digits
	d = (((d & 0x000000FF000000FFu) * (100 + (uint64_t{1000000} << 32))) +
	     (((d >> 16) & 0x000000FF000000FFu) * (1 + (uint64_t{10000} << 32)))) >>
	    32;
	return static_cast<uint32_t>(d);
}
#endif

// The run of decimal digits from q, before e, appended to m (which wraps beyond 19
// digits, a length the caller refuses); returns the run's end.
inline const char *digit_run(const char *q, const char *e, uint64_t &m)
{
	for (unsigned d;
	     q < e && (d = static_cast<unsigned>(static_cast<unsigned char>(*q)) - '0') < 10; ++q)
		m = m * 10 + d;
	return q;
}

// The same, one character at a time from p, before e.
inline const char *parse_decimal_digits(const char *p, const char *e, double &out)
{
	const char *q = p;
	const bool neg = q < e && *q == '-';
	if (q < e && (*q == '-' || *q == '+'))
		++q;
	uint64_t m = 0; // wraps beyond 19 digits, which are refused below
	const char *const int0 = q;
	q = digit_run(q, e, m);
	ptrdiff_t digits = q - int0, frac = 0;
	if (q < e && *q == '.') {
		const char *const frac0 = ++q;
		q = digit_run(q, e, m);
		frac = q - frac0;
		digits += frac;
	}
	if (digits == 0 || digits > 19 || m > (uint64_t{1} << 53))
		return nullptr;
	const double v = static_cast<double>(m) / kExactPow10[frac];
	out = neg ? -v : v;
	return q;
}

// The plain decimal that starts at p and ends at or before e (the bytes before
// readable >= e may be read; the byte at e, when e < readable, is no digit and no
// point): its end, or nullptr when the characters from p are not
// one (what follows it is the caller's to check).
inline const char *parse_plain_decimal(const char *p, const char *e, const char *readable,
                                       double &out)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
	// Up to seven digits, a point and up to seven more, eight characters at a time:
	// the mantissa is then below 10^14, exact. The byte at e is no digit and no point,
	// so no run passes it; it is no '-' either. A leading '+' is the portable code's.
	if (readable - p >= 17) {
		const bool neg = *p == '-';
		const char *const q = p + neg;
		const uint64_t x = char_word(q);
		const unsigned i = leading_digits(x);
		if (i < 8 && q[i] != '.') {
			if (i == 0)
				return *p == '+' ? parse_decimal_digits(p, e, out) : nullptr;
			const double v = digits_value(x, i);
			out = neg ? -v : v;
			return q + i;
		}
		if (i < 8) {
			// The digits after the point in its place: up to seven of them in one word
			// with the integer part, one conversion.
			const uint64_t low = (uint64_t{1} << (8 * i)) - 1;
			const uint64_t joined = (x & low) | (char_word(q + 1) & ~low);
			const unsigned n = leading_digits(joined);
			if (n < 8) {
				if (n == 0)
					return nullptr;
				const double v = static_cast<double>(digits_value(joined, n)) /
				                 kExactPow10[n - i];
				out = neg ? -v : v;
				return q + n + 1;
			}
			// More digits: the integer part's and the fraction's words apart.
			const uint64_t f = char_word(q + i + 1);
			const unsigned nf = leading_digits(f);
			if (nf < 8) {
				const uint64_t m =
				    digits_value(x, i) * kPow10Int[nf] + digits_value(f, nf);
				const double v = static_cast<double>(m) / kExactPow10[nf];
				out = neg ? -v : v;
				return q + i + 1 + nf;
			}
		}
	}
#else
	(void)readable;
#endif
	return parse_decimal_digits(p, e, out);
}

// The plain fields from b, before e (the bytes before readable >= e may be read; the
// byte at e, when e < readable, is no digit and no point): fields fields separated by
// one ',' or ';' (delimited) or by one of those or one blank or tab (not delimited, the
// layout of blank-separated files). role[k] of each field: the slot of v it fills, or
// -1 for a skipped column, whose field is then any run of characters other than
// separators, blanks, quotes and line ends. Returns the end of the last field with v
// filled, or nullptr when the text from b does not start with such fields (v partly
// written); what follows them is the caller's to check.
inline const char *parse_plain_fields(const char *b, const char *e, const char *readable,
                                      const int *role, int fields, bool delimited, double *v)
{
	const auto is_separator = [delimited](char c) {
		return c == ',' || c == ';' || (!delimited && (c == ' ' || c == '\t'));
	};
	const char *p = b;
	for (int k = 0; k < fields; ++k) {
		if (k > 0) {
			if (p == e || !is_separator(*p))
				return nullptr;
			++p;
		}
		const int r = role[k];
		if (r >= 0) {
			p = parse_plain_decimal(p, e, readable, v[r]);
			if (!p)
				return nullptr;
		} else {
			const char *const start = p;
			while (p < e && *p != ',' && *p != ';' && *p != ' ' && *p != '\t' &&
			       *p != '\r' && *p != '\n' && *p != '"')
				++p;
			if (p == start)
				return nullptr;
		}
	}
	return p;
}

// A line [b, e) trimmed of blanks at both ends (the byte at e, when e < readable, a
// blank or a newline) that is exactly such fields: true with v filled.
inline bool parse_plain_line(const char *b, const char *e, const char *readable, const int *role,
                             int fields, bool delimited, double *v)
{
	return parse_plain_fields(b, e, readable, role, fields, delimited, v) == e;
}

} // namespace mpcal
