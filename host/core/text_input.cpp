#include "core/text_input.hpp"

#include "core/errors.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fcntl.h>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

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

// The common case inline: [-]digits[.digits] of at most 15 digits, then a separator.
inline const char *parse_number(const char *p, const char *end, double &out)
{
	const char *s = p;
	const bool neg = *p == '-';
	p += neg;
	uint64_t mant = 0;
	const int n1 = digit_run(p, mant);
	int n2 = 0;
	if (*p == '.') {
		++p;
		n2 = digit_run(p, mant);
	}
	const char c = *p;
	if (n1 + n2 > 0 && n1 + n2 <= 15 &&
	    (c == ',' || c == ' ' || c == '\n' || c == '\t' || c == '\r' || c == ';' || p == end)) {
		const double v = static_cast<double>(mant) / kPow10[n2];
		out = neg ? -v : v;
		return p;
	}
	return parse_number_general(s, end, out);
}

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

	[[noreturn]] void fail(const std::string &msg) const
	{
		std::ostringstream o;
		o << s.source << ":" << line_no << ": " << msg;
		throw InputError(o.str());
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
		const int *ix = layout.idx;
		if (ix[0] >= 0) {
			const double t = v[ix[0]] * opt.time_scale;
			if (!(t > prev_t)) {
				std::ostringstream o;
				o.precision(12);
				o << "time " << t << " s does not increase (line " << prev_t_line
				  << " had " << prev_t
				  << " s); if the time column is unreliable, drop it with '_' in "
				  << "--columns and give --rate";
				fail(o.str());
			}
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

void finish_series(Series &s, double rate_option)
{
	const size_t n = s.acc.size();
	if (n == 0)
		throw InputError(s.source + ": no samples (empty file or only comments/header)");
	if (n < 10)
		throw InputError(s.source + ": only " + std::to_string(n) +
		                 " samples; a calibration session has thousands");
	if (!s.t.empty()) {
		std::vector<double> dt(n - 1);
		for (size_t i = 1; i < n; ++i)
			dt[i - 1] = s.t[i] - s.t[i - 1];
		auto mid = dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2);
		std::nth_element(dt.begin(), mid, dt.end());
		const double med = *mid;
		s.rate_hz = 1.0 / med;
		s.gaps = 0;
		for (size_t i = 1; i < n; ++i)
			if (s.t[i] - s.t[i - 1] > 1.5 * med)
				++s.gaps;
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

Series parse_text(const char *data, size_t len, const std::string &name,
                  const TextInputOptions &topt, const ResolvedUnits &units)
{
	Series s;
	s.source = name;
	s.format = "text";
	s.accel_unit = units.accel;
	s.gyro_unit = units.gyro;
	s.accel_counts = units.accel_counts;
	s.gyro_counts = units.gyro_counts;
	Parser P{topt, units, s, {}, false};
	if (!topt.columns.empty()) {
		P.layout = parse_columns(topt.columns);
		P.have_layout = true;
	}
	std::string copy(data, len);
	copy.append(16, '\0'); // the parser's sentinel and SWAR padding
	const char *p = copy.c_str(), *end = p + len;
	while (p < end) {
		const char *nl =
		    static_cast<const char *>(std::memchr(p, '\n', static_cast<size_t>(end - p)));
		const char *e = nl ? nl : end;
		P.line(p, e);
		p = nl ? nl + 1 : end;
	}
	finish_series(s, topt.rate_hz);
	return s;
}

Series read_text(const std::string &path, const TextInputOptions &topt, const ResolvedUnits &units)
{
	const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
	if (fd < 0)
		throw Error(kExitNoInput, path + ": " + std::strerror(errno));
	struct stat st {
	};
	if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
		::close(fd);
		throw Error(kExitNoInput, path + ": is a directory");
	}
	Series s;
	s.source = path;
	s.format = "text";
	s.accel_unit = units.accel;
	s.gyro_unit = units.gyro;
	s.accel_counts = units.accel_counts;
	s.gyro_counts = units.gyro_counts;
	Parser P{topt, units, s, {}, false};
	if (!topt.columns.empty()) {
		P.layout = parse_columns(topt.columns);
		P.have_layout = true;
	}
	// Reserve from the file size: about 30 bytes per line is a safe underestimate of
	// line length, so this over-reserves modestly and avoids regrowth copies.
	if (st.st_size > 0) {
		const size_t est = static_cast<size_t>(st.st_size) / 30 + 16;
		s.acc.reserve(est);
		s.t.reserve(est);
		if (P.have_layout && P.layout.has(Column::GX))
			s.gyr.reserve(est);
	}
	// A fixed 1 MiB window keeps the resident set small whatever the file size.
	constexpr size_t kBuf = 1 << 20;
	std::vector<char> buf(kBuf + 16); // + the NUL sentinel and padding parse_number relies on
	size_t have = 0;
	bool eof = false;
	try {
		while (!eof || have > 0) {
			if (!eof) {
				ssize_t r = ::read(fd, buf.data() + have, kBuf - have);
				if (r < 0) {
					if (errno == EINTR)
						continue;
					throw Error(kExitIoErr,
					            path + ": read: " + std::strerror(errno));
				}
				if (r == 0)
					eof = true;
				have += static_cast<size_t>(r);
			}
			std::memset(buf.data() + have, 0, 16);
			const char *b = buf.data(), *end = buf.data() + have;
			const char *p = b;
			for (;;) {
				const char *nl = static_cast<const char *>(
				    std::memchr(p, '\n', static_cast<size_t>(end - p)));
				if (!nl)
					break;
				P.line(p, nl);
				p = nl + 1;
			}
			if (eof && p < end) { // last line without newline
				P.line(p, end);
				p = end;
			}
			const size_t rest = static_cast<size_t>(end - p);
			if (rest == kBuf)
				throw InputError(path + ": line " + std::to_string(P.line_no + 1) +
				                 " is longer than 1 MiB: not a text session");
			std::memmove(buf.data(), p, rest);
			have = rest;
			if (eof && have == 0)
				break;
		}
	} catch (...) {
		::close(fd);
		throw;
	}
	::close(fd);
	finish_series(s, topt.rate_hz);
	return s;
}

} // namespace mpcal
