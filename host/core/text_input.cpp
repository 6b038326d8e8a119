// Text / CSV sessions (host/README.md, Input). One line parser: blanks trimmed,
// comment and empty lines skipped, the first other line a header when its first field
// is not a number, every data line split into fields and each converted by
// fast_float::from_chars, which rounds correctly (the value strtod gives), needs no
// locale, and takes a fifth fewer instructions than libstdc++'s std::from_chars. The file comes
// through a 1 MiB window (the longest line accepted), so pipes work as well as regular files.
#include "core/text_input.hpp"

#include "core/errors.hpp"
#include "core/quote.hpp"
#include "core/user_file.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fast_float/fast_float.h>
#include <fcntl.h>
#include <memory>
#include <sstream>
#include <sys/mman.h>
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

bool is_blank(char c)
{
	return c == ' ' || c == '\t' || c == '\r';
}

// The number at [p, e): [+|-][digits][.digits][(e|E)[+|-]digits] with at least one
// digit before the exponent, or inf, infinity, nan (which the caller rejects as not
// finite), followed by a separator or the end. Returns its end, or nullptr if the
// field does not start with such a number. A magnitude beyond the double range,
// either way, is infinite, so it is rejected as not finite too (fast_float gives the
// infinity for too large a number, but 0 for too small a one: a zero with a nonzero
// digit before its exponent underflowed).
const char *parse_number(const char *p, const char *e, double &out)
{
	if (e - p > 1 && *p == '+' && p[1] != '-') // fast_float takes no leading '+'
		++p;
	const fast_float::from_chars_result r = fast_float::from_chars(p, e, out);
	if (r.ec != std::errc())
		return nullptr;
	if (r.ptr < e && !is_sep(*r.ptr))
		return nullptr;
	if (out == 0.0) // underflow to zero: a nonzero digit before the exponent
		for (const char *q = p; q < r.ptr && *q != 'e' && *q != 'E'; ++q)
			if (*q >= '1' && *q <= '9') {
				out = HUGE_VAL;
				break;
			}
	return r.ptr;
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

	Parser(const TextInputOptions &o, const ResolvedUnits &u, Series &series)
	    : opt(o), units(u), s(series)
	{
		if (!opt.columns.empty()) {
			layout = parse_columns(opt.columns);
			have_layout = true;
		}
	}

	[[noreturn]] void fail(const std::string &msg) const
	{
		throw InputError(s.source + ":" + std::to_string(line_no) + ": " + msg);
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
		for (const char *p = b; p < e;) {
			while (p < e && is_sep(*p))
				++p;
			const char *q = p;
			while (q < e && !is_sep(*q))
				++q;
			if (q > p) {
				const std::string name(p, q);
				Column c;
				if (!column_from_name(name, c))
					fail("header names an unknown column '" + quote(name) +
					     "'; declare the layout with --columns");
				if (!spec.empty())
					spec += ',';
				spec += column_name(c);
			}
			p = q;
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
			while (p < e && is_blank(*p))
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
				         quote(std::string_view(p, static_cast<size_t>(z - p))) +
				         "'");
				return;
			}
			if (!std::isfinite(v[n])) {
				bad_line("field " + std::to_string(n + 1) +
				         " is not a finite number: '" +
				         quote(std::string_view(p, static_cast<size_t>(q - p))) +
				         "'");
				return;
			}
			++n;
			p = q;
			while (p < e && is_blank(*p))
				++p;
			if (p < e && (*p == ',' || *p == ';')) {
				++p;
				const char *z = p;
				while (z < e && is_blank(*z))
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
			if (!(t > prev_t)) {
				std::ostringstream o;
				o.precision(12);
				o << "time " << t << " s does not increase (line " << prev_t_line
				  << " had " << prev_t << " s); if the time column is unreliable, "
				  << "drop it with '_' in --columns and give --rate";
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
		// A UTF-8 byte order mark, which some editors put before the header, is not
		// part of the first line.
		if (++line_no == 1 && e - b >= 3 && std::memcmp(b, "\xEF\xBB\xBF", 3) == 0)
			b += 3;
		while (b < e && is_blank(*b))
			++b;
		while (e > b && is_blank(e[-1]))
			--e;
		if (b == e || *b == '#' || *b == '%')
			return;
		if (first_data) {
			first_data = false;
			double first;
			if (!parse_number(b, e, first)) {
				header(b, e);
				return;
			}
		}
		data_line(b, e);
	}

	// Parses the complete lines of [b, end), and at the end of the input (eof) the
	// last line without a newline too. Returns where the unparsed rest starts.
	const char *lines(const char *b, const char *end, bool eof)
	{
		const char *p = b;
		while (const char *nl = static_cast<const char *>(
		           std::memchr(p, '\n', static_cast<size_t>(end - p)))) {
			line(p, nl);
			p = nl + 1;
		}
		if (eof && p < end) {
			line(p, end);
			p = end;
		}
		return p;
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
			throw UsageError("--columns: unknown column '" + quote(name) +
			                 "' (known: t, ax, ay, az, gx, gy, gz, temp, _ to skip)");
		if (c != Column::SKIP) {
			if (L.idx[static_cast<int>(c)] >= 0)
				throw UsageError("--columns: column '" + quote(name) +
				                 "' given twice");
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

// The typical line length of a file, from the 4 KiB after the first newline past its
// middle (0 if unknown).
double typical_line_length(int fd, uint64_t size)
{
	char b[4096];
	ssize_t r;
	do
		r = ::pread(fd, b, sizeof b, static_cast<off_t>(size / 2));
	while (r < 0 && errno == EINTR);
	if (r <= 0)
		return 0;
	const char *nl = static_cast<const char *>(std::memchr(b, '\n', static_cast<size_t>(r)));
	if (!nl)
		return 0;
	const long lines = std::count(nl, static_cast<const char *>(b + r), '\n');
	return lines > 4 ? static_cast<double>(b + r - nl) / static_cast<double>(lines) : 0;
}

// Faults in the pages of the first n elements of v's storage with one call, cheaper
// than a page fault for every page as the columns fill. Best effort: without
// MADV_POPULATE_WRITE (Linux < 5.14) the pages fault in as they are written.
template <class T> void populate(const std::vector<T> &v, size_t n)
{
#if defined(__linux__)
#ifndef MADV_POPULATE_WRITE
#define MADV_POPULATE_WRITE 23
#endif
	static const uintptr_t page = static_cast<uintptr_t>(::sysconf(_SC_PAGESIZE));
	n = std::min(n, v.capacity());
	const uintptr_t a = (reinterpret_cast<uintptr_t>(v.data()) + page - 1) & ~(page - 1);
	const uintptr_t b = (reinterpret_cast<uintptr_t>(v.data() + n)) & ~(page - 1);
	if (v.data() && a < b)
		::madvise(reinterpret_cast<void *>(a), b - a, MADV_POPULATE_WRITE);
#else
	(void)v, (void)n;
#endif
}

// Reserves the columns of a file of the given size, so they never regrow, and faults
// in as many elements as the file's lines are estimated to be (+2 %).
void prepare_columns(Series &s, const ColumnLayout *layout, int fd, uint64_t bytes)
{
	// About 30 bytes per line is a safe underestimate of the line length: this
	// over-reserves modestly (untouched pages cost nothing).
	const size_t est = static_cast<size_t>(bytes / 30) + 16;
	const bool gyro = layout && layout->has(Column::GX);
	const bool temp = layout && layout->has(Column::TEMP);
	s.acc.reserve(est);
	s.t.reserve(est);
	if (gyro)
		s.gyr.reserve(est);
	if (temp)
		s.temp.reserve(est);
	if (bytes < (1u << 20))
		return;
	const double line_len = typical_line_length(fd, bytes);
	if (line_len <= 0)
		return;
	size_t n = static_cast<size_t>(static_cast<double>(bytes) / line_len);
	n += n / 50;
	populate(s.t, n);
	populate(s.acc, n);
	if (gyro)
		populate(s.gyr, n);
	if (temp)
		populate(s.temp, n);
}

constexpr size_t kWindow = 1 << 20; // the longest line accepted
constexpr size_t kChunk = 64 << 10; // one read: the buffer pages touched stay few and hot

} // namespace

Series parse_text(const char *data, size_t len, const std::string &name,
                  const TextInputOptions &topt, const ResolvedUnits &units)
{
	Series s = empty_series(name, units);
	Parser(topt, units, s).lines(data, data + len, true);
	finish_series(s, topt.rate_hz);
	return s;
}

Series read_text(const std::string &path, const TextInputOptions &topt, const ResolvedUnits &units)
{
	// A FIFO or pipe is read as a stream (read_input passes one only with --format).
	const UniqueFd fd = open_user_input(path, true);
	struct stat st {
	};
	const bool have_stat = ::fstat(fd.get(), &st) == 0;
	Series s = empty_series(path, units);
	Parser P(topt, units, s);
	if (have_stat && S_ISREG(st.st_mode) && st.st_size > 0)
		prepare_columns(s, P.have_layout ? &P.layout : nullptr, fd.get(),
		                static_cast<uint64_t>(st.st_size));
	// Not value-initialised: pages of the window a short file never reaches are never
	// faulted in.
	const std::unique_ptr<char[]> buf(new char[kWindow]);
	char *const b = buf.get();
	size_t have = 0;
	for (;;) {
		const ssize_t r = ::read(fd.get(), b + have, std::min(kWindow - have, kChunk));
		if (r < 0) {
			if (errno == EINTR)
				continue;
			throw Error(kExitIoErr, path + ": read: " + std::strerror(errno));
		}
		have += static_cast<size_t>(r);
		const bool eof = r == 0;
		const char *rest = P.lines(b, b + have, eof);
		have = static_cast<size_t>(b + have - rest);
		if (eof)
			break;
		if (have == kWindow)
			throw InputError(path + ": line " + std::to_string(P.line_no + 1) +
			                 " is longer than 1 MiB: not a text session");
		std::memmove(b, rest, have);
	}
	finish_series(s, topt.rate_hz);
	return s;
}

} // namespace mpcal
