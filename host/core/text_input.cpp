// Text / CSV sessions (host/README.md, Input). One line parser: blanks trimmed,
// comment and empty lines skipped, the first other line a header when its first field
// is not a number, every data line split into fields and each field a column uses
// converted where it starts. A line of plain decimals and one separator between fields
// (what loggers write) takes the short path of core/plain_line.hpp, eight characters at
// a time; any other line the general one: a plain decimal of up to 19 digits by one
// exact division (parse_number), anything else by fast_float::from_chars, which rounds
// correctly (the value strtod gives), needs no locale, and takes a fifth fewer
// instructions than libstdc++'s std::from_chars; skipped fields are passed over unread,
// text or not. A regular file comes through a window mapped into memory, a pipe through
// a 1 MiB buffer (either way the longest line accepted is under 1 MiB), and the samples
// go to a sink as they are read.
#include "core/text_input.hpp"

#include "core/errors.hpp"
#include "core/mapped_file.hpp"
#include "core/plain_line.hpp"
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
#include <sys/stat.h>
#include <unistd.h>

namespace mpcal
{

namespace
{

std::string lower(std::string s)
{
	std::transform(s.begin(), s.end(), s.begin(),
	               [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
	return s;
}

// The one table of axis and temperature names, for --columns and headers alike:
// keys in lower case with the separators '.', '/', '_', '-' and blanks removed
// (squeeze), so that "acc_x", "Acc_X", "accel-x" and ROS's
// "linear_acceleration.x" are one name each.
bool axis_from_key(const std::string &key, Column &c)
{
	struct Name {
		const char *key;
		Column c;
	};
	static const Name axes[] = {
	    {"ax", Column::AX},
	    {"ay", Column::AY},
	    {"az", Column::AZ},
	    {"accx", Column::AX},
	    {"accy", Column::AY},
	    {"accz", Column::AZ},
	    {"accelx", Column::AX},
	    {"accely", Column::AY},
	    {"accelz", Column::AZ},
	    {"accelerationx", Column::AX},
	    {"accelerationy", Column::AY},
	    {"accelerationz", Column::AZ},
	    {"accelerometerx", Column::AX},
	    {"accelerometery", Column::AY},
	    {"accelerometerz", Column::AZ},
	    {"linearaccelerationx", Column::AX},
	    {"linearaccelerationy", Column::AY},
	    {"linearaccelerationz", Column::AZ},
	    {"xaccl", Column::AX},
	    {"yaccl", Column::AY},
	    {"zaccl", Column::AZ},
	    {"gx", Column::GX},
	    {"gy", Column::GY},
	    {"gz", Column::GZ},
	    {"gyrx", Column::GX},
	    {"gyry", Column::GY},
	    {"gyrz", Column::GZ},
	    {"gyrox", Column::GX},
	    {"gyroy", Column::GY},
	    {"gyroz", Column::GZ},
	    {"gyroscopex", Column::GX},
	    {"gyroscopey", Column::GY},
	    {"gyroscopez", Column::GZ},
	    {"angularvelocityx", Column::GX},
	    {"angularvelocityy", Column::GY},
	    {"angularvelocityz", Column::GZ},
	    {"xgyro", Column::GX},
	    {"ygyro", Column::GY},
	    {"zgyro", Column::GZ},
	    {"temp", Column::TEMP},
	    {"temperature", Column::TEMP},
	    {"tempc", Column::TEMP},
	    {"temperaturec", Column::TEMP},
	};
	for (const auto &n : axes)
		if (key == n.key) {
			c = n.c;
			return true;
		}
	return false;
}

std::string squeeze(const std::string &s)
{
	std::string k;
	for (char ch : s)
		if (ch != '.' && ch != '/' && ch != '_' && ch != '-' && ch != ' ' && ch != '\t')
			k += ch;
	return k;
}

// The names --columns takes: the time, the skip marks and the counters by their own
// names, the axes and the temperature by the table a header uses.
bool column_from_name(const std::string &name, Column &c)
{
	const std::string s = lower(name);
	struct Alias {
		const char *name;
		Column c;
	};
	static const Alias a[] = {
	    {"t", Column::T},       {"time", Column::T},      {"timestamp", Column::T},
	    {"tns", Column::TNSEC}, {"index", Column::INDEX}, {"_", Column::SKIP},
	    {"skip", Column::SKIP}, {"-", Column::SKIP},
	};
	for (const auto &x : a)
		if (s == x.name) {
			c = x.c;
			return true;
		}
	return axis_from_key(squeeze(s), c);
}

// A header name's role. Names are compared in lower case with the separators
// '.', '/', '_', '-' and blanks removed from the last path segment, and a last segment
// that is a lone axis letter joined to the one before it, so that ROS 1's
// "field.linear_acceleration.x", a ROS 2 export's "linear_acceleration.x" or
// "/imu/linear_acceleration/x", imucal's "acc_x" and Xsens' "Acc_X" all meet. A unit
// in brackets or parentheses after the name ("time [ms]", "t(ns)") scales a time.
// Time columns have a priority: a sensor's stamp over a logger's receive time.
struct HeaderRole {
	Column c = Column::SKIP;
	double time_scale = 0; // seconds per unit for T (0: not named)
	int priority = 0;      // among several time columns, the highest wins
};

double time_unit_scale(const std::string &u)
{
	if (u == "s" || u == "sec" || u == "secs" || u == "seconds")
		return 1.0;
	if (u == "ms")
		return 1e-3;
	if (u == "us" || u == "\xc2\xb5s")
		return 1e-6;
	if (u == "ns")
		return 1e-9;
	return 0;
}

HeaderRole header_role(const std::string &raw)
{
	HeaderRole r;
	std::string s = lower(raw);
	// strip quotes
	if (s.size() >= 2 && s.front() == '"' && s.back() == '"')
		s = s.substr(1, s.size() - 2);
	// a unit in brackets
	std::string unit;
	const size_t br = s.find_first_of("[(");
	if (br != std::string::npos) {
		const size_t close = s.find_first_of("])", br);
		unit = s.substr(br + 1,
		                close == std::string::npos ? std::string::npos : close - br - 1);
		unit.erase(std::remove(unit.begin(), unit.end(), ' '), unit.end());
		s = s.substr(0, br);
	}
	while (!s.empty() && (s.back() == ' ' || s.back() == '\t'))
		s.pop_back();
	if (s.empty()) { // pandas' unnamed index column
		r.c = Column::INDEX;
		return r;
	}
	if (s == "%time") { // ROS 1 rostopic echo -p: the receive time, ns
		r.c = Column::T;
		r.time_scale = 1e-9;
		r.priority = 1;
		return r;
	}
	if (s == "__time") { // PlotJuggler's export: seconds
		r.c = Column::T;
		r.time_scale = 1.0;
		r.priority = 2;
		return r;
	}
	// path segments
	std::vector<std::string> seg;
	{
		std::string cur;
		for (char ch : s) {
			if (ch == '.' || ch == '/') {
				if (!cur.empty())
					seg.push_back(cur);
				cur.clear();
			} else if (ch != '_' && ch != '-' && ch != ' ' && ch != '\t')
				cur += ch;
		}
		if (!cur.empty())
			seg.push_back(cur);
	}
	if (seg.empty())
		return r;
	std::string key = seg.back();
	const std::string prev = seg.size() > 1 ? seg[seg.size() - 2] : "";
	if ((key == "x" || key == "y" || key == "z") && !prev.empty())
		key = prev + key;
	if (axis_from_key(key, r.c))
		return r;
	// Time columns.
	const bool stamp = prev == "stamp" || key == "stamp";
	if (key == "stamp") { // ROS 1 field.header.stamp: ns
		r.c = Column::T;
		r.time_scale = 1e-9;
		r.priority = 3;
		return r;
	}
	// ROS 2 has no CSV writer of its own; the exporters built on rosbag2_py or rosbags
	// flatten a message's fields joined by '.', so that sensor_msgs/msg/Imu gives
	// header.stamp.sec, header.stamp.nanosec, header.frame_id, linear_acceleration.x...
	// (e.g. recordings/export_mcap.py of github.com/malekpdas/UAV_NAV_ROS, rosbags'
	// messages flattened with sep='.'); ROS 1's message classes name them secs, nsecs.
	if (stamp && (key == "sec" || key == "secs")) { // ROS 2 header.stamp.sec
		r.c = Column::T;
		r.time_scale = 1.0;
		r.priority = 3;
		return r;
	}
	if (stamp && (key == "nanosec" || key == "nsec" || key == "nsecs")) {
		r.c = Column::TNSEC;
		return r;
	}
	if (key == "sampletimefine") { // Xsens: ticks of 100 us
		r.c = Column::T;
		r.time_scale = 1e-4;
		r.priority = 2;
		return r;
	}
	static const char *time_names[] = {"t", "time", "timestamp", "times", "seconds", "sec"};
	for (const char *base : time_names) {
		const std::string b = base;
		if (key == b) {
			r.c = Column::T;
			r.time_scale = unit.empty() ? 0 : time_unit_scale(unit);
			r.priority = 2;
			return r;
		}
		for (const char *u : {"s", "ms", "us", "ns"})
			if (key == b + u && b != "sec") {
				r.c = Column::T;
				r.time_scale = time_unit_scale(u);
				r.priority = 2;
				return r;
			}
	}
	static const char *counters[] = {"nsamples", "sample",        "samples",       "index",
	                                 "counter",  "packetcounter", "samplecounter", "n"};
	for (const char *cn : counters)
		if (key == cn) {
			r.c = Column::INDEX;
			return r;
		}
	return r;
}

bool is_sep(char c)
{
	return c == ',' || c == ' ' || c == '\t' || c == ';' || c == '\r';
}

bool is_blank(char c)
{
	return c == ' ' || c == '\t' || c == '\r';
}

// Whether a session's fields are delimited by ',' or ';' (its first line, header or
// data, has one outside double quotes) rather than by blanks alone.
bool has_delimiter(const char *b, const char *e)
{
	bool quoted = false;
	for (const char *p = b; p < e; ++p)
		if (*p == '"')
			quoted = !quoted;
		else if (!quoted && (*p == ',' || *p == ';'))
			return true;
	return false;
}

// The end of a field that starts at p and is not converted: its closing quote when it
// starts with one, then with delimiters (delimited) the next ',' or ';' less the blanks
// before it, so that a blank inside a field ("time [ms]", a ROS 2 exporter's array
// "0.0 0.0 0.0") does not split it, else the next separator.
const char *field_end(const char *p, const char *e, bool delimited)
{
	const char *q = p;
	if (*q == '"') {
		const char *close = static_cast<const char *>(
		    std::memchr(q + 1, '"', static_cast<size_t>(e - q - 1)));
		q = close ? close + 1 : e;
	}
	if (!delimited) {
		while (q < e && !is_sep(*q))
			++q;
		return q;
	}
	while (q < e && *q != ',' && *q != ';')
		++q;
	while (q > p && is_blank(q[-1]))
		--q;
	return q;
}

// The fields of a line: separated by ',' or ';' with optional blanks around them
// (delimited), or by blanks alone; a ',' or ';' with nothing after it before the next
// one or the line's end leaves an empty field; a field in double quotes may hold
// separators. Calls f(index, begin, end) for each, stopping when f returns false;
// returns the number of fields.
template <class F> int split_fields(const char *b, const char *e, bool delimited, F &&f)
{
	int n = 0;
	const char *p = b;
	bool after_sep = false;
	for (;;) {
		while (p < e && is_blank(*p))
			++p;
		if (p >= e) {
			if (after_sep && !f(n++, p, p))
				return n;
			break;
		}
		if (*p == ',' || *p == ';') {
			if (!f(n++, p, p))
				return n;
			++p;
			after_sep = true;
			continue;
		}
		const char *q = field_end(p, e, delimited);
		if (!f(n++, p, q))
			return n;
		p = q;
		while (p < e && is_blank(*p))
			++p;
		after_sep = p < e && (*p == ',' || *p == ';');
		if (after_sep)
			++p;
	}
	return n;
}

// The number at [p, e): [+|-][digits][.digits][(e|E)[+|-]digits] with at least one
// digit before the exponent, or inf, infinity, nan (which the caller rejects as not
// finite), filling the field. Returns its end, or nullptr if the field is not such a
// number. A magnitude beyond the double range, either way, is infinite, so it is
// rejected as not finite too (fast_float gives the infinity for too large a number,
// but 0 for too small a one: a zero with a nonzero digit before its exponent
// underflowed).
// Out of line: the short path below stays a small leaf.
[[gnu::noinline]] const char *parse_number_general(const char *p, const char *e, double &out)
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

// The same number: a plain decimal by the short path (core/plain_line.hpp), whose
// value fast_float (whose first path it is) and strtod give too, bit for bit; anything
// else by the general conversion. The short path only saves fast_float's set-up, most
// of the cost of a short number.
inline const char *parse_number(const char *p, const char *e, double &out)
{
	const char *const q = parse_plain_decimal(p, e, e, out);
	if (!q || (q < e && !is_sep(*q)))
		return parse_number_general(p, e, out);
	return q;
}

struct Parser {
	const TextInputOptions &opt;
	const ResolvedUnits &units;
	Series &s;
	SampleSink &sink;
	ColumnLayout layout;
	bool have_layout = false;
	size_t line_no = 0;
	bool first_data = true;
	bool delimited = false; // set by the first line that is not a comment
	bool have_t0 = false;
	double t0 = 0, t0_ns = 0, index0 = 0, time_scale = 1.0;
	double prev_t = -INFINITY;
	size_t prev_t_line = 0;
	std::vector<int> role;              // per field: the Column it fills, -1 skipped
	const char *readable_end = nullptr; // of the text being parsed (lines)

	Parser(const TextInputOptions &o, const ResolvedUnits &u, Series &series, SampleSink &out)
	    : opt(o), units(u), s(series), sink(out)
	{
		if (!opt.columns.empty()) {
			set_layout(parse_columns(opt.columns));
			check_rate();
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

	void set_layout(ColumnLayout L)
	{
		layout = std::move(L);
		have_layout = true;
		role.assign(layout.cols.size(), -1);
		for (size_t k = 0; k < layout.cols.size(); ++k)
			if (layout.cols[k] != Column::SKIP)
				role[k] = static_cast<int>(layout.cols[k]);
		// A sample counter is the time only without a time column.
		if (layout.has(Column::T) && layout.has(Column::INDEX))
			role[static_cast<size_t>(layout.idx[static_cast<int>(Column::INDEX)])] = -1;
		time_scale = opt.time_scale;
		if (!opt.time_unit_given && layout.time_scale > 0)
			time_scale = layout.time_scale;
		s.gyro_present = layout.has(Column::GX);
		s.temp_present = layout.has(Column::TEMP);
		s.time_from_rate = !layout.has(Column::T);
	}

	void check_rate() const
	{
		if (s.time_from_rate && !(opt.rate_hz > 0))
			throw UsageError(s.source + ": no time column" +
			                 (layout.has(Column::INDEX)
			                      ? " (the counter '" + quote(layout.index_name) +
			                            "' counts samples)"
			                      : std::string()) +
			                 ": give the sample rate with --rate HZ");
	}

	// Header line: names the columns unless --columns did.
	void header(const char *b, const char *e)
	{
		if (have_layout)
			return; // declared layout wins; the header is just skipped
		std::vector<std::string> names;
		split_fields(b, e, delimited, [&](int, const char *p, const char *q) {
			names.emplace_back(p, q);
			return true;
		});
		try {
			set_layout(layout_from_header(names));
		} catch (const UsageError &u) {
			fail(std::string("header: ") + u.what());
		}
		check_rate();
	}

	void data_line(const char *b, const char *e)
	{
		// The fields as split_fields splits them, in one pass: a field a column uses
		// is converted where it starts (the conversion finds its end), the others are
		// passed over.
		double v[kColumnRoles];
		const int want = have_layout ? static_cast<int>(layout.cols.size()) : -1;
		if (want > 0 &&
		    parse_plain_line(b, e, readable_end, role.data(), want, delimited, v)) {
			store(v);
			return;
		}
		const auto role_of = [&](int k) {
			return want < 0 ? (k < 4 ? k : -1)
			                : (k < want ? role[static_cast<size_t>(k)] : -1);
		};
		const auto empty_ok = [&](int k) {
			return want >= 0 && k < want &&
			       layout.cols[static_cast<size_t>(k)] == Column::SKIP;
		};
		const auto not_number = [&](int k, const char *p, const char *q, const char *what) {
			bad_line("field " + std::to_string(k + 1) + what + "'" +
			         quote(std::string_view(p, static_cast<size_t>(q - p))) + "'");
		};
		int n = 0;
		const char *p = b;
		bool after_sep = false;
		for (;;) {
			while (p < e && is_blank(*p))
				++p;
			if (p >= e) {
				if (after_sep) {
					if (!empty_ok(n)) {
						bad_line("empty field " + std::to_string(n + 1));
						return;
					}
					++n;
				}
				break;
			}
			if (*p == ',' || *p == ';') {
				if (!empty_ok(n)) {
					bad_line("empty field " + std::to_string(n + 1));
					return;
				}
				++n;
				++p;
				after_sep = true;
				continue;
			}
			const int r = role_of(n);
			const char *q;
			if (r >= 0 && *p != '"') {
				q = parse_number(p, e, v[r]);
				// with delimiters, blanks only before the next one
				bool more = false;
				if (q && delimited && q < e && is_blank(*q)) {
					const char *z = q;
					while (z < e && is_blank(*z))
						++z;
					more = z < e && *z != ',' && *z != ';';
				}
				if (!q || more) {
					not_number(n, p, field_end(p, e, delimited),
					           " is not a number: ");
					return;
				}
				if (!std::isfinite(v[r])) {
					not_number(n, p, q, " is not a finite number: ");
					return;
				}
			} else {
				q = field_end(p, e, delimited);
				if (r >= 0) { // a number in quotes
					const char *z = q - p >= 2 && q[-1] == '"'
					                    ? parse_number(p + 1, q - 1, v[r])
					                    : nullptr;
					if (z != q - 1) {
						not_number(n, p, q, " is not a number: ");
						return;
					}
					if (!std::isfinite(v[r])) {
						not_number(n, p, q, " is not a finite number: ");
						return;
					}
				}
			}
			++n;
			p = q;
			while (p < e && is_blank(*p))
				++p;
			after_sep = p < e && (*p == ',' || *p == ';');
			if (after_sep)
				++p;
		}
		if (!have_layout) {
			// No header and no --columns: the imu_tk / plain layout "t ax ay az".
			if (n != 4)
				fail("no header and no --columns, and the line has " +
				     std::to_string(n) +
				     " fields: declare the layout, e.g. --columns "
				     "t,ax,ay,az,gx,gy,gz");
			set_layout(parse_columns("t,ax,ay,az"));
			check_rate();
		}
		if (n != want && want >= 0) {
			bad_line("expected " + std::to_string(layout.cols.size()) +
			         " fields, got " + std::to_string(n) +
			         (n < want ? " (truncated line?)" : ""));
			return;
		}
		store(v);
	}

	// A data line of the declared number of fields, its used fields converted. Inlined
	// into the short path: once per line, its calls' register saves cost as much as its
	// work.
	[[gnu::always_inline]] void store(const double *v)
	{
		const int *ix = layout.idx;
		SessionSample x;
		if (ix[static_cast<int>(Column::T)] >= 0) {
			const double tv = v[static_cast<int>(Column::T)];
			const double tn = ix[static_cast<int>(Column::TNSEC)] >= 0
			                      ? v[static_cast<int>(Column::TNSEC)]
			                      : 0.0;
			if (!have_t0) {
				t0 = tv, t0_ns = tn, have_t0 = true;
			}
			// From the first stamp, so epoch times in ns keep their resolution.
			const double t = (tv - t0) * time_scale + (tn - t0_ns) * 1e-9;
			if (!(t > prev_t)) {
				std::ostringstream o;
				o.precision(12);
				o << "time " << t
				  << " s (from the first sample) does not increase (line "
				  << prev_t_line << " had " << prev_t
				  << " s); if the time column is unreliable, drop it with '_' in "
				     "--columns "
				     "and give --rate";
				fail(o.str());
			}
			prev_t = t;
			prev_t_line = line_no;
			x.t = t;
		} else if (ix[static_cast<int>(Column::INDEX)] >= 0) {
			const double c = v[static_cast<int>(Column::INDEX)];
			if (!have_t0)
				index0 = c, have_t0 = true;
			x.t = (c - index0) / opt.rate_hz;
			if (!(x.t > prev_t)) {
				std::ostringstream o;
				o.precision(12);
				o << "the counter '" << quote(layout.index_name)
				  << "' does not increase (line " << prev_t_line << ")";
				fail(o.str());
			}
			prev_t = x.t;
			prev_t_line = line_no;
		} else {
			x.t = static_cast<double>(s.samples) / opt.rate_hz;
		}
		x.acc = Eigen::Vector3d(v[1], v[2], v[3]);
		if (units.accel_counts.active)
			x.acc =
			    (x.acc.array() - units.accel_counts.offset) * units.accel_counts.lsb;
		if (ix[4] >= 0) {
			x.gyr = Eigen::Vector3d(v[4], v[5], v[6]);
			if (units.gyro_counts.active)
				x.gyr = (x.gyr.array() - units.gyro_counts.offset) *
				        units.gyro_counts.lsb;
		}
		if (ix[7] >= 0)
			x.temp = v[7];
		++s.samples;
		sink.add(x);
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
		if (b == e || *b == '#' || (e - b >= 2 && b[0] == '/' && b[1] == '/'))
			return;
		// '%' starts a comment (MATLAB, Octave), except ROS 1's "%time" header
		if (*b == '%' && !(first_data && e - b >= 5 && std::memcmp(b, "%time", 5) == 0))
			return;
		if (first_data) {
			first_data = false;
			delimited = has_delimiter(b, e);
			double first;
			if (!parse_number(b, e, first)) {
				header(b, e);
				return;
			}
		}
		data_line(b, e);
	}

	// After the first data line, a line of plain fields that starts at p and ends in a
	// newline (or CRLF) is parsed where it starts, its end found by its fields without
	// a search for the newline, and stored: returns the next line's start, or nullptr
	// for any other line (a comment, blanks, the last line without a newline...), which
	// line() takes. Such a line is one line() gives the short path too, with the same
	// values.
	const char *plain_line_at(const char *p, const char *end)
	{
		if (first_data || !have_layout || p == end || *p == '#' || *p == '%' || *p == '/')
			return nullptr;
		double v[kColumnRoles];
		const char *q = parse_plain_fields(
		    p, end, end, role.data(), static_cast<int>(layout.cols.size()), delimited, v);
		if (!q || q == end)
			return nullptr;
		if (*q == '\r' && end - q >= 2 && q[1] == '\n')
			++q;
		if (*q != '\n')
			return nullptr;
		++line_no;
		store(v);
		return q + 1;
	}

	// The input's last line, without a newline (what lines leaves of [b, end)).
	void last_line(const char *b, const char *end)
	{
		readable_end = end;
		if (b < end)
			line(b, end);
	}

	// Parses the complete lines of [b, end), and at the end of the input (eof) the
	// last line without a newline too. Returns where the unparsed rest starts.
	const char *lines(const char *b, const char *end, bool eof)
	{
		readable_end = end;
		const char *p = b;
		for (;;) {
			if (const char *next = plain_line_at(p, end)) {
				p = next;
				continue;
			}
			const char *const nl = static_cast<const char *>(
			    std::memchr(p, '\n', static_cast<size_t>(end - p)));
			if (!nl)
				break;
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
			throw UsageError(
			    "--columns: unknown column '" + quote(name) +
			    "' (known: t, tns, index, ax, ay, az, gx, gy, gz, temp, _ to "
			    "skip)");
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
	if (L.has(Column::TNSEC) && !L.has(Column::T))
		throw UsageError("--columns: 'tns' adds nanoseconds to a 't' column");
	L.time_name = "t";
	L.index_name = "index";
	return L;
}

ColumnLayout layout_from_header(const std::vector<std::string> &names)
{
	ColumnLayout L;
	std::vector<HeaderRole> roles;
	int best_time = -1, best_priority = -1;
	for (size_t k = 0; k < names.size(); ++k) {
		HeaderRole r = header_role(names[k]);
		if (r.c == Column::T && r.priority > best_priority) {
			best_priority = r.priority;
			best_time = static_cast<int>(k);
		}
		roles.push_back(r);
	}
	std::string unknown;
	size_t n_unknown = 0;
	for (size_t k = 0; k < names.size(); ++k) {
		Column c = roles[k].c;
		if (c == Column::T && static_cast<int>(k) != best_time)
			c = Column::SKIP; // a second time column: the logger's receive time
		if (c == Column::TNSEC && best_time >= 0 &&
		    header_role(names[static_cast<size_t>(best_time)]).time_scale != 1.0)
			c = Column::SKIP; // nanoseconds belong to a seconds field
		if (c != Column::SKIP && L.idx[static_cast<int>(c)] >= 0)
			c = Column::SKIP; // a second accelerometer x, say: the first one counts
		if (c == Column::SKIP && roles[k].c == Column::SKIP && !names[k].empty()) {
			if (++n_unknown <= 6)
				unknown += std::string(unknown.empty() ? "" : ", ") + "'" +
				           quote(names[k]) + "'";
		}
		if (c != Column::SKIP)
			L.idx[static_cast<int>(c)] = static_cast<int>(L.cols.size());
		if (c == Column::T) {
			L.time_scale = roles[k].time_scale;
			L.time_name = names[k];
		}
		if (c == Column::INDEX)
			L.index_name = names[k].empty() ? "(unnamed index)" : names[k];
		L.cols.push_back(c);
	}
	if (n_unknown > 6)
		unknown += " and " + std::to_string(n_unknown - 6) + " more";
	const std::string seen =
	    unknown.empty() ? "" : " (names not recognised, skipped: " + unknown + ")";
	if (!L.has(Column::AX) || !L.has(Column::AY) || !L.has(Column::AZ))
		throw UsageError("no accelerometer x, y, z columns among the names" + seen +
		                 "; declare the layout with --columns");
	const int g = L.has(Column::GX) + L.has(Column::GY) + L.has(Column::GZ);
	if (g != 0 && g != 3)
		throw UsageError("the header names some gyro axes but not all of x, y, z" + seen +
		                 "; declare the layout with --columns");
	return L;
}

namespace
{

void init_meta(Series &s, const std::string &name, const ResolvedUnits &units)
{
	s.source = name;
	s.format = "text";
	s.accel_unit = units.accel;
	s.gyro_unit = units.gyro;
	s.accel_counts = units.accel_counts;
	s.gyro_counts = units.gyro_counts;
}

constexpr size_t kWindow = 1 << 20; // the longest line accepted
constexpr size_t kChunk = 64 << 10; // one read: the buffer pages touched stay few and hot

// One text file read chunk by chunk into its parser: a regular file through windows
// mapped into memory (core/mapped_file.hpp), a pipe by read() into a buffer. Either
// way the parser is given at most kWindow bytes past the first unparsed one, so a line
// of kWindow bytes or more is refused alike.
class TextReader
{
      public:
	TextReader(const std::string &path, const TextInputOptions &topt,
	           const ResolvedUnits &units, Series &meta, SampleSink &sink)
	    : path_(path), fd_(open_user_input(path, true)), parser_(topt, units, meta, sink)
	{
		struct stat st {
		};
		// A regular file that says it is empty may still have text to read (a file of
		// /proc): read() takes it.
		if (::fstat(fd_.get(), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0)
			window_ = std::make_unique<MappedWindow>(
			    fd_.get(), static_cast<uint64_t>(st.st_size), path);
		else
			// Not value-initialised: pages of the buffer a short input never reaches
			// are never faulted in.
			buf_.reset(new char[kWindow]);
	}

	// Reads and parses one chunk; false at the end of the file (all parsed).
	bool pump()
	{
		if (done_)
			return false;
		const char *b = nullptr, *e = nullptr;
		bool eof = true;
		if (window_ && !map_next(b, e, eof)) {
			// a file system that cannot map the file: read() it
			window_.reset();
			buf_.reset(new char[kWindow]);
		}
		if (!window_) {
			char *const buf = buf_.get();
			ssize_t r;
			do
				r = ::read(fd_.get(), buf + have_,
				           std::min(kWindow - have_, kChunk));
			while (r < 0 && errno == EINTR);
			if (r < 0)
				throw Error(kExitIoErr, path_ + ": read: " + std::strerror(errno));
			have_ += static_cast<size_t>(r);
			b = buf;
			e = buf + have_;
			eof = r == 0;
		}
		// A mapped file's end is its end when the window was mapped: a log still being
		// written may have grown since, as a read() would see.
		const char *rest = parser_.lines(b, e, eof && !window_);
		if (eof && window_) {
			if (!grown()) {
				parser_.last_line(rest, e);
				done_ = true;
				return false;
			}
			next_ = window_->offset_of(rest);
			return true;
		}
		if (eof) {
			done_ = true;
			return false;
		}
		const size_t unparsed = static_cast<size_t>(e - rest);
		if (unparsed >= kWindow)
			throw InputError(path_ + ": line " + std::to_string(parser_.line_no + 1) +
			                 " is longer than 1 MiB: not a text session");
		if (window_) {
			next_ = window_->offset_of(rest);
		} else {
			have_ = unparsed;
			std::memmove(buf_.get(), rest, have_);
		}
		return true;
	}

	size_t line_no() const
	{
		return parser_.line_no;
	}

      private:
	// The text from the first unparsed byte: up to kWindow bytes of it, eof when they
	// reach the end of the file.
	// False when the file's first window cannot be mapped.
	bool map_next(const char *&b, const char *&e, bool &eof)
	{
		if (!window_->map_from(next_, kWindow)) {
			if (next_ == 0)
				return false;
			throw Error(kExitIoErr, path_ + ": mmap: " + std::strerror(errno));
		}
		b = window_->begin();
		e = window_->end();
		eof = window_->at_end();
		if (static_cast<size_t>(e - b) > kWindow) {
			e = b + kWindow;
			eof = false;
		}
		return true;
	}

	bool grown()
	{
		struct stat st {
		};
		if (::fstat(fd_.get(), &st) != 0 ||
		    static_cast<uint64_t>(st.st_size) <= window_->file_size())
			return false;
		window_->set_size(static_cast<uint64_t>(st.st_size));
		return true;
	}

	std::string path_;
	UniqueFd fd_;
	Parser parser_;
	std::unique_ptr<MappedWindow> window_;
	uint64_t next_ = 0; // mapped: the file offset of the first byte not parsed
	std::unique_ptr<char[]> buf_;
	size_t have_ = 0; // read: the bytes in buf_
	bool done_ = false;
};

} // namespace

Series parse_text(const char *data, size_t len, const std::string &name,
                  const TextInputOptions &topt, const ResolvedUnits &units)
{
	Series s;
	init_meta(s, name, units);
	SeriesSink sink(s);
	Parser(topt, units, s, sink).lines(data, data + len, true);
	finish_series(s, topt.rate_hz);
	return s;
}

void stream_text(const std::string &path, const TextInputOptions &topt, const ResolvedUnits &units,
                 Series &meta, SampleSink &sink)
{
	init_meta(meta, path, units);
	TextReader r(path, topt, units, meta, sink);
	while (r.pump()) {
	}
}

Series read_text(const std::string &path, const TextInputOptions &topt, const ResolvedUnits &units)
{
	// A FIFO or pipe is read as a stream (read_input passes one only with --format).
	Series s;
	SeriesSink sink(s);
	stream_text(path, topt, units, s, sink);
	finish_series(s, topt.rate_hz);
	return s;
}

namespace
{

// Samples of one file of a pair, with their line numbers, until the other file's
// match arrives. A file is read on only when its queue is empty, so the queue holds at
// most one read's samples; it is emptied, not shifted, when they are all taken.
struct QueueSink : SampleSink {
	std::vector<std::pair<SessionSample, size_t>> q;
	size_t head = 0;
	const TextReader *reader = nullptr;
	void add(const SessionSample &x) override
	{
		q.emplace_back(x, reader ? reader->line_no() : 0);
	}
	bool empty() const
	{
		return head == q.size();
	}
	const std::pair<SessionSample, size_t> &front() const
	{
		return q[head];
	}
	void pop()
	{
		if (++head == q.size()) {
			q.clear();
			head = 0;
		}
	}
};

} // namespace

void stream_text_pair(const std::string &accel_path, const std::string &gyro_path,
                      const TextInputOptions &topt, const ResolvedUnits &units, Series &meta,
                      SampleSink &sink)
{
	init_meta(meta, accel_path + " + " + gyro_path, units);
	TextInputOptions ao = topt, go = topt;
	// Each file has three data columns; the gyro file's are read as "ax ay az" and
	// become the gyro. A header naming gx, gy, gz (or angular velocity) is taken as such.
	Series am, gm;
	init_meta(am, accel_path, units);
	init_meta(gm, gyro_path, units);
	if (ao.columns.empty())
		ao.columns = "t,ax,ay,az";
	go.columns = ao.columns;
	// the gyro file's three columns are read in the accelerometer's place: they take the
	// gyro's count conversion there (--gyro-unit counts), not the accelerometer's
	ResolvedUnits gunits = units;
	gunits.accel_counts = units.gyro_counts;
	QueueSink aq, gq;
	TextReader ar(accel_path, ao, units, am, aq), gr(gyro_path, go, gunits, gm, gq);
	aq.reader = &ar;
	gq.reader = &gr;
	meta.gyro_present = true;
	meta.temp_present = false;
	bool a_more = true, g_more = true;
	double prev_t = NAN;
	for (;;) {
		while (aq.empty() && a_more)
			a_more = ar.pump();
		while (gq.empty() && g_more)
			g_more = gr.pump();
		if (aq.empty() || gq.empty())
			break;
		const auto &[a, al] = aq.front();
		const auto &[g, gl] = gq.front();
		const double tol = std::isfinite(prev_t) ? 0.5 * (a.t - prev_t) : 1e-3;
		if (!(std::fabs(a.t - g.t) <= tol)) {
			std::ostringstream o;
			o.precision(12);
			o << gyro_path << ":" << gl << ": time " << g.t << " s does not match "
			  << accel_path << ":" << al << " (" << a.t
			  << " s): the two files of a session hold the same samples line by line";
			throw InputError(o.str());
		}
		prev_t = a.t;
		SessionSample x = a;
		x.gyr = g.acc;
		aq.pop();
		gq.pop();
		sink.add(x);
		++meta.samples;
	}
	if (!aq.empty() || !gq.empty()) {
		const bool acc_longer = !aq.empty();
		std::ostringstream o;
		o << (acc_longer ? accel_path : gyro_path) << ":"
		  << (acc_longer ? aq.front().second : gq.front().second)
		  << ": a sample with no counterpart in " << (acc_longer ? gyro_path : accel_path)
		  << ", which ends at line " << (acc_longer ? gr.line_no() : ar.line_no())
		  << ": the two files of a session hold the same samples line by line";
		throw InputError(o.str());
	}
	meta.skipped_lines = am.skipped_lines + gm.skipped_lines;
	meta.time_from_rate = am.time_from_rate;
}

} // namespace mpcal
