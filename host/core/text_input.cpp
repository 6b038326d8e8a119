#include "core/text_input.hpp"

#include "core/errors.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <exception>
#include <fcntl.h>
#include <memory>
#include <optional>
#include <sstream>
#include <sys/mman.h>
#include <sys/stat.h>
#include <system_error>
#include <thread>
#include <unistd.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace mpcal
{

namespace
{

const char *column_name(Column c)
{
	static const char *n[] = {"t", "ax", "ay", "az", "gx", "gy", "gz", "temp", "_"};
	return n[static_cast<int>(c)];
}

bool column_from_name(std::string s, Column &c)
{
	std::transform(s.begin(), s.end(), s.begin(),
	               [](unsigned char ch) { return std::tolower(ch); });
	struct Alias {
		const char *name;
		Column c;
	};
	static const Alias a[] = {
	    {"t", Column::T},
	    {"time", Column::T},
	    {"timestamp", Column::T},
	    {"ax", Column::AX},
	    {"ay", Column::AY},
	    {"az", Column::AZ},
	    {"acc_x", Column::AX},
	    {"acc_y", Column::AY},
	    {"acc_z", Column::AZ},
	    {"accel_x", Column::AX},
	    {"accel_y", Column::AY},
	    {"accel_z", Column::AZ},
	    {"gx", Column::GX},
	    {"gy", Column::GY},
	    {"gz", Column::GZ},
	    {"gyr_x", Column::GX},
	    {"gyr_y", Column::GY},
	    {"gyr_z", Column::GZ},
	    {"gyro_x", Column::GX},
	    {"gyro_y", Column::GY},
	    {"gyro_z", Column::GZ},
	    {"temp", Column::TEMP},
	    {"temperature", Column::TEMP},
	    {"_", Column::SKIP},
	    {"skip", Column::SKIP},
	    {"-", Column::SKIP},
	};
	for (const auto &x : a)
		if (s == x.name) {
			c = x.c;
			return true;
		}
	return false;
}

bool is_sep(char c)
{
	return c == ',' || c == ' ' || c == '\t' || c == ';' || c == '\r';
}

const double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,  1e8,  1e9,  1e10, 1e11,
                         1e12, 1e13, 1e14, 1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// Reads the run of decimal digits at p, up to 8 at a time (SWAR: one 64-bit load,
// a digit test on all bytes, and the three-multiply conversion of fast_float).
// Needs 8 readable bytes from p: the buffers carry 8 bytes of zero padding.
inline int digit_run(const char *&p, uint64_t &mant)
{
	int total = 0;
	for (;;) {
		uint64_t w;
		std::memcpy(&w, p, 8);
		const uint64_t x = w ^ 0x3030303030303030ull; // '0'..'9' -> 0..9
		// bit 7 of a byte set when that byte is not a digit (byte >= 10); bytes before
		// the first non-digit are < 10 and cannot carry into their neighbours.
		const uint64_t nd = ((x + 0x7676767676767676ull) | x) & 0x8080808080808080ull;
		const int n = nd ? __builtin_ctzll(nd) / 8 : 8;
		if (n == 0)
			return total;
		uint64_t v = x << (64 - 8 * n); // the n digits in the top bytes, zeros below
		v = ((v & 0x0F0F0F0F0F0F0F0Full) * 2561) >> 8;
		v = ((v & 0x00FF00FF00FF00FFull) * 6553601) >> 16;
		v = ((v & 0x0000FFFF0000FFFFull) * 42949672960001ull) >> 32;
		static const uint64_t pow10u[9] = {1,      10,      100,      1000,     10000,
		                                   100000, 1000000, 10000000, 100000000};
		if (total + n > 19) { // would overflow: let the slow path handle it
			p += n;
			total += n;
			mant = UINT64_MAX;
			if (n < 8)
				return total;
			continue;
		}
		mant = mant * pow10u[n] + v;
		p += n;
		total += n;
		if (n < 8)
			return total;
	}
}

// The value of the 1 <= n <= 8 decimal digit characters in the low bytes of w (the
// bytes above them are ignored).
inline uint64_t digits_word_value(uint64_t w, int n)
{
	uint64_t v = (w ^ 0x3030303030303030ull) << (64 - 8 * n);
	v = ((v & 0x0F0F0F0F0F0F0F0Full) * 2561) >> 8;
	v = ((v & 0x00FF00FF00FF00FFull) * 6553601) >> 16;
	return ((v & 0x0000FFFF0000FFFFull) * 42949672960001ull) >> 32;
}

inline uint64_t load8(const char *q)
{
	uint64_t w;
	std::memcpy(&w, q, 8);
	return w;
}

// The value of the n <= 8 decimal digits at q, all known to be digits (8 bytes readable).
inline uint64_t digits_value(const char *q, int n)
{
	return n == 0 ? 0 : digits_word_value(load8(q), n);
}

// The mantissa of "I.F" at q: n1 integer digits, the dot, n2 >= 1 fraction digits, with
// n1 + n2 <= 7 (all in one 8-byte word): the dot is squeezed out and the n1 + n2 digits
// converted at once.
inline uint64_t dotted_value(const char *q, int n1, int n2)
{
	const uint64_t w = load8(q);
	const uint64_t lo = w & ((uint64_t{1} << (8 * n1)) - 1); // n1 <= 6
	const uint64_t hi = w >> (8 * (n1 + 1));
	return digits_word_value((hi << (8 * n1)) | lo, n1 + n2);
}

const uint64_t kPow10u[9] = {1, 10, 100, 1000, 10000, 100000, 1000000, 10000000, 100000000};

#if defined(__SSE2__)
// Classes of the 64 bytes at p, one bit per byte (bit i: p[i]).
struct ByteClasses {
	uint64_t digit = 0, minus = 0, dot = 0, sep = 0, nl = 0;
	ByteClasses(const char *p, int sepc)
	{
		const __m128i zero = _mm_set1_epi8('0'), nine = _mm_set1_epi8(9),
		              m = _mm_set1_epi8('-'), d = _mm_set1_epi8('.'),
		              s = _mm_set1_epi8(static_cast<char>(sepc)), n = _mm_set1_epi8('\n');
		for (int k = 0; k < 4 && !nl; ++k) { // up to the block with the line's end
			const __m128i x =
			    _mm_loadu_si128(reinterpret_cast<const __m128i *>(p + 16 * k));
			const __m128i y = _mm_sub_epi8(x, zero);
			const int sh = 16 * k;
			auto bits = [&](__m128i c) {
				return static_cast<uint64_t>(
				           static_cast<unsigned>(_mm_movemask_epi8(c)))
				       << sh;
			};
			digit |= bits(_mm_cmpeq_epi8(_mm_min_epu8(y, nine), y));
			minus |= bits(_mm_cmpeq_epi8(x, m));
			dot |= bits(_mm_cmpeq_epi8(x, d));
			sep |= bits(_mm_cmpeq_epi8(x, s));
			nl |= bits(_mm_cmpeq_epi8(x, n));
		}
	}
};
#endif

// Parses one number at p. Returns the end of the token or nullptr if it is not a
// number. A decimal mantissa below 2^53 with |exp| <= 22 is converted exactly by
// one IEEE multiplication or division (Clinger's fast path); anything else goes to
// std::from_chars, which rounds correctly too.
// The character at end must be readable and not a digit (the line's '\n' or the
// buffer's NUL sentinel): the digit loops rely on it instead of bounds checks.
const char *parse_number_general(const char *p, const char *end, double &out)
{
	const char *start = p;
	bool neg = false;
	if (p < end && (*p == '-' || *p == '+')) {
		neg = *p == '-';
		++p;
	}
	uint64_t mant = 0;
	unsigned d;
	long digits = digit_run(p, mant);
	int exp10 = 0;
	if (p < end && *p == '.') {
		++p;
		const int f = digit_run(p, mant);
		exp10 = -f;
		digits += f;
	}
	if (digits > 0 && p < end && (*p == 'e' || *p == 'E')) {
		const char *q = p + 1;
		bool eneg = false;
		if (q < end && (*q == '-' || *q == '+')) {
			eneg = *q == '-';
			++q;
		}
		int ev = 0;
		const char *e0 = q;
		while ((d = static_cast<unsigned>(*q - '0')) < 10u) {
			if (ev < 100000)
				ev = ev * 10 + static_cast<int>(d);
			++q;
		}
		if (q == e0)
			return nullptr;
		exp10 += eneg ? -ev : ev;
		p = q;
	}
	// 19 digits cannot overflow 64 bits; below 2^53 the mantissa is exact.
	if (digits > 0 && digits <= 19 && mant <= (uint64_t{1} << 53) && exp10 >= -22 &&
	    exp10 <= 22 && (p == end || is_sep(*p) || *p == '\n')) {
		double v = static_cast<double>(mant);
		v = exp10 < 0 ? v / kPow10[-exp10] : v * kPow10[exp10];
		out = neg ? -v : v;
		return p;
	}
	// Slow path: long mantissas, big exponents, nan/inf (rejected by the caller).
	const char *s = start;
	if (s < end && *s == '+')
		++s;
	auto r = std::from_chars(s, end, out);
	if (r.ec == std::errc::result_out_of_range) {
		out = HUGE_VAL;
		return r.ptr;
	}
	if (r.ec != std::errc() || (r.ptr < end && !is_sep(*r.ptr) && *r.ptr != '\n'))
		return nullptr;
	return r.ptr;
}

// [-]digits[.digits] of 1 to 15 digits at p, converted exactly (an integer below 2^53
// and one IEEE division by a power of ten); p is left after it. False for anything
// else (p and out then mean nothing).
inline bool short_decimal(const char *&p, double &out)
{
	const bool neg = *p == '-';
	p += neg;
	uint64_t mant = 0;
	const int n1 = digit_run(p, mant);
	int n2 = 0;
	if (*p == '.') {
		++p;
		n2 = digit_run(p, mant);
	}
	if (n1 + n2 == 0 || n1 + n2 > 15)
		return false;
	const double x = static_cast<double>(static_cast<int64_t>(mant)) / kPow10[n2];
	out = neg ? -x : x;
	return true;
}

// The common case inline: a short decimal, then a separator.
inline const char *parse_number(const char *p, const char *end, double &out)
{
	const char *s = p;
	if (short_decimal(p, out)) {
		const char c = *p;
		if (c == ',' || c == ' ' || c == '\n' || c == '\t' || c == '\r' || c == ';' ||
		    p == end)
			return p;
	}
	return parse_number_general(s, end, out);
}

// A malformed line, with its line number counted from the start of the range parsed:
// with --threads 2 a chunk is parsed before the line count of the chunks before it is
// known, so the message is put together once the offset is (LineError::text).
struct LineError {
	enum Kind { Message, TimeOrder, TooLong } kind;
	size_t line;
	std::string msg;
	double t = 0, prev_t = 0;
	size_t prev_line = 0;

	std::string text(const std::string &source, size_t base) const
	{
		std::ostringstream o;
		if (kind == TooLong) {
			o << source << ": line " << base + line
			  << " is longer than 1 MiB: not a text session";
			return o.str();
		}
		o << source << ":" << base + line << ": ";
		if (kind == Message) {
			o << msg;
			return o.str();
		}
		o.precision(12);
		o << "time " << t << " s does not increase (line " << base + prev_line << " had "
		  << prev_t << " s); if the time column is unreliable, drop it with '_' in "
		  << "--columns and give --rate";
		return o.str();
	}
};

struct Parser {
	const TextInputOptions &opt;
	const ResolvedUnits &units;
	Series &s;
	ColumnLayout layout;
	bool have_layout = false;
	size_t line_no = 0;
	bool first_data = true;
	double prev_t = -INFINITY;
	size_t prev_t_line = 0;
	size_t first_t_line = 0; // line of the first sample kept (for the seam check), 0: none
	int sepc = 0;            // the SIMD path's separator: 0 not yet known, -1 none

	[[noreturn]] void fail(const std::string &msg) const
	{
		throw LineError{LineError::Message, line_no, msg};
	}

	void bad_line(const std::string &msg)
	{
		if (!opt.skip_bad_lines)
			fail(msg + " (use --skip-bad-lines to drop such lines)");
		++s.skipped_lines;
	}

	// Header line: names the columns unless --columns did.
	void header(const char *b, const char *e)
	{
		if (have_layout)
			return; // declared layout wins; the header is just skipped
		std::string spec;
		std::vector<std::string> names;
		const char *p = b;
		while (p < e) {
			while (p < e && is_sep(*p))
				++p;
			const char *q = p;
			while (q < e && !is_sep(*q))
				++q;
			if (q > p)
				names.emplace_back(p, q);
			p = q;
		}
		for (const auto &n : names) {
			Column c;
			if (!column_from_name(n, c))
				fail("header names an unknown column '" + n +
				     "'; declare the layout with --columns");
			if (!spec.empty())
				spec += ',';
			spec += column_name(c);
		}
		try {
			layout = parse_columns(spec);
		} catch (const UsageError &u) {
			fail(std::string("header: ") + u.what());
		}
		have_layout = true;
	}

	void data_line(const char *b, const char *e)
	{
		double v[16];
		int n = 0;
		const char *p = b;
		while (p < e) {
			while (p < e && (*p == ' ' || *p == '\t' || *p == '\r'))
				++p;
			if (p >= e)
				break;
			if (n >= 16) {
				bad_line("more than 16 fields");
				return;
			}
			const char *q = parse_number(p, e, v[n]);
			if (!q) {
				const char *z = p;
				while (z < e && !is_sep(*z))
					++z;
				bad_line("field " + std::to_string(n + 1) + " is not a number: '" +
				         std::string(p, z) + "'");
				return;
			}
			if (!std::isfinite(v[n])) {
				bad_line("field " + std::to_string(n + 1) +
				         " is not a finite number: '" + std::string(p, q) + "'");
				return;
			}
			++n;
			p = q;
			while (p < e && (*p == ' ' || *p == '\t' || *p == '\r'))
				++p;
			if (p < e && (*p == ',' || *p == ';')) {
				++p;
				const char *z = p;
				while (z < e && (*z == ' ' || *z == '\t' || *z == '\r'))
					++z;
				if (z >= e || *z == ',' || *z == ';') {
					bad_line("empty field " + std::to_string(n + 1));
					return;
				}
			}
		}
		if (!have_layout) {
			// No header and no --columns: the imu_tk / plain layout "t ax ay az".
			if (n != 4)
				fail("no header and no --columns, and the line has " +
				     std::to_string(n) +
				     " fields: declare the layout, e.g. --columns "
				     "t,ax,ay,az,gx,gy,gz");
			layout = parse_columns("t,ax,ay,az");
			have_layout = true;
		}
		if (n != static_cast<int>(layout.cols.size())) {
			bad_line(
			    "expected " + std::to_string(layout.cols.size()) + " fields, got " +
			    std::to_string(n) +
			    (n < static_cast<int>(layout.cols.size()) ? " (truncated line?)" : ""));
			return;
		}
		store(v);
	}

	// A data line of the declared number of fields, already converted.
	void store(const double *v)
	{
		const int *ix = layout.idx;
		if (ix[0] >= 0) {
			const double t = v[ix[0]] * opt.time_scale;
			if (!(t > prev_t))
				throw LineError{LineError::TimeOrder, line_no, {}, t, prev_t,
				                prev_t_line};
			if (first_t_line == 0)
				first_t_line = line_no;
			prev_t = t;
			prev_t_line = line_no;
			s.t.push_back(t);
		}
		Eigen::Vector3d a(v[ix[1]], v[ix[2]], v[ix[3]]);
		if (units.accel_counts.active)
			a = (a.array() - units.accel_counts.offset) * units.accel_counts.lsb;
		s.acc.push_back(a);
		if (ix[4] >= 0) {
			Eigen::Vector3d g(v[ix[4]], v[ix[5]], v[ix[6]]);
			if (units.gyro_counts.active)
				g = (g.array() - units.gyro_counts.offset) * units.gyro_counts.lsb;
			s.gyr.push_back(g);
		}
		if (ix[7] >= 0)
			s.temp.push_back(v[ix[7]]);
	}

	// The common line, in one pass with no search for its end: the declared number of
	// plain decimals ([-]digits[.digits], at most 15 digits, so exactly as parse_number's
	// inline path converts them) separated by one ',', ';', ' ' or '\t' (',' and ';' may
	// be followed by spaces), ending in "\n" or "\r\n". Returns the start of the next
	// line, or nullptr for anything else, which line() then handles: the same values for
	// such lines, and the exact error for all others. Needs the layout (no header
	// detection left) and the NUL sentinel after the buffer.
	const char *fast_line(const char *p)
	{
		double v[16];
		const size_t nf = layout.cols.size();
		for (size_t k = 0;;) {
			if (!short_decimal(p, v[k]))
				return nullptr;
			const char c = *p++;
			if (++k == nf) {
				if (c == '\n')
					break;
				if (c == '\r' && *p == '\n') {
					++p;
					break;
				}
				return nullptr;
			}
			if (c == ',' || c == ';') {
				while (*p == ' ')
					++p;
			} else if (c != ' ' && c != '\t') {
				return nullptr;
			}
		}
		++line_no;
		store(v);
		return p;
	}

#if defined(__SSE2__)
	// The same lines as fast_line, found with byte-class masks over the line's first 64
	// bytes: field bounds come from the separator mask at once instead of a chain of
	// digit scans, so the fields convert independently (most of the parse's time was
	// that chain's latency). Only a single separator character, the file's own
	// (sepc); lines of 64 bytes or more go to fast_line. Needs 80 readable bytes.
	const char *simd_line(const char *p)
	{
		const ByteClasses c(p, sepc);
		if (!c.nl)
			return nullptr;
		const int e = __builtin_ctzll(c.nl);
		const int le = e > 0 && p[e - 1] == '\r' ? e - 1 : e; // end of the last field
		if (le == 0)
			return nullptr;
		const uint64_t L = (uint64_t{1} << le) - 1;
		const uint64_t S = c.sep & L, M = c.minus & L;
		uint64_t P = c.dot & L;
		const size_t nf = layout.cols.size();
		// Every byte a digit, the separator, a dot, or a minus first in its field.
		if (((c.digit | S | M | P) & L) != L || (M & ~((S << 1) | 1)))
			return nullptr;
		double v[16];
		uint64_t ends = S | (uint64_t{1} << le); // the end of every field
		int fs = 0;
		for (size_t k = 0; k < nf; ++k) {
			if (!ends) // fewer fields than declared
				return nullptr;
			const int fe = __builtin_ctzll(ends);
			const uint64_t before = (ends & (0 - ends)) - 1; // the bits below fe
			ends &= ends - 1;
			const bool neg = p[fs] == '-';
			const int q = fs + neg;
			const uint64_t dots = P & before; // this field's (earlier ones are cleared)
			P &= ~before;
			int n1 = fe - q, n2 = 0, dp = fe;
			if (dots) {
				if (dots & (dots - 1))
					return nullptr;
				dp = __builtin_ctzll(dots);
				n1 = dp - q;
				n2 = fe - dp - 1;
			}
			// 1 to 15 digits, at most 8 on each side of the dot.
			if (static_cast<unsigned>(n1 + n2 - 1) >= 15u || ((n1 > 8) | (n2 > 8)))
				return nullptr;
			const uint64_t mant = n2 == 0 ? digits_value(p + q, n1)
			                      : n1 + n2 <= 7
			                          ? dotted_value(p + q, n1, n2)
			                          : digits_value(p + q, n1) * kPow10u[n2] +
			                                digits_value(p + dp + 1, n2);
			// Below 10^15: the signed conversion is exact and needs no unsigned fix-up.
			const double x =
			    static_cast<double>(static_cast<int64_t>(mant)) / kPow10[n2];
			v[k] = neg ? -x : x;
			fs = fe + 1;
		}
		if (ends) // more fields than declared
			return nullptr;
		++line_no;
		store(v);
		return p + e + 1;
	}
#endif

	// The separator of the first data line, if a single one of ",; \t": the SIMD path
	// looks for it.
	void learn_separator(const char *p)
	{
		sepc = -1;
		for (int i = 0; i < 64 && p[i] && p[i] != '\n'; ++i) {
			const char ch = p[i];
			if ((ch >= '0' && ch <= '9') || ch == '.' || ch == '-')
				continue;
			if (ch == ',' || ch == ';' || ch == ' ' || ch == '\t')
				sepc = ch;
			return;
		}
	}

	// Tries the fast paths on the line at p; nullptr when line() must handle it.
	const char *fast(const char *p)
	{
#if defined(__SSE2__)
		if (sepc == 0)
			learn_separator(p);
		if (sepc > 0)
			if (const char *q = simd_line(p))
				return q;
#endif
		return fast_line(p);
	}

	bool fast_ready() const
	{
		return have_layout && !first_data;
	}

	void line(const char *b, const char *e)
	{
		++line_no;
		while (b < e && (*b == ' ' || *b == '\t' || *b == '\r'))
			++b;
		while (e > b && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r'))
			--e;
		if (b == e || *b == '#' || *b == '%')
			return;
		if (first_data) {
			first_data = false;
			double dummy;
			if (!parse_number(b, e, dummy)) {
				header(b, e);
				return;
			}
		}
		data_line(b, e);
	}
};

} // namespace

ColumnLayout parse_columns(const std::string &spec)
{
	ColumnLayout L;
	size_t i = 0;
	while (i <= spec.size()) {
		size_t j = spec.find_first_of(", ", i);
		if (j == std::string::npos)
			j = spec.size();
		std::string name = spec.substr(i, j - i);
		i = j + 1;
		if (name.empty()) {
			if (j == spec.size())
				break;
			continue;
		}
		Column c;
		if (!column_from_name(name, c))
			throw UsageError("--columns: unknown column '" + name +
			                 "' (known: t, ax, ay, az, gx, gy, gz, temp, _ to skip)");
		if (c != Column::SKIP) {
			if (L.idx[static_cast<int>(c)] >= 0)
				throw UsageError("--columns: column '" + name + "' given twice");
			L.idx[static_cast<int>(c)] = static_cast<int>(L.cols.size());
		}
		L.cols.push_back(c);
	}
	if (!L.has(Column::AX) || !L.has(Column::AY) || !L.has(Column::AZ))
		throw UsageError("--columns must name all of ax, ay, az");
	const int g = L.has(Column::GX) + L.has(Column::GY) + L.has(Column::GZ);
	if (g != 0 && g != 3)
		throw UsageError("--columns must name all of gx, gy, gz or none of them");
	if (L.cols.size() > 16)
		throw UsageError("--columns: at most 16 fields");
	return L;
}

namespace
{

// The median time step: element (n - 1) / 2 of the n - 1 steps in sorted order, and
// the number of steps longer than 1.5 times it. A sampled session has a handful of
// distinct steps, so the median of 1001 evenly spaced ones is almost always it:
// verified by counting, in one pass with no copy of the steps that counts the long
// steps too; only otherwise the full selection over a copy, and a second pass.
double median_step(const std::vector<double> &t, size_t &gaps)
{
	const size_t m = t.size() - 1, k = m / 2;
	auto step = [&](size_t i) { return t[i + 1] - t[i]; };
	if (m > 4096) {
		std::vector<double> probe(1001);
		for (size_t j = 0; j < probe.size(); ++j)
			probe[j] = step(j * (m - 1) / (probe.size() - 1));
		std::nth_element(probe.begin(), probe.begin() + 500, probe.end());
		const double c = probe[500], long_step = 1.5 * c;
		size_t below = 0, at = 0, longer = 0;
		for (size_t i = 0; i < m; ++i) {
			const double d = step(i);
			below += d < c;
			at += d == c;
			longer += d > long_step;
		}
		if (below <= k && k < below + at) {
			gaps = longer;
			return c;
		}
	}
	std::vector<double> dt(m);
	for (size_t i = 0; i < m; ++i)
		dt[i] = step(i);
	auto mid = dt.begin() + static_cast<std::ptrdiff_t>(k);
	std::nth_element(dt.begin(), mid, dt.end());
	const double med = *mid;
	gaps = 0;
	for (size_t i = 0; i < m; ++i)
		gaps += step(i) > 1.5 * med;
	return med;
}

} // namespace

void finish_series(Series &s, double rate_option)
{
	const size_t n = s.acc.size();
	if (n == 0)
		throw InputError(s.source + ": no samples (empty file or only comments/header)");
	if (n < 10)
		throw InputError(s.source + ": only " + std::to_string(n) +
		                 " samples; a calibration session has thousands");
	if (!s.t.empty()) {
		const double med = median_step(s.t, s.gaps);
		s.rate_hz = 1.0 / med;
		if (rate_option > 0.0 && std::fabs(rate_option - s.rate_hz) > 0.01 * rate_option) {
			std::ostringstream o;
			o << s.source << ": --rate " << rate_option
			  << " Hz disagrees with the time column (" << s.rate_hz
			  << " Hz median); drop one of them";
			throw InputError(o.str());
		}
	} else {
		if (!(rate_option > 0.0))
			throw UsageError(s.source +
			                 ": no time column: give the sample rate with --rate HZ");
		s.rate_hz = rate_option;
		s.t.resize(n);
		for (size_t i = 0; i < n; ++i)
			s.t[i] = static_cast<double>(i) / rate_option;
	}
	if (!(s.rate_hz > 0.5 && s.rate_hz < 1e5)) {
		std::ostringstream o;
		o << s.source << ": sample rate " << s.rate_hz
		  << " Hz is implausible; is the time column in seconds? (see --time-unit)";
		throw InputError(o.str());
	}
}

namespace
{

Series empty_series(const std::string &name, const ResolvedUnits &units)
{
	Series s;
	s.source = name;
	s.format = "text";
	s.accel_unit = units.accel;
	s.gyro_unit = units.gyro;
	s.accel_counts = units.accel_counts;
	s.gyro_counts = units.gyro_counts;
	return s;
}

void reserve_for(Series &s, const ColumnLayout *layout, uint64_t bytes)
{
	// About 30 bytes per line is a safe underestimate of line length: this
	// over-reserves modestly (untouched pages cost nothing) and avoids regrowth copies.
	const size_t est = static_cast<size_t>(bytes / 30) + 16;
	s.acc.reserve(est);
	s.t.reserve(est);
	if (layout && layout->has(Column::GX))
		s.gyr.reserve(est);
	if (layout && layout->has(Column::TEMP))
		s.temp.reserve(est);
}

constexpr size_t kWindow = 1 << 20; // the longest line accepted
constexpr size_t kChunk = 64 << 10; // one read: the buffer pages touched stay few and hot
constexpr size_t kPad = 80;         // NUL sentinel and the fast paths' overreads

// Feeds the lines of fd to P through a window: from the current position to EOF with
// read(2) (pipes too), or [off, stop) with pread(2) when positional. after_line() runs
// after every line; cancel, checked once per chunk, stops early.
template <class AfterLine>
void parse_fd(Parser &P, int fd, const std::string &path, uint64_t off, uint64_t stop,
              bool positional, const std::atomic<bool> *cancel, AfterLine &&after_line)
{
	// Not value-initialised: pages of the window a short file never reaches are never
	// faulted in.
	std::unique_ptr<char[]> buf(new char[kWindow + kPad]);
	char *const b = buf.get();
	size_t have = 0;
	bool eof = false;
	for (;;) {
		if (cancel && cancel->load(std::memory_order_relaxed))
			return;
		if (!eof) {
			size_t want = kWindow - have < kChunk ? kWindow - have : kChunk;
			if (positional && stop - off < want)
				want = static_cast<size_t>(stop - off);
			const ssize_t r = want == 0 ? 0
			                  : positional
			                      ? ::pread(fd, b + have, want, static_cast<off_t>(off))
			                      : ::read(fd, b + have, want);
			if (r < 0) {
				if (errno == EINTR)
					continue;
				throw Error(kExitIoErr, path + ": read: " + std::strerror(errno));
			}
			if (r == 0)
				eof = true;
			have += static_cast<size_t>(r);
			off += static_cast<uint64_t>(r);
		}
		std::memset(b + have, 0, kPad);
		const char *end = b + have;
		const char *p = b;
		for (;;) {
			if (P.fast_ready())
				if (const char *q = P.fast(p)) {
					after_line();
					p = q;
					continue;
				}
			const char *nl = static_cast<const char *>(
			    std::memchr(p, '\n', static_cast<size_t>(end - p)));
			if (!nl)
				break;
			P.line(p, nl);
			after_line();
			p = nl + 1;
		}
		if (eof && p < end) { // last line without newline
			P.line(p, end);
			after_line();
			p = end;
		}
		const size_t rest = static_cast<size_t>(end - p);
		if (rest == kWindow)
			throw LineError{LineError::TooLong, P.line_no + 1, {}};
		if (eof)
			return;
		std::memmove(b, p, rest);
		have = rest;
	}
}

// Chunk c of k starts after the first newline at or after byte size * c / k - 1 (none
// within 4 KiB: the chunk joins the one before). The same 4 KiB give the typical line
// length (0 if unknown).
struct Boundary {
	uint64_t at = 0; // 0: none
	double line_len = 0;
};

Boundary boundary(int fd, uint64_t off, uint64_t size)
{
	Boundary bd;
	char b[4096];
	ssize_t r;
	do
		r = ::pread(fd, b, sizeof b, static_cast<off_t>(off));
	while (r < 0 && errno == EINTR);
	if (r <= 0)
		return bd;
	const char *nl = static_cast<const char *>(std::memchr(b, '\n', static_cast<size_t>(r)));
	if (!nl)
		return bd;
	const uint64_t at = off + static_cast<uint64_t>(nl - b) + 1;
	if (at >= size)
		return bd;
	bd.at = at;
	const long lines = std::count(nl, static_cast<const char *>(b + r), '\n');
	if (lines > 4)
		bd.line_len = static_cast<double>(b + r - nl) / static_cast<double>(lines);
	return bd;
}

// Faults in the whole pages of elements [i0, i1) of the storage at data (capacity
// elements) with one call: cheaper than a page fault per page, and done by a thread
// that has the time. Only touches memory the allocation owns, and never changes a
// page already there, so another thread may be writing the same storage. Best effort:
// without MADV_POPULATE_WRITE (Linux < 5.14) the pages fault in as they are written.
void populate(const void *data, size_t elem, size_t capacity, size_t i0, size_t i1)
{
#if defined(__linux__)
#ifndef MADV_POPULATE_WRITE
#define MADV_POPULATE_WRITE 23
#endif
	static const uintptr_t page = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
	i1 = std::min(i1, capacity);
	if (!data || i0 >= i1)
		return;
	const uintptr_t base = reinterpret_cast<uintptr_t>(data);
	const uintptr_t a = (base + i0 * elem + page - 1) & ~(page - 1);
	const uintptr_t b = (base + i1 * elem) & ~(page - 1);
	if (a < b)
		::madvise(reinterpret_cast<void *>(a), b - a, MADV_POPULATE_WRITE);
#else
	(void)data, (void)elem, (void)capacity, (void)i0, (void)i1;
#endif
}

template <class T> void populate(const std::vector<T> &v, size_t i0, size_t i1)
{
	populate(v.data(), sizeof(T), v.capacity(), i0, i1);
}

// Where a series' columns live, captured before another thread starts filling them.
struct Storage {
	struct Col {
		const void *data;
		size_t elem, capacity;
	};
	Col col[4];
	template <class T> static Col of(const std::vector<T> &v)
	{
		return {v.data(), sizeof(T), v.capacity()};
	}
	explicit Storage(const Series &s) : col{of(s.t), of(s.acc), of(s.gyr), of(s.temp)}
	{
	}
	void populate(size_t i0, size_t i1) const
	{
		for (const auto &c : col)
			if (c.capacity)
				mpcal::populate(c.data, c.elem, c.capacity, i0, i1);
	}
};

// The file descriptor and the second thread (--threads 2): on any exit, the thread is
// told to stop and joined before the descriptor it reads is closed.
struct Reader {
	int fd;
	std::thread worker;
	std::atomic<bool> cancel{false};
	~Reader()
	{
		if (worker.joinable()) {
			cancel = true;
			worker.join();
		}
		::close(fd);
	}
};

// Appends from[start, start + count), if from has those columns. One memcpy: Eigen's
// fixed-size vectors are plain arrays but not trivially copyable to the type system,
// so insert() would copy them one by one.
template <class T>
void append(std::vector<T> &to, const std::vector<T> &from, size_t start, size_t count)
{
	if (from.empty() || count == 0)
		return;
	const size_t n = to.size();
	to.resize(n + count);
	std::memcpy(static_cast<void *>(to.data() + n),
	            static_cast<const void *>(from.data() + start), count * sizeof(T));
}

} // namespace

Series parse_text(const char *data, size_t len, const std::string &name,
                  const TextInputOptions &topt, const ResolvedUnits &units)
{
	Series s = empty_series(name, units);
	Parser P{topt, units, s, {}, false};
	if (!topt.columns.empty()) {
		P.layout = parse_columns(topt.columns);
		P.have_layout = true;
	}
	std::string copy(data, len);
	copy.append(16, '\0'); // the parser's sentinel and SWAR padding
	const char *p = copy.c_str(), *end = p + len;
	try {
		while (p < end) {
			const char *nl = static_cast<const char *>(
			    std::memchr(p, '\n', static_cast<size_t>(end - p)));
			const char *e = nl ? nl : end;
			P.line(p, e);
			p = nl ? nl + 1 : end;
		}
	} catch (const LineError &e) {
		throw InputError(e.text(name, 0));
	}
	finish_series(s, topt.rate_hz);
	return s;
}

Series read_text(const std::string &path, const TextInputOptions &topt, const ResolvedUnits &units)
{
	// With --threads 2, a regular file large enough is cut into chunks at newlines. The
	// main thread parses them from the front into the series, a second thread from the
	// back into its own columns, until they meet; the second thread's chunks are
	// appended afterwards. Taking chunks as they come keeps a thread that gets less of
	// its core, on a shared machine, from holding the other up. A chunk's line numbers
	// count from its start: they get the lines before it added, and the time order
	// across each seam is checked, in file order once both are done, so errors and their
	// line numbers are exactly the one-pass parser's. The second thread starts once the
	// layout is known (after --columns, the header or the first data line), so it needs
	// nothing from the chunks before its own.
	//
	// What the second thread made of one chunk: its samples in that thread's columns
	// (chunk after chunk, back to front), line count, and error if any.
	struct Piece {
		size_t start = 0, count = 0, lines = 0, skipped = 0;
		size_t first_t_line = 0, last_t_line = 0; // relative to the chunk's start
		std::optional<LineError> line_error;
		std::exception_ptr error;
	};
	// These outlive the Reader, whose destructor stops and joins the thread that writes
	// them.
	Series B = empty_series(path, units);
	std::vector<Piece> pieces;
	const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
	if (fd < 0)
		throw Error(kExitNoInput, path + ": " + std::strerror(errno));
	Reader R{fd, {}};
	struct stat st {
	};
	const bool have_stat = ::fstat(fd, &st) == 0;
	if (have_stat && S_ISDIR(st.st_mode))
		throw Error(kExitNoInput, path + ": is a directory");
	Series s = empty_series(path, units);
	Parser P{topt, units, s, {}, false};
	if (!topt.columns.empty()) {
		P.layout = parse_columns(topt.columns);
		P.have_layout = true;
	}
	const uint64_t size = have_stat && S_ISREG(st.st_mode) && st.st_size > 0
	                          ? static_cast<uint64_t>(st.st_size)
	                          : 0;
	if (size > 0)
		reserve_for(s, P.have_layout ? &P.layout : nullptr, size);

	std::vector<uint64_t> bounds = {0};
	double line_len = 0;
	if (topt.threads >= 2 && size >= topt.parallel_min_bytes && size >= 2 &&
	    topt.parallel_chunks >= 2) {
		const uint64_t k = topt.parallel_chunks;
		for (uint64_t c = 1; c < k; ++c) {
			const Boundary bd = boundary(fd, size * c / k - (size * c / k > 0), size);
			if (bd.at > bounds.back())
				bounds.push_back(bd.at);
			if (c == k / 2)
				line_len = bd.line_len;
		}
	} else if (size >= (1u << 20)) {
		// One thread: the columns' pages (a sixth of the time as page faults) are faulted
		// in in bulk up front, for the sample count estimated from the typical line
		// length in the middle of the file, plus 2 %.
		line_len = boundary(fd, size / 2 - 1, size).line_len;
		if (line_len > 0) {
			const size_t n = static_cast<size_t>(static_cast<double>(size) / line_len);
			Storage(s).populate(0, n + n / 50);
		}
	}
	bounds.push_back(size);
	const size_t nchunks = bounds.size() - 1;
	// Chunks [lo, hi) are unclaimed: the main thread takes lo, the other thread hi - 1.
	std::atomic<uint64_t> claims{(uint64_t{1} << 32) | nchunks};
	auto claim = [&claims](bool front) -> long {
		uint64_t c = claims.load();
		for (;;) {
			const uint64_t lo = c >> 32, hi = c & 0xffffffffu;
			if (lo >= hi)
				return -1;
			const uint64_t next = front ? ((lo + 1) << 32) | hi : (lo << 32) | (hi - 1);
			if (claims.compare_exchange_weak(c, next))
				return static_cast<long>(front ? lo : hi - 1);
		}
	};
	bool spawned = false;
	auto spawn = [&] {
		if (spawned || nchunks < 2 || P.first_data || !P.have_layout)
			return;
		spawned = true; // tried once: without a thread the main thread reads on
		reserve_for(s, &P.layout, size);
		reserve_for(B, &P.layout, size / 2 + size / 8);
		pieces.resize(nchunks);
		// The columns' page faults were a sixth of the time: the pages the other thread's
		// samples will be appended to, and its own columns, are faulted in in bulk (2 %
		// margin on the estimate from the typical line length) by that thread.
		const size_t n = line_len > 0 ? static_cast<size_t>(size / line_len) : 0;
		const Storage dest(s);
		const ColumnLayout layout = P.layout;
		try {
			R.worker = std::thread([&, dest, layout] {
				for (long c; !R.cancel.load(std::memory_order_relaxed) &&
				             (c = claim(false)) >= 0;) {
					Piece &pc = pieces[static_cast<size_t>(c)];
					const double bytes =
					    static_cast<double>(bounds[static_cast<size_t>(c) + 1] -
					                        bounds[static_cast<size_t>(c)]);
					const size_t lines =
					    line_len > 0 ? static_cast<size_t>(bytes / line_len)
					                 : 0;
					Storage(B).populate(B.size(),
					                    B.size() + lines + lines / 50);
					Parser Pc{topt, units, B, layout, true};
					Pc.first_data = false;
					pc.start = B.size();
					const size_t skipped = B.skipped_lines;
					try {
						parse_fd(Pc, fd, path,
						         bounds[static_cast<size_t>(c)],
						         bounds[static_cast<size_t>(c) + 1], true,
						         &R.cancel, [] {});
					} catch (const LineError &e) {
						pc.line_error = e;
					} catch (...) {
						pc.error = std::current_exception();
					}
					pc.count = B.size() - pc.start;
					pc.lines = Pc.line_no;
					pc.skipped = B.skipped_lines - skipped;
					pc.first_t_line = Pc.first_t_line;
					pc.last_t_line = Pc.prev_t_line;
				}
				// All chunks are taken: while the main thread finishes its last,
				// fault in where this thread's samples will be appended (their
				// start estimated from the bytes before its first chunk).
				if (line_len > 0) {
					const size_t at = static_cast<size_t>(
					    static_cast<double>(bounds[claims.load() >> 32]) /
					    line_len);
					dest.populate(at - at / 50, at + B.size() + at / 50);
				}
			});
		} catch (const std::system_error &) {
			return;
		}
		Storage(s).populate(s.t.size(), n / 2);
	};
	// On every way out, the thread is stopped and joined before what it uses (the bounds,
	// the claims, the series' storage) goes.
	struct Joiner {
		Reader &r;
		~Joiner()
		{
			if (r.worker.joinable()) {
				r.cancel = true;
				r.worker.join();
			}
		}
	} joiner{R};
	try {
		if (nchunks >= 2) {
			parse_fd(P, fd, path, 0, bounds[1], true, nullptr, spawn);
			for (long c; (c = claim(true)) >= 0;)
				parse_fd(P, fd, path, bounds[static_cast<size_t>(c)],
				         bounds[static_cast<size_t>(c) + 1], true, nullptr, [] {});
		} else {
			parse_fd(P, fd, path, 0, 0, false, nullptr, [] {});
		}
		if (R.worker.joinable()) {
			R.worker.join();
			// The other thread's chunks, in file order, after the main thread's.
			const size_t first = static_cast<size_t>(claims.load() >> 32);
			size_t base = P.line_no; // lines before the chunk
			const bool timed = P.layout.has(Column::T);
			for (size_t c = first; c < nchunks; ++c) {
				const Piece &pc = pieces[c];
				if (timed && pc.count && !(B.t[pc.start] > P.prev_t))
					throw LineError{LineError::TimeOrder,
					                base + pc.first_t_line,
					                {},
					                B.t[pc.start],
					                P.prev_t,
					                P.prev_t_line};
				if (pc.line_error) {
					LineError e = *pc.line_error;
					e.line += base;
					e.prev_line += base;
					throw e;
				}
				if (pc.error)
					std::rethrow_exception(pc.error);
				append(s.t, B.t, pc.start, pc.count);
				append(s.acc, B.acc, pc.start, pc.count);
				append(s.gyr, B.gyr, pc.start, pc.count);
				append(s.temp, B.temp, pc.start, pc.count);
				s.skipped_lines += pc.skipped;
				if (timed && pc.count) {
					P.prev_t = B.t[pc.start + pc.count - 1];
					P.prev_t_line = base + pc.last_t_line;
				}
				base += pc.lines;
			}
			P.line_no = base;
		}
	} catch (const LineError &e) {
		throw InputError(e.text(path, 0));
	}
	finish_series(s, topt.rate_hz);
	return s;
}

} // namespace mpcal
