// Plain text / CSV sessions with declared columns (--columns t,ax,ay,az[,gx,gy,gz][,temp]).
#pragma once

#include "core/series.hpp"
#include "core/units.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace mpcal
{

enum class Column { T, AX, AY, AZ, GX, GY, GZ, TEMP, SKIP };

struct ColumnLayout {
	std::vector<Column> cols;
	int idx[8] = {-1, -1, -1, -1, -1, -1, -1, -1}; // field index of each Column, -1 if absent
	bool has(Column c) const
	{
		return idx[static_cast<int>(c)] >= 0;
	}
};

// Parses "t,ax,ay,az,gx,gy,gz,temp" ('_' or 'skip' ignores a field). Throws UsageError.
ColumnLayout parse_columns(const std::string &spec);

struct TextInputOptions {
	std::string columns;     // empty: take them from a header line, else t,ax,ay,az
	double rate_hz = 0.0;    // --rate; required when there is no time column
	double time_scale = 1.0; // seconds per time-column unit (--time-unit)
	bool skip_bad_lines = false;
	// threads 2: a regular file of at least parallel_min_bytes is cut at newlines into
	// parallel_chunks chunks, parsed by two threads (read_text). Off by default: on the
	// 2-vCPU benchmark machines it gains nothing (host/README.md, Performance).
	unsigned threads = 1;
	uint64_t parallel_min_bytes = 1 << 20;
	unsigned parallel_chunks = 8;
};

// Reads a whole text session. Fast path: windowed read(2)/pread(2), two threads on the
// newline-aligned chunks of a regular file (chunk c of k starts after the first newline
// at or after byte size * c / k - 1), SIMD line scan, hand-rolled decimal parser with
// exact (Clinger) fast path and std::from_chars fallback; no iostreams.
// Throws InputError with the line number for malformed content, Error(kExitNoInput)
// when the file cannot be opened.
Series read_text(const std::string &path, const TextInputOptions &topt, const ResolvedUnits &units);

// Parses the same format from memory (tests).
Series parse_text(const char *data, size_t len, const std::string &name,
                  const TextInputOptions &topt, const ResolvedUnits &units);

// Finishes a series: rate from the time column (or --rate), gap count, sanity checks.
void finish_series(Series &s, double rate_option);

} // namespace mpcal
